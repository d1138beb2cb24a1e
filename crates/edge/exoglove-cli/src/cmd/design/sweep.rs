//! `exoglove design sweep`: build the family, sweep it, render the summary.

use anyhow::Result;
use exoglove_design::family::group_trends;
use exoglove_design::sweep_all;
use exoglove_design::trend::trend;

use super::args::SweepArgs;
use super::files::{sweep_csv, write_outputs};
use super::json::{CurveOut, GroupTrendOut, SweepOut, TrendOut};
use crate::out;

/// Runs `exoglove design sweep`.
pub fn run(args: &SweepArgs) -> Result<()> {
    let fam = args.family()?;
    let grid = args.flexion.grid(args.step_deg)?;
    let curves = sweep_all(&fam.members, &grid)?;
    let trend = if fam.ordered && curves.len() > 1 {
        Some(TrendOut::new(&trend(&curves)?))
    } else {
        None
    };
    // A sweep over l1 x h has no single swept parameter: one trend per
    // group of curves that differ in one parameter only.
    let trends_by_group = fam
        .groups
        .iter()
        .zip(group_trends(&curves, &fam.groups)?)
        .map(|(g, t)| GroupTrendOut {
            fixed: g.fixed.clone(),
            swept: g.swept.id(),
            trend: TrendOut::new(&t),
        })
        .collect();
    let figure = exoglove_plot::design::sweep_figure(&fam.title, &curves);
    let files = write_outputs(&args.out, &fam.name, &sweep_csv(&curves)?, &figure)?;
    let summary = SweepOut {
        name: fam.name.clone(),
        title: fam.title.clone(),
        theta_from_deg: args.flexion.theta_from_deg,
        theta_to_deg: args.flexion.theta_to_deg,
        theta_step_deg: args.step_deg,
        curves: curves.iter().map(CurveOut::new).collect(),
        trend,
        trends_by_group,
        paper_claim: fam.preset.map(|p| p.paper_claim().text),
        files,
    };
    if args.json {
        out::json(&summary)
    } else {
        out::line(&render(&summary))
    }
}

/// The text summary: per curve its minima and where Eqs 7-10 fail, the
/// trends, the paper's claim and the files.
fn render(s: &SweepOut) -> String {
    let mut text = format!("{}: {}", s.name, s.title);
    for c in &s.curves {
        text += &curve_text(c, s.theta_from_deg, s.theta_to_deg);
    }
    if let Some(t) = &s.trend {
        text += "\n  as the parameter grows (curves in the order listed):";
        text += &trend_text(t);
    }
    for g in &s.trends_by_group {
        text += &format!(
            "\n  with {}, as {} changes in the order listed:",
            g.fixed, g.swept
        );
        text += &trend_text(&g.trend);
    }
    if let Some(claim) = s.paper_claim {
        text += &format!("\n  the paper says: {claim}");
    }
    text += &format!(
        "\nwrote {}\n      {}\n      {}",
        s.files.csv, s.files.svg, s.files.png
    );
    text
}

fn trend_text(t: &TrendOut) -> String {
    format!("\n    k:      {}\n    torque: {}", t.text.0, t.text.1)
}

fn curve_text(c: &CurveOut, from_deg: f64, to_deg: f64) -> String {
    let min = |v: Option<f64>, at: Option<f64>, unit: &str| match (v, at) {
        (Some(v), Some(at)) => format!("{v:.4}{unit} at {at:.1} deg"),
        _ => "undefined".to_owned(),
    };
    let mut text = format!(
        "\n  {}: min k {}, min torque per newton {}",
        c.label,
        min(c.min_k, c.theta_at_min_k_deg, ""),
        min(
            c.min_torque_per_newton_nmm,
            c.theta_at_min_torque_deg,
            " N mm/N"
        ),
    );
    if c.violations.is_empty() {
        text += &format!("; Eqs 7-10 hold on {from_deg}..{to_deg} deg");
    }
    for v in &c.violations {
        text += &format!(
            "\n    FAILS {} on {:.2}..{:.2} deg (worst margin {:.3} mm): {}",
            v.check, v.from_deg, v.to_deg, v.worst_margin_mm, v.meaning
        );
    }
    text
}
