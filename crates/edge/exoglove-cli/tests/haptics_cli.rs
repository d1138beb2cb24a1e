//! Haptics commands from an application, end to end: this test is the
//! client process, talking UDP JSON lines to a real `exoglove run
//! --force-feedback --haptics-in`, reading the stream it publishes
//! (`--udp-out`, with the simulated glove's force-sensor readings and the
//! force state) and, for the hostile client, the glove's own command log.
//!
//! Every check is in device time or in logic; deadlines are generous; every
//! process is stopped by the test; loopback only.
#![allow(
    clippy::float_cmp,
    reason = "a vented or reset set-point is exactly 0.0"
)]

mod support;

use serde_json::{Value, json};
use std::ffi::OsStr;
use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use support::{HapticsClient as Client, Kill, Lines, command, haptics_endpoint, json_lines};

/// Samples from `--udp-out`, collected by a thread.
struct Stream {
    samples: Arc<Mutex<Vec<Value>>>,
    port: u16,
}

impl Stream {
    fn new() -> Stream {
        let (sock, _) = support::udp_receiver(Duration::from_millis(200));
        let port = sock.local_addr().unwrap().port();
        let samples = Arc::new(Mutex::new(Vec::new()));
        let sink = Arc::clone(&samples);
        std::thread::spawn(move || {
            let mut buf = vec![0u8; 65_536];
            loop {
                let Ok(n) = sock.recv(&mut buf) else {
                    if Arc::strong_count(&sink) == 1 {
                        return;
                    }
                    continue;
                };
                for line in buf[..n].split(|&b| b == b'\n') {
                    if let Ok(v) = serde_json::from_slice::<Value>(line)
                        && v["type"] == "sample"
                    {
                        sink.lock()
                            .unwrap_or_else(std::sync::PoisonError::into_inner)
                            .push(v);
                    }
                }
            }
        });
        Stream { samples, port }
    }

    fn latest(&self) -> Option<Value> {
        self.samples
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .last()
            .cloned()
    }

    /// `f` of the samples so far, without copying them (a loop that looks
    /// at the stream often would otherwise spend its time cloning it).
    fn with<R>(&self, f: impl FnOnce(&[Value]) -> R) -> R {
        f(&self
            .samples
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner))
    }

    fn snapshot(&self) -> Vec<Value> {
        self.samples
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .clone()
    }

    /// Waits until a sample satisfies `pred` (at most `within`).
    fn wait(&self, within: Duration, what: &str, pred: impl Fn(&Value) -> bool) -> Value {
        let t = Instant::now();
        while t.elapsed() < within {
            if let Some(s) = self.latest()
                && pred(&s)
            {
                return s;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        panic!(
            "{what}: not in the stream within {within:?}; latest {:?}",
            self.latest()
        );
    }
}

/// `exoglove run` with haptics on `127.0.0.1:0`; returns the process, the
/// haptics address and the token (both from its stderr), and its stderr
/// and stdout lines (these after `stdout: `).
fn start_run(device: &str, stream: &Stream, extra: &[&str]) -> (Kill, String, String, Lines) {
    let mut child = command()
        .args(["run", "--device", device, "--no-web", "--force-feedback"])
        .args(["--haptics-in", "127.0.0.1:0", "--duration", "300"])
        .args(["--udp-out", &format!("127.0.0.1:{}", stream.port)])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let lines = Lines::new();
    lines.collect(child.stderr.take().unwrap(), "");
    lines.collect(child.stdout.take().unwrap(), "stdout: ");
    let kill = Kill(child);
    let l = lines.wait_for(
        Duration::from_secs(90),
        Duration::from_millis(20),
        "no haptics line from run",
        |l| l.starts_with("haptics:"),
    );
    let (addr, token) = haptics_endpoint(&l);
    (kill, addr, token, lines)
}

fn joint_index(sample: &Value, joint: &str) -> usize {
    sample["force"]["joints"]
        .as_array()
        .unwrap()
        .iter()
        .position(|j| j == joint)
        .unwrap()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

#[test]
fn a_commanded_3_n_reaches_the_force_sensor_and_the_lease_ends_it_in_time() {
    // A host that lost its link on an overloaded machine latches a Stop of
    // its own (no force until a user re-arms): then the run starts afresh.
    // Seen up to three times in a row at a load average of 12.
    const ATTEMPTS: usize = 6;
    for attempt in 1..=ATTEMPTS {
        match commanded_force_once() {
            Ok(()) => return,
            Err(why) if attempt < ATTEMPTS => eprintln!("attempt {attempt}: {why}; again"),
            Err(why) => panic!("{why}"),
        }
    }
}

fn commanded_force_once() -> Result<(), String> {
    let stream = Stream::new();
    // An empty scene: once the client's lease ends nothing else commands
    // the joint, so it must come back to zero force and a released brake.
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("empty.toml");
    std::fs::write(
        &scene,
        "# no objects: only the application commands force\n",
    )
    .unwrap();
    let scene = scene.to_str().unwrap();
    let (_run, addr, token, err) =
        start_run("sim", &stream, &["--script", "hold", "--scene", scene]);
    let first = stream.wait(Duration::from_secs(60), "force state", |s| {
        s["force"].is_object()
    });
    let pip = joint_index(&first, "index.pip");
    let mut app = Client::with_token(&addr, &token);
    let a = app.send(json!({"op":"claim","client":"e2e","ttl_ms":1000}));
    assert_eq!(a["ok"], true, "{a}");
    // A second client is refused, naming the holder.
    let mut other = Client::with_token(&addr, &token);
    let b = other.send(json!({"op":"claim","client":"intruder"}));
    assert_eq!(b["ok"], false, "{b}");
    assert_eq!(b["code"], "held");
    assert!(b["holder"].as_str().unwrap().contains("e2e"), "{b}");
    // Hold 3 N on index.pip (leases of 200 ms, renewed every 40 ms) until
    // the stream shows 700 ms of device time in which index.pip was the
    // client's throughout (a watchdog trip of a loaded machine vents and
    // interrupts it: then it goes on).
    let ttl_us = 200_000.0;
    let t0 = Instant::now();
    let (expires_us, steady, samples) = loop {
        if t0.elapsed() > Duration::from_secs(150) {
            let modes: std::collections::BTreeMap<String, usize> = stream
                .snapshot()
                .iter()
                .rev()
                .take(5000)
                .fold(Default::default(), |mut m, s| {
                    *m.entry(format!(
                        "{}/{}",
                        s["force"]["mode"], s["force"]["joint_mode"][pip]
                    ))
                    .or_default() += 1;
                    m
                });
            panic!(
                "no 700 ms of steady client force in 150 s: modes of the last 5000 samples {modes:?}\n{}",
                err.joined()
            );
        }
        let a = app.send(json!({"op":"force","joint":"index.pip","force_n":3.0,"ttl_ms":200}));
        if a["code"] == "not_holder" {
            assert_eq!(
                app.send(json!({"op":"claim","client":"e2e","ttl_ms":1000}))["ok"],
                true
            );
            continue;
        }
        std::thread::sleep(Duration::from_millis(40));
        if a["ok"] != true {
            assert_eq!(a["code"], "inhibited", "{a}");
            if a["reason"]
                .as_str()
                .is_some_and(|r| r.contains("Stop is latched"))
            {
                let log = err
                    .lock()
                    .iter()
                    .rev()
                    .take(12)
                    .rev()
                    .cloned()
                    .collect::<Vec<_>>()
                    .join("\n");
                return Err(format!(
                    "the host latched a Stop: {a}\nthe run's last lines:\n{log}"
                ));
            }
            continue;
        }
        let expires_us = f(&a["expires_us"]);
        let sent_us = expires_us - ttl_us;
        // The last 700 ms of device time before this command, read from the
        // end of the stream in place.
        let found = stream.with(|samples| {
            let run: Vec<&Value> = samples
                .iter()
                .rev()
                .take_while(|s| f(&s["device_time_us"]) > sent_us - 700_000.0)
                .filter(|s| f(&s["device_time_us"]) <= sent_us)
                .collect();
            let client = run
                .iter()
                .all(|s| s["force"]["joint_mode"][pip] == "client");
            if run.len() <= 300 || !client {
                return None;
            }
            let mut steady: Vec<f64> = run
                .iter()
                .filter(|s| f(&s["device_time_us"]) > sent_us - 300_000.0)
                .map(|s| f(&s["forces_n"][pip]))
                .collect();
            steady.reverse();
            // Steady state: the force has stopped changing over the last
            // 300 ms of device time (on a loaded machine the loop may take
            // longer to settle; that is not what this test measures).
            let half = steady.len() / 2;
            let mean_of = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
            (steady.len() > 100
                && (mean_of(&steady[..half]) - mean_of(&steady[half..])).abs() < 0.005)
                .then_some(steady)
        });
        if let Some(steady) = found {
            break (expires_us, steady, stream.latest().unwrap());
        }
    };
    assert!(steady.len() > 100, "{} steady samples", steady.len());
    let mean = steady.iter().sum::<f64>() / steady.len() as f64;
    assert!(
        (mean - 3.0).abs() <= 0.03,
        "index.pip's force sensor reads {mean:.4} N in steady state, commanded 3 N"
    );
    let s = &samples;
    assert_eq!(s["force"]["joint_mode"][pip], "client", "{s}");
    assert_eq!(s["force"]["mode"], "active", "{s}");
    assert!(s["force"]["holder"].as_str().unwrap().contains("e2e"));
    // The lease runs out: within ttl + 20 ms of device time the joint's
    // set-point, its commanded pressure and its brake are zero; the tendon
    // force then falls as the muscle vents (the simulated muscle's pressure
    // lag is 30 ms), below 0.25 N three time constants later.
    let tau_us = exoglove_sim::hardware::PRESSURE_TAU_US;
    stream.wait(Duration::from_secs(30), "samples after the lease", |s| {
        f(&s["device_time_us"]) > expires_us + 20_000.0 + 4.0 * tau_us
    });
    let after: Vec<Value> = stream
        .snapshot()
        .into_iter()
        .filter(|s| f(&s["device_time_us"]) >= expires_us + 20_000.0)
        .collect();
    assert!(!after.is_empty());
    for s in &after {
        let t = f(&s["device_time_us"]);
        assert_eq!(f(&s["force"]["setpoint_n"][pip]), 0.0, "{s}");
        assert_eq!(f(&s["force"]["pressure_kpa"][pip]), 0.0, "{s}");
        assert_eq!(s["force"]["braked"][pip], false, "{s}");
        assert_ne!(s["force"]["joint_mode"][pip], "client");
        let measured = f(&s["forces_n"][pip]);
        if t >= expires_us + 20_000.0 + 3.0 * tau_us {
            assert!(
                measured.abs() < 0.25,
                "at device time {t} (lease ended {expires_us}) index.pip still reads {measured} N"
            );
        }
    }
    assert!(app.send(json!({"op":"release"}))["ok"] == true);
    let b = other.send(json!({"op":"claim","client":"next"}));
    assert_eq!(b["ok"], true, "free after release: {b}");
    drop(err);
    Ok(())
}

/// A simulated glove with its command log (device time, what it accepted).
fn start_sim(dir: &Path) -> (Kill, String, PathBuf) {
    let log = dir.join("log.jsonl");
    let link = dir.join("pty");
    let args = ["--script", "hold", "--duration", "120", "--link"].map(OsStr::new);
    let (sim, _) = support::start_sim(args.into_iter().chain([
        link.as_os_str(),
        OsStr::new("--log-commands"),
        log.as_os_str(),
    ]));
    (sim, format!("serial:{}", link.display()), log)
}

#[test]
fn a_hostile_client_never_passes_the_limits_nor_stalls_the_stream() {
    let dir = tempfile::tempdir().unwrap();
    let (_sim, device, log) = start_sim(dir.path());
    let stream = Stream::new();
    let (mut run, addr, token, err) = start_run(&device, &stream, &[]);
    stream.wait(Duration::from_secs(60), "force state", |s| {
        s["force"].is_object()
    });
    let mut c = Client::with_token(&addr, &token);
    assert_eq!(
        c.send(json!({"op":"claim","client":"hostile","ttl_ms":1000}))["ok"],
        true
    );
    let bad = [
        r#"{"op":"force","joint":"index.pip","force_n":1e9,"ttl_ms":1000}"#,
        r#"{"op":"force","joint":"index.pip","force_n":-3,"ttl_ms":1000}"#,
        r#"{"op":"force","joint":"index.pip","force_n":NaN}"#,
        r#"{"op":"force","joint":"index.nope","force_n":3}"#,
        r#"{"op":"force","joint":"index.pip","force_n":"3"}"#,
        r#"{"op":"torque","joint":"index.pip","torque_nmm":1e12}"#,
        r#"{"op":"force","joint":"index.pip","force_n":3,"ttl_ms":100000}"#,
        r#"not json at all"#,
    ];
    for b in bad {
        let mut v: Value = match serde_json::from_str(b) {
            Ok(v) => v,
            Err(_) => {
                c.sock.send(b.as_bytes()).unwrap();
                continue;
            }
        };
        v["token"] = json!(token);
        let a = c.send(v);
        assert_eq!(a["ok"], false, "{b} accepted: {a}");
        assert!(a["reason"].as_str().is_some_and(|r| !r.is_empty()));
    }
    // A flood: 20 000 commands as fast as this machine sends them (about
    // 10 kHz and more), each asking the limit on every index joint, mixed
    // with garbage; answers are not read (the socket's buffer overflows).
    let flood = UdpSocket::bind("127.0.0.1:0").unwrap();
    flood.connect(&addr).unwrap();
    let start_us = f(&stream.latest().unwrap()["device_time_us"]);
    for k in 0..20_000u32 {
        let joint = ["index.mp", "index.pip", "index.dip"][k as usize % 3];
        let msg = match k % 4 {
            0 => format!(
                "{{\"op\":\"force\",\"joint\":\"{joint}\",\"force_n\":1e300,\"token\":\"{token}\"}}"
            ),
            1 => format!(
                "{{\"op\":\"force\",\"joint\":\"{joint}\",\"force_n\":15,\"token\":\"{token}\"}}"
            ),
            2 => "{\"op\":".repeat(200),
            _ => format!(
                "{{\"op\":\"brake\",\"joint\":\"{joint}\",\"lock\":true,\"token\":\"{token}\"}}"
            ),
        };
        let _ = c.sock.send(msg.as_bytes());
        let _ = flood.send(b"{\"op\":\"claim\",\"client\":\"second\"}");
        if k.is_multiple_of(10) {
            std::thread::sleep(Duration::from_micros(500));
        }
    }
    let end_us = f(&stream.latest().unwrap()["device_time_us"]);
    // Let the stream run on a little, then stop the run (it vents).
    stream.wait(Duration::from_secs(30), "samples after the flood", |s| {
        f(&s["device_time_us"]) > end_us + 300_000.0
    });
    // The flood's answers filled this client's receive buffer: drain it,
    // or the next answer would find it full and be dropped by the kernel.
    c.sock
        .set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let mut buf = vec![0u8; 65_536];
    while c.sock.recv(&mut buf).is_ok() {}
    c.sock
        .set_read_timeout(Some(Duration::from_secs(30)))
        .unwrap();
    assert_eq!(
        c.send(json!({"op":"claim","client":"hostile","ttl_ms":1000}))["ok"],
        true
    );
    let mut second = Client::with_token(&addr, &token);
    let b = second.send(json!({"op":"claim","client":"second"}));
    assert_eq!(b["code"], "held", "{b}");
    let _ = Command::new("kill")
        .args(["-s", "INT", &run.0.id().to_string()])
        .status();
    let t = Instant::now();
    while run.0.try_wait().unwrap().is_none() && t.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(20));
    }
    // The glove's side: every Actuate within the pressure limit, no watchdog trip.
    let lines: Vec<Value> = json_lines(&log);
    let actuates: Vec<&Value> = lines.iter().filter(|l| l["command"] == "Actuate").collect();
    assert!(actuates.len() > 100, "{} Actuates", actuates.len());
    let peak = actuates
        .iter()
        .map(|l| f(&l["max_setpoint_kpa"]))
        .fold(0.0, f64::max);
    assert!(peak > 0.0, "the flood's valid commands did drive force");
    assert!(
        peak <= 400.0,
        "a pressure of {peak} kPa passed the 400 kPa limit"
    );
    // (The glove's watchdog may trip on a loaded machine whatever the
    // client does, and before force is on; a trip only vents, so it is not
    // asserted on here.)
    // The host's side: the stream went on through the flood and after it
    // (device time advanced; the listener still answered the holder at
    // once), and no set-point passed the limit. (Samples lost between the
    // glove and a host on an overloaded machine are not asserted on: they
    // happen without any client.)
    let report = err.joined();
    assert!(
        report.lines().any(|l| l.starts_with("stdout: published")),
        "no summary:\n{report}"
    );
    let samples = stream.snapshot();
    let during: Vec<&Value> = samples
        .iter()
        .filter(|s| (start_us..=end_us).contains(&f(&s["device_time_us"])))
        .collect();
    assert!(during.len() > 10);
    for s in &samples {
        if let Some(sp) = s["force"]["setpoint_n"].as_array() {
            for x in sp {
                assert!(f(x) <= 15.0 + 1e-9, "set-point {x} N past the limit: {s}");
            }
        }
        if let Some(p) = s["force"]["pressure_kpa"].as_array() {
            for x in p {
                assert!(f(x) <= 400.0 + 1e-9, "{s}");
            }
        }
    }
}

#[test]
fn the_python_virtual_wall_client_claims_pushes_and_releases() {
    let ok = Command::new("python3").arg("--version").status();
    assert!(
        ok.is_ok_and(|s| s.success()),
        "python3 is needed to test examples/clients/python (install it: apt-get install -y python3)"
    );
    // The stream goes to the client's port; this test watches the glove's side by claiming after it.
    let port = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let stream = Stream {
        samples: Arc::new(Mutex::new(Vec::new())),
        port,
    };
    let (_run, addr, token, err) = start_run("sim", &stream, &["--script", "open-close"]);
    let script = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../examples/clients/python/exoglove_wall.py");
    let out = Command::new("python3")
        .arg(script)
        .args(["--stream-port", &port.to_string(), "--haptics", &addr])
        .args(["--wall-deg", "10", "--duration", "6"])
        .env("EXOGLOVE_TOKEN", &token)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}\n{}",
        String::from_utf8_lossy(&out.stderr),
        err.joined()
    );
    let summary: Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    assert!(f(&summary["accepted"]) > 10.0, "{summary}");
    assert!(
        f(&summary["peak_force_n"]) > 0.0,
        "the finger never reached the wall: {summary}"
    );
    assert_eq!(summary["released"], true, "{summary}");
    // Released: another client gets the glove at once.
    let mut next = Client::with_token(&addr, &token);
    assert_eq!(
        next.send(json!({"op":"claim","client":"after"}))["ok"],
        true
    );
}

#[test]
fn the_virtual_wall_force_is_proportional_to_penetration() {
    let code = "import sys; sys.path.insert(0, sys.argv[1]); from exoglove_wall import wall_force_n as w; \
                assert w(25, 30, 0.2, 5) == 0; assert abs(w(40, 30, 0.2, 5) - 2.0) < 1e-12; \
                assert w(90, 30, 0.2, 5) == 5; assert w(float('nan'), 30, 0.2, 5) == 0; print('ok')";
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../examples/clients/python");
    let out = Command::new("python3")
        .args(["-c", code])
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
