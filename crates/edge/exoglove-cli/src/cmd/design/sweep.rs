//! `exoglove design sweep`: build the family, sweep it, render the report.

use anyhow::Result;
use exoglove_design::report::{self, CurveReport, SpanReport, SweepReport, TrendReport};
use exoglove_design::sweep_all;

use super::args::SweepArgs;
use super::files::{write_outputs, wrote};
use crate::out;

/// Runs `exoglove design sweep`.
pub fn run(args: &SweepArgs) -> Result<()> {
    let fam = args.family()?;
    let grid = args.flexion.grid(args.step_deg)?;
    let curves = sweep_all(&fam.members, &grid)?;
    let mut summary = SweepReport::new(&fam, args.flexion.as_given(args.step_deg), &curves)?;
    let figure = exoglove_plot::design::sweep_figure(&fam.title, &curves);
    let table = (report::SWEEP_HEADER, report::sweep_rows(&curves));
    summary.files = Some(write_outputs(&args.out, &fam.name, table, &figure)?);
    if args.json {
        out::json(&summary)
    } else {
        out::line(&render(&summary))
    }
}

/// The text summary: per curve its minima and where Eqs 7-10 fail, the
/// trends, the paper's claim and the files.
fn render(s: &SweepReport) -> String {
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
            g.fixed,
            g.swept.id()
        );
        text += &trend_text(&g.trend);
    }
    if let Some(claim) = s.paper_claim {
        text += &format!("\n  the paper says: {claim}");
    }
    text + &s.files.as_ref().map(wrote).unwrap_or_default()
}

fn trend_text(t: &TrendReport) -> String {
    format!(
        "\n    k:      {}\n    torque: {}",
        spans_text(&t.k),
        spans_text(&t.torque)
    )
}

/// `decreasing on 0.00..90.00 deg, increasing at 45.0 deg`.
fn spans_text(s: &[SpanReport]) -> String {
    // Bisected ends land within 1e-9 deg of 0; print them as 0, not -0.00.
    let z = |v: f64| if v.abs() < 1e-6 { 0.0 } else { v };
    s.iter()
        .map(|s| {
            let (from, to) = (z(s.from.deg()), z(s.to.deg()));
            if to - from < 1e-3 {
                format!("{} at {from:.1} deg", s.direction)
            } else {
                format!("{} on {from:.2}..{to:.2} deg", s.direction)
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn curve_text(c: &CurveReport, from_deg: f64, to_deg: f64) -> String {
    let min = |v: Option<f64>, at: Option<exoglove_core::Angle>, unit: &str| match (v, at) {
        (Some(v), Some(at)) => format!("{v:.4}{unit} at {:.1} deg", at.deg()),
        _ => "undefined".to_owned(),
    };
    let mut text = format!(
        "\n  {}: min k {}, min torque per newton {}",
        c.label,
        min(c.min_k, c.theta_at_min_k, ""),
        min(
            c.min_torque_per_newton_nmm,
            c.theta_at_min_torque,
            " N mm/N"
        ),
    );
    if c.violations.is_empty() {
        text += &format!("; Eqs 7-10 hold on {from_deg}..{to_deg} deg");
    }
    for v in &c.violations {
        text += &format!(
            "\n    FAILS {} on {:.2}..{:.2} deg (worst margin {:.3} mm): {}",
            v.check.id(),
            v.from.deg(),
            v.to.deg(),
            v.worst_margin_mm,
            v.meaning
        );
    }
    text
}
