// ExogloveUdpReceiver.cs: a Unity client of exoglove's live stream, JSON lines over UDP.
//
//     exoglove run --device sim --no-web --udp-out 127.0.0.1:9001
//     exoglove replay session.csv --udp-out 127.0.0.1:9001
//
// Drop this file into Assets/, add the component to any GameObject, assign each finger bone's
// Transform to its exoglove joint name (index.mp, index.pip, index.dip, middle.*, thumb.pip,
// thumb.dip) and the local axis it flexes about, and press Play.
//
// NOT TESTED INSIDE UNITY. The test command installs Mono's compiler (`apt-get install mono-mcs`)
// and runs `cargo test -p exoglove-cli --test clients --test unity_skeleton -- --ignored`, which
// compiles this file against the stand-in UnityEngine types of
// test-stubs/UnityStubs.cs and runs its parser, its receive thread and its bone rotation against a
// real `exoglove replay`. Unity's own behaviour (the Inspector, the player loop, IL2CPP) is not
// exercised by that.
//
// Threading: a background thread blocks on the socket and parses every datagram; the main thread
// reads only the latest values (under a lock) in LateUpdate, so the frame rate never waits for
// the network and a 1 kHz glove stream costs Unity one pose per frame.
//
// Why a hand-written JSON parser: JsonUtility maps JSON onto the fixed fields of a
// [Serializable] class, and the sample's "joints" is an object keyed by joint name
// ({"index.pip": {"theta_rad": 0.52, "alpha_rad": 1.02, "ok": true}, ...}), i.e. a dictionary,
// which JsonUtility cannot read. Json.NET (the com.unity.nuget.newtonsoft-json package) can, but
// is a package dependency; the small parser below (MiniJson) reads any valid JSON into
// Dictionary / List / string / number / bool / null, keeps numbers as their text so that 64-bit
// integers stay exact (capture_ns is above 2^53), and ExogloveJson picks the known fields out of
// that. Unknown fields and unknown message types are skipped (a newer exoglove does not break it).
//
// Units: radians everywhere (as on the wire); degrees only at Unity's Quaternion.AngleAxis, which
// takes degrees.
//
// Two gloves in one run (`exoglove run --hands FILE`, `exoglove demo --hands 2`): both hands'
// messages may arrive on one port, each with "hand": "left" or "right" and its joints named with
// the hand first (left.index.pip). Set `hand` to the hand this component shows (one component per
// hand, each on its own port or both on one); it takes only that hand's messages, counts sequence
// numbers per hand (the two gloves number their samples independently), and strips the hand from
// the joint names, so that a rig is mapped with index.pip whichever hand it shows. The default
// (empty) takes a one-glove stream, whose messages carry no hand, and skips a two-glove stream's.
//
// OpenXR skeleton (`exoglove run --skeleton openxr`): assign Transforms to OpenXR joint names
// (index_proximal, index_intermediate, ..., see XR_EXT_hand_tracking) in xrBones, all children of
// one Transform that stands for exoglove's hand space (origin at the wrist); each gets the joint's
// local position and rotation every frame. OpenXR is right-handed and Unity left-handed: a position
// (x, y, z) becomes (x, y, -z) and a rotation (x, y, z, w) becomes (-x, -y, z, w).

using System;
using System.Collections.Generic;
using System.Globalization;
using System.Net;
using System.Net.Sockets;
using System.Text;
using System.Threading;
using UnityEngine;

namespace Exoglove
{
    /// <summary>One finger bone driven by one exoglove joint.</summary>
    [Serializable]
    public class JointBone
    {
        [Tooltip("exoglove joint name, e.g. index.pip")]
        public string joint = "index.pip";

        [Tooltip("The bone's Transform; its local rotation is set every frame")]
        public Transform bone;

        [Tooltip("Local axis the joint flexes about (flexion is a positive rotation about it)")]
        public Vector3 axis = new Vector3(1f, 0f, 0f);

        [Tooltip("Added to theta, degrees (where this rig's zero pose differs from a straight finger)")]
        public float offsetDegrees = 0f;

        // The bone's local rotation before the glove first moved it: theta rotates from there.
        [NonSerialized] public Quaternion restRotation;
        [NonSerialized] public bool hasRest;
    }

    /// <summary>One Transform driven by one OpenXR joint pose (`--skeleton openxr`).</summary>
    [Serializable]
    public class XrBone
    {
        [Tooltip("OpenXR joint name, e.g. index_proximal")]
        public string joint = "index_proximal";

        [Tooltip("A child of the hand-space Transform; its local position and rotation are set every frame")]
        public Transform bone;
    }

    /// <summary>One OpenXR joint pose of a sample, in exoglove's (OpenXR's, right-handed) hand space.</summary>
    public struct XrJointPose
    {
        public double X, Y, Z;       // metres
        public double Qx, Qy, Qz, Qw; // unit quaternion
        public double RadiusM;
        public bool Measured;

        /// <summary>The position in Unity's left-handed axes.</summary>
        public Vector3 UnityPosition() { return new Vector3((float)X, (float)Y, (float)-Z); }

        /// <summary>The rotation in Unity's left-handed axes.</summary>
        public Quaternion UnityRotation() { return new Quaternion((float)-Qx, (float)-Qy, (float)Qz, (float)Qw); }
    }

    /// <summary>One joint's value in a sample (radians).</summary>
    public struct JointValue
    {
        /// <summary>Flexion angle, radians; meaningful only when Ok (NaN if the sender sent null).</summary>
        public double ThetaRad;
        /// <summary>Link angle from the sensor, radians.</summary>
        public double AlphaRad;
        /// <summary>False when the reading is invalid (sensor fault, out of the linkage's reach).</summary>
        public bool Ok;
    }

    /// <summary>One "sample" message. Never changed after the receive thread made it.</summary>
    public sealed class ExogloveSample
    {
        /// <summary>"left" or "right" in a two-glove run (the message's "hand"), else null.</summary>
        public string Hand;
        public uint Seq;
        public ulong DeviceTimeUs;
        public ulong CaptureNs;
        public ulong PublishNs;
        public readonly Dictionary<string, JointValue> Joints = new Dictionary<string, JointValue>();
        public double[] ForcesN = new double[0];
        /// <summary>The OpenXR joint poses by joint name (empty without `--skeleton openxr`).</summary>
        public readonly Dictionary<string, XrJointPose> Skeleton = new Dictionary<string, XrJointPose>();
        /// <summary>"left" or "right" with a skeleton, else null.</summary>
        public string SkeletonHandedness;
    }

    /// <summary>Receives exoglove's UDP JSON lines and poses finger bones from them.</summary>
    public class ExogloveUdpReceiver : MonoBehaviour
    {
        [Header("Network")]
        [Tooltip("Address to listen on (127.0.0.1: this machine only; 0.0.0.0: every interface)")]
        public string listenAddress = "127.0.0.1";

        [Tooltip("UDP port: the PORT of exoglove's --udp-out HOST:PORT (0: any free port, see BoundPort)")]
        public int port = 9001;

        [Tooltip("The hand this component shows in a two-glove run: left or right. Empty: a one-glove stream (its messages carry no hand)")]
        public string hand = "";

        [Header("Bones")]
        public List<JointBone> bones = new List<JointBone>();

        [Header("OpenXR skeleton (exoglove run --skeleton openxr)")]
        public List<XrBone> xrBones = new List<XrBone>();

        readonly object gate = new object();
        // Guarded by gate:
        ExogloveSample latest;
        readonly Dictionary<string, double> lastGoodThetaRad = new Dictionary<string, double>();
        long sampleCount, drops, malformed, ignored, otherHand;
        string helloJson, statusJson;

        // Receive thread only: one counter per hand ("" for a one-glove stream).
        readonly Dictionary<string, SequenceCounter> sequences = new Dictionary<string, SequenceCounter>();

        UdpClient client;
        Thread thread;
        volatile bool running;

        /// <summary>The port the socket is bound to (port 0 picks a free one), once started.</summary>
        public int BoundPort { get; private set; }

        /// <summary>Samples received (duplicates and stale ones not counted).</summary>
        public long SampleCount { get { lock (gate) return sampleCount; } }
        /// <summary>Sequence numbers skipped (counted as exoglove's host counts them).</summary>
        public long Drops { get { lock (gate) return drops; } }
        /// <summary>Datagrams that were not JSON or did not fit the schema.</summary>
        public long Malformed { get { lock (gate) return malformed; } }
        /// <summary>Messages of types this client does not know (skipped).</summary>
        public long Ignored { get { lock (gate) return ignored; } }
        /// <summary>Messages of another hand than `hand` (skipped; two gloves in one run).</summary>
        public long OtherHand { get { lock (gate) return otherHand; } }
        /// <summary>The last "hello" line (calibration, device, joints), or null.</summary>
        public string LastHelloJson { get { lock (gate) return helloJson; } }
        /// <summary>The last "status" line (rate, drops, latency), or null.</summary>
        public string LastStatusJson { get { lock (gate) return statusJson; } }

        /// <summary>The newest sample, if any arrived.</summary>
        public bool TryGetLatest(out ExogloveSample sample)
        {
            lock (gate) sample = latest;
            return sample != null;
        }

        /// <summary>A joint's last valid theta, radians (an invalid reading keeps the last good one).</summary>
        public bool TryGetTheta(string joint, out double thetaRad)
        {
            lock (gate) return lastGoodThetaRad.TryGetValue(joint, out thetaRad);
        }

        void OnEnable() { StartReceiver(); }
        void OnDisable() { StopReceiver(); }
        void LateUpdate() { ApplyPose(); }

        /// <summary>Opens the socket and starts the receive thread (OnEnable calls it).</summary>
        public void StartReceiver()
        {
            if (running) return;
            try
            {
                client = new UdpClient(new IPEndPoint(IPAddress.Parse(listenAddress), port));
                client.Client.ReceiveBufferSize = 1 << 20; // 1 kHz bursts
                BoundPort = ((IPEndPoint)client.Client.LocalEndPoint).Port;
            }
            catch (Exception e)
            {
                Debug.LogError("exoglove: cannot listen on udp " + listenAddress + ":" + port + ": " + e.Message);
                client = null;
                return;
            }
            running = true;
            thread = new Thread(ReceiveLoop) { IsBackground = true, Name = "exoglove udp" };
            thread.Start();
        }

        /// <summary>Closes the socket and ends the thread (OnDisable calls it).</summary>
        public void StopReceiver()
        {
            running = false;
            if (client != null) client.Close(); // unblocks Receive
            if (thread != null) thread.Join(500);
            client = null;
            thread = null;
        }

        /// <summary>Sets every mapped bone's local rotation from its joint's last valid theta
        /// (LateUpdate calls it, after any Animator, so the glove wins).</summary>
        public void ApplyPose()
        {
            foreach (var b in bones)
            {
                if (b == null || b.bone == null || string.IsNullOrEmpty(b.joint)) continue;
                double theta;
                if (!TryGetTheta(b.joint, out theta)) continue;
                if (!b.hasRest)
                {
                    b.restRotation = b.bone.localRotation;
                    b.hasRest = true;
                }
                // Degrees only here: Quaternion.AngleAxis takes degrees.
                float deg = (float)(theta * Mathf.Rad2Deg) + b.offsetDegrees;
                b.bone.localRotation = b.restRotation * Quaternion.AngleAxis(deg, b.axis);
            }
            ExogloveSample s;
            if (xrBones.Count == 0 || !TryGetLatest(out s)) return;
            foreach (var x in xrBones)
            {
                XrJointPose p;
                if (x == null || x.bone == null || !s.Skeleton.TryGetValue(x.joint ?? "", out p)) continue;
                x.bone.localPosition = p.UnityPosition();
                x.bone.localRotation = p.UnityRotation();
            }
        }

        void ReceiveLoop()
        {
            var socket = client;
            var from = new IPEndPoint(IPAddress.Any, 0);
            while (running)
            {
                byte[] data;
                try
                {
                    data = socket.Receive(ref from);
                }
                catch (ObjectDisposedException) { break; }
                catch (SocketException)
                {
                    if (!running) break;
                    continue; // e.g. Windows' WSAECONNRESET after an ICMP error: UDP goes on
                }
                try
                {
                    HandleDatagram(data);
                }
                catch (Exception e)
                {
                    // A bug here must not end the stream silently: count it, say it once, go on.
                    long n;
                    lock (gate) n = ++malformed;
                    if (n == 1) Debug.LogWarning("exoglove: skipped a datagram: " + e.Message);
                }
            }
        }

        /// <summary>Handles one datagram (one JSON line; several lines are handled in turn).</summary>
        public void HandleDatagram(byte[] data)
        {
            string text;
            try { text = new UTF8Encoding(false, true).GetString(data); }
            catch (ArgumentException) { lock (gate) malformed++; return; }
            foreach (var line in text.Split('\n'))
            {
                if (line.Trim().Length > 0) HandleLine(line);
            }
        }

        /// <summary>Handles one JSON line of the stream.</summary>
        public void HandleLine(string line)
        {
            object root;
            Dictionary<string, object> msg;
            string type;
            if (!MiniJson.TryParse(line, out root)
                || (msg = root as Dictionary<string, object>) == null
                || !ExogloveJson.TryGetString(msg, "type", out type))
            {
                lock (gate) malformed++;
                return;
            }
            string of;
            if (!ExogloveJson.TryGetString(msg, "hand", out of)) of = "";
            if (of != (hand ?? ""))
            {
                lock (gate) otherHand++; // the other glove of a two-glove run (or this one's, unset)
                return;
            }
            SequenceCounter sequence;
            if (!sequences.TryGetValue(of, out sequence)) sequences[of] = sequence = new SequenceCounter();
            string prefix = of.Length > 0 ? of + "." : "";
            switch (type)
            {
                case "sample":
                    ExogloveSample s;
                    if (!ExogloveJson.TryReadSample(msg, out s))
                    {
                        lock (gate) malformed++;
                        return;
                    }
                    long missing;
                    if (!sequence.Observe(s.Seq, out missing)) return; // duplicate or stale
                    lock (gate)
                    {
                        latest = s;
                        sampleCount++;
                        drops += missing;
                        foreach (var kv in s.Joints)
                        {
                            // left.index.pip -> index.pip: the rig is mapped by plain names.
                            string name = prefix.Length > 0 && kv.Key.StartsWith(prefix, StringComparison.Ordinal)
                                ? kv.Key.Substring(prefix.Length) : kv.Key;
                            if (kv.Value.Ok && !double.IsNaN(kv.Value.ThetaRad))
                                lastGoodThetaRad[name] = kv.Value.ThetaRad;
                        }
                    }
                    break;
                case "hello":
                    sequence.Reset(); // a new stream of this hand: its numbering may start over
                    lock (gate) helloJson = line;
                    break;
                case "status":
                    lock (gate) statusJson = line;
                    break;
                default:
                    lock (gate) ignored++; // a message type from a newer exoglove
                    break;
            }
        }
    }

    /// <summary>Drops from the 32-bit wrapping seq, counted as exoglove's host counts them: a number
    /// k ahead of the highest seen adds k - 1. A number behind it (duplicate, reordered, stale) is
    /// skipped: for a pose only the newest sample matters (the host would still use a reordered one,
    /// and does not count it back either). More than 1024 behind: the sender restarted; go on from it.</summary>
    public sealed class SequenceCounter
    {
        const uint RestartAfter = 1024;
        bool any;
        uint highest;

        public void Reset() { any = false; }

        /// <summary>True when the sample is to be used; missing = numbers skipped before it.</summary>
        public bool Observe(uint seq, out long missing)
        {
            missing = 0;
            if (!any)
            {
                any = true;
                highest = seq;
                return true;
            }
            uint ahead = unchecked(seq - highest);
            if (ahead != 0 && ahead < 0x80000000u)
            {
                missing = ahead - 1;
                highest = seq;
                return true;
            }
            uint behind = unchecked(highest - seq);
            if (behind <= RestartAfter) return false;
            highest = seq;
            return true;
        }
    }

    /// <summary>The exoglove schema read out of MiniJson's values.</summary>
    public static class ExogloveJson
    {
        /// <summary>Parses one "sample" line (convenience for tests and tools).</summary>
        public static bool TryParseSample(string line, out ExogloveSample sample)
        {
            sample = null;
            object root;
            var msg = MiniJson.TryParse(line, out root) ? root as Dictionary<string, object> : null;
            string type;
            return msg != null && TryGetString(msg, "type", out type) && type == "sample"
                && TryReadSample(msg, out sample);
        }

        /// <summary>Reads a decoded "sample" message; false if a required field is missing or mistyped.</summary>
        public static bool TryReadSample(Dictionary<string, object> msg, out ExogloveSample sample)
        {
            sample = null;
            ulong seq, deviceUs, captureNs = 0, publishNs = 0;
            object joints;
            if (!TryGetUInt64(msg, "seq", out seq) || seq > uint.MaxValue
                || !TryGetUInt64(msg, "device_time_us", out deviceUs)
                || !msg.TryGetValue("joints", out joints) || !(joints is Dictionary<string, object>))
                return false;
            if (msg.ContainsKey("capture_ns") && !TryGetUInt64(msg, "capture_ns", out captureNs)) return false;
            if (msg.ContainsKey("publish_ns") && !TryGetUInt64(msg, "publish_ns", out publishNs)) return false;
            string hand;
            var s = new ExogloveSample
            {
                Hand = TryGetString(msg, "hand", out hand) ? hand : null,
                Seq = (uint)seq,
                DeviceTimeUs = deviceUs,
                CaptureNs = captureNs,
                PublishNs = publishNs,
            };
            foreach (var kv in (Dictionary<string, object>)joints)
            {
                var j = kv.Value as Dictionary<string, object>;
                if (j == null) return false;
                object ok;
                double theta = Number(j, "theta_rad");
                s.Joints[kv.Key] = new JointValue
                {
                    ThetaRad = theta,
                    AlphaRad = Number(j, "alpha_rad"),
                    Ok = j.TryGetValue("ok", out ok) && ok is bool && (bool)ok && !double.IsNaN(theta),
                };
            }
            object forces;
            if (msg.TryGetValue("forces_n", out forces) && forces is List<object>)
            {
                var list = (List<object>)forces;
                s.ForcesN = new double[list.Count];
                for (int i = 0; i < list.Count; i++)
                {
                    var n = list[i] as MiniJson.Number;
                    s.ForcesN[i] = n != null ? n.ToDouble() : double.NaN;
                }
            }
            object skeleton;
            if (msg.TryGetValue("skeleton", out skeleton) && !TryReadSkeleton(skeleton as Dictionary<string, object>, s))
                return false;
            sample = s;
            return true;
        }

        /// <summary>Reads a sample's "skeleton" object into s; false if it does not fit the schema.</summary>
        public static bool TryReadSkeleton(Dictionary<string, object> sk, ExogloveSample s)
        {
            object joints;
            if (sk == null || !sk.TryGetValue("joints", out joints) || !(joints is List<object>)) return false;
            string hand;
            s.SkeletonHandedness = TryGetString(sk, "handedness", out hand) ? hand : null;
            foreach (var o in (List<object>)joints)
            {
                var j = o as Dictionary<string, object>;
                string name;
                object pos, rot, measured;
                if (j == null || !TryGetString(j, "name", out name)
                    || !j.TryGetValue("position_m", out pos) || !j.TryGetValue("orientation_xyzw", out rot))
                    return false;
                var p = pos as List<object>;
                var q = rot as List<object>;
                if (p == null || q == null || p.Count != 3 || q.Count != 4) return false;
                Func<List<object>, int, double> at = (l, i) =>
                {
                    var n = l[i] as MiniJson.Number;
                    return n != null ? n.ToDouble() : double.NaN;
                };
                s.Skeleton[name] = new XrJointPose
                {
                    X = at(p, 0), Y = at(p, 1), Z = at(p, 2),
                    Qx = at(q, 0), Qy = at(q, 1), Qz = at(q, 2), Qw = at(q, 3),
                    RadiusM = Number(j, "radius_m"),
                    Measured = j.TryGetValue("measured", out measured) && measured is bool && (bool)measured,
                };
            }
            return true;
        }

        /// <summary>A number field as double; NaN when absent, null or not a number.</summary>
        public static double Number(Dictionary<string, object> o, string key)
        {
            object v;
            var n = o.TryGetValue(key, out v) ? v as MiniJson.Number : null;
            return n != null ? n.ToDouble() : double.NaN;
        }

        public static bool TryGetString(Dictionary<string, object> o, string key, out string value)
        {
            object v;
            value = o.TryGetValue(key, out v) ? v as string : null;
            return value != null;
        }

        public static bool TryGetUInt64(Dictionary<string, object> o, string key, out ulong value)
        {
            object v;
            value = 0;
            var n = o.TryGetValue(key, out v) ? v as MiniJson.Number : null;
            return n != null && n.TryToUInt64(out value);
        }
    }

    /// <summary>A small, strict JSON reader (RFC 8259): objects become Dictionary&lt;string, object&gt;,
    /// arrays List&lt;object&gt;, strings string, numbers MiniJson.Number (the text, converted on
    /// demand), true/false bool, null null. Invalid input: TryParse returns false, never throws.</summary>
    public static class MiniJson
    {
        /// <summary>A JSON number, kept as its text so that integers above 2^53 stay exact.</summary>
        public sealed class Number
        {
            public readonly string Text;
            public Number(string text) { Text = text; }
            /// <summary>The value as double; NaN if it does not fit (older runtimes throw on 1e400).</summary>
            public double ToDouble()
            {
                double v;
                return double.TryParse(Text, NumberStyles.Float, CultureInfo.InvariantCulture, out v) ? v : double.NaN;
            }
            public bool TryToUInt64(out ulong v) { return ulong.TryParse(Text, NumberStyles.None, CultureInfo.InvariantCulture, out v); }
            public override string ToString() { return Text; }
        }

        const int MaxDepth = 64;

        public static bool TryParse(string text, out object value)
        {
            value = null;
            if (text == null) return false;
            try
            {
                int i = 0;
                value = ParseValue(text, ref i, 0);
                SkipWhitespace(text, ref i);
                if (i != text.Length) { value = null; return false; }
                return true;
            }
            catch (FormatException) { value = null; return false; }
        }

        static void SkipWhitespace(string s, ref int i)
        {
            while (i < s.Length && (s[i] == ' ' || s[i] == '\t' || s[i] == '\n' || s[i] == '\r')) i++;
        }

        static FormatException Error(string what, int i) { return new FormatException(what + " at " + i); }

        static object ParseValue(string s, ref int i, int depth)
        {
            if (depth > MaxDepth) throw Error("nested too deep", i);
            SkipWhitespace(s, ref i);
            if (i >= s.Length) throw Error("unexpected end", i);
            char c = s[i];
            if (c == '{') return ParseObject(s, ref i, depth);
            if (c == '[') return ParseArray(s, ref i, depth);
            if (c == '"') return ParseString(s, ref i);
            if (c == '-' || (c >= '0' && c <= '9')) return ParseNumber(s, ref i);
            if (Literal(s, ref i, "true")) return true;
            if (Literal(s, ref i, "false")) return false;
            if (Literal(s, ref i, "null")) return null;
            throw Error("unexpected character", i);
        }

        static bool Literal(string s, ref int i, string word)
        {
            if (string.CompareOrdinal(s, i, word, 0, word.Length) != 0) return false;
            i += word.Length;
            return true;
        }

        static Dictionary<string, object> ParseObject(string s, ref int i, int depth)
        {
            var o = new Dictionary<string, object>();
            i++; // {
            SkipWhitespace(s, ref i);
            if (i < s.Length && s[i] == '}') { i++; return o; }
            while (true)
            {
                SkipWhitespace(s, ref i);
                if (i >= s.Length || s[i] != '"') throw Error("expected a key", i);
                string key = ParseString(s, ref i);
                SkipWhitespace(s, ref i);
                if (i >= s.Length || s[i] != ':') throw Error("expected ':'", i);
                i++;
                o[key] = ParseValue(s, ref i, depth + 1);
                SkipWhitespace(s, ref i);
                if (i < s.Length && s[i] == ',') { i++; continue; }
                if (i < s.Length && s[i] == '}') { i++; return o; }
                throw Error("expected ',' or '}'", i);
            }
        }

        static List<object> ParseArray(string s, ref int i, int depth)
        {
            var a = new List<object>();
            i++; // [
            SkipWhitespace(s, ref i);
            if (i < s.Length && s[i] == ']') { i++; return a; }
            while (true)
            {
                a.Add(ParseValue(s, ref i, depth + 1));
                SkipWhitespace(s, ref i);
                if (i < s.Length && s[i] == ',') { i++; continue; }
                if (i < s.Length && s[i] == ']') { i++; return a; }
                throw Error("expected ',' or ']'", i);
            }
        }

        static string ParseString(string s, ref int i)
        {
            var sb = new StringBuilder();
            i++; // opening quote
            while (i < s.Length)
            {
                char c = s[i++];
                if (c == '"') return sb.ToString();
                if (c < ' ') throw Error("control character in string", i - 1);
                if (c != '\\') { sb.Append(c); continue; }
                if (i >= s.Length) break;
                char e = s[i++];
                switch (e)
                {
                    case '"': sb.Append('"'); break;
                    case '\\': sb.Append('\\'); break;
                    case '/': sb.Append('/'); break;
                    case 'b': sb.Append('\b'); break;
                    case 'f': sb.Append('\f'); break;
                    case 'n': sb.Append('\n'); break;
                    case 'r': sb.Append('\r'); break;
                    case 't': sb.Append('\t'); break;
                    case 'u':
                        int code;
                        if (i + 4 > s.Length || !int.TryParse(s.Substring(i, 4), NumberStyles.AllowHexSpecifier,
                                CultureInfo.InvariantCulture, out code))
                            throw Error("bad \\u escape", i);
                        sb.Append((char)code);
                        i += 4;
                        break;
                    default: throw Error("bad escape", i - 1);
                }
            }
            throw Error("unterminated string", i);
        }

        static Number ParseNumber(string s, ref int i)
        {
            int start = i;
            if (s[i] == '-') i++;
            if (i < s.Length && s[i] == '0') i++;
            else if (!Digits(s, ref i)) throw Error("bad number", start);
            if (i < s.Length && s[i] == '.')
            {
                i++;
                if (!Digits(s, ref i)) throw Error("bad fraction", start);
            }
            if (i < s.Length && (s[i] == 'e' || s[i] == 'E'))
            {
                i++;
                if (i < s.Length && (s[i] == '+' || s[i] == '-')) i++;
                if (!Digits(s, ref i)) throw Error("bad exponent", start);
            }
            return new Number(s.Substring(start, i - start));
        }

        static bool Digits(string s, ref int i)
        {
            int start = i;
            while (i < s.Length && s[i] >= '0' && s[i] <= '9') i++;
            return i > start;
        }
    }
}
