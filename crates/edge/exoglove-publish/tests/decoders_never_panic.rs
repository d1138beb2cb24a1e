//! The recording's decoders never panic, and whatever they accept is what
//! their writers write: the always-run counterparts of the cargo-fuzz
//! targets `fuzz/fuzz_targets/csv_recording.rs` and
//! `fuzz/fuzz_targets/hello_sidecar.rs`, on arbitrary bytes and on
//! structured mutations of valid inputs (byte flips, every truncation,
//! duplicated and deleted lines, numbers replaced by NaN/inf/huge/negative
//! values, renamed keys and joints).
//!
//! - [`parse_recording`]: an accepted recording is consistent (every sample
//!   has the header's joints and force channels, only a trailing partial
//!   line is skipped) and records back, through [`CsvRecorder`], to a file
//!   that reads back the same, bit for bit.
//! - [`parse_hello_sidecar`]: an accepted `hello` has joints that build a
//!   measurement model (finite theta across their reach), valid names,
//!   E_max and phalanx lengths, and writes back ([`sidecar_text`]) to text
//!   that reads back the same (what the fuzz target checks).

use exoglove_core::{Geometry, JointModel};
use exoglove_glove::GloveDescription;
use exoglove_publish::csv::parse_recording;
use exoglove_publish::message::SCHEMA_VERSION;
use exoglove_publish::sidecar::{parse_hello_sidecar, sidecar_text};
use exoglove_publish::{CsvRecorder, HelloMsg, JointInfo, JointValue, Publisher, SampleMsg};
use proptest::prelude::*;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::LazyLock;
use std::sync::atomic::{AtomicUsize, Ordering};

#[path = "../../../pure/exoglove-glove/tests/support/mutate.rs"]
mod mutate;

// ---------------------------------------------------------------- CSV

/// Where the re-recordings go (one directory for the whole test binary).
static DIR: LazyLock<tempfile::TempDir> = LazyLock::new(|| tempfile::tempdir().unwrap());

/// A fresh recording path in [`DIR`] (tests run in parallel threads).
fn fresh_path() -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    DIR.path()
        .join(format!("r{}.csv", N.fetch_add(1, Ordering::Relaxed)))
}

/// Joint names so that renaming `thumb` to `index` everywhere gives two
/// joints the same name.
const JOINTS: [&str; 3] = ["index.dip", "index.pip", "thumb.dip"];

fn sample(seq: u32) -> SampleMsg {
    let t = f64::from(seq);
    SampleMsg {
        session: 1,
        seq,
        device_time_us: 1_000 * u64::from(seq) + 7,
        capture_ns: 1_765_000_000_000_000_000 + 1_000_037 * u64::from(seq),
        publish_ns: 1_765_000_000_000_000_000 + 1_000_037 * u64::from(seq) + 777,
        joints: JOINTS
            .iter()
            .enumerate()
            .map(|(i, n)| {
                let v = JointValue {
                    theta_rad: 0.1 * i as f64 - 1.0 / 3.0 * t,
                    alpha_rad: 1.0 + 1e-7 * t,
                    ok: !(u64::from(seq) + i as u64).is_multiple_of(3),
                };
                ((*n).to_owned(), v)
            })
            .collect(),
        forces_n: vec![0.25 * t, -1.5e-3],
        force: None,
    }
}

/// Records `samples` with [`CsvRecorder`] (as `exoglove run --record`
/// does) and returns the file's bytes.
fn record(samples: &[SampleMsg]) -> Result<Vec<u8>, exoglove_publish::PublishError> {
    let path = fresh_path();
    {
        let mut rec = CsvRecorder::create(&path)?;
        for s in samples {
            rec.publish(s, "")?;
        }
        rec.flush()?;
    }
    let bytes = std::fs::read(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    Ok(bytes)
}

/// A recording of five samples, whole rows only.
static VALID_CSV: LazyLock<Vec<u8>> =
    LazyLock::new(|| record(&(0..5).map(sample).collect::<Vec<_>>()).unwrap());

/// Same bits, or both NaN (neither the reader nor the recorder takes a NaN now).
fn same_f64(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

fn same_sample(a: &SampleMsg, b: &SampleMsg) -> bool {
    a.seq == b.seq
        && a.device_time_us == b.device_time_us
        && a.capture_ns == b.capture_ns
        && a.publish_ns == b.publish_ns
        && a.force == b.force
        && a.forces_n.len() == b.forces_n.len()
        && a.forces_n
            .iter()
            .zip(&b.forces_n)
            .all(|(x, y)| same_f64(*x, *y))
        && a.joints.len() == b.joints.len()
        && a.joints.iter().zip(&b.joints).all(|((n, x), (m, y))| {
            n == m
                && x.ok == y.ok
                && same_f64(x.theta_rad, y.theta_rad)
                && same_f64(x.alpha_rad, y.alpha_rad)
        })
}

fn sorted(names: &[String]) -> Vec<String> {
    let mut v = names.to_vec();
    v.sort();
    v
}

/// Parses `bytes` as a recording; on success checks that it is consistent
/// and records back to a file that reads back the same.
fn check_csv(bytes: &[u8]) -> Result<(), TestCaseError> {
    let Ok(rec) = parse_recording(bytes) else {
        return Ok(());
    };
    prop_assert!(rec.hello.is_none(), "the CSV alone holds no hello");
    // Only the trailing partial line is skipped.
    let whole = bytes.len() - rec.skipped_partial_bytes;
    prop_assert!(!bytes[whole..].contains(&b'\n'));
    prop_assert!(whole == 0 || bytes[whole - 1] == b'\n');
    let names: BTreeSet<&str> = rec.joints.iter().map(String::as_str).collect();
    prop_assert_eq!(
        names.len(),
        rec.joints.len(),
        "joint columns repeat: {:?}",
        rec.joints
    );
    for s in &rec.samples {
        prop_assert_eq!(s.forces_n.len(), rec.force_channels);
        let keys: BTreeSet<&str> = s.joints.keys().map(String::as_str).collect();
        prop_assert_eq!(&keys, &names, "sample {} joints", s.seq);
        prop_assert!(s.force.is_none());
    }
    // What was accepted is what the recorder writes: it records back, and
    // reads back the same.
    if rec.samples.is_empty() {
        return Ok(());
    }
    let again = record(&rec.samples);
    prop_assert!(
        again.is_ok(),
        "the recorder refuses what the reader accepted ({:?}): {:?}",
        rec.joints,
        again.err()
    );
    let back = parse_recording(&again.unwrap());
    prop_assert!(back.is_ok(), "a re-recording reads back: {:?}", back.err());
    let back = back.unwrap();
    prop_assert_eq!(sorted(&back.joints), sorted(&rec.joints));
    prop_assert_eq!(back.force_channels, rec.force_channels);
    prop_assert_eq!(back.skipped_partial_bytes, 0);
    prop_assert_eq!(back.samples.len(), rec.samples.len());
    for (a, b) in rec.samples.iter().zip(&back.samples) {
        prop_assert!(same_sample(a, b), "{:?} reads back as {:?}", a, b);
    }
    Ok(())
}

#[test]
fn the_mutator_finds_numbers_words_and_lines() {
    mutate::self_check();
}

#[test]
fn the_valid_recording_is_accepted() {
    let rec = parse_recording(&VALID_CSV).unwrap();
    assert_eq!(
        (rec.samples.len(), rec.joints.len(), rec.force_channels),
        (5, 3, 2)
    );
    assert_eq!(rec.skipped_partial_bytes, 0);
    check_csv(&VALID_CSV).unwrap();
}

#[test]
fn every_truncation_of_a_recording_gives_whole_rows_or_an_error() {
    let full = parse_recording(&VALID_CSV).unwrap();
    for p in mutate::prefixes(&VALID_CSV) {
        check_csv(p).unwrap();
        // A cut-short recording is its whole rows: a prefix of the samples.
        let rec = parse_recording(p).unwrap();
        assert!(rec.samples.len() <= full.samples.len());
        assert_eq!(&full.samples[..rec.samples.len()], &rec.samples[..]);
    }
}

// ------------------------------------------------------------ sidecar

fn sidecar_path() -> &'static Path {
    Path::new("r.csv.hello.json")
}

/// The `hello` of the default glove on its nominal geometry, two joints
/// calibrated, with phalanx lengths: every field of the sidecar set.
fn valid_hello() -> HelloMsg {
    let desc = GloveDescription::default_glove();
    HelloMsg {
        schema_version: SCHEMA_VERSION,
        software_version: "0.1.0".into(),
        device_id: Some("00000000c0ffee00".into()),
        firmware: Some("1.2.3".into()),
        joints: desc
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| JointInfo {
                name: j.name.to_string(),
                l1_mm: j.nominal.l1_mm,
                h_mm: j.nominal.h_mm,
                calibrated: i < 2,
                e_max_deg: (i < 2).then_some(0.1 + 0.2 * i as f64),
            })
            .collect(),
        phalanx_mm: BTreeMap::from([
            (
                "index".to_owned(),
                BTreeMap::from([("pip".to_owned(), 27.2), ("dip".to_owned(), 18.8)]),
            ),
            (
                "thumb".to_owned(),
                BTreeMap::from([("dip".to_owned(), 2f64.sqrt() * 10.0)]),
            ),
        ]),
        handedness: Some(exoglove_publish::message::Hand::Left),
    }
}

static VALID_SIDECAR: LazyLock<String> = LazyLock::new(|| sidecar_text(&valid_hello()));

/// Parses `bytes` as a sidecar; on success checks what the fuzz target
/// checks, and what the reader promises.
fn check_sidecar(bytes: &[u8]) -> Result<(), TestCaseError> {
    let Ok(hello) = parse_hello_sidecar(bytes, sidecar_path()) else {
        return Ok(());
    };
    prop_assert_eq!(hello.schema_version, SCHEMA_VERSION);
    let mut names = BTreeSet::new();
    for j in &hello.joints {
        prop_assert!(
            !j.name.is_empty() && names.insert(j.name.as_str()),
            "{:?}",
            j.name
        );
        let m = JointModel::new(j.name.clone(), &Geometry::new(j.l1_mm, j.h_mm));
        prop_assert!(m.is_ok(), "checked on load: {:?}", m.err());
        let m = m.unwrap();
        let (lo, hi) = m.alpha_range();
        for k in 0..=4 {
            let a = lo + (hi - lo) * (f64::from(k) / 4.0);
            let t = m.theta(a);
            prop_assert!(
                t.as_ref().is_ok_and(|t| t.is_finite()),
                "{}: theta({:?}) = {:?}",
                j.name,
                a,
                t
            );
        }
        if let Some(e) = j.e_max_deg {
            prop_assert!(e.is_finite() && e >= 0.0);
        }
    }
    for phalanges in hello.phalanx_mm.values() {
        for &mm in phalanges.values() {
            prop_assert!(mm.is_finite() && mm > 0.0);
        }
    }
    let text = sidecar_text(&hello);
    let again = parse_hello_sidecar(text.as_bytes(), sidecar_path());
    prop_assert!(
        again.is_ok(),
        "a written sidecar reads back: {:?}",
        again.err()
    );
    prop_assert_eq!(again.unwrap(), hello);
    Ok(())
}

#[test]
fn the_valid_sidecar_is_accepted() {
    let hello = parse_hello_sidecar(VALID_SIDECAR.as_bytes(), sidecar_path()).unwrap();
    assert_eq!(hello, valid_hello());
    check_sidecar(VALID_SIDECAR.as_bytes()).unwrap();
}

#[test]
fn every_truncation_of_a_sidecar_gives_a_hello_or_an_error() {
    for p in mutate::prefixes(VALID_SIDECAR.as_bytes()) {
        check_sidecar(p).unwrap();
    }
}

// ---------------------------------------------------------- proptests

proptest! {
    #![proptest_config(mutate::config(256))]

    #[test]
    fn any_bytes_give_a_recording_or_an_error(
        bytes in prop::collection::vec(any::<u8>(), 0..400)
    ) {
        check_csv(&bytes)?;
    }

    #[test]
    fn any_rows_under_a_valid_header_give_a_recording_or_an_error(
        rows in prop::collection::vec("[-+0-9a-zA-Z.,\"\n]{0,40}", 0..4)
    ) {
        let header_end = VALID_CSV.iter().position(|&b| b == b'\n').unwrap() + 1;
        let mut bytes = VALID_CSV[..header_end].to_vec();
        for r in &rows {
            bytes.extend(r.as_bytes());
            bytes.push(b'\n');
        }
        check_csv(&bytes)?;
    }

    #[test]
    fn any_bytes_give_a_hello_or_an_error(
        bytes in prop::collection::vec(any::<u8>(), 0..400)
    ) {
        check_sidecar(&bytes)?;
    }
}

proptest! {
    #![proptest_config(mutate::config(192))]

    #[test]
    fn mutated_recordings_never_panic_and_accepted_ones_record_back(
        muts in mutate::mutations()
    ) {
        check_csv(&mutate::apply_all(&VALID_CSV, &muts))?;
    }

    #[test]
    fn mutated_sidecars_never_panic_and_accepted_ones_write_back(
        muts in mutate::mutations()
    ) {
        check_sidecar(&mutate::apply_all(VALID_SIDECAR.as_bytes(), &muts))?;
    }
}

// -------------------------------------------------- found, now fixed

/// Found by `mutated_recordings_never_panic_and_accepted_ones_record_back`:
/// a header naming a joint twice (here `index.pip` renamed to `index.dip`)
/// was accepted; each row kept only the second set of columns, and
/// `Recording::joints` listed the joint twice.
#[test]
fn a_joint_repeated_in_the_header_is_an_error_naming_the_column() {
    let text = String::from_utf8(VALID_CSV.clone()).unwrap();
    let bad = text.replace("index.pip", "index.dip");
    match parse_recording(bad.as_bytes()) {
        Err(exoglove_publish::RecordingError::Header {
            column,
            found,
            expected,
        }) => {
            // seq..session, then index.dip's three columns: the repeat is column 9.
            assert_eq!((column, found.as_str()), (9, "index.dip.theta_rad"));
            assert!(expected.contains("index.dip is repeated"), "{expected}");
        }
        other => panic!("expected a header error, got {other:?}"),
    }
    check_csv(bad.as_bytes()).unwrap();
}

/// Found by `mutated_recordings_never_panic_and_accepted_ones_record_back`:
/// joint names the recorder refuses to write (`index".dip`, an empty one,
/// one with a comma in quoted columns) were read, so a replay published
/// joints no recording can hold.
#[test]
fn a_joint_name_the_recorder_cannot_write_is_a_header_error() {
    let text = String::from_utf8(VALID_CSV.clone()).unwrap();
    let quoted = |name: &str| {
        ["theta_rad", "alpha_rad", "ok"]
            .iter()
            .fold(text.clone(), |t, s| {
                t.replace(&format!("thumb.dip.{s}"), &format!("\"{name}.{s}\""))
            })
    };
    for bad in [
        text.replace("index.dip", "index\".dip"),
        text.replace("index.dip.", "."),
        quoted("thumb,dip"),
        quoted("thumb\ndip"),
    ] {
        match parse_recording(bad.as_bytes()) {
            Err(exoglove_publish::RecordingError::Header {
                found, expected, ..
            }) => {
                assert!(found.ends_with(".theta_rad"), "{found}");
                assert!(
                    expected.contains("no comma, quote or line break"),
                    "{expected}"
                );
            }
            other => panic!("{bad}: expected a header error, got {other:?}"),
        }
        check_csv(bad.as_bytes()).unwrap();
    }
    // A name the recorder writes (if odd) still reads.
    let odd = text.replace("index.dip", ".dip");
    assert_eq!(parse_recording(odd.as_bytes()).unwrap().joints[0], ".dip");
}
