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
    best: Option<(f64, f64, f64, f64)>,
}

/// Grid resolution for the relation / Eq 7-10 check on a box.
const GRID: usize = 6;

impl<'a> Solver<'a> {
    fn betas(&self) -> [(f64, f64, f64, f64); 2] {
        let b = &self.p.bounds.h_mm;
        [(b[0].0, b[0].1, b[1].0, b[1].1), (b[2].0, b[2].1, b[3].0, b[3].1)]
    }

    /// The lower bound of the objective on a box, or `None` if it is infeasible.
    fn lower_bound(&mut self, r1: (f64, f64), r2: (f64, f64)) -> Option<f64> {
        let p = self.p;
        self.lo_a.clear();
        self.hi_a.clear();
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
        }
        let [c2, c3] = self.betas();
        let b2 = beta_hull(r1.0, r1.1, c2.0, c2.1, c2.2, c2.3);
        let b3 = beta_hull(r2.0, r2.1, c3.0, c3.1, c3.2, c3.3);
        if b2.0 > b2.1 || b3.0 > b3.1 {
            return None;
        }
        let (plo, phi_hi) = self.grid_phi(r1, r2, b2, b3)?;
        Some(self.relaxed_min(plo, phi_hi))
    }

    /// The `phi` range of the `(beta2, beta3)` cells that may hold a feasible
    /// member, or `None` when no cell can.
    fn grid_phi(
        &self,
        r1: (f64, f64),
        r2: (f64, f64),
        b2: (f64, f64),
        b3: (f64, f64),
    ) -> Option<(f64, f64)> {
        let p = self.p;
        let bnd = &p.bounds.h_mm;
        let l1 = p.l1_mm;
        let (mut plo, mut phi) = (f64::INFINITY, f64::NEG_INFINITY);
        let w2 = (b2.1 - b2.0) / GRID as f64;
        let w3 = (b3.1 - b3.0) / GRID as f64;
        let tol = 1e-9;
        for i in 0..GRID {
            let (x0, x1) = (b2.0 + w2 * i as f64, b2.0 + w2 * (i + 1) as f64);
            let x1 = x1.min(FRAC_PI_2);
            let h1 = (r1.0 * x0.sin(), r1.1 * x1.sin());
            let h2 = (r1.0 * x1.cos(), r1.1 * x0.cos());
            if h1.1 < bnd[0].0 - tol || h1.0 > bnd[0].1 + tol {
                continue;
            }
            if h2.1 < bnd[1].0 - tol || h2.0 > bnd[1].1 + tol {
                continue;
            }
            for k in 0..GRID {
                let (y0, y1) = (b3.0 + w3 * k as f64, b3.0 + w3 * (k + 1) as f64);
                let y1 = y1.min(FRAC_PI_2);
                let h3 = (r2.0 * y0.sin(), r2.1 * y1.sin());
                let h4 = (r2.0 * y1.cos(), r2.1 * y0.cos());
                if h3.1 < bnd[2].0 - tol || h3.0 > bnd[2].1 + tol {
                    continue;
                }
                if h4.1 < bnd[3].0 - tol || h4.0 > bnd[3].1 + tol {
                    continue;
                }
                let h = [h1, h2, h3, h4];
                if p
                    .relations
                    .iter()
                    .any(|r| h[r.lhs.index()].0 >= h[r.rhs.index()].1 + tol)
                {
                    continue;
                }
                // Eq 7: 2 l1 > h2 + h4.
                if h2.0 + h4.0 >= 2.0 * l1 + tol {
                    continue;
                }
                // Eq 10: h1 > h2 or h3 > h4.
                if h1.1 + tol <= h2.0 && h3.1 + tol <= h4.0 {
                    continue;
                }
                // Eq 8: r1^2 + r2^2 + 2 r1 r2 sin(phi) < 4 l1^2, phi = beta2 + beta3 in [0, pi].
                let smin = (x0 + y0).sin().min((x1 + y1).sin()).max(0.0);
                if r1.0 * r1.0 + r2.0 * r2.0 + 2.0 * r1.0 * r2.0 * smin >= 4.0 * l1 * l1 + tol {
                    continue;
                }
                plo = plo.min(x0 + y0);
                phi = phi.max(x1 + y1);
            }
        }
        (plo <= phi).then_some((plo, phi))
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
                self.best_feasible_phi(&a, r1, r2, phi0, plo, phi_hi)
                    .map(|phi| (phi, residual::objective(&a, phi, self.obj)))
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
        if family::is_feasible(p, r1, r2, phi0) {
            return Some(phi0);
        }
        // A relation or Eq 7-10 cuts phi0: scan, then refine towards phi0.
        const SCAN: usize = 24;
        let mut found: Option<(f64, f64)> = None;
        for k in 0..=SCAN {
            let phi = plo + (phi_hi - plo) * k as f64 / SCAN as f64;
            if family::is_feasible(p, r1, r2, phi) {
                let v = residual::objective(a, phi, self.obj);
                if found.is_none_or(|(_, bv)| v < bv) {
                    found = Some((phi, v));
                }
            }
        }
        let (mut good, _) = found?;
        let mut bad = phi0;
        for _ in 0..40 {
            let m = 0.5 * (good + bad);
            if family::is_feasible(p, r1, r2, m) {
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
            s.try_point(0.5 * (c1.0 + c1.1), 0.5 * (c2.0 + c2.1));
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
