//! Deterministic global optimisation with a certificate: branch and bound
//! over `(r1, r2)`, with `phi` handled in closed form.
//!
//! The residuals are `a_i(r1, r2) + phi`, so for fixed `(r1, r2)` the best
//! `phi` is known exactly (centre of the spread, or minus the mean) and the
//! objective is convex in `phi`. The bounds on `h1..h4` confine `beta2 = atan(h1/h2)`
//! to an interval `I2(r1)` and `beta3` to `I3(r2)`, both with monotone ends, so
//! `phi = beta2 + beta3` lies in `I2(r1) + I3(r2)`.
//!
//! On a box of `(r1, r2)`:
//! * **Lower bound.** `g_i = (r1^2 + r2^2 - AC_i^2) / (2 r1 r2)` has no interior
//!   stationary point, so its exact range is found from the corners and the
//!   stationary points on the edges; `acos` is monotone, giving an interval for
//!   every `a_i`. The range of `phi` over the box comes from the ends of `I2`, `I3`
//!   (exact, from their monotone pieces), narrowed by a grid of `(beta2, beta3)`
//!   cells on which relations and Eqs 7, 8, 10 are checked in interval arithmetic.
//!   The minimum over `phi` of the relaxed objective is then exact, a valid lower
//!   bound of the objective on every feasible point of the box.
//! * **Pruning.** A box is dropped when a posture is out of reach everywhere in
//!   it, when no `(beta2, beta3)` cell can be feasible, or when its bound is
//!   within the tolerance of the incumbent.
//! * **Incumbent.** At every box centre, the best `phi` for the bounds is taken
//!   and checked with the exact feasible set of the family ([`crate::family`]);
//!   if a relation or Eq 7-10 cuts it, the nearest feasible `phi` is searched.
//!
//! Boxes are processed best bound first; the certified gap is the incumbent
//! minus the smallest bound left (or dropped within tolerance).
//!
//! todo: where a relation (`h1 < h3`, ...) is active at the optimum, the `phi`
//! enclosure from the cell search is first order, so those joints need a few
//! hundred boxes more than bound-only ones (and a gap below ~1e-6 deg becomes
//! costly). Linearising the relation-limited end of `phi` like the bound-limited
//! ends (`phi_bounds_linear`) would make it second order too.
//! todo: the remainder `w_i` uses a naive interval enclosure of the gradient;
//! a tighter one (monotonicity of `dg/dr`) would cut the least-squares boxes in
//! ill-conditioned valleys (up to ~10^4 seen on random noisy joints).

use crate::family;
use crate::problem::{Objective, Prepared, STRICT_MARGIN_MM};
use crate::residual;
use core::cmp::Ordering;
use core::f64::consts::{FRAC_PI_2, PI};
use std::collections::BinaryHeap;

/// Result of the branch and bound.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BnbResult {
    pub r1: f64,
    pub r2: f64,
    pub phi: f64,
    /// Objective at the incumbent (rad, or rad^2 for least squares).
    pub value: f64,
    /// Proven lower bound of the objective over the feasible set.
    pub lower: f64,
    /// Boxes evaluated.
    pub boxes: usize,
}

/// What the branch and bound ends with.
#[derive(Debug, Clone, Copy)]
pub(crate) enum BnbOutcome {
    /// A feasible optimum (possibly with an open gap).
    Found(BnbResult),
    /// Every box was proven infeasible.
    Infeasible { boxes: usize },
    /// The budget ran out before a feasible point was found.
    NoneFound { boxes: usize },
}

/// `[lo, hi]` of `beta` for which `r sin beta in [ls, hs]` and `r cos beta in [lc, hc]`.
fn beta_interval(r: f64, ls: f64, hs: f64, lc: f64, hc: f64) -> (f64, f64) {
    let asin = |x: f64| x.min(1.0).asin();
    let acos = |x: f64| x.min(1.0).acos();
    let lo = asin(ls / r).max(acos(hc / r));
    let hi = asin(hs / r).min(acos(lc / r));
    (lo, hi)
}

/// `min_{r in [ra, rb]}` of the lower end and `max` of the upper end of [`beta_interval`].
fn beta_hull(ra: f64, rb: f64, ls: f64, hs: f64, lc: f64, hc: f64) -> (f64, f64) {
    let asin = |x: f64| x.min(1.0).asin();
    let acos = |x: f64| x.min(1.0).acos();
    // lower end = max(asin(ls/r) decreasing, acos(hc/r) increasing): they cross at hypot(ls, hc).
    let cross = ls.hypot(hc);
    let lo = if cross <= ra {
        acos(hc / ra)
    } else if cross >= rb {
        asin(ls / rb)
    } else {
        asin(ls / cross)
    };
    // upper end = min(asin(hs/r) decreasing, acos(lc/r) increasing): cross at hypot(hs, lc).
    let cross = hs.hypot(lc);
    let hi = if cross <= ra {
        asin(hs / ra)
    } else if cross >= rb {
        acos(lc / rb)
    } else {
        asin(hs / cross)
    };
    (lo, hi)
}

#[derive(Debug, Clone, Copy)]
struct Cell {
    r1: (f64, f64),
    r2: (f64, f64),
    lb: f64,
}

impl PartialEq for Cell {
    fn eq(&self, o: &Self) -> bool {
        self.lb.total_cmp(&o.lb) == Ordering::Equal
    }
}
impl Eq for Cell {}
impl PartialOrd for Cell {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Cell {
    // BinaryHeap is a max-heap: the smallest bound must compare greatest.
    fn cmp(&self, o: &Self) -> Ordering {
        o.lb.total_cmp(&self.lb)
    }
}

struct Solver<'a> {
    p: &'a Prepared,
    obj: Objective,
    n: f64,
    buf: Vec<f64>,
    lo_a: Vec<f64>,
    hi_a: Vec<f64>,
    g_rng: Vec<(f64, f64)>,
    pieces: Vec<(f64, f64, f64)>,
    best: Option<(f64, f64, f64, f64)>,
}

/// Postures up to which the centred (second-order) bounds are used.
const MAX_CENTRED: usize = 32;

/// Pieces (largest at the box centre) combined in the minimax dual bound.
const TOP_PIECES: usize = 6;

/// A `(beta2, beta3)` cell with its bound.
type BetaCell = ((f64, f64), (f64, f64), f64);

/// An affine bound on a box: value at the centre, gradient (d/dr1, d/dr2), remainder.
type Linear = (f64, f64, f64, f64);

/// The centred form of the `a_i` on a box (see `Solver::centred`).
struct Centred {
    n: usize,
    rows: [[f64; 4]; MAX_CENTRED],
    w: [f64; MAX_CENTRED],
    half: (f64, f64),
}

fn ineg(a: (f64, f64)) -> (f64, f64) {
    (-a.1, -a.0)
}

/// Interval quotient, `b` strictly positive.
fn idiv(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let c = [a.0 / b.0, a.0 / b.1, a.1 / b.0, a.1 / b.1];
    (
        c.iter().fold(f64::INFINITY, |m, x| m.min(*x)),
        c.iter().fold(f64::NEG_INFINITY, |m, x| m.max(*x)),
    )
}

fn imul(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let c = [a.0 * b.0, a.0 * b.1, a.1 * b.0, a.1 * b.1];
    (
        c.iter().fold(f64::INFINITY, |m, x| m.min(*x)),
        c.iter().fold(f64::NEG_INFINITY, |m, x| m.max(*x)),
    )
}

/// Exact minimum over the box `[lo, hi]` of `sum_i (r_i0 + r_i1 x1 + r_i2 x2 + r_i3 x3)^2`.
///
/// A convex quadratic attains its minimum over a box in the relative interior
/// of some face, where it is the face's stationary point: trying the 27 faces
/// (each variable at its lower end, upper end or free) finds it. Faces whose
/// reduced Hessian is singular are skipped; the minimum is then attained on
/// a smaller face as well.
fn box_qp_min(rows: &[[f64; 4]], lo: [f64; 3], hi: [f64; 3]) -> (f64, [f64; 3]) {
    // H = sum m m^T, g = sum r0 m, c = sum r0^2 with m = (r1, r2, r3).
    let mut h = [[0.0f64; 3]; 3];
    let mut g = [0.0f64; 3];
    let mut c = 0.0;
    for r in rows {
        for a in 0..3 {
            for b in 0..3 {
                h[a][b] += r[a + 1] * r[b + 1];
            }
            g[a] += r[0] * r[a + 1];
        }
        c += r[0] * r[0];
    }
    let f = |x: &[f64; 3]| -> f64 {
        let mut v = c;
        for a in 0..3 {
            v += 2.0 * g[a] * x[a];
            for b in 0..3 {
                v += h[a][b] * x[a] * x[b];
            }
        }
        v
    };
    let mut best = f64::INFINITY;
    let mut arg = [0.0; 3];
    for code in 0..27u32 {
        let state = [code % 3, (code / 3) % 3, code / 9];
        let mut x = [0.0; 3];
        let mut free = [0usize; 3];
        let mut nf = 0;
        for a in 0..3 {
            match state[a] {
                0 => x[a] = lo[a],
                1 => x[a] = hi[a],
                _ => {
                    free[nf] = a;
                    nf += 1;
                }
            }
        }
        if nf > 0 {
            // Solve H_FF x_F = -(g_F + H_F,fixed x_fixed).
            let mut m = [[0.0f64; 4]; 3];
            for (i, &a) in free[..nf].iter().enumerate() {
                let mut rhs = -g[a];
                for b in 0..3 {
                    if !free[..nf].contains(&b) {
                        rhs -= h[a][b] * x[b];
                    }
                }
                for (k, &b) in free[..nf].iter().enumerate() {
                    m[i][k] = h[a][b];
                }
                m[i][3] = rhs;
            }
            let Some(sol) = solve_small(&mut m, nf) else {
                continue;
            };
            let mut inside = true;
            for (i, &a) in free[..nf].iter().enumerate() {
                let span = (hi[a] - lo[a]).abs() + 1.0;
                if sol[i] < lo[a] - 1e-12 * span || sol[i] > hi[a] + 1e-12 * span {
                    inside = false;
                }
                x[a] = sol[i].clamp(lo[a], hi[a]);
            }
            if !inside {
                continue;
            }
        }
        let v = f(&x);
        if v < best {
            best = v;
            arg = x;
        }
    }
    (best.max(0.0), arg)
}

/// Exact minimum of `sum_i (r_i0 + r_i1 x1 + r_i2 x2 + r_i3 x3)^2` over the
/// bounded polytope `{a . x <= b}`, or `None` if no candidate is feasible.
///
/// Active-set enumeration: the minimiser lies in the relative interior of a
/// face, where it solves the KKT system of that face's (at most 3) active
/// constraints; faces with a singular system are skipped, since the minimum
/// is then attained on a smaller face too. Every feasible candidate is a
/// point of the polytope, so the smallest is the minimum.
fn poly_qp_min(rows: &[[f64; 4]], cons: &[([f64; 3], f64)]) -> Option<f64> {
    let mut h = [[0.0f64; 3]; 3];
    let mut g = [0.0f64; 3];
    let mut c = 0.0;
    for r in rows {
        for a in 0..3 {
            for b in 0..3 {
                h[a][b] += r[a + 1] * r[b + 1];
            }
            g[a] += r[0] * r[a + 1];
        }
        c += r[0] * r[0];
    }
    let f = |x: &[f64; 3]| -> f64 {
        let mut v = c;
        for a in 0..3 {
            v += 2.0 * g[a] * x[a];
            for b in 0..3 {
                v += h[a][b] * x[a] * x[b];
            }
        }
        v
    };
    let m = cons.len();
    let feasible = |x: &[f64; 3]| {
        cons.iter().all(|(a, b)| {
            let lhs = a[0] * x[0] + a[1] * x[1] + a[2] * x[2];
            lhs <= b + 1e-10 * (b.abs() + 1.0)
        })
    };
    let mut best: Option<f64> = None;
    let mut active = [0usize; 3];
    let mut consider = |set: &[usize]| {
        let k = set.len();
        let n = 3 + k;
        let mut mat = [[0.0f64; 7]; 6];
        for a in 0..3 {
            mat[a][..3].copy_from_slice(&h[a]);
            for (j, &ci) in set.iter().enumerate() {
                mat[a][3 + j] = cons[ci].0[a];
            }
            mat[a][n] = -g[a];
        }
        for (j, &ci) in set.iter().enumerate() {
            mat[3 + j][..3].copy_from_slice(&cons[ci].0);
            mat[3 + j][n] = cons[ci].1;
        }
        if let Some(sol) = solve_dense(&mut mat, n) {
            let x = [sol[0], sol[1], sol[2]];
            if feasible(&x) {
                let v = f(&x);
                best = Some(best.map_or(v, |b: f64| b.min(v)));
            }
        }
    };
    consider(&[]);
    for i in 0..m {
        active[0] = i;
        consider(&active[..1]);
        for j in i + 1..m {
            active[1] = j;
            consider(&active[..2]);
            for k in j + 1..m {
                active[2] = k;
                consider(&active[..3]);
            }
        }
    }
    best.map(|b| b.max(0.0))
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

/// Gaussian elimination with partial pivoting on an `n x (n+1)` system (n <= 3).
fn solve_small(m: &mut [[f64; 4]; 3], n: usize) -> Option<[f64; 3]> {
    let scale = (0..n)
        .map(|i| m[i][i].abs())
        .fold(0.0, f64::max)
        .max(1e-300);
    for c in 0..n {
        let piv = (c..n).max_by(|&a, &b| m[a][c].abs().total_cmp(&m[b][c].abs()))?;
        m.swap(c, piv);
        if m[c][c].abs() <= 1e-12 * scale {
            return None;
        }
        for r in 0..n {
            if r != c {
                let f = m[r][c] / m[c][c];
                let pivot = m[c];
                for (x, y) in m[r].iter_mut().zip(pivot).skip(c) {
                    *x -= f * y;
                }
            }
        }
    }
    let mut x = [0.0; 3];
    for i in 0..n {
        x[i] = m[i][3] / m[i][i];
    }
    Some(x)
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum CellState {
    Nowhere,
    Maybe,
    Everywhere,
}

/// Cell evaluations per end of the phi enclosure on a box.
const PHI_END_STEPS: usize = 128;

impl<'a> Solver<'a> {
    fn betas(&self) -> [(f64, f64, f64, f64); 2] {
        let b = &self.p.bounds.h_mm;
        [
            (b[0].0, b[0].1, b[1].0, b[1].1),
            (b[2].0, b[2].1, b[3].0, b[3].1),
        ]
    }

    /// The lower bound of the objective on a box, or `None` if it is infeasible.
    fn lower_bound(&mut self, r1: (f64, f64), r2: (f64, f64)) -> Option<f64> {
        let p = self.p;
        self.lo_a.clear();
        self.hi_a.clear();
        self.g_rng.clear();
        for (t, d) in p.t.iter().zip(&p.d) {
            let g = |x: f64, y: f64| (x * x + y * y - d) / (2.0 * x * y);
            let mut gmin = f64::INFINITY;
            let mut gmax = f64::NEG_INFINITY;
            let mut take = |v: f64| {
                gmin = gmin.min(v);
                gmax = gmax.max(v);
            };
            for x in [r1.0, r1.1] {
                for y in [r2.0, r2.1] {
                    take(g(x, y));
                }
                // On the edge r1 = x: dg/dr2 = 0 at r2^2 = x^2 + d.
                let y = (x * x + d).sqrt();
                if y > r2.0 && y < r2.1 {
                    take(g(x, y));
                }
            }
            for y in [r2.0, r2.1] {
                let x = (y * y + d).sqrt();
                if x > r1.0 && x < r1.1 {
                    take(g(x, y));
                }
            }
            let slack = 1e-12;
            if gmin > 1.0 + slack || gmax < -1.0 - slack {
                return None;
            }
            self.lo_a.push(gmax.min(1.0).acos() - PI - t - slack);
            self.hi_a.push(gmin.max(-1.0).acos() - PI - t + slack);
            self.g_rng.push((gmin, gmax));
        }
        let [c2, c3] = self.betas();
        let b2 = beta_hull(r1.0, r1.1, c2.0, c2.1, c2.2, c2.3);
        let b3 = beta_hull(r2.0, r2.1, c3.0, c3.1, c3.2, c3.3);
        if b2.0 > b2.1 || b3.0 > b3.1 {
            return None;
        }
        let (plo, phi_hi) = self.grid_phi(r1, r2, b2, b3)?;
        let lb = self.relaxed_min(plo, phi_hi);
        let Some(c) = self.centred(r1, r2) else {
            return Some(lb);
        };
        Some(match self.obj {
            Objective::LeastSquares => lb.max(self.centred_lsq(r1, r2, &c, plo, phi_hi)),
            Objective::Minimax => lb.max(self.centred_minimax(r1, r2, &c, plo, phi_hi)),
        })
    }

    /// Mean-value form of every `a_i` on a box: with `c` the box centre and
    /// `[D_i]` an interval enclosure of the gradient of `a_i` over the box,
    /// `a_i(r) = a_i(c) + grad a_i(c) . (r - c) + e_i` with
    /// `|e_i| <= w_i = |[D_i] - grad a_i(c)| . |r - c|`, which is second order in
    /// the box size. Rows are `[a_i(c), da/dr1, da/dr2, 1]`. `None` near the
    /// reach limit, where the gradient is unbounded.
    fn centred(&self, r1: (f64, f64), r2: (f64, f64)) -> Option<Centred> {
        let p = self.p;
        let n = p.t.len();
        if n > MAX_CENTRED {
            return None;
        }
        let (c1, c2) = (0.5 * (r1.0 + r1.1), 0.5 * (r2.0 + r2.1));
        let (h1, h2) = (0.5 * (r1.1 - r1.0), 0.5 * (r2.1 - r2.0));
        let mut out = Centred {
            n,
            rows: [[0.0; 4]; MAX_CENTRED],
            w: [0.0; MAX_CENTRED],
            half: (h1, h2),
        };
        for i in 0..n {
            let (d, t) = (p.d[i], p.t[i]);
            let (gmin, gmax) = self.g_rng[i];
            let abs_max = gmin.abs().max(gmax.abs());
            if abs_max >= 1.0 - 1e-9 {
                return None;
            }
            // 1/sqrt(1 - g^2) over the box.
            let abs_min = if gmin <= 0.0 && gmax >= 0.0 {
                0.0
            } else {
                gmin.abs().min(gmax.abs())
            };
            let k = (
                1.0 / (1.0 - abs_min * abs_min).sqrt(),
                1.0 / (1.0 - abs_max * abs_max).sqrt(),
            );
            // dg/dr1 = (r1^2 - r2^2 + d) / (2 r1^2 r2), dg/dr2 = (r2^2 - r1^2 + d) / (2 r1 r2^2).
            let n1 = (r1.0 * r1.0 - r2.1 * r2.1 + d, r1.1 * r1.1 - r2.0 * r2.0 + d);
            let q1 = (2.0 * r1.0 * r1.0 * r2.0, 2.0 * r1.1 * r1.1 * r2.1);
            let n2 = (r2.0 * r2.0 - r1.1 * r1.1 + d, r2.1 * r2.1 - r1.0 * r1.0 + d);
            let q2 = (2.0 * r1.0 * r2.0 * r2.0, 2.0 * r1.1 * r2.1 * r2.1);
            let da1 = imul(ineg(idiv(n1, q1)), k);
            let da2 = imul(ineg(idiv(n2, q2)), k);
            // Values at the centre.
            let g = (c1 * c1 + c2 * c2 - d) / (2.0 * c1 * c2);
            if g.abs() >= 1.0 {
                return None;
            }
            let kc = 1.0 / (1.0 - g * g).sqrt();
            let g1 = (c1 * c1 - c2 * c2 + d) / (2.0 * c1 * c1 * c2);
            let g2 = (c2 * c2 - c1 * c1 + d) / (2.0 * c1 * c2 * c2);
            let (d1, d2) = (-g1 * kc, -g2 * kc);
            let w = (da1.1 - d1).max(d1 - da1.0).max(0.0) * h1
                + (da2.1 - d2).max(d2 - da2.0).max(0.0) * h2;
            out.w[i] = w * (1.0 + 1e-9) + 1e-15;
            out.rows[i] = [g.acos() - PI - t, d1, d2, 1.0];
        }
        Some(out)
    }

    /// A second-order lower bound of the least-squares objective on a box
    /// (the interval bound is only first order, so it cannot close the gap at
    /// a smooth minimum). With `L_i` the affine part of the centred form,
    /// `sum (L_i + e_i)^2 >= G - 2 |w| sqrt(G)` where `G` is the minimum over the
    /// box of the convex quadratic `sum L_i^2`, found exactly on the 27 faces.
    fn centred_lsq(
        &self,
        r1: (f64, f64),
        r2: (f64, f64),
        c: &Centred,
        plo: f64,
        phi_hi: f64,
    ) -> f64 {
        let (h1, h2) = c.half;
        let lo = [-h1, -h2, plo];
        let hi = [h1, h2, phi_hi];
        let (mut gmin, xmin) = box_qp_min(&c.rows[..c.n], lo, hi);
        // Where the bounds of phi are smooth on the box, they are also
        // linearised (phi >= Plo(c) + grad . delta - w, phi <= Phi(c) + grad . delta + w):
        // the minimum over that smaller polytope is a valid, tighter bound.
        let (lo_lin, hi_lin) = self.phi_bounds_linear(r1, r2);
        if lo_lin.is_some() || hi_lin.is_some() {
            let mut cons: Vec<([f64; 3], f64)> = vec![
                ([1.0, 0.0, 0.0], h1),
                ([-1.0, 0.0, 0.0], h1),
                ([0.0, 1.0, 0.0], h2),
                ([0.0, -1.0, 0.0], h2),
                ([0.0, 0.0, 1.0], phi_hi),
                ([0.0, 0.0, -1.0], -plo),
            ];
            if let Some((v, g1, g2, w)) = lo_lin {
                // -phi + g . delta <= -(v - w)
                cons.push(([g1, g2, -1.0], w - v));
            }
            if let Some((v, g1, g2, w)) = hi_lin {
                // phi - g . delta <= v + w
                cons.push(([-g1, -g2, 1.0], v + w));
            }
            // If the box minimiser already satisfies them, it is the minimum
            // over the smaller polytope too.
            let inside = cons[6..]
                .iter()
                .all(|(a, b)| a[0] * xmin[0] + a[1] * xmin[1] + a[2] * xmin[2] <= *b);
            if !inside && let Some(m) = poly_qp_min(&c.rows[..c.n], &cons) {
                gmin = gmin.max(m);
            }
        }
        let wn = c.w[..c.n].iter().map(|w| w * w).sum::<f64>().sqrt();
        (gmin - 2.0 * wn * gmin.sqrt()).max(0.0) * (1.0 - 1e-9)
    }

    /// A second-order lower bound of `E_max` on a box. For every `r` the best
    /// `phi` in `[Plo(r), Phi(r)]` gives `max((max a - min a)/2, max a + Plo, -min a - Phi)`;
    /// with the centred form each of the pieces `(a_i - a_j)/2`, `a_i + Plo`,
    /// `-a_i - Phi` is bounded below by an affine function of `delta = r - c`
    /// minus its remainder (`Plo`, `Phi` both as box constants and, where the
    /// bound functions are smooth, linearised). The minimum over the box of the
    /// maximum of affine functions `f_k` is bounded below by LP duality: for any
    /// weights `lambda >= 0` summing to 1, `sum lambda_k f_k(0) - sum_d |sum lambda_k grad f_k|_d h_d`.
    /// Weights are tried on the single pieces, pairs and triples of the pieces
    /// largest at the centre; each gives a valid bound and the best is kept.
    fn centred_minimax(
        &mut self,
        r1: (f64, f64),
        r2: (f64, f64),
        c: &Centred,
        plo: f64,
        phi_hi: f64,
    ) -> f64 {
        let n = c.n;
        // Affine pieces (value at the centre minus remainder, gradient).
        let mut f = core::mem::take(&mut self.pieces);
        f.clear();
        let row = |i: usize| c.rows[i];
        for i in 0..n {
            for j in 0..n {
                if i != j {
                    let (a, b) = (row(i), row(j));
                    f.push((
                        0.5 * (a[0] - b[0]) - 0.5 * (c.w[i] + c.w[j]),
                        0.5 * (a[1] - b[1]),
                        0.5 * (a[2] - b[2]),
                    ));
                }
            }
            let a = row(i);
            f.push((a[0] + plo - c.w[i], a[1], a[2]));
            f.push((-a[0] - phi_hi - c.w[i], -a[1], -a[2]));
        }
        let (lo_lin, hi_lin) = self.phi_bounds_linear(r1, r2);
        for i in 0..n {
            let a = row(i);
            if let Some((v, g1, g2, w)) = lo_lin {
                f.push((a[0] + v - c.w[i] - w, a[1] + g1, a[2] + g2));
            }
            if let Some((v, g1, g2, w)) = hi_lin {
                f.push((-a[0] - v - c.w[i] - w, -a[1] - g1, -a[2] - g2));
            }
        }
        f.push((0.0, 0.0, 0.0));
        let (h1, h2) = c.half;
        let dual = |lam: &[(usize, f64)]| -> f64 {
            let (mut v, mut g1, mut g2) = (0.0, 0.0, 0.0);
            for &(k, l) in lam {
                v += l * f[k].0;
                g1 += l * f[k].1;
                g2 += l * f[k].2;
            }
            v - g1.abs() * h1 - g2.abs() * h2
        };
        // The pieces largest at the centre are the likely active set.
        let mut top = [usize::MAX; TOP_PIECES];
        let mut nt = 0;
        for k in 0..f.len() {
            let mut pos = nt;
            while pos > 0 && f[top[pos - 1]].0 < f[k].0 {
                pos -= 1;
            }
            if pos < TOP_PIECES {
                let end = nt.min(TOP_PIECES - 1);
                for q in (pos..end).rev() {
                    top[q + 1] = top[q];
                }
                top[pos] = k;
                nt = (nt + 1).min(TOP_PIECES);
            }
        }
        let idx = &top[..nt];
        let mut best = f64::NEG_INFINITY;
        for (ai, &k) in idx.iter().enumerate() {
            best = best.max(dual(&[(k, 1.0)]));
            for (bi, &l) in idx.iter().enumerate().skip(ai + 1) {
                // The dual along the pair is concave piecewise linear in t:
                // try the ends and the kinks where a gradient component vanishes.
                for (gk, gl) in [(f[k].1, f[l].1), (f[k].2, f[l].2)] {
                    let den = gk - gl;
                    if den.abs() > 1e-300 {
                        let t = -gl / den;
                        if t > 0.0 && t < 1.0 {
                            best = best.max(dual(&[(k, t), (l, 1.0 - t)]));
                        }
                    }
                }
                for &m in idx.iter().skip(bi + 1) {
                    // Weights cancelling the gradient: the barycentric
                    // coordinates of the origin in the triangle of the gradients.
                    let cross = |a: usize, b: usize| f[a].1 * f[b].2 - f[a].2 * f[b].1;
                    let (x, y, z) = (cross(l, m), cross(m, k), cross(k, l));
                    let den = x + y + z;
                    if den.abs() > 1e-300 {
                        let lam = [x / den, y / den, z / den];
                        if lam.iter().all(|v| *v >= 0.0) {
                            best = best.max(dual(&[(k, lam[0]), (l, lam[1]), (m, lam[2])]));
                        }
                    }
                }
            }
        }
        self.pieces = f;
        best.max(0.0) * (1.0 - 1e-9)
    }

    /// `Plo(r) = lo2(r1) + lo3(r2)` bounded below and `Phi(r) = hi2(r1) + hi3(r2)`
    /// bounded above by affine functions of `delta` plus/minus a remainder, on
    /// the branch of each `max`/`min` largest/smallest at the centre (a max is
    /// above each of its branches, a min below). `None` where a branch is
    /// singular or clamped on the box.
    fn phi_bounds_linear(
        &self,
        r1: (f64, f64),
        r2: (f64, f64),
    ) -> (Option<Linear>, Option<Linear>) {
        let [c2, c3] = self.betas();
        // (value at centre, derivative at centre, remainder) of asin(x/r) or acos(x/r).
        let branch = |asin: bool, x: f64, r: (f64, f64)| -> Option<(f64, f64, f64)> {
            if !(r.0 > x * (1.0 + 1e-9) && x > 0.0) {
                return None;
            }
            let c = 0.5 * (r.0 + r.1);
            let h = 0.5 * (r.1 - r.0);
            let der = |rr: f64| x / (rr * (rr * rr - x * x).sqrt());
            // |derivative| is decreasing in r: range [der(r.1), der(r.0)].
            let (dl, dh, dc) = (der(r.1), der(r.0), der(c));
            let w = (dh - dc).max(dc - dl) * h * (1.0 + 1e-9) + 1e-15;
            Some(if asin {
                ((x / c).asin(), -dc, w)
            } else {
                ((x / c).acos(), dc, w)
            })
        };
        let pick = |lower: bool, (ls, hs, lc, hc): (f64, f64, f64, f64), r: (f64, f64)| {
            // lower end: max(asin(ls/r), acos(hc/r)); upper end: min(asin(hs/r), acos(lc/r)).
            let (a, b) = if lower {
                (branch(true, ls, r), branch(false, hc, r))
            } else {
                (branch(true, hs, r), branch(false, lc, r))
            };
            match (a, b) {
                (Some(x), Some(y)) => Some(if (x.0 >= y.0) == lower { x } else { y }),
                (x, y) => x.or(y),
            }
        };
        let combine = |x: Option<(f64, f64, f64)>, y: Option<(f64, f64, f64)>| {
            let (x, y) = (x?, y?);
            Some((x.0 + y.0, x.1, y.1, x.2 + y.2))
        };
        (
            combine(pick(true, c2, r1), pick(true, c3, r2)),
            combine(pick(false, c2, r1), pick(false, c3, r2)),
        )
    }

    /// An enclosure `[lo, hi]` of `phi = beta2 + beta3` over the members that
    /// may be feasible for some `(r1, r2)` of the box, or `None` when none can.
    ///
    /// Each end is found by a small best-first search over `(beta2, beta3)`
    /// cells: the cell with the best bound (`x1 + y1` for the upper end) is split
    /// until it is smaller than `eps` or holds everywhere; cells that provably
    /// violate a bound, relation or Eq 7, 8, 10 are dropped. Whatever the search
    /// stops on, the best remaining bound is a valid end, and it converges as
    /// the box shrinks, also when a relation is active.
    fn grid_phi(
        &self,
        r1: (f64, f64),
        r2: (f64, f64),
        b2: (f64, f64),
        b3: (f64, f64),
    ) -> Option<(f64, f64)> {
        let b2 = (b2.0, b2.1.min(FRAC_PI_2));
        let b3 = (b3.0, b3.1.min(FRAC_PI_2));
        match self.cell_of(r1, r2, b2, b3) {
            CellState::Everywhere => return Some((b2.0 + b3.0, b2.1 + b3.1)),
            CellState::Nowhere => return None,
            CellState::Maybe => {}
        }
        // Resolution: the box's own size, as an angle.
        let eps = ((r1.1 - r1.0) / r1.0).max((r2.1 - r2.0) / r2.0).max(1e-10);
        let hi = self.phi_end(r1, r2, b2, b3, true, eps)?;
        let lo = self.phi_end(r1, r2, b2, b3, false, eps)?;
        // For a non-empty set lo <= min <= max <= hi; crossed ends prove it empty.
        (lo <= hi).then_some((lo, hi))
    }

    fn cell_of(&self, r1: (f64, f64), r2: (f64, f64), x: (f64, f64), y: (f64, f64)) -> CellState {
        let (sx0, cx0) = x.0.sin_cos();
        let (sx1, cx1) = x.1.sin_cos();
        let (sy0, cy0) = y.0.sin_cos();
        let (sy1, cy1) = y.1.sin_cos();
        self.cell(
            r1,
            r2,
            x,
            ((sx0, sx1), (cx0, cx1)),
            y,
            ((sy0, sy1), (cy0, cy1)),
        )
    }

    /// The upper (`upper = true`) or lower end of `beta2 + beta3` over the
    /// possibly feasible cells (see [`Solver::grid_phi`]).
    fn phi_end(
        &self,
        r1: (f64, f64),
        r2: (f64, f64),
        b2: (f64, f64),
        b3: (f64, f64),
        upper: bool,
        eps: f64,
    ) -> Option<f64> {
        let key = |x: (f64, f64), y: (f64, f64)| if upper { x.1 + y.1 } else { -(x.0 + y.0) };
        let mut cells: Vec<BetaCell> = vec![(b2, b3, key(b2, b3))];
        for _ in 0..PHI_END_STEPS {
            // The cell with the best bound.
            let (k, _) = cells
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.2.total_cmp(&b.1.2))?;
            let (x, y, bound) = cells.swap_remove(k);
            let st = self.cell_of(r1, r2, x, y);
            if st == CellState::Nowhere {
                continue;
            }
            if st == CellState::Everywhere || (x.1 - x.0).max(y.1 - y.0) < eps {
                return Some(if upper { bound } else { -bound });
            }
            let halves = if x.1 - x.0 >= y.1 - y.0 {
                let m = 0.5 * (x.0 + x.1);
                [((x.0, m), y), ((m, x.1), y)]
            } else {
                let m = 0.5 * (y.0 + y.1);
                [(x, (y.0, m)), (x, (m, y.1))]
            };
            for (cx, cy) in halves {
                cells.push((cx, cy, key(cx, cy)));
            }
        }
        // Budget spent: the best remaining bound is still valid.
        let best = cells.iter().map(|c| c.2).fold(f64::NEG_INFINITY, f64::max);
        best.is_finite().then_some(if upper { best } else { -best })
    }

    /// Whether the constraints can hold somewhere / hold everywhere on a cell
    /// of `(r1, r2, beta2, beta3)`; `beta`s in `[0, 90 deg]` with their sines and
    /// cosines at the ends given (sin increasing, cos decreasing there).
    fn cell(
        &self,
        r1: (f64, f64),
        r2: (f64, f64),
        x: (f64, f64),
        (sx, cx): ((f64, f64), (f64, f64)),
        y: (f64, f64),
        (sy, cy): ((f64, f64), (f64, f64)),
    ) -> CellState {
        let p = self.p;
        let bnd = &p.bounds.h_mm;
        let l1 = p.l1_mm;
        let tol = 1e-9;
        let h = [
            (r1.0 * sx.0, r1.1 * sx.1),
            (r1.0 * cx.1, r1.1 * cx.0),
            (r2.0 * sy.0, r2.1 * sy.1),
            (r2.0 * cy.1, r2.1 * cy.0),
        ];
        // The bounds are already in the beta hulls (and so in the Minkowski
        // range of phi); here they can only rule a cell out, so they do not
        // decide `everywhere`.
        let mut everywhere = true;
        for k in 0..4 {
            if h[k].1 < bnd[k].0 - tol || h[k].0 > bnd[k].1 + tol {
                return CellState::Nowhere;
            }
        }
        for r in &p.relations {
            let (a, b) = (h[r.lhs.index()], h[r.rhs.index()]);
            if a.0 >= b.1 + tol {
                return CellState::Nowhere;
            }
            everywhere &= a.1 < b.0;
        }
        // Eq 7: 2 l1 > h2 + h4.
        if h[1].0 + h[3].0 >= 2.0 * l1 + tol {
            return CellState::Nowhere;
        }
        everywhere &= h[1].1 + h[3].1 < 2.0 * l1;
        // Eq 10: h1 > h2 or h3 > h4.
        if h[0].1 + tol <= h[1].0 && h[2].1 + tol <= h[3].0 {
            return CellState::Nowhere;
        }
        everywhere &= h[0].0 > h[1].1 || h[2].0 > h[3].1;
        // Eq 8: r1^2 + r2^2 + 2 r1 r2 sin(phi) < 4 l1^2, phi = beta2 + beta3 in [0, 180 deg].
        let (s0, s1) = (sx.0 * cy.0 + cx.0 * sy.0, sx.1 * cy.1 + cx.1 * sy.1);
        let smin = s0.min(s1).max(0.0);
        let smax = if x.0 + y.0 <= FRAC_PI_2 && x.1 + y.1 >= FRAC_PI_2 {
            1.0
        } else {
            s0.max(s1)
        };
        if r1.0 * r1.0 + r2.0 * r2.0 + 2.0 * r1.0 * r2.0 * smin >= 4.0 * l1 * l1 + tol {
            return CellState::Nowhere;
        }
        everywhere &= r1.1 * r1.1 + r2.1 * r2.1 + 2.0 * r1.1 * r2.1 * smax < 4.0 * l1 * l1;
        if everywhere {
            CellState::Everywhere
        } else {
            CellState::Maybe
        }
    }

    /// `min over phi in [plo, phi_hi]` of the objective with every `a_i` free in its interval.
    fn relaxed_min(&self, plo: f64, phi_hi: f64) -> f64 {
        let (lo, hi) = (&self.lo_a, &self.hi_a);
        match self.obj {
            Objective::Minimax => {
                let amax_lo = lo.iter().fold(f64::NEG_INFINITY, |m, x| m.max(*x));
                let amin_hi = hi.iter().fold(f64::INFINITY, |m, x| m.min(*x));
                let phi = (-0.5 * (amax_lo + amin_hi)).clamp(plo, phi_hi);
                (amax_lo + phi).max(-(amin_hi + phi)).max(0.0)
            }
            Objective::LeastSquares => {
                let f = |phi: f64| -> f64 {
                    lo.iter()
                        .zip(hi)
                        .map(|(l, h)| {
                            let x = (l + phi).max(0.0) + (-(h + phi)).max(0.0);
                            x * x
                        })
                        .sum()
                };
                let df = |phi: f64| -> f64 {
                    lo.iter()
                        .zip(hi)
                        .map(|(l, h)| (l + phi).max(0.0) - (-(h + phi)).max(0.0))
                        .sum()
                };
                // f is convex: bisect on its (monotone) derivative.
                let (mut a, mut b) = (plo, phi_hi);
                if df(a) >= 0.0 {
                    return f(a);
                }
                if df(b) <= 0.0 {
                    return f(b);
                }
                for _ in 0..60 {
                    let m = 0.5 * (a + b);
                    if df(m) > 0.0 {
                        b = m;
                    } else {
                        a = m;
                    }
                }
                // The minimum lies in [a, b]; a lower bound of f there by convexity:
                // f(a) + f'(a) (b - a) with f'(a) <= 0 is below f on [a, b].
                (f(a) + 2.0 * df(a) * (b - a)).max(0.0)
            }
        }
    }

    /// Tries `(r1, r2)` as an incumbent; returns its objective when feasible.
    fn try_point(&mut self, r1: f64, r2: f64) -> Option<f64> {
        let p = self.p;
        if !(r1 > 0.0 && r2 > 0.0) {
            return None;
        }
        let mut a = core::mem::take(&mut self.buf);
        let ok = residual::a_values(p, r1, r2, &mut a);
        let out = if ok {
            let [c2, c3] = self.betas();
            // Shrunk by the strict margin, so that the clipped phi passes the exact test.
            let m = 1.01 * STRICT_MARGIN_MM;
            let i2 = beta_interval(r1, c2.0 + m, c2.1 - m, c2.2 + m, c2.3 - m);
            let i3 = beta_interval(r2, c3.0 + m, c3.1 - m, c3.2 + m, c3.3 - m);
            let (plo, phi_hi) = (i2.0 + i3.0, i2.1 + i3.1);
            if plo > phi_hi {
                None
            } else {
                let phi0 = residual::best_phi(&a, self.obj).clamp(plo, phi_hi);
                // No feasible phi does better than phi0: skip hopeless points.
                let floor = residual::objective(&a, phi0, self.obj);
                if self.best.is_some_and(|(.., bv)| floor >= bv) {
                    None
                } else {
                    self.best_feasible_phi(&a, r1, r2, phi0, plo, phi_hi)
                        .map(|phi| (phi, residual::objective(&a, phi, self.obj)))
                }
            }
        } else {
            None
        };
        self.buf = a;
        let (phi, v) = out?;
        if self.best.is_none_or(|(.., bv)| v < bv) {
            self.best = Some((r1, r2, phi, v));
        }
        Some(v)
    }

    /// The feasible `phi` in `[plo, phi_hi]` best for the objective, starting from
    /// the unconstrained best `phi0` (already clipped).
    fn best_feasible_phi(
        &self,
        a: &[f64],
        r1: f64,
        r2: f64,
        phi0: f64,
        plo: f64,
        phi_hi: f64,
    ) -> Option<f64> {
        let p = self.p;
        if family::quick_feasible(p, r1, r2, phi0, 1) || family::is_feasible(p, r1, r2, phi0) {
            return Some(phi0);
        }
        // A relation or Eq 7-10 cuts phi0: scan, then refine towards phi0, with
        // the cheap sufficient test (an incumbent need only be feasible).
        const SCAN: usize = 8;
        const POINTS: usize = 9;
        let mut found: Option<(f64, f64)> = None;
        for k in 0..=SCAN {
            let phi = plo + (phi_hi - plo) * k as f64 / SCAN as f64;
            if family::quick_feasible(p, r1, r2, phi, POINTS) {
                let v = residual::objective(a, phi, self.obj);
                if found.is_none_or(|(_, bv)| v < bv) {
                    found = Some((phi, v));
                }
            }
        }
        let (mut good, _) = found?;
        let mut bad = phi0;
        for _ in 0..30 {
            let m = 0.5 * (good + bad);
            if family::quick_feasible(p, r1, r2, m, POINTS) {
                good = m;
            } else {
                bad = m;
            }
        }
        Some(good)
    }
}

/// Runs the branch and bound. `tol` is the gap at which it stops, in the
/// units of `gap_metric`; `start` are points tried first as incumbents.
pub(crate) fn solve(
    p: &Prepared,
    obj: Objective,
    tol: f64,
    max_boxes: usize,
    start: &[(f64, f64)],
) -> BnbOutcome {
    let b = &p.bounds.h_mm;
    let r1 = (b[0].0.hypot(b[1].0), b[0].1.hypot(b[1].1));
    let r2 = (b[2].0.hypot(b[3].0), b[2].1.hypot(b[3].1));
    let mut s = Solver {
        p,
        obj,
        n: p.t.len() as f64,
        buf: Vec::new(),
        lo_a: Vec::new(),
        hi_a: Vec::new(),
        g_rng: Vec::new(),
        pieces: Vec::new(),
        best: None,
    };
    for &(x, y) in start {
        if x >= r1.0 && x <= r1.1 && y >= r2.0 && y <= r2.1 {
            s.try_point(x, y);
        }
    }
    let gap = |s: &Solver, u: f64, l: f64| -> f64 {
        match obj {
            Objective::Minimax => u - l,
            Objective::LeastSquares => (u / s.n).sqrt() - (l.max(0.0) / s.n).sqrt(),
        }
    };
    let mut heap = BinaryHeap::new();
    let mut boxes = 1usize;
    let mut dropped_floor = f64::INFINITY;
    if let Some(lb) = s.lower_bound(r1, r2) {
        heap.push(Cell { r1, r2, lb });
        s.try_point(0.5 * (r1.0 + r1.1), 0.5 * (r2.0 + r2.1));
    }
    let mut closed_floor = f64::INFINITY;
    while let Some(cell) = heap.pop() {
        let floor = cell.lb.min(dropped_floor);
        if let Some((.., u)) = s.best
            && gap(&s, u, floor) <= tol
        {
            closed_floor = floor;
            heap.push(cell);
            break;
        }
        if boxes >= max_boxes {
            heap.push(cell);
            break;
        }
        let (w1, w2) = (cell.r1.1 - cell.r1.0, cell.r2.1 - cell.r2.0);
        if w1.max(w2) < 1e-12 {
            // Too small to split further: keep its bound as part of the floor.
            dropped_floor = dropped_floor.min(cell.lb);
            continue;
        }
        let children = if w1 >= w2 {
            let m = 0.5 * (cell.r1.0 + cell.r1.1);
            [((cell.r1.0, m), cell.r2), ((m, cell.r1.1), cell.r2)]
        } else {
            let m = 0.5 * (cell.r2.0 + cell.r2.1);
            [(cell.r1, (cell.r2.0, m)), (cell.r1, (m, cell.r2.1))]
        };
        for (c1, c2) in children {
            boxes += 1;
            let Some(lb) = s.lower_bound(c1, c2) else {
                continue;
            };
            if s.best.is_none_or(|(.., u)| lb < u) {
                s.try_point(0.5 * (c1.0 + c1.1), 0.5 * (c2.0 + c2.1));
            }
            match s.best {
                Some((.., u)) if gap(&s, u, lb) <= tol => {
                    dropped_floor = dropped_floor.min(lb);
                }
                _ => heap.push(Cell { r1: c1, r2: c2, lb }),
            }
        }
    }
    let heap_floor = heap.peek().map_or(f64::INFINITY, |c| c.lb);
    match s.best {
        Some((r1, r2, phi, value)) => {
            let lower = if closed_floor.is_finite() {
                closed_floor
            } else {
                heap_floor.min(dropped_floor).min(value)
            };
            BnbOutcome::Found(BnbResult {
                r1,
                r2,
                phi,
                value,
                lower: lower.max(0.0),
                boxes,
            })
        }
        None if heap.is_empty() && !dropped_floor.is_finite() => BnbOutcome::Infeasible { boxes },
        None => BnbOutcome::NoneFound { boxes },
    }
}
