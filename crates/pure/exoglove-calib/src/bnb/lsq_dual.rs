//! The second-order lower bound of the least-squares objective on a box:
//! the per-residual convex relaxation of the centred form, an approximate
//! minimiser of it (Newton steps on the active pieces, [`super::qp`]), and
//! the Lagrangian-dual bound read off that minimiser.

use super::bounds::{Centred, Linear};
use super::qp::{Working, qp_active_set};
use super::{MAX_CENTRED, Solver};

/// An affine function `[c, a_s, a_q, a_phi]` of `x = (delta_s, delta_q, phi)`.
type Affine = [f64; 4];

/// The lower and the upper affine bound of one residual.
type Pieces = [Affine; 2];

/// A linear constraint `a . x <= b`.
pub(super) type LinCon = ([f64; 3], f64);

/// Newton steps of [`lsq_minimise`].
const NEWTON_STEPS: usize = 8;

/// Golden-section steps of a damped Newton step.
const LINE_SEARCH_STEPS: usize = 30;

fn aff(a: &Affine, x: &[f64; 3]) -> f64 {
    a[0] + a[1] * x[0] + a[2] * x[1] + a[3] * x[2]
}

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

/// Which pieces are active (positive lower, negative upper) at `x`, as bits.
fn pattern(pieces: &[Pieces], x: &[f64; 3]) -> u64 {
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
}

/// The box of `x = (delta_s, delta_q, phi)`.
pub(super) struct Domain {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
}

impl Domain {
    /// The largest `|x_d|` over the box.
    fn mag(&self, d: usize) -> f64 {
        self.lo[d].abs().max(self.hi[d].abs())
    }

    /// A point of the box satisfying `lin`: the `hint` clipped into the box,
    /// else the centre or a corner of `delta` (the first with room, else the
    /// one with the most room), with `phi` the hint's or the mean best of the
    /// pieces, clipped into the allowed range.
    /// `None` when none of those has room (which does not prove that no
    /// point of the box has).
    fn feasible_start(
        &self,
        lin: &[LinCon],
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
            let (a, b) = self.phi_room(lin, ds, dq);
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

    /// The range of `phi` allowed at `delta = (ds, dq)` by the box and `lin`.
    fn phi_room(&self, lin: &[LinCon], ds: f64, dq: f64) -> (f64, f64) {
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
        (a, b)
    }
}

/// The point of the segment `[x, xn]` where the convex relaxation is least,
/// by golden-section search.
fn line_search(pieces: &[Pieces], x: &[f64; 3], xn: &[f64; 3]) -> [f64; 3] {
    let at = |t: f64| -> [f64; 3] { core::array::from_fn(|d| x[d] + t * (xn[d] - x[d])) };
    let (mut a, mut b) = (0.0, 1.0);
    let r = 0.5 * (5.0f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    let (mut fc, mut fd) = (lsq_relaxed(pieces, &at(c)), lsq_relaxed(pieces, &at(d)));
    for _ in 0..LINE_SEARCH_STEPS {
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
    at(0.5 * (a + b))
}

/// The pieces active at `x` (positive lower, negative upper), into `rows`;
/// returns how many.
fn active_rows(pieces: &[Pieces], x: &[f64; 3], rows: &mut [[f64; 4]]) -> usize {
    let mut nr = 0;
    for p in pieces {
        for (k, piece) in p.iter().enumerate() {
            let v = aff(piece, x);
            if (k == 0 && v > 0.0) || (k == 1 && v < 0.0) {
                rows[nr] = *piece;
                nr += 1;
            }
        }
    }
    nr
}

/// An approximate minimiser of the convex relaxation [`lsq_relaxed`] over the
/// box and `lin`, from the feasible `x0`: Newton steps, each minimising the
/// sum of squares of the pieces active at the current point
/// ([`qp_active_set`]), with a line search on the relaxation itself. Also
/// returns the multipliers of `lin` of the last step that was taken whole.
fn lsq_minimise(
    pieces: &[Pieces],
    bx: &Domain,
    lin: &[LinCon],
    x0: [f64; 3],
) -> ([f64; 3], [f64; 2]) {
    let mut x = x0;
    let mut mu = [0.0; 2];
    let mut fx = lsq_relaxed(pieces, &x);
    let mut work = Working::at(bx, &x);
    let mut rows = [[0.0f64; 4]; 2 * MAX_CENTRED];
    for _ in 0..NEWTON_STEPS {
        if fx <= 0.0 {
            break;
        }
        let nr = active_rows(pieces, &x, &mut rows);
        let before = pattern(pieces, &x);
        let Some((xn, lam)) = qp_active_set(&rows[..nr], bx, lin, x, &mut work) else {
            break;
        };
        let fnew = lsq_relaxed(pieces, &xn);
        if fnew <= fx && pattern(pieces, &xn) == before {
            // The same pieces are active at xn, where their sum of squares is
            // least: a KKT point of the (convex, C1) relaxation, its minimum.
            return (xn, lam);
        }
        let (xt, ft) = if fnew <= fx {
            mu = lam;
            (xn, fnew)
        } else {
            let xt = line_search(pieces, &x, &xn);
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

/// The multiplier-weighted pieces of the Lagrangian at the multipliers read
/// off `x`: `t = sum rho_i l_i - sum sigma_i u_i` as one affine function,
/// the sum of the absolute values of its terms (for the rounding
/// allowance), and `quad = sum (rho_i^2 + sigma_i^2) / 4`.
fn dual_terms(pieces: &[Pieces], x: &[f64; 3]) -> ([f64; 4], [f64; 4], f64) {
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
    (t, mag, quad)
}

/// `Lin(mu)`: the minimum over the box of `t + sum mu_j (a_j . x - b_j)`.
fn lin_value(t: &[f64; 4], bx: &Domain, lin: &[LinCon], mu: &[f64; 2]) -> f64 {
    let mut c = *t;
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
}

/// `mu` improved coordinate-wise: `Lin` is concave and piecewise linear in
/// each `mu_j`, with kinks where a coefficient of `x` changes sign; the best
/// of the current value, the kinks and zero is kept.
fn improve_mu(t: &[f64; 4], bx: &Domain, lin: &[LinCon], mu0: [f64; 2]) -> [f64; 2] {
    let mut mu = [mu0[0].max(0.0), mu0[1].max(0.0)];
    for _ in 0..2 {
        for j in 0..lin.len() {
            let mut best = (lin_value(t, bx, lin, &mu), mu[j]);
            let base = {
                let mut m = mu;
                m[j] = 0.0;
                m
            };
            let mut c = *t;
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
                        let v = lin_value(t, bx, lin, &trial);
                        if v > best.0 {
                            best = (v, m);
                        }
                    }
                }
            }
            let mut trial = base;
            trial[j] = 0.0;
            let v = lin_value(t, bx, lin, &trial);
            if v > best.0 {
                best = (v, 0.0);
            }
            mu[j] = best.1;
        }
    }
    mu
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
fn lsq_dual(pieces: &[Pieces], bx: &Domain, lin: &[LinCon], x: &[f64; 3], mu0: [f64; 2]) -> f64 {
    let (t, mag, quad) = dual_terms(pieces, x);
    if quad <= 0.0 {
        return 0.0;
    }
    let mu = improve_mu(&t, bx, lin, mu0);
    let value = lin_value(&t, bx, lin, &mu);
    // Rounding allowance: the terms summed, times a few ulps.
    let mut size = mag[0];
    for d in 0..3 {
        size += mag[d + 1] * bx.mag(d);
    }
    for (j, (a, b)) in lin.iter().enumerate() {
        size += mu[j] * (b.abs() + (0..3).map(|d| a[d].abs() * bx.mag(d)).sum::<f64>());
    }
    let value = value - 1e-14 * size;
    if value <= 0.0 {
        return 0.0;
    }
    value * value / (4.0 * quad) * (1.0 - 1e-9)
}

/// The linearised ends of `phi` as constraints `a . x <= b`.
fn phi_constraints(
    (lo_lin, hi_lin): (Option<Linear>, Option<Linear>),
    out: &mut [LinCon; 2],
) -> usize {
    let mut nl = 0;
    if let Some(l) = lo_lin {
        // phi >= v - w + g . delta
        out[nl] = ([l.ds, l.dq, -1.0], l.rem - l.value);
        nl += 1;
    }
    if let Some(l) = hi_lin {
        // phi <= v + w + g . delta
        out[nl] = ([-l.ds, -l.dq, 1.0], l.value + l.rem);
        nl += 1;
    }
    nl
}

impl Solver<'_> {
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
    pub(super) fn centred_lsq(
        &mut self,
        c: &Centred,
        plo: f64,
        phi_hi: f64,
        lin: (Option<Linear>, Option<Linear>),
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
        let mut cons = [([0.0f64; 3], 0.0f64); 2];
        let nl = phi_constraints(lin, &mut cons);
        let lin = &cons[..nl];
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
}
