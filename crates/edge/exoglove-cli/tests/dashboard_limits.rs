//! The dashboard of the real pipeline (`exoglove run --device sim`) under
//! hostile clients: its run file, a 2 MB calibration request, WebSocket
//! clients holding 15 MB partial frames.

mod support;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

struct Run {
    child: Child,
    addr: SocketAddr,
    token: String,
    _dir: tempfile::TempDir,
    run_dir: PathBuf,
}

impl Drop for Run {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// `exoglove run --device sim --port 0`, its run file in a fresh directory;
/// returns once it printed its dashboard's address and token.
fn start() -> Run {
    let dir = tempfile::tempdir().unwrap();
    let run_dir = dir.path().join("run");
    let mut child = support::command()
        .args([
            "run",
            "--device",
            "sim",
            "--bind",
            "127.0.0.1",
            "--port",
            "0",
        ])
        .env("EXOGLOVE_RUNTIME_DIR", &run_dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (tx, rx) = mpsc::channel();
    let stderr = child.stderr.take().unwrap();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines() {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let deadline = Instant::now() + Duration::from_secs(60);
    let (mut addr, mut token) = (None, None);
    let mut seen = String::new();
    while addr.is_none() || token.is_none() {
        let left = deadline.saturating_duration_since(Instant::now());
        let line = rx
            .recv_timeout(left)
            .unwrap_or_else(|_| panic!("no dashboard line in 60 s:\n{seen}"));
        seen.push_str(&line);
        seen.push('\n');
        if let Some(url) = line.strip_prefix("dashboard: http://") {
            addr = Some(url.trim_end_matches('/').parse().unwrap());
        }
        if let Some(t) = line.strip_prefix("dashboard token: ") {
            token = Some(t.split_whitespace().next().unwrap().to_owned());
        }
    }
    // Keep draining stderr so the child never blocks on a full pipe.
    std::thread::spawn(move || while rx.recv().is_ok() {});
    Run {
        child,
        addr: addr.unwrap(),
        token: token.unwrap(),
        _dir: dir,
        run_dir,
    }
}

fn run_file(run: &Run) -> PathBuf {
    run.run_dir.join(format!("run-{}.json", run.addr.port()))
}

fn vm_rss_kb(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap()
}

type Ws = tungstenite::WebSocket<tungstenite::stream::MaybeTlsStream<TcpStream>>;

fn ws(addr: SocketAddr) -> Ws {
    let (mut socket, _) = tungstenite::connect(format!("ws://{addr}/ws")).unwrap();
    if let tungstenite::stream::MaybeTlsStream::Plain(s) = socket.get_mut() {
        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    }
    socket
}

/// The next sample's `seq`.
fn next_seq(socket: &mut Ws) -> u64 {
    loop {
        if let tungstenite::Message::Text(t) = socket.read().unwrap() {
            let v: serde_json::Value = serde_json::from_str(t.as_str()).unwrap();
            if v["type"] == "sample" {
                return v["seq"].as_u64().unwrap();
            }
        }
    }
}

fn post(addr: SocketAddr, token: Option<&str>, path: &str, body: &[u8]) -> u16 {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    let token = token.map_or(String::new(), |t| format!("X-Exoglove-Token: {t}\r\n"));
    let head = format!(
        "POST {path} HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\n{token}Content-Length: {}\r\nConnection: close\r\n\r\n",
        body.len()
    );
    s.write_all(head.as_bytes()).unwrap();
    let _ = s.write_all(body);
    let mut out = Vec::new();
    let _ = s.read_to_end(&mut out);
    String::from_utf8_lossy(&out)
        .split(' ')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0)
}

fn mode(p: &Path) -> u32 {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(p).unwrap().permissions().mode() & 0o777
}

#[test]
fn the_run_file_is_private_holds_the_token_and_goes_with_the_server() {
    let mut run = start();
    let path = run_file(&run);
    assert_eq!(mode(&path), 0o600);
    assert_eq!(mode(&run.run_dir), 0o700);
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(info["schema_version"], 1);
    assert_eq!(info["token"], run.token.as_str());
    assert_eq!(info["url"], format!("http://{}", run.addr));
    // `--device sim` names the simulator's pseudo-terminal, so that
    // `exoglove stop --device serial:/dev/pts/N` finds this run.
    let device = info["device"].as_str().unwrap();
    assert!(device.starts_with("serial:/dev/pts/"), "{device}");
    assert_eq!(info["pid"], run.child.id());
    // The token works, its absence does not.
    let pause = br#"{"for_s":0}"#;
    assert_eq!(post(run.addr, None, "/api/force/pause", pause), 403);
    assert_eq!(
        post(
            run.addr,
            Some("0".repeat(32).as_str()),
            "/api/force/pause",
            pause
        ),
        403
    );
    assert_eq!(
        post(run.addr, Some(&run.token), "/api/force/pause", pause),
        200
    );
    // Ctrl-C once the pipeline streams (its handler is installed by then):
    // the server shuts down and takes its run file with it.
    next_seq(&mut ws(run.addr));
    let killed = Command::new("kill")
        .args(["-INT", &run.child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let deadline = Instant::now() + Duration::from_secs(30);
    let status = loop {
        if let Some(status) = run.child.try_wait().unwrap() {
            break status;
        }
        assert!(
            Instant::now() < deadline,
            "exoglove run did not stop on SIGINT"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.code().is_some(), "killed by the signal: {status:?}");
    assert!(!path.exists(), "the run file outlived the server");
}

#[test]
fn a_two_megabyte_calibration_is_refused_at_once_and_the_stream_has_no_gap() {
    let run = start();
    let mut client = ws(run.addr);
    let first = next_seq(&mut client);
    // 40 000 postures, about 2 MB: what kept a core busy for five minutes.
    let posture = r#"{"theta_deg":30,"alpha_deg":[58.31,58.32,58.33]}"#;
    let big = format!(
        r#"{{"joints":{{"index.pip":[{}]}}}}"#,
        vec![posture; 40_000].join(",")
    );
    assert!(big.len() > 1_900_000, "{}", big.len());
    let t = Instant::now();
    let code = post(run.addr, Some(&run.token), "/api/calibrate", big.as_bytes());
    let refused_in = t.elapsed();
    assert_eq!(code, 413);
    assert!(refused_in < Duration::from_secs(10), "{refused_in:?}");
    eprintln!("refused in {refused_in:?}");
    // Every sample published meanwhile reached the client: the published
    // seq has no gap from before the request to well after it.
    let mut last = first;
    for _ in 0..500 {
        let seq = next_seq(&mut client);
        assert_eq!(seq, last + 1, "a gap in the stream after {last}");
        last = seq;
    }
}

#[test]
fn twenty_clients_holding_fifteen_megabyte_partial_frames_cost_little_memory() {
    let run = start();
    let pid = run.child.id();
    let before_kb = vm_rss_kb(pid);
    let mut sockets = Vec::new();
    for _ in 0..20 {
        let mut client = ws(run.addr);
        next_seq(&mut client);
        let tungstenite::stream::MaybeTlsStream::Plain(s) = client.get_ref() else {
            unreachable!()
        };
        let mut s = s.try_clone().unwrap();
        s.set_write_timeout(Some(Duration::from_secs(5))).unwrap();
        // A masked binary frame announcing 16 MB, then 15 MB of it.
        let mut head = vec![0x82, 0x80 | 127];
        head.extend_from_slice(&(16u64 << 20).to_be_bytes());
        head.extend_from_slice(&[9, 8, 7, 6]);
        let _ = s.write_all(&head);
        let chunk = vec![0x55u8; 1 << 20];
        for _ in 0..15 {
            if s.write_all(&chunk).is_err() {
                break; // refused: the server closed this client
            }
        }
        sockets.push((client, s));
    }
    let after_kb = vm_rss_kb(pid);
    eprintln!("VmRSS {before_kb} kB before, {after_kb} kB with 20 partial-frame clients");
    assert!(after_kb < 50 * 1024, "VmRSS {after_kb} kB");
    // Still serving.
    let mut client = ws(run.addr);
    next_seq(&mut client);
}
