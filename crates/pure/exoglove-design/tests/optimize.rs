//! The Pareto search: its front is non-dominated, satisfies Eqs 7-10 over
//! the whole flexion range, is reproducible from the seed, and approximates
//! a brute-force front.

use exoglove_core::{Angle, ConstraintReport};
use exoglove_design::checks;
use exoglove_design::optimize::{self, Design, SearchSpec, evaluate, insert};
use exoglove_design::{DesignError, Linkage, ParamRange, ThetaGrid};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn small_spec() -> SearchSpec {
    SearchSpec {
        grid_points: 6,
        rounds: 3,
        samples: 4,
        max_front: 120,
        ..SearchSpec::paper_pip()
    }
}

fn run(spec: &SearchSpec, seed: u64) -> optimize::Front {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    optimize::search(spec, &mut rng, &mut |_| {}).unwrap()
}

#[test]
fn the_front_is_non_dominated_and_satisfies_eqs_7_to_10_over_the_whole_range() {
    let spec = small_spec();
    let front = run(&spec, 7);
    assert!(front.designs.len() >= 10, "{}", front.designs.len());
    for (i, a) in front.designs.iter().enumerate() {
        for (j, b) in front.designs.iter().enumerate() {
            assert!(
                i == j || !a.objectives.dominates(&b.objectives),
                "design {i} dominates design {j}"
            );
        }
        let g = &a.geometry;
        assert!(ConstraintReport::of(g).all_hold(), "{g:?}");
        assert!(checks::violations(g, &spec.flexion).is_empty(), "{g:?}");
        // Also on a much finer grid than the search used.
        let fine = ThetaGrid::new(Angle::ZERO, Angle::RIGHT, Angle::from_deg(0.01)).unwrap();
        assert!(checks::all_hold(g, &fine, spec.margin_mm - 1e-6), "{g:?}");
        assert!(spec.l1_mm.lo_mm <= g.l1_mm && g.l1_mm <= spec.l1_mm.hi_mm);
        for (h, r) in g.h_mm.iter().zip(&spec.h_mm) {
            assert!(r.lo_mm <= *h && *h <= r.hi_mm, "{h} outside {r:?}");
        }
    }
    // Sorted by size.
    assert!(
        front
            .designs
            .windows(2)
            .all(|w| w[0].objectives.size_mm <= w[1].objectives.size_mm)
    );
}

#[test]
fn every_front_design_uses_the_shortest_links_that_close_with_the_margin() {
    let spec = small_spec();
    for d in run(&spec, 3).designs {
        let l = Linkage::new(&d.geometry);
        let widest = l.max_ac_mm(spec.flexion.from(), spec.flexion.to());
        let want = spec.l1_mm.lo_mm.max(0.5 * (widest + spec.margin_mm));
        assert!((d.geometry.l1_mm - want).abs() < 1e-9, "{d:?}");
        // Longer links would be strictly worse in k, equal in torque.
        let longer = Linkage::new(&d.geometry).with_l1(d.geometry.l1_mm + 1.0);
        let t = d.objectives.theta_at_min_k;
        assert!(longer.k(t).unwrap() < d.objectives.min_k);
    }
}

#[test]
fn the_same_seed_gives_the_same_front_bit_for_bit() {
    let spec = small_spec();
    let a = run(&spec, 42);
    let b = run(&spec, 42);
    assert_eq!(a, b);
    let c = run(&spec, 43);
    assert_ne!(
        a.designs, c.designs,
        "the refinement should depend on the seed"
    );
}

/// A brute-force front on a dense grid over h1 and h3 (h2, h4 fixed): every
/// one of its designs is matched within 1 % in every objective by a design
/// of the search's front (epsilon-dominance).
#[test]
fn the_front_approximates_a_dense_brute_force_front() {
    let spec = SearchSpec {
        h_mm: [
            ParamRange::new("h1", 20.0, 30.0).unwrap(),
            ParamRange::new("h2", 6.0, 6.0).unwrap(),
            ParamRange::new("h3", 20.0, 30.0).unwrap(),
            ParamRange::new("h4", 8.0, 8.0).unwrap(),
        ],
        grid_points: 8,
        rounds: 5,
        samples: 6,
        max_front: 300,
        ..SearchSpec::paper_pip()
    };
    let front = run(&spec, 1);
    let mut brute: Vec<Design> = Vec::new();
    let n = 81;
    for i in 0..n {
        for j in 0..n {
            let h1 = 20.0 + 10.0 * f64::from(i) / f64::from(n - 1);
            let h3 = 20.0 + 10.0 * f64::from(j) / f64::from(n - 1);
            if let Ok(d) = evaluate([h1, 6.0, h3, 8.0], &spec) {
                insert(&mut brute, d);
            }
        }
    }
    assert!(brute.len() > 20);
    let eps = 0.01;
    let mut missed = 0;
    for b in &brute {
        let o = &b.objectives;
        let covered = front.designs.iter().any(|f| {
            let p = &f.objectives;
            p.min_k >= o.min_k * (1.0 - eps)
                && p.min_torque_per_newton_nmm >= o.min_torque_per_newton_nmm * (1.0 - eps)
                && p.size_mm <= o.size_mm * (1.0 + eps)
        });
        if !covered {
            missed += 1;
        }
    }
    assert_eq!(
        missed,
        0,
        "{missed} of {} brute-force designs not covered",
        brute.len()
    );
}

#[test]
fn ranges_where_eq10_always_fails_give_an_error_naming_it() {
    let spec = SearchSpec {
        h_mm: [
            ParamRange::new("h1", 5.0, 8.0).unwrap(),
            ParamRange::new("h2", 10.0, 12.0).unwrap(),
            ParamRange::new("h3", 5.0, 8.0).unwrap(),
            ParamRange::new("h4", 10.0, 12.0).unwrap(),
        ],
        rounds: 0,
        ..small_spec()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let err = optimize::search(&spec, &mut rng, &mut |_| {}).unwrap_err();
    match err {
        DesignError::NoFeasibleDesign { most_common, .. } => {
            assert!(most_common.contains("Eq 10"), "{most_common}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_zero_margin_and_bad_ranges_are_errors() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let spec = SearchSpec {
        margin_mm: 0.0,
        ..small_spec()
    };
    assert!(matches!(
        optimize::search(&spec, &mut rng, &mut |_| {}),
        Err(DesignError::InvalidValue {
            quantity: "margin",
            ..
        })
    ));
    assert!(ParamRange::new("h1", 3.0, 2.0).is_err());
    assert!(ParamRange::new("h1", -1.0, 2.0).is_err());
    assert!(ParamRange::new("l1", 0.0, 2.0).is_err());
    assert!(ParamRange::new("h2", f64::NAN, 2.0).is_err());
}

#[test]
fn progress_reaches_the_number_of_evaluations() {
    let spec = small_spec();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut last = None;
    let front = optimize::search(&spec, &mut rng, &mut |p| last = Some(p)).unwrap();
    let p = last.unwrap();
    assert_eq!(p.done, front.evaluated);
    assert_eq!(p.total, p.done);
}

#[test]
fn spread_picks_the_extremes_first_and_distinct_designs() {
    let front = run(&small_spec(), 9);
    let pick = optimize::spread(&front.designs, 8);
    assert_eq!(pick.len(), 8);
    let mut sorted = pick.clone();
    sorted.sort_unstable();
    sorted.dedup();
    assert_eq!(sorted.len(), 8, "{pick:?}");
    let smallest = (0..front.designs.len())
        .min_by(|&a, &b| {
            front.designs[a]
                .objectives
                .size_mm
                .total_cmp(&front.designs[b].objectives.size_mm)
        })
        .unwrap();
    assert_eq!(pick[0], smallest);
}
