//! The calibration methods, one file each; [`calibrate_joint`](crate::calibrate_joint)
//! picks one. What they share: the check of the number of postures and
//! [`finish`], which turns the chosen member of a family into the report.

mod ga;
mod map;
mod optimal;
mod two_posture;

pub(crate) use ga::ga;
pub(crate) use map::map;
pub(crate) use optimal::optimal;
pub(crate) use two_posture::two_posture;

use crate::error::CalibError;
use crate::family;
use crate::problem::{Objective, Prepared};
use crate::report::{Certificate, CertificateKind, GaStats, JointCalibration};
use exoglove_core::{Angle, Geometry, JointModel};

/// An error naming the joint unless it has at least `needed` postures.
pub(crate) fn need_postures(
    p: &Prepared,
    method: &'static str,
    needed: usize,
) -> Result<(), CalibError> {
    if p.t.len() < needed {
        return Err(CalibError::TooFewPostures {
            joint: p.name.clone(),
            field: "posture",
            method,
            needed,
            got: p.t.len(),
        });
    }
    Ok(())
}

/// Builds the report from the chosen member, computing the residuals of the
/// returned `h` with the core measurement model itself.
pub(crate) fn finish(
    p: &Prepared,
    method: &'static str,
    objective: Objective,
    c: family::Choice,
    certificate: Option<Certificate>,
    ga: Option<GaStats>,
) -> Result<JointCalibration, CalibError> {
    if let Some(v) = family::strict_violation(p, &c.h_mm) {
        return Err(CalibError::ResultViolates {
            joint: p.name.clone(),
            method,
            h_mm: c.h_mm,
            violated: v,
        });
    }
    let geometry = Geometry::new(p.l1_mm, c.h_mm);
    let model = JointModel::new(p.name.clone(), &geometry)?;
    let mut residuals = Vec::with_capacity(p.postures.len());
    for q in &p.postures {
        residuals.push(model.theta(q.alpha)? - q.theta);
    }
    let e_max = residuals.iter().fold(Angle::ZERO, |m, r| m.max(r.abs()));
    let e_rms = Angle::from_rad(
        (residuals.iter().map(|r| r.rad() * r.rad()).sum::<f64>() / residuals.len() as f64).sqrt(),
    );
    let certificate = certificate.map(|mut cert| {
        let value = match objective {
            Objective::Minimax => e_max,
            Objective::LeastSquares => e_rms,
        };
        if cert.kind == CertificateKind::LinearProgram {
            cert.gap = Angle::from_rad((value - cert.lower_bound).rad().max(0.0));
        }
        cert
    });
    Ok(JointCalibration {
        name: p.name.clone(),
        method,
        objective,
        geometry,
        identifiable: model.identifiable(),
        postures: p.postures.clone(),
        residuals,
        e_max,
        e_rms,
        h_range_mm: c.h_range_mm,
        constraints: geometry.constraints(),
        certificate,
        ga,
        two_posture: None,
    })
}
