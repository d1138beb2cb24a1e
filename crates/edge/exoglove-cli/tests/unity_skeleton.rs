//! The Unity receiver (compiled against its stand-in UnityEngine types by
//! Mono's C# compiler) drives a rig from the OpenXR poses of a live
//! `exoglove run --skeleton openxr`.

use std::io::{BufRead, BufReader, Read};
mod mono;
use std::process::{Command, Stdio};

const HARNESS: &str = r#"
using System;
using System.Globalization;
using System.Threading;
using Exoglove;
using UnityEngine;

static class Harness
{
    static string R(double v) { return v.ToString("R", CultureInfo.InvariantCulture); }

    static int Main(string[] args)
    {
        var rx = new ExogloveUdpReceiver { listenAddress = "127.0.0.1", port = 0 };
        var tip = new Transform();
        var proximal = new Transform();
        rx.xrBones.Add(new XrBone { joint = "index_tip", bone = tip });
        rx.xrBones.Add(new XrBone { joint = "index_proximal", bone = proximal });
        rx.StartReceiver();
        Console.Error.WriteLine("listening on udp 127.0.0.1:" + rx.BoundPort);
        var deadline = DateTime.UtcNow.AddSeconds(120);
        ExogloveSample s = null;
        while (DateTime.UtcNow < deadline && !(rx.TryGetLatest(out s) && s.Skeleton.Count == 26))
            Thread.Sleep(5);
        if (s == null || s.Skeleton.Count != 26) { Console.WriteLine("NONE"); return 1; }
        // Stopped first, so no newer sample arrives between ApplyPose and the read below.
        rx.StopReceiver();
        rx.ApplyPose();
        // ApplyPose read the newest sample; print that one's pose and the rig's.
        rx.TryGetLatest(out s);
        var p = s.Skeleton["index_tip"];
        Console.WriteLine("XR {0} {1} {2} {3} {4} {5} {6} {7}", R(p.X), R(p.Y), R(p.Z), R(p.Qx), R(p.Qy), R(p.Qz), R(p.Qw), s.SkeletonHandedness);
        Console.WriteLine("RIG {0} {1} {2} {3} {4} {5} {6}", R(tip.localPosition.x), R(tip.localPosition.y), R(tip.localPosition.z),
            R(tip.localRotation.x), R(tip.localRotation.y), R(tip.localRotation.z), R(tip.localRotation.w));
        return 0;
    }
}
"#;

#[test]
#[ignore = "needs Mono's C# compiler (apt-get install -y mono-mcs); run with -- --ignored"]
fn unity_receiver_drives_a_rig_from_the_openxr_poses_of_a_live_run() {
    let dir = tempfile::tempdir().unwrap();
    let exe = mono::compile_harness(dir.path(), "ExogloveUdpReceiver.cs", HARNESS);
    let mut client = Command::new("mono")
        .arg(&exe)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(client.stderr.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    let port = first.trim().rsplit(':').next().unwrap().to_owned();
    let mut run = Command::new(env!("CARGO_BIN_EXE_exoglove"))
        .args([
            "run",
            "--device",
            "sim",
            "--no-web",
            "-q",
            "--duration",
            "60",
            "--skeleton",
            "openxr",
        ])
        .args(["--udp-out", &format!("127.0.0.1:{port}")])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let status = client.wait().unwrap();
    let _ = run.kill();
    let _ = run.wait();
    let mut text = String::new();
    client
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut text)
        .unwrap();
    assert!(status.success(), "{text}");
    let line = |tag: &str| -> Vec<String> {
        text.lines()
            .find(|l| l.starts_with(tag))
            .unwrap_or_else(|| panic!("no {tag} in {text}"))
            .split(' ')
            .skip(1)
            .map(str::to_owned)
            .collect()
    };
    let xr = line("XR ");
    let rig = line("RIG ");
    assert_eq!(xr[7], "right");
    let f = |v: &str| v.parse::<f64>().unwrap();
    // Right-handed OpenXR to left-handed Unity: z and the quaternion's x, y flip.
    let want = [
        f(&xr[0]),
        f(&xr[1]),
        -f(&xr[2]),
        -f(&xr[3]),
        -f(&xr[4]),
        f(&xr[5]),
        f(&xr[6]),
    ];
    for (k, (got, want)) in rig.iter().map(|v| f(v)).zip(want).enumerate() {
        assert!(
            (got - want).abs() < 1e-6,
            "component {k}: {got} vs {want}: {text}"
        );
    }
    // The fingertip is forward of the wrist: -Z in OpenXR, +z in Unity.
    assert!(f(&rig[2]) > 0.05, "{text}");
}
