//! The calibration-file parser never panics, and every file it accepts
//! keeps its promises: the always-run counterpart of the cargo-fuzz target
//! `fuzz/fuzz_targets/calibration_file.rs`, checking the same invariants on
//! arbitrary text and bytes and on structured mutations of the shipped
//! whole-finger example (byte flips, every truncation, duplicated and
//! deleted lines, numbers replaced by NaN/inf/huge/negative values, renamed
//! keys and joint names).

use exoglove_calib::file::{CalibrationFile, parse_calibration_file};
use exoglove_calib::{Method, Options, calibrate_joint};
use exoglove_core::{Finger, JointName};
use proptest::prelude::*;
use std::collections::BTreeSet;

#[path = "../../exoglove-glove/tests/support/mutate.rs"]
mod mutate;

const VALID: &str = include_str!("../../../../examples/calibration/index_finger.toml");

/// A thumb (PIP and DIP, no MP) with ruler values, a label joint and every
/// optional key, appended to [`dense`].
const EXTRA: &str = r#"[[joint]]
name = "thumb.pip"
l1_mm = 35.0
relations = ["h3 > h1"]
nominal_mm = [22.25, 8.125, 25.0, 11.0]
bounds_mm = { h1 = [15.0, 30.0], h2 = [5.0, 20.0], h3 = [15.0, 30.0], h4 = [5.0, 20.0] }
posture = [ { theta_deg = 0.0, alpha_deg = [45.0, 45.01] }, { theta_deg = 30.0, alpha_deg = [70.0] }, { theta_deg = 60.0, alpha_deg = [92.0] } ]
[[joint]]
name = "thumb.dip"
l1_mm = 25.0
bounds_mm = { h1 = [15.0, 25.0], h2 = [4.0, 12.0], h3 = [15.0, 25.0], h4 = [4.0, 12.0] }
chain = [ { from = "thumb.pip", param = "h1", to = "h3", margin_mm = 0.5 } ]
posture = [ { pip_theta_deg = 0.0, alpha_deg = [33.5] }, { pip_theta_deg = 30.0, alpha_deg = [46.7] }, { pip_theta_deg = 60.0, alpha_deg = [61.9] } ]
[[joint]]
name = "rig-a"
l1_mm = 30.0
bounds_mm = { h1 = [20.0, 30.0], h2 = [5.0, 12.0], h3 = [20.0, 30.0], h4 = [7.0, 15.0] }
posture = [ { theta_deg = 0.0, alpha_deg = [34.43] }, { theta_deg = 90.0, alpha_deg = [100.01] } ]
"#;

/// [`VALID`] without its comments and blank lines (so that every mutation
/// lands on a key or a value), plus [`EXTRA`].
fn dense() -> String {
    let mut s: String = VALID
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|l| l.split(" #").next().unwrap_or(l).trim_end().to_owned() + "\n")
        .collect();
    s.push_str(EXTRA);
    s
}

/// What the parser promises of a file it accepts.
fn check_accepted(file: &CalibrationFile) -> Result<(), TestCaseError> {
    prop_assert!(!file.joints.is_empty());
    let r = file.phalanx;
    prop_assert!(r.base_mm.is_finite() && r.base_mm >= 0.0, "{:?}", r);
    prop_assert!(
        r.dip_to_pip_ratio.is_finite() && r.dip_to_pip_ratio > 0.0,
        "{:?}",
        r
    );
    let names: BTreeSet<&str> = file
        .joints
        .iter()
        .map(|j| j.problem.name.as_str())
        .collect();
    prop_assert_eq!(names.len(), file.joints.len(), "joint names repeat");
    for (i, j) in file.joints.iter().enumerate() {
        let name = j.problem.name.as_str();
        prop_assert_eq!(j.hand, JointName::parse(name), "{}", name);
        if let Some(hand) = j.hand {
            prop_assert_eq!(hand.to_string(), name);
        } else {
            // A label never starts with a finger.
            let head = name.split('.').next().unwrap_or(name).to_ascii_lowercase();
            prop_assert!(Finger::ALL.iter().all(|f| f.as_str() != head), "{}", name);
        }
        for c in &j.chain {
            prop_assert!(c.from_index < i, "{}: chain from {}", name, c.from_index);
        }
        for rel in &j.problem.relations {
            prop_assert!(rel.lhs != rel.rhs, "{}: {}", name, rel);
        }
        // The engine takes every accepted problem: a result or an error, no
        // panic (the two-posture method is the cheap one that reads every
        // field; chained bounds have no calibration to come from here).
        let _ = calibrate_joint(&j.problem, &Method::TwoPosture, &Options::default());
        let _ = j.chained_problem(&[]);
    }
    Ok(())
}

fn check(text: &str) -> Result<(), TestCaseError> {
    match parse_calibration_file(text) {
        Ok(file) => check_accepted(&file),
        // Every error is one line.
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(!msg.is_empty() && !msg.contains('\n'), "{:?}", msg);
            Ok(())
        }
    }
}

fn check_bytes(bytes: &[u8]) -> Result<(), TestCaseError> {
    check(&String::from_utf8_lossy(bytes))
}

#[test]
fn the_mutator_finds_numbers_words_and_lines() {
    mutate::self_check();
}

#[test]
fn the_valid_inputs_are_accepted() {
    let file = parse_calibration_file(VALID).unwrap();
    check_accepted(&file).unwrap();
    assert_eq!(file.joints.len(), 3);
    let file = parse_calibration_file(&dense()).unwrap();
    check_accepted(&file).unwrap();
    let names: Vec<&str> = file
        .joints
        .iter()
        .map(|j| j.problem.name.as_str())
        .collect();
    assert_eq!(
        names,
        [
            "index.pip",
            "index.mp",
            "index.dip",
            "thumb.pip",
            "thumb.dip",
            "rig-a"
        ]
    );
    assert_eq!(file.joints[5].hand, None);
    assert_eq!(file.joints[4].chain[0].from_index, 3);
    assert!((file.phalanx.dip_to_pip_ratio - 0.6909).abs() < 1e-12);
}

#[test]
fn every_truncation_gives_a_file_or_an_error() {
    for p in mutate::prefixes(dense().as_bytes()) {
        check_bytes(p).unwrap();
    }
}

proptest! {
    #![proptest_config(mutate::config(256))]

    #[test]
    fn any_text_gives_a_file_or_an_error(text in ".{0,400}") {
        check(&text)?;
    }

    #[test]
    fn any_bytes_give_a_file_or_an_error(
        bytes in prop::collection::vec(any::<u8>(), 0..400)
    ) {
        check_bytes(&bytes)?;
    }
}

proptest! {
    #![proptest_config(mutate::config(192))]

    #[test]
    fn mutated_files_never_panic_and_accepted_ones_keep_the_invariants(
        commented in any::<bool>(),
        muts in mutate::mutations(),
    ) {
        let base = if commented { VALID.to_owned() } else { dense() };
        check_bytes(&mutate::apply_all(base.as_bytes(), &muts))?;
    }
}
