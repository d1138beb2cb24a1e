//! Whether a calibration's fit is plausible for block postures.
//!
//! On the standard block a finger sits within about half a degree of the
//! block angle (the reference placement sd, 0.5 deg) and each posture's
//! alpha is the robust combination of many samples, so the postures of a
//! good wearing fit one linkage to well under a degree: the paper's
//! examples reach E_max 0.12-0.35 deg. An E_max of
//! [`IMPLAUSIBLE_E_MAX_DEG`] (3 deg, six placement sd, about ten times the
//! paper's) does not come from placement or sensor noise: a finger was off
//! its block or on the wrong one, or a sensor reads another joint. A
//! calibration above it is still returned (it is the best fit of the data),
//! with an [`Implausible`] report for the caller to print.

use crate::report::JointCalibration;
use exoglove_core::Angle;

/// E_max above which a block-posture calibration is reported as
/// implausible, degrees (see the module docs for why 3).
pub const IMPLAUSIBLE_E_MAX_DEG: f64 = 3.0;

/// An implausible fit: the joint, its E_max and the posture that fits worst.
#[derive(Debug, Clone, PartialEq)]
pub struct Implausible {
    /// Joint name.
    pub joint: String,
    /// The fit's E_max.
    pub e_max: Angle,
    /// The threshold it exceeds.
    pub threshold: Angle,
    /// The block angle of the worst posture.
    pub worst_theta: Angle,
    /// Its alpha.
    pub worst_alpha: Angle,
    /// Its residual.
    pub worst_residual: Angle,
}

impl Implausible {
    /// One line naming the joint, the numbers and the likely cause.
    pub fn message(&self) -> String {
        format!(
            "{}: E_max = {:.2} deg is above {:.0} deg, more than block placement and sensor noise explain; \
             worst posture: the {:.1} deg block (alpha {:.2} deg, residual {:+.2} deg). \
             Likely cause: a finger off its block or on the wrong block, or a sensor on another joint's channel; \
             repeat the postures before trusting this joint",
            self.joint,
            self.e_max.deg(),
            self.threshold.deg(),
            self.worst_theta.deg(),
            self.worst_alpha.deg(),
            self.worst_residual.deg()
        )
    }
}

/// `Some` when `c`'s E_max is above [`IMPLAUSIBLE_E_MAX_DEG`].
pub fn check(c: &JointCalibration) -> Option<Implausible> {
    let threshold = Angle::from_deg(IMPLAUSIBLE_E_MAX_DEG);
    // A NaN E_max is never returned by calibration; `!(<=)` flags it anyway.
    if c.e_max.rad().abs() <= threshold.rad() {
        return None;
    }
    let (k, worst) = c
        .residuals
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.rad().abs().total_cmp(&b.1.rad().abs()))?;
    let posture = c.postures.get(k)?;
    Some(Implausible {
        joint: c.name.clone(),
        e_max: c.e_max,
        threshold,
        worst_theta: posture.theta,
        worst_alpha: posture.alpha,
        worst_residual: *worst,
    })
}
