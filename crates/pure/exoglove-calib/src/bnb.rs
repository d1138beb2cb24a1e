//! Deterministic global optimisation with a certificate: branch and bound
//! over `(s, q) = (r1 + r2, r1 - r2)`, with `phi` handled in closed form.
//!
//! The residuals are `a_i(r1, r2) + phi`, so for fixed `(r1, r2)` the best
//! `phi` is known exactly (centre of the spread, or minus the mean) and the
//! objective is convex in `phi`. The bounds on `h1..h4` confine `beta2 = atan(h1/h2)`
//! to an interval `I2(r1)` and `beta3` to `I3(r2)`, both with monotone ends, so
//! `phi = beta2 + beta3` lies in `I2(r1) + I3(r2)`.
//!
//! **Why `(s, q)`.** The residuals depend on `(r1, r2)` through
//! `g_i = (s^2 + q^2 - 2 AC_i^2) / (s^2 - q^2)`: fast along `s`, slowly along `q`,
//! so the nearly equally good `(r1, r2)` form a valley along `r1 + r2 = const`.
//! Boxes axis-aligned in `(r1, r2)` must be small in both directions there;
//! boxes in `(s, q)` are split along the side that carries more of the
//! remainder (below) and stay long in `q`. `g_i` is also monotone in `s` and in
//! `|q|`, so its range over a box is exact at the corners. The root box covers
//! the `(r1, r2)` root box; each box works with the `(r1, r2)` ranges of its
//! points inside the root box.
//!
//! On a box:
//! * **Lower bound.** Exact ranges of every `g_i` (corners in `(s, |q|)`, and
//!   corners plus edge stationary points in `(r1, r2)`, intersected), so an
//!   interval for every `a_i`. The range of `phi` comes from the ends of `I2`,
//!   `I3` (exact, from their monotone pieces), narrowed by a search over
//!   `(beta2, beta3)` cells on which relations and Eqs 7, 8, 10 are checked in
//!   interval arithmetic. The minimum over `phi` of the relaxed objective is
//!   exact, a valid but first-order bound. The second-order bound uses the
//!   centred form `a_i = a_i(c) + grad a_i(c) . delta + e_i`, `|e_i| <= w_i`,
//!   with the bound-limited ends of `phi` linearised the same way: for minimax
//!   by LP duality on the affine pieces, for least squares by Lagrangian
//!   duality on the per-residual relaxation `sum dist(0, [L_i - w_i, L_i + w_i])^2`
//!   (valid for any multipliers; they come from a small active-set solve).
//! * **Pruning.** A box is dropped when a posture is out of reach everywhere in
//!   it, when no `(beta2, beta3)` cell can be feasible, or when its bound is
//!   within the tolerance of the incumbent.
//! * **Incumbent.** At the minimiser of the box's affine model (else at the
//!   box centre), the best `phi` for the bounds is taken and checked with the
//!   exact feasible set of the family ([`crate::family`]); if a relation or
//!   Eq 7-10 cuts it, the nearest feasible `phi` is searched, with the exact
//!   test where the sampled one fails (near a pinned family it misses the few
//!   feasible members, and the gap could not close).
//!
//! Boxes are processed best bound first; the certified gap is the incumbent
//! minus the smallest bound left (or dropped within tolerance).
//!
//! todo: where a relation (`h1 < h3`, ...) is active at the optimum, the `phi`
//! enclosure from the cell search is first order, so those joints need many
//! more boxes than bound-only ones (random noisy joints where a bound and a
//! relation pin the family together: up to ~3 000 boxes for least squares,
//! ~1 500 for minimax, against a median of ~100). Linearising the
//! relation-limited end of `phi` like the bound-limited ends
//! (`phi_bounds_linear`) would make it second order too; it needs the active
//! vertex of the `(beta2, beta3)` region with an upper bound valid over the
//! whole box (a Lagrangian one is not, the region being non-convex).
//! Those endgames also cost ~40 us per box (against ~2 us on the paper
//! joints), mostly in the incumbent's `phi` search with the exact
//! feasibility test: one such joint in 1000 noisy ones still runs to the
//! 50 000-box budget (gap 1.2e-5 deg, 2 s).
//! todo: boxes wider than ~1.5 mm in `s` get a zero bound (the remainders
//! exceed the residuals), about half of the boxes on the paper joints. An
//! interval bound on slices of the box along `s` is tighter there but cost
//! more than it saved (tried: 71 -> 57 boxes for MP minimax at 32 slices, +30%
//! instructions); a relaxation exact in the data term (the LP of
//! [`crate::lp`] in `(A, B, C)` with the box as constraints) would be the next
//! thing to try.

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

/// A box of `(s, q) = (r1 + r2, r1 - r2)` with its bound and the side to split.
#[derive(Debug, Clone, Copy)]
struct Cell {
    s: (f64, f64),
    q: (f64, f64),
    lb: f64,
    split_s: bool,
    /// The minimiser of the box's relaxation (least squares), for its children.
    hint: Option<[f64; 3]>,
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
    /// Range of every `g_i` over the whole `(s, q)` box (for the centred form).
    g_rng: Vec<(f64, f64)>,
    pieces: Vec<(f64, f64, f64)>,
    best: Option<(f64, f64, f64, f64)>,
    /// The root ranges of `r1` and `r2` (from the bounds).
    root: ((f64, f64), (f64, f64)),
    /// The minimiser of the last box's affine model, `(delta_s, delta_q)`.
    guess: Option<(f64, f64)>,
    /// Least squares: where to start the relaxation's minimisation on the
    /// next box (the parent's minimiser, `(s, q, phi)`); set to this box's.
    hint: Option<[f64; 3]>,
    /// The cells of the search in [`Solver::phi_end`] (kept for their allocation).
    cells: core::cell::RefCell<Vec<(BetaCell, f64)>>,
}

/// Postures up to which the centred (second-order) bounds are used.
const MAX_CENTRED: usize = 32;

/// Pieces (largest at the box centre) combined in the minimax dual bound.
const TOP_PIECES: usize = 6;

/// A `(beta2, beta3)` cell with the sines and cosines of its ends
/// (`((sin lo, sin hi), (cos lo, cos hi))`), kept so that a split computes one
/// `sin_cos` only.
#[derive(Debug, Clone, Copy)]
struct BetaCell {
    x: (f64, f64),
    tx: ((f64, f64), (f64, f64)),
    y: (f64, f64),
    ty: ((f64, f64), (f64, f64)),
}

impl BetaCell {
    fn new(x: (f64, f64), y: (f64, f64)) -> Self {
        let trig = |a: (f64, f64)| {
            let ((s0, c0), (s1, c1)) = (a.0.sin_cos(), a.1.sin_cos());
            ((s0, s1), (c0, c1))
        };
        BetaCell {
            x,
            tx: trig(x),
            y,
            ty: trig(y),
        }
    }

    /// The `dx` by `dy` cell at the upper (or lower) corner.
    fn corner(&self, upper: bool, dx: f64, dy: f64) -> BetaCell {
        // One new end per side; the other keeps its sine and cosine.
        let side = |a: (f64, f64), ((s0, s1), (c0, c1)): ((f64, f64), (f64, f64)), d: f64| {
            if upper {
                let (sm, cm) = (a.1 - d).sin_cos();
                ((a.1 - d, a.1), ((sm, s1), (cm, c1)))
            } else {
                let (sm, cm) = (a.0 + d).sin_cos();
                ((a.0, a.0 + d), ((s0, sm), (c0, cm)))
            }
        };
        let (x, tx) = side(self.x, self.tx, dx);
        let (y, ty) = side(self.y, self.ty, dy);
        BetaCell { x, tx, y, ty }
    }

    /// The two halves across the longer side.
    fn halves(&self) -> [BetaCell; 2] {
        let split = |a: (f64, f64), ((s0, s1), (c0, c1)): ((f64, f64), (f64, f64))| {
            let m = 0.5 * (a.0 + a.1);
            let (sm, cm) = m.sin_cos();
            [
                ((a.0, m), ((s0, sm), (c0, cm))),
                ((m, a.1), ((sm, s1), (cm, c1))),
            ]
        };
        if self.x.1 - self.x.0 >= self.y.1 - self.y.0 {
            split(self.x, self.tx).map(|(x, tx)| BetaCell { x, tx, ..*self })
        } else {
            split(self.y, self.ty).map(|(y, ty)| BetaCell { y, ty, ..*self })
        }
    }
}

/// An affine bound on a box: value at the centre, gradient (d/dr1, d/dr2), remainder.
type Linear = (f64, f64, f64, f64);

/// The centred form of the `a_i` on a box (see `Solver::centred`), in
/// `delta = (s, q) - centre`.
struct Centred {
    n: usize,
    rows: [[f64; 4]; MAX_CENTRED],
    w: [f64; MAX_CENTRED],
    half: (f64, f64),
    /// The parts of `sum w_i` due to the `s` and the `q` extent of the box.
    share: (f64, f64),
    /// The box centre `(s, q)`.
    centre: (f64, f64),
}

/// What [`Solver::lower_bound`] finds on a box.
struct Bound {
    /// The lower bound.
    lb: f64,
    /// Whether to split along `s` (else `q`).
    split_s: bool,
    /// The minimiser of the box's affine model, `(r1, r2)`: a candidate incumbent.
    guess: Option<(f64, f64)>,
    /// See [`Cell::hint`].
    hint: Option<[f64; 3]>,
}

/// Largest ratio of the sides of a box before the longer one is split whatever the bound says.
const MAX_ASPECT: f64 = 32.0;

/// `x` rounded down / up by a few ulps (the result of one rounded operation lies within).
fn down(x: f64) -> f64 {
    x - x.abs() * 4.0 * f64::EPSILON
}
fn up(x: f64) -> f64 {
    x + x.abs() * 4.0 * f64::EPSILON
}

/// `g = (r1^2 + r2^2 - d) / (2 r1 r2)` in `s = r1 + r2`, `q = r1 - r2`.
fn g_sq(s: f64, q: f64, d: f64) -> f64 {
    (s * s + q * q - 2.0 * d) / (s * s - q * q)
}

/// The range of `|q|` over `[q.0, q.1]`.
fn abs_range(q: (f64, f64)) -> (f64, f64) {
    let lo = if q.0 <= 0.0 && q.1 >= 0.0 {
        0.0
    } else {
        q.0.abs().min(q.1.abs())
    };
    (lo, q.0.abs().max(q.1.abs()))
}

fn ineg(a: (f64, f64)) -> (f64, f64) {
    (-a.1, -a.0)
}

/// The range of `x^2` over `a`.
fn isqr(a: (f64, f64)) -> (f64, f64) {
    let (x, y) = (a.0 * a.0, a.1 * a.1);
    if a.0 <= 0.0 && a.1 >= 0.0 {
        (0.0, x.max(y))
    } else {
        (x.min(y), x.max(y))
    }
}

fn imul(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let c = [a.0 * b.0, a.0 * b.1, a.1 * b.0, a.1 * b.1];
    (
        c.iter().fold(f64::INFINITY, |m, x| m.min(*x)),
        c.iter().fold(f64::NEG_INFINITY, |m, x| m.max(*x)),
    )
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

/// An affine function `[c, a_s, a_q, a_phi]` of `x = (delta_s, delta_q, phi)`.
type Affine = [f64; 4];

fn aff(a: &Affine, x: &[f64; 3]) -> f64 {
    a[0] + a[1] * x[0] + a[2] * x[1] + a[3] * x[2]
}

/// The lower and the upper affine bound of one residual.
type Pieces = [Affine; 2];

/// The relaxation `sum_i max(l_i, 0)^2 + max(-u_i, 0)^2` at `x`.
fn lsq_relaxed(pieces: &[Pieces], x: &[f64; 3]) -> f64 {
    pieces
        .iter()
        .map(|p| {
            let (a, b) = (aff(&p[0], x).max(0.0), (-aff(&p[1], x)).max(0.0));
            a * a + b * b
        })
        .sum()
}

/// The box of `x = (delta_s, delta_q, phi)`.
struct Domain {
    lo: [f64; 3],
    hi: [f64; 3],
}

impl Domain {
    /// A point of the box satisfying `lin`: the `hint` clipped into the box,
    /// else the centre or a corner of `delta` (the first with room, else the
    /// one with the most room), with `phi` the hint's or the mean best of the
    /// pieces, clipped into the allowed range.
    /// `None` when none of those has room (which does not prove that no
    /// point of the box has).
    fn feasible_start(
        &self,
        lin: &[([f64; 3], f64)],
        pieces: &[Pieces],
        hint: Option<[f64; 3]>,
    ) -> Option<[f64; 3]> {
        let mean = -pieces
            .iter()
            .map(|p| 0.5 * (p[0][0] + p[1][0]))
            .sum::<f64>()
            / pieces.len().max(1) as f64;
        let mut best: Option<([f64; 3], f64)> = None;
        let hinted = hint.map(|h| {
            (
                (
                    h[0].clamp(self.lo[0], self.hi[0]),
                    h[1].clamp(self.lo[1], self.hi[1]),
                ),
                h[2],
            )
        });
        let corners = [
            (0.0, 0.0),
            (-1.0, -1.0),
            (-1.0, 1.0),
            (1.0, -1.0),
            (1.0, 1.0),
        ]
        .map(|(fs, fq)| ((fs * self.hi[0], fq * self.hi[1]), mean));
        for (k, ((ds, dq), phi)) in hinted.into_iter().chain(corners).enumerate() {
            // The range of phi allowed at delta.
            let (mut a, mut b) = (self.lo[2], self.hi[2]);
            for (c, rhs) in lin {
                let rest = rhs - c[0] * ds - c[1] * dq;
                if c[2] > 0.0 {
                    b = b.min(rest / c[2]);
                } else if c[2] < 0.0 {
                    a = a.max(rest / c[2]);
                } else if rest < 0.0 {
                    b = f64::NEG_INFINITY;
                }
            }
            if a <= b && best.is_none_or(|(_, room)| b - a > room) {
                best = Some(([ds, dq, phi.clamp(a, b)], b - a));
            }
            // The hint, else the centre, when they have room.
            if best.is_some() && (k == 0 || (k == 1 && hinted.is_some())) {
                break;
            }
        }
        best.map(|(x, _)| x)
    }
}

/// An approximate minimiser of the convex relaxation [`lsq_relaxed`] over the
/// box and `lin`, from the feasible `x0`: Newton steps, each minimising the
/// sum of squares of the pieces active at the current point
/// ([`qp_active_set`]), with a line search on the relaxation itself. Also
/// returns the multipliers of `lin` of the last step that was taken whole.
fn lsq_minimise(
    pieces: &[Pieces],
    bx: &Domain,
    lin: &[([f64; 3], f64)],
    x0: [f64; 3],
) -> ([f64; 3], [f64; 2]) {
    let mut x = x0;
    let mut mu = [0.0; 2];
    let mut fx = lsq_relaxed(pieces, &x);
    let mut work = Working::at(bx, &x);
    let mut rows = [[0.0f64; 4]; 2 * MAX_CENTRED];
    // Which pieces are active (positive lower, negative upper) at x, as bits.
    let pattern = |x: &[f64; 3]| -> u64 {
        let mut bits = 0u64;
        for (i, p) in pieces.iter().enumerate() {
            if aff(&p[0], x) > 0.0 {
                bits |= 1 << (2 * i);
            }
            if aff(&p[1], x) < 0.0 {
                bits |= 2 << (2 * i);
            }
        }
        bits
    };
    for _ in 0..8 {
        if fx <= 0.0 {
            break;
        }
        let mut nr = 0;
        for p in pieces {
            for (k, piece) in p.iter().enumerate() {
                let v = aff(piece, &x);
                if (k == 0 && v > 0.0) || (k == 1 && v < 0.0) {
                    rows[nr] = *piece;
                    nr += 1;
                }
            }
        }
        let before = pattern(&x);
        let Some((xn, lam)) = qp_active_set(&rows[..nr], bx, lin, x, &mut work) else {
            break;
        };
        let fnew = lsq_relaxed(pieces, &xn);
        if fnew <= fx && pattern(&xn) == before {
            // The same pieces are active at xn, where their sum of squares is
            // least: a KKT point of the (convex, C1) relaxation, its minimum.
            return (xn, lam);
        }
        let (xt, ft) = if fnew <= fx {
            mu = lam;
            (xn, fnew)
        } else {
            // Golden-section search on the segment (the relaxation is convex).
            let at = |t: f64| -> [f64; 3] { core::array::from_fn(|d| x[d] + t * (xn[d] - x[d])) };
            let (mut a, mut b) = (0.0, 1.0);
            let r = 0.5 * (5.0f64.sqrt() - 1.0);
            let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
            let (mut fc, mut fd) = (lsq_relaxed(pieces, &at(c)), lsq_relaxed(pieces, &at(d)));
            for _ in 0..30 {
                if fc <= fd {
                    b = d;
                    d = c;
                    fd = fc;
                    c = b - r * (b - a);
                    fc = lsq_relaxed(pieces, &at(c));
                } else {
                    a = c;
                    c = d;
                    fc = fd;
                    d = a + r * (b - a);
                    fd = lsq_relaxed(pieces, &at(d));
                }
            }
            let xt = at(0.5 * (a + b));
            work = Working::at(bx, &xt);
            (xt, lsq_relaxed(pieces, &xt))
        };
        let done = ft >= fx * (1.0 - 1e-12);
        if ft < fx {
            x = xt;
            fx = ft;
        }
        if done {
            break;
        }
    }
    (x, mu)
}

/// A lower bound of the minimum of [`lsq_relaxed`] over the box and `lin`,
/// by Lagrangian duality, with multipliers read off the point `x`.
///
/// The relaxation is `min sum_i p_i^2 + m_i^2` over `p_i >= 0`, `m_i >= 0`,
/// `p_i >= l_ik(x)`, `m_i >= -u_ik(x)`, `x` in the box and `a_j . x <= b_j`.
/// For multipliers `rho_i, sigma_i, mu_j >= 0`, minimising the Lagrangian
/// over `p, m` and over the box (kept as a domain) gives
/// `-sum (rho_i^2 + sigma_i^2) / 4 + Lin`, with `Lin` the minimum over the box
/// of an affine function: a valid bound for any multipliers. They are set as
/// at a minimiser (`rho_i = 2 max(l_i, 0)`, `sigma_i = 2 max(-u_i, 0)`, `mu`
/// from the KKT system of the last Newton step), `mu` is then improved
/// coordinate-wise (the bound is concave and piecewise linear in each
/// `mu_j`), and the common scale of all multipliers is optimal in closed
/// form: `Lin^2 / (4 Q)`.
fn lsq_dual(
    pieces: &[Pieces],
    bx: &Domain,
    lin: &[([f64; 3], f64)],
    x: &[f64; 3],
    mu0: [f64; 2],
) -> f64 {
    // sum rho_i l_i - sum sigma_i u_i as one affine function, with the sum of
    // the absolute values of its terms (for the rounding allowance).
    let mut t = [0.0f64; 4];
    let mut mag = [0.0f64; 4];
    let mut quad = 0.0;
    for p in pieces {
        let (l, u) = (aff(&p[0], x), aff(&p[1], x));
        if l > 0.0 {
            let rho = 2.0 * l;
            quad += 0.25 * rho * rho;
            for d in 0..4 {
                t[d] += rho * p[0][d];
                mag[d] += (rho * p[0][d]).abs();
            }
        }
        if u < 0.0 {
            let sigma = -2.0 * u;
            quad += 0.25 * sigma * sigma;
            for d in 0..4 {
                t[d] -= sigma * p[1][d];
                mag[d] += (sigma * p[1][d]).abs();
            }
        }
    }
    if quad <= 0.0 {
        return 0.0;
    }
    // Lin(mu): the minimum over the box of t + sum mu_j (a_j . x - b_j).
    let lin_value = |mu: &[f64; 2]| -> f64 {
        let mut c = t;
        for (j, (a, b)) in lin.iter().enumerate() {
            c[0] -= mu[j] * b;
            for d in 0..3 {
                c[d + 1] += mu[j] * a[d];
            }
        }
        let mut v = c[0];
        for d in 0..3 {
            v += (c[d + 1] * bx.lo[d]).min(c[d + 1] * bx.hi[d]);
        }
        v
    };
    let mut mu = [mu0[0].max(0.0), mu0[1].max(0.0)];
    for _ in 0..2 {
        for j in 0..lin.len() {
            // Kinks of Lin in mu_j: where a coefficient of x changes sign.
            let mut best = (lin_value(&mu), mu[j]);
            let base = {
                let mut m = mu;
                m[j] = 0.0;
                m
            };
            let mut c = t;
            for (k, (a, _)) in lin.iter().enumerate() {
                for d in 0..3 {
                    c[d + 1] += base[k] * a[d];
                }
            }
            for d in 0..3 {
                let a = lin[j].0[d];
                if a != 0.0 {
                    let m = -c[d + 1] / a;
                    if m > 0.0 && m.is_finite() {
                        let mut trial = base;
                        trial[j] = m;
                        let v = lin_value(&trial);
                        if v > best.0 {
                            best = (v, m);
                        }
                    }
                }
            }
            let mut trial = base;
            trial[j] = 0.0;
            let v = lin_value(&trial);
            if v > best.0 {
                best = (v, 0.0);
            }
            mu[j] = best.1;
        }
    }
    let value = lin_value(&mu);
    // Rounding allowance: the terms summed, times a few ulps.
    let mut size = mag[0];
    for d in 0..3 {
        size += mag[d + 1] * bx.lo[d].abs().max(bx.hi[d].abs());
    }
    for (j, (a, b)) in lin.iter().enumerate() {
        size += mu[j]
            * (b.abs()
                + (0..3)
                    .map(|d| a[d].abs() * bx.lo[d].abs().max(bx.hi[d].abs()))
                    .sum::<f64>());
    }
    let value = value - 1e-14 * size;
    if value <= 0.0 {
        return 0.0;
    }
    value * value / (4.0 * quad) * (1.0 - 1e-9)
}

/// The working set of [`qp_active_set`]: each coordinate free (0) or fixed at
/// its lower (-1) or upper (1) end, and which of `lin` hold with equality.
#[derive(Debug, Clone, Copy)]
struct Working {
    at: [i8; 3],
    on: [bool; 2],
}

impl Working {
    /// The coordinates of `x` sitting exactly on an end of the box.
    fn at(bx: &Domain, x: &[f64; 3]) -> Working {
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
}

/// Approximately minimises `sum_k (r_k . (1, x))^2` over the box and
/// `{x : a_j . x <= b_j}` from a feasible `x0`: a primal active-set method
/// (coordinates on an end of the box are fixed, active rows of `lin` enter
/// the KKT system), started from the working set `work` and leaving the final
/// one there, with a tiny Tikhonov term towards `x0` so that every system is
/// regular. `None` if a system is singular all the same. Also returns the
/// KKT multipliers of `lin` (`grad q + sum mu_j a_j + box terms = 0`) where it
/// stops. The result need only be good: [`lsq_dual`] certifies whatever it gets.
fn qp_active_set(
    rows: &[[f64; 4]],
    bx: &Domain,
    lin: &[([f64; 3], f64)],
    x0: [f64; 3],
    work: &mut Working,
) -> Option<([f64; 3], [f64; 2])> {
    // q(x) = x' H x + 2 g' x + const.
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
    let mut x = x0;
    for ((xd, at), (lo, hi)) in x.iter_mut().zip(work.at).zip(bx.lo.iter().zip(&bx.hi)) {
        match at {
            -1 => *xd = *lo,
            1 => *xd = *hi,
            _ => {}
        }
    }
    for _ in 0..32 {
        // Half the gradient of q.
        let grad: [f64; 3] =
            core::array::from_fn(|a| g[a] + (0..3).map(|b| h[a][b] * x[b]).sum::<f64>());
        let mut free = [0usize; 3];
        let mut nf = 0;
        for d in 0..3 {
            if work.at[d] == 0 {
                free[nf] = d;
                nf += 1;
            }
        }
        let mut on = [0usize; 2];
        let mut ng = 0;
        for j in 0..lin.len() {
            if work.on[j] {
                on[ng] = j;
                ng += 1;
            }
        }
        // [H_ff A_f'; A_f 0] [p_f; nu] = [-grad_f; 0]
        let n = nf + ng;
        let mut m = [[0.0f64; 7]; 6];
        for (i, &a) in free[..nf].iter().enumerate() {
            for (k, &b) in free[..nf].iter().enumerate() {
                m[i][k] = h[a][b];
            }
            for (k, &j) in on[..ng].iter().enumerate() {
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
        for (i, &a) in free[..nf].iter().enumerate() {
            p[a] = sol[i];
        }
        if (0..3).all(|d| p[d].abs() <= 1e-12 * (bx.hi[d] - bx.lo[d]) + 1e-300) {
            // Stationary on the working set: multipliers (halved) of the rows
            // of lin and of the fixed coordinates; release the most negative.
            let mut nu = [0.0f64; 2];
            for (k, &j) in on[..ng].iter().enumerate() {
                nu[j] = sol[nf + k];
            }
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
            for &j in &on[..ng] {
                if worst.is_none_or(|(w, ..)| nu[j] < w) {
                    worst = Some((nu[j], j, true));
                }
            }
            match worst {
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
        // The longest step towards x + p that stays feasible.
        let mut step = 1.0;
        let mut block: Option<(usize, i8, bool)> = None;
        for &d in &free[..nf] {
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

    /// The `(r1, r2)` ranges of the points of an `(s, q)` box that lie in the
    /// root box (rounded outwards), or `None` when there are none.
    fn r_ranges(&self, s: (f64, f64), q: (f64, f64)) -> Option<((f64, f64), (f64, f64))> {
        let (a, b) = self.root;
        let r1 = (
            down(0.5 * (s.0 + q.0)).max(a.0),
            up(0.5 * (s.1 + q.1)).min(a.1),
        );
        let r2 = (
            down(0.5 * (s.0 - q.1)).max(b.0),
            up(0.5 * (s.1 - q.0)).min(b.1),
        );
        (r1.0 <= r1.1 && r2.0 <= r2.1).then_some((r1, r2))
    }

    /// The lower bound of the objective on an `(s, q)` box and whether to
    /// split it along `s`, or `None` if it is infeasible.
    fn lower_bound(
        &mut self,
        s: (f64, f64),
        q: (f64, f64),
        hint: Option<[f64; 3]>,
    ) -> Option<Bound> {
        let p = self.p;
        self.guess = None;
        self.hint = hint;
        let (r1, r2) = self.r_ranges(s, q)?;
        self.lo_a.clear();
        self.hi_a.clear();
        self.g_rng.clear();
        // g is increasing in s and in |q| (dg/d(s^2) = 2 (d - q^2) / D^2 and
        // dg/d(q^2) = 2 (s^2 - d) / D^2 with D = s^2 - q^2, each of one sign
        // along an edge, and no interior stationary point): over the box its
        // range is at the corners, as long as s > |q| on the whole box.
        let (qa, qb) = abs_range(q);
        let whole = s.0 > qb * (1.0 + 1e-9);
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
            let sq = if whole {
                let c = [
                    g_sq(s.0, qa, *d),
                    g_sq(s.0, qb, *d),
                    g_sq(s.1, qa, *d),
                    g_sq(s.1, qb, *d),
                ];
                (
                    c.iter().fold(f64::INFINITY, |m, x| m.min(*x)),
                    c.iter().fold(f64::NEG_INFINITY, |m, x| m.max(*x)),
                )
            } else {
                (f64::NEG_INFINITY, f64::INFINITY)
            };
            // Both enclose g over the points of the box inside the root box.
            let (gmin, gmax) = (gmin.max(sq.0), gmax.min(sq.1));
            let slack = 1e-12;
            if gmin > 1.0 + slack || gmax < -1.0 - slack || gmin > gmax + slack {
                return None;
            }
            self.lo_a.push(gmax.min(1.0).acos() - PI - t - slack);
            self.hi_a.push(gmin.max(-1.0).acos() - PI - t + slack);
            self.g_rng.push(sq);
        }
        let [c2, c3] = self.betas();
        let b2 = beta_hull(r1.0, r1.1, c2.0, c2.1, c2.2, c2.3);
        let b3 = beta_hull(r2.0, r2.1, c3.0, c3.1, c3.2, c3.3);
        if b2.0 > b2.1 || b3.0 > b3.1 {
            return None;
        }
        let (plo, phi_hi) = self.grid_phi(r1, r2, b2, b3)?;
        let lb = self.relaxed_min(plo, phi_hi);
        let (ws, wq) = (s.1 - s.0, q.1 - q.0);
        let Some(c) = self.centred(s, q) else {
            return Some(Bound {
                lb,
                split_s: ws >= wq,
                guess: None,
                hint: None,
            });
        };
        let split_s = if ws > MAX_ASPECT * wq {
            true
        } else if wq > MAX_ASPECT * ws {
            false
        } else {
            c.share.0 >= c.share.1
        };
        let lin = self.phi_bounds_linear(s, q, r1, r2);
        let lb = match self.obj {
            Objective::LeastSquares => lb.max(self.centred_lsq(&c, plo, phi_hi, lin)),
            Objective::Minimax => lb.max(self.centred_minimax(&c, plo, phi_hi, lin)),
        };
        let (cs, cq) = (0.5 * (s.0 + s.1), 0.5 * (q.0 + q.1));
        let guess = self.guess.map(|(ds, dq)| {
            let (x, y) = (cs + ds, cq + dq);
            (0.5 * (x + y), 0.5 * (x - y))
        });
        Some(Bound {
            lb,
            split_s,
            guess,
            hint: self.hint,
        })
    }

    /// Centred form of every `a_i` on an `(s, q)` box: `c` the box centre,
    /// `a_i = a_i(c) + grad a_i(c) . delta + e_i` with `e_i` in an interval
    /// that is second order in the box size, the intersection of
    /// * the mean-value one, `|e_i| <= |[D_i] - grad a_i(c)| . |delta|` with
    ///   `[D_i]` an enclosure of the gradient over the box, and
    /// * the Lagrange one, `e_i = delta' H(xi) delta / 2` with `H` in an
    ///   enclosure `[H_i]` of the Hessian over the box (about four times
    ///   narrower, and of one sign where every `H` of it is semi-definite).
    ///
    /// Rows are `[a_i(c) + mid e_i, da/ds, da/dq, 1]` and `w_i` the half-width of
    /// the interval of `e_i`. `None` near the reach limit, where the gradient
    /// is unbounded.
    ///
    /// In `(s, q)`, `da/ds = -k 4 s (d - q^2) / D^2` and `da/dq = -k 4 q (s^2 - d) / D^2`
    /// (`k = 1 / sqrt(1 - g^2)`, `D = s^2 - q^2`): each factor is monotone in
    /// `s` and in `q`, so its range over the box is exact at the corners.
    /// The residuals change fast along `s` and slowly along `q` (the valley of
    /// nearly equally good `(r1, r2)` runs along `r1 + r2 = const`), so boxes
    /// long in `q` still have small remainders.
    fn centred(&self, s: (f64, f64), q: (f64, f64)) -> Option<Centred> {
        let p = self.p;
        let n = p.t.len();
        if n > MAX_CENTRED {
            return None;
        }
        let (qa, qb) = abs_range(q);
        if s.0 <= qb * (1.0 + 1e-9) || s.0.is_nan() {
            return None;
        }
        let (cs, cq) = (0.5 * (s.0 + s.1), 0.5 * (q.0 + q.1));
        let (hs, hq) = (0.5 * (s.1 - s.0), 0.5 * (q.1 - q.0));
        let mut out = Centred {
            n,
            rows: [[0.0; 4]; MAX_CENTRED],
            w: [0.0; MAX_CENTRED],
            half: (hs, hq),
            share: (0.0, 0.0),
            centre: (cs, cq),
        };
        let sq2 = |x: f64, y: f64| {
            let den = x * x - y * y;
            den * den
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
            // dg/ds = 4 (d - q^2) * s / D^2: s / D^2 decreases in s, increases in q^2.
            let f1 = (d - qb * qb, d - qa * qa);
            let f2 = (s.1 / sq2(s.1, qa), s.0 / sq2(s.0, qb));
            let gs = imul(f1, f2);
            // dg/dq = 4 (s^2 - d) * q / D^2: q / D^2 increases in q; |.| decreases in s.
            let f3 = (s.0 * s.0 - d, s.1 * s.1 - d);
            let f4 = (
                q.0 / sq2(if q.0 >= 0.0 { s.1 } else { s.0 }, q.0),
                q.1 / sq2(if q.1 >= 0.0 { s.0 } else { s.1 }, q.1),
            );
            let gq = imul(f3, f4);
            let da_s = ineg(imul(k, (4.0 * gs.0, 4.0 * gs.1)));
            let da_q = ineg(imul(k, (4.0 * gq.0, 4.0 * gq.1)));
            // Values at the centre.
            let g = g_sq(cs, cq, d);
            if g.abs() >= 1.0 {
                return None;
            }
            let kc = 1.0 / (1.0 - g * g).sqrt();
            let den = sq2(cs, cq);
            let d_s = -kc * 4.0 * cs * (d - cq * cq) / den;
            let d_q = -kc * 4.0 * cq * (cs * cs - d) / den;
            // Mean-value remainder: |e| <= |[D] - grad(c)| . |delta|.
            let w_s = (da_s.1 - d_s).max(d_s - da_s.0).max(0.0) * hs;
            let w_q = (da_q.1 - d_q).max(d_q - da_q.0).max(0.0) * hq;
            let w_mv = (w_s + w_q) * (1.0 + 1e-9) + 1e-15;
            // Lagrange remainder: e = delta' H(xi) delta / 2 for some xi in the
            // box, with H = -k H_g - k^3 g grad g grad g' (k' = g k^3).
            let (s0, s1, qa2, qb2) = (s.0 * s.0, s.1 * s.1, qa * qa, qb * qb);
            let cube = |x: f64| x * x * x;
            // g_ss = -4 (d - q^2) (3 s^2 + q^2) / D^3, the last factor decreasing
            // in s^2 and increasing in q^2.
            let g_ss = ineg(imul(
                (4.0 * f1.0, 4.0 * f1.1),
                (
                    (3.0 * s1 + qa2) / cube(s1 - qa2),
                    (3.0 * s0 + qb2) / cube(s0 - qb2),
                ),
            ));
            // g_qq = 4 (s^2 - d) (s^2 + 3 q^2) / D^3, likewise.
            let g_qq = imul(
                (4.0 * f3.0, 4.0 * f3.1),
                (
                    (s1 + 3.0 * qa2) / cube(s1 - qa2),
                    (s0 + 3.0 * qb2) / cube(s0 - qb2),
                ),
            );
            // g_sq = -8 g s q / D^2.
            let g_sq = ineg(imul((8.0 * gmin, 8.0 * gmax), imul(s, f4)));
            let gs4 = (4.0 * gs.0, 4.0 * gs.1);
            let gq4 = (4.0 * gq.0, 4.0 * gq.1);
            // k^3 g = g / (1 - g^2)^1.5 is increasing in g.
            let m3 = |x: f64| {
                let u = 1.0 - x * x;
                x / (u * u.sqrt())
            };
            let m = (m3(gmin), m3(gmax));
            let hess = |gxy: (f64, f64), gxgy: (f64, f64)| {
                let (a, b) = (imul(k, gxy), imul(m, gxgy));
                (-a.1 - b.1, -a.0 - b.0)
            };
            let h_ss = hess(g_ss, isqr(gs4));
            let h_qq = hess(g_qq, isqr(gq4));
            let h_sq = hess(g_sq, imul(gs4, gq4));
            let m_sq = h_sq.0.abs().max(h_sq.1.abs());
            let cross = m_sq * hs * hq;
            let mut e_lo = 0.5 * (h_ss.0.min(0.0) * hs * hs + h_qq.0.min(0.0) * hq * hq) - cross;
            let mut e_hi = 0.5 * (h_ss.1.max(0.0) * hs * hs + h_qq.1.max(0.0) * hq * hq) + cross;
            // Every H of the box semi-definite: e has one sign.
            if h_ss.0 >= 0.0 && h_qq.0 >= 0.0 && h_ss.0 * h_qq.0 >= m_sq * m_sq {
                e_lo = 0.0;
            }
            if h_ss.1 <= 0.0 && h_qq.1 <= 0.0 && h_ss.1 * h_qq.1 >= m_sq * m_sq {
                e_hi = 0.0;
            }
            let (lo, hi) = if (e_lo - e_hi).is_finite() {
                (
                    (e_lo * (1.0 + 1e-9) - 1e-15).max(-w_mv),
                    (e_hi * (1.0 + 1e-9) + 1e-15).min(w_mv),
                )
            } else {
                (-w_mv, w_mv)
            };
            let a_c = g.acos() - PI - t;
            // e in [lo, hi]: centre the row on it (the sum rounds by an ulp of a_c).
            out.w[i] = 0.5 * (hi - lo) * (1.0 + 1e-9) + 2.0 * f64::EPSILON * (a_c.abs() + 1.0);
            out.rows[i] = [a_c + 0.5 * (lo + hi), d_s, d_q, 1.0];
            let (ms, mq) = if hi - lo < 2.0 * w_mv {
                (
                    0.5 * h_ss.0.abs().max(h_ss.1.abs()) * hs * hs + cross,
                    0.5 * h_qq.0.abs().max(h_qq.1.abs()) * hq * hq + cross,
                )
            } else {
                (w_s, w_q)
            };
            out.share.0 += ms;
            out.share.1 += mq;
        }
        Some(out)
    }

    /// A second-order lower bound of the least-squares objective on a box.
    ///
    /// In `x = (delta_s, delta_q, phi)` every residual `e_i = a_i + phi` lies
    /// in `[l_i(x), u_i(x)] = [L_i - w_i, L_i + w_i]` (the centred form), so
    /// `e_i^2 >= max(l_i, 0)^2 + max(-u_i, 0)^2`. The minimum of that convex
    /// relaxation over the box and the linearised bounds of `phi` is bounded
    /// below by Lagrangian duality ([`lsq_dual`]), with multipliers from an
    /// approximate minimiser found by a few Newton steps on the active pieces
    /// ([`qp_active_set`]). Whatever the accuracy of that minimiser, the dual
    /// value is a valid bound. (Much tighter than `(sqrt(G) - |w|)^2` with `G`
    /// the minimum of `sum L_i^2`: each remainder only relaxes its own residual.)
    fn centred_lsq(
        &mut self,
        c: &Centred,
        plo: f64,
        phi_hi: f64,
        (lo_lin, hi_lin): (Option<Linear>, Option<Linear>),
    ) -> f64 {
        let n = c.n;
        let (hs, hq) = c.half;
        let bx = Domain {
            lo: [-hs, -hq, plo],
            hi: [hs, hq, phi_hi],
        };
        let mut pieces = [[[0.0f64; 4]; 2]; MAX_CENTRED];
        for ((p, r), w) in pieces.iter_mut().zip(&c.rows).zip(&c.w).take(n) {
            *p = [[r[0] - w, r[1], r[2], 1.0], [r[0] + w, r[1], r[2], 1.0]];
        }
        let pieces = &pieces[..n];
        // Linear constraints a . x <= b.
        let mut lin = [([0.0f64; 3], 0.0f64); 2];
        let mut nl = 0;
        if let Some((v, g1, g2, w)) = lo_lin {
            // phi >= v - w + g . delta
            lin[nl] = ([g1, g2, -1.0], w - v);
            nl += 1;
        }
        if let Some((v, g1, g2, w)) = hi_lin {
            // phi <= v + w + g . delta
            lin[nl] = ([-g1, -g2, 1.0], v + w);
            nl += 1;
        }
        let lin = &lin[..nl];
        let (cs, cq) = c.centre;
        let hint = self.hint.map(|h| [h[0] - cs, h[1] - cq, h[2]]);
        let Some(x0) = bx.feasible_start(lin, pieces, hint) else {
            // None found (which proves nothing): no bound from this part.
            return 0.0;
        };
        let (x, mu) = lsq_minimise(pieces, &bx, lin, x0);
        self.guess = Some((x[0], x[1]));
        self.hint = Some([cs + x[0], cq + x[1], x[2]]);
        lsq_dual(pieces, &bx, lin, &x, mu)
    }

    /// A second-order lower bound of `E_max` on a box. For every `r` the best
    /// `phi` in `[Plo(r), Phi(r)]` gives `max((max a - min a)/2, max a + Plo, -min a - Phi)`;
    /// with the centred form each of the pieces `(a_i - a_j)/2`, `a_i + Plo`,
    /// `-a_i - Phi` is bounded below by an affine function of `delta = (s, q) - c`
    /// minus its remainder (`Plo`, `Phi` both as box constants and, where the
    /// bound functions are smooth, linearised). The minimum over the box of the
    /// maximum of affine functions `f_k` is bounded below by LP duality: for any
    /// weights `lambda >= 0` summing to 1, `sum lambda_k f_k(0) - sum_d |sum lambda_k grad f_k|_d h_d`.
    /// Weights are tried on the single pieces, pairs and triples of the pieces
    /// largest at the centre; each gives a valid bound and the best is kept
    /// (less a rounding allowance). Where the three pieces of the best triple
    /// meet is the affine model's minimiser, a candidate incumbent.
    fn centred_minimax(
        &mut self,
        c: &Centred,
        plo: f64,
        phi_hi: f64,
        (lo_lin, hi_lin): (Option<Linear>, Option<Linear>),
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
        let mut vertex = None;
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
                            let v = dual(&[(k, lam[0]), (l, lam[1]), (m, lam[2])]);
                            if v > best {
                                best = v;
                                vertex = Some((k, l, m));
                            }
                        }
                    }
                }
            }
        }
        // Where the three pieces of the best dual meet: the minimiser of the
        // affine model, a candidate incumbent.
        self.guess = vertex.and_then(|(k, l, m)| {
            let (a1, a2, b1) = (f[k].1 - f[l].1, f[k].2 - f[l].2, f[l].0 - f[k].0);
            let (c1, c2, e1) = (f[k].1 - f[m].1, f[k].2 - f[m].2, f[m].0 - f[k].0);
            let det = a1 * c2 - a2 * c1;
            (det.abs() > 1e-300).then(|| {
                (
                    ((b1 * c2 - a2 * e1) / det).clamp(-h1, h1),
                    ((a1 * e1 - b1 * c1) / det).clamp(-h2, h2),
                )
            })
        });
        self.pieces = f;
        // The pieces are sums of a few terms below 2 pi: a few ulps each.
        (best.max(0.0) * (1.0 - 1e-9) - 1e-14).max(0.0)
    }

    /// `Plo(r) = lo2(r1) + lo3(r2)` bounded below and `Phi(r) = hi2(r1) + hi3(r2)`
    /// bounded above by affine functions of `delta = (s, q) - centre` plus/minus
    /// a remainder, on the branch of each `max`/`min` largest/smallest at the
    /// centre (a max is above each of its branches, a min below). `r1`, `r2`
    /// are the ranges of the box's points in the root box. `None` where a
    /// branch is singular or clamped on the box.
    fn phi_bounds_linear(
        &self,
        s: (f64, f64),
        q: (f64, f64),
        r1: (f64, f64),
        r2: (f64, f64),
    ) -> (Option<Linear>, Option<Linear>) {
        let [c2, c3] = self.betas();
        let (cs, cq) = (0.5 * (s.0 + s.1), 0.5 * (q.0 + q.1));
        let (k1, k2) = (0.5 * (cs + cq), 0.5 * (cs - cq));
        // (value at c, derivative at c, remainder over r in `ri`) of asin(x/r) or acos(x/r):
        // f(r) - f(c) - f'(c) (r - c) = (f'(xi) - f'(c)) (r - c) with xi in hull(ri, c).
        let branch = |asin: bool, x: f64, c: f64, ri: (f64, f64)| -> Option<(f64, f64, f64)> {
            let j = (ri.0.min(c), ri.1.max(c));
            if !(j.0 > x * (1.0 + 1e-9) && x > 0.0) {
                return None;
            }
            let der = |rr: f64| x / (rr * (rr * rr - x * x).sqrt());
            // |derivative| is decreasing in r: range [der(j.1), der(j.0)].
            let (dl, dh, dc) = (der(j.1), der(j.0), der(c));
            let ext = (ri.1 - c).max(c - ri.0).max(0.0);
            let w = (dh - dc).max(dc - dl) * ext * (1.0 + 1e-9) + 1e-15;
            Some(if asin {
                ((x / c).asin(), -dc, w)
            } else {
                ((x / c).acos(), dc, w)
            })
        };
        let pick = |lower: bool, (ls, hs, lc, hc): (f64, f64, f64, f64), c: f64, ri: (f64, f64)| {
            // lower end: max(asin(ls/r), acos(hc/r)); upper end: min(asin(hs/r), acos(lc/r)).
            let (a, b) = if lower {
                (branch(true, ls, c, ri), branch(false, hc, c, ri))
            } else {
                (branch(true, hs, c, ri), branch(false, lc, c, ri))
            };
            match (a, b) {
                (Some(x), Some(y)) => Some(if (x.0 >= y.0) == lower { x } else { y }),
                (x, y) => x.or(y),
            }
        };
        // r1 - k1 = (ds + dq) / 2, r2 - k2 = (ds - dq) / 2.
        let combine = |x: Option<(f64, f64, f64)>, y: Option<(f64, f64, f64)>| {
            let (x, y) = (x?, y?);
            Some((x.0 + y.0, 0.5 * (x.1 + y.1), 0.5 * (x.1 - y.1), x.2 + y.2))
        };
        (
            combine(pick(true, c2, k1, r1), pick(true, c3, k2, r2)),
            combine(pick(false, c2, k1, r1), pick(false, c3, k2, r2)),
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
        let root = BetaCell::new(b2, b3);
        match self.cell_at(r1, r2, &root) {
            CellState::Everywhere => return Some((b2.0 + b3.0, b2.1 + b3.1)),
            CellState::Nowhere => return None,
            CellState::Maybe => {}
        }
        // Resolution: the box's own size, as an angle.
        let eps = ((r1.1 - r1.0) / r1.0).max((r2.1 - r2.0) / r2.0).max(1e-10);
        let hi = self.phi_end(r1, r2, root, true, eps)?;
        let lo = self.phi_end(r1, r2, root, false, eps)?;
        // For a non-empty set lo <= min <= max <= hi; crossed ends prove it empty.
        (lo <= hi).then_some((lo, hi))
    }

    fn cell_at(&self, r1: (f64, f64), r2: (f64, f64), c: &BetaCell) -> CellState {
        self.cell(r1, r2, c.x, c.tx, c.y, c.ty)
    }

    /// The upper (`upper = true`) or lower end of `beta2 + beta3` over the
    /// possibly feasible cells (see [`Solver::grid_phi`]).
    fn phi_end(
        &self,
        r1: (f64, f64),
        r2: (f64, f64),
        root: BetaCell,
        upper: bool,
        eps: f64,
    ) -> Option<f64> {
        let key = |c: &BetaCell| {
            if upper {
                c.x.1 + c.y.1
            } else {
                -(c.x.0 + c.y.0)
            }
        };
        // The search below returns the corner of the hull (its best bound)
        // when the cells at that corner are not excluded, which the tests
        // decide monotonically (a cell inside one not excluded is not
        // excluded): try a corner cell below the resolution first.
        let (dx, dy) = (
            (0.5 * eps).min(root.x.1 - root.x.0),
            (0.5 * eps).min(root.y.1 - root.y.0),
        );
        let corner = root.corner(upper, dx, dy);
        if self.cell_at(r1, r2, &corner) != CellState::Nowhere {
            let b = key(&root);
            return Some(if upper { b } else { -b });
        }
        let mut cells = core::mem::take(&mut *self.cells.borrow_mut());
        cells.clear();
        cells.push((root, key(&root)));
        let mut end = None;
        for _ in 0..PHI_END_STEPS {
            // The cell with the best bound.
            let Some((k, _)) = cells
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.1.total_cmp(&b.1.1))
            else {
                break;
            };
            let (c, bound) = cells.swap_remove(k);
            let st = self.cell_at(r1, r2, &c);
            if st == CellState::Nowhere {
                continue;
            }
            if st == CellState::Everywhere || (c.x.1 - c.x.0).max(c.y.1 - c.y.0) < eps {
                end = Some(bound);
                break;
            }
            for half in c.halves() {
                cells.push((half, key(&half)));
            }
        }
        // Budget spent: the best remaining bound is still valid.
        let end = end.or_else(|| {
            let best = cells.iter().map(|c| c.1).fold(f64::NEG_INFINITY, f64::max);
            best.is_finite().then_some(best)
        });
        *self.cells.borrow_mut() = cells;
        end.map(|b| if upper { b } else { -b })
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
                // f is convex and df piecewise linear, with kinks where some
                // l + phi or h + phi crosses 0: find the kinks around its zero,
                // where it is linear.
                let (mut a, mut b) = (plo, phi_hi);
                let (mut da, mut db) = (df(a), df(b));
                if da >= 0.0 {
                    return f(a) * (1.0 - 1e-12);
                }
                if db <= 0.0 {
                    return f(b) * (1.0 - 1e-12);
                }
                for k in lo.iter().chain(hi) {
                    let x = -k;
                    if x > a && x < b {
                        let dx = df(x);
                        if dx <= 0.0 {
                            (a, da) = (x, dx);
                        } else {
                            (b, db) = (x, dx);
                        }
                    }
                }
                // f is exact at any phi; at the rounded zero of df it exceeds
                // the minimum by O(ulp^2), far below the allowance.
                let phi = (a - da * (b - a) / (db - da)).clamp(a, b);
                (f(phi) * (1.0 - 1e-12) - 1e-28).max(0.0)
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
        // the cheap sufficient test, else the exact one (where the family is
        // nearly pinned, the sampled members miss the few feasible ones).
        const SCAN: usize = 8;
        const POINTS: usize = 9;
        let ok = |phi: f64| {
            family::quick_feasible(p, r1, r2, phi, POINTS) || family::is_feasible(p, r1, r2, phi)
        };
        let mut found: Option<(f64, f64)> = None;
        for k in 0..=SCAN {
            let phi = plo + (phi_hi - plo) * k as f64 / SCAN as f64;
            if ok(phi) {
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
            if ok(m) {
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
        root: (r1, r2),
        guess: None,
        hint: None,
        cells: Default::default(),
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
    // The centre of an (s, q) box, tried as an incumbent when it lies in the root box.
    let centre = |s: &mut Solver, bs: (f64, f64), bq: (f64, f64)| {
        let (cs, cq) = (0.5 * (bs.0 + bs.1), 0.5 * (bq.0 + bq.1));
        let (x, y) = (0.5 * (cs + cq), 0.5 * (cs - cq));
        if x >= r1.0 && x <= r1.1 && y >= r2.0 && y <= r2.1 {
            s.try_point(x, y);
        }
    };
    // Every (r1, r2) of the root box has (r1 + r2, r1 - r2) in this box.
    let root_s = (down(r1.0 + r2.0), up(r1.1 + r2.1));
    let root_q = (down(r1.0 - r2.1), up(r1.1 - r2.0));
    let mut heap = BinaryHeap::new();
    let mut boxes = 1usize;
    let mut dropped_floor = f64::INFINITY;
    if let Some(bd) = s.lower_bound(root_s, root_q, None) {
        heap.push(Cell {
            s: root_s,
            q: root_q,
            lb: bd.lb,
            split_s: bd.split_s,
            hint: bd.hint,
        });
        centre(&mut s, root_s, root_q);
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
        let (ws, wq) = (cell.s.1 - cell.s.0, cell.q.1 - cell.q.0);
        if ws.max(wq) < 1e-12 {
            // Too small to split further: keep its bound as part of the floor.
            dropped_floor = dropped_floor.min(cell.lb);
            continue;
        }
        let children = if cell.split_s {
            let m = 0.5 * (cell.s.0 + cell.s.1);
            [((cell.s.0, m), cell.q), ((m, cell.s.1), cell.q)]
        } else {
            let m = 0.5 * (cell.q.0 + cell.q.1);
            [(cell.s, (cell.q.0, m)), (cell.s, (m, cell.q.1))]
        };
        for (cs, cq) in children {
            boxes += 1;
            let Some(Bound {
                lb,
                split_s,
                guess,
                hint,
            }) = s.lower_bound(cs, cq, cell.hint)
            else {
                continue;
            };
            if s.best.is_none_or(|(.., u)| lb < u) {
                // The model's minimiser first; the centre if there is none or
                // it is not feasible (each try may search phi along a relation).
                let tried = guess.is_some_and(|(x, y)| {
                    x >= r1.0 && x <= r1.1 && y >= r2.0 && y <= r2.1 && s.try_point(x, y).is_some()
                });
                if !tried {
                    centre(&mut s, cs, cq);
                }
            }
            match s.best {
                Some((.., u)) if gap(&s, u, lb) <= tol => {
                    dropped_floor = dropped_floor.min(lb);
                }
                _ => heap.push(Cell {
                    s: cs,
                    q: cq,
                    lb,
                    split_s,
                    hint,
                }),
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

#[cfg(test)]
mod golden;

/// The branch and bound as it was before the `(s, q)` boxes (commit c70ba47),
/// kept verbatim as the reference the tests compare the current one with.
#[cfg(test)]
#[allow(dead_code)]
#[path = "../tests/legacy/bnb_v0.rs"]
mod legacy;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::{Bounds, HParam, JointProblem, Options, Posture, Relation};
    use exoglove_core::{Angle, Geometry, JointModel};
    use proptest::prelude::*;

    /// A noisy four-posture problem around a random valid geometry (as in
    /// `tests/properties.rs`), prepared, or `None` when a posture is out of reach.
    fn noisy(
        l1: f64,
        h: [f64; 4],
        below: [f64; 4],
        above: [f64; 4],
        noise_deg: [f64; 4],
    ) -> Option<Prepared> {
        let g = Geometry::new(l1, h);
        let m = JointModel::new("t", &g).ok()?;
        if !g.constraints().all_hold() || g.constraints().eq9_margin_mm < 1e-3 {
            return None;
        }
        let bounds = Bounds {
            h_mm: core::array::from_fn(|k| ((h[k] - below[k]).max(0.0), h[k] + above[k])),
        };
        let mut relations = Vec::new();
        for (a, b) in [
            (HParam::H1, HParam::H3),
            (HParam::H2, HParam::H4),
            (HParam::H4, HParam::H2),
        ] {
            if h[a.index()] < h[b.index()] - 0.05 {
                relations.push(Relation { lhs: a, rhs: b });
            }
        }
        let mut postures = Vec::new();
        for (t, n) in [0.0, 30.0, 60.0, 90.0].iter().zip(noise_deg) {
            let a = m.alpha(Angle::from_deg(*t)).ok()?;
            postures.push(Posture {
                theta: Angle::from_deg(*t),
                alpha_samples: vec![a + Angle::from_deg(n)],
            });
        }
        JointProblem {
            name: "t.pip".into(),
            l1_mm: l1,
            postures,
            bounds,
            relations,
            nominal_mm: None,
        }
        .prepare(&Options::default())
        .ok()
    }

    /// The starts `optimal()` gives the branch and bound for minimax.
    fn starts(p: &Prepared) -> Vec<(f64, f64)> {
        crate::lp::unconstrained_minimax(p)
            .map(|r| vec![(r.r1, r.r2), (r.r2, r.r1)])
            .unwrap_or_default()
    }

    /// Boxes allowed to each solver (the reference needs ~14 us per
    /// least-squares box in release builds, much more in debug ones).
    const BUDGET: usize = 5_000;

    /// Gap tolerance (rad, of E_max or of the RMS error), as `Options::default()`.
    const TOL: f64 = 1e-5 * core::f64::consts::PI / 180.0;

    /// `value` and `lower` in the gap metric (rad): E_max, or the RMS error.
    fn metric(obj: Objective, n: f64, v: f64) -> f64 {
        match obj {
            Objective::Minimax => v,
            Objective::LeastSquares => (v.max(0.0) / n).sqrt(),
        }
    }

    /// A solver for `p` as `solve` sets it up.
    fn solver(p: &Prepared, obj: Objective) -> Solver<'_> {
        let b = &p.bounds.h_mm;
        Solver {
            p,
            obj,
            n: p.t.len() as f64,
            buf: Vec::new(),
            lo_a: Vec::new(),
            hi_a: Vec::new(),
            g_rng: Vec::new(),
            pieces: Vec::new(),
            best: None,
            root: (
                (b[0].0.hypot(b[1].0), b[0].1.hypot(b[1].1)),
                (b[2].0.hypot(b[3].0), b[2].1.hypot(b[3].1)),
            ),
            guess: None,
            hint: None,
            cells: Default::default(),
        }
    }

    /// An `(s, q)` box of sides `10^-e_s`, `10^-e_q` mm around the point `(s, q)`,
    /// which sits at fractions `f` of its sides.
    fn box_around(s: f64, q: f64, e: (f64, f64), f: (f64, f64)) -> ((f64, f64), (f64, f64)) {
        let (ws, wq) = (10f64.powf(-e.0), 10f64.powf(-e.1));
        (
            (s - f.0 * ws, s + (1.0 - f.0) * ws),
            (q - f.1 * wq, q + (1.0 - f.1) * wq),
        )
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

        /// The centred form encloses every `a_i` at points of the box: the
        /// remainder intervals (mean-value and Lagrange) are rigorous.
        #[test]
        fn centred_form_encloses_every_residual(
            l1 in 25.0..35.0f64,
            h in [15.0..30.0f64, 4.0..25.0, 15.0..30.0, 4.0..20.0],
            below in [0.05..4.0f64, 0.05..4.0, 0.05..4.0, 0.05..4.0],
            above in [0.05..4.0f64, 0.05..4.0, 0.05..4.0, 0.05..4.0],
            noise in [-0.5..0.5f64, -0.5..0.5, -0.5..0.5, -0.5..0.5],
            e in (-0.7..4.0f64, -0.7..4.0f64),
            f in (0.0..1.0f64, 0.0..1.0f64),
            pts in proptest::collection::vec((0.0..=1.0f64, 0.0..=1.0f64), 16),
        ) {
            let p = noisy(l1, h, below, above, noise);
            prop_assume!(p.is_some(), "no valid problem");
            let p = p.unwrap();
            let s = solver(&p, Objective::Minimax);
            let (bs, bq) = box_around(h[0].hypot(h[1]) + h[2].hypot(h[3]), h[0].hypot(h[1]) - h[2].hypot(h[3]), e, f);
            let mut s = s;
            prop_assume!(s.lower_bound(bs, bq, None).is_some());
            let Some(c) = s.centred(bs, bq) else { return Ok(()) };
            let (cs, cq) = (0.5 * (bs.0 + bs.1), 0.5 * (bq.0 + bq.1));
            let mut a = Vec::new();
            for (u, v) in pts.iter().copied().chain([(0.0, 0.0), (1.0, 1.0), (0.0, 1.0), (1.0, 0.0)]) {
                let (x, y) = (bs.0 + u * (bs.1 - bs.0), bq.0 + v * (bq.1 - bq.0));
                if !residual::a_values(&p, 0.5 * (x + y), 0.5 * (x - y), &mut a) {
                    continue;
                }
                for (i, (ai, (r, w))) in a.iter().zip(c.rows.iter().zip(&c.w)).enumerate() {
                    let lin = r[0] + r[1] * (x - cs) + r[2] * (y - cq);
                    prop_assert!((ai - lin).abs() <= w + 1e-14,
                        "posture {i}: a = {ai} vs {lin} +- {w} on s {bs:?} q {bq:?} at ({x}, {y})");
                }
            }
        }

        /// No feasible point of a box beats its lower bound, on boxes of all
        /// sizes around the optimum (where the bound is tightest) and around
        /// the truth.
        #[test]
        fn no_feasible_point_of_a_box_beats_its_bound(
            l1 in 25.0..35.0f64,
            h in [15.0..30.0f64, 4.0..25.0, 15.0..30.0, 4.0..20.0],
            below in [0.05..4.0f64, 0.05..4.0, 0.05..4.0, 0.05..4.0],
            above in [0.05..4.0f64, 0.05..4.0, 0.05..4.0, 0.05..4.0],
            noise in [-0.5..0.5f64, -0.5..0.5, -0.5..0.5, -0.5..0.5],
            lsq in any::<bool>(),
            at_truth in any::<bool>(),
            e in (-0.7..5.0f64, -0.7..5.0f64),
            f in (0.0..1.0f64, 0.0..1.0f64),
            pts in proptest::collection::vec((0.0..=1.0f64, 0.0..=1.0f64), 12),
        ) {
            let p = noisy(l1, h, below, above, noise);
            prop_assume!(p.is_some(), "no valid problem");
            let p = p.unwrap();
            let obj = if lsq { Objective::LeastSquares } else { Objective::Minimax };
            let (r1, r2, phi) = if at_truth {
                (h[0].hypot(h[1]), h[2].hypot(h[3]), h[0].atan2(h[1]) + h[2].atan2(h[3]))
            } else {
                match solve(&p, obj, TOL, 2_000, &starts(&p)) {
                    BnbOutcome::Found(r) => (r.r1, r.r2, r.phi),
                    _ => return Ok(()),
                }
            };
            let mut s = solver(&p, obj);
            let (bs, bq) = box_around(r1 + r2, r1 - r2, e, f);
            let bound = s.lower_bound(bs, bq, None).map(|b| b.lb);
            let mut a = Vec::new();
            // The optimum (or truth) itself, then points of the box over a grid of phi.
            let mut cands = vec![(r1, r2, Some(phi))];
            for (u, v) in pts {
                let (x, y) = (bs.0 + u * (bs.1 - bs.0), bq.0 + v * (bq.1 - bq.0));
                cands.push((0.5 * (x + y), 0.5 * (x - y), None));
            }
            for (x, y, phi) in cands {
                if !(x + y >= bs.0 && x + y <= bs.1 && x - y >= bq.0 && x - y <= bq.1) {
                    continue;
                }
                if !(x > 0.0 && y > 0.0 && residual::a_values(&p, x, y, &mut a)) {
                    continue;
                }
                let phis: Vec<f64> = match phi {
                    Some(v) => vec![v],
                    None => (0..=64).map(|k| 0.5 + 2.2 * f64::from(k) / 64.0).collect(),
                };
                for ph in phis {
                    if family::is_feasible(&p, x, y, ph) {
                        let v = residual::objective(&a, ph, obj);
                        match bound {
                            Some(lb) => prop_assert!(lb <= v, "bound {lb} above {v} at ({x}, {y}, {ph}) on s {bs:?} q {bq:?}"),
                            None => prop_assert!(false, "box s {bs:?} q {bq:?} called infeasible, ({x}, {y}, {ph}) is feasible"),
                        }
                    }
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

        /// On random noisy joints the current branch and bound certifies the
        /// same optimum as the reference one within the gap tolerance whenever
        /// the reference closes its gap within the budget, and each one's lower
        /// bound is below the other's feasible value (so neither bound is too
        /// high), closed or not.
        #[test]
        fn certified_optimum_equals_the_reference(
            l1 in 25.0..35.0f64,
            h in [15.0..30.0f64, 4.0..25.0, 15.0..30.0, 4.0..20.0],
            below in [0.05..4.0f64, 0.05..4.0, 0.05..4.0, 0.05..4.0],
            above in [0.05..4.0f64, 0.05..4.0, 0.05..4.0, 0.05..4.0],
            noise in [-0.5..0.5f64, -0.5..0.5, -0.5..0.5, -0.5..0.5],
            lsq in any::<bool>(),
        ) {
            let p = noisy(l1, h, below, above, noise);
            prop_assume!(p.is_some(), "no valid problem");
            let p = p.unwrap();
            let obj = if lsq { Objective::LeastSquares } else { Objective::Minimax };
            let st = if lsq { Vec::new() } else { starts(&p) };
            let n = p.t.len() as f64;
            let new = solve(&p, obj, TOL, BUDGET, &st);
            let old = legacy::solve(&p, obj, TOL, BUDGET, &st);
            match (new, old) {
                (BnbOutcome::Found(a), legacy::BnbOutcome::Found(b)) => {
                    let (av, al) = (metric(obj, n, a.value), metric(obj, n, a.lower));
                    let (bv, bl) = (metric(obj, n, b.value), metric(obj, n, b.lower));
                    prop_assert!(al <= bv + 1e-12, "new bound {al} above the reference's value {bv}");
                    prop_assert!(bl <= av + 1e-12, "reference bound {bl} above the new value {av}");
                    if bv - bl <= TOL {
                        prop_assert!(av - al <= TOL, "open gap {av} >= {al} where the reference closed ({bv} >= {bl})");
                        prop_assert!((av - bv).abs() <= TOL, "new {av} vs reference {bv}");
                    }
                }
                // Both budgets exhausted before a feasible point (rare).
                (BnbOutcome::NoneFound { .. }, legacy::BnbOutcome::NoneFound { .. }) => {}
                (BnbOutcome::Infeasible { .. }, legacy::BnbOutcome::Infeasible { .. }) => {}
                (a, b) => prop_assert!(false, "new {a:?} vs reference {b:?}"),
            }
        }
    }
}
