//! Figures of the design analysis: the k / torque sweeps of Figs 4-6 and the
//! Pareto front of `exoglove design optimize`.

use crate::{Band, Figure, LegendAt, Line, Panel, Scatter};
use exoglove_design::{Curve, Front};

/// Two panels, like the paper's Figs 4-6: (a) k(theta), (b) torque per unit
/// muscle force (theta), one line per curve, and shaded the flexion ranges
/// where a curve fails one of Eqs 7-10.
pub fn sweep_figure(title: &str, curves: &[Curve]) -> Figure {
    let x_range = curves.first().and_then(|c| {
        let first = c.points.first()?.theta.deg();
        let last = c.points.last()?.theta.deg();
        Some((first, last))
    });
    // Curves that coincide (the torque of Fig 4) are drawn with decreasing
    // widths, so that every one stays visible; the caption says so.
    let coincide = |value: fn(&exoglove_design::SweepPoint) -> Option<f64>| {
        curves.len() > 1
            && curves
                .iter()
                .all(|c| c.points.len() == curves[0].points.len())
            && (0..curves[0].points.len()).all(|i| {
                let v: Vec<Option<f64>> = curves.iter().map(|c| value(&c.points[i])).collect();
                match v.first().copied().flatten() {
                    Some(a) => v
                        .iter()
                        .all(|b| b.is_some_and(|b| (b - a).abs() <= 1e-9 * a.abs().max(1.0))),
                    None => v.iter().all(Option::is_none),
                }
            })
    };
    let lines = |value: fn(&exoglove_design::SweepPoint) -> Option<f64>| {
        let same = coincide(value);
        let n = curves.len();
        curves
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let mut segments: Vec<Vec<(f64, f64)>> = Vec::new();
                let mut open = false;
                for p in &c.points {
                    match value(p) {
                        Some(v) => {
                            if !open {
                                segments.push(Vec::new());
                                open = true;
                            }
                            if let Some(s) = segments.last_mut() {
                                s.push((p.theta.deg(), v));
                            }
                        }
                        None => open = false,
                    }
                }
                let width = if same {
                    3 + 3 * u32::try_from(n - 1 - i).unwrap_or(0)
                } else {
                    3
                };
                Line {
                    label: c.label.clone(),
                    segments,
                    color: i,
                    width,
                }
            })
            .collect::<Vec<_>>()
    };
    let caption = |base: &str, value: fn(&exoglove_design::SweepPoint) -> Option<f64>| {
        if coincide(value) {
            format!("{base}: all curves coincide")
        } else {
            base.to_owned()
        }
    };
    // One band per failing range, tinted like its curve; one legend entry per curve.
    let bands: Vec<Band> = curves
        .iter()
        .enumerate()
        .flat_map(|(i, c)| {
            let mut ids: Vec<&str> = c.violations.iter().map(|v| v.check.id()).collect();
            ids.dedup();
            let label = format!("{}: fails {}", c.label, ids.join(", "));
            c.violations.iter().map(move |v| Band {
                label: label.clone(),
                color: i,
                from: v.from.deg(),
                to: v.to.deg(),
            })
        })
        .collect();
    let failing = bands.len();
    let x_label = "flexion angle θ (deg)".to_owned();
    // k grows without bound where the links straighten (alpha -> 180 deg);
    // clip the axis so that the other curves stay readable.
    let mut ks: Vec<f64> = curves
        .iter()
        .flat_map(|c| c.points.iter().filter_map(|p| p.k))
        .collect();
    ks.sort_by(f64::total_cmp);
    let k_cap = ks
        .get((ks.len().saturating_sub(1)) * 95 / 100)
        .map(|p| 2.5 * p);
    let k_max = ks.last().copied();
    let y_max = match (k_cap, k_max) {
        (Some(cap), Some(max)) if max > cap => Some(cap),
        _ => None,
    };
    let mut note = if failing == 0 {
        "Eqs 7-10 hold over the whole range for every curve (printed forms at 0/90 deg and along θ).".to_owned()
    } else {
        "Shaded: where a curve fails Eqs 7-10 (eq7, eq8, eq9: the paper's forms at 0 or 90 deg; *_along: at that θ; eq10: everywhere).".to_owned()
    };
    if y_max.is_some() {
        note += " k axis clipped: k grows without bound as the links straighten (α → 180 deg).";
    }
    Figure {
        title: title.to_owned(),
        panels: vec![
            Panel {
                title: caption("(a) sensitivity k (Eq 6)", |p| p.k),
                x_label: x_label.clone(),
                y_label: "k = |dα/dθ| (deg/deg)".to_owned(),
                x_range,
                y_from_zero: true,
                y_max,
                lines: lines(|p| p.k),
                scatters: Vec::new(),
                bands: bands.clone(),
                legend: LegendAt::UpperRight,
            },
            Panel {
                title: caption("(b) torque per unit muscle force (Eq 5)", |p| {
                    p.torque_per_newton_nmm
                }),
                x_label,
                y_label: "τ / F (N·mm/N)".to_owned(),
                x_range,
                y_from_zero: true,
                y_max: None,
                lines: lines(|p| p.torque_per_newton_nmm),
                scatters: Vec::new(),
                bands,
                legend: LegendAt::UpperRight,
            },
        ],
        size: (1400, 560),
        note: Some(note),
    }
}

/// Three projections of the Pareto front; the designs at indices `shown`
/// (the printed table's rows) are drawn larger and numbered from 1.
pub fn front_figure(title: &str, front: &Front, shown: &[usize]) -> Figure {
    let o: Vec<_> = front.designs.iter().map(|d| d.objectives).collect();
    let pick = |f: fn(&exoglove_design::Objectives) -> (f64, f64)| {
        let all = Scatter {
            label: format!("Pareto front ({} designs)", o.len()),
            points: o.iter().map(f).collect(),
            tags: Vec::new(),
            color: 0,
            radius: 3,
        };
        let table = Scatter {
            label: "rows of the table (#)".to_owned(),
            points: shown.iter().filter_map(|&i| o.get(i)).map(f).collect(),
            tags: (1..=shown.len()).map(|i| i.to_string()).collect(),
            color: 1,
            radius: 6,
        };
        vec![all, table]
    };
    let panel = |title: &str, x: &str, y: &str, legend, scatters| Panel {
        title: title.to_owned(),
        x_label: x.to_owned(),
        y_label: y.to_owned(),
        x_range: None,
        y_from_zero: false,
        y_max: None,
        lines: Vec::new(),
        scatters,
        bands: Vec::new(),
        legend,
    };
    let k = "min k over the range (deg/deg)";
    let t = "min τ/F over the range (N·mm/N)";
    let s = "size 2 l1 + h1 + h2 + h3 + h4 (mm)";
    Figure {
        title: title.to_owned(),
        panels: vec![
            panel(
                "sensitivity vs torque",
                k,
                t,
                LegendAt::UpperLeft,
                pick(|o| (o.min_k, o.min_torque_per_newton_nmm)),
            ),
            panel(
                "size vs sensitivity",
                s,
                k,
                LegendAt::LowerRight,
                pick(|o| (o.size_mm, o.min_k)),
            ),
            panel(
                "size vs torque",
                s,
                t,
                LegendAt::LowerRight,
                pick(|o| (o.size_mm, o.min_torque_per_newton_nmm)),
            ),
        ],
        size: (1800, 600),
        note: Some(format!(
            "{} feasible of {} evaluated; every design satisfies Eqs 7-10 over the whole flexion range. Better: higher k, higher τ/F, smaller size.",
            front.feasible, front.evaluated
        )),
    }
}
