//! Incumbents: a candidate `(r1, r2)` with its best feasible `phi`, checked
//! with the exact feasible set of the family.

use super::interval::Interval;
use super::phi::beta_interval;
use super::vertex;
use super::{Incumbent, Solver};
use crate::family;
use crate::problem::STRICT_MARGIN_MM;
use crate::residual;

/// Evenly spaced `phi` tried when a relation or Eq 7-10 cuts the best one.
const SCAN: usize = 8;

/// Members sampled by the cheap sufficient feasibility test during the scan.
const POINTS: usize = 9;

/// Bisection steps from the best scanned `phi` towards the unconstrained best.
const REFINE_STEPS: usize = 30;

/// Trust-region steps of one [`Solver::polish`].
const POLISH_STEPS: usize = 24;

/// [`Solver::polish`] stops when the trust region is narrower than this along `s`, mm.
const POLISH_END_MM: f64 = 1e-8;

impl Solver<'_> {
    /// A local solve from the incumbent: trust-region steps (half-sides
    /// `(hs, hq)` in `(s, q)` at first, mm) on the affine model of a small box around it (the model the bounds build, with the
    /// linearised ends of `phi`, so its minimiser respects an active bound and
    /// relation), each minimiser tried as an incumbent; the region moves to
    /// an improvement and shrinks otherwise. The optimum is then found from the
    /// first few boxes instead of from boxes shrunk around it, and the search
    /// can drop the boxes whose bound is within the tolerance of it sooner.
    /// Nothing here is part of the certificate: every point is checked with
    /// the exact feasible set as any incumbent.
    pub(super) fn polish(&mut self, (mut hs, mut hq): (f64, f64), tol: f64) {
        let Some(mut b) = self.best else {
            return;
        };
        self.polishing = true;
        let mut shrunk = false;
        for _ in 0..POLISH_STEPS {
            if hs < POLISH_END_MM {
                break;
            }
            let (cs, cq) = (b.r1 + b.r2, b.r1 - b.r2);
            let s = Interval::new(cs - hs, cs + hs);
            let q = Interval::new(cq - hq, cq + hq);
            let Some(bd) = self.lower_bound(s, q, None, None) else {
                hs *= 0.25;
                hq *= 0.25;
                continue;
            };
            if self.closes(bd.lb, tol) {
                // Nothing in the region beats the incumbent by the tolerance.
                break;
            }
            // An improvement by a tenth of the tolerance moves the region;
            // a smaller one is kept but shrinks it.
            let improved = bd.guess.is_some_and(|(x, y)| {
                self.in_root(x, y)
                    && self.try_point(x, y).is_some()
                    && self
                        .best
                        .is_some_and(|n| self.gap(b.value, n.value) > 0.1 * tol)
            });
            if improved && !shrunk {
                // Walk faster until the model first fails.
                hs *= 2.0;
                hq *= 2.0;
            } else if !improved {
                shrunk = true;
                hs *= 0.25;
                hq *= 0.25;
            }
            b = self.best.unwrap_or(b);
        }
        self.polishing = false;
    }

    /// Tries `(r1, r2)` as an incumbent; returns its objective when feasible
    /// (and makes it the incumbent when it is the best so far).
    pub(super) fn try_point(&mut self, r1: f64, r2: f64) -> Option<f64> {
        if !(r1 > 0.0 && r2 > 0.0) {
            return None;
        }
        let mut a = core::mem::take(&mut self.buf);
        let out = if residual::a_values(self.p, r1, r2, &mut a) {
            self.feasible_phi_and_value(&a, r1, r2)
        } else {
            None
        };
        self.buf = a;
        let (phi, value) = out?;
        if self.best.is_none_or(|b| value < b.value) {
            self.best = Some(Incumbent { r1, r2, phi, value });
        }
        Some(value)
    }

    /// The best feasible `phi` at `(r1, r2)` (with residuals `a`) and its
    /// objective, or `None` when there is none or it cannot beat the incumbent.
    fn feasible_phi_and_value(&self, a: &[f64], r1: f64, r2: f64) -> Option<(f64, f64)> {
        // The best phi of all cannot beat the incumbent: neither can a feasible one.
        let free = residual::objective(a, residual::best_phi(a, self.obj), self.obj);
        if self.best.is_some_and(|b| free >= b.value) {
            return None;
        }
        let [c2, c3] = self.betas();
        // Shrunk by the strict margin, so that the clipped phi passes the exact test.
        let m = 1.01 * STRICT_MARGIN_MM;
        let mut range = beta_interval(r1, c2.shrunk(m)) + beta_interval(r2, c3.shrunk(m));
        // Where a bound and a relation meet, the end in closed form (tightened
        // by the margin too): where it is attained the clipped phi passes the
        // exact test at once, with no search.
        for v in &self.vertices {
            if let Some(e) = v.at([r1, r2], m) {
                if v.upper {
                    range.hi = range.hi.min(e);
                } else {
                    range.lo = range.lo.max(e);
                }
            }
        }
        // Eq 8 (sin phi below u), where the range lies on one side of 90 deg.
        let (half_pi, l1) = (core::f64::consts::FRAC_PI_2, self.p.l1_mm);
        if range.lo >= half_pi {
            if let Some(e) = vertex::eq8_at(l1, r1, r2, true, m) {
                range.lo = range.lo.max(e);
            }
        } else if range.hi <= half_pi
            && let Some(e) = vertex::eq8_at(l1, r1, r2, false, m)
        {
            range.hi = range.hi.min(e);
        }
        if range.is_empty() {
            return None;
        }
        let phi0 = residual::best_phi(a, self.obj).clamp(range.lo, range.hi);
        // No feasible phi does better than phi0: skip hopeless points.
        let floor = residual::objective(a, phi0, self.obj);
        if self.best.is_some_and(|b| floor >= b.value) {
            return None;
        }
        self.best_feasible_phi(a, r1, r2, phi0, range.lo, range.hi)
            .map(|phi| (phi, residual::objective(a, phi, self.obj)))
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
        if self.polishing {
            // A local solve tries many points: only the closed-form phi.
            return None;
        }
        // A relation or Eq 7-10 cuts phi0: scan, then refine towards phi0, with
        // the cheap sufficient test, else the exact one (where the family is
        // nearly pinned, the sampled members miss the few feasible ones).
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
        for _ in 0..REFINE_STEPS {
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
