//! [`Method::TwoPosture`](crate::Method::TwoPosture): the earlier baseline,
//! with its least-squares fallback where Eq 11 has no usable root.

use super::finish;
use crate::error::CalibError;
use crate::family;
use crate::problem::{Options, Prepared};
use crate::report::{JointCalibration, TwoPostureSolution};

/// The earlier two-posture method: `h1, h3` given (ruler), `h2, h4` from the
/// postures at 0 and 90 deg. At 0 deg Eq 11 reads `(h1 - h3)^2 + (h2 + h4)^2 = AC_0^2`,
/// at 90 deg `(h1 + h4)^2 + (h2 + h3)^2 = AC_90^2`: a quadratic in `h4`.
pub(crate) fn two_posture(p: &Prepared, o: &Options) -> Result<JointCalibration, CalibError> {
    let Some(n) = p.nominal_mm else {
        return Err(CalibError::MissingInput {
            joint: p.name.clone(),
            field: "nominal_mm",
            method: "two-posture",
            reason: "h1 and h3 are taken from the ruler values",
        });
    };
    let find = |deg: f64| {
        p.t.iter()
            .position(|t| (t - deg.to_radians()).abs() < 1e-9)
            .ok_or(CalibError::MissingInput {
                joint: p.name.clone(),
                field: "posture",
                method: "two-posture",
                reason: "needs postures at theta_deg = 0 and 90",
            })
    };
    let (i0, i90) = (find(0.0)?, find(90.0)?);
    let (h1, h3) = (n[0], n[2]);
    let s2 = p.d[i0] - (h1 - h3) * (h1 - h3);
    if s2 <= 0.0 {
        return two_posture_lsq(p, o, "Eq 11 at 0 deg (|h1 - h3| exceeds |AC|)");
    }
    let s = s2.sqrt();
    // 2 h4^2 + 2 (h1 - s - h3) h4 + h1^2 + (s + h3)^2 - AC_90^2 = 0
    let (qa, qb, qc) = (
        2.0,
        2.0 * (h1 - s - h3),
        h1 * h1 + (s + h3) * (s + h3) - p.d[i90],
    );
    let disc = qb * qb - 4.0 * qa * qc;
    if disc < 0.0 {
        return two_posture_lsq(p, o, "Eq 11 at 90 deg (no real h4)");
    }
    let roots = [
        (-qb + disc.sqrt()) / (2.0 * qa),
        (-qb - disc.sqrt()) / (2.0 * qa),
    ];
    let mut cands: Vec<[f64; 4]> = roots
        .iter()
        .map(|&h4| [h1, s - h4, h3, h4])
        .filter(|h| h[1] >= 0.0 && h[3] >= 0.0)
        .collect();
    cands.sort_by(|a, b| {
        let da = (a[1] - n[1]).hypot(a[3] - n[3]);
        let db = (b[1] - n[1]).hypot(b[3] - n[3]);
        da.total_cmp(&db)
    });
    let mut why = String::from("h2, h4 >= 0");
    let mut last = [h1, f64::NAN, h3, f64::NAN];
    for h in cands {
        last = h;
        match family::strict_violation(p, &h) {
            None => {
                let r1 = h[0].hypot(h[1]);
                let r2 = h[2].hypot(h[3]);
                let phi = h[0].atan2(h[1]) + h[2].atan2(h[3]);
                let range =
                    family::choose(p, r1, r2, phi).map_or(h.map(|x| (x, x)), |c| c.h_range_mm);
                let c = family::Choice {
                    h_mm: h,
                    r1,
                    r2,
                    phi,
                    h_range_mm: range,
                };
                let mut cal = finish(p, "two-posture", o.objective, c, None, None)?;
                cal.two_posture = Some(TwoPostureSolution::Root);
                return Ok(cal);
            }
            Some(v) => why = v,
        }
    }
    if why == "h2, h4 >= 0" {
        return two_posture_lsq(p, o, "Eq 11 at 90 deg (no root with h2, h4 >= 0)");
    }
    Err(CalibError::ResultViolates {
        joint: p.name.clone(),
        method: "two-posture",
        h_mm: last,
        violated: why,
    })
}

/// The two-posture method where Eq 11 at 90 deg has no usable root
/// ([`TwoPostureSolution::LeastSquares`]): `h1, h3` at the ruler values,
/// `(h2, h4) >= 0` minimising the squared theta errors at the postures.
fn two_posture_lsq(
    p: &Prepared,
    o: &Options,
    reason: &str,
) -> Result<JointCalibration, CalibError> {
    let n = p.nominal_mm.unwrap_or([f64::NAN; 4]);
    let (h1, h3) = (n[0], n[2]);
    let x = crate::fit::levenberg_marquardt(
        [n[1], n[3]],
        |x, r, jac| {
            r.clear();
            jac.clear();
            let (h2, h4) = (x[0], x[1]);
            let (r1, r2) = (h1.hypot(h2), h3.hypot(h4));
            if !(r1 > 0.0 && r2 > 0.0) {
                return false;
            }
            let phi = h1.atan2(h2) + h3.atan2(h4);
            for (ti, di) in p.t.iter().zip(&p.d) {
                let Some((th, g)) = crate::fit::theta_and_grad(r1, r2, phi, *di) else {
                    return false;
                };
                r.push(th - ti);
                // d/dh2 through r1 (h2 / r1) and phi (-h1 / r1^2); d/dh4 likewise.
                jac.push([
                    g[0] * h2 / r1 - h1 / (r1 * r1),
                    g[1] * h4 / r2 - h3 / (r2 * r2),
                ]);
            }
            true
        },
        |x| {
            x[0] = x[0].max(0.0);
            x[1] = x[1].max(0.0);
        },
        200,
    );
    let Some([h2, h4]) = x else {
        return Err(CalibError::ResultViolates {
            joint: p.name.clone(),
            method: "two-posture",
            h_mm: [h1, f64::NAN, h3, f64::NAN],
            violated: format!("{reason}, and the ruler values are out of the linkage's reach"),
        });
    };
    let h = [h1, h2, h3, h4];
    let (r1, r2) = (h1.hypot(h2), h3.hypot(h4));
    let phi = h1.atan2(h2) + h3.atan2(h4);
    let range = family::choose(p, r1, r2, phi).map_or(h.map(|x| (x, x)), |c| c.h_range_mm);
    let c = family::Choice {
        h_mm: h,
        r1,
        r2,
        phi,
        h_range_mm: range,
    };
    let mut cal = finish(p, "two-posture", o.objective, c, None, None)?;
    cal.two_posture = Some(TwoPostureSolution::LeastSquares {
        reason: reason.to_owned(),
    });
    Ok(cal)
}
