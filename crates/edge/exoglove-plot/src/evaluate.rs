//! The box plots of a calibration Monte Carlo (`exoglove evaluate --out`): per method, the p10,
//! quartiles, median and p90 of the full-range RMS and max, notched at the
//! median's 95% bootstrap interval, with the cross-check's reference
//! medians as points.

use crate::{Figure, LegendAt, Line, Panel, Scatter};
use exoglove_eval::stats::Summary;
use exoglove_eval::uncertainty::Interval;
use exoglove_eval::{Evaluation, MethodSummary, Plan, reference};

/// Which figure of a method a panel shows: its quantiles and the median's
/// interval (rad), and the reference's median (deg).
struct Pick {
    title: &'static str,
    ours: fn(&MethodSummary) -> (&Summary, Interval),
    reference_deg: fn(&reference::Figure) -> f64,
}

/// Box plots of the full-range RMS and max per method, built from
/// exoglove-plot's lines. Method `i` sits at x = i + 1; the legend names it.
pub fn box_figure(plan: &Plan, eval: &Evaluation) -> Figure {
    let rms = Pick {
        title: "full-range RMS error",
        ours: |s| (&s.rms, s.rms_median_interval),
        reference_deg: |f| f.rms_deg,
    };
    let max = Pick {
        title: "full-range max error",
        ours: |s| (&s.max, s.max_median_interval),
        reference_deg: |f| f.max_deg,
    };
    let n = &plan.setting.noise;
    Figure {
        title: format!(
            "Calibration Monte Carlo: {} trials, placement {} deg, sensor {} deg x {}, ruler {} mm (seed {})",
            plan.trials,
            n.placement_sd.deg(),
            n.sensor_sd.deg(),
            n.samples,
            n.ruler_sd_mm,
            plan.seed
        ),
        panels: vec![panel(plan, eval, &rms), panel(plan, eval, &max)],
        size: (1500, 650),
        note: Some(
            "boxes: quartiles and median, notched at the median's 95% bootstrap interval; whiskers: p10..p90; failed trials count as worst".into(),
        ),
    }
}

/// The top of a panel, deg: above the largest finite p90.
fn top_deg(eval: &Evaluation, pick: &Pick) -> f64 {
    eval.summaries
        .iter()
        .map(|s| (pick.ours)(s).0.p90)
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max)
        .to_degrees()
        * 1.15
        + 1e-3
}

fn panel(plan: &Plan, eval: &Evaluation, pick: &Pick) -> Panel {
    let top = top_deg(eval, pick);
    let mut lines = Vec::new();
    let mut refs = Vec::new();
    for (i, (m, s)) in plan.methods.iter().zip(&eval.summaries).enumerate() {
        let x = (i + 1) as f64;
        let (q, ci) = (pick.ours)(s);
        lines.push(box_line(format!("{} {}", i + 1, m.id), i, x, q, ci, top));
        if let Some((_, f)) = reference::figure(&plan.setting, m) {
            refs.push((x, (pick.reference_deg)(&f)));
        }
    }
    let mut scatters = Vec::new();
    if !refs.is_empty() {
        scatters.push(Scatter {
            label: "cross-check reference median".into(),
            points: refs,
            tags: Vec::new(),
            color: 6,
            radius: 5,
        });
    }
    Panel {
        title: pick.title.into(),
        x_label: "method (number in the legend)".into(),
        y_label: "deg".into(),
        x_range: Some((0.3, plan.methods.len() as f64 + 0.7 + 2.5)),
        y_from_zero: true,
        y_max: Some(top),
        lines,
        scatters,
        bands: Vec::new(),
        legend: LegendAt::UpperRight,
    }
}

/// One notched box at `x`; a failed trial's infinity is drawn at `top`.
fn box_line(label: String, color: usize, x: f64, q: &Summary, ci: Interval, top: f64) -> Line {
    let cap = |v: f64| if v.is_finite() { v.to_degrees() } else { top };
    let (p10, q1, med, q3, p90) = (cap(q.p10), cap(q.q1), cap(q.median), cap(q.q3), cap(q.p90));
    // The notch: the median's 95% bootstrap interval (kept inside the box);
    // two notches that do not overlap differ.
    let (lo, hi) = (cap(ci.lo).clamp(q1, q3), cap(ci.hi).clamp(q1, q3));
    let (w, n) = (0.3, 0.15);
    Line {
        label,
        segments: vec![
            vec![
                (x - w, q1),
                (x + w, q1),
                (x + w, lo),
                (x + n, med),
                (x + w, hi),
                (x + w, q3),
                (x - w, q3),
                (x - w, hi),
                (x - n, med),
                (x - w, lo),
                (x - w, q1),
            ],
            vec![(x - n, med), (x + n, med)],
            vec![(x, p10), (x, q1)],
            vec![(x, q3), (x, p90)],
        ],
        color,
        width: 2,
    }
}
