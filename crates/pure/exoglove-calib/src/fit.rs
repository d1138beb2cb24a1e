//! Small nonlinear least-squares fits (used by [`crate::map`] and by the
//! Monte Carlo of `exoglove-eval`):
//!
//! * [`lsq_identifiable`]: unconstrained least squares of the theta errors
//!   in `(r1, r2, phi)`, started from the linear fit of Eq 11. Inside the
//!   bounds it equals the engine's certified `optimal` least squares (a test
//!   pins it) at a fraction of the cost, which is what the posture search
//!   needs (it runs hundreds of thousands of fits).
//! * [`crate::map`] builds on [`levenberg_marquardt`].
//!
//! Hand-written on purpose: the problems have 3 or 4 unknowns and a closed
//! Jacobian; a general optimisation crate (and its linear-algebra stack)
//! would cost more than the ~60 lines below, which the tests check against
//! the engine.

use core::f64::consts::PI;
use exoglove_core::{Angle, Identifiable, LinearForm};

/// Solves `m x = b` (n x n, partial pivoting); `None` when singular.
fn solve<const N: usize>(mut m: [[f64; N]; N], mut b: [f64; N]) -> Option<[f64; N]> {
    for c in 0..N {
        let piv = (c..N).max_by(|&i, &k| m[i][c].abs().total_cmp(&m[k][c].abs()))?;
        m.swap(c, piv);
        b.swap(c, piv);
        if m[c][c].abs() < 1e-300 {
            return None;
        }
        for r in c + 1..N {
            let f = m[r][c] / m[c][c];
            let pivot = m[c];
            for (x, p) in m[r].iter_mut().zip(pivot).skip(c) {
                *x -= f * p;
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; N];
    for c in (0..N).rev() {
        let s: f64 = (c + 1..N).map(|k| m[c][k] * x[k]).sum();
        x[c] = (b[c] - s) / m[c][c];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Levenberg-Marquardt on `eval`, which fills residuals and their Jacobian
/// rows at a point (returning `false` where the model is undefined).
/// `project` maps a step back into the feasible box. Returns the point
/// reached, or `None` when `x0` itself is undefined.
pub fn levenberg_marquardt<const N: usize>(
    x0: [f64; N],
    mut eval: impl FnMut(&[f64; N], &mut Vec<f64>, &mut Vec<[f64; N]>) -> bool,
    project: impl Fn(&mut [f64; N]),
    max_iter: usize,
) -> Option<[f64; N]> {
    let (mut r, mut jac) = (Vec::new(), Vec::new());
    let mut x = x0;
    project(&mut x);
    if !eval(&x, &mut r, &mut jac) {
        return None;
    }
    let mut cost: f64 = r.iter().map(|v| v * v).sum();
    let mut lambda = 1e-3;
    let (mut r2, mut jac2) = (Vec::new(), Vec::new());
    for _ in 0..max_iter {
        let mut h = [[0.0; N]; N];
        let mut g = [0.0; N];
        for (ri, ji) in r.iter().zip(&jac) {
            for a in 0..N {
                g[a] += ji[a] * ri;
                for b in 0..N {
                    h[a][b] += ji[a] * ji[b];
                }
            }
        }
        let mut improved = false;
        while lambda < 1e12 {
            let mut m = h;
            for (a, row) in m.iter_mut().enumerate() {
                row[a] += lambda * h[a][a].max(1e-12);
            }
            let Some(step) = solve(m, g.map(|v| -v)) else {
                lambda *= 10.0;
                continue;
            };
            let mut xn = x;
            for a in 0..N {
                xn[a] += step[a];
            }
            project(&mut xn);
            if eval(&xn, &mut r2, &mut jac2) {
                let c2: f64 = r2.iter().map(|v| v * v).sum();
                if c2 <= cost {
                    let done = cost - c2 <= 1e-14 * cost.max(1e-300)
                        || (0..N).all(|a| (xn[a] - x[a]).abs() <= 1e-12 * x[a].abs().max(1.0));
                    x = xn;
                    cost = c2;
                    core::mem::swap(&mut r, &mut r2);
                    core::mem::swap(&mut jac, &mut jac2);
                    lambda = (lambda / 4.0).max(1e-12);
                    improved = !done;
                    break;
                }
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    Some(x)
}

/// `theta(AC^2)` and its derivatives in `(r1, r2, phi)`, or `None` out of reach.
#[inline]
pub fn theta_and_grad(r1: f64, r2: f64, phi: f64, d: f64) -> Option<(f64, [f64; 3])> {
    let g = (r1 * r1 + r2 * r2 - d) / (2.0 * r1 * r2);
    if g.is_nan() || g.abs() >= 1.0 || r1 <= 0.0 || r2 <= 0.0 {
        return None;
    }
    let s = -1.0 / (1.0 - g * g).sqrt();
    let dr1 = s * (r1 * r1 - r2 * r2 + d) / (2.0 * r1 * r1 * r2);
    let dr2 = s * (r2 * r2 - r1 * r1 + d) / (2.0 * r1 * r2 * r2);
    Some((g.acos() + phi - PI, [dr1, dr2, 1.0]))
}

/// `AC^2 = (2 l1 sin(alpha/2))^2`.
pub fn ac2(l1_mm: f64, alpha: Angle) -> f64 {
    let ac = 2.0 * l1_mm * (alpha.rad() * 0.5).sin();
    ac * ac
}

/// Linear least squares of Eq 11 in `(A, B, C)`, converted to `(r1, r2, phi)`.
pub fn linear_identifiable(l1_mm: f64, t: &[f64], d: &[f64]) -> Option<Identifiable> {
    let mut m = [[0.0; 3]; 3];
    let mut b = [0.0; 3];
    for (ti, di) in t.iter().zip(d) {
        let row = [1.0, ti.cos(), ti.sin()];
        for i in 0..3 {
            b[i] += row[i] * di;
            for k in 0..3 {
                m[i][k] += row[i] * row[k];
            }
        }
    }
    let [a, bb, c] = solve(m, b)?;
    let lf = LinearForm {
        a_mm2: a,
        b_mm2: bb,
        c_mm2: c,
    };
    match lf.identifiable("fit", l1_mm) {
        Ok(id) => Some(id),
        Err(_) => {
            // Noise pushed A below 2 r1 r2 (no real r1, r2): start from
            // r1 r2 = |(B, C)| / 2, slightly apart (r1 = r2 is a symmetric
            // point where the gradient along r1 - r2 vanishes).
            let p = 0.5 * bb.hypot(c);
            (p.is_finite() && p > 0.0).then(|| Identifiable {
                l1_mm,
                r1_mm: p.sqrt() * 1.05,
                r2_mm: p.sqrt() / 1.05,
                phi: Angle::atan2(c, bb),
            })
        }
    }
}

/// Unconstrained least squares of the theta errors at block angles `t`
/// (rad) with `AC^2` values `d`, in `(r1, r2, phi)`.
pub fn lsq_identifiable(l1_mm: f64, t: &[f64], d: &[f64]) -> Option<Identifiable> {
    let start = linear_identifiable(l1_mm, t, d)?;
    let x0 = [start.r1_mm, start.r2_mm, start.phi.rad()];
    let x = levenberg_marquardt(
        x0,
        |x, r, jac| {
            r.clear();
            jac.clear();
            for (ti, di) in t.iter().zip(d) {
                let Some((th, gr)) = theta_and_grad(x[0], x[1], x[2], *di) else {
                    return false;
                };
                r.push(th - ti);
                jac.push(gr);
            }
            true
        },
        |_| {},
        100,
    )?;
    Some(Identifiable {
        l1_mm,
        r1_mm: x[0],
        r2_mm: x[1],
        phi: Angle::from_rad(x[2]),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use exoglove_core::{Geometry, JointModel};

    #[test]
    fn exact_data_are_recovered() {
        let m = JointModel::new("pip", &Geometry::PAPER_INDEX_PIP).unwrap();
        let t: Vec<f64> = [0.0, 20.0, 45.0, 70.0, 90.0]
            .iter()
            .map(|d: &f64| d.to_radians())
            .collect();
        let d: Vec<f64> = t
            .iter()
            .map(|x| ac2(30.0, m.alpha(Angle::from_rad(*x)).unwrap()))
            .collect();
        let id = lsq_identifiable(30.0, &t, &d).unwrap();
        let want = Geometry::PAPER_INDEX_PIP.identifiable();
        // r1 >= r2 from the linear form; the model is symmetric in them.
        let (a, b) = (id.r1_mm.max(id.r2_mm), id.r1_mm.min(id.r2_mm));
        assert!((a - want.r1_mm.max(want.r2_mm)).abs() < 1e-8);
        assert!((b - want.r1_mm.min(want.r2_mm)).abs() < 1e-8);
        assert!((id.phi - want.phi).rad().abs() < 1e-10);
    }

    #[test]
    fn solve_rejects_singular() {
        assert!(solve([[1.0, 2.0], [2.0, 4.0]], [1.0, 2.0]).is_none());
        assert_eq!(
            solve([[2.0, 0.0], [0.0, 4.0]], [2.0, 2.0]),
            Some([1.0, 0.5])
        );
    }
}
