//! The live glove through the real CLI: `exoglove sim` as its own process on
//! a pseudo-terminal or UDP, `exoglove run` reading it and publishing JSON
//! lines over UDP and a CSV recording; `--device sim`; faults and kills.

mod support;

use exoglove_core::{Angle, Geometry, JointModel};
use std::net::UdpSocket;
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};
use support::{Kill, command, start_sim};

/// Asserts that a finished command succeeded, showing its stderr if not.
fn assert_success(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn udp_listener() -> (UdpSocket, String) {
    support::udp_receiver(Duration::from_millis(200))
}

fn receive_json(s: &UdpSocket, until: Duration, max: usize) -> Vec<serde_json::Value> {
    let mut buf = vec![0u8; 65536];
    let mut out = Vec::new();
    let t = Instant::now();
    while t.elapsed() < until && out.len() < max {
        if let Ok(n) = s.recv(&mut buf) {
            let v: serde_json::Value = serde_json::from_slice(&buf[..n]).unwrap();
            // `hello` and `status` come too (about once a second): samples only.
            if v["type"] == "sample" {
                out.push(v);
            }
        }
    }
    out
}

/// Starts `exoglove ARGS --udp-out ADDR` (stderr discarded) on a fresh
/// listener and returns it (killed when dropped) with the JSON messages it
/// published within `until`, at most `max` of them.
fn published(
    args: &[&str],
    stdout: Stdio,
    until: Duration,
    max: usize,
) -> (Kill, Vec<serde_json::Value>) {
    let (rx, addr) = udp_listener();
    let child = command()
        .args(args)
        .args(["--udp-out", &addr])
        .stdout(stdout)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let child = Kill(child);
    (child, receive_json(&rx, until, max))
}

fn theta_deg(v: &serde_json::Value, joint: &str) -> f64 {
    v["joints"][joint]["theta_rad"]
        .as_f64()
        .unwrap()
        .to_degrees()
}

#[test]
fn sim_process_on_a_pty_to_run_to_a_udp_client() {
    let (_sim, device) = start_sim(["--script", "hold", "--theta", "40", "--duration", "30"]);
    assert!(device.starts_with("serial:/dev/pts/"), "{device}");
    let (_run, msgs) = published(
        &[
            "run",
            "--device",
            &device,
            "--no-web",
            "--duration",
            "2.5",
            "-q",
        ],
        Stdio::null(),
        Duration::from_secs(6),
        1500,
    );
    assert!(msgs.len() >= 1000, "only {} samples", msgs.len());
    // Without a profile the host measures with the nominal (ruler) geometry of
    // config/glove.toml; the sim's hidden truth for the index is Table 1.
    // So the expected reading is nominal_theta(true_alpha(40 deg)).
    let truth = JointModel::new("t", &Geometry::PAPER_INDEX_PIP).unwrap();
    let nominal = JointModel::new("n", &Geometry::new(30.0, [22.0, 7.0, 25.0, 10.5])).unwrap();
    let want = nominal
        .theta(truth.alpha(Angle::from_deg(40.0)).unwrap())
        .unwrap()
        .deg();
    let mean: f64 = msgs.iter().map(|m| theta_deg(m, "index.pip")).sum::<f64>() / msgs.len() as f64;
    // sensor noise 0.1 deg averaged over >1000 samples; tremor 0.03 deg; quantisation 0.044 deg
    assert!(
        (mean - want).abs() < 0.1,
        "index.pip mean {mean}, want {want}"
    );
    for m in &msgs {
        assert_eq!(m["type"], "sample");
        assert!(m["publish_ns"].as_u64().unwrap() >= m["capture_ns"].as_u64().unwrap());
        assert!(m["joints"]["index.pip"]["alpha_rad"].is_f64());
        assert_eq!(m["joints"].as_object().unwrap().len(), 8);
    }
    let seqs: Vec<u64> = msgs.iter().map(|m| m["seq"].as_u64().unwrap()).collect();
    let in_order = seqs.windows(2).filter(|w| w[1] == w[0] + 1).count();
    assert!(
        in_order as f64 > 0.99 * (seqs.len() - 1) as f64,
        "sequence numbers skip"
    );
}

#[test]
fn sim_over_udp_recorded_to_csv() {
    let (_sim, device) = start_sim([
        "--udp",
        "127.0.0.1:0",
        "--script",
        "open-close",
        "--duration",
        "30",
    ]);
    assert!(device.starts_with("udp:127.0.0.1:"), "{device}");
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("rec.csv");
    let out = command()
        .args(["run", "--device", &device, "--no-web", "--record"])
        .arg(&csv)
        .args(["--duration", "1.5", "-q"])
        .output()
        .unwrap();
    assert_success(&out);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert!(
        header.contains("index.pip.theta_rad") && header.contains("capture_ns"),
        "{header}"
    );
    let rows: Vec<&str> = lines.collect();
    // How many rows 1.5 s holds depends on the machine's load: not checked.
    assert!(rows.len() > 50, "{} rows", rows.len());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("published") && stdout.contains("drops 0"),
        "{stdout}"
    );
}

#[test]
fn run_device_sim_calibrates_itself_and_measures_within_the_calibration_error() {
    let (mut run, msgs) = published(
        &[
            "run",
            "--device",
            "sim",
            "--no-web",
            "--script",
            "hold",
            "--duration",
            "12",
        ],
        Stdio::piped(),
        Duration::from_secs(20),
        800,
    );
    let _ = run.0.kill();
    let mut table = String::new();
    std::io::Read::read_to_string(run.0.stdout.as_mut().unwrap(), &mut table).unwrap();
    assert!(
        table.contains("truth_rms_deg") && table.contains("index.pip"),
        "{table}"
    );
    assert!(msgs.len() >= 500, "{} samples", msgs.len());
    // The hand holds 45 deg after calibration (DIP at Eq 16 of it).
    let last = &msgs[msgs.len() - 200..];
    for (joint, want) in [
        ("index.pip", 45.0),
        ("index.mp", 45.0),
        ("middle.pip", 45.0),
        (
            "index.dip",
            exoglove_core::anatomy::dip_from_pip(Angle::from_deg(45.0)).deg(),
        ),
    ] {
        let mean: f64 = last.iter().map(|m| theta_deg(m, joint)).sum::<f64>() / last.len() as f64;
        assert!((mean - want).abs() < 1.5, "{joint}: {mean} vs {want}");
    }
}

#[test]
fn a_recording_killed_mid_run_holds_only_whole_rows() {
    let dir = tempfile::tempdir().unwrap();
    let (_sim, device) = start_sim(["--script", "open-close", "--duration", "30"]);
    let csv = dir.path().join("killed.csv");
    let mut run = command()
        .args([
            "run", "--device", &device, "--no-web", "--rate", "5000", "-q", "--record",
        ])
        .arg(&csv)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t = Instant::now();
    while std::fs::metadata(&csv).map_or(0, |m| m.len()) < 200_000
        && t.elapsed() < Duration::from_secs(60)
    {
        std::thread::sleep(Duration::from_millis(50));
    }
    run.kill().unwrap(); // SIGKILL: no chance to flush
    run.wait().unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.len() > 100_000, "recording too short: {}", text.len());
    assert!(text.ends_with('\n'), "the file ends inside a row");
    let mut lines = text.lines();
    let fields = lines.next().unwrap().split(',').count();
    for (i, l) in lines.enumerate() {
        assert_eq!(l.split(',').count(), fields, "row {i} is not whole: {l}");
    }
}

#[test]
fn bad_device_and_taken_port_are_one_line_errors_with_status_2() {
    let out = command()
        .args(["run", "--device", "bogus"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("serial:PATH"), "{err}");

    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port().to_string();
    let out = command()
        .args(["demo", "--port", &port, "--duration", "1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(&port) && err.contains("--port"), "{err}");
}

/// Regression: a run whose device never answered used to end with status 0
/// ("published 0 samples"), so a script could not tell it had measured
/// nothing.
#[test]
fn a_run_that_never_got_a_sample_fails_with_status_1() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no-such-tty");
    let device = format!("serial:{}", missing.display());
    let out = command()
        .args(["run", "--device", &device, "--no-web", "--duration", "1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("disconnected") && err.contains("retrying"),
        "{err}"
    );
    let last = err.trim().lines().last().unwrap();
    assert!(
        last.contains("no sample arrived") && last.contains(&device),
        "{err}"
    );
}

#[test]
fn replay_plays_a_recording_back_at_its_pace() {
    let dir = tempfile::tempdir().unwrap();
    let (_sim, device) = start_sim(["--script", "open-close", "--duration", "30"]);
    let csv = dir.path().join("r.csv");
    let out = command()
        .args([
            "run",
            "--device",
            &device,
            "--no-web",
            "-q",
            "--duration",
            "2",
            "--record",
        ])
        .arg(&csv)
        .output()
        .unwrap();
    assert_success(&out);
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count() - 1;
    // How many rows 2 s of wall time hold depends on the machine's load.
    assert!(rows >= 200, "recorded only {rows} rows in 2 s");
    let rec = exoglove_publish::read_recording(&csv).unwrap();
    let span_s = (rec.samples.last().unwrap().capture_ns - rec.samples[0].capture_ns) as f64 * 1e-9;
    let t = Instant::now();
    let (mut replay, msgs) = published(
        &["replay", csv.to_str().unwrap(), "--speed", "2"],
        Stdio::piped(),
        Duration::from_secs(5),
        rows,
    );
    let deadline = Instant::now() + Duration::from_secs(30);
    while replay.0.try_wait().unwrap().is_none() {
        assert!(Instant::now() < deadline, "replay did not end");
        std::thread::sleep(Duration::from_millis(20));
    }
    let took = t.elapsed().as_secs_f64();
    let mut said = String::new();
    std::io::Read::read_to_string(replay.0.stdout.as_mut().unwrap(), &mut said).unwrap();
    // Replay publishes every row (its own count is exact); loopback UDP may
    // drop datagrams on a loaded machine, so at least half must arrive, in
    // order and never repeated.
    assert!(said.contains(&format!("replayed {rows} samples")), "{said}");
    assert!(msgs.len() * 2 >= rows, "{} of {rows} replayed", msgs.len());
    let seqs: Vec<u64> = msgs.iter().map(|m| m["seq"].as_u64().unwrap()).collect();
    assert!(
        seqs.windows(2).all(|w| w[0] < w[1]),
        "out of order or repeated"
    );
    // The recording spans span_s of capture time; at 2x that takes at
    // least half of it (a lower bound, which load cannot break).
    assert!(
        took > 0.45 * span_s,
        "replayed too fast: {took} s for {span_s} s at 2x"
    );
    let angles: Vec<f64> = msgs.iter().map(|m| theta_deg(m, "index.pip")).collect();
    let spread = angles.iter().cloned().fold(f64::MIN, f64::max)
        - angles.iter().cloned().fold(f64::MAX, f64::min);
    assert!(
        spread > 5.0,
        "the recorded motion did not come back: spread {spread}"
    );
}

/// `exoglove run --device sim --no-web --duration 1 --profile PATH`.
fn run_sim_with_profile(path: &std::path::Path) -> std::process::Output {
    command()
        .args([
            "run",
            "--device",
            "sim",
            "--no-web",
            "--duration",
            "1",
            "--profile",
        ])
        .arg(path)
        .output()
        .unwrap()
}

#[test]
fn guided_calibration_saves_a_profile_that_run_loads_and_checks() {
    let dir = tempfile::tempdir().unwrap();
    let out = command()
        .args([
            "calibrate",
            "--device",
            "sim",
            "--user",
            "bob",
            "--samples",
            "60",
            "--expected-error",
            "--expected-error-trials",
            "60",
            "--profile-dir",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert_success(&out);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("E_max_deg") && stdout.contains("profile saved"),
        "{stdout}"
    );
    // --expected-error: per joint, the Monte Carlo's median and p90 of the
    // full-range RMS next to the error against the simulator's truth.
    let header: Vec<&str> = stdout.lines().next().unwrap().split_whitespace().collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (med, p90, truth) = (
        col("expected_rms_deg"),
        col("expected_p90_deg"),
        col("truth_rms_deg"),
    );
    let rows: Vec<Vec<f64>> = stdout
        .lines()
        .filter(|l| l.starts_with("thumb.") || l.starts_with("index.") || l.starts_with("middle."))
        .map(|l| {
            l.split_whitespace()
                .skip(1)
                .map(|v| v.parse().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(rows.len(), 8, "{stdout}");
    for r in &rows {
        // Columns after the joint name are shifted by one.
        let (m, p, t) = (r[med - 1], r[p90 - 1], r[truth - 1]);
        assert!(m > 0.05 && m < 1.0 && p > m, "{stdout}");
        // The truth is one draw of what the Monte Carlo simulates: far
        // beyond its p90 would mean the estimate is not honest.
        assert!(t < 2.0 * p, "{stdout}");
    }
    let latest = dir.path().join("profiles/bob/latest.json");
    let profile: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&latest).unwrap()).unwrap();
    assert_eq!(profile["profile_version"], 1);
    assert_eq!(profile["joints"].as_array().unwrap().len(), 8);
    assert!(profile["joints"][3]["e_max_deg"].as_f64().unwrap() < 1.5);

    // run with that user's profile on the same (simulated) device works ...
    let rec = dir.path().join("bob.csv");
    let out = command()
        .args([
            "run",
            "--device",
            "sim",
            "--user",
            "bob",
            "--no-web",
            "--duration",
            "1",
            "--profile-dir",
        ])
        .arg(dir.path())
        .arg("--record")
        .arg(&rec)
        .output()
        .unwrap();
    assert_success(&out);
    assert!(String::from_utf8_lossy(&out.stderr).contains("profile:"));
    // ... and its recording's sidecar carries the profile and the device
    // (regression: a --profile run measured with the profile but announced
    // the nominal geometry, uncalibrated, and no device id).
    let sidecar: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("bob.csv.hello.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(sidecar["device_id"], profile["device_id"], "{sidecar}");
    for pj in profile["joints"].as_array().unwrap() {
        let sj = sidecar["joints"]
            .as_array()
            .unwrap()
            .iter()
            .find(|j| j["name"] == pj["name"])
            .unwrap();
        assert_eq!(sj["calibrated"], true, "{sj}");
        assert_eq!(sj["h_mm"], pj["h_mm"], "{sj}");
    }

    // ... a profile made on another device is refused ...
    let mut other = profile.clone();
    other["device_id"] = serde_json::json!("00000000deadbeef");
    let other_path = dir.path().join("other.json");
    std::fs::write(&other_path, other.to_string()).unwrap();
    let out = run_sim_with_profile(&other_path);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("made on device 00000000deadbeef"));

    // ... and so is one of an unknown format version.
    let mut future = profile;
    future["profile_version"] = serde_json::json!(99);
    std::fs::write(&other_path, future.to_string()).unwrap();
    let out = run_sim_with_profile(&other_path);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("version 99"));
}

#[test]
fn force_feedback_renders_the_ball_and_stop_reaches_the_glove() {
    let (_run, msgs) = published(
        &[
            "run",
            "--device",
            "sim",
            "--force-feedback",
            "--script",
            "grasp",
            "--no-web",
            "--duration",
            "9",
            "-q",
        ],
        Stdio::null(),
        Duration::from_secs(25),
        4000,
    );
    assert!(msgs.len() >= 2000, "{} samples", msgs.len());
    let forces: Vec<&serde_json::Value> = msgs.iter().filter_map(|m| m.get("force")).collect();
    assert!(!forces.is_empty(), "no force-feedback state in the stream");
    let touched = forces.iter().any(|f| {
        f["contacts"]
            .as_array()
            .unwrap()
            .iter()
            .any(|c| c == "ball")
    });
    assert!(touched, "the grasp never touched the ball");
    let peak = forces
        .iter()
        .flat_map(|f| {
            f["measured_n"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
        })
        .fold(0.0_f64, f64::max);
    assert!(peak > 0.5, "no force reached the tendons: peak {peak} N");
    // Set-points never exceed the configured pressure limit (400 kPa in config/glove.toml).
    for f in &forces {
        for p in f["pressure_kpa"].as_array().unwrap() {
            let p = p.as_f64().unwrap();
            assert!((0.0..=400.0).contains(&p), "pressure {p}");
        }
    }

    // `exoglove stop` on a separate simulated glove.
    let (_sim, device) = start_sim(["--duration", "30"]);
    let out = command()
        .args(["stop", "--device", &device])
        .output()
        .unwrap();
    assert_success(&out);
    assert!(String::from_utf8_lossy(&out.stdout).contains("vented"));
}
