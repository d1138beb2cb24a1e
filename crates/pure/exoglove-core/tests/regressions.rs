//! Regression tests, each named after the edge case it pins.

use exoglove_core::{Angle, Geometry, JointModel, ModelError};

#[test]
fn exact_ends_of_the_reach_round_trip_without_nan() {
    let j = JointModel::new("index.pip", &Geometry::PAPER_INDEX_PIP).unwrap();
    let (amin, amax) = j.alpha_range();
    for a in [amin, amax] {
        let t = j.theta(a).unwrap();
        assert!(t.is_finite());
        let back = j.alpha(t).unwrap();
        assert!((back - a).rad().abs() < 1e-6, "{a:?} -> {t:?} -> {back:?}");
    }
    // One ulp-ish beyond the rounding slack is an error, not a clamp.
    assert!(j.theta(amax + Angle::from_rad(1e-9)).is_err());
    assert!(j.theta(amin - Angle::from_rad(1e-9)).is_err());
}

#[test]
fn r1_equal_r2_folds_to_alpha_zero_where_the_moment_arm_is_singular() {
    // h = (10, 10, 10, 10): r1 = r2, so the fully folded linkage has A = C.
    let j = JointModel::new("j", &Geometry::new(30.0, [10.0, 10.0, 10.0, 10.0])).unwrap();
    let (amin, _) = j.alpha_range();
    assert!(amin.rad().abs() < 1e-12);
    match j.moment_arm_mm(Angle::ZERO) {
        Err(ModelError::Singular { .. }) => {}
        other => panic!("expected Singular, got {other:?}"),
    }
}

#[test]
fn alpha_180_deg_gives_singular_k_not_infinity() {
    // A long link pair reaches alpha = 180 deg inside the flexion range.
    let j = JointModel::new("j", &Geometry::new(12.0, [15.0, 10.0, 15.0, 10.0])).unwrap();
    let (_, amax) = j.alpha_range();
    assert!((amax.deg() - 180.0).abs() < 1e-9, "{}", amax.deg());
    let t = j.theta(amax).unwrap();
    assert!(matches!(
        j.sensitivity_k(t),
        Err(ModelError::Singular { .. })
    ));
}

#[test]
fn degrees_given_where_radians_are_meant_are_out_of_reach() {
    // The classic bug: passing 58.34 (degrees) as radians. It must fail loudly.
    let j = JointModel::new("index.pip", &Geometry::PAPER_INDEX_PIP).unwrap();
    assert!(j.theta(Angle::from_rad(58.34)).is_err());
}

#[test]
fn lengths_whose_squares_overflow_are_an_error_not_nan_theta() {
    // l1 = 1e308 mm (a glove description's number replaced by a huge one) and
    // h1 = 5e-324 mm (subnormal) are finite and positive, but l1^2 and r1 r2
    // overflow and underflow: the model took them and gave NaN theta.
    for g in [
        Geometry::new(1e308, [22.0, 7.0, 25.0, 10.5]),
        Geometry::new(1e160, [22.0, 7.0, 25.0, 10.5]),
        Geometry::new(30.0, [5e-324, 0.0, 25.0, 10.5]),
    ] {
        match JointModel::new("index.pip", &g) {
            Err(ModelError::NotFinite {
                joint, quantity, ..
            }) => {
                assert_eq!(joint, "index.pip");
                assert!(quantity.starts_with('c'), "{quantity}");
            }
            other => panic!("{g:?}: expected NotFinite, got {other:?}"),
        }
    }
}
