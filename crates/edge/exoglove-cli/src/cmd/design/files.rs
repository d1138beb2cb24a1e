//! The files of `exoglove design`: a CSV, the figure as SVG and PNG.

use anyhow::{Context, Result};
use exoglove_design::report::{DesignReport, WrittenFiles};
use exoglove_design::{Curve, Front, SweepPoint};
use std::path::Path;

use super::args::fmt_mm;
use crate::cmd::common::OutDir;

/// Writes `stem.csv`, `stem.svg`, `stem.png` into `dir`.
pub fn write_outputs(
    dir: &Path,
    stem: &str,
    csv: &[u8],
    figure: &exoglove_plot::Figure,
) -> Result<WrittenFiles> {
    let svg = exoglove_plot::render_svg(figure)?;
    let png = exoglove_plot::render_png(figure)?;
    let dir = OutDir::create(dir)?;
    let write = |ext: &str, bytes: &[u8]| dir.write(&format!("{stem}.{ext}"), bytes);
    Ok(WrittenFiles {
        csv: write("csv", csv)?,
        svg: write("svg", svg.as_bytes())?,
        png: write("png", &png)?,
    })
}

/// `wrote CSV` and the figures, one per line.
pub fn wrote(f: &WrittenFiles) -> String {
    format!("\nwrote {}\n      {}\n      {}", f.csv, f.svg, f.png)
}

const SWEEP_HEADER: [&str; 15] = [
    "curve",
    "label",
    "l1_mm",
    "h1_mm",
    "h2_mm",
    "h3_mm",
    "h4_mm",
    "theta_deg",
    "alpha_deg",
    "k",
    "torque_per_newton_nmm",
    "closure_margin_mm",
    "arm_margin_mm",
    "ok",
    "fails",
];

/// One row per curve and grid angle.
pub fn sweep_csv(curves: &[Curve]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(SWEEP_HEADER)?;
    for (i, c) in curves.iter().enumerate() {
        for p in &c.points {
            w.write_record(sweep_record(i + 1, c, p))?;
        }
    }
    w.into_inner().context("CSV buffer")
}

fn sweep_record(n: usize, c: &Curve, p: &SweepPoint) -> [String; 15] {
    let opt = |v: Option<f64>| v.map(|v| format!("{v:.9}")).unwrap_or_default();
    let g = &c.geometry;
    let t = p.theta.rad();
    // The checks failing at this angle (their flexion ranges hold it).
    let fails: Vec<&str> = c
        .violations
        .iter()
        .filter(|v| t >= v.from.rad() - 1e-12 && t <= v.to.rad() + 1e-12)
        .map(|v| v.check.id())
        .collect();
    [
        n.to_string(),
        c.label.clone(),
        fmt_mm(g.l1_mm),
        fmt_mm(g.h_mm[0]),
        fmt_mm(g.h_mm[1]),
        fmt_mm(g.h_mm[2]),
        fmt_mm(g.h_mm[3]),
        format!("{:.6}", p.theta.deg()),
        opt(p.alpha.map(|a| a.deg())),
        opt(p.k),
        opt(p.torque_per_newton_nmm),
        format!("{:.9}", p.margins.closure_margin_mm),
        format!("{:.9}", p.margins.arm_margin_mm),
        p.ok.to_string(),
        fails.join(";"),
    ]
}

const FRONT_HEADER: [&str; 13] = [
    "rank",
    "l1_mm",
    "h1_mm",
    "h2_mm",
    "h3_mm",
    "h4_mm",
    "min_k",
    "theta_at_min_k_deg",
    "min_torque_per_newton_nmm",
    "theta_at_min_torque_deg",
    "size_mm",
    "alpha_from_deg",
    "alpha_to_deg",
];

/// One row per design on the front.
pub fn front_csv(front: &Front) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(FRONT_HEADER)?;
    for (i, d) in front.designs.iter().enumerate() {
        w.write_record(front_record(&DesignReport::new(i + 1, d)))?;
    }
    w.into_inner().context("CSV buffer")
}

fn front_record(r: &DesignReport) -> [String; 13] {
    [
        r.rank.to_string(),
        format!("{:.6}", r.l1_mm),
        format!("{:.6}", r.h_mm[0]),
        format!("{:.6}", r.h_mm[1]),
        format!("{:.6}", r.h_mm[2]),
        format!("{:.6}", r.h_mm[3]),
        format!("{:.9}", r.min_k),
        format!("{:.3}", r.theta_at_min_k.deg()),
        format!("{:.9}", r.min_torque_per_newton_nmm),
        format!("{:.3}", r.theta_at_min_torque.deg()),
        format!("{:.6}", r.size_mm),
        format!("{:.4}", r.alpha_from.deg()),
        format!("{:.4}", r.alpha_to.deg()),
    ]
}
