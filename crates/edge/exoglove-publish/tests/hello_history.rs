//! Every `hello` of a recording with the first row it applies to
//! (`FILE.hellos.jsonl`): recorded from the recorder and from another
//! thread at the row reached, read back in order, a last line cut short
//! skipped, damage named.

use exoglove_publish::message::SCHEMA_VERSION;
use exoglove_publish::sidecar::{
    HelloHistory, append_hello_history, history_path, parse_hello_history, read_hello_history,
};
use exoglove_publish::{
    CsvRecorder, HelloMsg, JointInfo, JointValue, Publisher, RecordingError, SampleMsg,
    read_recording,
};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::Ordering;

fn sample(seq: u32) -> SampleMsg {
    SampleMsg {
        session: 1,
        seq,
        device_time_us: 1_000 * u64::from(seq),
        capture_ns: 1_765_000_000_000_000_000 + 1_000_000 * u64::from(seq),
        publish_ns: 1_765_000_000_000_000_000 + 1_000_000 * u64::from(seq) + 7,
        joints: BTreeMap::from([(
            "index.pip".to_owned(),
            JointValue {
                theta_rad: 0.001 * f64::from(seq),
                alpha_rad: 1.0,
                ok: true,
            },
        )]),
        forces_n: vec![],
        force: None,
    }
}

fn hello(h1_mm: f64) -> HelloMsg {
    HelloMsg {
        schema_version: SCHEMA_VERSION,
        software_version: "0.1.0".into(),
        device_id: Some("00c0ffee".into()),
        firmware: Some("1.2.3".into()),
        joints: vec![JointInfo {
            name: "index.pip".into(),
            l1_mm: 30.0,
            h_mm: [h1_mm, 7.0 + 1.0 / 3.0, 25.0, 10.5],
            calibrated: true,
            e_max_deg: Some(0.1 + 0.2),
        }],
        phalanx_mm: BTreeMap::new(),
        handedness: None,
    }
}

fn publish(rec: &mut CsvRecorder, seqs: std::ops::Range<u32>) {
    for seq in seqs {
        let s = sample(seq);
        rec.publish(&s, &exoglove_publish::message::sample_json(&s))
            .unwrap();
    }
}

#[test]
fn every_hello_is_kept_with_the_first_row_it_applies_to() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.csv");
    let mut rec = CsvRecorder::create(&path).unwrap();
    rec.record_hello(&hello(22.0)).unwrap();
    publish(&mut rec, 0..5);
    // A recalibration announced from another thread, at the row reached.
    let rows = rec.row_counter();
    assert_eq!(rows.load(Ordering::Relaxed), 5);
    // Until the hello changes there is no history file.
    assert!(!history_path(&path).exists());
    let mut other_thread = HelloHistory::starting(0, hello(22.0));
    other_thread.record(&path, 5, &hello(22.0)).unwrap();
    assert!(!history_path(&path).exists());
    // A hello no row was measured with is replaced, not kept.
    let mut before_rows = HelloHistory::starting(0, hello(23.0));
    before_rows.record(&path, 0, &hello(22.0)).unwrap();
    assert!(!history_path(&path).exists());
    other_thread
        .record(&path, rows.load(Ordering::Relaxed), &hello(21.5))
        .unwrap();
    publish(&mut rec, 5..8);
    // The same hello again changes nothing; another one is appended.
    rec.record_hello(&hello(22.0)).unwrap();
    publish(&mut rec, 8..10);
    rec.flush().unwrap();
    drop(rec);
    let r = read_recording(&path).unwrap();
    assert_eq!(r.samples.len(), 10);
    let got: Vec<(u64, f64)> = r
        .hellos
        .iter()
        .map(|h| (h.first_row, h.hello.joints[0].h_mm[0]))
        .collect();
    // The recorder's own record_hello of an equal hello is skipped; the
    // history keeps each change at its row, bit for bit.
    assert_eq!(got, [(0, 22.0), (5, 21.5)]);
    assert_eq!(r.hellos[1].hello, hello(21.5));
    // A new recording at the same path starts a new history.
    let rec = CsvRecorder::create(&path).unwrap();
    drop(rec);
    assert!(read_hello_history(&path).unwrap().is_empty());
    assert!(!history_path(&path).exists());
}

#[test]
fn a_last_line_cut_short_is_skipped_and_damage_is_named() {
    let p = Path::new("s.csv.hellos.jsonl");
    let line = |row: u64, h1: f64| {
        format!(
            "{{\"first_row\":{row},\"hello\":{}}}\n",
            exoglove_publish::message::hello_json(&hello(h1))
        )
    };
    let two = line(0, 22.0) + &line(40, 21.0);
    let mut torn = two.clone();
    torn.push_str(&line(90, 20.0)[..30]);
    let h = parse_hello_history(torn.as_bytes(), p).unwrap();
    assert_eq!(h.iter().map(|h| h.first_row).collect::<Vec<_>>(), [0, 40]);
    // Of two lines of one row the last: the first applied to no row.
    let h = parse_hello_history((two.clone() + &line(40, 20.5)).as_bytes(), p).unwrap();
    assert_eq!(
        h.iter()
            .map(|h| (h.first_row, h.hello.joints[0].h_mm[0]))
            .collect::<Vec<_>>(),
        [(0, 22.0), (40, 20.5)]
    );
    for (text, want) in [
        (line(40, 21.0) + &line(0, 22.0), "line 2 first_row"),
        (line(0, 22.0) + "{\"first_row\":1}\n", "line 2"),
        (line(0, 22.0) + "not json\n", "line 2"),
        (line(0, -30.0), "h1 = -30 mm"),
    ] {
        let e = parse_hello_history(text.as_bytes(), p)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(want) && e.contains("s.csv.hellos.jsonl"),
            "{e} (want {want})"
        );
    }
}

#[test]
fn a_history_of_other_joints_stops_the_reader() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.csv");
    let mut rec = CsvRecorder::create(&path).unwrap();
    publish(&mut rec, 0..3);
    rec.flush().unwrap();
    drop(rec);
    let mut other = hello(22.0);
    other.joints[0].name = "thumb.dip".into();
    append_hello_history(&path, 1, &other).unwrap();
    match read_recording(&path) {
        Err(RecordingError::Sidecar(e)) => {
            assert!(e.to_string().contains("hellos.jsonl"), "{e}");
        }
        other => panic!("{other:?}"),
    }
}
