//! [`Method::Optimal`](crate::Method::Optimal): the exact LP minimax when
//! its family has a feasible member, else the certified branch and bound.

use super::{finish, need_postures};
use crate::bnb::{self, BnbOutcome};
use crate::error::CalibError;
use crate::family;
use crate::lp;
use crate::problem::{Objective, Options, Prepared};
use crate::report::{Certificate, CertificateKind, JointCalibration};
use exoglove_core::Angle;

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

pub(crate) fn optimal(p: &Prepared, o: &Options) -> Result<JointCalibration, CalibError> {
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
