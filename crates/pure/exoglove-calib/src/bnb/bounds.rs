//! Lower bounds on a box: the exact ranges of the `g_i` and so of the `a_i`,
//! the first-order bound (every `a_i` free in its interval), and the centred
//! form (second-order remainder) that the dual bounds of [`super::minimax_dual`]
//! and [`super::lsq_dual`] rest on.

use super::interval::{Interval, down, up};
use super::vertex;
use super::{MAX_CENTRED, Solver};
use crate::problem::Objective;
use core::f64::consts::{FRAC_PI_2, PI};

/// The relaxation of [`crate::lp::box_excludes`] is tried on boxes whose
/// bound is below this fraction of the incumbent's `E_max` (on the
/// `random_joints` bench it drops a fifth of the boxes; tried on every box
/// it costs more than it saves).
const EXCLUDE_BELOW: f64 = 0.9;

/// Largest ratio of the sides of a box before the longer one is split whatever the bound says.
const MAX_ASPECT: f64 = 32.0;

/// An affine bound on a box, in `delta = (s, q) - centre`: value at the
/// centre, gradient, remainder.
#[derive(Debug, Clone, Copy)]
pub(super) struct Linear {
    pub value: f64,
    pub ds: f64,
    pub dq: f64,
    pub rem: f64,
}

/// The centred form of the `a_i` on a box (see [`Solver::centred`]), in
/// `delta = (s, q) - centre`.
pub(super) struct Centred {
    pub n: usize,
    pub rows: [[f64; 4]; MAX_CENTRED],
    pub w: [f64; MAX_CENTRED],
    /// Half the sides of the box, `(s, q)`.
    pub half: (f64, f64),
    /// The parts of `sum w_i` due to the `s` and the `q` extent of the box.
    pub share: (f64, f64),
    /// The box centre `(s, q)`.
    pub centre: (f64, f64),
}

/// When [`Solver::lower_bound`] may drop a box on a looser bound: one
/// that closes the gap to the incumbent within `tol` and is at least
/// `floor`, the smallest bound of the boxes dropped so far. The certified
/// floor is the smallest such bound, so a box dropped on a looser bound at
/// least `floor` leaves it as the full bound would.
#[derive(Debug, Clone, Copy)]
pub(super) struct DropAt {
    pub tol: f64,
    pub floor: f64,
}

impl DropAt {
    fn drops(self, s: &Solver<'_>, lb: f64) -> bool {
        lb >= self.floor && s.closes(lb, self.tol)
    }
}

/// What [`Solver::lower_bound`] finds on a box.
pub(super) struct Bound {
    /// The lower bound.
    pub lb: f64,
    /// Whether to split along `s` (else `q`).
    pub split_s: bool,
    /// The minimiser of the box's affine model, `(r1, r2)`: a candidate incumbent.
    pub guess: Option<(f64, f64)>,
    /// The minimiser of the box's least-squares relaxation, `(s, q, phi)`,
    /// where its children start theirs.
    pub hint: Option<[f64; 3]>,
}

/// `g = (r1^2 + r2^2 - d) / (2 r1 r2)` in `s = r1 + r2`, `q = r1 - r2`.
fn g_sq(s: f64, q: f64, d: f64) -> f64 {
    (s * s + q * q - 2.0 * d) / (s * s - q * q)
}

/// `(s^2 - q^2)^2`.
fn den_sq(x: f64, y: f64) -> f64 {
    let den = x * x - y * y;
    den * den
}

/// The range of `g = (r1^2 + r2^2 - d) / (2 r1 r2)` over the `(r1, r2)` box:
/// its corners and the stationary points on its edges.
fn g_range_r(r1: Interval, r2: Interval, d: f64) -> Interval {
    let g = |x: f64, y: f64| (x * x + y * y - d) / (2.0 * x * y);
    let mut gmin = f64::INFINITY;
    let mut gmax = f64::NEG_INFINITY;
    let mut take = |v: f64| {
        gmin = gmin.min(v);
        gmax = gmax.max(v);
    };
    for x in [r1.lo, r1.hi] {
        for y in [r2.lo, r2.hi] {
            take(g(x, y));
        }
        // On the edge r1 = x: dg/dr2 = 0 at r2^2 = x^2 + d.
        let y = (x * x + d).sqrt();
        if y > r2.lo && y < r2.hi {
            take(g(x, y));
        }
    }
    for y in [r2.lo, r2.hi] {
        let x = (y * y + d).sqrt();
        if x > r1.lo && x < r1.hi {
            take(g(x, y));
        }
    }
    Interval::new(gmin, gmax)
}

/// The range of `g` over the `(s, q)` box from the corners in `(s, |q|)`
/// (`qa` the range of `|q|`), valid when `whole` (`s > |q|` on the box),
/// else the whole line.
fn g_range_sq(s: Interval, qa: Interval, d: f64, whole: bool) -> Interval {
    if whole {
        Interval::hull_of(&[
            g_sq(s.lo, qa.lo, d),
            g_sq(s.lo, qa.hi, d),
            g_sq(s.hi, qa.lo, d),
            g_sq(s.hi, qa.hi, d),
        ])
    } else {
        Interval::ENTIRE
    }
}

/// One row of the centred form: the value and gradient at the centre, the
/// enclosure `[lo, hi]` of the remainder and its split into the parts due
/// to the `s` and `q` extents.
struct CentredRow {
    a_c: f64,
    d_s: f64,
    d_q: f64,
    e: Interval,
    share: (f64, f64),
}

/// Enclosures of `dg/ds` and `dg/dq` over the box `(s, q)` (`|q|` in `qa`),
/// from the monotone factors of [`gradients`].
fn g_gradients(s: Interval, q: Interval, qa: Interval, d: f64) -> (Interval, Interval) {
    let f1 = Interval::new(d - qa.hi * qa.hi, d - qa.lo * qa.lo);
    let f2 = Interval::new(s.hi / den_sq(s.hi, qa.lo), s.lo / den_sq(s.lo, qa.hi));
    let f3 = Interval::new(s.lo * s.lo - d, s.hi * s.hi - d);
    let f4 = Interval::new(
        q.lo / den_sq(if q.lo >= 0.0 { s.hi } else { s.lo }, q.lo),
        q.hi / den_sq(if q.hi >= 0.0 { s.lo } else { s.hi }, q.hi),
    );
    ((f1 * f2).scale(4.0), (f3 * f4).scale(4.0))
}

/// Enclosures over the box of the first derivatives of `g` and `a = acos g - ...`.
struct Gradients {
    /// `1 / sqrt(1 - g^2)`.
    k: Interval,
    /// `(d - q^2)` and `(s^2 - d)`, the factors of `dg/ds` and `dg/dq`.
    f1: Interval,
    f3: Interval,
    /// `q / D^2`.
    f4: Interval,
    /// `dg/ds / 4` and `dg/dq / 4`.
    gs: Interval,
    gq: Interval,
    da_s: Interval,
    da_q: Interval,
}

/// The enclosures of [`Gradients`] on the box `(s, q)` with `|q|` in `qa`
/// and `g` in `gr`, or `None` where `|g|` comes too close to 1.
fn gradients(s: Interval, q: Interval, qa: Interval, gr: Interval, d: f64) -> Option<Gradients> {
    let abs_max = gr.mag();
    if abs_max >= 1.0 - 1e-9 {
        return None;
    }
    // 1/sqrt(1 - g^2) over the box.
    let abs_min = gr.abs().lo;
    let k = Interval::new(
        1.0 / (1.0 - abs_min * abs_min).sqrt(),
        1.0 / (1.0 - abs_max * abs_max).sqrt(),
    );
    // dg/ds = 4 (d - q^2) * s / D^2: s / D^2 decreases in s, increases in q^2.
    let f1 = Interval::new(d - qa.hi * qa.hi, d - qa.lo * qa.lo);
    let f2 = Interval::new(s.hi / den_sq(s.hi, qa.lo), s.lo / den_sq(s.lo, qa.hi));
    let gs = f1 * f2;
    // dg/dq = 4 (s^2 - d) * q / D^2: q / D^2 increases in q; |.| decreases in s.
    let f3 = Interval::new(s.lo * s.lo - d, s.hi * s.hi - d);
    let f4 = Interval::new(
        q.lo / den_sq(if q.lo >= 0.0 { s.hi } else { s.lo }, q.lo),
        q.hi / den_sq(if q.hi >= 0.0 { s.lo } else { s.hi }, q.hi),
    );
    let gq = f3 * f4;
    let da_s = -(k * gs.scale(4.0));
    let da_q = -(k * gq.scale(4.0));
    Some(Gradients {
        k,
        f1,
        f3,
        f4,
        gs,
        gq,
        da_s,
        da_q,
    })
}

/// The Lagrange remainder `e = delta' H(xi) delta / 2` for some `xi` in the
/// box, with `H = -k H_g - k^3 g grad g grad g'` (`k' = g k^3`), enclosed
/// from enclosures of the second derivatives of `g` over the box; with the
/// largest cross term and the diagonal entries for the split share.
/// Returns `(e_lo, e_hi, (h_ss, h_qq), cross)`.
fn lagrange_remainder(
    s: Interval,
    qa: Interval,
    gr: Interval,
    gd: &Gradients,
    half: (f64, f64),
) -> (f64, f64, (Interval, Interval), f64) {
    let (hs, hq) = half;
    let (s0, s1, qa2, qb2) = (s.lo * s.lo, s.hi * s.hi, qa.lo * qa.lo, qa.hi * qa.hi);
    let cube = |x: f64| x * x * x;
    // g_ss = -4 (d - q^2) (3 s^2 + q^2) / D^3, the last factor decreasing
    // in s^2 and increasing in q^2.
    let g_ss = -(gd.f1.scale(4.0)
        * Interval::new(
            (3.0 * s1 + qa2) / cube(s1 - qa2),
            (3.0 * s0 + qb2) / cube(s0 - qb2),
        ));
    // g_qq = 4 (s^2 - d) (s^2 + 3 q^2) / D^3, likewise.
    let g_qq = gd.f3.scale(4.0)
        * Interval::new(
            (s1 + 3.0 * qa2) / cube(s1 - qa2),
            (s0 + 3.0 * qb2) / cube(s0 - qb2),
        );
    // g_sq = -8 g s q / D^2.
    let g_sq = -(gr.scale(8.0) * (s * gd.f4));
    let gs4 = gd.gs.scale(4.0);
    let gq4 = gd.gq.scale(4.0);
    // k^3 g = g / (1 - g^2)^1.5 is increasing in g.
    let m3 = |x: f64| {
        let u = 1.0 - x * x;
        x / (u * u.sqrt())
    };
    let m = Interval::new(m3(gr.lo), m3(gr.hi));
    let hess = |gxy: Interval, gxgy: Interval| {
        let (a, b) = (gd.k * gxy, m * gxgy);
        Interval::new(-a.hi - b.hi, -a.lo - b.lo)
    };
    let h_ss = hess(g_ss, gs4.sqr());
    let h_qq = hess(g_qq, gq4.sqr());
    let h_sq = hess(g_sq, gs4 * gq4);
    let m_sq = h_sq.mag();
    let cross = m_sq * hs * hq;
    let mut e_lo = 0.5 * (h_ss.lo.min(0.0) * hs * hs + h_qq.lo.min(0.0) * hq * hq) - cross;
    let mut e_hi = 0.5 * (h_ss.hi.max(0.0) * hs * hs + h_qq.hi.max(0.0) * hq * hq) + cross;
    // Every H of the box semi-definite: e has one sign.
    if h_ss.lo >= 0.0 && h_qq.lo >= 0.0 && h_ss.lo * h_qq.lo >= m_sq * m_sq {
        e_lo = 0.0;
    }
    if h_ss.hi <= 0.0 && h_qq.hi <= 0.0 && h_ss.hi * h_qq.hi >= m_sq * m_sq {
        e_hi = 0.0;
    }
    (e_lo, e_hi, (h_ss, h_qq), cross)
}

impl Solver<'_> {
    /// The `(r1, r2)` ranges of the points of an `(s, q)` box that lie in the
    /// root box (rounded outwards), or `None` when there are none.
    pub(super) fn r_ranges(&self, s: Interval, q: Interval) -> Option<(Interval, Interval)> {
        let (a, b) = self.root;
        let r1 = Interval::new(
            down(0.5 * (s.lo + q.lo)).max(a.lo),
            up(0.5 * (s.hi + q.hi)).min(a.hi),
        );
        let r2 = Interval::new(
            down(0.5 * (s.lo - q.hi)).max(b.lo),
            up(0.5 * (s.hi - q.lo)).min(b.hi),
        );
        (r1.is_nonempty() && r2.is_nonempty()).then_some((r1, r2))
    }

    /// The lower bound of the objective on an `(s, q)` box and whether to
    /// split it along `s`, or `None` if it is infeasible.
    ///
    /// With `drop`, the box may be dropped on a looser bound: the bounds
    /// without the cell search of [`Solver::grid_phi`] (first-order, then
    /// centred) are tried first, and a box they close is returned at once.
    /// Otherwise the cell search runs, and when it narrows `phi` the bound is
    /// taken again (as it is without `drop`); when it does not, the bound is
    /// the same and is kept.
    pub(super) fn lower_bound(
        &mut self,
        s: Interval,
        q: Interval,
        hint: Option<[f64; 3]>,
        drop: Option<DropAt>,
    ) -> Option<Bound> {
        self.guess = None;
        self.hint = hint;
        let (r1, r2) = self.r_ranges(s, q)?;
        self.a_ranges(s, q, r1, r2)?;
        let (b2, b3) = self.beta_hulls(r1, r2)?;
        let lin = self.phi_bounds_linear(s, q, r1, r2);
        let c = self.centred(s, q);
        let (ws, wq) = (s.width(), q.width());
        let split_s = match &c {
            None => ws >= wq,
            Some(_) if ws > MAX_ASPECT * wq => true,
            Some(_) if wq > MAX_ASPECT * ws => false,
            Some(c) => c.share.0 >= c.share.1,
        };
        // A local solve needs the model only: the hulls are enough there.
        let drop = drop.filter(|_| !self.polishing);
        let mut cheap = None;
        if let Some(d) = drop {
            let before = (b2 + b3).intersect(self.cap(s, q, &lin));
            let (phi, ends) = self.with_eq8(s, q, r1, r2, before, lin);
            // The cell search only narrows the hulls: empty here, empty there.
            if phi.is_empty() {
                return None;
            }
            let mut lb = self.relaxed_min(phi.lo, phi.hi);
            if d.drops(self, lb) {
                return Some(Bound {
                    lb,
                    split_s,
                    guess: None,
                    hint: None,
                });
            }
            if let Some(c) = &c {
                lb = lb.max(self.centred_bound(c, phi, ends));
                if d.drops(self, lb) {
                    return Some(self.bound(lb, split_s, s, q));
                }
            }
            if let Some(eps) = self.excluded_at(d, lb, s, q, phi) {
                return Some(Bound {
                    lb: eps,
                    split_s,
                    guess: None,
                    hint: None,
                });
            }
            cheap = Some((before, lb, self.guess, self.hint));
            (self.guess, self.hint) = (None, hint);
        }
        let grid = if self.polishing {
            b2 + b3
        } else {
            self.grid_phi(r1, r2, b2, b3)?
        };
        let before = grid.intersect(self.cap(s, q, &lin));
        if let Some((b, lb, guess, h)) = cheap
            && (b.lo, b.hi) == (before.lo, before.hi)
        {
            // The cell search did not narrow phi: the same bound.
            (self.guess, self.hint) = (guess, h);
            return Some(if c.is_some() {
                self.bound(lb, split_s, s, q)
            } else {
                Bound {
                    lb,
                    split_s,
                    guess: None,
                    hint: None,
                }
            });
        }
        let (phi, ends) = self.with_eq8(s, q, r1, r2, before, lin);
        if phi.is_empty() {
            return None;
        }
        let lb = self.relaxed_min(phi.lo, phi.hi);
        let Some(c) = c else {
            return Some(Bound {
                lb,
                split_s,
                guess: None,
                hint: None,
            });
        };
        let lb = lb.max(self.centred_bound(&c, phi, ends));
        Some(self.bound(lb, split_s, s, q))
    }

    /// Minimax: the bound `eps` that drops the box under `d` (at least the
    /// floor where the floor closes the gap) when the relaxation of
    /// [`crate::lp::box_excludes`] proves that nothing in the box (with `phi`
    /// in `phi`) fits within it; `None` otherwise or where `lb` is already as high.
    fn excluded_at(
        &mut self,
        d: DropAt,
        lb: f64,
        s: Interval,
        q: Interval,
        phi: Interval,
    ) -> Option<f64> {
        if self.obj != Objective::Minimax {
            return None;
        }
        let b = self.best?;
        let best = b.value;
        // Near the incumbent the centred form is the tighter bound, and a
        // box holding the incumbent holds points that fit about as well.
        if lb > EXCLUDE_BELOW * best || (s.contains(b.r1 + b.r2) && q.contains(b.r1 - b.r2)) {
            return None;
        }
        let eps = d.floor.min(best).max(best - d.tol);
        if !(eps.is_finite() && eps > lb) {
            return None;
        }
        let qa = q.abs();
        crate::lp::box_excludes(
            self.p,
            eps,
            (s.lo, s.hi),
            (qa.lo, qa.hi),
            (phi.lo, phi.hi),
            &mut self.lp,
        )
        .then_some(eps)
    }

    /// The range of `phi` that the affine end bounds `lin` allow over the whole box.
    fn cap(&self, s: Interval, q: Interval, lin: &(Option<Linear>, Option<Linear>)) -> Interval {
        let (hs, hq) = (s.half_width(), q.half_width());
        let spread = |l: &Linear| l.ds.abs() * hs + l.dq.abs() * hq + l.rem;
        Interval::new(
            lin.0
                .map_or(f64::NEG_INFINITY, |l| down(l.value - spread(&l))),
            lin.1.map_or(f64::INFINITY, |l| up(l.value + spread(&l))),
        )
    }

    /// `phi` (the range `phi` of the box, within the affine ends `lin`)
    /// narrowed by Eq 8, and the affine ends with Eq 8's: it bounds `phi`
    /// from below where `phi` lies above 90 deg on the box (from above where
    /// below), one more affine end where it is tighter.
    fn with_eq8(
        &self,
        s: Interval,
        q: Interval,
        r1: Interval,
        r2: Interval,
        phi: Interval,
        mut lin: (Option<Linear>, Option<Linear>),
    ) -> (Interval, (Option<Linear>, Option<Linear>)) {
        let (cs, cq) = (s.mid(), q.mid());
        let k = [0.5 * (cs + cq), 0.5 * (cs - cq)];
        let l1 = self.p.l1_mm;
        if phi.lo >= FRAC_PI_2 {
            if let Some(l) = vertex::eq8_linear(l1, k, [r1, r2], true)
                && lin.0.is_none_or(|o| l.value > o.value)
            {
                lin.0 = Some(l);
            }
        } else if phi.hi <= FRAC_PI_2
            && let Some(l) = vertex::eq8_linear(l1, k, [r1, r2], false)
            && lin.1.is_none_or(|o| l.value < o.value)
        {
            lin.1 = Some(l);
        }
        (phi.intersect(self.cap(s, q, &lin)), lin)
    }

    /// The second-order bound of the objective on the box of `c`.
    fn centred_bound(
        &mut self,
        c: &Centred,
        phi: Interval,
        lin: (Option<Linear>, Option<Linear>),
    ) -> f64 {
        match self.obj {
            Objective::LeastSquares => self.centred_lsq(c, phi.lo, phi.hi, lin),
            Objective::Minimax => self.centred_minimax(c, phi.lo, phi.hi, lin),
        }
    }

    /// The bound `lb` with the model's minimiser and the relaxation's as
    /// left by [`Solver::centred_bound`].
    fn bound(&self, lb: f64, split_s: bool, s: Interval, q: Interval) -> Bound {
        let (cs, cq) = (s.mid(), q.mid());
        let guess = self.guess.map(|(ds, dq)| {
            let (x, y) = (cs + ds, cq + dq);
            (0.5 * (x + y), 0.5 * (x - y))
        });
        Bound {
            lb,
            split_s,
            guess,
            hint: self.hint,
        }
    }

    /// Fills `lo_a`, `hi_a` (the ranges of the `a_i`) and `g_rng` (the
    /// ranges of the `g_i` from the `(s, q)` corners) on the box; `None` when
    /// a posture is out of reach on all of it.
    ///
    /// `g` is increasing in `s` and in `|q|` (`dg/d(s^2) = 2 (d - q^2) / D^2`
    /// and `dg/d(q^2) = 2 (s^2 - d) / D^2` with `D = s^2 - q^2`, each of one
    /// sign along an edge, and no interior stationary point): over the box
    /// its range is at the corners, as long as `s > |q|` on the whole box.
    /// The range from the `(r1, r2)` box is intersected with it: both enclose
    /// `g` over the points of the box inside the root box.
    pub(super) fn a_ranges(
        &mut self,
        s: Interval,
        q: Interval,
        r1: Interval,
        r2: Interval,
    ) -> Option<()> {
        let p = self.p;
        self.lo_a.clear();
        self.hi_a.clear();
        self.g_rng.clear();
        let qa = q.abs();
        let whole = s.lo > qa.hi * (1.0 + 1e-9);
        for (t, d) in p.t.iter().zip(&p.d) {
            let sq = g_range_sq(s, qa, *d, whole);
            let g = g_range_r(r1, r2, *d).intersect(sq);
            let slack = 1e-12;
            if g.lo > 1.0 + slack || g.hi < -1.0 - slack || g.lo > g.hi + slack {
                return None;
            }
            self.lo_a.push(g.hi.min(1.0).acos() - PI - t - slack);
            self.hi_a.push(g.lo.max(-1.0).acos() - PI - t + slack);
            self.g_rng.push(sq);
        }
        Some(())
    }

    /// Centred form of every `a_i` on an `(s, q)` box: `c` the box centre,
    /// `a_i = a_i(c) + grad a_i(c) . delta + e_i` with `e_i` in an interval
    /// that is second order in the box size, the intersection of
    /// * the mean-value one, `|e_i| <= |[D_i] - grad a_i(c)| . |delta|` with
    ///   `[D_i]` an enclosure of the gradient over the box, and
    /// * the Lagrange one, `e_i = delta' H(xi) delta / 2` with `H` in an
    ///   enclosure `[H_i]` of the Hessian over the box (usually the narrower,
    ///   and of one sign where every `H` of it is semi-definite).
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
    pub(super) fn centred(&self, s: Interval, q: Interval) -> Option<Centred> {
        let n = self.p.t.len();
        if n > MAX_CENTRED {
            return None;
        }
        let qa = q.abs();
        if s.lo <= qa.hi * (1.0 + 1e-9) || s.lo.is_nan() {
            return None;
        }
        let mut out = Centred {
            n,
            rows: [[0.0; 4]; MAX_CENTRED],
            w: [0.0; MAX_CENTRED],
            half: (s.half_width(), q.half_width()),
            share: (0.0, 0.0),
            centre: (s.mid(), q.mid()),
        };
        for i in 0..n {
            let row = match self.centred_row(i, s, q, qa, out.centre, out.half) {
                Some(row) => row,
                // Near the reach limit: the chord form of acos.
                None => self.chord_row(i, s, q, qa, out.centre, out.half)?,
            };
            let (lo, hi) = (row.e.lo, row.e.hi);
            // e in [lo, hi]: centre the row on it (the sum rounds by an ulp of a_c).
            out.w[i] = 0.5 * (hi - lo) * (1.0 + 1e-9) + 2.0 * f64::EPSILON * (row.a_c.abs() + 1.0);
            out.rows[i] = [row.a_c + 0.5 * (lo + hi), row.d_s, row.d_q, 1.0];
            out.share.0 += row.share.0;
            out.share.1 += row.share.1;
        }
        Some(out)
    }

    /// The centred form of posture `i` on the box (see [`Solver::centred`]).
    fn centred_row(
        &self,
        i: usize,
        s: Interval,
        q: Interval,
        qa: Interval,
        (cs, cq): (f64, f64),
        (hs, hq): (f64, f64),
    ) -> Option<CentredRow> {
        let (d, t) = (self.p.d[i], self.p.t[i]);
        let gr = self.g_rng[i];
        let gd = gradients(s, q, qa, gr, d)?;
        // Values at the centre.
        let g = g_sq(cs, cq, d);
        if g.abs() >= 1.0 {
            return None;
        }
        let kc = 1.0 / (1.0 - g * g).sqrt();
        let den = den_sq(cs, cq);
        let d_s = -kc * 4.0 * cs * (d - cq * cq) / den;
        let d_q = -kc * 4.0 * cq * (cs * cs - d) / den;
        // Mean-value remainder: |e| <= |[D] - grad(c)| . |delta|.
        let w_s = (gd.da_s.hi - d_s).max(d_s - gd.da_s.lo).max(0.0) * hs;
        let w_q = (gd.da_q.hi - d_q).max(d_q - gd.da_q.lo).max(0.0) * hq;
        let w_mv = (w_s + w_q) * (1.0 + 1e-9) + 1e-15;
        let (e_lo, e_hi, (h_ss, h_qq), cross) = lagrange_remainder(s, qa, gr, &gd, (hs, hq));
        let e = if (e_lo - e_hi).is_finite() {
            Interval::new(
                (e_lo * (1.0 + 1e-9) - 1e-15).max(-w_mv),
                (e_hi * (1.0 + 1e-9) + 1e-15).min(w_mv),
            )
        } else {
            Interval::new(-w_mv, w_mv)
        };
        let share = if e.hi - e.lo < 2.0 * w_mv {
            (
                0.5 * h_ss.mag() * hs * hs + cross,
                0.5 * h_qq.mag() * hq * hq + cross,
            )
        } else {
            (w_s, w_q)
        };
        Some(CentredRow {
            a_c: g.acos() - PI - t,
            d_s,
            d_q,
            e,
            share,
        })
    }

    /// The row of posture `i` where `|g_i|` comes so close to 1 on the box
    /// that the gradient of `a_i` is unbounded (the posture at its reach
    /// limit). `acos` is convex on `[-1, 0]` and concave on `[0, 1]`, so on
    /// the range `G` of `g` over the box (within one of them) it lies between
    /// its chord over `G` and the tangent of the chord's slope `k`:
    /// `acos g` in `k g + [c_lo, c_hi]`. With the centred form of `g` itself
    /// (smooth while `s > |q|`), `g = g(c) + grad g(c) . delta + e_g` with the
    /// mean-value remainder `|e_g| <= |[grad g] - grad g(c)| . |delta|`, that
    /// is an affine form of `a_i` with a remainder of the chord's gap plus
    /// `|k| |e_g|`. Points with `g` outside `[-1, 1]` are out of reach, so the
    /// form needs to hold on `G` only. `None` where `G` straddles 0 or is empty.
    fn chord_row(
        &self,
        i: usize,
        s: Interval,
        q: Interval,
        qa: Interval,
        (cs, cq): (f64, f64),
        (hs, hq): (f64, f64),
    ) -> Option<CentredRow> {
        let (d, t) = (self.p.d[i], self.p.t[i]);
        let gr = self.g_rng[i];
        if !(gr.hi - gr.lo).is_finite() {
            return None;
        }
        // Widened past the rounding of the corner values (outside its
        // interval the chord of a convex function is below it).
        let glo = (gr.lo - 1e-12 * (1.0 + gr.lo.abs())).max(-1.0);
        let ghi = (gr.hi + 1e-12 * (1.0 + gr.hi.abs())).min(1.0);
        let (convex, concave) = (ghi <= 0.0, glo >= 0.0);
        if !(glo < ghi && (convex || concave)) {
            return None;
        }
        let (flo, fhi) = (glo.acos(), ghi.acos());
        let k = (fhi - flo) / (ghi - glo);
        if !(k < 0.0 && k.is_finite()) {
            return None;
        }
        // The tangent point: acos'(g*) = -1 / sqrt(1 - g*^2) = k. A rounding
        // error in g* moves the tangent's offset by second order only.
        let root = (1.0 - 1.0 / (k * k)).max(0.0).sqrt();
        let gstar = if convex { -root } else { root }.clamp(glo, ghi);
        let tangent = gstar.acos() - k * gstar;
        let chord = flo - k * glo;
        let (c_lo, c_hi) = if convex {
            (tangent, chord)
        } else {
            (chord, tangent)
        };
        let (gs_rng, gq_rng) = g_gradients(s, q, qa, d);
        let gc = g_sq(cs, cq, d);
        let den = den_sq(cs, cq);
        let gs_c = 4.0 * cs * (d - cq * cq) / den;
        let gq_c = 4.0 * cq * (cs * cs - d) / den;
        if !(gs_c.is_finite() && gq_c.is_finite() && gc.is_finite()) {
            return None;
        }
        let dev = |r: Interval, c: f64| (r.hi - c).max(c - r.lo).max(0.0);
        let (es, eq) = (dev(gs_rng, gs_c) * hs, dev(gq_rng, gq_c) * hq);
        let eg = (es + eq) * (1.0 + 1e-9) + 1e-15 + 4.0 * f64::EPSILON * gc.abs();
        let allow = 1e-13 * (1.0 + k.abs());
        let ka = k.abs();
        let e = Interval::new(c_lo - ka * eg - allow, c_hi + ka * eg + allow);
        // The split: the chord's gap in the proportion of the g range's
        // extent along s and q, and each side's part of e_g.
        let (ps, pq) = (gs_c.abs() * hs, gq_c.abs() * hq);
        let fs = if ps + pq > 0.0 { ps / (ps + pq) } else { 0.5 };
        let gap = c_hi - c_lo;
        Some(CentredRow {
            a_c: k * gc - PI - t,
            d_s: k * gs_c,
            d_q: k * gq_c,
            e,
            share: (gap * fs + ka * es, gap * (1.0 - fs) + ka * eq),
        })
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
}
