//! The range of `phi = beta2 + beta3` on a box: the `beta` intervals the
//! bounds allow, the search over `(beta2, beta3)` cells that narrows it with
//! the relations and Eqs 7, 8, 10, and the linearised bound-limited ends.

use super::interval::Interval;
use super::{Solver, bounds::Linear};
use core::f64::consts::FRAC_PI_2;

/// Cell evaluations per end of the phi enclosure on a box.
const PHI_END_STEPS: usize = 128;

/// Cells kept for the sub-boxes ([`PhiCells`]) at most; beyond, they start
/// from the hull (the cells left in a queue pile up from box to box).
const MAX_KEPT_CELLS: usize = 64;

/// The bounds on `r sin beta` (`h1` or `h3`) and `r cos beta` (`h2` or `h4`)
/// of one side of the linkage, mm.
#[derive(Debug, Clone, Copy)]
pub(super) struct SinCosBounds {
    pub sin: Interval,
    pub cos: Interval,
}

impl SinCosBounds {
    /// Both ranges shrunk by `m` at each end.
    pub fn shrunk(self, m: f64) -> Self {
        let s = |i: Interval| Interval::new(i.lo + m, i.hi - m);
        SinCosBounds {
            sin: s(self.sin),
            cos: s(self.cos),
        }
    }
}

/// `[lo, hi]` of `beta` for which `r sin beta` and `r cos beta` lie in `b`.
pub(super) fn beta_interval(r: f64, b: SinCosBounds) -> Interval {
    let asin = |x: f64| x.min(1.0).asin();
    let acos = |x: f64| x.min(1.0).acos();
    let lo = asin(b.sin.lo / r).max(acos(b.cos.hi / r));
    let hi = asin(b.sin.hi / r).min(acos(b.cos.lo / r));
    Interval::new(lo, hi)
}

/// The `min` over `r` in `rr` of the lower end and the `max` of the upper
/// end of [`beta_interval`].
fn beta_hull(rr: Interval, b: SinCosBounds) -> Interval {
    let asin = |x: f64| x.min(1.0).asin();
    let acos = |x: f64| x.min(1.0).acos();
    let (ra, rb) = (rr.lo, rr.hi);
    let (ls, hs, lc, hc) = (b.sin.lo, b.sin.hi, b.cos.lo, b.cos.hi);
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
    Interval::new(lo, hi)
}

/// The sines and cosines of `beta` at the two ends of an interval.
#[derive(Debug, Clone, Copy)]
pub(super) struct EndTrig {
    pub sin: [f64; 2],
    pub cos: [f64; 2],
}

/// A `(beta2, beta3)` cell with the sines and cosines of its ends, kept so
/// that a split computes one `sin_cos` only.
#[derive(Debug, Clone, Copy)]
pub(super) struct BetaCell {
    x: Interval,
    tx: EndTrig,
    y: Interval,
    ty: EndTrig,
}

impl BetaCell {
    fn new(x: Interval, y: Interval) -> Self {
        let trig = |a: Interval| {
            let ((s0, c0), (s1, c1)) = (a.lo.sin_cos(), a.hi.sin_cos());
            EndTrig {
                sin: [s0, s1],
                cos: [c0, c1],
            }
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
        let side = |a: Interval, t: EndTrig, d: f64| {
            if upper {
                let (sm, cm) = (a.hi - d).sin_cos();
                let t = EndTrig {
                    sin: [sm, t.sin[1]],
                    cos: [cm, t.cos[1]],
                };
                (Interval::new(a.hi - d, a.hi), t)
            } else {
                let (sm, cm) = (a.lo + d).sin_cos();
                let t = EndTrig {
                    sin: [t.sin[0], sm],
                    cos: [t.cos[0], cm],
                };
                (Interval::new(a.lo, a.lo + d), t)
            }
        };
        let (x, tx) = side(self.x, self.tx, dx);
        let (y, ty) = side(self.y, self.ty, dy);
        BetaCell { x, tx, y, ty }
    }

    /// The two halves across the longer side.
    fn halves(&self) -> [BetaCell; 2] {
        let split = |a: Interval, t: EndTrig| {
            let [lo, hi] = a.halves();
            let (sm, cm) = lo.hi.sin_cos();
            [
                (
                    lo,
                    EndTrig {
                        sin: [t.sin[0], sm],
                        cos: [t.cos[0], cm],
                    },
                ),
                (
                    hi,
                    EndTrig {
                        sin: [sm, t.sin[1]],
                        cos: [cm, t.cos[1]],
                    },
                ),
            ]
        };
        if self.x.width() >= self.y.width() {
            split(self.x, self.tx).map(|(x, tx)| BetaCell { x, tx, ..*self })
        } else {
            split(self.y, self.ty).map(|(y, ty)| BetaCell { y, ty, ..*self })
        }
    }

    /// The bound of this cell on the upper end of `beta2 + beta3` (or, negated,
    /// on the lower end): the key of the search.
    fn key(&self, upper: bool) -> f64 {
        if upper {
            self.x.hi + self.y.hi
        } else {
            -(self.x.lo + self.y.lo)
        }
    }
}

/// A cell's key and its index in [`CellQueue::cells`], ordered by the key
/// alone (the queue of [`Solver::phi_end`] pops the largest).
#[derive(Debug, Clone, Copy)]
pub(super) struct Keyed(f64, usize);

impl PartialEq for Keyed {
    fn eq(&self, o: &Self) -> bool {
        self.0.total_cmp(&o.0).is_eq()
    }
}
impl Eq for Keyed {}
impl PartialOrd for Keyed {
    fn partial_cmp(&self, o: &Self) -> Option<core::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Keyed {
    fn cmp(&self, o: &Self) -> core::cmp::Ordering {
        self.0.total_cmp(&o.0)
    }
}

/// The queue of the cell search: the heap holds keys and indices, the cells
/// stay where they were pushed (a heap of whole cells moved 100 bytes per
/// step of every sift).
#[derive(Debug, Default)]
pub(super) struct CellQueue {
    heap: std::collections::BinaryHeap<Keyed>,
    cells: Vec<BetaCell>,
}

impl CellQueue {
    fn clear(&mut self) {
        self.heap.clear();
        self.cells.clear();
    }

    fn push(&mut self, c: BetaCell, key: f64) {
        self.heap.push(Keyed(key, self.cells.len()));
        self.cells.push(c);
    }

    /// The cell with the largest key, and the key.
    fn pop(&mut self) -> Option<(BetaCell, f64)> {
        let Keyed(key, i) = self.heap.pop()?;
        Some((self.cells[i], key))
    }

    /// The largest key left.
    fn peek_key(&self) -> Option<f64> {
        self.heap.peek().map(|k| k.0)
    }

    /// The cells left in the queue.
    fn remaining(&self) -> impl Iterator<Item = BetaCell> + '_ {
        self.heap.iter().map(|k| self.cells[k.1])
    }
}

/// The cells that the searches for the two ends of `phi` on a box ended
/// with: those left in the queue and the one that gave the end. Together
/// they cover every `(beta2, beta3)` that may be feasible on the box (the
/// rest was proven infeasible there, so also on any box inside it), so the
/// searches on its sub-boxes start from them instead of from the hull.
#[derive(Debug, Default)]
pub(super) struct PhiCells {
    upper: Vec<BetaCell>,
    lower: Vec<BetaCell>,
}

/// What the constraints do on a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum CellState {
    /// They fail at every point.
    Nowhere,
    /// Undecided.
    Maybe,
    /// They hold at every point.
    Everywhere,
}

impl Solver<'_> {
    /// The bounds of the two sides of the linkage: `(h1, h2)` and `(h3, h4)`.
    pub(super) fn betas(&self) -> [SinCosBounds; 2] {
        let b = &self.p.bounds.h_mm;
        let side = |s: (f64, f64), c: (f64, f64)| SinCosBounds {
            sin: Interval::new(s.0, s.1),
            cos: Interval::new(c.0, c.1),
        };
        [side(b[0], b[1]), side(b[2], b[3])]
    }

    /// The hulls of `beta2` over `r1` and of `beta3` over `r2`, or `None`
    /// when either is empty (the bounds exclude the box).
    pub(super) fn beta_hulls(&self, r1: Interval, r2: Interval) -> Option<(Interval, Interval)> {
        let [c2, c3] = self.betas();
        let (b2, b3) = (beta_hull(r1, c2), beta_hull(r2, c3));
        (!b2.is_empty() && !b3.is_empty()).then_some((b2, b3))
    }

    /// `Plo(r) = lo2(r1) + lo3(r2)` bounded below and `Phi(r) = hi2(r1) + hi3(r2)`
    /// bounded above by affine functions of `delta = (s, q) - centre` plus/minus
    /// a remainder, on the branch of each `max`/`min` largest/smallest at the
    /// centre (a max is above each of its branches, a min below). `r1`, `r2`
    /// are the ranges of the box's points in the root box. `None` where a
    /// branch is singular or clamped on the box.
    pub(super) fn phi_bounds_linear(
        &self,
        s: Interval,
        q: Interval,
        r1: Interval,
        r2: Interval,
    ) -> (Option<Linear>, Option<Linear>) {
        let [c2, c3] = self.betas();
        let (cs, cq) = (s.mid(), q.mid());
        let (k1, k2) = (0.5 * (cs + cq), 0.5 * (cs - cq));
        let pick = |lower: bool, b: SinCosBounds, c: f64, ri: Interval| {
            // lower end: max(asin(ls/r), acos(hc/r)); upper end: min(asin(hs/r), acos(lc/r)).
            let (a, b) = if lower {
                (
                    branch(true, b.sin.lo, c, ri),
                    branch(false, b.cos.hi, c, ri),
                )
            } else {
                (
                    branch(true, b.sin.hi, c, ri),
                    branch(false, b.cos.lo, c, ri),
                )
            };
            match (a, b) {
                (Some(x), Some(y)) => Some(if (x.0 >= y.0) == lower { x } else { y }),
                (x, y) => x.or(y),
            }
        };
        // r1 - k1 = (ds + dq) / 2, r2 - k2 = (ds - dq) / 2.
        let combine = |x: Option<(f64, f64, f64)>, y: Option<(f64, f64, f64)>| {
            let (x, y) = (x?, y?);
            Some(Linear {
                value: x.0 + y.0,
                ds: 0.5 * (x.1 + y.1),
                dq: 0.5 * (x.1 - y.1),
                rem: x.2 + y.2,
            })
        };
        let mut lo = combine(pick(true, c2, k1, r1), pick(true, c3, k2, r2));
        let mut hi = combine(pick(false, c2, k1, r1), pick(false, c3, k2, r2));
        // Each vertex bound holds everywhere too: keep the tightest at the centre.
        for v in &self.vertices {
            // Only a bound tighter at the centre is linearised.
            let Some(at) = v.at([k1, k2], 0.0) else {
                continue;
            };
            let cur = if v.upper { hi } else { lo };
            if cur.is_some_and(|h| {
                if v.upper {
                    at >= h.value
                } else {
                    at <= h.value
                }
            }) {
                continue;
            }
            let Some(l) = v.linear([k1, k2], [r1, r2]) else {
                continue;
            };
            if v.upper {
                if hi.is_none_or(|h| l.value < h.value) {
                    hi = Some(l);
                }
            } else if lo.is_none_or(|h| l.value > h.value) {
                lo = Some(l);
            }
        }
        (lo, hi)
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
    pub(super) fn grid_phi(
        &self,
        r1: Interval,
        r2: Interval,
        b2: Interval,
        b3: Interval,
    ) -> Option<Interval> {
        let b2 = Interval::new(b2.lo, b2.hi.min(FRAC_PI_2));
        let b3 = Interval::new(b3.lo, b3.hi.min(FRAC_PI_2));
        let root = BetaCell::new(b2, b3);
        match self.cell(r1, r2, &root) {
            CellState::Everywhere => return Some(b2 + b3),
            CellState::Nowhere => return None,
            CellState::Maybe => {}
        }
        // Resolution: the box's own size, as an angle.
        let eps = (r1.width() / r1.lo).max(r2.width() / r2.lo).max(1e-10);
        let warm = self.warm_cells.take();
        let (wu, wl) = warm.as_deref().map_or((&[][..], &[][..]), |w| {
            (w.upper.as_slice(), w.lower.as_slice())
        });
        let mut out = PhiCells::default();
        let hi = self.phi_end(r1, r2, root, true, eps, wu, &mut out.upper)?;
        let lo = self.phi_end(r1, r2, root, false, eps, wl, &mut out.lower)?;
        if out.upper.len() + out.lower.len() <= MAX_KEPT_CELLS {
            self.new_cells.set(Some(std::rc::Rc::new(out)));
        }
        // The cells of a larger box may reach past this box's hull.
        let (hi, lo) = (hi.min(root.key(true)), lo.max(-root.key(false)));
        // For a non-empty set lo <= min <= max <= hi; crossed ends prove it empty.
        (lo <= hi).then_some(Interval::new(lo, hi))
    }

    /// The upper (`upper = true`) or lower end of `beta2 + beta3` over the
    /// possibly feasible cells (see [`Solver::grid_phi`]).
    fn phi_end(
        &self,
        r1: Interval,
        r2: Interval,
        root: BetaCell,
        upper: bool,
        eps: f64,
        warm: &[BetaCell],
        keep: &mut Vec<BetaCell>,
    ) -> Option<f64> {
        let sign = |b: f64| if upper { b } else { -b };
        // The search below returns the corner of the hull (its best bound)
        // when the cells at that corner are not excluded, which the tests
        // decide monotonically (a cell inside one not excluded is not
        // excluded): try a corner cell below the resolution first.
        let (dx, dy) = (
            (0.5 * eps).min(root.x.width()),
            (0.5 * eps).min(root.y.width()),
        );
        let corner = root.corner(upper, dx, dy);
        if self.cell(r1, r2, &corner) != CellState::Nowhere {
            return Some(sign(root.key(upper)));
        }
        let mut cells = core::mem::take(&mut *self.cells.borrow_mut());
        cells.clear();
        if warm.is_empty() {
            cells.push(root, root.key(upper));
        } else {
            for c in warm {
                cells.push(*c, c.key(upper));
            }
        }
        let mut end = None;
        for _ in 0..PHI_END_STEPS {
            // The cell with the best bound.
            let Some((c, bound)) = cells.pop() else {
                break;
            };
            let st = self.cell(r1, r2, &c);
            if st == CellState::Nowhere {
                continue;
            }
            if st == CellState::Everywhere || c.x.width().max(c.y.width()) < eps {
                end = Some(bound);
                keep.push(c);
                break;
            }
            for half in c.halves() {
                cells.push(half, half.key(upper));
            }
        }
        // Budget spent: the best remaining bound is still valid.
        let end = end.or_else(|| cells.peek_key().filter(|b| b.is_finite()));
        keep.extend(cells.remaining());
        *self.cells.borrow_mut() = cells;
        end.map(sign)
    }

    /// Whether the constraints can hold somewhere / hold everywhere on a cell
    /// of `(r1, r2, beta2, beta3)`; `beta`s in `[0, 90 deg]` (sin increasing,
    /// cos decreasing there).
    fn cell(&self, r1: Interval, r2: Interval, c: &BetaCell) -> CellState {
        let p = self.p;
        let bnd = &p.bounds.h_mm;
        let l1 = p.l1_mm;
        let tol = 1e-9;
        let (x, y) = (c.x, c.y);
        let (sx, cx, sy, cy) = (c.tx.sin, c.tx.cos, c.ty.sin, c.ty.cos);
        let h = [
            Interval::new(r1.lo * sx[0], r1.hi * sx[1]),
            Interval::new(r1.lo * cx[1], r1.hi * cx[0]),
            Interval::new(r2.lo * sy[0], r2.hi * sy[1]),
            Interval::new(r2.lo * cy[1], r2.hi * cy[0]),
        ];
        // The bounds are already in the beta hulls (and so in the Minkowski
        // range of phi); here they can only rule a cell out, so they do not
        // decide `everywhere`.
        let mut everywhere = true;
        for k in 0..4 {
            if h[k].hi < bnd[k].0 - tol || h[k].lo > bnd[k].1 + tol {
                return CellState::Nowhere;
            }
        }
        for r in &p.relations {
            let (a, b) = (h[r.lhs.index()], h[r.rhs.index()]);
            if a.lo >= b.hi + tol {
                return CellState::Nowhere;
            }
            everywhere &= a.hi < b.lo;
        }
        // Eq 7: 2 l1 > h2 + h4.
        if h[1].lo + h[3].lo >= 2.0 * l1 + tol {
            return CellState::Nowhere;
        }
        everywhere &= h[1].hi + h[3].hi < 2.0 * l1;
        // Eq 10: h1 > h2 or h3 > h4.
        if h[0].hi + tol <= h[1].lo && h[2].hi + tol <= h[3].lo {
            return CellState::Nowhere;
        }
        everywhere &= h[0].lo > h[1].hi || h[2].lo > h[3].hi;
        // Eq 8: r1^2 + r2^2 + 2 r1 r2 sin(phi) < 4 l1^2, phi = beta2 + beta3 in [0, 180 deg].
        let (s0, s1) = (sx[0] * cy[0] + cx[0] * sy[0], sx[1] * cy[1] + cx[1] * sy[1]);
        let smin = s0.min(s1).max(0.0);
        let smax = if x.lo + y.lo <= FRAC_PI_2 && x.hi + y.hi >= FRAC_PI_2 {
            1.0
        } else {
            s0.max(s1)
        };
        if r1.lo * r1.lo + r2.lo * r2.lo + 2.0 * r1.lo * r2.lo * smin >= 4.0 * l1 * l1 + tol {
            return CellState::Nowhere;
        }
        everywhere &= r1.hi * r1.hi + r2.hi * r2.hi + 2.0 * r1.hi * r2.hi * smax < 4.0 * l1 * l1;
        if everywhere {
            CellState::Everywhere
        } else {
            CellState::Maybe
        }
    }
}

/// `(value at c, derivative at c, remainder over r in ri)` of `asin(x/r)`
/// (`asin = true`) or `acos(x/r)`:
/// `f(r) - f(c) - f'(c) (r - c) = (f'(xi) - f'(c)) (r - c)` with `xi` in
/// `hull(ri, c)`. `None` where the branch is singular on that hull.
pub(super) fn branch(asin: bool, x: f64, c: f64, ri: Interval) -> Option<(f64, f64, f64)> {
    let j = ri.hull_with(c);
    if !(j.lo > x * (1.0 + 1e-9) && x > 0.0) {
        return None;
    }
    let der = |rr: f64| x / (rr * (rr * rr - x * x).sqrt());
    // |derivative| is decreasing in r: range [der(j.hi), der(j.lo)].
    let (dl, dh, dc) = (der(j.hi), der(j.lo), der(c));
    let ext = (ri.hi - c).max(c - ri.lo).max(0.0);
    let w = (dh - dc).max(dc - dl) * ext * (1.0 + 1e-9) + 1e-15;
    Some(if asin {
        ((x / c).asin(), -dc, w)
    } else {
        ((x / c).acos(), dc, w)
    })
}
