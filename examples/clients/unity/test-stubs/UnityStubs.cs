// Stand-ins for the few UnityEngine types ExogloveUdpReceiver.cs uses, so that Mono's `mcs` can
// compile it outside Unity (crates/edge/exoglove-cli/tests/clients.rs, the ignored test
// `unity_receiver_compiles_and_follows_a_replay`). NOT for use in a Unity project: Unity has the
// real ones. Only what the receiver touches is here; Quaternion.AngleAxis and the product follow
// Unity's definitions (degrees in, Hamilton product), so the test can check the bone rotation.

using System;

namespace UnityEngine
{
    public class Object { }

    public class Component : Object { }

    public class Behaviour : Component
    {
        public bool enabled = true;
    }

    public class MonoBehaviour : Behaviour { }

    public class Transform : Component
    {
        public Quaternion localRotation = Quaternion.identity;
        public Vector3 localPosition;
    }

    public struct Vector3
    {
        public float x, y, z;

        public Vector3(float x, float y, float z)
        {
            this.x = x;
            this.y = y;
            this.z = z;
        }

        public float magnitude { get { return (float)Math.Sqrt(x * x + y * y + z * z); } }
    }

    public struct Quaternion
    {
        public float x, y, z, w;

        public Quaternion(float x, float y, float z, float w)
        {
            this.x = x;
            this.y = y;
            this.z = z;
            this.w = w;
        }

        public static Quaternion identity { get { return new Quaternion(0f, 0f, 0f, 1f); } }

        /// Rotation of `angle` degrees about `axis` (normalised here, as Unity does).
        public static Quaternion AngleAxis(float angle, Vector3 axis)
        {
            float m = axis.magnitude;
            if (m < 1e-6f) return identity;
            double half = angle * Math.PI / 360.0;
            float s = (float)Math.Sin(half) / m;
            return new Quaternion(axis.x * s, axis.y * s, axis.z * s, (float)Math.Cos(half));
        }

        public static Quaternion operator *(Quaternion a, Quaternion b)
        {
            return new Quaternion(
                a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
                a.w * b.y + a.y * b.w + a.z * b.x - a.x * b.z,
                a.w * b.z + a.z * b.w + a.x * b.y - a.y * b.x,
                a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z);
        }
    }

    public static class Mathf
    {
        public const float Rad2Deg = 57.29578f;
        public const float Deg2Rad = 0.01745329f;
        public static int Clamp(int value, int min, int max) { return value < min ? min : value > max ? max : value; }
    }

    public static class Debug
    {
        public static void Log(object message) { Console.Error.WriteLine(message); }
        public static void LogWarning(object message) { Console.Error.WriteLine("warning: " + message); }
        public static void LogError(object message) { Console.Error.WriteLine("error: " + message); }
    }

    [AttributeUsage(AttributeTargets.Field)]
    public sealed class TooltipAttribute : Attribute
    {
        public TooltipAttribute(string tooltip) { }
    }

    [AttributeUsage(AttributeTargets.Field, AllowMultiple = true)]
    public sealed class HeaderAttribute : Attribute
    {
        public HeaderAttribute(string header) { }
    }
}
