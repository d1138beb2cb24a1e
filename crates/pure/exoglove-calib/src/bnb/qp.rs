//! The small quadratic program behind the least-squares dual bound: a sum of
//! squares of affine functions of `x = (delta_s, delta_q, phi)` minimised over
//! a box and at most two linear constraints, by a primal active-set method.
//!
//! Only the quality of the multipliers depends on it: [`super::lsq_dual`]
//! certifies whatever point it returns.

use super::lsq_dual::{Domain, LinCon};
use core::cmp::Ordering;

/// Iterations of the active-set method.
const MAX_ITERATIONS: usize = 32;

/// The working set of [`qp_active_set`]: each coordinate free (0) or fixed at
/// its lower (-1) or upper (1) end, and which of `lin` hold with equality.
#[derive(Debug, Clone, Copy)]
pub(super) struct Working {
    at: [i8; 3],
    on: [bool; 2],
}

impl Working {
    /// The coordinates of `x` sitting exactly on an end of the box.
    pub fn at(bx: &Domain, x: &[f64; 3]) -> Working {
        Working {
            // Exact equality: coordinates are set to an end, never rounded onto it.
            at: core::array::from_fn(|d| {
                match (x[d].total_cmp(&bx.lo[d]), x[d].total_cmp(&bx.hi[d])) {
                    (Ordering::Equal, _) => -1,
                    (_, Ordering::Equal) => 1,
                    _ => 0,
                }
            }),
            on: [false; 2],
        }
    }

    /// The free coordinates and the rows of `lin` held with equality.
    fn sets(&self, nlin: usize) -> (([usize; 3], usize), ([usize; 2], usize)) {
        let mut free = [0usize; 3];
        let mut nf = 0;
        for d in 0..3 {
            if self.at[d] == 0 {
                free[nf] = d;
                nf += 1;
            }
        }
        let mut on = [0usize; 2];
        let mut ng = 0;
        for j in 0..nlin {
            if self.on[j] {
                on[ng] = j;
                ng += 1;
            }
        }
        ((free, nf), (on, ng))
    }
}

/// `q(x) = x' H x + 2 g' x + const`.
struct Quadratic {
    h: [[f64; 3]; 3],
    g: [f64; 3],
}

impl Quadratic {
    /// The sum of squares of `rows` (`r . (1, x)`), plus a tiny Tikhonov term
    /// towards `x0` so that every system is regular.
    fn new(rows: &[[f64; 4]], x0: &[f64; 3]) -> Self {
        let mut h = [[0.0f64; 3]; 3];
        let mut g = [0.0f64; 3];
        for r in rows {
            for a in 0..3 {
                for b in 0..3 {
                    h[a][b] += r[a + 1] * r[b + 1];
                }
                g[a] += r[0] * r[a + 1];
            }
        }
        let eps = 1e-10 * (h[0][0] + h[1][1] + h[2][2]) + 1e-300;
        for a in 0..3 {
            h[a][a] += eps;
            g[a] -= eps * x0[a];
        }
        Quadratic { h, g }
    }

    /// Half the gradient of `q` at `x`.
    fn half_gradient(&self, x: &[f64; 3]) -> [f64; 3] {
        core::array::from_fn(|a| self.g[a] + (0..3).map(|b| self.h[a][b] * x[b]).sum::<f64>())
    }
}

/// Gaussian elimination with partial pivoting on an `n x (n+1)` system (n <= 6).
fn solve_dense(m: &mut [[f64; 7]; 6], n: usize) -> Option<[f64; 6]> {
    let scale = (0..n)
        .flat_map(|i| (0..n).map(move |k| (i, k)))
        .map(|(i, k)| m[i][k].abs())
        .fold(0.0, f64::max)
        .max(1e-300);
    for c in 0..n {
        let piv = (c..n).max_by(|&a, &b| m[a][c].abs().total_cmp(&m[b][c].abs()))?;
        m.swap(c, piv);
        if m[c][c].abs() <= 1e-13 * scale {
            return None;
        }
        for r in 0..n {
            if r != c {
                let f = m[r][c] / m[c][c];
                let pivot = m[c];
                for (x, y) in m[r].iter_mut().zip(pivot).skip(c).take(n + 1 - c) {
                    *x -= f * y;
                }
            }
        }
    }
    let mut x = [0.0; 6];
    for i in 0..n {
        x[i] = m[i][n] / m[i][i];
    }
    Some(x)
}

/// The step `p` on the free coordinates that minimises `q` on the working
/// set, and the raw solution of the KKT system
/// `[H_ff A_f'; A_f 0] [p_f; nu] = [-grad_f; 0]`.
fn kkt_step(
    qd: &Quadratic,
    grad: &[f64; 3],
    lin: &[LinCon],
    (free, on): (&[usize], &[usize]),
) -> Option<([f64; 3], [f64; 6])> {
    let (nf, ng) = (free.len(), on.len());
    let n = nf + ng;
    let mut m = [[0.0f64; 7]; 6];
    for (i, &a) in free.iter().enumerate() {
        for (k, &b) in free.iter().enumerate() {
            m[i][k] = qd.h[a][b];
        }
        for (k, &j) in on.iter().enumerate() {
            m[i][nf + k] = lin[j].0[a];
            m[nf + k][i] = lin[j].0[a];
        }
        m[i][n] = -grad[a];
    }
    let sol = if n == 0 {
        [0.0; 6]
    } else {
        solve_dense(&mut m, n)?
    };
    let mut p = [0.0f64; 3];
    for (i, &a) in free.iter().enumerate() {
        p[a] = sol[i];
    }
    Some((p, sol))
}

/// At a stationary point of the working set: the most negative multiplier
/// (halved) of a fixed coordinate or an active row of `lin`, as
/// `(value, index, is_lin)`.
fn worst_multiplier(
    work: &Working,
    grad: &[f64; 3],
    lin: &[LinCon],
    on: &[usize],
    nu: &[f64; 2],
) -> Option<(f64, usize, bool)> {
    let mut worst: Option<(f64, usize, bool)> = None;
    for (d, gr) in grad.iter().enumerate() {
        if work.at[d] != 0 {
            let gd = gr + (0..lin.len()).map(|j| nu[j] * lin[j].0[d]).sum::<f64>();
            let v = if work.at[d] > 0 { -gd } else { gd };
            if worst.is_none_or(|(w, ..)| v < w) {
                worst = Some((v, d, false));
            }
        }
    }
    for &j in on {
        if worst.is_none_or(|(w, ..)| nu[j] < w) {
            worst = Some((nu[j], j, true));
        }
    }
    worst
}

/// The longest step (at most 1) from `x` along `p` that stays in the box and
/// `lin`, and what blocks it: `(index, side, is_lin)`.
fn ratio_test(
    x: &[f64; 3],
    p: &[f64; 3],
    bx: &Domain,
    lin: &[LinCon],
    work: &Working,
    free: &[usize],
) -> (f64, Option<(usize, i8, bool)>) {
    let mut step = 1.0;
    let mut block: Option<(usize, i8, bool)> = None;
    for &d in free {
        let t = if p[d] > 0.0 {
            (bx.hi[d] - x[d]) / p[d]
        } else if p[d] < 0.0 {
            (bx.lo[d] - x[d]) / p[d]
        } else {
            f64::INFINITY
        };
        if t < step {
            step = t.max(0.0);
            block = Some((d, if p[d] > 0.0 { 1 } else { -1 }, false));
        }
    }
    for (j, (a, b)) in lin.iter().enumerate() {
        if work.on[j] {
            continue;
        }
        let ap = a[0] * p[0] + a[1] * p[1] + a[2] * p[2];
        if ap > 0.0 {
            let slack = b - (a[0] * x[0] + a[1] * x[1] + a[2] * x[2]);
            let t = (slack / ap).max(0.0);
            if t < step {
                step = t;
                block = Some((j, 0, true));
            }
        }
    }
    (step, block)
}

/// Approximately minimises `sum_k (r_k . (1, x))^2` over the box and
/// `{x : a_j . x <= b_j}` from a feasible `x0`: a primal active-set method
/// (coordinates on an end of the box are fixed, active rows of `lin` enter
/// the KKT system), started from the working set `work` and leaving the final
/// one there, with a tiny Tikhonov term towards `x0` so that every system is
/// regular. `None` if a system is singular all the same. Also returns the
/// KKT multipliers of `lin` (`grad q + sum mu_j a_j + box terms = 0`) where it
/// stops. The result need only be good: [`super::lsq_dual`] certifies whatever it gets.
pub(super) fn qp_active_set(
    rows: &[[f64; 4]],
    bx: &Domain,
    lin: &[LinCon],
    x0: [f64; 3],
    work: &mut Working,
) -> Option<([f64; 3], [f64; 2])> {
    let qd = Quadratic::new(rows, &x0);
    let mut x = x0;
    for ((xd, at), (lo, hi)) in x.iter_mut().zip(work.at).zip(bx.lo.iter().zip(&bx.hi)) {
        match at {
            -1 => *xd = *lo,
            1 => *xd = *hi,
            _ => {}
        }
    }
    for _ in 0..MAX_ITERATIONS {
        let grad = qd.half_gradient(&x);
        let ((free, nf), (on, ng)) = work.sets(lin.len());
        let (free, on) = (&free[..nf], &on[..ng]);
        let (p, sol) = kkt_step(&qd, &grad, lin, (free, on))?;
        if (0..3).all(|d| p[d].abs() <= 1e-12 * (bx.hi[d] - bx.lo[d]) + 1e-300) {
            // Stationary on the working set: multipliers (halved) of the rows
            // of lin and of the fixed coordinates; release the most negative.
            let mut nu = [0.0f64; 2];
            for (k, &j) in on.iter().enumerate() {
                nu[j] = sol[nf + k];
            }
            match worst_multiplier(work, &grad, lin, on, &nu) {
                Some((v, k, is_lin))
                    if v < -1e-15 * (1.0 + grad.iter().fold(0.0f64, |a, b| a.max(b.abs()))) =>
                {
                    if is_lin {
                        work.on[k] = false;
                    } else {
                        work.at[k] = 0;
                    }
                    continue;
                }
                _ => return Some((x, [2.0 * nu[0], 2.0 * nu[1]])),
            }
        }
        let (step, block) = ratio_test(&x, &p, bx, lin, work, free);
        for d in 0..3 {
            x[d] += step * p[d];
        }
        match block {
            Some((j, _, true)) => work.on[j] = true,
            Some((d, side, false)) => {
                work.at[d] = side;
                x[d] = if side > 0 { bx.hi[d] } else { bx.lo[d] };
            }
            None => {}
        }
    }
    Some((x, [0.0; 2]))
}
