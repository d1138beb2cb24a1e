//! The files of `exoglove evaluate --out DIR`: `evaluate-trials.csv` (one
//! row per trial and method), `evaluate-summary.csv` (one row per method),
//! the library's tables written as CSV, and the box plots (`evaluate.svg`,
//! `evaluate.png`).

use anyhow::Result;
use exoglove_eval::report::{self, WrittenFiles};
use exoglove_eval::{Evaluation, Plan};
use std::path::Path;

use crate::cmd::common::OutDir;

/// Writes the CSV files and the plots into `dir`.
pub fn write_files(dir: &Path, plan: &Plan, eval: &Evaluation) -> Result<WrittenFiles> {
    let trials_csv =
        crate::cmd::common::csv_bytes(report::TRIALS_HEADER, report::trials_rows(plan, eval))?;
    let summary_csv =
        crate::cmd::common::csv_bytes(report::SUMMARY_HEADER, report::summary_rows(plan, eval))?;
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
