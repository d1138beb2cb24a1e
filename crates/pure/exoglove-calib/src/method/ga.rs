//! [`Method::Ga`](crate::Method::Ga): the paper's real-coded genetic
//! algorithm (the search itself is `crate::ga`), its point moved to the
//! member of its family the other methods would return.

use super::{finish, need_postures};
use crate::error::CalibError;
use crate::family;
use crate::ga;
use crate::problem::{GaOptions, Options, Prepared};
use crate::report::{GaStats, JointCalibration};

/// The GA's result, reproducible from its seed.
pub(crate) fn ga(
    p: &Prepared,
    options: &Options,
    o: &GaOptions,
) -> Result<JointCalibration, CalibError> {
    need_postures(p, "ga", 3)?;
    let r = ga::run(p, options.objective, o);
    if !r.value.is_finite() {
        return Err(CalibError::Infeasible {
            joint: p.name.clone(),
            field: "bounds_mm",
            detail: format!(
                "the GA found no feasible h in {} evaluations (seed {})",
                r.evaluations, o.seed
            ),
        });
    }
    let h = r.h_mm;
    let r1 = h[0].hypot(h[1]);
    let r2 = h[2].hypot(h[3]);
    let phi = h[0].atan2(h[1]) + h[2].atan2(h[3]);
    let stats = GaStats {
        seed: o.seed,
        generations: r.generations,
        evaluations: r.evaluations,
    };
    match family::choose(p, r1, r2, phi) {
        Some(c) => finish(p, "ga", options.objective, c, None, Some(stats)),
        None => {
            // The GA's own point sits within rounding of a boundary:
            // return it only if it passes the strict check itself.
            if let Some(v) = family::strict_violation(p, &h) {
                return Err(CalibError::ResultViolates {
                    joint: p.name.clone(),
                    method: "ga",
                    h_mm: h,
                    violated: v,
                });
            }
            let c = family::Choice {
                h_mm: h,
                r1,
                r2,
                phi,
                h_range_mm: h.map(|x| (x, x)),
            };
            finish(p, "ga", options.objective, c, None, Some(stats))
        }
    }
}
