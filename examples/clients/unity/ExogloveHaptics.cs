// ExogloveHaptics.cs: the SendForce path of a Unity application, exoglove's haptics commands as
// JSON lines over UDP (docs/haptics.md has every message).
//
//     exoglove run --device sim --force-feedback --udp-out 127.0.0.1:9001 --haptics-in 127.0.0.1:9010
//
// Drop this file into Assets/ next to ExogloveUdpReceiver.cs, add the component to a GameObject, set
// the token (printed by exoglove run, and in its run file run-PORT.json, key "token"), and call
// SendForce("index.pip", 3f) from your physics every frame the finger should feel something. Each
// command is a lease (ttlMs, default 100 ms): stop calling and the force ends by itself; the
// component releases the glove when it is disabled or the application quits.
//
// Compiled by Mono against stand-in UnityEngine types (test-stubs/) and run against a live simulated
// glove by the test command (crates/edge/exoglove-cli/tests/unity_haptics.rs); not tested inside Unity.
//
// Threading: sends go out from the caller's thread (UdpClient.Send does not block on a local
// socket); a background thread reads the answers and keeps the latest one and counters under a lock.

using System;
using System.Globalization;
using System.Net.Sockets;
using System.Text;
using System.Threading;
using UnityEngine;

namespace Exoglove
{
    /// <summary>Sends haptics commands to exoglove run's --haptics-in and reads its answers.</summary>
    public class ExogloveHaptics : MonoBehaviour
    {
        [Tooltip("exoglove run's --haptics-in host")]
        public string host = "127.0.0.1";

        [Tooltip("exoglove run's --haptics-in port")]
        public int port = 9010;

        [Tooltip("The run's token (exoglove run prints it; run-PORT.json has it)")]
        public string token = "";

        [Tooltip("The name other clients and the dashboard see")]
        public string clientName = "unity";

        [Tooltip("Lease of each command, ms (1..1000)")]
        public int ttlMs = 100;

        UdpClient udp;
        Thread reader;
        volatile bool running;
        long nextId;
        readonly object gate = new object();
        string lastAnswer = "";
        long accepted, refused;

        /// <summary>The latest answer (one JSON object), for display or logging.</summary>
        public string LastAnswer { get { lock (gate) return lastAnswer; } }
        /// <summary>Answers accepted so far.</summary>
        public long Accepted { get { lock (gate) return accepted; } }
        /// <summary>Answers refused so far (see LastAnswer for a reason).</summary>
        public long Refused { get { lock (gate) return refused; } }

        void OnEnable()
        {
            udp = new UdpClient();
            udp.Connect(host, port);
            running = true;
            reader = new Thread(ReadAnswers) { IsBackground = true, Name = "exoglove-haptics" };
            reader.Start();
            Claim();
        }

        void OnDisable() { Shutdown(); }
        void OnApplicationQuit() { Shutdown(); }

        void Shutdown()
        {
            if (udp == null) return;
            Release();
            running = false;
            udp.Close(); // ends the reader's Receive
            udp = null;
        }

        /// <summary>Claims the glove (sent on enable; send again after a "not_holder" answer).</summary>
        public void Claim()
        {
            Send("{\"op\":\"claim\",\"client\":" + Str(clientName) + ",\"ttl_ms\":1000");
        }

        /// <summary>Releases the glove: every joint this client commanded returns to idle at once.</summary>
        public void Release()
        {
            Send("{\"op\":\"release\"");
        }

        /// <summary>Tendon force set-point on joint (finger.joint, e.g. index.pip), N, at least 0.</summary>
        public void SendForce(string joint, float forceN)
        {
            if (float.IsNaN(forceN) || float.IsInfinity(forceN) || forceN < 0f) forceN = 0f;
            Send("{\"op\":\"force\",\"joint\":" + Str(joint) + ",\"force_n\":" + Num(forceN) + Ttl());
        }

        /// <summary>Joint torque resisting flexion, N mm (turned into a tendon force by the host, Eq 5).</summary>
        public void SendTorque(string joint, float torqueNmm)
        {
            if (float.IsNaN(torqueNmm) || float.IsInfinity(torqueNmm) || torqueNmm < 0f) torqueNmm = 0f;
            Send("{\"op\":\"torque\",\"joint\":" + Str(joint) + ",\"torque_nmm\":" + Num(torqueNmm) + Ttl());
        }

        /// <summary>Brake lock (true) or release (false) on a joint.</summary>
        public void SendBrake(string joint, bool locked)
        {
            Send("{\"op\":\"brake\",\"joint\":" + Str(joint) + ",\"lock\":" + (locked ? "true" : "false") + Ttl());
        }

        /// <summary>The finger (index, middle, ...) may not flex past maxThetaDeg.</summary>
        public void SendCurlLimit(string finger, float maxThetaDeg)
        {
            Send("{\"op\":\"curl_limit\",\"finger\":" + Str(finger) + ",\"max_theta_deg\":" + Num(maxThetaDeg) + Ttl());
        }

        string Ttl()
        {
            return ",\"ttl_ms\":" + Mathf.Clamp(ttlMs, 1, 1000).ToString(CultureInfo.InvariantCulture);
        }

        // Completes an object begun by the caller with the token and an id, and sends it.
        void Send(string head)
        {
            var u = udp;
            if (u == null) return;
            long id = Interlocked.Increment(ref nextId);
            string line = head + ",\"token\":" + Str(token) + ",\"id\":" + id.ToString(CultureInfo.InvariantCulture) + "}";
            byte[] bytes = Encoding.UTF8.GetBytes(line);
            try { u.Send(bytes, bytes.Length); }
            catch (SocketException) { } // nothing listening yet: the next command tries again
            catch (ObjectDisposedException) { }
        }

        void ReadAnswers()
        {
            while (running)
            {
                try
                {
                    var from = new System.Net.IPEndPoint(System.Net.IPAddress.Any, 0);
                    byte[] data = udp.Receive(ref from);
                    foreach (string line in Encoding.UTF8.GetString(data).Split('\n'))
                    {
                        if (line.Length == 0) continue;
                        bool ok = line.Contains("\"ok\":true");
                        lock (gate)
                        {
                            lastAnswer = line;
                            if (ok) accepted++; else refused++;
                        }
                    }
                }
                catch (SocketException) { if (!running) return; Thread.Sleep(10); }
                catch (ObjectDisposedException) { return; }
                catch (NullReferenceException) { return; }
            }
        }

        static string Num(float x)
        {
            return x.ToString("R", CultureInfo.InvariantCulture);
        }

        // A JSON string literal.
        static string Str(string s)
        {
            var b = new StringBuilder("\"");
            foreach (char c in s ?? "")
            {
                switch (c)
                {
                    case '"': b.Append("\\\""); break;
                    case '\\': b.Append("\\\\"); break;
                    default:
                        if (c < ' ') b.Append("\\u").Append(((int)c).ToString("x4", CultureInfo.InvariantCulture));
                        else b.Append(c);
                        break;
                }
            }
            return b.Append('"').ToString();
        }
    }
}
