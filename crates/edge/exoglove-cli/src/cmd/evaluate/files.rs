//! The files of `exoglove evaluate --out DIR`: `evaluate-trials.csv` (one
//! row per trial and method), `evaluate-summary.csv` (one row per method)
//! and the box plots (`evaluate.svg`, `evaluate.png`).

use anyhow::{Context, Result};
use exoglove_eval::method::blocks_text;
use exoglove_eval::report::WrittenFiles;
use exoglove_eval::{
    Evaluation, MethodSpec, MethodSummary, Outcome, Plan, TrialOutcome, reference,
};
use std::path::Path;

use crate::cmd::common::OutDir;

const TRIALS_HEADER: [&str; 15] = [
    "trial",
    "method",
    "status",
    "rms_deg",
    "max_deg",
    "l1_mm",
    "h1_mm",
    "h2_mm",
    "h3_mm",
    "h4_mm",
    "ruler_h1_mm",
    "ruler_h2_mm",
    "ruler_h3_mm",
    "ruler_h4_mm",
    "failure",
];

const SUMMARY_HEADER: [&str; 16] = [
    "method",
    "blocks_deg",
    "failures",
    "rms_median_deg",
    "rms_median_ci95_lo_deg",
    "rms_median_ci95_hi_deg",
    "rms_q1_deg",
    "rms_q3_deg",
    "rms_p10_deg",
    "rms_p90_deg",
    "max_median_deg",
    "max_q1_deg",
    "max_q3_deg",
    "max_p90_deg",
    "reference_rms_deg",
    "reference_max_deg",
];

/// Writes the CSV files and the plots into `dir`.
pub fn write_files(dir: &Path, plan: &Plan, eval: &Evaluation) -> Result<WrittenFiles> {
    let trials_csv = trials_csv(plan, eval)?;
    let summary_csv = summary_csv(plan, eval)?;
    let fig = exoglove_plot::evaluate::box_figure(plan, eval);
    let svg = exoglove_plot::render_svg(&fig)?;
    let png = exoglove_plot::render_png(&fig)?;
    let dir = OutDir::create(dir)?;
    Ok(WrittenFiles {
        csv: vec![
            dir.write("evaluate-trials.csv", &trials_csv)?,
            dir.write("evaluate-summary.csv", &summary_csv)?,
        ],
        svg: dir.write("evaluate.svg", svg.as_bytes())?,
        png: dir.write("evaluate.png", &png)?,
    })
}

fn trials_csv(plan: &Plan, eval: &Evaluation) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(TRIALS_HEADER)?;
    for t in &eval.trials {
        for (m, o) in plan.methods.iter().zip(&t.outcomes) {
            w.write_record(trial_record(t, m, o))?;
        }
    }
    w.into_inner().context("CSV buffer")
}

fn trial_record(t: &TrialOutcome, m: &MethodSpec, o: &Outcome) -> Vec<String> {
    let (status, rms, max, why) = match o {
        Outcome::Scored(s) => (
            "scored",
            format!("{:.6}", s.rms.deg()),
            format!("{:.6}", s.max.deg()),
            String::new(),
        ),
        Outcome::Failed(w) => ("failed", String::new(), String::new(), w.clone()),
    };
    let mut rec = vec![t.trial.to_string(), m.id.clone(), status.into(), rms, max];
    rec.push(format!("{}", t.truth.l1_mm));
    rec.extend(t.truth.h_mm.iter().map(|v| format!("{v:.6}")));
    rec.extend(t.ruler_mm.iter().map(|v| format!("{v:.6}")));
    rec.push(why);
    rec
}

fn summary_csv(plan: &Plan, eval: &Evaluation) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(SUMMARY_HEADER)?;
    for (m, s) in plan.methods.iter().zip(&eval.summaries) {
        w.write_record(summary_record(plan, m, s))?;
    }
    w.into_inner().context("CSV buffer")
}

fn summary_record(plan: &Plan, m: &MethodSpec, s: &MethodSummary) -> [String; 16] {
    let c = |r: f64| {
        if r.is_finite() {
            format!("{:.6}", r.to_degrees())
        } else {
            String::new()
        }
    };
    let r = reference::figure(&plan.setting, m);
    [
        m.id.clone(),
        blocks_text(&m.blocks),
        s.failures.to_string(),
        c(s.rms.median),
        c(s.rms_median_interval.lo),
        c(s.rms_median_interval.hi),
        c(s.rms.q1),
        c(s.rms.q3),
        c(s.rms.p10),
        c(s.rms.p90),
        c(s.max.median),
        c(s.max.q1),
        c(s.max.q3),
        c(s.max.p90),
        r.map(|(_, f)| f.rms_deg.to_string()).unwrap_or_default(),
        r.map(|(_, f)| f.max_deg.to_string()).unwrap_or_default(),
    ]
}
