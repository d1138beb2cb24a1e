//! [`calibrate_joint`]: the entry point that ties the methods together.

use crate::bnb::{self, BnbOutcome};
use crate::error::CalibError;
use crate::family;
use crate::ga;
use crate::lp;
use crate::problem::{JointProblem, MapOptions, Method, Objective, Options, Prepared};
use crate::report::{Certificate, CertificateKind, GaStats, JointCalibration, TwoPostureSolution};
use exoglove_core::{Angle, Geometry, JointModel};

/// Calibrates one joint.
///
/// * [`Method::Optimal`]: the global optimum of the objective inside bounds,
///   relations and Eqs 7-10, with a [`Certificate`].
/// * [`Method::Ga`]: the paper's genetic algorithm (reproducible from its seed).
/// * [`Method::TwoPosture`]: the earlier baseline.
/// * [`Method::Map`]: least squares with the ruler values as a prior.
///
/// Errors name the joint and the field at fault. A result that breaks a
/// bound, relation or Eq 7-10 is never returned.
pub fn calibrate_joint(
    problem: &JointProblem,
    method: &Method,
    options: &Options,
) -> Result<JointCalibration, CalibError> {
    let p = problem.prepare(options)?;
    match method {
        Method::Optimal => optimal(&p, options),
        Method::Ga(o) => {
            need_postures(&p, "ga", 3)?;
            let r = ga::run(&p, options.objective, o);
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
            match family::choose(&p, r1, r2, phi) {
                Some(c) => finish(&p, "ga", options.objective, c, None, Some(stats)),
                None => {
                    // The GA's own point sits within rounding of a boundary:
                    // return it only if it passes the strict check itself.
                    if let Some(v) = family::strict_violation(&p, &h) {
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
                    finish(&p, "ga", options.objective, c, None, Some(stats))
                }
            }
        }
        Method::TwoPosture => two_posture(&p, options),
        Method::Map(m) => map(&p, m, options),
    }
}

/// [`Method::Map`]: the MAP `h` if it satisfies bounds, relations and
/// Eqs 7-10, else the member of its family nearest the ruler values that
/// does.
fn map(p: &Prepared, m: &MapOptions, options: &Options) -> Result<JointCalibration, CalibError> {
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

fn need_postures(p: &Prepared, method: &'static str, needed: usize) -> Result<(), CalibError> {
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

/// Linear least squares of Eq 11 in `(A, B, C)` (normal equations, 3x3).
fn linear_fit(p: &Prepared) -> Option<(f64, f64)> {
    let mut m = [[0.0f64; 4]; 3];
    for (t, d) in p.t.iter().zip(&p.d) {
        let row = [1.0, t.cos(), t.sin()];
        for i in 0..3 {
            for k in 0..3 {
                m[i][k] += row[i] * row[k];
            }
            m[i][3] += row[i] * d;
        }
    }
    // Gaussian elimination with partial pivoting.
    for c in 0..3 {
        let piv = (c..3).max_by(|&a, &b| m[a][c].abs().total_cmp(&m[b][c].abs()))?;
        m.swap(c, piv);
        if m[c][c].abs() < 1e-12 {
            return None;
        }
        for r in 0..3 {
            if r != c {
                let f = m[r][c] / m[c][c];
                let pivot = m[c];
                for (x, y) in m[r].iter_mut().zip(pivot).skip(c) {
                    *x -= f * y;
                }
            }
        }
    }
    let lf = exoglove_core::LinearForm {
        a_mm2: m[0][3] / m[0][0],
        b_mm2: m[1][3] / m[1][1],
        c_mm2: m[2][3] / m[2][2],
    };
    let id = lf.identifiable(&p.name, p.l1_mm).ok()?;
    Some((id.r1_mm, id.r2_mm))
}

fn optimal(p: &Prepared, o: &Options) -> Result<JointCalibration, CalibError> {
    need_postures(p, "optimal", 3)?;
    let obj = o.objective;
    let mut start: Vec<(f64, f64)> = Vec::new();
    if obj == Objective::Minimax
        && let Some(r) = lp::unconstrained_minimax(p)
    {
        // `r.lower` is a valid bound either way (0 when the slivers could not be
        // ruled out); the result is certified when it is within tolerance of it.
        if r.e_max - r.lower <= o.gap_tol.rad()
            && let Some(c) = family::choose(p, r.r1, r.r2, r.phi)
        {
            // The unconstrained optimum, with its certificate, has a feasible
            // member: nothing inside the constraints can do better.
            let cert = Certificate {
                kind: CertificateKind::LinearProgram,
                lower_bound: Angle::from_rad(r.lower),
                gap: Angle::from_rad((r.e_max - r.lower).max(0.0)),
                closed: r.e_max - r.lower <= o.gap_tol.rad(),
                boxes: 0,
            };
            return finish(p, "optimal", obj, c, Some(cert), None);
        }
        start.push((r.r1, r.r2));
        start.push((r.r2, r.r1));
    }
    if let Some((a, b)) = linear_fit(p) {
        start.push((a, b));
        start.push((b, a));
    }
    // Minimax: gap in E_max; least squares: gap in the RMS error (bnb::solve converts).
    let tol = o.gap_tol.rad();
    match bnb::solve(p, obj, tol, o.max_boxes, &start) {
        BnbOutcome::Found(r) => {
            let c = family::choose(p, r.r1, r.r2, r.phi).ok_or_else(|| CalibError::Infeasible {
                joint: p.name.clone(),
                field: "bounds_mm",
                detail: "internal: the incumbent lost feasibility".into(),
            })?;
            let n = p.t.len() as f64;
            let (lower, value) = match obj {
                Objective::Minimax => (r.lower, r.value),
                Objective::LeastSquares => ((r.lower / n).sqrt(), (r.value / n).sqrt()),
            };
            let cert = Certificate {
                kind: CertificateKind::BranchAndBound,
                lower_bound: Angle::from_rad(lower),
                gap: Angle::from_rad((value - lower).max(0.0)),
                closed: value - lower <= tol,
                boxes: r.boxes,
            };
            finish(p, "optimal", obj, c, Some(cert), None)
        }
        BnbOutcome::Infeasible { boxes } => Err(CalibError::Infeasible {
            joint: p.name.clone(),
            field: "bounds_mm",
            detail: format!(
                "proven by branch and bound over {boxes} boxes; widen bounds_mm or drop a relation"
            ),
        }),
        BnbOutcome::NoneFound { boxes } => Err(CalibError::Infeasible {
            joint: p.name.clone(),
            field: "bounds_mm",
            detail: format!(
                "no feasible h found within the budget of {boxes} boxes (not proven empty)"
            ),
        }),
    }
}

/// Builds the report from the chosen member, computing the residuals of the
/// returned `h` with the core measurement model itself.
fn finish(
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

/// The earlier two-posture method: `h1, h3` given (ruler), `h2, h4` from the
/// postures at 0 and 90 deg. At 0 deg Eq 11 reads `(h1 - h3)^2 + (h2 + h4)^2 = AC_0^2`,
/// at 90 deg `(h1 + h4)^2 + (h2 + h3)^2 = AC_90^2`: a quadratic in `h4`.
fn two_posture(p: &Prepared, o: &Options) -> Result<JointCalibration, CalibError> {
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
