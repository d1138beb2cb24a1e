//! The scene loader never panics, and every scene it accepts keeps its
//! invariants: the always-run counterpart of the cargo-fuzz target
//! `fuzz/fuzz_targets/scene.rs`, on structured mutations of a valid scene
//! (byte flips, every truncation, duplicated and deleted lines, numbers
//! replaced by NaN/inf/huge/negative values, renamed keys).

use exoglove_force::{Scene, Shape};
use proptest::prelude::*;

#[path = "../../exoglove-glove/tests/support/mutate.rs"]
mod mutate;

/// Every shape, every optional key, a finger override.
const VALID: &str = r#"[[object]]
name = "ball"
shape = "sphere"
center_mm = [30.0, 65.0, -10.0]
radius_mm = 30.0
stiffness_n_per_mm = 1.5
damping_n_s_per_mm = 0.002

[[object]]
name = "block"
shape = "box"
center_mm = [60.0, 60.0, 0.0]
half_extents_mm = [20.0, 10.0, 30.0]
stiffness_n_per_mm = 3.0

[[object]]
name = "handle"
shape = "cylinder"
center_mm = [50.0, 35.0, -20.0]
axis = [0.0, 0.0, 2.0]
radius_mm = 15.0
half_length_mm = 60.0
stiffness_n_per_mm = 2.0

[hand.index]
phalanx_mm = [42.96, 24.2, 16.72]
radius_mm = 8.0
"#;

/// Parses `bytes`; on success checks what the fuzz target checks.
fn check(bytes: &[u8]) -> Result<(), TestCaseError> {
    let text = String::from_utf8_lossy(bytes);
    let Ok(scene) = Scene::from_toml_str(&text) else {
        return Ok(());
    };
    let v = scene.validate();
    prop_assert!(v.is_ok(), "an accepted scene validates: {:?}", v.err());
    for name in scene.hand.finger_names() {
        let f = scene.hand.finger(name).unwrap();
        let ok = f.validated(name);
        prop_assert!(ok.is_ok(), "{}: {:?}", name, ok.err());
    }
    for o in &scene.objects {
        prop_assert!(o.stiffness_n_per_mm.is_finite() && o.stiffness_n_per_mm > 0.0);
        prop_assert!(o.damping_n_s_per_mm.is_finite() && o.damping_n_s_per_mm >= 0.0);
        if let Shape::Cylinder { axis, .. } = &o.shape {
            let n = axis.iter().map(|x| x * x).sum::<f64>().sqrt();
            prop_assert!(
                (n - 1.0).abs() < 1e-9,
                "{}: axis {:?} normalised",
                o.name,
                axis
            );
        }
        let c = o.shape.center_mm();
        prop_assert!(
            c.iter().all(|x| x.is_finite()),
            "{}: centre {:?}",
            o.name,
            c
        );
        for p in [c, [c[0] + 1.0, c[1] - 2.0, c[2] + 3.0], [0.0, 0.0, 0.0]] {
            let d = o.shape.signed_distance_mm(p);
            prop_assert!(!d.is_nan(), "{}: distance at {:?} is NaN", o.name, p);
        }
        prop_assert!(!o.shape.bounding_radius_mm().is_nan(), "{}", o.name);
    }
    Ok(())
}

#[test]
fn the_mutator_finds_numbers_words_and_lines() {
    mutate::self_check();
}

#[test]
fn the_valid_scene_is_accepted_with_every_shape() {
    let s = Scene::from_toml_str(VALID).unwrap();
    assert_eq!(s.objects.len(), 3);
    check(VALID.as_bytes()).unwrap();
}

#[test]
fn every_truncation_gives_a_scene_or_an_error() {
    for p in mutate::prefixes(VALID.as_bytes()) {
        check(p).unwrap();
    }
}

proptest! {
    #![proptest_config(mutate::config(256))]

    #[test]
    fn any_text_gives_a_scene_or_an_error(text in ".{0,300}") {
        check(text.as_bytes())?;
    }

    #[test]
    fn mutated_scenes_never_panic_and_accepted_ones_keep_their_invariants(
        muts in mutate::mutations()
    ) {
        check(&mutate::apply_all(VALID.as_bytes(), &muts))?;
    }
}
