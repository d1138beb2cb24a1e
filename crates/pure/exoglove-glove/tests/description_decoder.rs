//! The glove-description decoder never panics, and every description it
//! accepts is usable: the always-run counterpart of the cargo-fuzz target
//! `fuzz/fuzz_targets/glove_description.rs`, checking the same invariants
//! on arbitrary text and on structured mutations of `config/glove.toml`
//! (byte flips, every truncation, duplicated and deleted lines, numbers
//! replaced by NaN/inf/huge/negative values, renamed keys).

use exoglove_glove::{GloveDescription, GloveError, HandModel, ReadingStatus};
use proptest::prelude::*;
use std::collections::BTreeSet;

#[path = "support/mutate.rs"]
mod mutate;

const VALID: &str = include_str!("../../../../config/glove.toml");

/// What the last joint of [`VALID`] and a `[[muscle]]` entry may also say,
/// every key given, appended to [`dense`].
const EXTRA: &str = "max_pressure_kpa = 350.0
force_channel = 7
muscle_channel = 7

[joint.sensor]
resolution_bits = 12
gain_deg_per_count = 0.087890625
offset_deg = 0.5
direction = -1

[joint.force_sensor]
gain_n_per_count = 0.02
offset_counts = -3

[[muscle]]
joint = \"index.mp\"
resting_length_mm = 110.0
diameter_mm = 5.0
braid_angle_deg = 30.0
operating_contraction_ratio = 0.1
max_force_n = 12.0
max_pressure_kpa = 300.0
";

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

/// Parses `text`; on success checks what the fuzz target checks (the hand
/// model builds and evaluates a frame, every muscle can pull) and the rest
/// of what the decoder promises (at least one joint, unique names and angle
/// channels, every channel one a frame carries, valid sensors, every `Ok`
/// reading finite).
fn check(text: &str) -> Result<(), TestCaseError> {
    let Ok(desc) = GloveDescription::from_toml_str(text) else {
        return Ok(());
    };
    prop_assert!(!desc.joints.is_empty());
    let names: BTreeSet<String> = desc.joints.iter().map(|j| j.name.to_string()).collect();
    prop_assert_eq!(names.len(), desc.joints.len(), "joint names repeat");
    let channels: BTreeSet<usize> = desc.joints.iter().map(|j| j.sensor.channel).collect();
    prop_assert_eq!(channels.len(), desc.joints.len(), "angle channels repeat");
    prop_assert!(desc.angle_channels() <= exoglove_protocol::MAX_ANGLE_CHANNELS);
    prop_assert!(desc.muscle_channels() <= exoglove_protocol::MAX_MUSCLE_CHANNELS);
    prop_assert!(desc.force_channels() <= exoglove_protocol::MAX_FORCE_CHANNELS);
    for j in &desc.joints {
        let s = j.sensor;
        prop_assert!((1..=24).contains(&s.resolution_bits));
        prop_assert!(s.gain_per_count.is_finite() && s.gain_per_count.rad() > 0.0);
        prop_assert!(s.offset.is_finite());
        prop_assert!(s.direction == 1 || s.direction == -1);
        prop_assert!(j.force.gain_n_per_count.is_finite() && j.force.gain_n_per_count > 0.0);
        let m = j.muscle;
        prop_assert!(m.validate("test").is_ok(), "an accepted muscle validates");
        prop_assert!(m.operating_contraction < m.max_contraction());
    }
    let hand = HandModel::nominal(&desc);
    prop_assert!(
        hand.is_ok(),
        "validated description builds: {:?}",
        hand.err()
    );
    let hand = hand.unwrap();
    let need = desc.angle_channels();
    let mut out = Vec::new();
    for c in [0u32, 1, 2048, 4095, u32::MAX] {
        let counts = vec![c; need];
        prop_assert!(hand.evaluate(&counts, &mut out).is_ok(), "enough channels");
        prop_assert_eq!(out.len(), desc.joints.len());
        for r in &out {
            if r.status == ReadingStatus::Ok {
                prop_assert!(
                    r.alpha.is_finite() && r.theta.is_finite(),
                    "an Ok reading is finite: {:?} at {} counts",
                    r,
                    c
                );
            }
        }
    }
    let short = vec![2048u32; need - 1];
    let e = hand.evaluate(&short, &mut out);
    prop_assert!(
        matches!(e, Err(GloveError::MissingChannels { .. })),
        "a short frame is refused: {:?}",
        e
    );
    Ok(())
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
    for text in [VALID.to_owned(), dense()] {
        check(&text).unwrap();
        let desc = GloveDescription::from_toml_str(&text).unwrap();
        assert_eq!(desc.joints.len(), 8);
    }
    let desc = GloveDescription::from_toml_str(&dense()).unwrap();
    let last = &desc.joints[7];
    assert_eq!((last.sensor.direction, last.force.offset_counts), (-1, -3));
    assert!((last.muscle.max_pressure_kpa - 350.0).abs() < 1e-12);
    let mp = desc.joint("index.mp").unwrap().muscle;
    assert!((mp.diameter_mm - 5.0).abs() < 1e-12);
}

#[test]
fn every_truncation_gives_a_description_or_an_error() {
    for p in mutate::prefixes(dense().as_bytes()) {
        check_bytes(p).unwrap();
    }
}

proptest! {
    #![proptest_config(mutate::config(256))]

    #[test]
    fn any_text_gives_a_description_or_an_error(text in ".{0,400}") {
        check(&text)?;
    }

    #[test]
    fn any_bytes_give_a_description_or_an_error(
        bytes in prop::collection::vec(any::<u8>(), 0..400)
    ) {
        check_bytes(&bytes)?;
    }
}

proptest! {
    #![proptest_config(mutate::config(192))]

    #[test]
    fn mutated_descriptions_never_panic_and_accepted_ones_are_valid(
        commented in any::<bool>(),
        muts in mutate::mutations(),
    ) {
        let base = if commented { VALID.to_owned() } else { dense() };
        check_bytes(&mutate::apply_all(base.as_bytes(), &muts))?;
    }
}

/// Found by `mutated_descriptions_never_panic_and_accepted_ones_are_valid`:
/// `l1_mm = 1e308` loaded, and every reading of that joint was a NaN theta
/// marked `Ok` (l1^2 overflows). Fixed in `exoglove_core::JointModel::new`.
#[test]
fn a_link_length_whose_square_overflows_is_refused_not_nan_theta() {
    let text = VALID.replacen("l1_mm = 30.0", "l1_mm = 1e308", 1);
    let e = GloveDescription::from_toml_str(&text).unwrap_err();
    assert!(
        matches!(&e, GloveError::Model(exoglove_core::ModelError::NotFinite { joint, .. }) if joint == "index.pip"),
        "{e}"
    );
    check(&text).unwrap();
}

/// Found by `mutated_descriptions_never_panic_and_accepted_ones_are_valid`:
/// `gain_deg_per_count = 5e-324` is > 0 in degrees and 0 in radians: it
/// loaded, and every count of the sensor gave the same alpha.
#[test]
fn a_sensor_gain_that_is_zero_in_radians_is_refused() {
    let with_gain = |gain: &str| {
        VALID.replacen(
            "gain_deg_per_count = 0.087890625",
            &format!("gain_deg_per_count = {gain}"),
            1,
        )
    };
    let text = with_gain("5e-324");
    let e = GloveDescription::from_toml_str(&text).unwrap_err();
    assert!(
        matches!(&e, GloveError::Invalid { location, field: "gain_deg_per_count", value, .. }
            if location == "joint thumb.pip" && value.parse::<f64>() == Ok(5e-324)),
        "{e}"
    );
    check(&text).unwrap();
    // Small, but not zero in radians: a (useless) sensor, no invalid state.
    let tiny = with_gain("1e-300");
    check(&tiny).unwrap();
    assert!(GloveDescription::from_toml_str(&tiny).is_ok());
}

/// Found by `mutated_descriptions_never_panic_and_accepted_ones_are_valid`:
/// `channel = 18446744073709551615` loaded, and `angle_channels()` then
/// overflowed (a panic in debug, `need_channels = 0` and an out-of-bounds
/// index in `evaluate` in release). Channels a frame cannot carry are now
/// refused on load, naming the joint and the field.
#[test]
fn a_channel_no_frame_can_carry_is_refused_not_an_overflow() {
    for (from, to, field) in [
        ("channel = 3", "channel = 18446744073709551615", "channel"),
        ("channel = 3", "channel = 32", "channel"),
        // The muscle and force channels default to the angle channel.
        ("channel = 3", "channel = 16", "muscle_channel"),
        (
            "channel = 3",
            "channel = 3\nforce_channel = 16",
            "force_channel",
        ),
        (
            "channel = 3",
            "channel = 3\nmuscle_channel = 99",
            "muscle_channel",
        ),
    ] {
        let text = VALID.replacen(from, to, 1);
        let e = GloveDescription::from_toml_str(&text).unwrap_err();
        assert!(
            matches!(&e, GloveError::Invalid { location, field: f, .. }
                if location == "joint index.pip" && *f == field),
            "{to}: {e}"
        );
        check(&text).unwrap();
    }
    let ok = VALID.replacen(
        "channel = 3",
        "channel = 31\nmuscle_channel = 15\nforce_channel = 15",
        1,
    );
    let desc = GloveDescription::from_toml_str(&ok).unwrap();
    assert_eq!(
        (
            desc.angle_channels(),
            desc.muscle_channels(),
            desc.force_channels()
        ),
        (32, 16, 16)
    );
}
