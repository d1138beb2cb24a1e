//! The documents of a sweep ([`SweepReport`]) and of a Pareto search
//! ([`OptimizeReport`]), built from the results: what every face
//! (`exoglove design --json`, its text, a binding) prints.
//!
//! Angles are [`Angle`]s (radians) inside; serialised, they are degrees
//! under keys ending in `_deg`. The flexion range the caller asked for is
//! echoed as given ([`FlexionAsGiven`], degrees: 60 deg through radians
//! and back would print as 59.99999999999999).
//!
//! The same results as tables of text cells ([`sweep_rows`],
//! [`front_rows`]) are what `exoglove design` writes as CSV.

mod tables;

use exoglove_core::Angle;
use serde::{Serialize, Serializer};

pub use tables::{FRONT_HEADER, SWEEP_HEADER, front_rows, sweep_rows};

use crate::checks::{Check, Violation};
use crate::error::DesignError;
use crate::family::{Family, Swept, group_trends};
use crate::optimize::{self, Design, Front, ParamRange, SearchSpec};
use crate::sweep::Curve;
use crate::trend::{Direction, Trend, TrendSpan, trend};

fn ser_deg<S: Serializer>(a: &Angle, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(a.deg())
}

fn ser_opt_deg<S: Serializer>(a: &Option<Angle>, s: S) -> Result<S::Ok, S::Error> {
    a.map(Angle::deg).serialize(s)
}

fn ser_check_id<S: Serializer>(c: &Check, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(c.id())
}

fn ser_direction_id<S: Serializer>(d: &Direction, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(d.id())
}

fn ser_swept_id<S: Serializer>(w: &Swept, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(w.id())
}

/// The flexion range as the caller gave it, deg: echoed in the document as
/// given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlexionAsGiven {
    /// Start of the range, deg.
    pub from_deg: f64,
    /// End of the range, deg.
    pub to_deg: f64,
    /// Step of the grid, deg.
    pub step_deg: f64,
}

/// The files a caller wrote beside the document, as it names them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WrittenFiles {
    /// The CSV file.
    pub csv: String,
    /// The SVG figure.
    pub svg: String,
    /// The PNG figure.
    pub png: String,
}

/// A flexion range where one of Eqs 7-10 fails.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ViolationReport {
    /// The check (serialised as its id, `eq8`).
    #[serde(serialize_with = "ser_check_id")]
    pub check: Check,
    /// What it requires, as text.
    pub meaning: &'static str,
    /// First failing angle.
    #[serde(rename = "from_deg", serialize_with = "ser_deg")]
    pub from: Angle,
    /// Last failing angle.
    #[serde(rename = "to_deg", serialize_with = "ser_deg")]
    pub to: Angle,
    /// The most negative margin over the range, mm.
    pub worst_margin_mm: f64,
}

impl ViolationReport {
    /// The violation `v`.
    pub fn new(v: &Violation) -> Self {
        ViolationReport {
            check: v.check,
            meaning: v.check.formula(),
            from: v.from,
            to: v.to,
            worst_margin_mm: v.worst_margin_mm,
        }
    }
}

/// One swept linkage: its minima and where Eqs 7-10 fail.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CurveReport {
    /// The curve's label.
    pub label: String,
    /// Its l1, mm.
    pub l1_mm: f64,
    /// Its h1..h4, mm.
    pub h_mm: [f64; 4],
    /// Smallest k over the grid (`None` where the linkage never closes).
    pub min_k: Option<f64>,
    /// Where it is.
    #[serde(rename = "theta_at_min_k_deg", serialize_with = "ser_opt_deg")]
    pub theta_at_min_k: Option<Angle>,
    /// Smallest torque per newton over the grid, N mm / N.
    pub min_torque_per_newton_nmm: Option<f64>,
    /// Where it is.
    #[serde(rename = "theta_at_min_torque_deg", serialize_with = "ser_opt_deg")]
    pub theta_at_min_torque: Option<Angle>,
    /// Where Eqs 7-10 fail.
    pub violations: Vec<ViolationReport>,
}

impl CurveReport {
    /// The curve `c`.
    pub fn new(c: &Curve) -> Self {
        let mk = c.min_k();
        let mt = c.min_torque_per_newton_nmm();
        CurveReport {
            label: c.label.clone(),
            l1_mm: c.geometry.l1_mm,
            h_mm: c.geometry.h_mm,
            min_k: mk.map(|m| m.1),
            theta_at_min_k: mk.map(|m| m.0),
            min_torque_per_newton_nmm: mt.map(|m| m.1),
            theta_at_min_torque: mt.map(|m| m.0),
            violations: c.violations.iter().map(ViolationReport::new).collect(),
        }
    }
}

/// A flexion range over which a quantity moves one way with the parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpanReport {
    /// Which way (serialised as its id).
    #[serde(serialize_with = "ser_direction_id")]
    pub direction: Direction,
    /// Start of the range.
    #[serde(rename = "from_deg", serialize_with = "ser_deg")]
    pub from: Angle,
    /// End of the range.
    #[serde(rename = "to_deg", serialize_with = "ser_deg")]
    pub to: Angle,
}

fn spans(s: &[TrendSpan]) -> Vec<SpanReport> {
    s.iter()
        .map(|s| SpanReport {
            direction: s.direction,
            from: s.from,
            to: s.to,
        })
        .collect()
}

/// How k and the torque move as the swept parameter grows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrendReport {
    /// The spans of k.
    pub k: Vec<SpanReport>,
    /// The spans of the torque per newton.
    pub torque: Vec<SpanReport>,
}

impl TrendReport {
    /// The trend `t`.
    pub fn new(t: &Trend) -> Self {
        TrendReport {
            k: spans(&t.k),
            torque: spans(&t.torque),
        }
    }
}

/// The trend of one group of a cross sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupTrendReport {
    /// What is fixed, e.g. `h = 15/10/15/10 mm`.
    pub fixed: String,
    /// What varies (serialised as `l1` or `h`).
    #[serde(serialize_with = "ser_swept_id")]
    pub swept: Swept,
    /// The group's trend.
    #[serde(flatten)]
    pub trend: TrendReport,
}

/// A sweep: per curve its minima and where Eqs 7-10 fail, the trends, the
/// paper's claim.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepReport {
    /// The family's name.
    pub name: String,
    /// The figure's title.
    pub title: String,
    /// Start of the flexion range, deg, as given.
    pub theta_from_deg: f64,
    /// End of the flexion range, deg, as given.
    pub theta_to_deg: f64,
    /// Flexion step, deg, as given.
    pub theta_step_deg: f64,
    /// The curves, in the family's order.
    pub curves: Vec<CurveReport>,
    /// The trend over all curves, when they are ordered by one parameter.
    pub trend: Option<TrendReport>,
    /// With l1 x h sweeps: a trend per group of curves that differ in one
    /// parameter (left out when empty).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub trends_by_group: Vec<GroupTrendReport>,
    /// The paper's claim, for its figures.
    pub paper_claim: Option<&'static str>,
    /// The files written beside the document (left out when none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub files: Option<WrittenFiles>,
}

impl SweepReport {
    /// The sweep `curves` of `family` (its members in order) over the
    /// range `flexion`; no files.
    pub fn new(
        family: &Family,
        flexion: FlexionAsGiven,
        curves: &[Curve],
    ) -> Result<Self, DesignError> {
        let trend = if family.ordered && curves.len() > 1 {
            Some(TrendReport::new(&trend(curves)?))
        } else {
            None
        };
        // A sweep over l1 x h has no single swept parameter: one trend per
        // group of curves that differ in one parameter only.
        let trends_by_group = family
            .groups
            .iter()
            .zip(group_trends(curves, &family.groups)?)
            .map(|(g, t)| GroupTrendReport {
                fixed: g.fixed.clone(),
                swept: g.swept,
                trend: TrendReport::new(&t),
            })
            .collect();
        Ok(SweepReport {
            name: family.name.clone(),
            title: family.title.clone(),
            theta_from_deg: flexion.from_deg,
            theta_to_deg: flexion.to_deg,
            theta_step_deg: flexion.step_deg,
            curves: curves.iter().map(CurveReport::new).collect(),
            trend,
            trends_by_group,
            paper_claim: family.preset.map(|p| p.paper_claim().text),
            files: None,
        })
    }
}

/// One design of the front.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignReport {
    /// Its rank among those shown, from 1.
    pub rank: usize,
    /// l1, mm.
    pub l1_mm: f64,
    /// h1..h4, mm.
    pub h_mm: [f64; 4],
    /// Smallest k over the flexion grid.
    pub min_k: f64,
    /// Where it is.
    #[serde(rename = "theta_at_min_k_deg", serialize_with = "ser_deg")]
    pub theta_at_min_k: Angle,
    /// Smallest torque per newton, N mm / N.
    pub min_torque_per_newton_nmm: f64,
    /// Where it is.
    #[serde(rename = "theta_at_min_torque_deg", serialize_with = "ser_deg")]
    pub theta_at_min_torque: Angle,
    /// `2 l1 + h1 + h2 + h3 + h4`, mm.
    pub size_mm: f64,
    /// Link angle alpha at the start of the flexion range.
    #[serde(rename = "alpha_from_deg", serialize_with = "ser_deg")]
    pub alpha_from: Angle,
    /// Link angle alpha at the end of the flexion range.
    #[serde(rename = "alpha_to_deg", serialize_with = "ser_deg")]
    pub alpha_to: Angle,
}

impl DesignReport {
    /// The design `d`, ranked `rank`.
    pub fn new(rank: usize, d: &Design) -> Self {
        let o = &d.objectives;
        DesignReport {
            rank,
            l1_mm: d.geometry.l1_mm,
            h_mm: d.geometry.h_mm,
            min_k: o.min_k,
            theta_at_min_k: o.theta_at_min_k,
            min_torque_per_newton_nmm: o.min_torque_per_newton_nmm,
            theta_at_min_torque: o.theta_at_min_torque,
            size_mm: o.size_mm,
            alpha_from: d.alpha_from,
            alpha_to: d.alpha_to,
        }
    }
}

/// The range of one searched parameter, mm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RangeReport {
    /// Lower end, mm.
    pub lo_mm: f64,
    /// Upper end, mm.
    pub hi_mm: f64,
}

impl RangeReport {
    /// The range `r`.
    pub fn new(r: &ParamRange) -> Self {
        RangeReport {
            lo_mm: r.lo_mm,
            hi_mm: r.hi_mm,
        }
    }
}

/// A Pareto search: what was searched, the counts and the designs shown.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OptimizeReport {
    /// The refinement's seed.
    pub seed: u64,
    /// The range of l1.
    pub l1_mm: RangeReport,
    /// The ranges of h1..h4.
    pub h_mm: [RangeReport; 4],
    /// Start of the flexion range, deg, as given.
    pub theta_from_deg: f64,
    /// End of the flexion range, deg, as given.
    pub theta_to_deg: f64,
    /// Flexion step, deg, as given.
    pub theta_step_deg: f64,
    /// The safety margin, mm.
    pub margin_mm: f64,
    /// Candidates evaluated.
    pub evaluated: usize,
    /// Of which feasible.
    pub feasible: usize,
    /// Designs on the front.
    pub front_size: usize,
    /// The designs shown, by size.
    pub shown: Vec<DesignReport>,
    /// The files written beside the document (left out when none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub files: Option<WrittenFiles>,
}

impl OptimizeReport {
    /// The `front` of the search `spec` (flexion as given) from `seed`,
    /// showing the designs `shown` (indices into the front, see [`shown`]);
    /// no files.
    pub fn new(
        spec: &SearchSpec,
        flexion: FlexionAsGiven,
        seed: u64,
        front: &Front,
        shown: &[usize],
    ) -> Self {
        OptimizeReport {
            seed,
            l1_mm: RangeReport::new(&spec.l1_mm),
            h_mm: spec.h_mm.each_ref().map(RangeReport::new),
            theta_from_deg: flexion.from_deg,
            theta_to_deg: flexion.to_deg,
            theta_step_deg: flexion.step_deg,
            margin_mm: spec.margin_mm,
            evaluated: front.evaluated,
            feasible: front.feasible,
            front_size: front.designs.len(),
            shown: shown
                .iter()
                .enumerate()
                .map(|(i, &j)| DesignReport::new(i + 1, &front.designs[j]))
                .collect(),
            files: None,
        }
    }
}

/// Indices of `points` designs spread over the front (all for 0), by size.
pub fn shown(front: &Front, points: usize) -> Vec<usize> {
    let n = if points == 0 {
        front.designs.len()
    } else {
        points
    };
    let mut shown = optimize::spread(&front.designs, n);
    shown.sort_by(|&a, &b| {
        front.designs[a]
            .objectives
            .size_mm
            .total_cmp(&front.designs[b].objectives.size_mm)
    });
    shown
}
