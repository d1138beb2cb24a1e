//! `exoglove replay` and the recording's `hello` sidecar, through the real
//! CLI: a recording from `exoglove run --device sim` (which calibrates
//! itself first, so its geometry is not the glove description's nominal
//! one) replays with the recorded calibration as the dashboard's `hello`,
//! and only samples on `--udp-out` (as live); a recording without a sidecar
//! replays as before, on the nominal geometry, with a note; a corrupt
//! sidecar is refused, naming the file. Everything binds 127.0.0.1 and
//! every child is killed on drop.

mod support;

use exoglove_glove::GloveDescription;
use exoglove_publish::message::{SCHEMA_VERSION, sample_json};
use exoglove_publish::sidecar::{sidecar_path, write_hello_sidecar};
use exoglove_publish::{CsvRecorder, HelloMsg, JointInfo, JointValue, Publisher, SampleMsg};
use serde_json::Value;
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;
use std::process::Stdio;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use support::{Kill, command};

/// One joint of the calibration table `exoglove run --device sim` prints.
#[derive(Debug)]
struct Fitted {
    name: String,
    h_mm: [f64; 4],
    e_max_deg: f64,
}

/// The calibration `exoglove run --device sim` made and printed (h to
/// 1e-4 mm, E_max to 1e-3 deg, phalanges to 0.01 mm).
#[derive(Debug)]
struct Table {
    joints: Vec<Fitted>,
    phalanx_mm: BTreeMap<String, BTreeMap<String, f64>>,
}

fn parse_table(stdout: &str, desc: &GloveDescription) -> Table {
    let names: Vec<String> = desc.joints.iter().map(|j| j.name.to_string()).collect();
    let mut joints = Vec::new();
    let mut phalanx_mm = BTreeMap::new();
    for line in stdout.lines() {
        let mut words = line.split_whitespace();
        let Some(first) = words.next() else { continue };
        if names.iter().any(|n| n == first) {
            let v: Vec<f64> = words.map(|w| w.parse().unwrap()).collect();
            joints.push(Fitted {
                name: first.to_owned(),
                h_mm: [v[0], v[1], v[2], v[3]],
                e_max_deg: v[4],
            });
        } else if let Some(rest) = line.strip_prefix("phalanges ") {
            // "phalanges index: dip 17.06, mp 44.36, pip 24.70 mm"
            let (finger, list) = rest.split_once(": ").unwrap();
            let m = list
                .trim_end_matches(" mm")
                .split(", ")
                .map(|kv| {
                    let (k, v) = kv.split_once(' ').unwrap();
                    (k.to_owned(), v.parse().unwrap())
                })
                .collect();
            phalanx_mm.insert(finger.to_owned(), m);
        }
    }
    assert_eq!(
        joints.len(),
        names.len(),
        "no calibration table in:\n{stdout}"
    );
    Table { joints, phalanx_mm }
}

/// `exoglove run --device sim --record CSV` for one second of a held hand;
/// returns the calibration it printed.
fn record_sim(csv: &Path, desc: &GloveDescription) -> Table {
    let out = command()
        .args([
            "run",
            "--device",
            "sim",
            "--no-web",
            "-q",
            "--script",
            "hold",
            "--duration",
            "1",
            "--record",
        ])
        .arg(csv)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    parse_table(&String::from_utf8(out.stdout).unwrap(), desc)
}

/// The largest difference between the fitted h and the nominal h, mm: the
/// calibration must differ from the description for the test to mean anything.
fn largest_departure_mm(table: &Table, desc: &GloveDescription) -> f64 {
    table
        .joints
        .iter()
        .flat_map(|f| {
            let nominal = desc.joint(&f.name).unwrap().nominal.h_mm;
            (0..4).map(move |i| (f.h_mm[i] - nominal[i]).abs())
        })
        .fold(0.0, f64::max)
}

/// What a replay published and printed.
struct Replayed {
    status: Option<i32>,
    stderr: String,
    /// What it printed on stdout (`replayed N samples`).
    stdout: String,
    /// Every JSON line received over `--udp-out`, in order.
    udp: Vec<Value>,
    /// The first message of a dashboard WebSocket (with `dashboard`).
    ws_first: Option<Value>,
}

/// `exoglove replay CSV --udp-out ADDR [--port 0]`, to its end (20 s at most).
fn replay(csv: &Path, dashboard: bool) -> Replayed {
    let (rx, addr) = support::udp_receiver(Duration::from_millis(100));
    let mut cmd = command();
    cmd.arg("replay")
        .arg(csv)
        .args(["--speed", "1", "--udp-out", &addr]);
    if dashboard {
        cmd.args(["--bind", "127.0.0.1", "--port", "0"]);
    }
    let mut child = Kill(
        cmd.stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let done = AtomicBool::new(false);
    let deadline = Instant::now() + Duration::from_secs(20);
    std::thread::scope(|scope| {
        // Datagrams are read while the replay runs, so none is dropped.
        let receiver = scope.spawn(|| {
            let mut buf = vec![0u8; 65_536];
            let mut got = Vec::new();
            loop {
                match rx.recv(&mut buf) {
                    Ok(n) => got.push(serde_json::from_slice::<Value>(&buf[..n]).unwrap()),
                    Err(_) if done.load(Ordering::Relaxed) || Instant::now() > deadline => {
                        return got;
                    }
                    Err(_) => {}
                }
            }
        });
        let mut stderr = BufReader::new(child.0.stderr.take().unwrap());
        let mut text = String::new();
        let mut ws_first = None;
        if dashboard {
            let mut line = String::new();
            while stderr.read_line(&mut line).unwrap() > 0 {
                if let Some(url) = line.trim().strip_prefix("dashboard: http://") {
                    let ws_url = format!("ws://{}ws", url);
                    let (mut socket, _) = tungstenite::connect(ws_url).unwrap();
                    if let tungstenite::stream::MaybeTlsStream::Plain(s) = socket.get_mut() {
                        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
                    }
                    loop {
                        if let tungstenite::Message::Text(t) = socket.read().unwrap() {
                            ws_first = Some(serde_json::from_str::<Value>(t.as_str()).unwrap());
                            break;
                        }
                    }
                    text.push_str(&line);
                    break;
                }
                text.push_str(&line);
                line.clear();
            }
        }
        stderr.read_to_string(&mut text).unwrap();
        let status = loop {
            if let Some(s) = child.0.try_wait().unwrap() {
                break s.code();
            }
            assert!(Instant::now() < deadline, "replay did not end: {text}");
            std::thread::sleep(Duration::from_millis(20));
        };
        let mut stdout = String::new();
        child
            .0
            .stdout
            .take()
            .unwrap()
            .read_to_string(&mut stdout)
            .unwrap();
        // Let the last datagrams arrive, then stop the receiver.
        std::thread::sleep(Duration::from_millis(200));
        done.store(true, Ordering::Relaxed);
        Replayed {
            status,
            stderr: text,
            stdout,
            udp: receiver.join().unwrap(),
            ws_first,
        }
    })
}

fn rows(csv: &Path) -> usize {
    std::fs::read_to_string(csv).unwrap().lines().count() - 1
}

/// The samples of a replay: replay itself reports publishing every row
/// (exactly), every UDP line is a sample (no hello, as live), in order and
/// never repeated. Loopback UDP may drop datagrams when the receiving thread
/// is starved on a loaded machine, so of the datagrams only at least half
/// must have arrived.
fn assert_samples(r: &Replayed, rows: usize) {
    assert!(
        r.stdout.contains(&format!("replayed {rows} samples")),
        "replay must publish every one of {rows} rows: {}",
        r.stdout
    );
    let udp = &r.udp;
    assert!(
        udp.iter().all(|m| m["type"] == "sample"),
        "only samples expected"
    );
    let seqs: Vec<u64> = udp.iter().map(|m| m["seq"].as_u64().unwrap()).collect();
    assert!(
        seqs.windows(2).all(|w| w[0] < w[1]),
        "samples out of order or repeated"
    );
    assert!(
        udp.len() * 2 >= rows && udp.len() <= rows,
        "{} of {rows} rows replayed",
        udp.len()
    );
}

fn hello_of(v: &Value) -> HelloMsg {
    assert_eq!(v["type"], "hello", "{v}");
    serde_json::from_value(v.clone()).unwrap()
}

#[test]
fn replay_sends_the_calibration_that_run_recorded() {
    let desc = GloveDescription::default_glove();
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("session.csv");
    let table = record_sim(&csv, &desc);
    assert!(largest_departure_mm(&table, &desc) > 0.5, "{table:?}");
    assert!(sidecar_path(&csv).exists(), "run wrote no sidecar");

    let r = replay(&csv, true);
    assert_eq!(r.status, Some(0), "{}", r.stderr);
    assert!(r.stderr.contains("calibration: recorded"), "{}", r.stderr);
    let hello = hello_of(r.ws_first.as_ref().unwrap());
    assert_eq!(hello.joints.len(), table.joints.len());
    for f in &table.joints {
        let j = hello.joints.iter().find(|j| j.name == f.name).unwrap();
        assert!(j.calibrated, "{}", f.name);
        for i in 0..4 {
            assert!(
                (j.h_mm[i] - f.h_mm[i]).abs() <= 5e-5 + 1e-9,
                "{} h{}: replayed {} vs recorded {}",
                f.name,
                i + 1,
                j.h_mm[i],
                f.h_mm[i]
            );
        }
        let e = j.e_max_deg.unwrap();
        assert!((e - f.e_max_deg).abs() <= 5e-4 + 1e-9, "{}: {e}", f.name);
    }
    for (finger, m) in &table.phalanx_mm {
        for (k, v) in m {
            let got = hello.phalanx_mm[finger][k];
            assert!((got - v).abs() <= 5e-3 + 1e-9, "{finger}.{k}: {got} vs {v}");
        }
    }
    assert_samples(&r, rows(&csv));
}

#[test]
fn a_run_recording_replays_with_its_sidecar_hello_on_the_dashboard() {
    let desc = GloveDescription::default_glove();
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("session.csv");
    let table = record_sim(&csv, &desc);
    // The geometry run measured with, from its calibration table: far from
    // the nominal one, so a replay on the nominal geometry cannot pass.
    assert!(largest_departure_mm(&table, &desc) > 0.5, "{table:?}");
    // The sidecar the recorder writes for this calibration (replacing the
    // one run wrote, if it did).
    let recorded = HelloMsg {
        schema_version: SCHEMA_VERSION,
        software_version: env!("CARGO_PKG_VERSION").to_owned(),
        device_id: Some("0000000000e50001".into()),
        firmware: Some("1.0.0".into()),
        joints: desc
            .joints
            .iter()
            .map(|spec| {
                let name = spec.name.to_string();
                let f = table.joints.iter().find(|f| f.name == name).unwrap();
                JointInfo {
                    name,
                    l1_mm: spec.nominal.l1_mm,
                    h_mm: f.h_mm,
                    calibrated: true,
                    e_max_deg: Some(f.e_max_deg),
                }
            })
            .collect(),
        phalanx_mm: table.phalanx_mm,
        handedness: None,
    };
    write_hello_sidecar(&csv, &recorded).unwrap();

    let r = replay(&csv, true);
    assert_eq!(r.status, Some(0), "{}", r.stderr);
    assert!(
        r.stderr.contains("calibration: recorded, from")
            && r.stderr.contains("8 of 8 joints calibrated")
            && !r.stderr.contains("note:"),
        "{}",
        r.stderr
    );
    // The dashboard's first message: the recorded hello, bit for bit.
    assert_eq!(hello_of(r.ws_first.as_ref().unwrap()), recorded);
    assert_samples(&r, rows(&csv));
}

/// A small recording written by the library, as an older exoglove left it.
fn library_recording(csv: &Path, n: u32) -> Vec<SampleMsg> {
    let mut rec = CsvRecorder::create(csv).unwrap();
    let samples: Vec<SampleMsg> = (0..n)
        .map(|seq| SampleMsg {
            seq,
            session: 1,
            device_time_us: 1_000 * u64::from(seq),
            capture_ns: 1_765_000_000_000_000_000 + 1_000_000 * u64::from(seq),
            publish_ns: 1_765_000_000_000_000_000 + 1_000_000 * u64::from(seq) + 500,
            joints: BTreeMap::from([(
                "index.pip".to_owned(),
                JointValue {
                    theta_rad: 0.5 + 1e-3 * f64::from(seq),
                    alpha_rad: 1.25,
                    ok: true,
                },
            )]),
            forces_n: vec![0.0],
            force: None,
        })
        .collect();
    for s in &samples {
        rec.publish(s, &sample_json(s)).unwrap();
    }
    rec.flush().unwrap();
    samples
}

#[test]
fn a_recording_without_a_sidecar_replays_as_before_with_a_one_line_note() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("old.csv");
    let samples = library_recording(&csv, 300);
    assert!(!sidecar_path(&csv).exists());
    let r = replay(&csv, true);
    assert_eq!(r.status, Some(0), "{}", r.stderr);
    let notes: Vec<&str> = r
        .stderr
        .lines()
        .filter(|l| l.starts_with("note:"))
        .collect();
    assert_eq!(notes.len(), 1, "{}", r.stderr);
    assert!(
        notes[0].contains("old.csv.hello.json") && notes[0].contains("glove description"),
        "{}",
        notes[0]
    );
    // The dashboard draws the glove description's nominal geometry.
    let hello = hello_of(r.ws_first.as_ref().unwrap());
    let desc = GloveDescription::default_glove();
    assert_eq!(hello.joints.len(), desc.joints.len());
    for (j, spec) in hello.joints.iter().zip(&desc.joints) {
        assert_eq!(j.name, spec.name.to_string());
        assert!(!j.calibrated && j.e_max_deg.is_none(), "{j:?}");
        // Bit for bit: JSON carries the shortest round-trip form.
        assert_eq!(
            j.h_mm.map(f64::to_bits),
            spec.nominal.h_mm.map(f64::to_bits),
            "{}",
            j.name
        );
    }
    // Only samples, as before: the recorded values, re-stamped publish_ns.
    assert_samples(&r, samples.len());
    for m in &r.udp {
        let mut got: SampleMsg = serde_json::from_value(m.clone()).unwrap();
        let want = &samples[got.seq as usize];
        assert!(got.publish_ns > want.publish_ns);
        got.publish_ns = want.publish_ns;
        assert_eq!(&got, want);
    }
}

#[test]
fn a_corrupt_or_foreign_sidecar_is_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("rec.csv");
    library_recording(&csv, 50);
    let side = sidecar_path(&csv);
    // Cut short, and the sidecar of another glove's recording.
    let foreign = HelloMsg {
        schema_version: SCHEMA_VERSION,
        software_version: "0.1.0".into(),
        device_id: None,
        firmware: None,
        joints: vec![JointInfo {
            name: "ring.pip".into(),
            l1_mm: 30.0,
            h_mm: [22.0, 7.0, 25.0, 10.5],
            calibrated: false,
            e_max_deg: None,
        }],
        phalanx_mm: BTreeMap::new(),
        handedness: None,
    };
    for (text, why) in [
        (
            "{\"type\": \"hello\", \"schema_version\": 1,\n  \"joi".to_owned(),
            "line 2",
        ),
        (
            exoglove_publish::message::hello_json(&foreign),
            "joint columns",
        ),
    ] {
        std::fs::write(&side, text).unwrap();
        let r = replay(&csv, false);
        assert_eq!(r.status, Some(2), "{}", r.stderr);
        assert_eq!(r.stderr.trim_end().lines().count(), 1, "{}", r.stderr);
        assert!(
            r.stderr.contains(&side.display().to_string())
                && r.stderr.contains(why)
                && r.stderr.contains("aside"),
            "{}",
            r.stderr
        );
        assert!(r.udp.is_empty(), "nothing is replayed");
    }
}

/// A hello of the recording's one joint (`index.pip`) with h1 = `h1_mm`.
fn index_hello(h1_mm: f64) -> HelloMsg {
    HelloMsg {
        schema_version: SCHEMA_VERSION,
        software_version: "0.1.0".into(),
        device_id: Some("00000000000000aa".into()),
        firmware: Some("1.0.0".into()),
        joints: vec![JointInfo {
            name: "index.pip".into(),
            l1_mm: 30.0,
            h_mm: [h1_mm, 7.0, 25.0, 10.5],
            calibrated: true,
            e_max_deg: Some(0.2),
        }],
        phalanx_mm: BTreeMap::new(),
        handedness: None,
    }
}

#[test]
fn a_recalibrated_recording_replays_each_hello_at_its_row() {
    use exoglove_publish::sidecar::HelloHistory;
    const ROWS: u32 = 50;
    const CHANGE: u64 = 40;
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("recal.csv");
    // 50 rows 300 ms apart (a 15 s replay), recalibrated before row 40.
    let (before, after) = (index_hello(22.0), index_hello(21.25));
    let mut rec = CsvRecorder::create(&csv).unwrap();
    rec.record_hello(&before).unwrap();
    let mut history = HelloHistory::starting(0, before.clone());
    for seq in 0..ROWS {
        if u64::from(seq) == CHANGE {
            history.record(&csv, CHANGE, &after).unwrap();
            write_hello_sidecar(&csv, &after).unwrap();
        }
        let s = SampleMsg {
            seq,
            session: 1,
            device_time_us: 300_000 * u64::from(seq),
            capture_ns: 1_765_000_000_000_000_000 + 300_000_000 * u64::from(seq),
            publish_ns: 1_765_000_000_000_000_000 + 300_000_000 * u64::from(seq) + 500,
            joints: BTreeMap::from([(
                "index.pip".to_owned(),
                JointValue {
                    theta_rad: 0.5,
                    alpha_rad: 1.25,
                    ok: true,
                },
            )]),
            forces_n: vec![],
            force: None,
        };
        rec.publish(&s, &sample_json(&s)).unwrap();
    }
    rec.flush().unwrap();
    drop(rec);
    let r = exoglove_publish::read_recording(&csv).unwrap();
    assert_eq!(r.hellos.len(), 2);
    assert_eq!(r.hello.as_ref(), Some(&after));

    let mut child = Kill(
        command()
            .arg("replay")
            .arg(&csv)
            .args(["--speed", "1", "--bind", "127.0.0.1", "--port", "0"])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let mut stderr = BufReader::new(child.0.stderr.take().unwrap());
    let mut line = String::new();
    let url = loop {
        line.clear();
        assert!(
            stderr.read_line(&mut line).unwrap() > 0,
            "no dashboard line"
        );
        if let Some(u) = line.trim().strip_prefix("dashboard: http://") {
            break u.to_owned();
        }
    };
    let (mut ws, _) = tungstenite::connect(format!("ws://{url}ws")).unwrap();
    if let tungstenite::stream::MaybeTlsStream::Plain(s) = ws.get_mut() {
        s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    }
    // The hellos and the samples in the order the dashboard got them.
    let mut got: Vec<Value> = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(90);
    while Instant::now() < deadline {
        let Ok(tungstenite::Message::Text(t)) = ws.read() else {
            break;
        };
        let v: Value = serde_json::from_str(t.as_str()).unwrap();
        let last_sample = v["type"] == "sample" && v["seq"] == ROWS - 1;
        if v["type"] != "status" {
            got.push(v);
        }
        if last_sample {
            break;
        }
    }
    let hellos: Vec<(usize, HelloMsg)> = got
        .iter()
        .enumerate()
        .filter(|(_, v)| v["type"] == "hello")
        .map(|(i, v)| (i, hello_of(v)))
        .collect();
    assert_eq!(hellos.len(), 2, "{got:?}");
    // Connected before the change (it is 12 s into the replay): the first
    // hello is the one of the rows before it, the second comes just before
    // the row of the change.
    assert_eq!(hellos[0], (0, before));
    let (at, h) = &hellos[1];
    assert_eq!(h, &after);
    let seq = |v: &Value| v["seq"].as_u64().unwrap();
    assert!(
        got[..*at]
            .iter()
            .filter(|v| v["type"] == "sample")
            .all(|v| seq(v) < CHANGE)
    );
    assert_eq!(seq(&got[at + 1]), CHANGE, "{:?}", &got[at + 1]);
}
