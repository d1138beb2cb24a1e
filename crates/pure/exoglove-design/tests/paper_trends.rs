//! The paper's statements about Figs 4-6, checked angle by angle over
//! 0..90 deg, and golden values from the linkage's geometry.
//!
//! Findings pinned here (see the README, "Design analysis"):
//! * Fig 4 and Fig 5 hold at every angle.
//! * Fig 6, torque: falls with h2, h4 on (0, 90] deg but is *equal* at 0 deg
//!   (with h1 = h3 the torque at full extension is h1, whatever h2, h4).
//! * Fig 6, k: grows with h2, h4 only below about 22.7 deg; above 27.5 deg it
//!   *falls* (in between the three curves cross). The paper's "k is increased
//!   with the increase of h2, h4" holds near extension only.

use exoglove_core::{Angle, Geometry, JointModel};
use exoglove_design::trend::{Quantity, crossings, trend};
use exoglove_design::{Curve, Direction, Preset, ThetaGrid, sweep_all};

fn curves(p: Preset) -> Vec<Curve> {
    sweep_all(&p.members(), &ThetaGrid::paper()).unwrap()
}

fn whole_range(spans: &[exoglove_design::TrendSpan], d: Direction) {
    assert_eq!(spans.len(), 1, "{spans:?}");
    assert_eq!(spans[0].direction, d);
    assert!(spans[0].from.rad().abs() < 1e-15);
    assert!((spans[0].to.deg() - 90.0).abs() < 1e-12);
}

#[test]
fn every_preset_curve_satisfies_eqs_7_to_10_everywhere() {
    for p in Preset::ALL {
        for c in curves(p) {
            assert!(c.all_ok(), "{}: {:?}", c.label, c.violations);
            assert!(c.points.iter().all(|q| q.ok && q.k.is_some()));
        }
    }
}

#[test]
fn fig4_k_falls_with_l1_and_torque_does_not_change_at_every_angle() {
    let c = curves(Preset::Fig4);
    let t = trend(&c).unwrap();
    whole_range(&t.k, Direction::Decreasing);
    whole_range(&t.torque, Direction::Unchanged);
    // Checked on the core model's values too, not only the closed forms.
    for i in 0..c[0].points.len() {
        let k: Vec<f64> = c.iter().map(|c| c.points[i].k.unwrap()).collect();
        assert!(k[0] > k[1] && k[1] > k[2], "theta index {i}: {k:?}");
        let tq: Vec<f64> = c
            .iter()
            .map(|c| c.points[i].torque_per_newton_nmm.unwrap())
            .collect();
        assert!((tq[0] - tq[2]).abs() < 1e-11 * tq[0], "{tq:?}");
    }
}

#[test]
fn fig5_k_and_torque_grow_with_h1_h3_at_every_angle() {
    let t = trend(&curves(Preset::Fig5)).unwrap();
    whole_range(&t.k, Direction::Increasing);
    whole_range(&t.torque, Direction::Increasing);
}

#[test]
fn fig6_torque_falls_with_h2_h4_except_at_full_extension_where_it_is_equal() {
    let c = curves(Preset::Fig6);
    let t = trend(&c).unwrap();
    assert_eq!(t.torque.len(), 2, "{:?}", t.torque);
    assert_eq!(t.torque[0].direction, Direction::Unchanged);
    assert!(t.torque[0].to.deg() < 1e-6, "{:?}", t.torque[0]);
    assert_eq!(t.torque[1].direction, Direction::Decreasing);
    assert!((t.torque[1].to.deg() - 90.0).abs() < 1e-12);
    // At 0 deg the torque per newton is h1 = 15 mm on all three curves.
    for c in &c {
        assert!((c.points[0].torque_per_newton_nmm.unwrap() - 15.0).abs() < 1e-9);
    }
}

#[test]
fn fig6_k_grows_with_h2_h4_only_below_about_23_deg_and_falls_above_27_5_deg() {
    let t = trend(&curves(Preset::Fig6)).unwrap();
    let dirs: Vec<Direction> = t.k.iter().map(|s| s.direction).collect();
    assert_eq!(
        dirs,
        [
            Direction::Increasing,
            Direction::Mixed,
            Direction::Decreasing
        ],
        "{:?}",
        t.k
    );
    assert!((t.k[0].to.deg() - 22.657).abs() < 1e-3, "{:?}", t.k[0]);
    assert!((t.k[2].from.deg() - 27.520).abs() < 1e-3, "{:?}", t.k[2]);
    // Pairwise crossings (independently computed: 22.6570, 27.5203, 25.2278 deg).
    let m = Preset::Fig6.members();
    let x =
        |a: usize, b: usize| crossings(&m[a].1, &m[b].1, Quantity::K, Angle::ZERO, Angle::RIGHT);
    let x01 = x(0, 1);
    let x12 = x(1, 2);
    let x02 = x(0, 2);
    assert_eq!((x01.len(), x12.len(), x02.len()), (1, 1, 1));
    assert!((x01[0].deg() - 22.65703).abs() < 1e-4, "{}", x01[0].deg());
    assert!((x12[0].deg() - 27.52035).abs() < 1e-4, "{}", x12[0].deg());
    assert!((x02[0].deg() - 25.22776).abs() < 1e-4, "{}", x02[0].deg());
}

#[test]
fn h2_h4_have_less_effect_than_h1_h3_at_every_angle_as_the_paper_says() {
    let (c5, c6) = (curves(Preset::Fig5), curves(Preset::Fig6));
    let spread = |c: &[Curve], i: usize, f: fn(&exoglove_design::SweepPoint) -> f64| {
        let v: Vec<f64> = c.iter().map(|c| f(&c.points[i])).collect();
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - v.iter().copied().fold(f64::INFINITY, f64::min)
    };
    for i in 0..c5[0].points.len() {
        let k = |p: &exoglove_design::SweepPoint| p.k.unwrap();
        let t = |p: &exoglove_design::SweepPoint| p.torque_per_newton_nmm.unwrap();
        assert!(spread(&c6, i, k) < spread(&c5, i, k), "k at index {i}");
        assert!(spread(&c6, i, t) < spread(&c5, i, t), "torque at index {i}");
    }
}

/// For h1 = h3 = a, h2 = h4 = b: A = (-b, a); C = (b, a) at 0 deg and (a, -b)
/// at 90 deg. So |AC| = 2b and a at 0 deg, sqrt(2)(a + b) at 90 deg, and the
/// distance from O1 to AC is a at 0 deg and (a - b)/sqrt(2) at 90 deg. With
/// k = torque / sqrt(l1^2 - |AC|^2/4) these give golden values that do not
/// use the model's formulas.
#[test]
fn golden_values_at_0_and_90_deg_from_the_geometry_of_symmetric_linkages() {
    for p in Preset::ALL {
        for (label, g) in p.members() {
            let [a, b, _, _] = g.h_mm;
            let l1 = g.l1_mm;
            let m = JointModel::new(label.clone(), &g).unwrap();
            let t0 = a;
            let t90 = (a - b) / 2f64.sqrt();
            let k0 = t0 / (l1 * l1 - b * b).sqrt();
            let k90 = t90 / (l1 * l1 - 0.5 * (a + b) * (a + b)).sqrt();
            for (theta, t, k) in [(Angle::ZERO, t0, k0), (Angle::RIGHT, t90, k90)] {
                let alpha = m.alpha(theta).unwrap();
                let got_t = m.moment_arm_mm(alpha).unwrap();
                let got_k = m.sensitivity_k(theta).unwrap();
                assert!(
                    (got_t - t).abs() < 1e-9,
                    "{label} at {theta}: torque {got_t} vs {t}"
                );
                assert!(
                    (got_k - k).abs() < 1e-9,
                    "{label} at {theta}: k {got_k} vs {k}"
                );
            }
        }
    }
    // Two spelled out: Fig 4, l1 = 25 mm: k(0) = 15/sqrt(525), k(90) = 0.2 exactly.
    let m = JointModel::new("fig4", &Geometry::new(25.0, [15.0, 10.0, 15.0, 10.0])).unwrap();
    assert!((m.sensitivity_k(Angle::ZERO).unwrap() - 0.654_653_670_7).abs() < 1e-9);
    assert!((m.sensitivity_k(Angle::RIGHT).unwrap() - 0.2).abs() < 1e-12);
}

#[test]
fn paper_claims_match_the_measured_trends_where_they_hold() {
    // The claims as data: Figs 4 and 5 agree everywhere; Fig 6 agrees for
    // the torque on (0, 90] and for k only near extension.
    for p in Preset::ALL {
        let t = trend(&curves(p)).unwrap();
        let claim = p.paper_claim();
        let k_everywhere = t.k.len() == 1 && t.k[0].direction == claim.k;
        let torque_last = t.torque.last().unwrap().direction == claim.torque;
        match p {
            Preset::Fig4 | Preset::Fig5 => {
                assert!(k_everywhere && t.torque.len() == 1 && torque_last)
            }
            Preset::Fig6 => {
                assert!(!k_everywhere);
                assert_eq!(t.k[0].direction, claim.k);
                assert!(torque_last);
            }
        }
    }
}
