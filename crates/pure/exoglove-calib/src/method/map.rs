//! [`Method::Map`](crate::Method::Map): least squares with the ruler values
//! as a Gaussian prior (the fit itself is [`crate::map`]), started from the
//! certified least-squares optimum.

use super::finish;
use super::need_postures;
use super::optimal::optimal;
use crate::error::CalibError;
use crate::family;
use crate::problem::{MapOptions, Objective, Options, Prepared};
use crate::report::JointCalibration;
use exoglove_core::Angle;

/// [`Method::Map`]: the MAP `h` if it satisfies bounds, relations and
/// Eqs 7-10, else the member of its family nearest the ruler values that
/// does.
pub(crate) fn map(
    p: &Prepared,
    m: &MapOptions,
    options: &Options,
) -> Result<JointCalibration, CalibError> {
    let Some(n) = p.nominal_mm else {
        return Err(CalibError::MissingInput {
            joint: p.name.clone(),
            field: "nominal_mm",
            method: "map",
            reason: "the ruler values are the prior",
        });
    };
    need_postures(p, "map", 3)?;
    let sd_deg = |field: &str, a: Angle| {
        if a.is_finite() && a.rad() >= 0.0 {
            Ok(a.rad())
        } else {
            Err(CalibError::InvalidValue {
                joint: p.name.clone(),
                field: field.into(),
                value: a.deg(),
                requirement: "must be finite and >= 0 deg".into(),
            })
        }
    };
    let placement_rad = sd_deg("placement_sd_deg", m.placement_sd)?;
    let sensor_rad = sd_deg("sensor_sd_deg", m.sensor_sd)?;
    if !(m.ruler_sd_mm.is_finite() && m.ruler_sd_mm >= 0.0) {
        return Err(CalibError::InvalidValue {
            joint: p.name.clone(),
            field: "ruler_sd_mm".into(),
            value: m.ruler_sd_mm,
            requirement: "must be finite and >= 0 mm".into(),
        });
    }
    // The posture with the fewest samples kept sets the alpha weight (one
    // weight for all: conservative where others kept more).
    let fewest = p.postures.iter().map(|q| q.samples_used).min().unwrap_or(1);
    let w = crate::map::MapWeights {
        placement_rad,
        alpha_rad: sensor_rad / (fewest.max(1) as f64).sqrt(),
        ruler_mm: m.ruler_sd_mm,
    };
    let alpha: Vec<f64> = p.postures.iter().map(|q| q.alpha.rad()).collect();
    // Start from the certified least-squares optimum (the member nearest the
    // ruler values): it satisfies bounds, relations and Eqs 7-10, and the
    // descent from it can only lower the posterior.
    let lsq = optimal(
        p,
        &Options {
            objective: Objective::LeastSquares,
            ..*options
        },
    )
    .ok()
    .map(|c| c.geometry.h_mm);
    let Some((h, id)) = crate::map::fit_from(p.l1_mm, &p.t, &alpha, &n, &p.bounds, &w, lsq) else {
        return Err(CalibError::Infeasible {
            joint: p.name.clone(),
            field: "nominal_mm",
            detail: "map: no start point within the linkage's reach".into(),
        });
    };
    let (r1, r2, phi) = (id.r1_mm, id.r2_mm, id.phi.rad());
    let choice = match family::strict_violation(p, &h) {
        // The range is over the family's feasible members; the MAP h itself
        // need not be the member nearest the ruler, but it is one of them.
        None => {
            let range = family::choose(p, r1, r2, phi).map_or(h.map(|x| (x, x)), |c| c.h_range_mm);
            family::Choice {
                h_mm: h,
                r1,
                r2,
                phi,
                h_range_mm: range,
            }
        }
        Some(why) => family::choose(p, r1, r2, phi).ok_or(CalibError::ResultViolates {
            joint: p.name.clone(),
            method: "map",
            h_mm: h,
            violated: why,
        })?,
    };
    finish(p, "map", Objective::LeastSquares, choice, None, None)
}
