//! Property tests: the closed forms agree with the core model, and the
//! along-theta checks relate to the paper's printed Eqs 7-10 as documented.

use exoglove_core::{Angle, ConstraintReport, Geometry, JointModel};
use exoglove_design::checks::{self, Check};
use exoglove_design::{Linkage, ThetaGrid};
use proptest::prelude::*;

fn geometry() -> impl Strategy<Value = Geometry> {
    (
        15.0..45.0f64,
        1.0..30.0f64,
        1.0..25.0f64,
        1.0..30.0f64,
        1.0..25.0f64,
    )
        .prop_map(|(l1, h1, h2, h3, h4)| Geometry::new(l1, [h1, h2, h3, h4]))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// k and torque per newton from the closed forms equal the core's
    /// `sensitivity_k` and `moment_arm_mm` wherever the core reaches theta.
    #[test]
    fn closed_forms_equal_the_core_model(g in geometry(), theta_deg in 0.0..90.0f64) {
        let Ok(m) = JointModel::new("p", &g) else { return Ok(()) };
        let l = Linkage::new(&g);
        let theta = Angle::from_deg(theta_deg);
        if let (Ok(alpha), Ok(k)) = (m.alpha(theta), m.sensitivity_k(theta)) {
            prop_assume!(l.closure_margin_mm(theta) > 1e-6 && l.arm_mm(theta) > 1e-6);
            let arm = m.moment_arm_mm(alpha).unwrap();
            prop_assert!((l.arm_mm(theta) - arm).abs() < 1e-9 * arm.max(1.0), "{} vs {arm}", l.arm_mm(theta));
            let lk = l.k(theta).unwrap();
            prop_assert!((lk - k).abs() < 1e-8 * k.max(1.0), "{lk} vs {k}");
            // |AC| = 2 l1 sin(alpha/2).
            prop_assert!((l.ac_mm(theta) - 2.0 * g.l1_mm * (alpha * 0.5).sin()).abs() < 1e-9);
        }
    }

    /// The torque per newton is |d AC / d theta| (virtual work).
    #[test]
    fn torque_per_newton_is_the_rate_of_change_of_ac(g in geometry(), theta_deg in 1.0..89.0f64) {
        let l = Linkage::new(&g);
        let t = Angle::from_deg(theta_deg);
        prop_assume!(l.ac_mm(t) > 1.0);
        let h = 1e-6;
        let d = (l.ac_mm(t + Angle::from_rad(h)) - l.ac_mm(t - Angle::from_rad(h))) / (2.0 * h);
        prop_assert!((d.abs() - l.arm_mm(t).abs()).abs() < 1e-5, "{d} vs {}", l.arm_mm(t));
    }

    /// Over 0..90 deg: the along-theta checks pass exactly when the printed
    /// Eq 8 holds and 90 < phi < 180 deg, and then all printed forms hold.
    #[test]
    fn along_theta_checks_versus_printed_forms(g in geometry()) {
        let grid = ThetaGrid::new(Angle::ZERO, Angle::RIGHT, Angle::from_deg(0.25)).unwrap();
        let l = Linkage::new(&g);
        let report = ConstraintReport::of(&g);
        let phi = g.identifiable().phi.deg();
        // Stay off the boundaries, where grid sampling and tolerance decide.
        prop_assume!((phi - 90.0).abs() > 0.5 && report.eq8_margin_mm.abs() > 1e-3);
        let v = checks::violations(&g, &grid);
        let along_ok = !v.iter().any(|v| matches!(v.check, Check::ClosureAlong | Check::ArmAlong));
        let predicted = report.eq8_margin_mm > 0.0 && phi > 90.0 && phi < 180.0;
        prop_assert_eq!(along_ok, predicted, "phi {} eq8 {} {:?}", phi, report.eq8_margin_mm, v);
        if along_ok {
            prop_assert!(report.all_hold(), "{:?}", report);
            prop_assert!(l.max_ac_mm(Angle::ZERO, Angle::RIGHT) <= 2.0 * g.l1_mm);
        }
    }

    /// Eq 10 as printed is necessary for phi > 90 deg (both betas <= 45 deg
    /// give phi <= 90 deg), so the along-theta Eq 9 implies it.
    #[test]
    fn along_theta_eq9_implies_eq10(g in geometry()) {
        let phi = g.identifiable().phi.deg();
        if phi > 90.0 {
            prop_assert!(ConstraintReport::of(&g).holds(exoglove_core::Constraint::Eq10));
        }
    }

    /// The largest |AC| over a range from `max_ac_mm` is at least every sample.
    #[test]
    fn max_ac_bounds_the_samples(g in geometry(), a in -30.0..120.0f64, w in 1.0..120.0f64) {
        let l = Linkage::new(&g);
        let (from, to) = (Angle::from_deg(a), Angle::from_deg(a + w));
        let m = l.max_ac_mm(from, to);
        for i in 0..=200 {
            let t = from + (to - from) * (f64::from(i) / 200.0);
            prop_assert!(l.ac_mm(t) <= m + 1e-9);
        }
    }
}
