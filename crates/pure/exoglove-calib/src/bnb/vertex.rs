//! Bounds on the ends of `phi = beta2 + beta3` where a bound on one side of
//! the linkage and a relation between the sides are active together (the
//! optimum of a noisy joint often sits there).
//!
//! Every angle lies in `[0, 90 deg]` (the `h` are not negative), where `sin`
//! increases and `cos` decreases. A relation between the sides limits one
//! side's angle by an increasing function of the other's: `h3 <= h1` is
//! `beta3 <= asin(r1 sin beta2 / r2)`, `h2 <= h4` is `beta3 <= acos(r1 cos beta2 / r2)`,
//! and likewise `h1 <= h3`, `h4 <= h2` limit `beta2` by `beta3`, from above,
//! and each relation limits the other angle from below the other way round.
//! Take the upper end and the relation `beta3 <= f(beta2)`, `f` increasing:
//! `phi <= beta2 + f(beta2)` is increasing in `beta2`, and `beta2 <= B` for every
//! bound branch `B` of side 1 (`asin(h1_hi / r1)` or `acos(h2_lo / r1)`), so
//! `phi <= B + f(B)` at every feasible point. With `B = asin(h1_hi / r1)`
//! (`r1 sin B = h1_hi`) and `h3 <= h1` that is `asin(h1_hi / r1) + asin(h1_hi / r2)`,
//! separable in `(r1, r2)`; with `h2 <= h4` it is
//! `asin(h1_hi / r1) + acos(sqrt(r1^2 - h1_hi^2) / r2)` (`r1 cos B`). Each such
//! [`Vertex`] bound is valid everywhere (the relaxation drops the other
//! constraints), so the smallest at a point is a bound there, and where it is
//! attained (the bound and the relation pin the family) it is the end itself.
//!
//! At a point ([`Vertex::at`]) the bound with every constraint tightened by a
//! margin gives the incumbent's `phi` in closed form (instead of a bisection
//! with the exact feasibility test); on a box ([`Vertex::linear`]) its affine
//! form with a mean-value remainder makes the relation-limited end of `phi`
//! second order in the dual bounds, like the bound-limited ends.

use super::bounds::Linear;
use super::interval::Interval;
use crate::problem::Prepared;

/// A bound on one end of `phi`: side `x` (0: `beta2`, `r1`; 1: `beta3`,
/// `r2`) at the bound `c` of its sine h (`x_sin`: `h1` or `h3`) or cosine h
/// (`h2` or `h4`), and the other side's angle at the limit a relation sets
/// through its sine h (`y_sin`) or cosine h.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Vertex {
    /// Upper end (else lower).
    pub upper: bool,
    x: usize,
    x_sin: bool,
    c: f64,
    y_sin: bool,
}

/// The vertex bounds that the relations of `p` give (relations within a
/// side are left to the cell search).
pub(super) fn vertices(p: &Prepared) -> Vec<Vertex> {
    let b = &p.bounds.h_mm;
    let has = |lhs: usize, rhs: usize| {
        p.relations
            .iter()
            .any(|r| r.lhs.index() == lhs && r.rhs.index() == rhs)
    };
    let mut out = Vec::new();
    for upper in [true, false] {
        for x in 0..2 {
            let y = 1 - x;
            let (sx, cx, sy, cy) = (2 * x, 2 * x + 1, 2 * y, 2 * y + 1);
            for x_sin in [true, false] {
                // The upper end: the sine h at its upper bound or the cosine h
                // at its lower one; the lower end: the reverse.
                let k = if x_sin { sx } else { cx };
                let c = if upper == x_sin { b[k].1 } else { b[k].0 };
                for y_sin in [true, false] {
                    // The relation that limits the other angle on that side.
                    let rel = match (upper, y_sin) {
                        (true, true) => has(sy, sx),
                        (true, false) => has(cx, cy),
                        (false, true) => has(sx, sy),
                        (false, false) => has(cy, cx),
                    };
                    if rel && c > 0.0 && c.is_finite() {
                        out.push(Vertex {
                            upper,
                            x,
                            x_sin,
                            c,
                            y_sin,
                        });
                    }
                }
            }
        }
    }
    out
}

/// `asin(u)` or `acos(u)`.
fn ang(sin: bool, u: f64) -> f64 {
    if sin { u.asin() } else { u.acos() }
}

impl Vertex {
    /// The shift of a bound or relation of type `sin` that tightens it by `m`.
    fn tighten(&self, sin: bool, m: f64) -> f64 {
        if self.upper == sin { -m } else { m }
    }

    /// The bound at `(r1, r2)`, with the side's bound and the relation
    /// tightened by `m` (mm; `0` for the bound itself), or `None` where it
    /// does not apply (an argument outside `(0, 1)`).
    pub fn at(&self, r: [f64; 2], m: f64) -> Option<f64> {
        let (rx, ry) = (r[self.x], r[1 - self.x]);
        let cx = self.c + self.tighten(self.x_sin, m);
        let ux = cx / rx;
        if !(ux > 0.0 && ux < 1.0) {
            return None;
        }
        // The other h of side x at that angle: the same one, or the other
        // of the pair (`r cos` for a sine bound, `r sin` for a cosine one).
        let v = if self.x_sin == self.y_sin {
            cx
        } else {
            (rx * rx - cx * cx).sqrt()
        };
        let uy = (v + self.tighten(self.y_sin, m)) / ry;
        if !(uy > 0.0 && uy < 1.0) {
            return None;
        }
        Some(ang(self.x_sin, ux) + ang(self.y_sin, uy))
    }

    /// The bound on an `(s, q)` box as an affine function of
    /// `delta = (s, q) - centre` with a remainder (an upper bound for the
    /// upper end: `phi <= value + grad . delta + rem`; a lower one for the
    /// lower end: `phi >= value + grad . delta - rem`). `k` is the centre in
    /// `(r1, r2)`, `ri` the ranges of `r1`, `r2` over the box. `None` where
    /// an argument leaves `(0, 1)` on the box.
    pub fn linear(&self, k: [f64; 2], ri: [Interval; 2]) -> Option<Linear> {
        let (x, y) = (self.x, 1 - self.x);
        let (vx, dx, wx) = super::phi::branch(self.x_sin, self.c, k[x], ri[x])?;
        let mut d = [0.0; 2];
        d[x] = dx;
        let (vy, wy) = if self.x_sin == self.y_sin {
            let (vy, dy, wy) = super::phi::branch(self.y_sin, self.c, k[y], ri[y])?;
            d[y] = dy;
            (vy, wy)
        } else {
            let (vy, gx, gy, wy) = cross_term(self.y_sin, self.c, (k[x], k[y]), (ri[x], ri[y]))?;
            d[x] += gx;
            d[y] = gy;
            (vy, wy)
        };
        // r1 - k1 = (ds + dq) / 2, r2 - k2 = (ds - dq) / 2.
        Some(Linear {
            value: vx + vy,
            ds: 0.5 * (d[0] + d[1]),
            dq: 0.5 * (d[0] - d[1]),
            rem: wx + wy,
        })
    }
}

/// `G = asin(u)` (`sin`) or `acos(u)` with `u = sqrt(rx^2 - c^2) / ry`: its value and
/// gradient at the centre `k` and the mean-value remainder over the box
/// `(rx, ry)` (`|G - G(k) - grad G(k) . (r - k)| <= |[grad G] - grad G(k)| . |r - k|`,
/// `[grad G]` enclosing the gradient over the hull of the box and `k`).
/// `None` where `u` leaves `(0, 1)` there.
fn cross_term(
    sin: bool,
    c: f64,
    (kx, ky): (f64, f64),
    (rx, ry): (Interval, Interval),
) -> Option<(f64, f64, f64, f64)> {
    let (jx, jy) = (rx.hull_with(kx), ry.hull_with(ky));
    if !(c > 0.0 && jx.lo > c * (1.0 + 1e-9) && jy.lo > 0.0) {
        return None;
    }
    let w = |r: f64| (r * r - c * c).sqrt();
    // u increases in rx and decreases in ry.
    let (ulo, uhi) = (w(jx.lo) / jy.hi, w(jx.hi) / jy.lo);
    if uhi.is_nan() || uhi >= 1.0 - 1e-9 {
        return None;
    }
    // 1 / sqrt(1 - u^2), increasing in u.
    let kk = |u: f64| 1.0 / (1.0 - u * u).sqrt();
    // dasin(u)/drx = (rx / w) / ry / sqrt(1 - u^2) (rx / w decreasing in rx);
    // |dasin(u)/dry| = u / ry / sqrt(1 - u^2). All factors positive.
    let gx_rng = Interval::new(
        jx.hi / w(jx.hi) / jy.hi * kk(ulo),
        jx.lo / w(jx.lo) / jy.lo * kk(uhi),
    );
    let gy_rng = Interval::new(ulo / jy.hi * kk(ulo), uhi / jy.lo * kk(uhi));
    let uc = w(kx) / ky;
    let kc = kk(uc);
    let (gx, gy) = (kx / w(kx) / ky * kc, uc / ky * kc);
    let ext = |r: Interval, k: f64| (r.hi - k).max(k - r.lo).max(0.0);
    let (ex, ey) = (ext(rx, kx), ext(ry, ky));
    let dev = |g: Interval, c: f64| (g.hi - c).max(c - g.lo).max(0.0);
    // Each end is a product of a few rounded factors: a relative allowance
    // on the gradient terms, an absolute one on the value.
    let rem = (dev(gx_rng, gx) * ex + dev(gy_rng, gy) * ey) * (1.0 + 1e-9)
        + 1e-12 * (gx_rng.hi * ex + gy_rng.hi * ey)
        + 1e-15;
    Some(if sin {
        (uc.asin(), gx, -gy, rem)
    } else {
        (uc.acos(), -gx, gy, rem)
    })
}

/// `u = (4 l1^2 - r1^2 - r2^2) / (2 r1 r2)`: Eq 8 (`AC` at 90 deg below
/// `2 l1`) is `sin phi < u`, so where `phi` lies above 90 deg on a box it
/// is bounded below by `pi - asin(u)`, where it lies below, above by `asin(u)`.
fn eq8_u(k: f64, r1: f64, r2: f64) -> f64 {
    (k - r1 * r1 - r2 * r2) / (2.0 * r1 * r2)
}

/// The bound of Eq 8 on `phi` at `(r1, r2)` (`lower`: `pi - asin(u)`, for
/// `phi` above 90 deg; else `asin(u)`), with `AC` at 90 deg kept `m` below
/// `2 l1`; `None` where `u` is outside `(0, 1)` (no bound, or no feasible
/// `phi` at all, which the exact test finds).
pub(super) fn eq8_at(l1: f64, r1: f64, r2: f64, lower: bool, m: f64) -> Option<f64> {
    let two_l1 = 2.0 * l1 - m;
    let u = eq8_u(two_l1 * two_l1, r1, r2);
    (u > 0.0 && u < 1.0).then(|| {
        if lower {
            core::f64::consts::PI - u.asin()
        } else {
            u.asin()
        }
    })
}

/// The Eq 8 bound of [`eq8_at`] (with no margin) on a box, as an affine
/// function of `delta = (s, q) - centre` with a mean-value remainder (see
/// [`Vertex::linear`]); `k` the centre in `(r1, r2)`, `ri` the ranges. The
/// gradient is `d(pi - asin u)/dr1 = (4 l1^2 + r1^2 - r2^2) / (2 r1^2 r2 sqrt(1 - u^2))`
/// (and likewise for `r2`), each factor monotone on the box while both `r`
/// stay below `2 l1` (then `u` decreases in both). `None` where `u` leaves
/// `(0, 1)` or an `r` reaches `2 l1` on the hull of the box and the centre.
pub(super) fn eq8_linear(l1: f64, k: [f64; 2], ri: [Interval; 2], lower: bool) -> Option<Linear> {
    let kk = 4.0 * l1 * l1;
    let (j1, j2) = (ri[0].hull_with(k[0]), ri[1].hull_with(k[1]));
    if !(j1.lo > 0.0 && j2.lo > 0.0 && j1.hi < 2.0 * l1 && j2.hi < 2.0 * l1) {
        return None;
    }
    let (ulo, uhi) = (eq8_u(kk, j1.hi, j2.hi), eq8_u(kk, j1.lo, j2.lo));
    if !(ulo > 0.0 && uhi < 1.0 - 1e-9) {
        return None;
    }
    let inv = |u: f64| 1.0 / (1.0 - u * u).sqrt();
    // |gradient| components: (K + ra^2 - rb^2) / (2 ra^2 rb) / sqrt(1 - u^2), all positive.
    let comp = |ja: Interval, jb: Interval| {
        Interval::new(
            (kk + ja.lo * ja.lo - jb.hi * jb.hi) / (2.0 * ja.hi * ja.hi * jb.hi) * inv(ulo),
            (kk + ja.hi * ja.hi - jb.lo * jb.lo) / (2.0 * ja.lo * ja.lo * jb.lo) * inv(uhi),
        )
    };
    let (g1r, g2r) = (comp(j1, j2), comp(j2, j1));
    let uc = eq8_u(kk, k[0], k[1]);
    let ic = inv(uc);
    let g1 = (kk + k[0] * k[0] - k[1] * k[1]) / (2.0 * k[0] * k[0] * k[1]) * ic;
    let g2 = (kk + k[1] * k[1] - k[0] * k[0]) / (2.0 * k[1] * k[1] * k[0]) * ic;
    let ext = |r: Interval, c: f64| (r.hi - c).max(c - r.lo).max(0.0);
    let dev = |g: Interval, c: f64| (g.hi - c).max(c - g.lo).max(0.0);
    let (e1, e2) = (ext(ri[0], k[0]), ext(ri[1], k[1]));
    let rem = (dev(g1r, g1) * e1 + dev(g2r, g2) * e2) * (1.0 + 1e-9)
        + 1e-12 * (g1r.hi * e1 + g2r.hi * e2)
        + 1e-15;
    // Lower end pi - asin(u) (gradient +g); upper end asin(u) (gradient -g).
    let (value, d1, d2) = if lower {
        (core::f64::consts::PI - uc.asin(), g1, g2)
    } else {
        (uc.asin(), -g1, -g2)
    };
    Some(Linear {
        value,
        ds: 0.5 * (d1 + d2),
        dq: 0.5 * (d1 - d2),
        rem,
    })
}
