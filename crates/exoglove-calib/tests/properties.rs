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
