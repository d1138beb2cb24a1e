//! Each publisher received on a real loopback socket or read back from a
//! real file, and decoded.

mod support;

use exoglove_publish::message::{hello_json, sample_json, status_json};
use exoglove_publish::{
    CsvRecorder, HelloMsg, JointValue, Message, OscPublisher, Publisher, Recording, RecordingError,
    SampleMsg, StatusMsg, UdpJsonPublisher, read_recording,
};
use rosc::{OscPacket, OscType};
use std::collections::BTreeMap;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use support::listener;

fn sample(seq: u32) -> SampleMsg {
    let t = f64::from(seq);
    let mut joints = BTreeMap::new();
    joints.insert(
        "index.pip".to_owned(),
        JointValue {
            theta_rad: 0.1 + 0.001 * t,
            alpha_rad: 1.0 + 1e-3 / 3.0 * t,
            ok: true,
        },
    );
    joints.insert(
        "index.mp".to_owned(),
        JointValue {
            theta_rad: -0.25,
            alpha_rad: 2.0_f64.sqrt(),
            ok: !seq.is_multiple_of(3),
        },
    );
    joints.insert(
        "thumb.dip".to_owned(),
        JointValue {
            theta_rad: std::f64::consts::FRAC_PI_3,
            alpha_rad: 0.7,
            ok: true,
        },
    );
    SampleMsg {
        session: 1,
        seq,
        device_time_us: 1_000 * u64::from(seq),
        capture_ns: 1_765_000_000_000_000_000 + 1_000_000 * u64::from(seq),
        publish_ns: 1_765_000_000_000_000_000 + 1_000_000 * u64::from(seq) + 12_345,
        joints,
        forces_n: vec![0.5 * t, -0.125],
        force: None,
    }
}

#[test]
fn osc_bundle_is_received_and_decoded_by_rosc() {
    let (rx, addr) = listener();
    let mut publisher = OscPublisher::new(&addr).unwrap();
    assert_eq!(publisher.name(), "osc");
    let s = sample(4);
    publisher.publish(&s, &sample_json(&s)).unwrap();

    let mut buf = [0u8; 65_536];
    let n = rx.recv(&mut buf).unwrap();
    let (rest, packet) = rosc::decoder::decode_udp(&buf[..n]).unwrap();
    assert!(rest.is_empty());
    let OscPacket::Bundle(bundle) = packet else {
        panic!("expected a bundle, got {packet:?}");
    };
    // Time tag = capture time.
    let tag = SystemTime::from(bundle.timetag);
    let want = UNIX_EPOCH + Duration::from_nanos(s.capture_ns);
    let diff = tag.duration_since(want).unwrap_or_else(|e| e.duration());
    assert!(diff < Duration::from_micros(1), "time tag off by {diff:?}");

    let mut by_addr = BTreeMap::new();
    for p in bundle.content {
        let OscPacket::Message(m) = p else {
            panic!("nested bundle")
        };
        by_addr.insert(m.addr, m.args);
    }
    assert_eq!(
        by_addr["/exoglove/frame"],
        vec![
            OscType::Long(4),
            OscType::Long(4_000),
            OscType::Long(i64::try_from(s.capture_ns).unwrap()),
            OscType::Long(1)
        ]
    );
    let theta = |a: &str| match by_addr[a].as_slice() {
        [OscType::Float(f)] => f64::from(*f),
        other => panic!("{a}: {other:?}"),
    };
    assert!((theta("/exoglove/index/pip") - s.joints["index.pip"].theta_rad).abs() < 1e-6);
    assert!((theta("/exoglove/thumb/dip") - std::f64::consts::FRAC_PI_3).abs() < 1e-6);
    assert!((theta("/exoglove/index/pip/alpha") - s.joints["index.pip"].alpha_rad).abs() < 1e-6);
    assert_eq!(by_addr["/exoglove/index/pip/ok"], vec![OscType::Bool(true)]);
    assert!((theta("/exoglove/force/0") - 2.0).abs() < 1e-6);
    assert!((theta("/exoglove/force/1") + 0.125).abs() < 1e-6);
    // seq 4: index.mp is ok.
    assert!((theta("/exoglove/index/mp") + 0.25).abs() < 1e-6);

    // seq 3: index.mp invalid -> no theta message, ok F, alpha still sent.
    let s = sample(3);
    publisher.publish(&s, &sample_json(&s)).unwrap();
    let n = rx.recv(&mut buf).unwrap();
    let (_, OscPacket::Bundle(bundle)) = rosc::decoder::decode_udp(&buf[..n]).unwrap() else {
        panic!("expected a bundle");
    };
    let addrs: Vec<_> = bundle
        .content
        .iter()
        .filter_map(|p| match p {
            OscPacket::Message(m) => Some((m.addr.clone(), m.args.clone())),
            OscPacket::Bundle(_) => None,
        })
        .collect();
    assert!(!addrs.iter().any(|(a, _)| a == "/exoglove/index/mp"));
    assert!(addrs.contains(&("/exoglove/index/mp/ok".into(), vec![OscType::Bool(false)])));
    assert!(addrs.iter().any(|(a, _)| a == "/exoglove/index/mp/alpha"));
}

#[test]
fn publishing_to_a_port_nobody_listens_on_is_not_an_error() {
    let (rx, addr) = listener();
    drop(rx);
    let mut osc = OscPublisher::new(&addr).unwrap();
    let mut json = UdpJsonPublisher::new(&addr).unwrap();
    for seq in 0..5 {
        let s = sample(seq);
        osc.publish(&s, &sample_json(&s)).unwrap();
        json.publish(&s, &sample_json(&s)).unwrap();
    }
}

#[test]
fn bad_targets_are_clear_errors() {
    let e = OscPublisher::new("no-port-here").unwrap_err().to_string();
    assert!(e.contains("osc") && e.contains("HOST:PORT"), "{e}");
    let e = UdpJsonPublisher::new("").unwrap_err().to_string();
    assert!(e.contains("udp-json"), "{e}");
}

#[test]
fn udp_json_sends_one_tagged_line_per_datagram() {
    let (rx, addr) = listener();
    let mut publisher = UdpJsonPublisher::new(&addr).unwrap();
    let hello = HelloMsg {
        schema_version: 1,
        software_version: "0.1.0".into(),
        device_id: Some("00c0ffee".into()),
        firmware: Some("1.2.3".into()),
        joints: vec![],
        phalanx_mm: BTreeMap::new(),
        handedness: None,
    };
    let status = StatusMsg {
        session: 1,
        haptics: None,
        connected: true,
        rate_hz: 1000.0,
        drops: 0,
        corrupt_frames: 2,
        latency_p50_us: 40.0,
        latency_p99_us: 90.0,
        latency_max_us: 300.0,
        reconnects: 0,
        note: None,
        stop_latched: false,
        watchdog_trips: 0,
    };
    publisher.hello(&hello, &hello_json(&hello)).unwrap();
    let samples: Vec<_> = (0..3).map(sample).collect();
    for s in &samples {
        publisher.publish(s, &sample_json(s)).unwrap();
    }
    publisher.status(&status, &status_json(&status)).unwrap();

    let mut buf = [0u8; 65_536];
    let mut got = Vec::new();
    for _ in 0..5 {
        let n = rx.recv(&mut buf).unwrap();
        let text = std::str::from_utf8(&buf[..n]).unwrap();
        assert!(text.ends_with('\n'), "{text}");
        assert_eq!(text.matches('\n').count(), 1, "one line per datagram");
        got.push(serde_json::from_str::<Message>(text.trim_end()).unwrap());
    }
    assert_eq!(got[0], Message::Hello(hello));
    for (g, s) in got[1..4].iter().zip(&samples) {
        assert_eq!(*g, Message::Sample(s.clone()));
    }
    assert_eq!(got[4], Message::Status(status));
}

fn record(path: &std::path::Path, samples: &[SampleMsg]) {
    let mut rec = CsvRecorder::create(path).unwrap();
    for s in samples {
        rec.publish(s, &sample_json(s)).unwrap();
    }
    rec.flush().unwrap();
}

#[test]
fn csv_header_is_unit_suffixed_and_rows_read_back_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rec.csv");
    let samples: Vec<_> = (0..50).map(sample).collect();
    record(&path, &samples);
    let text = std::fs::read_to_string(&path).unwrap();
    let header = text.lines().next().unwrap();
    assert_eq!(
        header,
        "seq,device_time_us,capture_ns,publish_ns,session,\
         index.mp.theta_rad,index.mp.alpha_rad,index.mp.ok,\
         index.pip.theta_rad,index.pip.alpha_rad,index.pip.ok,\
         thumb.dip.theta_rad,thumb.dip.alpha_rad,thumb.dip.ok,\
         force0_n,force1_n"
    );
    assert_eq!(text.lines().count(), 51);
    let rec = read_recording(&path).unwrap();
    assert_eq!(rec.joints, ["index.mp", "index.pip", "thumb.dip"]);
    assert_eq!(rec.force_channels, 2);
    assert_eq!(rec.skipped_partial_bytes, 0);
    // Bit-exact round trip of every float.
    assert_eq!(rec.samples, samples);
}

#[test]
fn csv_rows_stay_in_the_batch_until_flush_and_are_written_whole() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rec.csv");
    let mut rec = CsvRecorder::create(&path).unwrap();
    let s = sample(1);
    rec.publish(&s, &sample_json(&s)).unwrap();
    assert_eq!(
        std::fs::metadata(&path).unwrap().len(),
        0,
        "nothing before a flush"
    );
    rec.flush().unwrap();
    let len = std::fs::metadata(&path).unwrap().len();
    assert!(len > 0);
    assert_eq!(std::fs::read(&path).unwrap().last(), Some(&b'\n'));
    // A big batch is written by itself, still on a line boundary.
    for seq in 2..2_000 {
        let s = sample(seq);
        rec.publish(&s, &sample_json(&s)).unwrap();
    }
    let bytes = std::fs::read(&path).unwrap();
    assert!(bytes.len() as u64 > len, "the batch went out at 64 KiB");
    assert_eq!(bytes.last(), Some(&b'\n'));
    drop(rec);
    assert_eq!(read_recording(&path).unwrap().samples.len(), 1_999);
}

#[test]
fn a_recording_cut_mid_row_reads_back_as_its_whole_rows() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rec.csv");
    let samples: Vec<_> = (0..20).map(sample).collect();
    record(&path, &samples);
    let full = std::fs::read(&path).unwrap();
    let line_ends: Vec<usize> = full
        .iter()
        .enumerate()
        .filter(|(_, b)| **b == b'\n')
        .map(|(i, _)| i + 1)
        .collect();
    // Cut at every byte of the last three rows and of the header.
    let cuts = (1..line_ends[0]).chain(line_ends[17]..full.len());
    for cut in cuts {
        let file = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
        file.set_len(cut as u64).unwrap();
        drop(file);
        let rec = read_recording(&path).unwrap();
        let whole_rows = line_ends
            .iter()
            .filter(|&&e| e <= cut)
            .count()
            .saturating_sub(1);
        assert_eq!(rec.samples.len(), whole_rows, "cut at {cut}");
        assert_eq!(rec.samples[..], samples[..whole_rows], "cut at {cut}");
        let partial = cut
            - line_ends
                .iter()
                .copied()
                .filter(|&e| e <= cut)
                .max()
                .unwrap_or(0);
        assert_eq!(rec.skipped_partial_bytes, partial, "cut at {cut}");
        // Restore for the next cut.
        std::fs::write(&path, &full).unwrap();
    }
}

#[test]
fn a_killed_recorder_process_leaves_whole_rows() {
    // A child process records until it is killed with SIGKILL; the file must
    // hold a header and whole rows only. The child is this test binary itself.
    if let Ok(path) = std::env::var("EXOGLOVE_CSV_CHILD") {
        let mut rec = CsvRecorder::create(&path).unwrap();
        // Bounded, so an orphaned child cannot fill the disk.
        for seq in 0..500_000 {
            let s = sample(seq);
            rec.publish(&s, &sample_json(&s)).unwrap();
            if seq.is_multiple_of(50) {
                rec.flush().unwrap();
            }
        }
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("killed.csv");
    let mut child = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "a_killed_recorder_process_leaves_whole_rows",
            "--nocapture",
        ])
        .env("EXOGLOVE_CSV_CHILD", &path)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait until it has written a good amount, then kill it mid-stream.
    let deadline = Instant::now() + Duration::from_secs(60);
    while std::fs::metadata(&path).map_or(0, |m| m.len()) < 2_000_000 {
        assert!(Instant::now() < deadline, "child wrote too little");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let rec = read_recording(&path).unwrap();
    assert!(rec.samples.len() > 1_000, "{} rows", rec.samples.len());
    for (i, s) in rec.samples.iter().enumerate() {
        assert_eq!(*s, sample(u32::try_from(i).unwrap()));
    }
    // Whole rows were written (a SIGKILL landing inside the write(2) itself
    // may still cut it, which the reader absorbs): at most one batch is partial.
    assert!(rec.skipped_partial_bytes < 64 * 1024);
    assert_eq!(
        bytes.len() - rec.skipped_partial_bytes,
        bytes.iter().rposition(|&b| b == b'\n').unwrap() + 1
    );
}

#[test]
fn malformed_recordings_are_errors_naming_where() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.csv");
    std::fs::write(&path, "seq,time,capture_ns,publish_ns\n").unwrap();
    let e = read_recording(&path).unwrap_err();
    assert!(
        matches!(&e, RecordingError::Header { column: 2, .. }),
        "{e}"
    );
    std::fs::write(
        &path,
        "seq,device_time_us,capture_ns,publish_ns,a.b.theta_rad,a.b.alpha_rad,a.b.ok\n1,2,3,4,0.5,x,1\n",
    )
    .unwrap();
    let e = read_recording(&path).unwrap_err().to_string();
    assert!(e.contains("line 2") && e.contains("a.b.alpha_rad"), "{e}");
    std::fs::write(&path, "seq,device_time_us,capture_ns,publish_ns\n1,2,3\n").unwrap();
    assert!(matches!(
        read_recording(&path).unwrap_err(),
        RecordingError::Csv { .. }
    ));
    let e = read_recording(dir.path().join("missing.csv"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.csv"), "{e}");
}

#[test]
fn a_sample_with_other_joints_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut rec = CsvRecorder::create(dir.path().join("r.csv")).unwrap();
    let s = sample(0);
    rec.publish(&s, "").unwrap();
    let mut other = sample(1);
    other.joints.remove("thumb.dip");
    let e = rec.publish(&other, "").unwrap_err().to_string();
    assert!(e.contains("header"), "{e}");
    let mut bad = sample(2);
    bad.joints.insert("a,b".into(), bad.joints["index.pip"]);
    let mut rec2 = CsvRecorder::create(dir.path().join("r2.csv")).unwrap();
    assert!(rec2.publish(&bad, "").is_err());
}

#[test]
fn replay_round_trip_keeps_samples_and_timing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rec.csv");
    // Irregular capture times, one step back (a clock adjustment).
    let mut samples: Vec<_> = (0..30).map(sample).collect();
    let t0 = samples[0].capture_ns;
    for (i, s) in samples.iter_mut().enumerate() {
        let i = u64::try_from(i).unwrap();
        s.capture_ns = t0 + i * i * 100_000;
    }
    samples[10].capture_ns = samples[9].capture_ns - 5_000;
    record(&path, &samples);

    let rec = Recording::open(&path).unwrap();
    assert_eq!(rec.samples, samples);
    let offsets = rec.offsets();
    assert_eq!(offsets[0], Duration::ZERO);
    assert_eq!(offsets[5], Duration::from_micros(2_500));
    assert_eq!(offsets[10], offsets[9], "no going back in time");
    assert_eq!(offsets[29], Duration::from_nanos(29 * 29 * 100_000));
    assert_eq!(rec.duration(), offsets[29]);
    let fast = rec.schedule(4.0).unwrap();
    assert_eq!(fast[29], offsets[29] / 4);
    assert!(
        rec.schedule(f64::INFINITY)
            .unwrap()
            .iter()
            .all(|d| d.is_zero())
    );
    for bad in [0.0, -1.0, f64::NAN] {
        assert!(rec.schedule(bad).is_err(), "speed {bad}");
        assert!(rec.play(bad).is_err(), "speed {bad}");
    }

    // Real-time replay at 10x: 84.1 ms recorded -> at least 8.41 ms, in order.
    let start = Instant::now();
    let played: Vec<_> = rec.play(10.0).unwrap().cloned().collect();
    assert!(start.elapsed() >= offsets[29] / 10);
    assert_eq!(played, samples);
}

#[test]
fn empty_and_header_only_recordings_have_no_samples() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("empty.csv");
    let rec = CsvRecorder::create(&path).unwrap();
    drop(rec);
    let r = read_recording(&path).unwrap();
    assert!(r.samples.is_empty() && r.joints.is_empty());
    assert_eq!(r.play(1.0).unwrap().count(), 0);
    std::fs::write(&path, "seq,device_time_us,capture_ns,publish_ns,force0_n\n").unwrap();
    let r = read_recording(&path).unwrap();
    assert!(r.samples.is_empty());
    assert_eq!(r.force_channels, 1);
}

#[test]
fn a_recording_from_before_the_session_column_reads_with_session_0() {
    let old = "seq,device_time_us,capture_ns,publish_ns,index.pip.theta_rad,index.pip.alpha_rad,index.pip.ok,force0_n\n\
               7,7000,10,20,0.5,1.0,1,0.25\n";
    let rec = exoglove_publish::csv::parse_recording(old.as_bytes()).unwrap();
    assert_eq!(rec.joints, ["index.pip"]);
    assert_eq!(rec.force_channels, 1);
    assert_eq!((rec.samples[0].seq, rec.samples[0].session), (7, 0));
    assert!((rec.samples[0].joints["index.pip"].theta_rad - 0.5).abs() < 1e-15);
}
