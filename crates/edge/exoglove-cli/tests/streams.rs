//! `hello`/`status` on the datagram streams and `--skeleton openxr`, through
//! the real CLI on the simulated glove.

mod support;

use std::io::{BufRead, BufReader};
use std::net::UdpSocket;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use support::{Kill, Lines, command};

/// `exoglove run ARGS`, its stderr lines collected.
fn run(args: &[&str]) -> (Kill, Lines) {
    let mut child = command()
        .arg("run")
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let lines = support::stderr_lines(&mut child);
    (Kill(child), lines)
}

/// Waits (generously: the simulated calibration comes first) for a stderr
/// line starting with `prefix`.
fn wait_for(lines: &Lines, prefix: &str) {
    lines.wait_for(
        Duration::from_secs(120),
        Duration::from_millis(200),
        &format!("no {prefix:?} line"),
        |l| l.starts_with(prefix),
    );
}

fn recv_json(s: &UdpSocket) -> Option<serde_json::Value> {
    let mut buf = vec![0u8; 65_536];
    let n = s.recv(&mut buf).ok()?;
    Some(serde_json::from_slice(&buf[..n]).unwrap())
}

#[test]
fn a_udp_client_started_after_the_stream_began_gets_hello_within_1_5_s() {
    let addr = support::free_udp_addr();
    let (_run, lines) = run(&[
        "--device",
        "sim",
        "--no-web",
        "--duration",
        "60",
        "--udp-out",
        &addr,
    ]);
    // The stream has begun: the pipeline has printed a status line.
    wait_for(&lines, "status:");
    let rx = UdpSocket::bind(&addr).unwrap();
    rx.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let t = Instant::now();
    let mut hello = None;
    let mut samples = 0;
    let mut status = None;
    while t.elapsed() < Duration::from_secs(4) && (hello.is_none() || status.is_none()) {
        let Some(v) = recv_json(&rx) else { continue };
        match v["type"].as_str() {
            Some("hello") if hello.is_none() => hello = Some((t.elapsed(), v)),
            Some("status") if status.is_none() => status = Some(v),
            Some("sample") => samples += 1,
            _ => {}
        }
    }
    let (after, hello) = hello.expect("no hello within 4 s");
    assert!(
        after <= Duration::from_millis(1500),
        "hello after {after:?}"
    );
    assert_eq!(hello["handedness"], "right", "{hello}");
    assert!(
        hello["device_id"].as_str().is_some_and(|s| !s.is_empty()),
        "{hello}"
    );
    assert!(
        hello["joints"].as_array().is_some_and(|j| j.len() == 8),
        "{hello}"
    );
    let status = status.expect("no status within 4 s");
    assert_eq!(status["connected"], true, "{status}");
    assert!(status["drops"].is_u64(), "{status}");
    assert!(samples > 0);
}

#[test]
fn skeleton_openxr_adds_26_joint_poses_to_the_stream_and_the_recording() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("s.csv");
    let (rx, addr) = support::udp_receiver(Duration::from_millis(100));
    let (mut run, lines) = run(&[
        "--device",
        "sim",
        "--no-web",
        "--duration",
        "4",
        "--skeleton",
        "openxr",
        "--udp-out",
        &addr,
        "--record",
        csv.to_str().unwrap(),
    ]);
    wait_for(&lines, "status:");
    let t = Instant::now();
    let mut hello = None;
    let mut sample = None;
    while t.elapsed() < Duration::from_secs(10) && (hello.is_none() || sample.is_none()) {
        let Some(v) = recv_json(&rx) else { continue };
        match v["type"].as_str() {
            Some("hello") => hello = Some(v),
            Some("sample") => sample = Some(v),
            _ => {}
        }
    }
    let (hello, sample) = (hello.expect("hello"), sample.expect("sample"));
    let sk = &sample["skeleton"];
    assert_eq!(sk["space"], "openxr");
    assert_eq!(sk["handedness"], "right");
    let joints = sk["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 26);
    let j = |name: &str| joints.iter().find(|j| j["name"] == name).unwrap();
    let pos = |name: &str| -> Vec<f64> {
        j(name)["position_m"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let dist = |a: &str, b: &str| -> f64 {
        pos(a)
            .iter()
            .zip(pos(b))
            .map(|(x, y)| (x - y).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    // The bones are the calibrated phalanges of the hello.
    let mp_mm = hello["phalanx_mm"]["index"]["mp"].as_f64().unwrap();
    let pip_mm = hello["phalanx_mm"]["index"]["pip"].as_f64().unwrap();
    assert!((dist("index_proximal", "index_intermediate") - mp_mm * 1e-3).abs() < 1e-9);
    assert!((dist("index_intermediate", "index_distal") - pip_mm * 1e-3).abs() < 1e-9);
    assert_eq!(j("index_tip")["measured"], true);
    assert_eq!(j("ring_tip")["measured"], false);
    assert_eq!(j("palm")["measured"], false);
    // The run ends by itself; the recording has the skeleton's columns.
    let deadline = Instant::now() + Duration::from_secs(60);
    while run.0.try_wait().unwrap().is_none() {
        assert!(Instant::now() < deadline, "run did not end");
        std::thread::sleep(Duration::from_millis(50));
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    let header = text.lines().next().unwrap();
    assert!(header.contains(",xr.index_tip.x_m,"), "{header}");
    let rec = exoglove_publish::read_recording(&csv).unwrap();
    assert!(!rec.samples.is_empty());
}

#[test]
fn the_python_udp_receiver_prints_fingertip_positions() {
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../examples/clients/python/exoglove_udp.py");
    let mut client = Kill(
        Command::new("python3")
            .arg(&script)
            .args(["--port", "0", "--count", "50", "--json", "--timeout", "90"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let mut line = String::new();
    BufReader::new(client.0.stderr.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let port = line.trim().rsplit(':').next().unwrap().to_owned();
    let to = format!("127.0.0.1:{port}");
    let (_run, _lines) = run(&[
        "--device",
        "sim",
        "--no-web",
        "-q",
        "--duration",
        "30",
        "--skeleton",
        "openxr",
        "--udp-out",
        &to,
    ]);
    let out = BufReader::new(client.0.stdout.take().unwrap());
    let mut tips = None;
    for l in out.lines().map_while(Result::ok) {
        let v: serde_json::Value = serde_json::from_str(&l).unwrap();
        if v["type"] == "sample" {
            tips = Some(v["fingertips_m"].clone());
            break;
        }
    }
    let tips = tips.expect("no sample printed");
    for finger in ["thumb", "index", "middle", "ring", "little"] {
        let p = tips[finger]
            .as_array()
            .unwrap_or_else(|| panic!("{finger}: {tips}"));
        assert_eq!(p.len(), 3);
        // Forward of the wrist: hand space's -Z.
        assert!(p[2].as_f64().unwrap() < 0.0, "{finger}: {tips}");
    }
}
