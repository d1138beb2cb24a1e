//! Properties of the calibration engine on random geometries.

use exoglove_calib::{
    Bounds, CalibError, GaOptions, HParam, JointProblem, Method, Options, Posture, Relation,
    calibrate_joint,
};
use exoglove_core::{Angle, Geometry, JointModel};
use proptest::prelude::*;

/// A random true geometry inside the paper's range, with bounds around it
/// (at least 0.05 mm of room) and the relations it satisfies with room.
fn case() -> impl Strategy<Value = (Geometry, Bounds, Vec<Relation>)> {
    (
        25.0..35.0f64,
        [15.0..30.0f64, 4.0..25.0, 15.0..30.0, 4.0..20.0],
        [0.05..4.0f64, 0.05..4.0, 0.05..4.0, 0.05..4.0],
        [0.05..4.0f64, 0.05..4.0, 0.05..4.0, 0.05..4.0],
    )
        .prop_filter_map("a valid linkage", |(l1, h, below, above)| {
            let g = Geometry::new(l1, h);
            JointModel::new("t", &g).ok()?;
            if !g.constraints().all_hold() || g.constraints().eq9_margin_mm < 1e-3 {
                return None;
            }
            let bounds = Bounds {
                h_mm: core::array::from_fn(|k| ((h[k] - below[k]).max(0.0), h[k] + above[k])),
            };
            let mut relations = Vec::new();
            for (a, b) in [
                (HParam::H1, HParam::H3),
                (HParam::H2, HParam::H4),
                (HParam::H4, HParam::H2),
            ] {
                if h[a.index()] < h[b.index()] - 0.05 {
                    relations.push(Relation { lhs: a, rhs: b });
                }
            }
            Some((g, bounds, relations))
        })
}

fn problem(
    g: &Geometry,
    bounds: Bounds,
    relations: Vec<Relation>,
    noise_deg: [f64; 4],
) -> Option<JointProblem> {
    let m = JointModel::new("t", g).ok()?;
    let mut postures = Vec::new();
    for (t, n) in [0.0, 30.0, 60.0, 90.0].iter().zip(noise_deg) {
        let a = m.alpha(Angle::from_deg(*t)).ok()?;
        postures.push(Posture {
            theta: Angle::from_deg(*t),
            alpha_samples: vec![a + Angle::from_deg(n)],
        });
    }
    Some(JointProblem {
        name: "t.pip".into(),
        l1_mm: g.l1_mm,
        postures,
        bounds,
        relations,
        nominal_mm: None,
    })
}

fn assert_inside(p: &JointProblem, h: &[f64; 4], c: &exoglove_calib::JointCalibration) {
    assert!(p.bounds.contains(h), "{h:?} outside {:?}", p.bounds);
    for r in &p.relations {
        assert!(r.margin_mm(h) > 0.0, "{r}: {h:?}");
    }
    assert!(Geometry::new(p.l1_mm, *h).constraints().all_hold());
    assert!(c.constraints.all_hold());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn exact_data_recover_the_identifiable_geometry((g, bounds, rels) in case()) {
        let p = problem(&g, bounds, rels, [0.0; 4]);
        prop_assume!(p.is_some(), "a posture out of reach");
        let p = p.unwrap();
        let c = calibrate_joint(&p, &Method::Optimal, &Options::default()).unwrap();
        let truth = g.identifiable();
        let got = c.identifiable;
        // r1 <-> r2 is not identifiable: compare as an unordered pair. The sum
        // and product (A and B, C of Eq 11) are well conditioned; the
        // difference |r1 - r2| = sqrt(A - 2 r1 r2) is not when r1 ~ r2, so the
        // individual radii are compared only when they differ by 0.05 mm.
        let (t1, t2) = (truth.r1_mm.max(truth.r2_mm), truth.r1_mm.min(truth.r2_mm));
        let (g1, g2) = (got.r1_mm.max(got.r2_mm), got.r1_mm.min(got.r2_mm));
        prop_assert!((t1 + t2 - g1 - g2).abs() < 1e-6, "{truth:?} vs {got:?}");
        prop_assert!((t1 * t2 - g1 * g2).abs() < 1e-6 * t1 * t2, "{truth:?} vs {got:?}");
        if t1 - t2 > 0.05 {
            prop_assert!((t1 - g1).abs() < 1e-6 && (t2 - g2).abs() < 1e-6, "{truth:?} vs {got:?}");
        }
        prop_assert!((truth.phi.rad() - got.phi.rad()).abs() < 1e-6, "{truth:?} vs {got:?}");
        prop_assert!(c.e_max.deg() < 1e-6);
        for k in 0..4 {
            let (lo, hi) = c.h_range_mm[k];
            prop_assert!(lo - 1e-6 <= g.h_mm[k] && g.h_mm[k] <= hi + 1e-6,
                "true h{} = {} not in [{lo}, {hi}]", k + 1, g.h_mm[k]);
        }
        assert_inside(&p, &c.geometry.h_mm, &c);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, ..ProptestConfig::default() })]

    #[test]
    fn noisy_data_never_leave_the_bounds(
        (g, bounds, rels) in case(),
        noise in [-0.5..0.5f64, -0.5..0.5, -0.5..0.5, -0.5..0.5],
        lsq in any::<bool>(),
    ) {
        let p = problem(&g, bounds, rels, noise);
        prop_assume!(p.is_some(), "a posture out of reach");
        let p = p.unwrap();
        let o = Options {
            objective: if lsq { exoglove_calib::Objective::LeastSquares } else { exoglove_calib::Objective::Minimax },
            max_boxes: 800,
            ..Options::default()
        };
        for method in [Method::Optimal, Method::Ga(GaOptions { generations: 40, ..GaOptions::default() })] {
            match calibrate_joint(&p, &method, &o) {
                Ok(c) => {
                    assert_inside(&p, &c.geometry.h_mm, &c);
                    if let Some(cert) = c.certificate {
                        // Whatever the budget, the bound is below the result.
                        prop_assert!(cert.lower_bound.rad() <= c.e_max.rad() + 1e-9);
                    }
                }
                // Noise may push an alpha beyond what the bounds can reach.
                Err(CalibError::AlphaOutOfReach { .. }) => {}
                Err(e) => prop_assert!(false, "{e}"),
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// Method::Map: with the ruler on the truth and exact postures, the MAP
    /// is the truth; with noisy postures and a noisy ruler, the result stays
    /// inside bounds, relations and Eqs 7-10; with a vague prior (ruler sd
    /// 1 km, no sensor term), the fit of the postures equals the certified
    /// least squares.
    #[test]
    fn map_recovers_the_truth_keeps_the_constraints_and_tends_to_least_squares(
        (g, bounds, rels) in case(),
        noise in [-0.3..0.3f64, -0.3..0.3, -0.3..0.3, -0.3..0.3],
        ruler_err in [-1.0..1.0f64, -1.0..1.0, -1.0..1.0, -1.0..1.0],
    ) {
        let map = |sd_mm: f64| Method::Map(exoglove_calib::MapOptions {
            ruler_sd_mm: sd_mm,
            ..exoglove_calib::MapOptions::REFERENCE
        });
        let exact = problem(&g, bounds, rels.clone(), [0.0; 4]);
        prop_assume!(exact.is_some(), "a posture out of reach");
        let mut exact = exact.unwrap();
        exact.nominal_mm = Some(g.h_mm);
        let c = calibrate_joint(&exact, &map(1.0), &Options::default()).unwrap();
        for k in 0..4 {
            prop_assert!((c.geometry.h_mm[k] - g.h_mm[k]).abs() < 1e-5, "{:?} vs {:?}", c.geometry.h_mm, g.h_mm);
        }

        let noisy = problem(&g, bounds, rels, noise);
        prop_assume!(noisy.is_some(), "a posture out of reach");
        let mut noisy = noisy.unwrap();
        let mut ruler = g.h_mm;
        for (r, e) in ruler.iter_mut().zip(ruler_err) {
            *r = (*r + e).max(0.0);
        }
        noisy.nominal_mm = Some(ruler);
        match calibrate_joint(&noisy, &map(1.0), &Options::default()) {
            Ok(c) => assert_inside(&noisy, &c.geometry.h_mm, &c),
            Err(CalibError::AlphaOutOfReach { .. } | CalibError::ResultViolates { .. }) => {}
            Err(e) => prop_assert!(false, "{e}"),
        }

        // A vague prior: the postures decide, as least squares does (when the
        // least-squares optimum lies inside the bounds, where both agree).
        let lsq = calibrate_joint(&noisy, &Method::Optimal, &Options {
            objective: exoglove_calib::Objective::LeastSquares,
            ..Options::default()
        });
        // Sensor sd 0: every posture weighs the same, so the posterior's data
        // term is the plain sum of squares.
        let vague = calibrate_joint(&noisy, &Method::Map(exoglove_calib::MapOptions {
            ruler_sd_mm: 1e6,
            sensor_sd: Angle::ZERO,
            ..exoglove_calib::MapOptions::REFERENCE
        }), &Options::default());
        if let (Ok(l), Ok(v)) = (lsq, vague) {
            let inside = (0..4).all(|k| {
                let (lo, hi) = noisy.bounds.h_mm[k];
                v.geometry.h_mm[k] > lo + 1e-3 && v.geometry.h_mm[k] < hi - 1e-3
            });
            if inside {
                prop_assert!(v.e_rms.deg() <= l.e_rms.deg() + 1e-6, "map {} vs lsq {}", v.e_rms.deg(), l.e_rms.deg());
            }
        }
    }
}
