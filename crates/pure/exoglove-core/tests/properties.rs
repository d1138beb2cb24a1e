//! Property tests for every identity of the measurement model.

use exoglove_core::{Angle, Geometry, JointModel};
use proptest::prelude::*;

/// A random geometry that can be assembled, with a flexion angle in its range.
fn joint_and_theta() -> impl Strategy<Value = (Geometry, JointModel, Angle)> {
    (
        15.0..45.0_f64,
        prop::array::uniform4(2.0..30.0_f64),
        0.02..0.98_f64,
    )
        .prop_filter_map("linkage must assemble", |(l1, h, u)| {
            let g = Geometry::new(l1, h);
            let j = JointModel::new("p", &g).ok()?;
            let (lo, hi) = j.theta_range();
            // Stay off the fold and alpha = 180 deg ends, where derivatives blow up.
            let t = lo + (hi - lo) * u;
            let a = j.alpha(t).ok()?;
            (a.deg() > 2.0 && a.deg() < 178.0 && (t - lo).deg() > 1.0).then_some((g, j, t))
        })
}

proptest! {
    #[test]
    fn theta_alpha_theta_round_trip((_g, j, t) in joint_and_theta()) {
        let a = j.alpha(t).unwrap();
        let back = j.theta(a).unwrap();
        prop_assert!((back - t).rad().abs() < 1e-9, "{t:?} -> {a:?} -> {back:?}");
    }

    #[test]
    fn k_equals_central_difference((_g, j, t) in joint_and_theta()) {
        let d = Angle::from_rad(1e-6);
        let (Ok(ap), Ok(am)) = (j.alpha(t + d), j.alpha(t - d)) else { return Ok(()) };
        let fd = ((ap - am).rad() / (2.0 * d.rad())).abs();
        let k = j.sensitivity_k(t).unwrap();
        prop_assert!((k - fd).abs() <= 1e-5 * (1.0 + k), "k {k} vs fd {fd}");
    }

    #[test]
    fn eq11_identity((g, j, t) in joint_and_theta()) {
        let a = j.alpha(t).unwrap();
        let lhs = (2.0 * g.l1_mm * (a * 0.5).sin()).powi(2);
        let from_h = g.linear().ac_squared_mm2(t);
        let from_id = g.identifiable().linear().ac_squared_mm2(t);
        prop_assert!((lhs - from_h).abs() < 1e-8 * (1.0 + lhs));
        prop_assert!((from_h - from_id).abs() < 1e-8 * (1.0 + lhs));
    }

    #[test]
    fn linear_form_round_trips_through_r1_r2_phi((g, _j, _t) in joint_and_theta()) {
        let lin = g.linear();
        let id = lin.identifiable("p", g.l1_mm).unwrap();
        let want = g.identifiable();
        // r1 >= r2 by convention; the model is symmetric, so compare as a set.
        let (w1, w2) = (want.r1_mm.max(want.r2_mm), want.r1_mm.min(want.r2_mm));
        prop_assert!((id.r1_mm - w1).abs() < 1e-7 && (id.r2_mm - w2).abs() < 1e-7);
        let dphi = (id.phi - want.phi).rad();
        prop_assert!(dphi.sin().abs() < 1e-9 && dphi.cos() > 0.0);
    }

    #[test]
    fn torque_is_force_times_distance_from_o1_to_ac((g, j, t) in joint_and_theta(), f in 0.1..50.0_f64) {
        let p = g.linkage_points("p", t).unwrap();
        let (a, c) = (p.a_mm, p.c_mm);
        let ac = (c[0] - a[0]).hypot(c[1] - a[1]);
        // |cross(A - O1, C - O1)| / |AC|
        let dist = (a[0] * c[1] - a[1] * c[0]).abs() / ac;
        let alpha = j.alpha(t).unwrap();
        let tau = j.torque_nmm(alpha, f).unwrap();
        prop_assert!((tau - f * dist).abs() < 1e-7 * (1.0 + tau.abs()), "tau {tau} vs {}", f * dist);
        // and the inverse
        let back = j.force_for_torque_n(alpha, tau).unwrap();
        prop_assert!((back - f).abs() < 1e-7 * f);
    }

    #[test]
    fn linkage_points_close_the_four_bar((g, j, t) in joint_and_theta()) {
        let p = g.linkage_points("p", t).unwrap();
        let d = |u: [f64; 2], v: [f64; 2]| (u[0] - v[0]).hypot(u[1] - v[1]);
        prop_assert!((d(p.a_mm, p.b_mm) - g.l1_mm).abs() < 1e-9);
        prop_assert!((d(p.c_mm, p.b_mm) - g.l1_mm).abs() < 1e-9);
        // The angle at B is the sensor's alpha.
        let ba = [p.a_mm[0] - p.b_mm[0], p.a_mm[1] - p.b_mm[1]];
        let bc = [p.c_mm[0] - p.b_mm[0], p.c_mm[1] - p.b_mm[1]];
        let at_b = (ba[0] * bc[0] + ba[1] * bc[1]) / (g.l1_mm * g.l1_mm);
        let alpha = j.alpha(t).unwrap();
        prop_assert!((at_b.clamp(-1.0, 1.0).acos() - alpha.rad()).abs() < 1e-6);
        // The points sit where h says, so the model and the coordinates agree.
        prop_assert!((d(p.o1_mm, p.a_mm) - g.identifiable().r1_mm).abs() < 1e-9);
        prop_assert!((d(p.o1_mm, p.c_mm) - g.identifiable().r2_mm).abs() < 1e-9);
    }

    #[test]
    fn every_family_member_has_the_same_theta_of_alpha((g, j, t) in joint_and_theta(), u in 0.0..1.0_f64) {
        let id = g.identifiable();
        let Some((lo, hi)) = id.beta2_range() else { return Ok(()) };
        let member = id.member(lo + (hi - lo) * u);
        prop_assert!(member.h_mm.iter().all(|h| *h >= -1e-9));
        let jm = JointModel::from_identifiable("m", member.identifiable()).unwrap();
        let a = j.alpha(t).unwrap();
        prop_assert!((jm.theta(a).unwrap() - j.theta(a).unwrap()).rad().abs() < 1e-9);
        prop_assert!((jm.torque_nmm(a, 1.0).unwrap() - j.torque_nmm(a, 1.0).unwrap()).abs() < 1e-8);
    }

    #[test]
    fn model_is_symmetric_in_r1_r2((g, j, t) in joint_and_theta()) {
        let s = JointModel::from_identifiable("s", g.identifiable().swapped()).unwrap();
        let a = j.alpha(t).unwrap();
        prop_assert!((s.theta(a).unwrap() - t).rad().abs() < 1e-9);
        prop_assert!((s.sensitivity_k(t).unwrap() - j.sensitivity_k(t).unwrap()).abs() < 1e-9);
        prop_assert!((s.torque_nmm(a, 1.0).unwrap() - j.torque_nmm(a, 1.0).unwrap()).abs() < 1e-9);
    }

    #[test]
    fn eq9_margin_is_never_negative_and_zero_only_at_phi_90(h in prop::array::uniform4(0.5..30.0_f64)) {
        let g = Geometry::new(30.0, h);
        let m = g.constraints().eq9_margin_mm;
        prop_assert!(m >= -1e-12);
        let phi = g.identifiable().phi.deg();
        if (phi - 90.0).abs() > 0.5 {
            prop_assert!(m > 1e-9, "phi {phi}: margin {m}");
        }
    }

    #[test]
    fn batch_equals_single((_g, j, t) in joint_and_theta()) {
        let (lo, hi) = j.alpha_range();
        let alphas: Vec<Angle> = (0..16).map(|i| lo + (hi - lo) * (f64::from(i) / 15.0)).collect();
        let mut out = vec![Angle::ZERO; 16];
        j.theta_batch(&alphas, &mut out).unwrap();
        for (a, o) in alphas.iter().zip(&out) {
            prop_assert!((j.theta(*a).unwrap() - *o).rad().abs() < 1e-15);
        }
        prop_assert!(t.is_finite());
    }

    #[test]
    fn any_alpha_gives_a_number_or_an_error(l1 in 1.0..50.0_f64, h in prop::array::uniform4(0.0..40.0_f64), a in -10.0..10.0_f64) {
        if let Ok(j) = JointModel::new("p", &Geometry::new(l1, h))
            && let Ok(t) = j.theta(Angle::from_rad(a))
        {
            prop_assert!(t.is_finite());
        }
    }
}

#[test]
fn batch_reports_the_index_of_a_bad_alpha() {
    let j = JointModel::new("index.pip", &Geometry::PAPER_INDEX_PIP).unwrap();
    let alphas = [
        Angle::from_deg(40.0),
        Angle::from_rad(f64::NAN),
        Angle::from_deg(50.0),
    ];
    let mut out = [Angle::ZERO; 3];
    let e = j.theta_batch(&alphas, &mut out).unwrap_err().to_string();
    assert!(e.contains("index.pip[1]"), "{e}");
}
