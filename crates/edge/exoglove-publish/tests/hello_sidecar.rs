//! The recording's `hello` sidecar (`FILE.hello.json`) on real files: round
//! trip through the recorder and the reader, recordings without one,
//! corrupt ones, and atomic rewrites under a concurrent reader.

use exoglove_publish::message::{SCHEMA_VERSION, hello_json, sample_json};
use exoglove_publish::sidecar::{read_hello_sidecar, sidecar_path};
use exoglove_publish::{
    CsvRecorder, HelloMsg, JointInfo, JointValue, Message, Publisher, RecordingError, SampleMsg,
    SidecarError, read_recording,
};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

const JOINTS: [&str; 3] = ["index.mp", "index.pip", "thumb.dip"];

fn sample(seq: u32) -> SampleMsg {
    let t = f64::from(seq);
    SampleMsg {
        session: 1,
        seq,
        device_time_us: 1_000 * u64::from(seq),
        capture_ns: 1_765_000_000_000_000_000 + 1_000_000 * u64::from(seq),
        publish_ns: 1_765_000_000_000_000_000 + 1_000_000 * u64::from(seq) + 777,
        joints: JOINTS
            .iter()
            .enumerate()
            .map(|(i, n)| {
                let v = JointValue {
                    theta_rad: 0.1 * i as f64 + 1e-3 / 3.0 * t,
                    alpha_rad: 1.0 + 0.01 * t,
                    ok: !seq.is_multiple_of(7),
                };
                ((*n).to_owned(), v)
            })
            .collect(),
        forces_n: vec![0.25 * t],
        force: None,
    }
}

/// A hello for `names`, with h1 of every joint shifted by `shift_mm` from
/// the nominal-looking values (so two hellos differ in every joint).
fn hello_for(names: &[String], shift_mm: f64) -> HelloMsg {
    HelloMsg {
        schema_version: SCHEMA_VERSION,
        software_version: "0.1.0".into(),
        device_id: Some("00c0ffee".into()),
        firmware: Some("1.2.3".into()),
        joints: names
            .iter()
            .enumerate()
            .map(|(i, n)| JointInfo {
                name: n.clone(),
                l1_mm: 30.0,
                h_mm: [
                    22.0 + shift_mm,
                    7.0 + i as f64 * 1e-3,
                    25.0 - 1.0 / 3.0,
                    10.5,
                ],
                calibrated: i % 2 == 0,
                e_max_deg: (i % 2 == 0).then_some(0.1 + 0.2),
            })
            .collect(),
        phalanx_mm: BTreeMap::from([(
            "index".to_owned(),
            BTreeMap::from([
                ("pip".to_owned(), 27.2),
                ("dip".to_owned(), 18.8 + shift_mm),
            ]),
        )]),
        handedness: None,
    }
}

fn hello(shift_mm: f64) -> HelloMsg {
    // Description order, not the CSV's name order.
    let names: Vec<String> = ["thumb.dip", "index.mp", "index.pip"]
        .map(str::to_owned)
        .into();
    hello_for(&names, shift_mm)
}

fn record(path: &Path, hello: Option<&HelloMsg>, rows: u32) {
    let mut rec = CsvRecorder::create(path).unwrap();
    if let Some(h) = hello {
        // Through the trait, as the pipeline's publishers get it.
        rec.hello(h, &hello_json(h)).unwrap();
    }
    for seq in 0..rows {
        let s = sample(seq);
        rec.publish(&s, &sample_json(&s)).unwrap();
    }
    rec.flush().unwrap();
}

#[test]
fn the_recorded_hello_reads_back_exactly_and_the_csv_is_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let with = dir.path().join("with.csv");
    let without = dir.path().join("without.csv");
    let h = hello(1e-9);
    record(&with, Some(&h), 40);
    record(&without, None, 40);
    // The CSV is byte-identical with or without a sidecar.
    assert_eq!(
        std::fs::read(&with).unwrap(),
        std::fs::read(&without).unwrap()
    );
    let side = dir.path().join("with.csv.hello.json");
    assert_eq!(sidecar_path(&with), side);
    // The sidecar is the stream's tagged message.
    let text = std::fs::read_to_string(&side).unwrap();
    assert_eq!(
        serde_json::from_str::<Message>(&text).unwrap(),
        Message::Hello(h.clone())
    );
    let rec = read_recording(&with).unwrap();
    assert_eq!(rec.hello.as_ref(), Some(&h), "bit-exact round trip");
    assert_eq!(rec.samples, (0..40).map(sample).collect::<Vec<_>>());
    // Nothing else is left in the directory (no temporary files).
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, ["with.csv", "with.csv.hello.json", "without.csv"]);
}

#[test]
fn a_recording_without_a_sidecar_reads_as_before() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("old.csv");
    record(&path, None, 10);
    assert!(!sidecar_path(&path).exists());
    let rec = read_recording(&path).unwrap();
    assert_eq!(rec.hello, None);
    assert_eq!(rec.samples.len(), 10);
    assert_eq!(read_hello_sidecar(&path).unwrap(), None);
}

#[test]
fn a_new_recording_removes_the_sidecar_of_the_one_it_truncates() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("r.csv");
    record(&path, Some(&hello(0.0)), 5);
    assert!(sidecar_path(&path).exists());
    record(&path, None, 5);
    assert!(
        !sidecar_path(&path).exists(),
        "a stale calibration survived"
    );
    assert_eq!(read_recording(&path).unwrap().hello, None);
}

#[test]
fn a_corrupt_sidecar_is_an_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("r.csv");
    record(&path, Some(&hello(0.0)), 5);
    let side = sidecar_path(&path);
    let good = std::fs::read_to_string(&side).unwrap();

    // Cut short (as a non-atomic write killed midway would leave it).
    std::fs::write(&side, &good[..good.len() / 2]).unwrap();
    let e = read_recording(&path).unwrap_err();
    let RecordingError::Sidecar(SidecarError::Json { path: p, line, .. }) = &e else {
        panic!("{e:?}");
    };
    assert_eq!(p, &side);
    assert!(*line > 1, "{e}");
    let text = e.to_string();
    assert!(text.contains(&side.display().to_string()), "{text}");

    // Valid JSON, invalid geometry: the joint and the quantity are named.
    std::fs::write(&side, good.replacen("\"l1_mm\": 30.0", "\"l1_mm\": 0.0", 1)).unwrap();
    let e = read_recording(&path).unwrap_err().to_string();
    assert!(
        e.contains(&side.display().to_string()) && e.contains("thumb.dip: l1 = 0 mm"),
        "{e}"
    );

    // The sidecar of another recording (other joints).
    let other = hello_for(&["index.pip".to_owned()], 0.0);
    std::fs::write(&side, hello_json(&other)).unwrap();
    let e = read_recording(&path).unwrap_err();
    assert!(
        matches!(&e, RecordingError::Sidecar(SidecarError::Joints { path: p, .. }) if *p == side),
        "{e:?}"
    );

    // Empty (e.g. created by hand).
    std::fs::write(&side, "").unwrap();
    assert!(matches!(
        read_recording(&path).unwrap_err(),
        RecordingError::Sidecar(SidecarError::Json { .. })
    ));
}

#[test]
fn an_equal_hello_is_not_rewritten_and_a_new_one_replaces_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("r.csv");
    let mut rec = CsvRecorder::create(&path).unwrap();
    let side = rec.sidecar_path();
    assert!(!side.exists(), "no sidecar before a hello");
    rec.record_hello(&hello(0.0)).unwrap();
    let first = std::fs::metadata(&side).unwrap().modified().unwrap();
    #[cfg(unix)]
    let ino = std::os::unix::fs::MetadataExt::ino(&std::fs::metadata(&side).unwrap());
    rec.record_hello(&hello(0.0)).unwrap();
    assert_eq!(std::fs::metadata(&side).unwrap().modified().unwrap(), first);
    #[cfg(unix)]
    assert_eq!(
        std::os::unix::fs::MetadataExt::ino(&std::fs::metadata(&side).unwrap()),
        ino,
        "an equal hello was written again"
    );
    // A recalibration mid-recording: the sidecar holds the latest hello.
    let s = sample(0);
    rec.publish(&s, &sample_json(&s)).unwrap();
    rec.record_hello(&hello(0.5)).unwrap();
    rec.flush().unwrap();
    drop(rec);
    assert_eq!(read_recording(&path).unwrap().hello, Some(hello(0.5)));
}

#[test]
fn a_hello_the_reader_would_refuse_is_not_written() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("r.csv");
    let mut rec = CsvRecorder::create(&path).unwrap();
    rec.record_hello(&hello(0.0)).unwrap();
    let before = std::fs::read(rec.sidecar_path()).unwrap();
    for bad in [
        {
            let mut h = hello(0.0);
            h.joints[1].h_mm[2] = f64::NAN; // JSON would write null
            h
        },
        {
            let mut h = hello(0.0);
            h.joints[0].l1_mm = 1.0; // cannot reach: |r1 - r2| > 2 l1
            h
        },
    ] {
        let e = rec.record_hello(&bad).unwrap_err().to_string();
        assert!(e.contains("r.csv.hello.json"), "{e}");
        assert_eq!(std::fs::read(rec.sidecar_path()).unwrap(), before);
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

#[cfg(unix)]
#[test]
fn the_sidecar_is_as_readable_as_the_recording() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("r.csv");
    let mut rec = CsvRecorder::create(&path).unwrap();
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o640)).unwrap();
    rec.record_hello(&hello(0.0)).unwrap();
    let mode = std::fs::metadata(rec.sidecar_path())
        .unwrap()
        .permissions()
        .mode();
    assert_eq!(mode & 0o777, 0o640);
}

#[test]
fn a_rewrite_is_atomic_a_reader_sees_the_old_hello_or_the_new_never_part() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("r.csv");
    let mut rec = CsvRecorder::create(&path).unwrap();
    // Big enough (about 400 KB) that a plain truncate-and-write would be
    // caught half done.
    let names: Vec<String> = (0..2_000).map(|i| format!("j{i:04}.pip")).collect();
    let a = hello_for(&names, 0.0);
    let b = hello_for(&names, 0.25);
    rec.record_hello(&a).unwrap();
    let side = rec.sidecar_path();
    let done = AtomicBool::new(false);
    let (reads, seen_a, seen_b) = std::thread::scope(|scope| {
        let reader = scope.spawn(|| {
            let (mut reads, mut seen_a, mut seen_b) = (0u32, 0u32, 0u32);
            while !done.load(Ordering::Relaxed) {
                let got = read_hello_sidecar(&path)
                    .unwrap_or_else(|e| panic!("read {reads}: {e}"))
                    .expect("the sidecar never disappears");
                if got == a {
                    seen_a += 1;
                } else if got == b {
                    seen_b += 1;
                } else {
                    panic!("read {reads}: a hello that was never written");
                }
                reads += 1;
            }
            (reads, seen_a, seen_b)
        });
        for i in 0..100 {
            rec.record_hello(if i % 2 == 0 { &b } else { &a }).unwrap();
        }
        done.store(true, Ordering::Relaxed);
        reader.join().unwrap()
    });
    assert!(reads >= 10, "the reader hardly ran: {reads} reads");
    assert!(seen_a > 0 && seen_b > 0, "saw a {seen_a}, b {seen_b} times");
    assert!(std::fs::metadata(&side).unwrap().len() > 300_000);
    // Only the recording and its sidecar: every temporary file was renamed,
    // and no history of hellos was begun (no row was recorded with any of
    // them but the last).
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, ["r.csv", "r.csv.hello.json"]);
}
