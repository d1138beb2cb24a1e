//! Running the `exoglove` binary as a user would, for the CLI integration
//! tests (`mod support;` in each test file): the binary's command, a child
//! killed on drop, its output lines collected by a thread, the simulated
//! glove as its own process, loopback sockets and a haptics client.
//!
//! Each test file uses part of it.
#![allow(dead_code, reason = "each test file uses part of the shared support")]

use serde_json::{Value, json};
use std::ffi::OsStr;
use std::io::{BufRead, BufReader, Read};
use std::net::UdpSocket;
use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

/// The `exoglove` binary, as a command to add arguments to.
pub fn command() -> Command {
    Command::new(env!("CARGO_BIN_EXE_exoglove"))
}

/// Runs `exoglove ARGS` to the end.
pub fn exoglove(args: &[&str]) -> Output {
    command().args(args).output().expect("run exoglove")
}

/// Runs `exoglove ARGS`, asserts it succeeded and returns its stdout.
pub fn ok(args: &[&str]) -> String {
    let o = exoglove(args);
    assert!(
        o.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

/// [`ok`], with stdout parsed as JSON.
pub fn json(args: &[&str]) -> Value {
    serde_json::from_str(&ok(args)).unwrap()
}

/// Runs `exoglove ARGS`, asserts it failed as bad input (status 2) and
/// returns the error. A command's error is one line on stderr, and that
/// line is returned. An error of the command line itself is clap's, printed
/// whole (it ends with clap's pointer to `--help`, and shows the usage line
/// for a missing or unexpected argument): then its first paragraph is
/// returned (`error: ...` naming the argument, and the lines that go with
/// it: the missing arguments, the possible values), so the caller's checks
/// apply to the error alone.
pub fn bad_input(args: &[&str]) -> String {
    let o = exoglove(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {o:?}");
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(err.starts_with("error: "), "{err}");
    if err
        .trim_end()
        .ends_with("For more information, try '--help'.")
    {
        let (error, _) = err.split_once("\n\n").expect("clap's paragraphs");
        return error.to_owned() + "\n";
    }
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    err
}

/// A finished command's stderr, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A finished command's stdout, as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A child process, killed (and waited for) when dropped, so that no test
/// leaves one behind, whatever it panics on.
pub struct Kill(pub Child);

impl Drop for Kill {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `exoglove sim ARGS` (stdout read, stderr discarded), killed when
/// dropped, with the first word of the first line it printed: the device
/// string to open it by (`serial:/dev/pts/N`, `udp:127.0.0.1:PORT`).
pub fn start_sim<S: AsRef<OsStr>>(args: impl IntoIterator<Item = S>) -> (Kill, String) {
    let mut child = command()
        .arg("sim")
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let device = line
        .split_whitespace()
        .next()
        .unwrap_or_default()
        .to_owned();
    (Kill(child), device)
}

/// The lines a child prints, collected by a thread per pipe, for a test to
/// look at while the child runs (the pipe is drained to its end, so the
/// child never blocks on it).
#[derive(Clone, Default)]
pub struct Lines(Arc<Mutex<Vec<String>>>);

impl Lines {
    /// No lines yet.
    pub fn new() -> Lines {
        Lines::default()
    }

    /// Collects every line of `from` (until it closes), each with `prefix`
    /// before it (`""` for none).
    pub fn collect(&self, from: impl Read + Send + 'static, prefix: &'static str) {
        let sink = Arc::clone(&self.0);
        std::thread::spawn(move || {
            for l in BufReader::new(from).lines().map_while(Result::ok) {
                sink.lock()
                    .unwrap_or_else(PoisonError::into_inner)
                    .push(format!("{prefix}{l}"));
            }
        });
    }

    /// The lines so far (a panicked reader's too).
    pub fn lock(&self) -> MutexGuard<'_, Vec<String>> {
        self.0.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// The lines so far, one string.
    pub fn joined(&self) -> String {
        self.lock().join("\n")
    }

    /// Waits (at most `within`, looking every `every`) for a line that
    /// satisfies `pred`, and returns it; panics saying `what` and showing
    /// the lines when none came.
    pub fn wait_for(
        &self,
        within: Duration,
        every: Duration,
        what: &str,
        pred: impl Fn(&str) -> bool,
    ) -> String {
        let t = Instant::now();
        loop {
            let found = self.lock().iter().find(|l| pred(l)).cloned();
            if let Some(l) = found {
                return l;
            }
            assert!(
                t.elapsed() < within,
                "{what}: not printed within {within:?}:\n{}",
                self.joined()
            );
            std::thread::sleep(every);
        }
    }
}

/// The stderr of `child`, collected (see [`Lines`]).
pub fn stderr_lines(child: &mut Child) -> Lines {
    let lines = Lines::new();
    lines.collect(child.stderr.take().expect("stderr piped"), "");
    lines
}

/// A UDP socket on a free loopback port, reading with `read_timeout`, and
/// its address (`127.0.0.1:PORT`) for `--udp-out`.
pub fn udp_receiver(read_timeout: Duration) -> (UdpSocket, String) {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    s.set_read_timeout(Some(read_timeout)).unwrap();
    let a = s.local_addr().unwrap().to_string();
    (s, a)
}

/// A free loopback TCP port (bound, then let go).
pub fn free_tcp_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A free loopback UDP address, `127.0.0.1:PORT`, nobody listens on yet
/// (bound, then let go).
pub fn free_udp_addr() -> String {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    s.local_addr().unwrap().to_string()
}

/// Every line of a JSON-lines file that parses (a last line still being
/// written is skipped); none when the file is not there yet.
pub fn json_lines(path: &Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect()
}

/// The haptics listener's address and the token from the line `run`
/// prints about haptics (`haptics: commands from applications on JSON
/// lines on udp ADDR, ...; every message carries token TOKEN`).
pub fn haptics_endpoint(line: &str) -> (String, String) {
    let addr = line
        .split("JSON lines on udp ")
        .nth(1)
        .and_then(|r| r.split([',', ';']).next())
        .unwrap()
        .trim()
        .to_owned();
    let token = line.rsplit("token ").next().unwrap().trim().to_owned();
    (addr, token)
}

/// A haptics client on its own UDP socket, talking JSON lines to a run's
/// listener.
pub struct HapticsClient {
    /// The socket, connected to the listener.
    pub sock: UdpSocket,
    token: Option<String>,
    id: u64,
    unnumbered: bool,
}

impl HapticsClient {
    /// A client of the listener at `addr` that sends messages as given
    /// (answers are awaited for 30 s).
    pub fn new(addr: &str) -> HapticsClient {
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        sock.connect(addr).unwrap();
        sock.set_read_timeout(Some(Duration::from_secs(30)))
            .unwrap();
        HapticsClient {
            sock,
            token: None,
            id: 0,
            unnumbered: false,
        }
    }

    /// The same, adding `token` to every message that carries none.
    pub fn with_token(addr: &str, token: &str) -> HapticsClient {
        HapticsClient {
            token: Some(token.to_owned()),
            ..HapticsClient::new(addr)
        }
    }

    /// The same, also taking an answer with no id (to a message refused
    /// before its id was read) as the answer awaited.
    pub fn unnumbered_answers(mut self) -> HapticsClient {
        self.unnumbered = true;
        self
    }

    /// Sends `msg` with a new id (and the token, see [`Self::with_token`])
    /// and returns its answer.
    pub fn send(&mut self, mut msg: Value) -> Value {
        self.id += 1;
        msg["id"] = json!(self.id);
        if let Some(t) = &self.token
            && msg.get("token").is_none()
        {
            msg["token"] = json!(t);
        }
        self.sock.send(msg.to_string().as_bytes()).unwrap();
        self.answer(self.id)
    }

    /// The next answer to message `id` (earlier answers to other messages
    /// are skipped).
    pub fn answer(&self, id: u64) -> Value {
        let mut buf = vec![0u8; 65_536];
        loop {
            let n = self
                .sock
                .recv(&mut buf)
                .unwrap_or_else(|e| panic!("no answer to message {id}: {e}"));
            for line in buf[..n].split(|&b| b == b'\n') {
                if let Ok(v) = serde_json::from_slice::<Value>(line)
                    && (v["ack"] == json!(id) || (self.unnumbered && v["ack"].is_null()))
                {
                    return v;
                }
            }
        }
    }
}
