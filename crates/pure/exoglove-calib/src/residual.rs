//! Theta residuals of a candidate `(r1, r2, phi)` at the postures.
//!
//! `theta_i = acos(g_i) + phi - 180 deg` with `g_i = (r1^2 + r2^2 - AC_i^2) / (2 r1 r2)`,
//! so the residual is `a_i(r1, r2) + phi` with `a_i = acos(g_i) - 180 deg - theta_block_i`:
//! `phi` enters linearly, which the solvers exploit.

use crate::problem::{Objective, Prepared};
use core::f64::consts::PI;

/// `g_i` beyond `[-1, 1]` by more than this is unreachable (rounding slack).
const G_SLACK: f64 = 1e-12;

/// `a_i(r1, r2)` for every posture, or `None` when a posture is out of the
/// linkage's reach.
pub(crate) fn a_values(p: &Prepared, r1: f64, r2: f64, out: &mut Vec<f64>) -> bool {
    out.clear();
    let s = r1 * r1 + r2 * r2;
    let q = 2.0 * r1 * r2;
    for (t, d) in p.t.iter().zip(&p.d) {
        let g = (s - d) / q;
        if g.is_nan() || g.abs() > 1.0 + G_SLACK {
            return false;
        }
        out.push(g.clamp(-1.0, 1.0).acos() - PI - t);
    }
    true
}

/// The best `phi` for given `a_i`, unconstrained: the centre of the spread
/// (minimax) or minus the mean (least squares). The objective is convex in
/// `phi`, so clipping this to an interval gives the best `phi` in it.
pub(crate) fn best_phi(a: &[f64], obj: Objective) -> f64 {
    match obj {
        Objective::Minimax => {
            let (lo, hi) = minmax(a);
            -0.5 * (lo + hi)
        }
        Objective::LeastSquares => -a.iter().sum::<f64>() / a.len() as f64,
    }
}

pub(crate) fn minmax(a: &[f64]) -> (f64, f64) {
    a.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(*x), hi.max(*x))
        })
}

/// Objective value (rad, or rad^2 for least squares) at `phi`.
pub(crate) fn objective(a: &[f64], phi: f64, obj: Objective) -> f64 {
    match obj {
        Objective::Minimax => a.iter().fold(0.0, |m, x| f64::max(m, (x + phi).abs())),
        Objective::LeastSquares => a.iter().map(|x| (x + phi) * (x + phi)).sum(),
    }
}

/// Residuals `theta_model - theta_block` (rad) at `(r1, r2, phi)`, or `None`
/// when a posture is out of reach.
pub(crate) fn residuals(p: &Prepared, r1: f64, r2: f64, phi: f64) -> Option<Vec<f64>> {
    let mut a = Vec::with_capacity(p.t.len());
    a_values(p, r1, r2, &mut a).then(|| a.iter().map(|x| x + phi).collect())
}
