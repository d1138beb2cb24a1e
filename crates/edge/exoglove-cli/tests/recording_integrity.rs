//! Nothing lost without a word: a recording that cannot be written ends the
//! run with an error naming the file and the rows kept, and the file holds
//! whole rows only. The full disk is a file-size limit (`ulimit -f`, with
//! SIGXFSZ ignored so that writes fail with EFBIG, cut short as on a full
//! disk) on the real `exoglove run --device sim --record`; without the
//! shell ignoring it, `exoglove run` handles SIGXFSZ itself, keeps every
//! whole row that fits and sends Stop before it fails. A hard kill
//! (`kill -9`) loses at most the recorder's bound of rows (64 rows, 50 ms of
//! device time), and a replay refuses a value that is not finite, naming
//! its row.
//!
//! Loopback only; every process is stopped by the test (killed on drop);
//! deadlines are generous and nothing depends on wall-clock rates.

mod support;

use exoglove_protocol::StatusFlags;
use exoglove_publish::csv::{FLUSH_DEVICE_US, FLUSH_ROWS};
use exoglove_publish::message::sample_json;
use exoglove_publish::{CsvRecorder, JointValue, Publisher, SampleMsg, read_recording};
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};
use support::{Kill, command, json_lines};

#[test]
fn a_recording_that_hits_a_full_disk_stops_the_run_and_keeps_whole_rows() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("full.csv");
    // 96 KiB: the header and the sidecar fit, a second or so of rows does
    // not; the run would go on for 60 s if the failure were not noticed.
    let script = format!(
        "trap '' XFSZ; ulimit -f 96; exec \"$0\" run --device sim --no-web --script hold --duration 60 -q --record {}",
        csv.display()
    );
    let out = Command::new("bash")
        .args(["-c", &script, env!("CARGO_BIN_EXE_exoglove")])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "stderr: {stderr}");
    assert!(
        stderr.contains("cannot write the recording") && stderr.contains("full.csv"),
        "{stderr}"
    );
    assert!(stderr.contains("the run stopped"), "{stderr}");
    let bytes = std::fs::read(&csv).unwrap();
    assert!(
        bytes.len() > 1000 && bytes.len() <= 96 * 1024,
        "{}",
        bytes.len()
    );
    assert_eq!(bytes.last(), Some(&b'\n'), "the file ends mid-row");
    let rec = read_recording(&csv).unwrap();
    assert_eq!(rec.skipped_partial_bytes, 0);
    assert!(!rec.samples.is_empty());
    // The error says how many whole rows the file keeps: exactly those.
    let kept = format!("stopped with {} whole rows", rec.samples.len());
    assert!(stderr.contains(&kept), "{kept:?} not in {stderr}");
    assert!(rec.samples.iter().all(|s| s.session == 1));
}

/// `ulimit -f` counts 512-byte blocks in a POSIX `sh`.
const BLOCK_BYTES: u64 = 512;

/// A simulated glove (its own process, killed on drop) playing `script` on
/// a pty, logging every command it receives to `dir/log.jsonl`: its device
/// string and the log.
fn start_sim(dir: &Path, script: &str) -> (Kill, String, std::path::PathBuf) {
    let log = dir.join("log.jsonl");
    let link = dir.join("pty");
    let (sim, _) = support::start_sim([
        "--script".as_ref(),
        script.as_ref(),
        "--duration".as_ref(),
        "300".as_ref(),
        "--link".as_ref(),
        link.as_os_str(),
        "--log-commands".as_ref(),
        log.as_os_str(),
    ]);
    (sim, format!("serial:{}", link.display()), log)
}

/// `exoglove run ARGS` in `sh -c` under `ulimit -f BLOCKS`, with SIGXFSZ
/// left at its default (the shell does not ignore it), to its end.
fn run_with_file_limit(blocks: u64, args: &[&str]) -> Output {
    let script = format!("ulimit -f {blocks}; exec \"$0\" \"$@\"");
    Command::new("sh")
        .args(["-c", &script, env!("CARGO_BIN_EXE_exoglove"), "run"])
        .args(args)
        .stdin(Stdio::null())
        .output()
        .unwrap()
}

/// The checks of a recording stopped by its file-size limit: status 1 (no
/// signal), the error naming the file and the whole rows it keeps, exactly
/// those in the file with its header, and the file full to within a row.
fn assert_stopped_whole(out: &Output, csv: &Path, blocks: u64) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{:?}; stderr: {stderr}",
        out.status
    );
    let name = csv.file_name().unwrap().to_str().unwrap();
    let error = stderr
        .lines()
        .find(|l| l.starts_with("error: "))
        .unwrap_or_else(|| panic!("no error line: {stderr}"));
    assert!(
        error.contains("cannot write the recording")
            && error.contains(name)
            && error.contains("the run stopped"),
        "{error}"
    );
    let bytes = std::fs::read(csv).unwrap();
    let limit = blocks * BLOCK_BYTES;
    assert!(bytes.len() as u64 <= limit, "{} > {limit}", bytes.len());
    assert_eq!(bytes.last(), Some(&b'\n'), "the file ends mid-row");
    let text = String::from_utf8(bytes).unwrap();
    assert!(text.starts_with("seq,device_time_us,"), "no header");
    let rec = read_recording(csv).unwrap();
    assert_eq!(rec.skipped_partial_bytes, 0);
    assert!(!rec.joints.is_empty());
    let kept = format!("stopped with {} whole rows", rec.samples.len());
    assert!(error.contains(&kept), "{kept:?} not in {error}");
    // Every row that fitted is kept: what is left of the limit is less than
    // a row.
    let longest = text.lines().map(|l| l.len() as u64 + 1).max().unwrap();
    assert!(
        limit - (text.len() as u64) < longest,
        "{} bytes of {limit} kept, rows of up to {longest}",
        text.len()
    );
    stderr
}

#[test]
fn a_file_size_limit_keeps_every_row_that_fits_and_fails_the_run_without_a_signal() {
    let dir = tempfile::tempdir().unwrap();
    let (_sim, device, _) = start_sim(dir.path(), "hold");
    let csv = dir.path().join("tiny.csv");
    // 100 blocks, 50 KiB: the header and a hundred-odd rows fit, less than
    // one second of them; the run would go on for 60 s.
    let out = run_with_file_limit(
        100,
        &[
            "--device",
            &device,
            "--no-web",
            "-q",
            "--duration",
            "60",
            "--record",
            csv.to_str().unwrap(),
        ],
    );
    assert_stopped_whole(&out, &csv, 100);
    let rec = read_recording(&csv).unwrap();
    assert!(rec.samples.len() >= 100, "{}", rec.samples.len());
}

#[test]
fn a_file_size_limit_under_force_feedback_sends_stop_before_the_run_fails() {
    let dir = tempfile::tempdir().unwrap();
    let (mut sim, device, log) = start_sim(dir.path(), "grasp");
    let csv = dir.path().join("held.csv");
    // 2000 blocks, about 1 MB: a couple of seconds of rows, in which the
    // grasp commands force.
    let out = run_with_file_limit(
        2000,
        &[
            "--device",
            &device,
            "--no-web",
            "--force-feedback",
            "--duration",
            "60",
            "--record",
            csv.to_str().unwrap(),
        ],
    );
    let stderr = assert_stopped_whole(&out, &csv, 2000);
    // The run says it sent Stop, before its error.
    let lines: Vec<&str> = stderr.lines().collect();
    let said_stop = lines
        .iter()
        .position(|l| l.starts_with("safety: this host sent Stop"))
        .unwrap_or_else(|| panic!("no safety: line: {stderr}"));
    let error = lines.iter().position(|l| l.starts_with("error: ")).unwrap();
    assert!(said_stop < error, "{stderr}");
    // The glove had force commanded, then received the Stop and latched it.
    let t = Instant::now();
    let stopped = loop {
        let l = json_lines(&log);
        if let Some(i) = l
            .iter()
            .position(|x| x["command"] == "Stop" && x["result"] == "Accepted")
        {
            break (l, i);
        }
        assert!(
            t.elapsed() < Duration::from_secs(30),
            "no Stop in the glove's log"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    let (l, stop) = stopped;
    assert!(
        l[..stop].iter().any(|x| x["command"] == "Actuate"
            && x["result"] == "Accepted"
            && x["max_setpoint_kpa"].as_f64().unwrap_or(0.0) > 0.0),
        "no force was commanded before the Stop"
    );
    let latched = u64::from(StatusFlags::STOP_LATCHED.bits());
    assert!(
        l[stop]["status"].as_u64().unwrap() & latched != 0,
        "{}",
        l[stop]
    );
    drop(sim.0.kill());
}

/// `(session, seq, device_time_us)` of a `sample` datagram.
fn sample_key(v: &Value) -> Option<(u64, u64, u64)> {
    (v["type"] == "sample").then(|| {
        (
            v["session"].as_u64().unwrap(),
            v["seq"].as_u64().unwrap(),
            v["device_time_us"].as_u64().unwrap(),
        )
    })
}

#[test]
fn a_hard_kill_during_record_loses_at_most_the_recorders_bound() {
    // Killed at a few points of the stream, none a multiple of the bound:
    // a recorder that kept more unwritten would be caught at one of them.
    for after in [400, 1_037, 1_571] {
        kill_during_record(after);
    }
}

/// Runs `exoglove run --record --udp-out` on its own simulated glove, kills
/// it with SIGKILL once `after` samples came on the stream, and checks the
/// file against every sample received.
fn kill_during_record(after: usize) {
    let dir = tempfile::tempdir().unwrap();
    let (_sim, device, _) = start_sim(dir.path(), "open-close");
    let csv = dir.path().join("killed.csv");
    let (rx, addr) = support::udp_receiver(Duration::from_secs(1));
    let run = command()
        .args(["run", "--device", &device, "--no-web", "-q"])
        .args(["--duration", "300", "--udp-out", &addr, "--record"])
        .arg(&csv)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut run = Kill(run);
    // The samples the stream published, in order, as they arrive.
    let mut got: Vec<(u64, u64, u64)> = Vec::new();
    let mut buf = vec![0u8; 65_536];
    let t = Instant::now();
    while got.len() < after {
        assert!(
            t.elapsed() < Duration::from_secs(120),
            "{} samples in 120 s",
            got.len()
        );
        if let Ok(n) = rx.recv(&mut buf)
            && let Ok(v) = serde_json::from_slice::<Value>(&buf[..n])
        {
            got.extend(sample_key(&v));
        }
    }
    // SIGKILL, while it streams.
    run.0.kill().unwrap();
    run.0.wait().unwrap();
    // What it published before it died, still in the socket.
    while let Ok(n) = rx.recv(&mut buf) {
        if let Ok(v) = serde_json::from_slice::<Value>(&buf[..n]) {
            got.extend(sample_key(&v));
        }
    }
    let bytes = std::fs::read(&csv).unwrap();
    assert_eq!(bytes.last(), Some(&b'\n'), "the file ends mid-row");
    let rec = read_recording(&csv).unwrap();
    assert_eq!(rec.skipped_partial_bytes, 0);
    let in_file: BTreeSet<(u64, u64)> = rec
        .samples
        .iter()
        .map(|s| (u64::from(s.session), u64::from(s.seq)))
        .collect();
    // The stream goes to UDP, then to the recording: when the last sample
    // received went out, the recording had taken every sample before it,
    // and at most 63 of them (of one session, within 50 ms of device time)
    // were not yet in the file. Counted in samples received, which UDP
    // losses only make fewer.
    let n = got.len();
    let (last_session, _, last_us) = got[n - 2];
    let missing: Vec<_> = got
        .iter()
        .enumerate()
        .filter(|(_, (session, seq, _))| !in_file.contains(&(*session, *seq)))
        .collect();
    eprintln!(
        "killed after {after}: {n} samples received, {} rows in the file, {} received not in it",
        rec.samples.len(),
        missing.len()
    );
    for (i, (session, seq, us)) in &missing {
        assert!(
            ((n - 1 - i) as u64) < FLUSH_ROWS,
            "killed after {after}: sample {seq} ({} before the last received) is not in the file",
            n - 1 - i
        );
        assert!(
            *session == last_session && us + FLUSH_DEVICE_US > last_us,
            "killed after {after}: sample {seq} at {us} us is not in the file (the one before the last received at {last_us} us)"
        );
    }
}

/// A recording of `n` samples of one joint at 1 kHz, written by the
/// recorder as `run --record` writes it.
fn recording(csv: &Path, n: u32) {
    let mut rec = CsvRecorder::create(csv).unwrap();
    for seq in 0..n {
        let s = SampleMsg {
            seq,
            session: 1,
            device_time_us: 1_000 * u64::from(seq),
            capture_ns: 1_765_000_000_000_000_000 + 1_000_000 * u64::from(seq),
            publish_ns: 1_765_000_000_000_000_000 + 1_000_000 * u64::from(seq) + 500,
            joints: BTreeMap::from([(
                "index.pip".to_owned(),
                JointValue {
                    theta_rad: 0.5,
                    alpha_rad: 1.25,
                    ok: true,
                },
            )]),
            forces_n: vec![0.0],
            force: None,
        };
        rec.publish(&s, &sample_json(&s)).unwrap();
    }
    rec.flush().unwrap();
}

/// `exoglove replay CSV --speed inf --udp-out` to its end: its status,
/// stderr and the samples it published.
fn replay(csv: &Path) -> (Option<i32>, String, Vec<Value>) {
    let (rx, addr) = support::udp_receiver(Duration::from_millis(500));
    let out = command()
        .arg("replay")
        .arg(csv)
        .args(["--speed", "inf", "--udp-out", &addr])
        .output()
        .unwrap();
    let mut buf = vec![0u8; 65_536];
    let mut samples = Vec::new();
    while let Ok(n) = rx.recv(&mut buf) {
        let v: Value = serde_json::from_slice(&buf[..n]).unwrap();
        if v["type"] == "sample" {
            samples.push(v);
        }
    }
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
        samples,
    )
}

#[test]
fn a_replay_refuses_a_value_that_is_not_finite_naming_its_row() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("rec.csv");
    recording(&csv, 20);
    let text = std::fs::read_to_string(&csv).unwrap();
    // As recorded, every sample goes out with a number and `ok`.
    let (status, stderr, samples) = replay(&csv);
    assert_eq!(status, Some(0), "{stderr}");
    assert!(!samples.is_empty());
    for s in &samples {
        let j = &s["joints"]["index.pip"];
        assert!(j["theta_rad"].is_f64() && j["alpha_rad"].is_f64(), "{s}");
    }
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    for (column, bad) in [
        ("index.pip.theta_rad", "NaN"),
        ("index.pip.theta_rad", "1e999"),
        ("index.pip.alpha_rad", "inf"),
        ("force0_n", "-inf"),
    ] {
        let c = header.iter().position(|h| *h == column).unwrap();
        // The sixth row, line 7 of the file.
        let damaged: String = text
            .lines()
            .enumerate()
            .map(|(i, l)| {
                let mut f: Vec<&str> = l.split(',').collect();
                if i == 6 {
                    f[c] = bad;
                }
                f.join(",") + "\n"
            })
            .collect();
        std::fs::write(&csv, damaged).unwrap();
        let (status, stderr, samples) = replay(&csv);
        assert_eq!(status, Some(2), "{column} = {bad}: {stderr}");
        let want = format!("line 7: column \"{column}\" = \"{bad}\": not a finite number");
        assert!(stderr.contains(&want), "{want:?} not in {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        assert!(
            samples.is_empty(),
            "{column} = {bad}: published {samples:?}"
        );
    }
}
