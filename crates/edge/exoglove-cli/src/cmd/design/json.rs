//! The typed results of `exoglove design` as they are printed: degrees,
//! mm, unit-suffixed keys. The same structs feed the JSON (`--json`) and
//! the text.

use exoglove_design::trend::{Trend, TrendSpan};
use exoglove_design::{Curve, Design, ParamRange, Violation};
use serde::Serialize;

#[derive(Serialize)]
pub struct ViolationOut {
    pub check: &'static str,
    pub meaning: &'static str,
    pub from_deg: f64,
    pub to_deg: f64,
    pub worst_margin_mm: f64,
}

#[derive(Serialize)]
pub struct CurveOut {
    pub label: String,
    pub l1_mm: f64,
    pub h_mm: [f64; 4],
    pub min_k: Option<f64>,
    pub theta_at_min_k_deg: Option<f64>,
    pub min_torque_per_newton_nmm: Option<f64>,
    pub theta_at_min_torque_deg: Option<f64>,
    pub violations: Vec<ViolationOut>,
}

#[derive(Serialize)]
pub struct SpanOut {
    pub direction: &'static str,
    pub from_deg: f64,
    pub to_deg: f64,
}

#[derive(Serialize)]
pub struct TrendOut {
    pub k: Vec<SpanOut>,
    pub torque: Vec<SpanOut>,
    /// The spans of k and of the torque, as text.
    #[serde(skip)]
    pub text: (String, String),
}

#[derive(Serialize)]
pub struct GroupTrendOut {
    pub fixed: String,
    pub swept: &'static str,
    #[serde(flatten)]
    pub trend: TrendOut,
}

/// The files written.
#[derive(Serialize)]
pub struct FilesOut {
    pub csv: String,
    pub svg: String,
    pub png: String,
}

#[derive(Serialize)]
pub struct SweepOut {
    pub name: String,
    pub title: String,
    pub theta_from_deg: f64,
    pub theta_to_deg: f64,
    pub theta_step_deg: f64,
    pub curves: Vec<CurveOut>,
    pub trend: Option<TrendOut>,
    /// With l1 x h sweeps: a trend per group of curves that differ in one
    /// parameter.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub trends_by_group: Vec<GroupTrendOut>,
    pub paper_claim: Option<&'static str>,
    pub files: FilesOut,
}

fn spans_out(s: &[TrendSpan]) -> Vec<SpanOut> {
    s.iter()
        .map(|s| SpanOut {
            direction: s.direction.id(),
            from_deg: s.from.deg(),
            to_deg: s.to.deg(),
        })
        .collect()
}

/// `decreasing on 0.00..90.00 deg, increasing at 45.0 deg`.
fn describe_spans(s: &[TrendSpan]) -> String {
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

impl TrendOut {
    pub fn new(t: &Trend) -> Self {
        TrendOut {
            k: spans_out(&t.k),
            torque: spans_out(&t.torque),
            text: (describe_spans(&t.k), describe_spans(&t.torque)),
        }
    }
}

fn violation_out(v: &Violation) -> ViolationOut {
    ViolationOut {
        check: v.check.id(),
        meaning: v.check.formula(),
        from_deg: v.from.deg(),
        to_deg: v.to.deg(),
        worst_margin_mm: v.worst_margin_mm,
    }
}

impl CurveOut {
    pub fn new(c: &Curve) -> Self {
        let mk = c.min_k();
        let mt = c.min_torque_per_newton_nmm();
        CurveOut {
            label: c.label.clone(),
            l1_mm: c.geometry.l1_mm,
            h_mm: c.geometry.h_mm,
            min_k: mk.map(|m| m.1),
            theta_at_min_k_deg: mk.map(|m| m.0.deg()),
            min_torque_per_newton_nmm: mt.map(|m| m.1),
            theta_at_min_torque_deg: mt.map(|m| m.0.deg()),
            violations: c.violations.iter().map(violation_out).collect(),
        }
    }
}

// ------------------------------------------------------------- optimize ---

#[derive(Serialize)]
pub struct DesignOut {
    pub rank: usize,
    pub l1_mm: f64,
    pub h_mm: [f64; 4],
    pub min_k: f64,
    pub theta_at_min_k_deg: f64,
    pub min_torque_per_newton_nmm: f64,
    pub theta_at_min_torque_deg: f64,
    pub size_mm: f64,
    pub alpha_from_deg: f64,
    pub alpha_to_deg: f64,
}

#[derive(Serialize)]
pub struct RangeOut {
    pub lo_mm: f64,
    pub hi_mm: f64,
}

impl RangeOut {
    pub fn new(r: &ParamRange) -> Self {
        RangeOut {
            lo_mm: r.lo_mm,
            hi_mm: r.hi_mm,
        }
    }
}

#[derive(Serialize)]
pub struct OptimizeOut {
    pub seed: u64,
    pub l1_mm: RangeOut,
    pub h_mm: [RangeOut; 4],
    pub theta_from_deg: f64,
    pub theta_to_deg: f64,
    pub theta_step_deg: f64,
    pub margin_mm: f64,
    pub evaluated: usize,
    pub feasible: usize,
    pub front_size: usize,
    pub shown: Vec<DesignOut>,
    pub files: FilesOut,
}

impl DesignOut {
    pub fn new(rank: usize, d: &Design) -> Self {
        let o = &d.objectives;
        DesignOut {
            rank,
            l1_mm: d.geometry.l1_mm,
            h_mm: d.geometry.h_mm,
            min_k: o.min_k,
            theta_at_min_k_deg: o.theta_at_min_k.deg(),
            min_torque_per_newton_nmm: o.min_torque_per_newton_nmm,
            theta_at_min_torque_deg: o.theta_at_min_torque.deg(),
            size_mm: o.size_mm,
            alpha_from_deg: d.alpha_from.deg(),
            alpha_to_deg: d.alpha_to.deg(),
        }
    }
}
