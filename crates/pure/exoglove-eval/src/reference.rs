//! The reference Monte Carlo figures, reproduced by an independent
//! cross-check (`crates/pure/exoglove-eval/cross-check/reference_mc.py`)
//! (Table 1 index PIP truth, blocks 0/30/60/90, sensor noise
//! 0.1 deg, 10 samples, least squares, ruler sd 1 mm, scored over 0..90 deg,
//! medians over 300 trials).

use crate::method::{Estimator, MethodSpec, blocks_text};
use crate::montecarlo::{Evaluation, Plan};
use crate::setting::{Setting, Truth};
use crate::uncertainty::{Comparison, compare};
use exoglove_core::Geometry;

/// A column of the reference table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Column {
    /// 3 postures (0/30/60).
    Three,
    /// 4 postures (0/30/60/90).
    Four,
    /// 7 postures (0/15/.../90).
    Seven,
    /// 2 postures, h1 and h3 by ruler.
    TwoRuler,
}

impl Column {
    /// The column's heading in the reference table.
    pub fn label(self) -> &'static str {
        match self {
            Column::Three => "3 postures",
            Column::Four => "4 postures",
            Column::Seven => "7 postures",
            Column::TwoRuler => "2 postures, h1 h3 by ruler",
        }
    }

    /// The column a method's protocol corresponds to (same blocks; any
    /// estimator on 0/30/60/90 compares with the 4-posture figure).
    pub fn of(m: &MethodSpec) -> Option<Column> {
        let b = blocks_text(&m.blocks);
        match (m.estimator, b.as_str()) {
            (Estimator::TwoPosture, "0/90") => Some(Column::TwoRuler),
            (Estimator::TwoPosture, _) => None,
            (_, "0/30/60") => Some(Column::Three),
            (_, "0/30/60/90") => Some(Column::Four),
            (_, "0/15/30/45/60/75/90") => Some(Column::Seven),
            _ => None,
        }
    }
}

/// One reference figure: median full-range RMS and max, deg.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Figure {
    /// Median full-range RMS, deg.
    pub rms_deg: f64,
    /// Median full-range max, deg.
    pub max_deg: f64,
}

/// The table: placement sd (deg) and the four columns.
pub const TABLE: [(f64, [(Column, Figure); 4]); 3] = {
    const fn f(rms_deg: f64, max_deg: f64) -> Figure {
        Figure { rms_deg, max_deg }
    }
    [
        (
            0.25,
            [
                (Column::Three, f(0.29, 0.72)),
                (Column::Four, f(0.15, 0.28)),
                (Column::Seven, f(0.12, 0.24)),
                (Column::TwoRuler, f(0.37, 0.57)),
            ],
        ),
        (
            0.5,
            [
                (Column::Three, f(0.51, 1.16)),
                (Column::Four, f(0.29, 0.52)),
                (Column::Seven, f(0.22, 0.45)),
                (Column::TwoRuler, f(0.48, 0.78)),
            ],
        ),
        (
            1.0,
            [
                (Column::Three, f(1.03, 2.25)),
                (Column::Four, f(0.56, 1.00)),
                (Column::Seven, f(0.48, 0.92)),
                (Column::TwoRuler, f(0.81, 1.38)),
            ],
        ),
    ]
};

/// The reference row for `setting`, when it is one of the reference settings.
pub fn row(setting: &Setting) -> Option<&'static [(Column, Figure); 4]> {
    let n = &setting.noise;
    let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
    let matches = setting.truth == Truth::Fixed(Geometry::PAPER_INDEX_PIP)
        && close(n.sensor_sd.deg(), 0.1)
        && n.samples == 10
        && close(n.ruler_sd_mm, 1.0)
        && close(setting.score_from.deg(), 0.0)
        && close(setting.score_to.deg(), 90.0);
    if !matches {
        return None;
    }
    TABLE
        .iter()
        .find(|(s, _)| close(*s, n.placement_sd.deg()))
        .map(|(_, r)| r)
}

/// The reference figure for method `m` in `setting`, if there is one.
pub fn figure(setting: &Setting, m: &MethodSpec) -> Option<(Column, Figure)> {
    let col = Column::of(m)?;
    row(setting)?.iter().find(|(c, _)| *c == col).copied()
}

/// How our order of two methods compares with the reference's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Same order, and significant here.
    Agrees,
    /// Same order, but the paired interval here contains zero.
    AgreesNotSignificant,
    /// The other order here, but not significantly: the data do not order
    /// the two.
    TiedHere,
    /// The other order here, significantly; but the reference's own gap is
    /// smaller than the Monte Carlo error of two independent 300-trial
    /// medians, so the reference does not order the two either.
    DiffersWithinReferenceError,
    /// The other order, significantly, and the reference's gap is larger
    /// than its Monte Carlo error.
    Differs,
}

impl Verdict {
    /// A few words for tables.
    pub fn text(self) -> &'static str {
        match self {
            Verdict::Agrees => "agrees",
            Verdict::AgreesNotSignificant => "agrees (not significant here)",
            Verdict::TiedHere => "tied here",
            Verdict::DiffersWithinReferenceError => {
                "differs, within the reference's Monte Carlo error"
            }
            Verdict::Differs => "differs",
        }
    }

    /// Whether the two results are consistent (everything but `Differs`).
    pub fn consistent(self) -> bool {
        self != Verdict::Differs
    }
}

/// One pair of reference columns, as ordered by the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct PairCheck {
    /// The method (index into the plan) standing for the column the
    /// reference ranks better.
    pub better_by_reference: usize,
    /// The method standing for the column the reference ranks worse.
    pub worse_by_reference: usize,
    /// Reference median RMS of the worse minus the better column, deg.
    pub reference_gap_deg: f64,
    /// Ours, paired: `difference > 0` when we agree. Radians.
    pub ours: Comparison,
    /// 95% Monte Carlo error of the reference's gap, deg: the half-width of
    /// the difference of two independent 300-trial medians, estimated from
    /// our intervals.
    pub reference_error_deg: f64,
    /// The verdict.
    pub verdict: Verdict,
}

/// The trial count of the reference table.
pub const REFERENCE_TRIALS: usize = 300;

/// Bootstrap stream base of the pair checks (apart from the ranking's).
const PAIR_STREAMS: u64 = 1 << 33;

/// Checks our order of the methods that reproduce a reference column
/// (least squares on 3, 4 or 7 postures, and the two-posture method; the
/// first such method per column) against the reference's order, pair by
/// pair. Empty when `setting` is not one of the reference settings.
pub fn order_checks(plan: &Plan, eval: &Evaluation) -> Vec<PairCheck> {
    let Some(row) = row(&plan.setting) else {
        return Vec::new();
    };
    let mut columns: Vec<(usize, Figure)> = Vec::new();
    let mut seen = Vec::new();
    for (i, m) in plan.methods.iter().enumerate() {
        if !matches!(m.estimator, Estimator::LeastSquares | Estimator::TwoPosture) {
            continue;
        }
        let Some(col) = Column::of(m) else { continue };
        if seen.contains(&col) {
            continue;
        }
        seen.push(col);
        if let Some((_, f)) = row.iter().find(|(c, _)| *c == col) {
            columns.push((i, *f));
        }
    }
    let figures = eval.rms_figures();
    let scale = (eval.trials.len() as f64 / REFERENCE_TRIALS as f64).sqrt();
    let z = 1.959_964;
    let mut checks = Vec::new();
    for (x, &(i, fi)) in columns.iter().enumerate() {
        for &(j, fj) in &columns[x + 1..] {
            let ((b, fb), (w, fw)) = if fi.rms_deg <= fj.rms_deg {
                ((i, fi), (j, fj))
            } else {
                ((j, fj), (i, fi))
            };
            let key = PAIR_STREAMS + (b as u64) * 1024 + w as u64;
            let ours = compare(&figures[b], &figures[w], plan.seed, key);
            let se = |m: usize| {
                let iv = eval.summaries[m].rms_median_interval;
                iv.half_width().to_degrees() / z * scale
            };
            let reference_error_deg = z * se(b).hypot(se(w));
            let gap = fw.rms_deg - fb.rms_deg;
            let verdict = match (ours.difference >= 0.0, ours.tied()) {
                (true, false) => Verdict::Agrees,
                (true, true) => Verdict::AgreesNotSignificant,
                (false, true) => Verdict::TiedHere,
                (false, false) if gap <= reference_error_deg => {
                    Verdict::DiffersWithinReferenceError
                }
                (false, false) => Verdict::Differs,
            };
            checks.push(PairCheck {
                better_by_reference: b,
                worse_by_reference: w,
                reference_gap_deg: gap,
                ours,
                reference_error_deg,
                verdict,
            });
        }
    }
    checks
}
