//! Sweeps: k(theta) and torque per unit force (theta) for a family of
//! geometries, with the flexion ranges where Eqs 7-10 fail.

use crate::checks::{self, ThetaMargins, Violation};
use crate::error::DesignError;
use crate::grid::ThetaGrid;
use crate::linkage::Linkage;
use exoglove_core::{Angle, ConstraintReport, Geometry, JointModel};

/// k and torque at one flexion angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepPoint {
    /// Flexion angle.
    pub theta: Angle,
    /// Link angle alpha, where the model reaches theta.
    pub alpha: Option<Angle>,
    /// Sensitivity `k = |d alpha / d theta|` (Eq 6), where defined.
    pub k: Option<f64>,
    /// Joint torque per newton of muscle force (Eq 5), N mm / N, where defined.
    pub torque_per_newton_nmm: Option<f64>,
    /// The along-theta margins of Eqs 7-9.
    pub margins: ThetaMargins,
    /// Whether Eqs 7-10 hold here: both along-theta margins positive and Eq 10.
    pub ok: bool,
}

/// One geometry swept over a theta grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// Legend label, e.g. `l1 = 25 mm`.
    pub label: String,
    /// The geometry.
    pub geometry: Geometry,
    /// One point per grid angle.
    pub points: Vec<SweepPoint>,
    /// Eqs 7-10, printed and along-theta forms, where they fail.
    pub violations: Vec<Violation>,
    /// The printed forms' margins.
    pub constraints: ConstraintReport,
}

impl Curve {
    /// Whether no check fails anywhere on the grid.
    pub fn all_ok(&self) -> bool {
        self.violations.is_empty()
    }

    /// The smallest k over the grid points where it is defined, with its theta.
    pub fn min_k(&self) -> Option<(Angle, f64)> {
        min_of(self.points.iter().filter_map(|p| p.k.map(|k| (p.theta, k))))
    }

    /// The smallest torque per newton over the grid points where it is defined.
    pub fn min_torque_per_newton_nmm(&self) -> Option<(Angle, f64)> {
        min_of(
            self.points
                .iter()
                .filter_map(|p| p.torque_per_newton_nmm.map(|t| (p.theta, t))),
        )
    }
}

fn min_of(it: impl Iterator<Item = (Angle, f64)>) -> Option<(Angle, f64)> {
    it.fold(None, |acc: Option<(Angle, f64)>, (t, v)| match acc {
        Some((_, best)) if best <= v => acc,
        _ => Some((t, v)),
    })
}

/// Sweeps one geometry over `grid`, with the measurement model of the core.
///
/// Errors when the geometry is invalid or cannot be assembled at any angle.
/// Angles the linkage cannot reach, or where k is singular, have `None` in
/// `alpha`, `k`, `torque_per_newton_nmm` and show up in `violations`.
pub fn sweep(
    label: impl Into<String>,
    geometry: &Geometry,
    grid: &ThetaGrid,
) -> Result<Curve, DesignError> {
    let label = label.into();
    let model = JointModel::new(label.clone(), geometry)?;
    let linkage = Linkage::new(geometry);
    let report = ConstraintReport::of(geometry);
    let eq10 = report.holds(exoglove_core::Constraint::Eq10);
    let points = grid
        .points()
        .into_iter()
        .map(|theta| {
            let margins = ThetaMargins::at(&linkage, theta);
            let alpha = model.alpha(theta).ok();
            let k = model.sensitivity_k(theta).ok();
            let torque = alpha.and_then(|a| model.moment_arm_mm(a).ok());
            SweepPoint {
                theta,
                alpha,
                k,
                torque_per_newton_nmm: torque,
                margins,
                ok: eq10 && margins.hold(),
            }
        })
        .collect();
    Ok(Curve {
        violations: checks::violations(geometry, grid),
        label,
        geometry: *geometry,
        points,
        constraints: report,
    })
}

/// Sweeps every `(label, geometry)` over the same grid.
pub fn sweep_all(
    members: &[(String, Geometry)],
    grid: &ThetaGrid,
) -> Result<Vec<Curve>, DesignError> {
    if members.is_empty() {
        return Err(DesignError::EmptySweep);
    }
    members
        .iter()
        .map(|(label, g)| sweep(label.clone(), g, grid))
        .collect()
}
