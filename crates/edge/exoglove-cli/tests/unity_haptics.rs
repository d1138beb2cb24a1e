//! The Unity haptics component (`examples/clients/unity/ExogloveHaptics.cs`,
//! compiled against its stand-in UnityEngine types by Mono's C# compiler)
//! claims a live `exoglove run --force-feedback`, sends `SendForce` and
//! `SendTorque` commands that the run accepts, and releases the glove when
//! it is disabled.

use std::io::{BufRead, BufReader, Read};
mod mono;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const HARNESS: &str = r#"
using System;
using System.Reflection;
using System.Threading;
using Exoglove;

static class Harness
{
    static void Call(object o, string name)
    {
        o.GetType().GetMethod(name, BindingFlags.Instance | BindingFlags.NonPublic).Invoke(o, null);
    }

    static int Main(string[] args)
    {
        var h = new ExogloveHaptics { host = "127.0.0.1", port = int.Parse(args[0]), token = args[1], clientName = "unity-test" };
        Call(h, "OnEnable");
        // The claim's answer, then forces and torques as a game's physics would send them.
        var deadline = DateTime.UtcNow.AddSeconds(60);
        while (DateTime.UtcNow < deadline && h.Accepted + h.Refused == 0) Thread.Sleep(5);
        for (int i = 0; i < 50; i++)
        {
            h.SendForce("index.pip", 2.5f);
            h.SendTorque("index.mp", 30f);
            Thread.Sleep(20);
        }
        deadline = DateTime.UtcNow.AddSeconds(30);
        while (DateTime.UtcNow < deadline && h.Accepted + h.Refused < 101) Thread.Sleep(5);
        Console.WriteLine("ACCEPTED " + h.Accepted + " REFUSED " + h.Refused);
        // A last force leased for a whole second, then disable: the release
        // frees the glove at once, so another client's claim is accepted
        // long before that lease would have ended.
        h.ttlMs = 1000;
        h.SendForce("index.pip", 2.5f);
        Thread.Sleep(50);
        Call(h, "OnDisable");
        var other = new System.Net.Sockets.UdpClient();
        other.Connect("127.0.0.1", int.Parse(args[0]));
        other.Client.ReceiveTimeout = 10000;
        var claim = System.Text.Encoding.UTF8.GetBytes("{\"op\":\"claim\",\"client\":\"after\",\"token\":\"" + args[1] + "\",\"id\":1}");
        other.Send(claim, claim.Length);
        var from = new System.Net.IPEndPoint(System.Net.IPAddress.Any, 0);
        Console.WriteLine("AFTER " + System.Text.Encoding.UTF8.GetString(other.Receive(ref from)).Trim());
        return 0;
    }
}
"#;

#[test]
#[ignore = "needs Mono's C# compiler (apt-get install -y mono-mcs); run with -- --ignored"]
fn unity_haptics_component_claims_sends_force_and_torque_and_releases() {
    let dir = tempfile::tempdir().unwrap();
    let exe = mono::compile_harness(dir.path(), "ExogloveHaptics.cs", HARNESS);
    let mut run = Command::new(env!("CARGO_BIN_EXE_exoglove"))
        .args(["run", "--device", "sim", "--no-web", "--force-feedback"])
        .args(["--haptics-in", "127.0.0.1:0", "--duration", "300"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The haptics line carries the address and the token; the glove is
    // ready for commands once the startup calibration is done and the
    // device connected.
    let mut err = BufReader::new(run.stderr.take().unwrap());
    let (mut addr, mut token, mut connected) = (String::new(), String::new(), false);
    let t0 = Instant::now();
    let mut line = String::new();
    while !connected || token.is_empty() {
        assert!(t0.elapsed() < Duration::from_secs(300), "no haptics line");
        line.clear();
        if err.read_line(&mut line).unwrap() == 0 {
            let _ = run.kill();
            panic!("the run ended before it was ready");
        }
        if line.starts_with("haptics:") {
            addr = line
                .split("JSON lines on udp ")
                .nth(1)
                .and_then(|r| r.split([',', ';']).next())
                .unwrap()
                .trim()
                .to_owned();
            token = line.rsplit("token ").next().unwrap().trim().to_owned();
        }
        connected |= line.starts_with("device: connected");
    }
    // Keep draining the run's stderr so that it never blocks on a full pipe.
    std::thread::spawn(move || {
        let mut sink = String::new();
        let _ = err.read_to_string(&mut sink);
    });
    let port = addr.rsplit(':').next().unwrap().to_owned();
    let client = Command::new("mono")
        .arg(&exe)
        .args([&port, &token])
        .output()
        .unwrap();
    let _ = run.kill();
    let _ = run.wait();
    let text = String::from_utf8_lossy(&client.stdout);
    assert!(
        client.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&client.stderr)
    );
    let counts: Vec<u64> = text
        .lines()
        .find(|l| l.starts_with("ACCEPTED "))
        .unwrap_or_else(|| panic!("{text}"))
        .split(' ')
        .filter_map(|w| w.parse().ok())
        .collect();
    // The claim and 100 commands, every one accepted; then the release.
    assert_eq!(counts, [101, 0], "{text}");
    let after = text.lines().find(|l| l.starts_with("AFTER ")).unwrap();
    assert!(
        after.contains("\"op\":\"claim\"") && after.contains("\"ok\":true"),
        "the glove was not released: {text}"
    );
}
