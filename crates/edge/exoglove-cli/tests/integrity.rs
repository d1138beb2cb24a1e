//! Every bad file refused, nothing lost without a word, errors that name
//! the argument: profiles that do not fit the glove, checks made before a
//! calibration starts, implausible calibrations, clap's errors, replay's
//! limits and `run --profile` with a motion script. Everything binds
//! 127.0.0.1; deadlines are generous.

mod support;

use exoglove_publish::{CsvRecorder, JointValue, Publisher, SampleMsg};
use serde_json::Value;
use std::collections::BTreeMap;
use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};
use support::{bad_input, command, exoglove, stderr, stdout};

/// `calibrate --device sim --user USER --samples 20 --profile-dir DIR`,
/// spawned.
fn spawn_calibration(dir: &Path, user: &str, seed: u64) -> std::process::Child {
    command()
        .args([
            "calibrate",
            "--device",
            "sim",
            "--user",
            user,
            "--samples",
            "20",
        ])
        .args(["--seed", &seed.to_string(), "--profile-dir"])
        .arg(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// A real profile of the simulated glove: `DIR/profiles/USER/latest.json`.
fn calibrated(dir: &Path, user: &str) -> (PathBuf, Value) {
    let o = spawn_calibration(dir, user, 1).wait_with_output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let path = dir.join("profiles").join(user).join("latest.json");
    let v = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    (path, v)
}

fn saved_path(o: &Output) -> String {
    stdout(o)
        .lines()
        .find_map(|l| l.strip_prefix("profile saved: "))
        .unwrap_or_else(|| panic!("no saved path: {}", stdout(o)))
        .to_owned()
}

#[test]
fn three_concurrent_calibrations_of_one_user_keep_three_wearings() {
    let dir = tempfile::tempdir().unwrap();
    let children: Vec<_> = (0..3)
        .map(|i| spawn_calibration(dir.path(), "frank", i + 1))
        .collect();
    let outs: Vec<Output> = children
        .into_iter()
        .map(|c| c.wait_with_output().unwrap())
        .collect();
    for o in &outs {
        assert!(o.status.success(), "{}", stderr(o));
    }
    let mut paths: Vec<String> = outs.iter().map(saved_path).collect();
    paths.sort();
    paths.dedup();
    assert_eq!(paths.len(), 3, "three names: {paths:?}");
    let files: Vec<_> = std::fs::read_dir(dir.path().join("profiles/frank"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".json") && n != "latest.json")
        .collect();
    assert_eq!(files.len(), 3, "every wearing kept: {files:?}");
    for p in &paths {
        assert!(Path::new(p).exists(), "{p}");
    }
}

#[test]
fn run_refuses_a_profile_of_another_link_length_or_breaking_eq_7() {
    let dir = tempfile::tempdir().unwrap();
    let (_, profile) = calibrated(dir.path(), "ada");
    let pip = profile["joints"]
        .as_array()
        .unwrap()
        .iter()
        .position(|j| j["name"] == "index.pip")
        .unwrap();
    let run = |p: &Value, name: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, serde_json::to_string_pretty(p).unwrap()).unwrap();
        let o = command()
            .args(["run", "--device", "sim", "--no-web", "--duration", "1"])
            .arg("--profile")
            .arg(&path)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        let e = stderr(&o);
        assert_eq!(e.trim_end().lines().count(), 1, "{e}");
        assert!(e.contains(name) && e.contains("index.pip"), "{e}");
        assert!(!e.contains("sim: "), "refused before the glove starts: {e}");
        e
    };
    let mut short = profile.clone();
    short["joints"][pip]["l1_mm"] = serde_json::json!(25.0);
    let e = run(&short, "short.json");
    assert!(e.contains("l1_mm") && e.contains("30"), "{e}");
    let mut eq7 = profile.clone();
    eq7["joints"][pip]["h_mm"] = serde_json::json!([22.0, 80.0, 25.0, 110.0]);
    let e = run(&eq7, "eq7.json");
    assert!(e.contains("h_mm") && e.contains("Eq 7"), "{e}");
    let mut twice = profile;
    let j = twice["joints"][pip].clone();
    twice["joints"].as_array_mut().unwrap().push(j);
    let e = run(&twice, "twice.json");
    assert!(e.contains("twice"), "{e}");
}

/// The angle of index.pip in each sample received within `until`.
fn pip_angles(rx: &UdpSocket, until: Duration) -> Vec<f64> {
    let mut buf = vec![0u8; 65_536];
    let mut out = Vec::new();
    let t = Instant::now();
    while t.elapsed() < until {
        if let Ok(n) = rx.recv(&mut buf) {
            let v: Value = serde_json::from_slice(&buf[..n]).unwrap();
            if let Some(t) = v["joints"]["index.pip"]["theta_rad"].as_f64() {
                out.push(t.to_degrees());
            }
        }
    }
    out
}

#[test]
fn run_with_a_profile_plays_the_motion_script() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = calibrated(dir.path(), "ada");
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    rx.set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let addr = rx.local_addr().unwrap().to_string();
    let mut child = command()
        .args(["run", "--device", "sim", "--no-web", "--duration", "6"])
        .args(["--script", "open-close", "--udp-out", &addr, "--profile"])
        .arg(&path)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let angles = pip_angles(&rx, Duration::from_secs(10));
    let _ = child.kill();
    let _ = child.wait();
    assert!(angles.len() > 100, "{} samples", angles.len());
    let spread = angles.iter().copied().fold(f64::MIN, f64::max)
        - angles.iter().copied().fold(f64::MAX, f64::min);
    assert!(spread > 10.0, "the hand stayed still: spread {spread} deg");
}

#[test]
fn an_unwritable_profile_directory_is_refused_before_the_calibration() {
    let dir = tempfile::tempdir().unwrap();
    // A file where the directory should be: unwritable even as root.
    let blocker = dir.path().join("store");
    std::fs::write(&blocker, "not a directory").unwrap();
    let t = Instant::now();
    let o = command()
        .args([
            "calibrate",
            "--device",
            "sim",
            "--user",
            "frank",
            "--profile-dir",
        ])
        .arg(&blocker)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("store") && e.contains("--profile-dir"), "{e}");
    assert!(!e.contains("sim: "), "the glove never started: {e}");
    assert!(
        stdout(&o).is_empty(),
        "no calibration table: {}",
        stdout(&o)
    );
    assert_eq!(e.matches("os error").count(), 1, "the OS error once: {e}");
    assert!(t.elapsed() < Duration::from_secs(30));

    let o = command()
        .args(["run", "--device", "sim", "--no-web", "--user", "frank"])
        .arg("--profile-dir")
        .arg(&blocker)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("cannot save profiles"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_bad_record_path_is_refused_before_the_calibration() {
    let dir = tempfile::tempdir().unwrap();
    for bad in [dir.path().join("no/such/dir/r.csv"), dir.path().to_owned()] {
        let o = command()
            .args(["run", "--device", "sim", "--no-web", "--duration", "1"])
            .arg("--record")
            .arg(&bad)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains("--record"), "{e}");
        assert!(
            !e.contains("calibrating"),
            "refused before calibrating: {e}"
        );
        assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    }
    // A good path is left as it was found: nothing created by the check.
    let good = dir.path().join("fine.csv");
    let o = command()
        .args(["run", "--device", "bogus", "--record"])
        .arg(&good)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(!good.exists());
}

fn calibration_file(dir: &Path, alpha_deg: &str) -> PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../examples/calibration/index_pip.toml"),
    )
    .unwrap();
    let bad = text.replace("[81.04]", alpha_deg);
    assert_ne!(bad, text);
    let p = dir.join("bad.toml");
    std::fs::write(&p, bad).unwrap();
    p
}

#[test]
fn an_implausible_e_max_is_warned_about_naming_the_joint_and_cause() {
    let dir = tempfile::tempdir().unwrap();
    let file = calibration_file(dir.path(), "[150.0]");
    let o = exoglove(&["calibrate", file.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    let w = e
        .lines()
        .find(|l| l.starts_with("warning: index.pip"))
        .unwrap_or_else(|| panic!("no warning: {e}"));
    assert!(
        w.contains("E_max") && w.contains("3 deg") && w.contains("block"),
        "{w}"
    );
    let o = exoglove(&["calibrate", file.to_str().unwrap(), "--json"]);
    assert!(o.status.success());
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let warnings = v["warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 1, "{v}");
    assert_eq!(warnings[0]["joint"], "index.pip");
    assert_eq!(warnings[0]["threshold_deg"], 3.0);
    assert!(warnings[0]["e_max_deg"].as_f64().unwrap() > 3.0);
    // Good data: no warning, no `warnings` key.
    let good =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../examples/calibration/index_pip.toml");
    let o = exoglove(&["calibrate", good.to_str().unwrap(), "--json"]);
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v.get("warnings").is_none(), "{v}");
}

#[test]
fn clap_errors_name_the_argument_and_show_the_usage() {
    let o = exoglove(&["run"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("--device") && e.contains("Usage:"), "{e}");
    let e = bad_input(&["run"]);
    assert!(
        e.contains("required") && e.contains("--device <DEVICE>"),
        "{e}"
    );
    // Plain `exoglove`: the help, status 2.
    let o = exoglove(&[]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("Usage:") && e.contains("calibrate") && e.contains("replay"),
        "{e}"
    );
    // --help is still success.
    assert_eq!(exoglove(&["--help"]).status.code(), Some(0));
}

#[test]
fn wrong_value_counts_and_taken_ports_get_messages_that_fit_the_command() {
    let e = bad_input(&[
        "model",
        "--l1-mm",
        "30",
        "--h-mm",
        "1,2,3",
        "--alpha-deg",
        "50",
    ]);
    assert!(e.contains("--h-mm") && e.contains("got 3"), "{e}");
    assert!(!e.contains("slice"), "{e}");
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port().to_string();
    let e = bad_input(&["demo", "--port", &port, "--duration", "1"]);
    assert!(e.contains(&port) && e.contains("--port"), "{e}");
    assert!(!e.contains("--no-web"), "demo has no --no-web: {e}");
}

fn sample(seq: u32, capture_ns: u64) -> SampleMsg {
    SampleMsg {
        seq,
        session: 1,
        device_time_us: u64::from(seq) * 1000,
        capture_ns,
        publish_ns: capture_ns,
        joints: BTreeMap::from([(
            "index.pip".to_owned(),
            JointValue {
                theta_rad: 0.5,
                alpha_rad: 1.0,
                ok: true,
            },
        )]),
        forces_n: Vec::new(),
        force: None,
    }
}

fn record(path: &Path, captures: &[u64]) {
    let mut rec = CsvRecorder::create(path).unwrap();
    for (i, &c) in captures.iter().enumerate() {
        let s = sample(u32::try_from(i).unwrap(), c);
        rec.publish(&s, "").unwrap();
    }
    rec.flush().unwrap();
}

/// `exoglove replay FILE --udp-out ADDR ARGS`, with a 30 s deadline.
fn replay(file: &Path, args: &[&str]) -> Output {
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = rx.local_addr().unwrap().to_string();
    let mut child = command()
        .arg("replay")
        .arg(file)
        .args(["--udp-out", &addr])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("replay did not end");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

#[test]
fn absurd_replay_speeds_are_refused_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("r.csv");
    record(&csv, &[1_000, 2_000, 3_000]);
    for bad in ["1e-300", "0", "-1", "1e9", "nan"] {
        let flag = format!("--speed={bad}");
        let o = replay(&csv, &[&flag]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains("--speed") && e.contains("0.01"), "{e}");
        assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    }
    assert!(replay(&csv, &["--speed", "inf"]).status.success());
}

#[test]
fn a_capture_clock_jump_is_not_slept_through_and_is_noted_by_row() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("jump.csv");
    let t0 = 1_700_000_000_000_000_000u64;
    let mut captures: Vec<u64> = (0..20).map(|i| t0 + i * 1_000_000).collect();
    for c in &mut captures[10..] {
        *c += 1_000_000_000_000_000_000; // 31 years
    }
    record(&csv, &captures);
    let o = replay(&csv, &["--speed", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("row 11") && e.contains("jump.csv"), "{e}");
    assert!(stdout(&o).contains("replayed 20 samples"), "{}", stdout(&o));
}

#[test]
fn a_recording_cut_mid_row_says_so_naming_the_file_and_rows() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("cut.csv");
    let captures: Vec<u64> = (0..50).map(|i| 1_000_000 + i * 1_000_000).collect();
    record(&csv, &captures);
    let bytes = std::fs::read(&csv).unwrap();
    // Cut in the middle of the 41st row.
    let starts: Vec<usize> = bytes
        .iter()
        .enumerate()
        .filter(|(_, b)| **b == b'\n')
        .map(|(i, _)| i + 1)
        .collect();
    let cut = starts[40] + 5;
    std::fs::write(&csv, &bytes[..cut]).unwrap();
    let o = replay(&csv, &["--speed", "inf"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("cut.csv") && e.contains("mid-row") && e.contains("40 whole rows"),
        "{e}"
    );
    assert!(stdout(&o).contains("replayed 40 samples"));
}
