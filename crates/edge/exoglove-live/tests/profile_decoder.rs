//! The calibration-profile decoder never panics, and every profile it
//! accepts is usable: the always-run counterpart of the cargo-fuzz target
//! `fuzz/fuzz_targets/profile.rs`, checking the same invariant (every
//! joint builds a measurement model and satisfies Eqs 7-10, no joint twice,
//! at least one) and that an accepted profile saves to
//! text that loads back the same, on arbitrary text and on structured
//! mutations of a valid profile (byte flips, every truncation, duplicated
//! and deleted lines, numbers replaced by NaN/inf/huge/negative values,
//! renamed keys).

use exoglove_core::{Angle, JointModel};
use exoglove_glove::GloveDescription;
use exoglove_live::profile::{JointProfile, PROFILE_VERSION, Profile};
use proptest::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

#[path = "../../../pure/exoglove-glove/tests/support/mutate.rs"]
mod mutate;

/// A profile of the first three joints of the default glove on their
/// nominal geometry, as `Profile::save` writes it: every field set, one
/// joint certified. (Three, not all eight: every truncation is parsed, and
/// three joints hold every field.)
fn valid() -> String {
    let desc = GloveDescription::default_glove();
    let joints = desc
        .joints
        .iter()
        .take(3)
        .enumerate()
        .map(|(i, j)| {
            let id = j.nominal.identifiable();
            let e = 0.05 + 0.01 * i as f64;
            JointProfile {
                name: j.name.to_string(),
                method: if i == 0 { "optimal" } else { "two-posture" }.to_owned(),
                l1_mm: j.nominal.l1_mm,
                h_mm: j.nominal.h_mm,
                r1_mm: id.r1_mm,
                r2_mm: id.r2_mm,
                phi_deg: id.phi.deg(),
                e_max_deg: e,
                e_rms_deg: e / 2.0,
                residuals_deg: vec![e, -e / 3.0],
                postures_theta_deg: vec![0.0, 45.0],
                postures_alpha_deg: vec![60.0, 95.5],
                h_range_mm: j.nominal.h_mm.map(|h| (h - 0.5, h + 0.25)),
                certified_gap_deg: (i == 0).then_some(1e-4),
            }
        })
        .collect();
    let p = Profile {
        profile_version: PROFILE_VERSION,
        user: "ada".into(),
        device_id: "00000000c0ffee00".into(),
        firmware: "1.2.3".into(),
        software_version: "0.1.0".into(),
        created: "2025-11-20T10:00:00Z".into(),
        glove: desc.name.clone(),
        joints,
        phalanx_mm: BTreeMap::from([(
            "index".to_owned(),
            BTreeMap::from([("pip".to_owned(), 27.2), ("dip".to_owned(), 18.8)]),
        )]),
    };
    serde_json::to_string_pretty(&p).unwrap() + "\n"
}

fn load(text: &str) -> Result<Profile, exoglove_live::ProfileError> {
    Profile::from_json_str(text, Path::new("test.json"))
}

/// Parses `text`; on success checks what the fuzz target checks (every
/// joint builds a measurement model, and its theta is finite across its
/// reach) and that the profile saves (`Profile::save` writes
/// `to_string_pretty`) to text that loads back equal.
fn check(text: &str) -> Result<(), TestCaseError> {
    let Ok(p) = load(text) else {
        return Ok(());
    };
    prop_assert_eq!(p.profile_version, PROFILE_VERSION);
    prop_assert!(!p.joints.is_empty(), "checked on load: at least one joint");
    for (i, j) in p.joints.iter().enumerate() {
        prop_assert!(
            p.joints[..i].iter().all(|o| o.name != j.name),
            "checked on load: {} once",
            j.name
        );
        prop_assert!(
            exoglove_core::ConstraintReport::of(&j.geometry()).all_hold(),
            "checked on load: {} satisfies Eqs 7-10",
            j.name
        );
        let m = JointModel::new(j.name.clone(), &j.geometry());
        prop_assert!(m.is_ok(), "checked on load: {:?}", m.err());
        let m = m.unwrap();
        let (lo, hi) = m.alpha_range();
        for k in 0..=4 {
            let a = lo + (hi - lo) * (f64::from(k) / 4.0);
            let t = m.theta(a);
            prop_assert!(
                t.as_ref().is_ok_and(|t: &Angle| t.is_finite()),
                "{}: theta({:?}) = {:?}",
                j.name,
                a,
                t
            );
        }
    }
    let saved = serde_json::to_string_pretty(&p).unwrap() + "\n";
    let again = load(&saved);
    prop_assert!(again.is_ok(), "a saved profile loads: {:?}", again.err());
    prop_assert_eq!(again.unwrap(), p);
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
fn the_valid_input_is_accepted() {
    let text = valid();
    let p = load(&text).unwrap();
    assert_eq!(p.joints.len(), 3);
    assert_eq!(p.joints[0].certified_gap_deg, Some(1e-4));
    check(&text).unwrap();
}

#[test]
fn every_truncation_gives_a_profile_or_an_error() {
    let text = valid();
    for p in mutate::prefixes(text.as_bytes()) {
        check_bytes(p).unwrap();
    }
}

proptest! {
    #![proptest_config(mutate::config(256))]

    #[test]
    fn any_text_gives_a_profile_or_an_error(text in ".{0,400}") {
        check(&text)?;
    }

    #[test]
    fn any_json_object_gives_a_profile_or_an_error(
        keys in prop::collection::vec(
            prop::sample::select(vec!["profile_version", "user", "joints", "phalanx_mm", "x"]),
            0..6
        ),
        values in prop::collection::vec(
            prop::sample::select(vec!["1", "1.0", "-1", "null", "\"a\"", "[]", "{}", "[{}]", "1e999"]),
            6
        ),
    ) {
        let body: Vec<String> = keys
            .iter()
            .zip(&values)
            .map(|(k, v)| format!("\"{k}\": {v}"))
            .collect();
        check(&format!("{{{}}}", body.join(", ")))?;
    }
}

proptest! {
    #![proptest_config(mutate::config(192))]

    #[test]
    fn mutated_profiles_never_panic_and_accepted_ones_are_valid(
        muts in mutate::mutations()
    ) {
        check_bytes(&mutate::apply_all(valid().as_bytes(), &muts))?;
    }
}
