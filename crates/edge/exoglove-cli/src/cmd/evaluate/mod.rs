//! `exoglove evaluate`: a Monte Carlo of calibration protocols (the
//! full-range theta error of each method over simulated sessions) and, with
//! `--advise-postures`, the block angles that minimise the expected
//! full-range error.
//!
//! The simulation, the methods and the statistics live in the pure
//! `exoglove-eval` crate. This edge goes in layers: [`args`] parses the
//! degrees and builds the setting, methods and search; [`run`] runs the
//! trials on a rayon pool (results do not depend on the thread count: each
//! trial has its own random streams) with a progress bar on a terminal;
//! the library's `report` turns the results into the documents, rendered
//! as JSON, as text ([`table`], [`advice`]), or as CSV and box plots
//! ([`files`], with `exoglove_plot::evaluate`'s box plots).
//!
//! The reference figures the output compares with are those of a reference
//! Monte Carlo table, checked by an independent numpy/scipy
//! re-implementation (`crates/pure/exoglove-eval/cross-check/reference_mc.py`).

mod advice;
mod args;
mod files;
mod table;

use anyhow::Result;
use exoglove_eval::report::{AdviceReport, EvaluateReport};
use exoglove_eval::{Plan, Setting, advise};

pub use args::EvaluateArgs;

use super::common;
use crate::out;

/// Runs `exoglove evaluate`.
pub fn run(args: &EvaluateArgs) -> Result<()> {
    let setting = args.setting()?;
    if args.advise_postures {
        return run_advice(args, &setting);
    }
    let plan = Plan::new(setting, args.methods()?, args.trials, args.seed);
    plan.validate()?;
    let pool = common::pool(args.threads)?;
    let pb = common::progress(args.trials as u64, "evaluate", args.quiet);
    let eval = pool.install(|| exoglove_eval::evaluate_parallel(&plan, &|| pb.inc(1)))?;
    pb.finish_and_clear();
    let mut report = EvaluateReport::new(&plan, &eval);
    if let Some(dir) = &args.out {
        report.files = Some(files::write_files(dir, &plan, &eval)?);
    }
    if args.json {
        out::json(&report)
    } else {
        out::line(&table::render(&report))
    }
}

fn run_advice(args: &EvaluateArgs, setting: &Setting) -> Result<()> {
    let (spec, given) = args.advice()?;
    let pool = common::pool(args.threads)?;
    let pb = common::progress(0, "advise (block sets scored)", args.quiet);
    let found = pool.install(|| {
        advise::advise(setting, &spec, args.seed, &|n| {
            pb.set_position(n as u64);
        })
    })?;
    pb.finish_and_clear();
    let o = AdviceReport::new(setting, &spec, given, &found, args.seed);
    if args.json {
        out::json(&o)
    } else {
        out::line(&advice::render(&o))
    }
}
