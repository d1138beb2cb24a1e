//! The files of `exoglove evaluate --out DIR`: `evaluate-trials.csv` (one
//! row per trial and method), `evaluate-summary.csv` (one row per method),
//! the library's tables written as CSV, and the box plots (`evaluate.svg`,
//! `evaluate.png`).

use anyhow::{Context, Result};
use exoglove_eval::report::{self, WrittenFiles};
use exoglove_eval::{Evaluation, Plan};
use std::path::Path;

use super::plots;
use crate::cmd::common::OutDir;

/// Writes the CSV files and the plots into `dir`.
pub fn write_files(dir: &Path, plan: &Plan, eval: &Evaluation) -> Result<WrittenFiles> {
    let trials_csv = csv_bytes(report::TRIALS_HEADER, report::trials_rows(plan, eval))?;
    let summary_csv = csv_bytes(report::SUMMARY_HEADER, report::summary_rows(plan, eval))?;
    let fig = plots::box_figure(plan, eval);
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

/// The table `header` + `rows` as CSV.
fn csv_bytes<const N: usize>(header: [&str; N], rows: Vec<[String; N]>) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header)?;
    for row in rows {
        w.write_record(row)?;
    }
    w.into_inner().context("CSV buffer")
}
