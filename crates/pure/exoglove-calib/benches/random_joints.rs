//! `optimal` on random noisy joints whose bounds and relations pin the
//! optimum: the distribution of [`exoglove_calib::testing::random_joints`].
//!
//! ```text
//! cargo bench -p exoglove-calib --bench random_joints -- [--seed 1] [--n 1000] [--lsq] [--write FILE] [--only NAME] [--probe NAME] [--repeat K] [--paper]
//! ```
//!
//! Draws the joints, writes them as calibration-file text and reads them
//! back (so they are the joints `exoglove calibrate FILE` sees; `--write FILE`
//! keeps that file), then calibrates each once with the default options,
//! timing each call by the CPU time of the thread (`CLOCK_THREAD_CPUTIME_ID`;
//! wall time where that is missing), which a
//! loaded machine does not inflate. Prints the median, 99th percentile and
//! maximum time per joint, `--probe NAME` the progress of one joint over budgets, the boxes, and how many are proven (gap closed within the default
//! tolerance), with the slowest joints.
#![allow(missing_docs)]

use exoglove_calib::testing::{calibration_file_text, random_joints};
use exoglove_calib::{
    Bounds, CertificateKind, HParam, JointProblem, Method, Objective, Options, Posture, Relation,
    calibrate_joint, parse_calibration_file,
};
use exoglove_core::Angle;
use std::time::Instant;

/// CPU time of this thread, ns (`CLOCK_THREAD_CPUTIME_ID`; wall time on a
/// loaded machine includes other processes' turns).
fn cpu_ns() -> u64 {
    use nix::time::{ClockId, clock_gettime};
    clock_gettime(ClockId::CLOCK_THREAD_CPUTIME_ID).map_or(0, |t| {
        t.tv_sec() as u64 * 1_000_000_000 + t.tv_nsec() as u64
    })
}

/// The `pct`-th percentile (nearest rank) of sorted values.
fn pct<T: Copy>(sorted: &[T], pct: usize) -> T {
    sorted[(sorted.len() - 1) * pct / 100]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let value = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let seed: u64 = value("--seed").map_or(1, |s| s.parse().expect("--seed: an integer"));
    let n: usize = value("--n").map_or(1000, |s| s.parse().expect("--n: an integer"));
    let lsq = args.iter().any(|a| a == "--lsq");
    let text = calibration_file_text(&random_joints(seed, n));
    if let Some(path) = value("--write") {
        std::fs::write(&path, &text).expect("--write: a writable path");
    }
    let file = parse_calibration_file(&text).expect("the generated file parses");
    let opts = Options {
        objective: if lsq {
            Objective::LeastSquares
        } else {
            Objective::Minimax
        },
        ..Options::default()
    };
    if args.iter().any(|a| a == "--paper") {
        paper(&opts);
        return;
    }
    if let Some(name) = value("--probe") {
        let j = file
            .joints
            .iter()
            .find(|j| j.problem.name == name)
            .expect("--probe: a joint name");
        for budget in [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 50_000] {
            let o = Options {
                max_boxes: budget,
                ..opts
            };
            let Ok(c) = calibrate_joint(&j.problem, &Method::Optimal, &o) else {
                println!("budget {budget}: no feasible point yet");
                continue;
            };
            let cert = c.certificate.expect("certified");
            println!(
                "budget {budget}: value {:.9} deg, lower {:.9} deg, boxes {}",
                match opts.objective {
                    Objective::Minimax => c.e_max.deg(),
                    Objective::LeastSquares => c.e_rms.deg(),
                },
                cert.lower_bound.deg(),
                cert.boxes
            );
            if cert.closed {
                break;
            }
        }
        return;
    }
    let only = value("--only");
    // `--repeat K` calibrates each joint K times (for a profiler), timing the last.
    let repeat: usize = value("--repeat").map_or(1, |s| s.parse().expect("--repeat: an integer"));
    let mut rows = Vec::with_capacity(n);
    let all = Instant::now();
    for j in &file.joints {
        if only.as_ref().is_some_and(|o| *o != j.problem.name) {
            continue;
        }
        for _ in 1..repeat {
            let _ = calibrate_joint(&j.problem, &Method::Optimal, &opts);
        }
        let (t0, c0) = (Instant::now(), cpu_ns());
        let cal = calibrate_joint(&j.problem, &Method::Optimal, &opts);
        let (wall_us, cpu_us) = (
            t0.elapsed().as_secs_f64() * 1e6,
            (cpu_ns() - c0) as f64 * 1e-3,
        );
        let us = if cpu_ns() > 0 { cpu_us } else { wall_us };
        let cert = cal.as_ref().ok().and_then(|c| c.certificate);
        rows.push((us, j.problem.name.clone(), cert));
    }
    let total_s = all.elapsed().as_secs_f64();
    let total_cpu_s: f64 = rows.iter().map(|r| r.0).sum::<f64>() * 1e-6;
    let mut t: Vec<f64> = rows.iter().map(|r| r.0).collect();
    t.sort_by(f64::total_cmp);
    let certs: Vec<_> = rows.iter().filter_map(|r| r.2).collect();
    let lp = certs
        .iter()
        .filter(|c| c.kind == CertificateKind::LinearProgram)
        .count();
    let bnb: Vec<_> = certs
        .iter()
        .filter(|c| c.kind == CertificateKind::BranchAndBound)
        .collect();
    let proven = certs.iter().filter(|c| c.closed).count();
    let mut boxes: Vec<usize> = bnb.iter().map(|c| c.boxes).collect();
    boxes.sort_unstable();
    let failed = rows.len() - certs.len();
    println!(
        "random_joints seed {seed}, {n} joints, {}: {proven} proven, {} not proven, {failed} errors; \
         {lp} by the LP certificate, {} by branch and bound",
        opts.objective.name(),
        certs.len() - proven,
        bnb.len()
    );
    println!(
        "CPU time per joint: median {:.1} us, p99 {:.1} us, max {:.1} us; total {:.3} s CPU, {:.3} s wall",
        pct(&t, 50),
        pct(&t, 99),
        t[t.len() - 1],
        total_cpu_s,
        total_s,
    );
    if !boxes.is_empty() {
        println!(
            "boxes (branch and bound): median {}, p99 {}, max {}, total {}",
            pct(&boxes, 50),
            pct(&boxes, 99),
            boxes[boxes.len() - 1],
            boxes.iter().sum::<usize>()
        );
    }
    rows.sort_by(|a, b| b.0.total_cmp(&a.0));
    println!("slowest:");
    for (us, name, cert) in rows.iter().take(8) {
        match cert {
            Some(c) => println!(
                "  {name}: {us:.0} us, {} boxes, gap {:.2e} deg, {}",
                c.boxes,
                c.gap.deg(),
                if c.closed { "proven" } else { "NOT proven" }
            ),
            None => println!("  {name}: {us:.0} us, error"),
        }
    }
}

/// `--paper`: the paper's index PIP and MP joints (as in the `calibrate`
/// bench), each calibrated 200 times, with the median CPU time per call.
fn paper(opts: &Options) {
    let joint =
        |name: &str, l1: f64, p: &[(f64, f64)], bounds: Bounds, rels: &[(HParam, HParam)]| {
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
        };
    let pip = joint(
        "index.pip",
        30.0,
        &[(0.0, 34.43), (30.0, 58.34), (60.0, 81.04), (90.0, 100.01)],
        Bounds::PAPER_INDEX_PIP,
        &[(HParam::H1, HParam::H3), (HParam::H2, HParam::H4)],
    );
    let mp = joint(
        "index.mp",
        35.0,
        &[(0.0, 60.08), (30.0, 85.41), (60.0, 109.3), (90.0, 128.4)],
        Bounds::PAPER_INDEX_MP,
        &[(HParam::H1, HParam::H3), (HParam::H4, HParam::H2)],
    );
    for j in [&pip, &mp] {
        let mut t: Vec<f64> = (0..200)
            .map(|_| {
                let c0 = cpu_ns();
                let _ = calibrate_joint(j, &Method::Optimal, opts);
                (cpu_ns() - c0) as f64 * 1e-3
            })
            .collect();
        t.sort_by(f64::total_cmp);
        let c = calibrate_joint(j, &Method::Optimal, opts).expect("the paper joint calibrates");
        let boxes = c.certificate.map_or(0, |c| c.boxes);
        println!(
            "{}: median {:.1} us CPU, {boxes} boxes, E_max {:.9} deg, E_rms {:.9} deg",
            j.name,
            pct(&t, 50),
            c.e_max.deg(),
            c.e_rms.deg()
        );
    }
}
