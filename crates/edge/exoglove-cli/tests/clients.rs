//! The example clients of `examples/clients/` against the real CLI, on
//! loopback only: the Python UDP JSON-lines and OSC receivers must print
//! exactly what `exoglove replay` and `exoglove run` sent (compared with the
//! recording, value by value), count drops as the host does, skip what they
//! do not know, and stop cleanly on Ctrl-C. The Unity receiver is compiled
//! against stand-in UnityEngine types and run the same way by an ignored
//! test (it needs Mono's C# compiler, which CI does not install).
//!
//! Python 3 is required: a missing `python3` fails these tests (scripts/test
//! already needs it).

mod support;

use exoglove_publish::message::{hello_json, sample_json, status_json};
use exoglove_publish::{HelloMsg, JointInfo, JointValue, SampleMsg, StatusMsg};
use serde_json::Value;
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Read};
use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};
use support::Kill;

/// The joints of the hand-made recording, in name order (the CSV's).
const JOINTS: [&str; 2] = ["index.pip", "thumb.dip"];
/// Rows of the hand-made recording.
const ROWS: usize = 200;
/// Sequence numbers the recording skips (3 after row 99, 1 after row 149).
const DROPS: u64 = 4;
/// The recording's first capture time, ns since the Unix epoch.
const T0_NS: u64 = 1_765_752_000_000_000_000;
/// A process that does not end by itself within this is killed and fails the test.
const DEADLINE: Duration = Duration::from_secs(60);

fn clients_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../examples/clients")
}

/// One row of the hand-made recording.
#[derive(Debug, Clone)]
struct Row {
    seq: u32,
    device_time_us: u64,
    capture_ns: u64,
    theta_rad: [f64; 2],
    alpha_rad: [f64; 2],
    ok: [bool; 2],
    forces_n: [f64; 2],
}

/// 200 rows at 1 ms whose `seq` wraps past `u32::MAX` at row 50 and skips
/// 3 numbers after row 99 and 1 after row 149; thumb.dip is invalid in rows
/// 60..65 (theta 0, as the host writes an invalid reading).
fn rows() -> Vec<Row> {
    let mut seq = u32::MAX - 49;
    (0..ROWS)
        .map(|i| {
            if i == 100 {
                seq = seq.wrapping_add(3);
            }
            if i == 150 {
                seq = seq.wrapping_add(1);
            }
            let x = i as f64;
            let thumb_ok = !(60..65).contains(&i);
            let theta = [
                0.6 + 0.5 * (x * 0.05).sin(),
                if thumb_ok {
                    0.3 + 0.001_234_567 * x
                } else {
                    0.0
                },
            ];
            let row = Row {
                seq,
                device_time_us: 5_000_000 + 1000 * i as u64,
                capture_ns: T0_NS + 1_000_000 * i as u64,
                theta_rad: theta,
                alpha_rad: [1.7 * theta[0] + 0.1, 1.3 * theta[1] + 0.2],
                ok: [true, thumb_ok],
                forces_n: [0.01 * x, 0.5 - 0.003 * x],
            };
            seq = seq.wrapping_add(1);
            row
        })
        .collect()
}

/// Writes `rows` as an `exoglove run --record` CSV (shortest round-trip
/// numbers, as the recorder writes them).
fn write_csv(path: &Path, rows: &[Row]) {
    let mut s = String::from("seq,device_time_us,capture_ns,publish_ns");
    for j in JOINTS {
        s += &format!(",{j}.theta_rad,{j}.alpha_rad,{j}.ok");
    }
    s += ",force0_n,force1_n\n";
    for r in rows {
        s += &format!(
            "{},{},{},{}",
            r.seq,
            r.device_time_us,
            r.capture_ns,
            r.capture_ns + 40_000
        );
        for k in 0..2 {
            s += &format!(
                ",{},{},{}",
                r.theta_rad[k],
                r.alpha_rad[k],
                u8::from(r.ok[k])
            );
        }
        s += &format!(",{},{}\n", r.forces_n[0], r.forces_n[1]);
    }
    std::fs::write(path, s).unwrap();
}

fn hello() -> HelloMsg {
    HelloMsg {
        schema_version: 1,
        software_version: "test".into(),
        device_id: Some("00c0ffee".into()),
        firmware: Some("1.2.3".into()),
        // Description order, not name order: the display follows it.
        joints: ["thumb.dip", "index.pip"]
            .iter()
            .map(|n| JointInfo {
                name: (*n).into(),
                l1_mm: 30.0,
                h_mm: [22.0, 7.0, 25.0, 10.5],
                calibrated: true,
                e_max_deg: Some(0.3),
            })
            .collect(),
        phalanx_mm: BTreeMap::new(),
        handedness: None,
    }
}

fn status() -> StatusMsg {
    StatusMsg {
        connected: true,
        session: 1,
        haptics: None,
        rate_hz: 1000.0,
        drops: 0,
        corrupt_frames: 0,
        latency_p50_us: 50.0,
        latency_p99_us: 700.0,
        latency_max_us: 1900.0,
        reconnects: 0,
        note: None,
        stop_latched: false,
        watchdog_trips: 0,
    }
}

/// A sample of the two joints; `ok[k]` false sends theta 0.
fn sample(seq: u32, theta_rad: [f64; 2], ok: [bool; 2]) -> SampleMsg {
    let joints = JOINTS
        .iter()
        .enumerate()
        .map(|(k, j)| {
            let v = JointValue {
                theta_rad: if ok[k] { theta_rad[k] } else { 0.0 },
                alpha_rad: 1.0,
                ok: ok[k],
            };
            ((*j).to_owned(), v)
        })
        .collect();
    SampleMsg {
        seq,
        session: 1,
        device_time_us: 1000,
        capture_ns: T0_NS - 1_000_000,
        publish_ns: T0_NS - 900_000,
        joints,
        forces_n: vec![0.25, 0.5],
        force: None,
    }
}

fn send(to: u16, datagram: &[u8]) {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    s.send_to(datagram, ("127.0.0.1", to)).unwrap();
}

/// A minimal OSC message with one int32 argument (for an address the
/// clients do not know).
fn osc_int_message(address: &str, value: i32) -> Vec<u8> {
    fn padded(s: &str) -> Vec<u8> {
        let mut b = s.as_bytes().to_vec();
        b.push(0);
        while !b.len().is_multiple_of(4) {
            b.push(0);
        }
        b
    }
    let mut m = padded(address);
    m.extend(padded(",i"));
    m.extend(value.to_be_bytes());
    m
}

/// Fails the test with a clear message when `python3` cannot run.
fn python3() -> Command {
    let ok = Command::new("python3")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        ok,
        "python3 is needed to test examples/clients/python (install it: apt-get install -y python3)"
    );
    let mut cmd = Command::new("python3");
    // exoglove_osc.py imports exoglove_udp.py: leave no __pycache__ in the source tree.
    cmd.env("PYTHONDONTWRITEBYTECODE", "1");
    cmd
}

/// A running client: its port, its stdout lines (as they come) and stderr.
struct Client {
    child: Kill,
    port: u16,
    stdout: mpsc::Receiver<String>,
    stderr: std::thread::JoinHandle<String>,
}

/// Starts a client that prints `... listening on ... HOST:PORT` on its
/// first stderr line once its socket is bound, and returns when it has.
fn start_client(mut cmd: Command) -> Client {
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut first = String::new();
    err.read_line(&mut first).unwrap();
    let port = first
        .trim()
        .rsplit(':')
        .next()
        .and_then(|p| p.parse::<u16>().ok())
        .filter(|_| first.contains("listening"));
    let Some(port) = port else {
        let mut rest = String::new();
        let _ = err.read_to_string(&mut rest);
        let _ = child.kill();
        panic!("the client did not start listening: {first}{rest}");
    };
    let (tx, stdout) = mpsc::channel();
    let out = BufReader::new(child.stdout.take().unwrap());
    std::thread::spawn(move || {
        for line in out.lines() {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let stderr = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err.read_to_string(&mut s);
        s
    });
    Client {
        child: Kill(child),
        port,
        stdout,
        stderr,
    }
}

/// A Python client `examples/clients/python/SCRIPT` on a free port, `--json`,
/// stopping after `count` samples.
fn start_python(script: &str, count: usize) -> Client {
    let mut cmd = python3();
    cmd.arg(clients_dir().join("python").join(script)).args([
        "--port",
        "0",
        "--json",
        "--timeout",
        "30",
        "--count",
        &count.to_string(),
    ]);
    start_client(cmd)
}

impl Client {
    /// The next stdout line, if one comes within `within`.
    fn line(&self, within: Duration) -> Option<String> {
        self.stdout.recv_timeout(within).ok()
    }

    /// Waits for the client to end by itself (killed after [`DEADLINE`]);
    /// returns its status, stdout lines and stderr.
    fn finish(mut self) -> (ExitStatus, Vec<String>, String) {
        let t = Instant::now();
        let status = loop {
            if let Some(s) = self.child.0.try_wait().unwrap() {
                break s;
            }
            assert!(t.elapsed() < DEADLINE, "the client did not stop by itself");
            std::thread::sleep(Duration::from_millis(20));
        };
        let mut lines = Vec::new();
        while let Ok(l) = self.stdout.recv_timeout(Duration::from_secs(5)) {
            lines.push(l);
        }
        (status, lines, self.stderr.join().unwrap())
    }

    /// [`Client::finish`] for a `--json` client that must succeed: its
    /// samples by seq and its summary.
    fn json(self) -> (BTreeMap<u32, Value>, Value, Vec<Value>) {
        let (status, lines, stderr) = self.finish();
        assert!(status.success(), "client failed ({status}): {stderr}");
        assert!(!stderr.contains("Traceback"), "{stderr}");
        let mut samples = BTreeMap::new();
        let mut summary = None;
        let mut other = Vec::new();
        for l in &lines {
            let v: Value = serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}"));
            match v["type"].as_str() {
                Some("sample") => {
                    let seq = u32::try_from(v["seq"].as_u64().unwrap()).unwrap();
                    assert!(samples.insert(seq, v).is_none(), "seq {seq} printed twice");
                }
                Some("summary") => summary = Some(v),
                _ => other.push(v),
            }
        }
        (samples, summary.expect("a summary line"), other)
    }
}

/// Runs `exoglove ARGS` to its end (killed after [`DEADLINE`]) and asserts
/// that it succeeded.
fn run_exoglove(args: &[&str]) {
    let mut child = Kill(
        support::command()
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let t = Instant::now();
    let status = loop {
        if let Some(s) = child.0.try_wait().unwrap() {
            break s;
        }
        assert!(t.elapsed() < DEADLINE, "exoglove {args:?} did not stop");
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut err = String::new();
    let _ = child.0.stderr.take().unwrap().read_to_string(&mut err);
    assert!(status.success(), "exoglove {args:?}: {err}");
}

fn f32_of(x: f64) -> f64 {
    // What OSC carries: float32.
    #[allow(clippy::cast_possible_truncation)]
    let f = x as f32;
    f64::from(f)
}

#[test]
fn python_clients_print_exactly_what_replay_sends() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("hand-made.csv");
    let rows = rows();
    write_csv(&csv, &rows);

    // One extra sample is sent by hand just before the replay (seq one
    // below the first row, so in order with it) with fields this client
    // version does not know: a newer exoglove's sample must still be read.
    let udp = start_python("exoglove_udp.py", ROWS + 1);
    let osc = start_python("exoglove_osc.py", ROWS);
    let extra_seq = rows[0].seq.wrapping_sub(1);
    let mut extra: Value =
        serde_json::from_str(&sample_json(&sample(extra_seq, [0.1, 0.2], [true, true]))).unwrap();
    extra["future_field"] = serde_json::json!({"x": [1, 2]});
    extra["joints"]["index.pip"]["confidence"] = serde_json::json!(0.9);
    for datagram in [
        format!("{}\n", hello_json(&hello())).into_bytes(),
        format!("{}\n", status_json(&status())).into_bytes(),
        b"{\"type\":\"calibration_progress\",\"joint\":\"index.pip\"}\n".to_vec(),
        b"not json \xff\n".to_vec(),
        b"{\"type\":\"sample\",\"seq\":5}\n".to_vec(),
        format!("{extra}\n").into_bytes(),
    ] {
        send(udp.port, &datagram);
    }
    send(osc.port, &osc_int_message("/exoglove/future/thing", 7));
    send(osc.port, b"not osc");

    let csv_s = csv.to_str().unwrap();
    let udp_to = format!("127.0.0.1:{}", udp.port);
    let osc_to = format!("127.0.0.1:{}", osc.port);
    run_exoglove(&["replay", csv_s, "--udp-out", &udp_to, "--osc", &osc_to]);

    // --- UDP JSON lines: float64 on the wire, so bit-for-bit equal.
    let (samples, summary, other) = udp.json();
    assert_eq!(samples.len(), ROWS + 1, "{summary}");
    assert_eq!(samples[&extra_seq]["theta_rad"]["index.pip"], 0.1);
    for r in &rows {
        let s = &samples[&r.seq];
        assert_eq!(s["device_time_us"].as_u64(), Some(r.device_time_us));
        assert_eq!(s["capture_ns"].as_u64(), Some(r.capture_ns));
        for (k, j) in JOINTS.iter().enumerate() {
            assert_eq!(s["ok"][j].as_bool(), Some(r.ok[k]), "seq {} {j}", r.seq);
            assert_eq!(
                s["theta_rad"][j].as_f64().map(f64::to_bits),
                Some(r.theta_rad[k].to_bits()),
                "seq {} {j}",
                r.seq
            );
        }
        let forces: Vec<f64> = serde_json::from_value(s["forces_n"].clone()).unwrap();
        assert_eq!(forces, r.forces_n.to_vec());
    }
    assert_eq!(summary["drops"], DROPS, "{summary}");
    assert_eq!(summary["gaps"], 2, "{summary}");
    assert_eq!(summary["duplicates"], 0, "{summary}");
    assert_eq!(summary["hello"], true, "{summary}");
    assert_eq!(summary["status"], true, "{summary}");
    assert_eq!(
        summary["malformed"], 2,
        "not JSON, sample without fields: {summary}"
    );
    assert_eq!(
        summary["ignored"],
        serde_json::json!({"calibration_progress": 1}),
        "{summary}"
    );
    let hello_line = other.iter().find(|v| v["type"] == "hello").unwrap();
    assert_eq!(
        hello_line["joints"],
        serde_json::json!(["thumb.dip", "index.pip"])
    );
    assert!(
        other
            .iter()
            .any(|v| v["type"] == "status" && v["rate_hz"] == 1000.0)
    );

    // --- OSC: float32 on the wire; no theta for an invalid joint.
    let (samples, summary, _) = osc.json();
    assert_eq!(samples.len(), ROWS, "{summary}");
    for r in &rows {
        let s = &samples[&r.seq];
        assert_eq!(s["device_time_us"].as_u64(), Some(r.device_time_us));
        assert_eq!(s["capture_ns"].as_u64(), Some(r.capture_ns));
        // The bundle's NTP time tag is the capture time (to within its resolution and rounding).
        let tag = s["timetag_ns"].as_u64().unwrap();
        assert!(
            tag.abs_diff(r.capture_ns) <= 1000,
            "time tag {tag} vs {}",
            r.capture_ns
        );
        for (k, j) in JOINTS.iter().enumerate() {
            assert_eq!(s["ok"][j].as_bool(), Some(r.ok[k]), "seq {} {j}", r.seq);
            let theta = s["theta_rad"][j].as_f64();
            if r.ok[k] {
                assert_eq!(theta, Some(f32_of(r.theta_rad[k])), "seq {} {j}", r.seq);
            } else {
                assert_eq!(
                    theta, None,
                    "an invalid joint sends no theta: seq {}",
                    r.seq
                );
            }
            assert_eq!(s["alpha_rad"][j].as_f64(), Some(f32_of(r.alpha_rad[k])));
        }
        let forces: Vec<f64> = serde_json::from_value(s["forces_n"].clone()).unwrap();
        assert_eq!(forces, r.forces_n.map(f32_of).to_vec());
    }
    assert_eq!(summary["drops"], DROPS, "{summary}");
    assert_eq!(summary["malformed"], 1, "{summary}");
    assert_eq!(
        summary["ignored"],
        serde_json::json!({"/exoglove/future/thing": 1}),
        "{summary}"
    );
}

#[test]
fn python_clients_follow_the_live_pipeline() {
    // The real pipeline (8 joints, 1 kHz, simulated glove calibrated first),
    // recorded and streamed at once: what the clients print must be what
    // was recorded, sample by sample.
    const COUNT: usize = 300;
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("live.csv");
    let udp = start_python("exoglove_udp.py", COUNT);
    let osc = start_python("exoglove_osc.py", COUNT);
    let udp_to = format!("127.0.0.1:{}", udp.port);
    let osc_to = format!("127.0.0.1:{}", osc.port);
    // No --duration: the run goes on until both clients have their samples
    // (however long a loaded machine takes), then stops on SIGINT as a user's
    // Ctrl-C stops it.
    let mut run = Kill(
        support::command()
            .args([
                "run",
                "--device",
                "sim",
                "--no-web",
                "-q",
                "--record",
                csv.to_str().unwrap(),
                "--udp-out",
                &udp_to,
                "--osc",
                &osc_to,
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let received = [("udp", udp.json(), false), ("osc", osc.json(), true)];
    let killed = Command::new("kill")
        .args(["-INT", &run.0.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let t = Instant::now();
    let status = loop {
        if let Some(s) = run.0.try_wait().unwrap() {
            break s;
        }
        assert!(
            t.elapsed() < DEADLINE,
            "exoglove run did not stop on SIGINT"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut err = String::new();
    let _ = run.0.stderr.take().unwrap().read_to_string(&mut err);
    assert!(status.success(), "exoglove run: {err}");
    let rec = exoglove_publish::read_recording(&csv).unwrap();
    assert_eq!(rec.joints.len(), 8, "{:?}", rec.joints);
    let by_seq: BTreeMap<u32, &SampleMsg> = rec.samples.iter().map(|s| (s.seq, s)).collect();

    for (name, (samples, summary, _), float32) in received {
        assert_eq!(samples.len(), COUNT, "{name}: {summary}");
        for (seq, s) in &samples {
            let want = by_seq
                .get(seq)
                .unwrap_or_else(|| panic!("{name}: seq {seq} is not in the recording"));
            for (j, v) in &want.joints {
                assert_eq!(s["ok"][j].as_bool(), Some(v.ok), "{name} seq {seq} {j}");
                if v.ok {
                    let theta = if float32 {
                        f32_of(v.theta_rad)
                    } else {
                        v.theta_rad
                    };
                    assert_eq!(
                        s["theta_rad"][j].as_f64(),
                        Some(theta),
                        "{name} seq {seq} {j}"
                    );
                }
            }
        }
        // Drops are the numbers missing between the first and last seq seen.
        let (first, last) = (
            *samples.keys().next().unwrap(),
            *samples.keys().last().unwrap(),
        );
        let span = u64::from(last - first) + 1;
        assert_eq!(
            summary["drops"].as_u64(),
            Some(span - COUNT as u64),
            "{name}: {summary}"
        );
    }
}

#[test]
fn python_udp_client_prints_degrees_and_stops_on_ctrl_c() {
    let mut cmd = python3();
    cmd.arg(clients_dir().join("python/exoglove_udp.py"))
        .args(["--port", "0", "--timeout", "30"]);
    let client = start_client(cmd);
    send(client.port, hello_json(&hello()).as_bytes());
    let theta = [std::f64::consts::FRAC_PI_6, 1.0];
    send(
        client.port,
        sample_json(&sample(7, theta, [true, false])).as_bytes(),
    );
    let mut lines = Vec::new();
    let t = Instant::now();
    while !lines.iter().any(|l: &String| l.starts_with("seq")) {
        assert!(t.elapsed() < DEADLINE, "no sample line: {lines:?}");
        if let Some(l) = client.line(Duration::from_millis(200)) {
            lines.push(l);
        }
    }
    let line = lines.iter().find(|l| l.starts_with("seq")).unwrap();
    // Degrees at the display edge (pi/6 rad = 30.0 deg), the invalid joint as
    // "--", joints in the hello's description order, forces in N.
    assert!(line.contains("index.pip   30.0"), "{line}");
    assert!(line.contains("thumb.dip     --"), "{line}");
    assert!(line.find("thumb.dip") < line.find("index.pip"), "{line}");
    assert!(line.contains("forces 0.25 0.50 N"), "{line}");
    assert!(lines.iter().any(|l| l.starts_with("hello: exoglove test")));

    let pid = client.child.0.id().to_string();
    let killed = Command::new("kill").args(["-INT", &pid]).status().unwrap();
    assert!(killed.success());
    let (status, _, stderr) = client.finish();
    assert_eq!(status.code(), Some(0), "{stderr}");
    assert!(!stderr.contains("Traceback"), "{stderr}");
    assert!(
        stderr.contains("interrupted: 1 samples, 0 drops"),
        "{stderr}"
    );
}

/// The C# harness: drives the receiver outside Unity and prints what it saw.
const UNITY_HARNESS: &str = r#"
using System;
using System.Globalization;
using System.Threading;
using Exoglove;
using UnityEngine;

static class Harness
{
    static int Main(string[] args)
    {
        long count = long.Parse(args[0], CultureInfo.InvariantCulture);
        var rx = new ExogloveUdpReceiver { listenAddress = "127.0.0.1", port = 0 };
        var bone = new Transform();
        rx.bones.Add(new JointBone { joint = "index.pip", bone = bone, axis = new Vector3(0f, 0f, 2f) });
        rx.StartReceiver();
        Console.Error.WriteLine("listening on udp 127.0.0.1:" + rx.BoundPort);
        var deadline = DateTime.UtcNow.AddSeconds(30);
        uint last = 0;
        bool any = false;
        while (rx.SampleCount < count && DateTime.UtcNow < deadline)
        {
            ExogloveSample s;
            if (rx.TryGetLatest(out s) && (!any || s.Seq != last))
            {
                any = true;
                last = s.Seq;
                foreach (var kv in s.Joints)
                    Console.WriteLine("S {0} {1} {2} {3}", s.Seq, kv.Key,
                        kv.Value.ThetaRad.ToString("R", CultureInfo.InvariantCulture), kv.Value.Ok ? 1 : 0);
            }
            Thread.Sleep(1);
        }
        rx.ApplyPose();
        var q = bone.localRotation;
        Console.WriteLine("BONE {0} {1} {2} {3}", q.x.ToString("R", CultureInfo.InvariantCulture),
            q.y.ToString("R", CultureInfo.InvariantCulture), q.z.ToString("R", CultureInfo.InvariantCulture),
            q.w.ToString("R", CultureInfo.InvariantCulture));
        Console.WriteLine("END {0} {1} {2} {3} {4} {5}", rx.SampleCount, rx.Drops, rx.Malformed, rx.Ignored,
            rx.LastHelloJson != null ? 1 : 0, rx.LastStatusJson != null ? 1 : 0);
        rx.StopReceiver();
        return 0;
    }
}
"#;

#[test]
#[ignore = "needs Mono's C# compiler (apt-get install -y mono-mcs); run with -- --ignored"]
fn unity_receiver_compiles_and_follows_a_replay() {
    let have = |tool: &str| {
        Command::new(tool)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    };
    assert!(
        have("mcs") && have("mono"),
        "mcs and mono are needed: apt-get install -y mono-mcs"
    );
    let dir = tempfile::tempdir().unwrap();
    let harness = dir.path().join("Harness.cs");
    std::fs::write(&harness, UNITY_HARNESS).unwrap();
    let exe = dir.path().join("harness.exe");
    let unity = clients_dir().join("unity");
    let out = Command::new("mcs")
        .args(["-nologo", "-warnaserror+", "-warn:4"])
        .arg(format!("-out:{}", exe.display()))
        .arg(unity.join("ExogloveUdpReceiver.cs"))
        .arg(unity.join("test-stubs/UnityStubs.cs"))
        .arg(&harness)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "mcs: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );

    let csv = dir.path().join("hand-made.csv");
    let rows = rows();
    write_csv(&csv, &rows);
    let mut cmd = Command::new("mono");
    cmd.arg(&exe).arg(ROWS.to_string());
    let client = start_client(cmd);
    for datagram in [
        hello_json(&hello()).into_bytes(),
        status_json(&status()).into_bytes(),
        b"{\"type\":\"calibration_progress\"}".to_vec(),
        b"not json \xff".to_vec(),
        b"{\"type\":\"sample\",\"seq\":5}".to_vec(),
    ] {
        send(client.port, &datagram);
    }
    let to = format!("127.0.0.1:{}", client.port);
    run_exoglove(&["replay", csv.to_str().unwrap(), "--udp-out", &to]);
    let (status, lines, stderr) = client.finish();
    assert!(status.success(), "{stderr}");

    let by_seq: BTreeMap<u32, &Row> = rows.iter().map(|r| (r.seq, r)).collect();
    let mut seen = 0;
    for l in lines.iter().filter(|l| l.starts_with("S ")) {
        let f: Vec<&str> = l.split(' ').collect();
        let r = by_seq[&f[1].parse::<u32>().unwrap()];
        let k = JOINTS.iter().position(|j| *j == f[2]).unwrap();
        let theta: f64 = f[3].parse().unwrap();
        // Mono's double.Parse is not guaranteed correctly rounded: 1e-12 rad.
        assert!((theta - r.theta_rad[k]).abs() <= 1e-12, "{l} vs {r:?}");
        assert_eq!(f[4] == "1", r.ok[k], "{l}");
        seen += 1;
    }
    assert!(seen >= 2, "the harness saw no samples: {lines:?}");
    let end = lines.iter().find(|l| l.starts_with("END ")).unwrap();
    assert_eq!(*end, format!("END {ROWS} {DROPS} 2 1 1 1"), "{lines:?}");
    // The bone: the last index.pip theta about the (normalised) z axis.
    let bone = lines.iter().find(|l| l.starts_with("BONE ")).unwrap();
    let q: Vec<f64> = bone[5..].split(' ').map(|x| x.parse().unwrap()).collect();
    let half = rows[ROWS - 1].theta_rad[0] / 2.0;
    let want = [0.0, 0.0, half.sin(), half.cos()];
    for (got, want) in q.iter().zip(want) {
        assert!((got - want).abs() < 1e-5, "{bone} vs {want:?}");
    }
}

/// `exoglove run --device sim --skeleton openxr` streaming to `udp_port`
/// and `osc_port` while `wait` collects what the clients print; then
/// stopped as a user's Ctrl-C stops it.
fn skeleton_run<T>(udp_port: u16, osc_port: u16, wait: impl FnOnce() -> T) -> T {
    let mut run = Kill(
        support::command()
            .args(["run", "--device", "sim", "--no-web", "-q"])
            .args(["--skeleton", "openxr"])
            .args(["--udp-out", &format!("127.0.0.1:{udp_port}")])
            .args(["--osc", &format!("127.0.0.1:{osc_port}")])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let got = wait();
    let _ = Command::new("kill")
        .args(["-INT", &run.0.id().to_string()])
        .status();
    let t = Instant::now();
    while run.0.try_wait().unwrap().is_none() {
        assert!(
            t.elapsed() < DEADLINE,
            "exoglove run did not stop on SIGINT"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    got
}

/// A Python client as [`start_python`], printing for a person (no `--json`).
fn start_python_text(script: &str, count: usize) -> Client {
    let mut cmd = python3();
    cmd.arg(clients_dir().join("python").join(script)).args([
        "--port",
        "0",
        "--timeout",
        "30",
        "--count",
        &count.to_string(),
    ]);
    start_client(cmd)
}

#[test]
fn python_clients_print_the_fingertips_of_the_skeleton() {
    const COUNT: usize = 200;
    const FINGERS: [&str; 5] = ["thumb", "index", "middle", "ring", "little"];
    // --json: every sample's five fingertips, the same over UDP (float64)
    // and OSC (float32), in hand space (within 0.3 m of the wrist).
    let udp = start_python("exoglove_udp.py", COUNT);
    let osc = start_python("exoglove_osc.py", COUNT);
    let (udp_port, osc_port) = (udp.port, osc.port);
    let ((udp, _, _), (osc, _, _)) = skeleton_run(udp_port, osc_port, || (udp.json(), osc.json()));
    assert_eq!(udp.len(), COUNT);
    assert_eq!(osc.len(), COUNT);
    let tip = |s: &Value, f: &str| -> [f64; 3] {
        let p = s["fingertips_m"][f]
            .as_array()
            .unwrap_or_else(|| panic!("no {f} tip in {s}"));
        [0, 1, 2].map(|i| p[i].as_f64().unwrap())
    };
    let mut both = 0;
    let mut index_tips = Vec::new();
    for (seq, u) in &udp {
        for f in FINGERS {
            let p = tip(u, f);
            assert!(
                p.iter().all(|v| v.is_finite()) && p.iter().map(|v| v * v).sum::<f64>() < 0.09,
                "seq {seq} {f}: {p:?}"
            );
        }
        index_tips.push(tip(u, "index"));
        if let Some(o) = osc.get(seq) {
            both += 1;
            for f in FINGERS {
                let (a, b) = (tip(u, f), tip(o, f));
                for i in 0..3 {
                    assert_eq!(
                        b[i].to_bits(),
                        f32_of(a[i]).to_bits(),
                        "seq {seq} {f}[{i}]: udp {a:?} osc {b:?}"
                    );
                }
            }
        }
    }
    assert!(both > COUNT / 2, "only {both} samples reached both clients");
    // The open-close script moves the fingers: the index tip moves.
    let (lo, hi) = index_tips.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
        (lo.min(p[1]), hi.max(p[1]))
    });
    assert!(hi > lo, "the index tip never moved: {index_tips:?}");
    // For a person: each sample's line ends with the five tips in mm.
    let udp = start_python_text("exoglove_udp.py", COUNT);
    let osc = start_python_text("exoglove_osc.py", COUNT);
    let (udp_port, osc_port) = (udp.port, osc.port);
    let (udp, osc) = skeleton_run(udp_port, osc_port, || (udp.finish(), osc.finish()));
    for (name, (status, lines, stderr)) in [("udp", udp), ("osc", osc)] {
        assert!(status.success(), "{name}: {stderr}");
        let samples: Vec<&String> = lines.iter().filter(|l| l.starts_with("seq ")).collect();
        assert_eq!(samples.len(), COUNT, "{name}: {lines:?}");
        for l in samples {
            let tips = l
                .split("  tips ")
                .nth(1)
                .unwrap_or_else(|| panic!("{name}: no tips in {l}"));
            assert!(tips.ends_with(" mm"), "{name}: {l}");
            for f in FINGERS {
                let xyz = tips
                    .split(&format!("{f} ("))
                    .nth(1)
                    .and_then(|r| r.split(')').next())
                    .unwrap_or_else(|| panic!("{name}: no {f} tip in {l}"));
                let v: Vec<f64> = xyz.split(' ').map(|x| x.parse().unwrap()).collect();
                assert!(
                    v.len() == 3 && v.iter().all(|x| x.abs() < 300.0),
                    "{name} {f}: {xyz} in {l}"
                );
            }
        }
    }
}
