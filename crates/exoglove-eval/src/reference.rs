//! The reference Monte Carlo figures of `../shared/notes/measurement-model.md`,
//! section 3 (Table 1 index PIP truth, blocks 0/30/60/90, sensor noise
//! 0.1 deg, 10 samples, least squares, ruler sd 1 mm, scored over 0..90 deg,
//! medians over 300 trials).

use crate::method::{Estimator, MethodSpec, blocks_text};
use crate::setting::{Setting, Truth};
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
    /// The column's heading in the notes.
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

/// The reference row for `setting`, when it is one of the notes' settings.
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
