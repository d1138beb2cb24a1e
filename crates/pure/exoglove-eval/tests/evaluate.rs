//! Properties of the Monte Carlo that must hold whatever the seed.
#![allow(
    clippy::float_cmp,
    reason = "reproducibility is bit-for-bit: exact equality is the point"
)]

use exoglove_core::{Angle, Geometry};
use exoglove_eval::advise::{AdviceSpec, advise};
use exoglove_eval::fit::{ac2, lsq_identifiable};
use exoglove_eval::{
    MethodSpec, NoiseModel, Outcome, Plan, Setting, evaluate_serial, run_trial, simulate,
};

fn reference(placement_deg: f64) -> Setting {
    Setting::paper_pip(NoiseModel::reference(Angle::from_deg(placement_deg)))
}

fn methods(ids: &[&str]) -> Vec<MethodSpec> {
    ids.iter().map(|m| MethodSpec::parse(m).unwrap()).collect()
}

#[test]
fn a_trial_does_not_depend_on_order_or_on_the_other_methods() {
    let s = reference(0.5);
    let alone = Plan::new(s.clone(), methods(&["ruler-map"]), 6, 42);
    let with = Plan::new(
        s,
        methods(&["two-posture", "ruler-map", "seven-posture"]),
        6,
        42,
    );
    // Reverse order, and a different set of companions.
    for t in (0..6).rev() {
        let a = run_trial(&alone, t).unwrap();
        let b = run_trial(&with, t).unwrap();
        assert_eq!(a.outcomes[0], b.outcomes[1], "trial {t}");
        assert_eq!(a.ruler_mm, b.ruler_mm);
    }
    let e1 = evaluate_serial(&alone, &|| {}).unwrap();
    let e2 = evaluate_serial(&alone, &|| {}).unwrap();
    assert_eq!(e1, e2);
    let other = evaluate_serial(&Plan { seed: 43, ..alone }, &|| {}).unwrap();
    assert_ne!(e1.summaries, other.summaries);
}

#[test]
fn without_noise_every_method_recovers_the_whole_range() {
    let mut s = reference(0.0);
    s.noise = NoiseModel {
        placement_sd: Angle::ZERO,
        sensor_sd: Angle::ZERO,
        samples: 3,
        ruler_sd_mm: 0.0,
    };
    let plan = Plan::new(s, MethodSpec::standard(), 2, 5);
    let e = evaluate_serial(&plan, &|| {}).unwrap();
    for m in &e.summaries {
        assert_eq!(m.failures, 0, "{}: {:?}", m.id, m.first_failure);
        // The GA stops short of the exact optimum; the others are exact.
        let tol = if m.id == "ga" { 0.02 } else { 1e-4 };
        assert!(
            m.max.worst.to_degrees() < tol,
            "{}: {}",
            m.id,
            m.max.worst.to_degrees()
        );
    }
}

#[test]
fn placement_error_is_what_the_postures_see() {
    // With no sensor noise the combined alpha of posture j is the true alpha
    // at block + placement error, and the error is N(0, s): its sample sd
    // over many trials is near s.
    let mut s = reference(0.5);
    s.noise.sensor_sd = Angle::ZERO;
    let blocks = MethodSpec::paper_blocks();
    let mut errs = Vec::new();
    for t in 0..400 {
        let h = simulate::hand(&s, 9, t, &blocks).unwrap();
        let p = simulate::postures(&s, &h, &blocks, 9, t).unwrap();
        for q in &p {
            let theta = h.model.theta(q.alpha_samples[0]).unwrap();
            errs.push((theta - q.theta).deg());
        }
    }
    let n = errs.len() as f64;
    let mean = errs.iter().sum::<f64>() / n;
    let sd = (errs.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    assert!(mean.abs() < 0.05, "mean {mean}");
    assert!((sd - 0.5).abs() < 0.04, "sd {sd}");
}

#[test]
fn the_fast_fit_agrees_with_the_engine_inside_the_bounds() {
    // Small noise keeps the least-squares optimum inside Eq 12's bounds, where
    // the engine's certified optimal-lsq and the unconstrained fast fit agree.
    let mut s = reference(0.1);
    s.noise.sensor_sd = Angle::from_deg(0.02);
    let plan = Plan::new(s.clone(), methods(&["optimal-lsq"]), 1, 3);
    let blocks = MethodSpec::paper_blocks();
    for t in 0..5 {
        let h = simulate::hand(&s, 3, t, &blocks).unwrap();
        let p = simulate::postures(&s, &h, &blocks, 3, t).unwrap();
        let theta: Vec<f64> = p.iter().map(|q| q.theta.rad()).collect();
        // Combined as the engine combines them (median, MAD outliers, mean).
        let opts = exoglove_calib::Options::default();
        let d: Vec<f64> = p
            .iter()
            .enumerate()
            .map(|(j, q)| {
                let c = exoglove_calib::samples::combine("t", j, q, &opts).unwrap();
                ac2(30.0, c.alpha)
            })
            .collect();
        let fast = lsq_identifiable(30.0, &theta, &d).unwrap();
        let engine =
            exoglove_eval::montecarlo::calibrate(&plan, &h, &plan.methods[0], p, t).unwrap();
        // The valley is flat along r1 - r2: compare the calibrated curves.
        let mf = exoglove_core::JointModel::from_identifiable("f", fast).unwrap();
        let me = exoglove_core::JointModel::from_identifiable("e", engine).unwrap();
        for deg in (0..=90).step_by(5) {
            let a = h.model.alpha(Angle::from_deg(f64::from(deg))).unwrap();
            let gap = (mf.theta(a).unwrap() - me.theta(a).unwrap()).deg().abs();
            // The engine runs with a 1e-3 deg certified gap in evaluations (see
            // montecarlo.rs), which lets the curve sit up to about 1e-2 deg off
            // the exact least-squares optimum; a wrong fit is off by 0.1 deg or more.
            assert!(gap < 1.5e-2, "trial {t} at {deg} deg: {gap} deg apart");
        }
    }
}

#[test]
fn truth_ranges_draw_valid_hands_and_bad_ranges_are_errors() {
    let mut s = reference(0.5);
    s.truth = exoglove_eval::Truth::Ranges {
        l1_mm: (30.0, 30.0),
        h_mm: [(20.0, 25.0), (5.0, 9.0), (22.0, 28.0), (8.0, 13.0)],
    };
    s.bounds = exoglove_eval::BoundsRule::AroundRuler { half_width_mm: 5.0 };
    let plan = Plan::new(s.clone(), methods(&["optimal-lsq"]), 4, 8);
    let e = evaluate_serial(&plan, &|| {}).unwrap();
    let hands: Vec<[f64; 4]> = e.trials.iter().map(|t| t.truth.h_mm).collect();
    assert!(
        hands.windows(2).all(|w| w[0] != w[1]),
        "a new hand per trial"
    );
    for t in &e.trials {
        assert!(t.truth.constraints().all_hold());
        assert!(
            matches!(t.outcomes[0], Outcome::Scored(_)),
            "{:?}",
            t.outcomes[0]
        );
    }
    // A range that cannot assemble a linkage never yields a hand.
    s.truth = exoglove_eval::Truth::Ranges {
        l1_mm: (5.0, 5.0),
        h_mm: [(40.0, 41.0), (5.0, 6.0), (1.0, 2.0), (1.0, 2.0)],
    };
    let err = run_trial(&Plan::new(s, methods(&["optimal"]), 1, 1), 0).unwrap_err();
    assert!(err.to_string().contains("no true geometry"), "{err}");
    assert!(
        Setting::paper_pip(NoiseModel::reference(Angle::from_deg(-1.0)))
            .validate()
            .is_err()
    );
    let bad = Plan::new(reference(0.5), methods(&["optimal"]), 0, 1);
    assert!(evaluate_serial(&bad, &|| {}).is_err());
    let g = Geometry::new(30.0, [1.0, 1.0, 1.0, 1.0]);
    assert!(
        reference(0.5)
            .check_truth(&g, &MethodSpec::paper_blocks())
            .is_err()
    );
}

#[test]
fn advice_respects_the_range_and_gap_and_more_blocks_help() {
    let s = reference(0.5);
    let spec = AdviceSpec {
        sizes: vec![3, 5],
        coarse_step: Angle::from_deg(15.0),
        fine_step: Angle::from_deg(2.0),
        min_gap: Angle::from_deg(6.0),
        keep: 2,
        ..AdviceSpec::new(25)
    };
    let a = advise(&s, &spec, 4, &|_| {}).unwrap();
    assert_eq!(a.sizes.len(), 2);
    for z in &a.sizes {
        assert_eq!(z.best.len(), 2);
        for c in &z.best {
            assert_eq!(c.blocks.len(), z.size);
            assert!(
                c.blocks
                    .iter()
                    .all(|b| b.deg() >= -1e-9 && b.deg() <= 90.0 + 1e-9)
            );
            assert!(
                c.blocks
                    .windows(2)
                    .all(|w| (w[1] - w[0]).deg() >= 6.0 - 1e-6)
            );
        }
    }
    // Five postures beat three on the same validation trials.
    assert!(a.sizes[1].best[0].objective_rad < a.sizes[0].best[0].objective_rad);
    // Same seed, same advice.
    assert_eq!(a, advise(&s, &spec, 4, &|_| {}).unwrap());
}

#[test]
fn the_same_protocol_twice_is_tied_and_more_postures_are_significantly_better() {
    // optimal-lsq and lsq@0/30/60/90 are one protocol under two names: the
    // same sessions (common random numbers), so exactly the same figures.
    let plan = Plan::new(
        reference(0.5),
        methods(&["optimal-lsq", "lsq@0/30/60/90", "three-posture"]),
        120,
        5,
    );
    let e = evaluate_serial(&plan, &|| {}).unwrap();
    let same =
        exoglove_eval::uncertainty::compare(&e.rms_figures()[0], &e.rms_figures()[1], plan.seed, 0);
    assert_eq!(same.difference, 0.0);
    assert_eq!((same.interval.lo, same.interval.hi), (0.0, 0.0));
    assert!(same.tied());
    // Three postures extrapolate 60..90 deg: worse, and the paired interval
    // says so with 120 trials.
    assert_eq!(*e.ranking.order.last().unwrap(), 2, "{:?}", e.ranking);
    let last = e.ranking.steps.last().unwrap();
    assert!(!last.comparison.tied(), "{last:?}");
    assert!(last.comparison.share_a_better > 0.7, "{last:?}");
    assert_eq!(e.ranking.groups().len(), 2);
    // The median's interval holds the median.
    for s in &e.summaries {
        let iv = s.rms_median_interval;
        assert!(iv.lo <= s.rms.median && s.rms.median <= iv.hi, "{s:?}");
        assert!(iv.hi - iv.lo > 0.0, "{s:?}");
    }
}
