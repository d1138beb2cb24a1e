//! Calibration of one joint: `optimal` (minimax and least squares) and `ga`
//! on the paper's index PIP and MP cases.
//!
//! Run with `cargo bench -p exoglove-calib --bench calibrate`. Figures
//! measured on the branch and bound (release build; box counts from its
//! `boxes`, times per box from these runs and the random-joint runs of the
//! same solver):
//!
//! * Paper joints: about 2 us per box. Boxes wider than about 1.5 mm in `s`
//!   get a zero bound (the remainders exceed the residuals): about half of
//!   the boxes on these joints. An interval bound on slices of the box along
//!   `s` took MP minimax from 71 to 57 boxes at 32 slices, for 30% more
//!   instructions, so it was not kept.
//! * Random noisy joints (`random_joints` bench, seeds 1-3): a median of
//!   about 120 boxes and at most about 400 per joint that branch and bound
//!   closes, every one of them proven. Before the chord form at the reach
//!   limit, the vertex bounds and the local solve, joints whose 90 deg
//!   posture is nearly straight at the optimum took 1 000-9 000 boxes
//!   (first-order bounds), and one joint in 1 000 ran to the 50 000-box budget.
//!   `random_joints -- --paper` times the joints of this bench by CPU time.
//! * The Lagrange remainder of the centred form is about four times
//!   narrower than the mean-value one.
//! * The solver before the `(s, q)` boxes needed about 14 us per
//!   least-squares box.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use exoglove_calib::{
    Bounds, GaOptions, HParam, JointProblem, Method, Objective, Options, Posture, Relation,
    calibrate_joint,
};
use exoglove_core::Angle;
use std::hint::black_box;

fn problem(
    name: &str,
    l1: f64,
    p: &[(f64, f64)],
    bounds: Bounds,
    rels: &[(HParam, HParam)],
) -> JointProblem {
    JointProblem {
        name: name.into(),
        l1_mm: l1,
        postures: p
            .iter()
            .map(|&(t, a)| Posture {
                theta: Angle::from_deg(t),
                alpha_samples: vec![Angle::from_deg(a)],
            })
            .collect(),
        bounds,
        relations: rels
            .iter()
            .map(|&(lhs, rhs)| Relation { lhs, rhs })
            .collect(),
        nominal_mm: None,
    }
}

fn bench(c: &mut Criterion) {
    let pip = problem(
        "index.pip",
        30.0,
        &[(0.0, 34.43), (30.0, 58.34), (60.0, 81.04), (90.0, 100.01)],
        Bounds::PAPER_INDEX_PIP,
        &[(HParam::H1, HParam::H3), (HParam::H2, HParam::H4)],
    );
    let mp = problem(
        "index.mp",
        35.0,
        &[(0.0, 60.08), (30.0, 85.41), (60.0, 109.3), (90.0, 128.4)],
        Bounds::PAPER_INDEX_MP,
        &[(HParam::H1, HParam::H3), (HParam::H4, HParam::H2)],
    );
    let minimax = Options::default();
    let lsq = Options {
        objective: Objective::LeastSquares,
        ..Options::default()
    };
    let mut g = c.benchmark_group("calibrate_joint");
    for (name, p) in [("pip", &pip), ("mp", &mp)] {
        g.bench_function(format!("optimal_minimax_{name}"), |b| {
            b.iter(|| calibrate_joint(black_box(p), &Method::Optimal, &minimax).expect("solves"))
        });
        g.bench_function(format!("optimal_lsq_{name}"), |b| {
            b.iter(|| calibrate_joint(black_box(p), &Method::Optimal, &lsq).expect("solves"))
        });
    }
    g.sample_size(10);
    for (name, p) in [("pip", &pip), ("mp", &mp)] {
        g.bench_function(format!("ga_default_{name}"), |b| {
            b.iter(|| {
                calibrate_joint(black_box(p), &Method::Ga(GaOptions::default()), &minimax)
                    .expect("solves")
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
