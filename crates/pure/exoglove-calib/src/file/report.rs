//! The report of a calibrated file ([`FileReport`]): the document of
//! `exoglove calibrate FILE --json`, which the Python package's
//! `calibrate_toml` returns too. Radians inside; degrees only here, in the
//! `_deg` fields.
//!
//! The field order is the document's: serde writes the fields in the order
//! they are declared, and the CLI's golden outputs pin it byte for byte.

use crate::finger::Phalanges;
use crate::problem::{JointProblem, MapOptions};
use crate::report::JointCalibration;
use exoglove_core::Finger;
use serde::Serialize;
use std::collections::BTreeMap;

/// Every joint of a calibration file calibrated, and the phalanx lengths of
/// its complete fingers ([`calibrate_file`](super::calibrate_file)).
///
/// `X` is what a caller adds to each joint as `expected_error` (the CLI's
/// Monte Carlo estimate of the full-range error, computed by a crate above
/// this one); [`calibrate_file`](super::calibrate_file) leaves it `None`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FileReport<X = ()> {
    /// `optimal`, `ga`, `two-posture` or `map` ([`Method::name`](crate::Method::name)).
    pub method: &'static str,
    /// The objective's name; `lsq + ruler prior` with `map`, which minimises
    /// the posterior: squared theta errors and squared ruler deviations,
    /// each over its variance.
    pub objective: &'static str,
    /// With `map`: the noise model the prior weighs with.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prior: Option<PriorReport>,
    /// The seed of the run, as stated ([`FileRun::seed`](super::FileRun::seed)).
    pub seed: u64,
    /// The joints, in file order.
    pub joints: Vec<JointReport<X>>,
    /// The fingers whose joints are all in the file, in the order the file
    /// first names each.
    pub fingers: Vec<FingerReport>,
    /// Joints whose E_max is implausible for block postures (absent when
    /// none is, so the reports of good data are unchanged).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<WarningReport>,
}

/// One joint of a [`FileReport`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointReport<X = ()> {
    /// Joint name.
    pub name: String,
    /// The method that calibrated it.
    pub method: &'static str,
    /// The objective it minimised.
    pub objective: &'static str,
    /// l1, mm.
    pub l1_mm: f64,
    /// The `h` returned, mm.
    pub h_mm: [f64; 4],
    /// What the postures determine: r1, mm.
    pub r1_mm: f64,
    /// r2, mm.
    pub r2_mm: f64,
    /// phi, deg.
    pub phi_deg: f64,
    /// The largest |theta error| at the postures, deg.
    pub e_max_deg: f64,
    /// The RMS theta error at the postures, deg.
    pub e_rms_deg: f64,
    /// Computed minus block theta per posture, deg.
    pub residuals_deg: Vec<f64>,
    /// The range of each `h` over the equally good members, mm.
    pub h_range_mm: [[f64; 2]; 4],
    /// Whether Eqs 7-10 hold.
    pub constraints_satisfied: bool,
    /// The margins of Eqs 7-10.
    pub constraint_margins_mm: MarginsReport,
    /// The postures as combined from their samples.
    pub postures: Vec<PostureReport>,
    /// With `optimal`: the certificate.
    pub certificate: Option<CertificateReport>,
    /// With `ga`: its run.
    pub ga: Option<GaReport>,
    /// The joint's phalanx length, when its finger is complete in the file, mm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub phalanx_mm: Option<f64>,
    /// Its range over the equally good `h`, mm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub phalanx_range_mm: Option<[f64; 2]>,
    /// What the caller adds (the CLI's `--expected-error`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub expected_error: Option<X>,
    /// The time the solve took, us, as the caller's
    /// [`Stopwatch`](super::Stopwatch) measured it (absent without one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub solve_time_us: Option<u64>,
    /// The problem as solved (chained bounds applied); not in the document.
    #[serde(skip)]
    pub problem: JointProblem,
    /// The calibration the fields above report; not in the document.
    #[serde(skip)]
    pub calibration: JointCalibration,
}

/// A posture of a [`JointReport`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PostureReport {
    /// Block angle, deg.
    pub theta_deg: f64,
    /// Combined alpha, deg.
    pub alpha_deg: f64,
    /// Samples combined.
    pub samples_used: usize,
    /// Samples rejected as outliers.
    pub samples_rejected: usize,
    /// Spread of the samples used, deg.
    pub spread_deg: f64,
}

/// The certificate of an `optimal` result.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CertificateReport {
    /// `lp` or `branch-and-bound`.
    pub kind: &'static str,
    /// No feasible `h` fits better than this, deg.
    pub lower_bound_deg: f64,
    /// How far the result may be above the bound, deg.
    pub certified_gap_deg: f64,
    /// Whether the gap is within tolerance (not a budget exhausted).
    pub closed: bool,
    /// Boxes the branch and bound examined.
    pub boxes: usize,
}

/// The GA's run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct GaReport {
    /// Its seed.
    pub seed: u64,
    /// Generations run.
    pub generations: usize,
    /// Objective evaluations.
    pub evaluations: usize,
}

/// The margins of Eqs 7-10, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MarginsReport {
    /// Eq 7.
    pub eq7_mm: f64,
    /// Eq 8.
    pub eq8_mm: f64,
    /// Eq 9.
    pub eq9_mm: f64,
    /// Eq 10.
    pub eq10_mm: f64,
}

/// The phalanx lengths of a complete finger.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FingerReport {
    /// `thumb`, `index`, ...
    pub finger: String,
    /// By joint (`mp`, `pip`, `dip`), mm.
    pub phalanx_mm: BTreeMap<&'static str, f64>,
    /// Their ranges over the equally good `h`, mm.
    pub phalanx_range_mm: BTreeMap<&'static str, [f64; 2]>,
}

/// An implausible joint ([`crate::plausibility`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WarningReport {
    /// Joint name.
    pub joint: String,
    /// Its E_max, deg.
    pub e_max_deg: f64,
    /// The threshold it exceeds, deg.
    pub threshold_deg: f64,
    /// The line naming the joint, the numbers and the likely cause.
    pub message: String,
}

/// The noise model of `map` as the caller stated it: degrees as given, not
/// converted back from radians.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PriorReport {
    /// How far the finger sits off a block, one sd, deg.
    pub placement_sd_deg: f64,
    /// Sensor noise of one alpha sample, one sd, deg.
    pub sensor_sd_deg: f64,
    /// Error of each ruler value, one sd, mm.
    pub ruler_sd_mm: f64,
}

impl From<&MapOptions> for PriorReport {
    /// The noise model in degrees converted from its radians (which need not
    /// give back the digits a user typed: state those where there are any).
    fn from(m: &MapOptions) -> PriorReport {
        PriorReport {
            placement_sd_deg: m.placement_sd.deg(),
            sensor_sd_deg: m.sensor_sd.deg(),
            ruler_sd_mm: m.ruler_sd_mm,
        }
    }
}

impl<X> JointReport<X> {
    /// The report of `calibration`, the solve of `problem` that took
    /// `solve_time_us` (phalanx and expected error not filled in).
    pub fn new(
        problem: JointProblem,
        calibration: JointCalibration,
        solve_time_us: Option<u64>,
    ) -> JointReport<X> {
        let c = &calibration;
        let id = c.identifiable;
        let m = c.constraints;
        JointReport {
            name: c.name.clone(),
            method: c.method,
            objective: c.objective.name(),
            l1_mm: c.geometry.l1_mm,
            h_mm: c.geometry.h_mm,
            r1_mm: id.r1_mm,
            r2_mm: id.r2_mm,
            phi_deg: id.phi.deg(),
            e_max_deg: c.e_max.deg(),
            e_rms_deg: c.e_rms.deg(),
            residuals_deg: c.residuals.iter().map(|r| r.deg()).collect(),
            h_range_mm: c.h_range_mm.map(|(a, b)| [a, b]),
            constraints_satisfied: m.all_hold(),
            constraint_margins_mm: MarginsReport {
                eq7_mm: m.eq7_margin_mm,
                eq8_mm: m.eq8_margin_mm,
                eq9_mm: m.eq9_margin_mm,
                eq10_mm: m.eq10_margin_mm,
            },
            postures: c
                .postures
                .iter()
                .map(|p| PostureReport {
                    theta_deg: p.theta.deg(),
                    alpha_deg: p.alpha.deg(),
                    samples_used: p.samples_used,
                    samples_rejected: p.samples_rejected,
                    spread_deg: p.spread.deg(),
                })
                .collect(),
            certificate: c.certificate.map(|k| CertificateReport {
                kind: k.kind.name(),
                lower_bound_deg: k.lower_bound.deg(),
                certified_gap_deg: k.gap.deg(),
                closed: k.closed,
                boxes: k.boxes,
            }),
            ga: c.ga.map(|g| GaReport {
                seed: g.seed,
                generations: g.generations,
                evaluations: g.evaluations,
            }),
            phalanx_mm: None,
            phalanx_range_mm: None,
            expected_error: None,
            solve_time_us,
            problem,
            calibration,
        }
    }
}

impl FingerReport {
    /// The report of finger `f`'s phalanges.
    pub fn new(f: Finger, ph: &Phalanges) -> FingerReport {
        let mut v = BTreeMap::new();
        let mut r = BTreeMap::new();
        for (kind, l) in ph.by_kind() {
            v.insert(kind.as_str(), l.value_mm);
            r.insert(kind.as_str(), [l.range_mm.0, l.range_mm.1]);
        }
        FingerReport {
            finger: f.as_str().to_owned(),
            phalanx_mm: v,
            phalanx_range_mm: r,
        }
    }
}

/// The joints whose E_max is implausible for block postures, with the
/// likely cause.
pub(super) fn implausible(calibrated: &[JointCalibration]) -> Vec<WarningReport> {
    calibrated
        .iter()
        .filter_map(crate::plausibility::check)
        .map(|w| WarningReport {
            joint: w.joint.clone(),
            e_max_deg: w.e_max.deg(),
            threshold_deg: crate::plausibility::IMPLAUSIBLE_E_MAX_DEG,
            message: w.message(),
        })
        .collect()
}
