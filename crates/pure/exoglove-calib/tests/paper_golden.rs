//! Golden checks on the paper's own data (Fig 8, Eqs 12-15, Table 1).

use exoglove_calib::{
    Bounds, CertificateKind, GaOptions, HParam, JointCalibration, JointProblem, Method, Objective,
    Options, Posture, Relation, calibrate_joint,
};
use exoglove_core::Angle;

fn postures(p: &[(f64, f64)]) -> Vec<Posture> {
    p.iter()
        .map(|&(t, a)| Posture {
            theta: Angle::from_deg(t),
            alpha_samples: vec![Angle::from_deg(a)],
        })
        .collect()
}

fn rel(a: HParam, b: HParam) -> Relation {
    Relation { lhs: a, rhs: b }
}

/// The paper's index PIP case.
pub fn pip() -> JointProblem {
    JointProblem {
        name: "index.pip".into(),
        l1_mm: 30.0,
        postures: postures(&[(0.0, 34.43), (30.0, 58.34), (60.0, 81.04), (90.0, 100.01)]),
        bounds: Bounds::PAPER_INDEX_PIP,
        relations: vec![rel(HParam::H1, HParam::H3), rel(HParam::H2, HParam::H4)],
        nominal_mm: None,
    }
}

/// The paper's index MP case.
pub fn mp() -> JointProblem {
    JointProblem {
        name: "index.mp".into(),
        l1_mm: 35.0,
        postures: postures(&[(0.0, 60.08), (30.0, 85.41), (60.0, 109.3), (90.0, 128.4)]),
        bounds: Bounds::PAPER_INDEX_MP,
        relations: vec![rel(HParam::H1, HParam::H3), rel(HParam::H4, HParam::H2)],
        nominal_mm: None,
    }
}

fn assert_inside(p: &JointProblem, c: &JointCalibration) {
    let h = c.geometry.h_mm;
    assert!(p.bounds.contains(&h), "{h:?} outside bounds");
    for r in &p.relations {
        assert!(r.margin_mm(&h) > 0.0, "{r} fails for {h:?}");
    }
    assert!(c.constraints.all_hold(), "{:?}", c.constraints);
    for (k, (lo, hi)) in c.h_range_mm.iter().enumerate() {
        assert!(
            *lo <= h[k] && h[k] <= *hi,
            "h{} = {} not in its range",
            k + 1,
            h[k]
        );
    }
}

#[test]
fn optimal_pip_beats_the_paper_and_is_certified() {
    let p = pip();
    let c = calibrate_joint(&p, &Method::Optimal, &Options::default()).unwrap();
    println!("{c:#?}");
    assert!(c.e_max.deg() <= 0.1195, "E_max {}", c.e_max.deg());
    let cert = c.certificate.unwrap();
    assert_eq!(cert.kind, CertificateKind::LinearProgram);
    assert!(cert.closed);
    assert!(cert.lower_bound.deg() >= 0.1191, "{cert:?}");
    assert_inside(&p, &c);
    // h4 is not determined by the data: about 8.7 .. 12.7 mm fit equally well.
    let (lo, hi) = c.h_range_mm[3];
    assert!(
        (lo - 8.7).abs() < 0.1 && (hi - 12.7).abs() < 0.1,
        "h4 range {lo}..{hi}"
    );
}

#[test]
fn optimal_mp_beats_the_paper_with_bounds_binding() {
    let p = mp();
    let c = calibrate_joint(&p, &Method::Optimal, &Options::default()).unwrap();
    println!("{c:#?}");
    assert!(c.e_max.deg() <= 0.345, "E_max {}", c.e_max.deg());
    let cert = c.certificate.unwrap();
    assert_eq!(cert.kind, CertificateKind::BranchAndBound);
    assert!(cert.closed, "{cert:?}");
    assert!(cert.lower_bound.deg() >= 0.3440, "{cert:?}");
    assert_inside(&p, &c);
    // h1 and h4 sit on their bounds (h1 = 26, h4 = 10), and the family is
    // pinned there: the data and bounds leave no freedom.
    let h = c.geometry.h_mm;
    assert!(
        (h[0] - 26.0).abs() < 1e-4 && (h[3] - 10.0).abs() < 1e-4,
        "{h:?}"
    );
    for (lo, hi) in c.h_range_mm {
        assert!(hi - lo < 1e-4, "{:?}", c.h_range_mm);
    }
}

#[test]
fn ga_default_seed_no_worse_than_table_1() {
    for (p, paper) in [(pip(), 0.3), (mp(), 1.0)] {
        let c =
            calibrate_joint(&p, &Method::Ga(GaOptions::default()), &Options::default()).unwrap();
        println!("{}: ga E_max {} deg, {:?}", p.name, c.e_max.deg(), c.ga);
        assert!(c.e_max.deg() <= paper, "{}: {}", p.name, c.e_max.deg());
        assert_inside(&p, &c);
    }
}

#[test]
fn least_squares_objective_is_certified_too() {
    for p in [pip(), mp()] {
        let o = Options {
            objective: Objective::LeastSquares,
            ..Options::default()
        };
        let c = calibrate_joint(&p, &Method::Optimal, &o).unwrap();
        let cert = c.certificate.unwrap();
        println!(
            "{}: lsq rms {} deg, e_max {}, {cert:?}",
            p.name,
            c.e_rms.deg(),
            c.e_max.deg()
        );
        assert_inside(&p, &c);
    }
}

/// No feasible h found by sampling beats the certified lower bound (a check
/// of the certificates that does not trust the solver's own arithmetic).
#[test]
fn no_sampled_feasible_h_beats_the_certificate() {
    use exoglove_core::{Geometry, JointModel};
    for p in [pip(), mp()] {
        let c = calibrate_joint(&p, &Method::Optimal, &Options::default()).unwrap();
        let lb = c.certificate.unwrap().lower_bound.deg();
        let mut state: u64 = 12345;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut feasible, mut best) = (0, f64::INFINITY);
        for _ in 0..200_000 {
            let h: [f64; 4] = core::array::from_fn(|k| {
                let (lo, hi) = p.bounds.h_mm[k];
                lo + (hi - lo) * next()
            });
            if p.relations.iter().any(|r| r.margin_mm(&h) <= 0.0) {
                continue;
            }
            let g = Geometry::new(p.l1_mm, h);
            if !g.constraints().all_hold() {
                continue;
            }
            let Ok(m) = JointModel::new("s", &g) else {
                continue;
            };
            let e = p.postures.iter().try_fold(0.0_f64, |acc, q| {
                m.theta(q.alpha_samples[0])
                    .ok()
                    .map(|t| acc.max((t - q.theta).deg().abs()))
            });
            if let Some(e) = e {
                feasible += 1;
                best = best.min(e);
                assert!(
                    e >= lb - 1e-9,
                    "{}: sampled h {h:?} has E_max {e} < bound {lb}",
                    p.name
                );
            }
        }
        println!(
            "{}: {feasible} feasible samples, best {best:.4} deg, bound {lb:.4} deg",
            p.name
        );
        assert!(feasible > 1000);
    }
}

/// With ruler values, the equally good member nearest to them is returned.
#[test]
fn nominal_values_pick_the_nearest_equally_good_h() {
    let dist = |a: &[f64; 4], b: &[f64; 4]| -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
            .sqrt()
    };
    let base = calibrate_joint(&pip(), &Method::Optimal, &Options::default()).unwrap();
    let h0 = base.geometry.h_mm;
    // A member itself comes back unchanged.
    let mut p = pip();
    p.nominal_mm = Some(h0);
    let c = calibrate_joint(&p, &Method::Optimal, &Options::default()).unwrap();
    assert!(
        dist(&c.geometry.h_mm, &h0) < 1e-6,
        "{:?} vs {h0:?}",
        c.geometry.h_mm
    );
    // Table 1's h (not on the optimal family): the member returned is nearer
    // to it than the default one, with the same E_max.
    let table1 = [22.4364, 7.0564, 24.9915, 10.5156];
    p.nominal_mm = Some(table1);
    let c = calibrate_joint(&p, &Method::Optimal, &Options::default()).unwrap();
    assert!(dist(&c.geometry.h_mm, &table1) <= dist(&h0, &table1) + 1e-12);
    assert!(
        dist(&c.geometry.h_mm, &table1) < 0.5,
        "{:?}",
        c.geometry.h_mm
    );
    assert!((c.e_max.deg() - base.e_max.deg()).abs() < 1e-9);
}

#[test]
fn map_uses_the_ruler_values_and_says_what_it_needs() {
    let map = Method::Map(exoglove_calib::MapOptions::REFERENCE);
    // No ruler values: a structured error naming the field.
    match calibrate_joint(&pip(), &map, &Options::default()) {
        Err(exoglove_calib::CalibError::MissingInput { field, method, .. }) => {
            assert_eq!((field, method), ("nominal_mm", "map"));
        }
        other => panic!("{other:?}"),
    }
    // Table 1's h, rounded as a ruler would read them: the MAP stays near
    // them (within the spread a 1 mm ruler allows) and inside the paper's
    // bounds and relations, while its posture fit stays within 0.05 deg
    // RMS of the best possible.
    let mut p = pip();
    let ruler = [22.4, 7.0, 25.0, 10.5];
    p.nominal_mm = Some(ruler);
    let c = calibrate_joint(&p, &map, &Options::default()).unwrap();
    assert_eq!(c.method, "map");
    assert_inside(&p, &c);
    for (h, r) in c.geometry.h_mm.iter().zip(ruler) {
        assert!((h - r).abs() < 0.2, "{:?}", c.geometry.h_mm);
    }
    let lsq = calibrate_joint(
        &p,
        &Method::Optimal,
        &Options {
            objective: Objective::LeastSquares,
            ..Options::default()
        },
    )
    .unwrap();
    assert!(
        c.e_rms.deg() < lsq.e_rms.deg() + 0.05,
        "{} vs {}",
        c.e_rms.deg(),
        lsq.e_rms.deg()
    );
    // A ruler sd of zero pins h to the ruler values (projected into reach).
    let pinned = Method::Map(exoglove_calib::MapOptions {
        ruler_sd_mm: 0.0,
        ..exoglove_calib::MapOptions::REFERENCE
    });
    let c0 = calibrate_joint(&p, &pinned, &Options::default()).unwrap();
    for (h, r) in c0.geometry.h_mm.iter().zip(ruler) {
        assert!((h - r).abs() < 1e-3, "{:?}", c0.geometry.h_mm);
    }
    // Invalid noise is an error naming it.
    let bad = Method::Map(exoglove_calib::MapOptions {
        sensor_sd: Angle::from_deg(f64::NAN),
        ..exoglove_calib::MapOptions::REFERENCE
    });
    match calibrate_joint(&p, &bad, &Options::default()) {
        Err(exoglove_calib::CalibError::InvalidValue { field, .. }) => {
            assert_eq!(field, "sensor_sd_deg");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn ga_early_stop_ends_a_stalled_run_and_reports_its_generations() {
    let p = pip();
    let full = GaOptions::default();
    let run = |o: GaOptions| calibrate_joint(&p, &Method::Ga(o), &Options::default()).unwrap();
    let all = run(full);
    assert_eq!(
        all.ga.unwrap().generations,
        full.generations,
        "no early stop by default"
    );
    let early = GaOptions {
        stall_generations: Some(10),
        ..full
    };
    let a = run(early);
    let stats = a.ga.unwrap();
    assert!(
        stats.generations < full.generations && stats.generations >= 10,
        "{} generations",
        stats.generations
    );
    assert!(stats.evaluations < all.ga.unwrap().evaluations);
    // Deterministic for its seed, inside the constraints, and still near the paper's GA.
    assert_eq!(run(early), a);
    assert_inside(&p, &a);
    assert!(a.e_max.deg() < 0.3, "{}", a.e_max.deg());
    // A stall longer than the run changes nothing.
    let long = GaOptions {
        stall_generations: Some(10 * full.generations),
        ..full
    };
    assert_eq!(run(long), all);
}

#[test]
fn two_posture_without_a_real_root_falls_back_to_least_squares_and_says_so() {
    use exoglove_calib::TwoPostureSolution;
    use exoglove_core::{Geometry, JointModel};
    let g = Geometry::PAPER_INDEX_PIP;
    let m = JointModel::new("index.pip", &g).unwrap();
    let joint = |lower_90_deg: f64| JointProblem {
        name: "index.pip".into(),
        l1_mm: g.l1_mm,
        postures: [(0.0, 0.0), (90.0, lower_90_deg)]
            .iter()
            .map(|&(t, shift)| {
                let a = m.alpha(Angle::from_deg(t)).unwrap();
                Posture {
                    theta: Angle::from_deg(t),
                    alpha_samples: vec![a - Angle::from_deg(shift)],
                }
            })
            .collect(),
        bounds: Bounds {
            h_mm: [(0.0, 120.0); 4],
        },
        relations: Vec::new(),
        nominal_mm: Some(g.h_mm),
    };
    let run = |p: &JointProblem| calibrate_joint(p, &Method::TwoPosture, &Options::default());
    // Exact alphas: a root, which fits exactly.
    let exact = run(&joint(0.0)).unwrap();
    assert_eq!(exact.two_posture, Some(TwoPostureSolution::Root));
    assert!(exact.e_max.deg() < 1e-6, "{}", exact.e_max.deg());
    // A smaller alpha at 90 deg leaves Eq 11 there without a real h4.
    let (p, c) = (1..40)
        .map(|k| joint(0.25 * f64::from(k)))
        .find_map(|p| {
            let c = run(&p).ok()?;
            matches!(c.two_posture, Some(TwoPostureSolution::LeastSquares { .. })).then_some((p, c))
        })
        .expect("some shift has no real root");
    let Some(TwoPostureSolution::LeastSquares { reason }) = &c.two_posture else {
        unreachable!()
    };
    assert!(reason.starts_with("Eq 11 at 90 deg"), "{reason}");
    assert_inside(&p, &c);
    assert_eq!(
        (c.geometry.h_mm[0], c.geometry.h_mm[2]),
        (g.h_mm[0], g.h_mm[2])
    );
    assert!(c.e_max.deg() > 1e-6, "no exact solution, so a residual");
    // Least squares: moving h2 or h4 a little does not fit better.
    let sq = |h: [f64; 4]| -> f64 {
        let m = JointModel::new("t", &Geometry::new(g.l1_mm, h)).unwrap();
        p.postures
            .iter()
            .map(|q| {
                (m.theta(q.alpha_samples[0]).unwrap() - q.theta)
                    .rad()
                    .powi(2)
            })
            .sum()
    };
    let h = c.geometry.h_mm;
    for (k, d) in [(1, 0.01), (1, -0.01), (3, 0.01), (3, -0.01)] {
        let mut x = h;
        x[k] += d;
        assert!(sq(x) >= sq(h) * (1.0 - 1e-9), "h{} {d:+}", k + 1);
    }
}
