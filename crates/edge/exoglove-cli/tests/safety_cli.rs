//! Every path that ends force does so, and the host cannot undo it: through
//! the real binary, `exoglove sim --log-commands` as its own process (its log
//! says, in device time, every command the glove received, its answer and
//! its state after it) and `exoglove run` reading it.
//!
//! Loopback only; every process is stopped by the test (killed on drop);
//! deadlines are generous and nothing depends on wall-clock rates.

mod support;

use exoglove_protocol::StatusFlags;
use serde_json::Value;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use support::{Kill, Lines, command, free_tcp_port, json_lines};

/// Status bits of the glove's log (the protocol's [`StatusFlags`]).
const WATCHDOG_TRIPPED: u64 = StatusFlags::WATCHDOG_TRIPPED.bits() as u64;
const VENTED: u64 = StatusFlags::VENTED.bits() as u64;
const STOP_LATCHED: u64 = StatusFlags::STOP_LATCHED.bits() as u64;

fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args(["-s", sig, &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill -s {sig}");
}

/// Ends a process with SIGINT and waits for it (at most 20 s).
fn interrupt(k: &mut Kill) -> Option<i32> {
    signal(&k.0, "INT");
    wait_exit(k, Duration::from_secs(20))
}

fn wait_exit(k: &mut Kill, within: Duration) -> Option<i32> {
    let t = Instant::now();
    while t.elapsed() < within {
        if let Some(s) = k.0.try_wait().unwrap() {
            return s.code();
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("process {} did not exit within {within:?}", k.0.id());
}

/// A simulated glove on a pty behind the symlink `dir/pty`, logging to `dir/log.jsonl`.
fn start_sim(dir: &Path, script: &str) -> (Kill, String, PathBuf) {
    let link = dir.join("pty");
    let (k, _, log) = spawn_sim(dir, script, &["--link".as_ref(), link.as_os_str()]);
    (k, format!("serial:{}", link.display()), log)
}

/// A simulated glove on a loopback UDP port, logging to `dir/log.jsonl`.
fn start_udp_sim(dir: &Path, script: &str) -> (Kill, String, PathBuf) {
    spawn_sim(dir, script, &["--udp".as_ref(), "127.0.0.1:0".as_ref()])
}

fn spawn_sim(dir: &Path, script: &str, endpoint: &[&std::ffi::OsStr]) -> (Kill, String, PathBuf) {
    let log = dir.join("log.jsonl");
    let args = ["--script", script, "--duration", "120"].map(std::ffi::OsStr::new);
    let (sim, device) = support::start_sim(
        args.iter()
            .chain(endpoint)
            .copied()
            .chain(["--log-commands".as_ref(), log.as_os_str()]),
    );
    (sim, device, log)
}

/// The log's lines so far (a last line still being written is skipped).
fn log_lines(log: &Path) -> Vec<Value> {
    json_lines(log)
}

fn is(l: &Value, command: &str, result: &str) -> bool {
    l["command"] == command && l["result"] == result
}

/// Waits (at most `within`) until `pred` holds of the log.
fn wait_log(log: &Path, within: Duration, what: &str, pred: impl Fn(&[Value]) -> bool) {
    let t = Instant::now();
    while t.elapsed() < within {
        if pred(&log_lines(log)) {
            return;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    panic!("{what}: not seen in the glove's log within {within:?}");
}

/// True once the glove accepted an Actuate that commanded force.
fn force_on(lines: &[Value]) -> bool {
    lines.iter().any(|l| {
        is(l, "Actuate", "Accepted") && l["max_setpoint_kpa"].as_f64().unwrap_or(0.0) > 0.0
    })
}

/// `exoglove run --device DEVICE --force-feedback --port PORT` with its run
/// files in `runtime`, stderr collected line by line.
fn start_run(device: &str, port: u16, runtime: &Path) -> (Kill, Lines) {
    let mut child = command()
        .args([
            "run",
            "--device",
            device,
            "--force-feedback",
            "--script",
            "grasp",
        ])
        .args(["--port", &port.to_string(), "--duration", "100"])
        .env("EXOGLOVE_RUNTIME_DIR", runtime)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let lines = support::stderr_lines(&mut child);
    (Kill(child), lines)
}

fn wait_stderr(lines: &Lines, within: Duration, pred: impl Fn(&str) -> bool) {
    lines.wait_for(
        within,
        Duration::from_millis(50),
        "on the run's stderr",
        pred,
    );
}

/// The run file `run` wrote in `runtime`.
fn run_file(runtime: &Path, port: u16) -> Value {
    let path = runtime.join(format!("run-{port}.json"));
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(30) {
        if let Ok(text) = std::fs::read_to_string(&path)
            && let Ok(v) = serde_json::from_str::<Value>(&text)
        {
            return v;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    panic!("no run file {}", path.display());
}

/// Sends raw bytes to 127.0.0.1:port and returns what came back (status, body).
/// With `half_close`, the write side is shut after the request (for
/// requests the server may never finish reading).
fn raw_http(port: u16, request: &[u8], half_close: bool) -> (u16, String) {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(15))).unwrap();
    let _ = s.write_all(request);
    if half_close {
        let _ = s.shutdown(std::net::Shutdown::Write);
    }
    let mut raw = Vec::new();
    let _ = s.read_to_end(&mut raw);
    let text = String::from_utf8_lossy(&raw).into_owned();
    let status = text
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    let body = text
        .split_once("\r\n\r\n")
        .map_or(String::new(), |(_, b)| b.to_owned());
    (status, body)
}

fn post(port: u16, path: &str, token: &str) -> (u16, String) {
    raw_http(
        port,
        format!(
            "POST {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nX-Exoglove-Token: {token}\r\nContent-Type: application/json\r\nContent-Length: 2\r\nConnection: close\r\n\r\n{{}}"
        )
        .as_bytes(),
        false,
    )
}

/// The log lines after the `i`th.
fn after(lines: &[Value], i: usize) -> &[Value] {
    &lines[i + 1..]
}

/// Index of the first line at or after `from` that is an accepted Stop.
fn first_stop(lines: &[Value], from: usize) -> usize {
    lines
        .iter()
        .enumerate()
        .skip(from)
        .find(|(_, l)| is(l, "Stop", "Accepted"))
        .map(|(i, _)| i)
        .expect("no Stop in the glove's log")
}

#[test]
fn exoglove_stop_against_a_running_force_feedback_host_vents_and_the_host_never_rearms() {
    let dir = tempfile::tempdir().unwrap();
    let runtime = dir.path().join("rt");
    let (mut sim, device, log) = start_sim(dir.path(), "grasp");
    let port = free_tcp_port();
    let (mut run, stderr) = start_run(&device, port, &runtime);
    wait_log(&log, Duration::from_secs(60), "force commanded", force_on);
    let before = log_lines(&log).len();

    let out = command()
        .args(["stop", "--device", &device])
        .env("EXOGLOVE_RUNTIME_DIR", &runtime)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("through exoglove run") && stdout.contains("acked Stop"),
        "{stdout}"
    );
    // Let the host run on with the glove latched: it must not re-arm.
    std::thread::sleep(Duration::from_secs(3));
    wait_stderr(&stderr, Duration::from_secs(10), |l| {
        l.contains("STOP LATCHED")
    });
    assert!(
        !stderr.lock().iter().any(|l| l.contains("did not send")),
        "the host's own Stop was taken for another sender's"
    );
    let lines = log_lines(&log);
    let run_code = interrupt(&mut run);
    assert_eq!(run_code, Some(0), "{}", stderr.joined());
    interrupt(&mut sim);

    let stop = first_stop(&lines, before.saturating_sub(1));
    let t_stop = lines[stop]["device_time_us"].as_u64().unwrap();
    // Vented within 5 ms of device time: the first line at or after the
    // Stop that shows everything off.
    let vented_at = lines[stop..]
        .iter()
        .find(|l| {
            l["status"].as_u64().unwrap() & VENTED != 0
                && l["max_setpoint_kpa"].as_f64().unwrap() <= 0.0
                && l["brakes"].as_u64().unwrap() == 0
        })
        .map(|l| l["device_time_us"].as_u64().unwrap())
        .unwrap();
    let vent_us = vented_at - t_stop;
    eprintln!("device time from Stop to vented: {vent_us} us");
    assert!(vent_us <= 5_000, "vented {vent_us} us after the Stop");
    // From then on (until the test ended the run): latched and vented, no
    // Actuate accepted, no Rearm, and in fact no Actuate sent at all.
    let rest = after(&lines, stop);
    assert!(rest.len() > 10, "the host went silent after the Stop");
    for l in rest {
        let st = l["status"].as_u64().unwrap();
        assert!(st & STOP_LATCHED != 0 && st & VENTED != 0, "{l}");
        // Set-points are never negative: zero.
        assert!(l["max_setpoint_kpa"].as_f64().unwrap() <= 0.0, "{l}");
        assert_eq!(l["brakes"].as_u64().unwrap(), 0, "{l}");
        assert_ne!(l["command"], "Rearm", "the host re-armed by itself: {l}");
        assert_ne!(l["command"], "Actuate", "the host kept commanding: {l}");
    }
}

#[test]
fn exoglove_stop_against_a_silent_udp_address_fails_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    // Bound and never answering: the datagrams arrive and nobody replies.
    let silent = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let device = format!("udp:{}", silent.local_addr().unwrap());
    let t = Instant::now();
    let out = command()
        .args(["stop", "--device", &device])
        .env("EXOGLOVE_RUNTIME_DIR", dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!stdout.contains("vented"), "{stdout}");
    assert!(err.contains(&device) && err.contains("no answer"), "{err}");
    assert!(err.contains("NOT be vented"), "{err}");
    // It retried: the three Stops reached the socket.
    silent
        .set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let mut buf = [0u8; 256];
    let mut frames = 0;
    while silent.recv(&mut buf).is_ok() {
        frames += 1;
    }
    assert_eq!(frames, 3, "Stop frames received");
    assert!(t.elapsed() < Duration::from_secs(30));
}

#[test]
fn sigterm_and_sighup_of_run_each_put_a_stop_on_the_line() {
    for sig in ["TERM", "HUP"] {
        let dir = tempfile::tempdir().unwrap();
        let (mut sim, device, log) = start_sim(dir.path(), "hold");
        let run = command()
            .args(["run", "--device", &device, "--no-web", "-q"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let mut run = Kill(run);
        // Streaming, with heartbeats arriving: the host is in its loop.
        wait_log(&log, Duration::from_secs(60), "heartbeats", |l| {
            l.iter()
                .skip_while(|x| x["command"] != "StartStreaming")
                .filter(|x| x["command"] == "Heartbeat")
                .count()
                >= 5
        });
        let before = log_lines(&log).len();
        signal(&run.0, sig);
        wait_exit(&mut run, Duration::from_secs(20));
        // The glove has read what the host wrote before it left.
        std::thread::sleep(Duration::from_millis(500));
        interrupt(&mut sim);
        let lines = log_lines(&log);
        let stops = lines[before..]
            .iter()
            .filter(|l| is(l, "Stop", "Accepted"))
            .count();
        assert!(stops >= 1, "SIG{sig}: no Stop reached the glove");
        let last = lines.last().unwrap();
        assert!(
            last["status"].as_u64().unwrap() & STOP_LATCHED != 0,
            "{last}"
        );
    }
}

#[test]
fn the_host_rearms_only_on_api_rearm_and_reports_watchdog_trips() {
    let dir = tempfile::tempdir().unwrap();
    let runtime = dir.path().join("rt");
    // UDP, so that a second sender can reach the glove while the host runs
    // (a serial port is opened exclusively).
    let (mut sim, device, log) = start_udp_sim(dir.path(), "grasp");
    let port = free_tcp_port();
    let (mut run, stderr) = start_run(&device, port, &runtime);
    wait_log(&log, Duration::from_secs(60), "force commanded", force_on);
    let rf = run_file(&runtime, port);
    let token = rf["token"].as_str().unwrap().to_owned();

    // A Stop the host did not send: `exoglove stop` straight to the glove
    // (an empty runtime directory, so it finds no run file).
    let elsewhere = dir.path().join("elsewhere");
    let before_stop = log_lines(&log).len();
    let out = command()
        .args(["stop", "--device", &device])
        .env("EXOGLOVE_RUNTIME_DIR", &elsewhere)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    wait_stderr(&stderr, Duration::from_secs(20), |l| {
        l.contains("did not send")
    });
    let stop_at = first_stop(&log_lines(&log), before_stop.saturating_sub(1));

    // Hostile and duplicate requests: none of them re-arms.
    for req in [
        b"GET /api/rearm HTTP/1.1\r\nHost: x\r\n\r\n".to_vec(),
        b"POST /api/rearm/extra HTTP/1.1\r\nHost: x\r\nContent-Length: 0\r\n\r\n".to_vec(),
        b"POST /api/re-arm HTTP/1.1\r\nHost: x\r\nContent-Length: 0\r\n\r\n".to_vec(),
        b"POST /api/rearm HTTP/1.1\r\nHost: x\r\nContent-Length: 99999\r\n\r\n{".to_vec(),
        b"\x00\xff\x00garbage\r\n\r\n".to_vec(),
        b"POST /api/rearm".to_vec(),
        b"POST /api/rearm HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 5\r\n\r\n{\"a\":".to_vec(),
        b"POST /api/rearm HTTP/1.1\r\nHost: x\r\nContent-Type: text/plain\r\nContent-Length: 2\r\n\r\n{}".to_vec(),
        b"POST /api/rearm HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 4\r\n\r\nnull".to_vec(),
        vec![b'A'; 70_000],
    ] {
        let _ = raw_http(port, &req, true);
    }
    let stoppers: Vec<_> = (0..6)
        .map(|_| {
            let token = token.clone();
            std::thread::spawn(move || post(port, "/api/stop", &token))
        })
        .collect();
    for s in stoppers {
        let (code, body) = s.join().unwrap();
        assert_eq!(code, 200, "{body}");
        assert!(body.contains("\"ok\":true"), "{body}");
    }
    std::thread::sleep(Duration::from_secs(2));
    let lines = log_lines(&log);
    for l in after(&lines, stop_at) {
        assert_ne!(l["command"], "Rearm", "re-armed without /api/rearm: {l}");
        assert!(!is(l, "Actuate", "Accepted"), "{l}");
        assert!(l["status"].as_u64().unwrap() & STOP_LATCHED != 0, "{l}");
    }
    wait_stderr(&stderr, Duration::from_secs(20), |l| {
        l.starts_with("status:") && l.contains("STOP LATCHED")
    });
    let (code, _) = raw_http(
        port,
        format!("GET /api/info HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nConnection: close\r\n\r\n")
            .as_bytes(),
        false,
    );
    assert_eq!(code, 200, "the dashboard died");

    // The user's explicit re-arm: the glove accepts Rearm, then force again.
    let before = log_lines(&log).len();
    let (code, body) = post(port, "/api/rearm", &token);
    assert_eq!(code, 200, "{body}");
    assert!(
        body.contains("\"ok\":true") && body.contains("Rearm"),
        "{body}"
    );
    wait_log(
        &log,
        Duration::from_secs(30),
        "force after the re-arm",
        |l| {
            l.len() > before
                && l[before..].iter().any(|x| is(x, "Rearm", "Accepted"))
                && force_on(&l[before..])
        },
    );
    wait_stderr(&stderr, Duration::from_secs(10), |l| l.contains("re-armed"));

    // Last (a frozen host may lose its link, and a host that loses its
    // link sends Stop and stays latched): a watchdog trip. Freeze the host
    // while force is on until the glove reports one.
    let t = Instant::now();
    while !log_lines(&log)
        .iter()
        .any(|l| l["event"] == "watchdog_trip")
    {
        assert!(t.elapsed() < Duration::from_secs(60), "no watchdog trip");
        wait_log(&log, Duration::from_secs(30), "force on", |l| {
            l.iter()
                .rev()
                .find(|x| x["command"] == "Actuate")
                .is_some_and(|x| x["max_setpoint_kpa"].as_f64().unwrap() > 0.0 || x["brakes"] != 0)
        });
        signal(&run.0, "STOP");
        std::thread::sleep(Duration::from_millis(150));
        signal(&run.0, "CONT");
        std::thread::sleep(Duration::from_millis(300));
    }
    wait_stderr(&stderr, Duration::from_secs(20), |l| {
        l.contains("watchdog tripped")
    });
    wait_stderr(&stderr, Duration::from_secs(20), |l| {
        l.starts_with("status:") && l.contains("watchdog trips")
    });
    let trips_before = log_lines(&log)
        .iter()
        .filter(|l| l["status"].as_u64().unwrap_or(0) & WATCHDOG_TRIPPED != 0)
        .count();
    assert!(trips_before > 0);

    assert_eq!(interrupt(&mut run), Some(0));
    interrupt(&mut sim);
}
