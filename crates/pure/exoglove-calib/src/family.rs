//! The one-parameter family of equally good `h` for a given `(r1, r2, phi)`,
//! and the exact set of its members that satisfy the bounds, the relations
//! and Eqs 7-10.
//!
//! Every member is `h1 = r1 sin b, h2 = r1 cos b, h3 = r2 sin(phi - b),
//! h4 = r2 cos(phi - b)` for `b = beta2`. Each bound, relation and Eq 7 is
//! `u cos b + v sin b + s >= 0`: a sinusoid in `b`, whose super-level set is
//! found from its roots in closed form. Eq 10 is a union of two such sets;
//! Eqs 8 and 9 depend on `(r1, r2, phi)` only. So the feasible `b` form a
//! finite union of intervals, computed exactly, which gives both the exact
//! feasibility test and the identifiability report (the range of each `h`).

use crate::problem::{Prepared, STRICT_MARGIN_MM};
use core::f64::consts::FRAC_PI_2;
use exoglove_core::Geometry;

/// Intervals held without allocating (the feasible set of a family is
/// rarely more than a few; more spill into a `Vec`).
const INLINE: usize = 16;

/// A sorted list of disjoint closed intervals.
#[derive(Debug, Clone, Default)]
pub(crate) struct IntervalSet {
    len: usize,
    inline: [(f64, f64); INLINE],
    spill: Vec<(f64, f64)>,
}

impl PartialEq for IntervalSet {
    fn eq(&self, o: &Self) -> bool {
        self.iter().eq(o.iter())
    }
}

impl IntervalSet {
    pub fn single(lo: f64, hi: f64) -> Self {
        let mut out = IntervalSet::default();
        if lo <= hi {
            out.push((lo, hi));
        }
        out
    }

    /// The set of the given intervals (sorted, disjoint).
    #[cfg(test)]
    pub fn from_slice(v: &[(f64, f64)]) -> Self {
        let mut out = IntervalSet::default();
        for x in v {
            out.push(*x);
        }
        out
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.len
    }

    /// The `i`-th interval.
    pub fn get(&self, i: usize) -> (f64, f64) {
        if i < INLINE {
            self.inline[i]
        } else {
            self.spill[i - INLINE]
        }
    }

    /// The intervals in order.
    pub fn iter(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        (0..self.len).map(|i| self.get(i))
    }

    fn push(&mut self, x: (f64, f64)) {
        if self.len < INLINE {
            self.inline[self.len] = x;
        } else {
            self.spill.push(x);
        }
        self.len += 1;
    }

    fn last_mut(&mut self) -> Option<&mut (f64, f64)> {
        match self.len {
            0 => None,
            n if n <= INLINE => Some(&mut self.inline[n - 1]),
            _ => self.spill.last_mut(),
        }
    }

    pub fn intersect(&self, o: &IntervalSet) -> IntervalSet {
        let mut out = IntervalSet::default();
        let (mut i, mut k) = (0, 0);
        while i < self.len && k < o.len {
            let (a, b) = self.get(i);
            let (c, d) = o.get(k);
            let lo = a.max(c);
            let hi = b.min(d);
            if lo <= hi {
                out.push((lo, hi));
            }
            if b < d {
                i += 1;
            } else {
                k += 1;
            }
        }
        out
    }

    pub fn union(&self, o: &IntervalSet) -> IntervalSet {
        // Merge the two sorted lists.
        let mut out = IntervalSet::default();
        let (mut i, mut k) = (0, 0);
        while i < self.len || k < o.len {
            let next = if k >= o.len || (i < self.len && self.get(i).0 <= o.get(k).0) {
                i += 1;
                self.get(i - 1)
            } else {
                k += 1;
                o.get(k - 1)
            };
            match out.last_mut() {
                Some(last) if next.0 <= last.1 => last.1 = last.1.max(next.1),
                _ => out.push(next),
            }
        }
        out
    }
}

/// `{b in [dom.0, dom.1] : u cos b + v sin b + s >= 0}`, exactly (up to rounding
/// of the roots).
pub(crate) fn superlevel(u: f64, v: f64, s: f64, dom: (f64, f64)) -> IntervalSet {
    let f = |b: f64| u * b.cos() + v * b.sin() + s;
    let r = u.hypot(v);
    if r <= 0.0 || s >= r {
        return if s >= 0.0 || s >= r {
            IntervalSet::single(dom.0, dom.1)
        } else {
            IntervalSet::default()
        };
    }
    if s < -r {
        return IntervalSet::default();
    }
    // Roots of r cos(b - psi) = -s.
    let psi = v.atan2(u);
    let w = (-s / r).clamp(-1.0, 1.0).acos();
    // The domain's ends and the roots inside it (at most 5 of each base).
    let mut buf = [0.0; 12];
    buf[0] = dom.0;
    buf[1] = dom.1;
    let mut n = 2;
    for base in [psi + w, psi - w] {
        for k in -2..=2 {
            let b = base + f64::from(k) * 2.0 * core::f64::consts::PI;
            if b > dom.0 && b < dom.1 {
                buf[n] = b;
                n += 1;
            }
        }
    }
    let pts = &mut buf[..n];
    pts.sort_by(f64::total_cmp);
    let mut out = IntervalSet::default();
    for win in pts.windows(2) {
        let (a, b) = (win[0], win[1]);
        if b <= a {
            continue;
        }
        if f(0.5 * (a + b)) >= 0.0 {
            match out.last_mut() {
                Some(last) if last.1 >= a => last.1 = b,
                _ => out.push((a, b)),
            }
        }
    }
    if out.is_empty() && dom.0 >= dom.1 && f(dom.0) >= 0.0 {
        out.push(dom);
    }
    out
}

/// `(u_k, v_k)` with `h_k(b) = u_k cos b + v_k sin b`.
fn coefficients(r1: f64, r2: f64, phi: f64) -> [(f64, f64); 4] {
    let (sp, cp) = phi.sin_cos();
    [
        (0.0, r1),
        (r1, 0.0),
        (r2 * sp, -r2 * cp),
        (r2 * cp, r2 * sp),
    ]
}

/// The family member at `b`.
pub(crate) fn member(r1: f64, r2: f64, phi: f64, b: f64) -> [f64; 4] {
    let c = coefficients(r1, r2, phi);
    let (sb, cb) = b.sin_cos();
    c.map(|(u, v)| u * cb + v * sb)
}

/// Eqs 8 and 9, which depend on `(r1, r2, phi)` only, with margin `m`.
pub(crate) fn eq8_eq9_hold(l1: f64, r1: f64, r2: f64, phi: f64, m: f64) -> bool {
    let ac90 = (r1 * r1 + r2 * r2 + 2.0 * r1 * r2 * phi.sin())
        .max(0.0)
        .sqrt();
    2.0 * l1 - ac90 >= m && r1 + r2 - ac90 >= m
}

/// The exact set of `b in [0, 90 deg]` whose family member satisfies the
/// bounds, the relations and Eqs 7-10, each with margin `m` (mm).
pub(crate) fn feasible_b(p: &Prepared, r1: f64, r2: f64, phi: f64, m: f64) -> IntervalSet {
    if !(r1 > 0.0 && r2 > 0.0 && phi.is_finite() && eq8_eq9_hold(p.l1_mm, r1, r2, phi, m)) {
        return IntervalSet::default();
    }
    let dom = (0.0, FRAC_PI_2);
    let c = coefficients(r1, r2, phi);
    let mut set = IntervalSet::single(dom.0, dom.1);
    for (k, (lo, hi)) in p.bounds.h_mm.iter().enumerate() {
        let (u, v) = c[k];
        set = set.intersect(&superlevel(u, v, -(lo + m), dom));
        if set.is_empty() {
            return set;
        }
        set = set.intersect(&superlevel(-u, -v, hi - m, dom));
        if set.is_empty() {
            return set;
        }
    }
    for rel in &p.relations {
        let (ua, va) = c[rel.lhs.index()];
        let (ub, vb) = c[rel.rhs.index()];
        set = set.intersect(&superlevel(ub - ua, vb - va, -m, dom));
        if set.is_empty() {
            return set;
        }
    }
    // Eq 7: 2 l1 - h2 - h4 >= m.
    set = set.intersect(&superlevel(
        -c[1].0 - c[3].0,
        -c[1].1 - c[3].1,
        2.0 * p.l1_mm - m,
        dom,
    ));
    if set.is_empty() {
        return set;
    }
    // Eq 10: h1 - h2 >= m or h3 - h4 >= m.
    let e10 = superlevel(c[0].0 - c[1].0, c[0].1 - c[1].1, -m, dom).union(&superlevel(
        c[2].0 - c[3].0,
        c[2].1 - c[3].1,
        -m,
        dom,
    ));
    set.intersect(&e10)
}

/// A sufficient test, cheaper than [`is_feasible`]: one of `points` members
/// spread over the `b` interval allowed by the bounds (the middle first)
/// passes every constraint with margin.
pub(crate) fn quick_feasible(p: &Prepared, r1: f64, r2: f64, phi: f64, points: usize) -> bool {
    let m = STRICT_MARGIN_MM;
    if !eq8_eq9_hold(p.l1_mm, r1, r2, phi, m) {
        return false;
    }
    let b = &p.bounds.h_mm;
    let asin = |x: f64| x.clamp(-1.0, 1.0).asin();
    let acos = |x: f64| x.clamp(-1.0, 1.0).acos();
    // beta2 from h1, h2 bounds; beta3 = phi - beta2 from h3, h4 bounds.
    let lo = asin((b[0].0 + m) / r1)
        .max(acos((b[1].1 - m) / r1))
        .max(phi - asin((b[2].1 - m) / r2).min(acos((b[3].0 + m) / r2)));
    let hi = asin((b[0].1 - m) / r1)
        .min(acos((b[1].0 + m) / r1))
        .min(phi - asin((b[2].0 + m) / r2).max(acos((b[3].1 - m) / r2)));
    if lo.is_nan() || hi.is_nan() || lo > hi {
        return false;
    }
    // The middle first, then `points - 1` more spread over the interval.
    (0..points.max(1)).any(|k| {
        let f = if k == 0 {
            0.5
        } else {
            (k as f64 - 0.5) / (points - 1) as f64
        };
        let h = member(r1, r2, phi, lo + f * (hi - lo));
        let ok_bounds = h
            .iter()
            .zip(b)
            .all(|(x, (l, u))| *x >= l + 0.5 * m && *x <= u - 0.5 * m);
        ok_bounds
            && p.relations.iter().all(|r| r.margin_mm(&h) >= m)
            && 2.0 * p.l1_mm - h[1] - h[3] >= m
            && (h[0] - h[1] >= m || h[2] - h[3] >= m)
    })
}

/// A member found by the sampling of [`quick_feasible`] that passes the strict
/// check, reported with a zero-width range (the family is pinned there).
fn pinned_member(p: &Prepared, r1: f64, r2: f64, phi: f64) -> Option<Choice> {
    let m = STRICT_MARGIN_MM;
    let b = &p.bounds.h_mm;
    let asin = |x: f64| x.clamp(-1.0, 1.0).asin();
    let acos = |x: f64| x.clamp(-1.0, 1.0).acos();
    for (a, c) in [(r1, r2), (r2, r1)] {
        let lo = asin((b[0].0 + m) / a)
            .max(acos((b[1].1 - m) / a))
            .max(phi - asin((b[2].1 - m) / c).min(acos((b[3].0 + m) / c)));
        let hi = asin((b[0].1 - m) / a)
            .min(acos((b[1].0 + m) / a))
            .min(phi - asin((b[2].0 + m) / c).max(acos((b[3].1 - m) / c)));
        if lo.is_nan() || hi.is_nan() || lo > hi {
            continue;
        }
        for k in 0..=16 {
            let h = member(a, c, phi, lo + (hi - lo) * f64::from(k) / 16.0);
            if strict_violation(p, &h).is_none() {
                return Some(Choice {
                    h_mm: h,
                    r1: a,
                    r2: c,
                    phi,
                    h_range_mm: h.map(|x| (x, x)),
                });
            }
        }
    }
    None
}

/// Whether any family member of `(r1, r2, phi)` is feasible.
pub(crate) fn is_feasible(p: &Prepared, r1: f64, r2: f64, phi: f64) -> bool {
    !feasible_b(p, r1, r2, phi, STRICT_MARGIN_MM).is_empty()
}

/// The strict check every returned `h` passes: inside the closed bounds,
/// every relation and each of Eqs 7-10 strictly true (core's tolerance).
/// Returns what fails.
pub(crate) fn strict_violation(p: &Prepared, h: &[f64; 4]) -> Option<String> {
    if h.iter().any(|v| !v.is_finite()) {
        return Some("finiteness".into());
    }
    for (k, (lo, hi)) in p.bounds.h_mm.iter().enumerate() {
        if !(*lo <= h[k] && h[k] <= *hi) {
            return Some(format!(
                "bounds_mm.h{}: {} not in [{lo}, {hi}]",
                k + 1,
                h[k]
            ));
        }
    }
    for r in &p.relations {
        if r.margin_mm(h) <= exoglove_core::constraints::MARGIN_TOLERANCE_MM {
            return Some(format!("relation {r}"));
        }
    }
    let g = Geometry::new(p.l1_mm, *h);
    if let Some((c, margin)) = g.constraints().violations().next() {
        return Some(format!("{c} (margin {margin:.3e} mm)"));
    }
    None
}

/// The result of choosing a member of the family.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Choice {
    /// The member returned.
    pub h_mm: [f64; 4],
    /// Its `(r1, r2, phi)` (in the order of the family it came from).
    pub r1: f64,
    /// See `r1`.
    pub r2: f64,
    /// See `r1`.
    pub phi: f64,
    /// Range of each h over every feasible member (both orders of r1, r2).
    pub h_range_mm: [(f64, f64); 4],
}

/// Range of `u cos b + v sin b` over `[a, c]`.
fn sinusoid_range(u: f64, v: f64, a: f64, c: f64) -> (f64, f64) {
    let f = |b: f64| u * b.cos() + v * b.sin();
    let (mut lo, mut hi) = (f(a).min(f(c)), f(a).max(f(c)));
    let crit = v.atan2(u);
    for k in -2..=2 {
        let b = crit + f64::from(k) * core::f64::consts::PI;
        if b > a && b < c {
            lo = lo.min(f(b));
            hi = hi.max(f(b));
        }
    }
    (lo, hi)
}

/// Chooses the returned member among the feasible members of `(r1, r2, phi)`
/// and of its swap `(r2, r1, phi)`: the one nearest to `nominal_mm` if given,
/// else the middle (in `b`) of the longest feasible interval. `None` when no
/// member is feasible. The member returned passes [`strict_violation`].
pub(crate) fn choose(p: &Prepared, r1: f64, r2: f64, phi: f64) -> Option<Choice> {
    let orders = [(r1, r2), (r2, r1)];
    let sets: Vec<IntervalSet> = orders
        .iter()
        .map(|&(a, b)| feasible_b(p, a, b, phi, STRICT_MARGIN_MM))
        .collect();
    let mut range = [(f64::INFINITY, f64::NEG_INFINITY); 4];
    // Candidate b values with their score (higher is better) and interval.
    let mut best: Option<(f64, usize, f64, (f64, f64))> = None;
    for (oi, (&(a, b), set)) in orders.iter().zip(&sets).enumerate() {
        let c = coefficients(a, b, phi);
        for (lo, hi) in set.iter() {
            for (k, (u, v)) in c.iter().enumerate() {
                let (x, y) = sinusoid_range(*u, *v, lo, hi);
                range[k].0 = range[k].0.min(x);
                range[k].1 = range[k].1.max(y);
            }
            let mut consider = |score: f64, bb: f64| {
                if best.is_none_or(|(s, ..)| score > s) {
                    best = Some((score, oi, bb, (lo, hi)));
                }
            };
            match p.nominal_mm {
                Some(n) => {
                    // |h(b) - n|^2 = r1^2 + r2^2 + |n|^2 - 2 (P cos b + Q sin b).
                    let pp: f64 = c.iter().zip(&n).map(|((u, _), nk)| u * nk).sum();
                    let qq: f64 = c.iter().zip(&n).map(|((_, v), nk)| v * nk).sum();
                    let score = |bb: f64| pp * bb.cos() + qq * bb.sin();
                    let bstar = qq.atan2(pp);
                    if bstar >= lo && bstar <= hi {
                        consider(score(bstar), bstar);
                    }
                    consider(score(lo), lo);
                    consider(score(hi), hi);
                }
                None => consider(hi - lo, 0.5 * (lo + hi)),
            }
        }
    }
    let Some((_, oi, b0, (lo, hi))) = best else {
        // Rounding at a pinned corner can empty the exact set of a point that
        // the cheap test accepted: fall back to that test's members.
        return pinned_member(p, r1, r2, phi);
    };
    let (a, b) = orders[oi];
    let mid = 0.5 * (lo + hi);
    for f in [0.0, 1e-9, 1e-6, 1e-3, 0.5] {
        let bb = b0 + (mid - b0) * f;
        let h = member(a, b, phi, bb);
        if strict_violation(p, &h).is_none() {
            for (k, hk) in h.iter().enumerate() {
                range[k].0 = range[k].0.min(*hk);
                range[k].1 = range[k].1.max(*hk);
            }
            return Some(Choice {
                h_mm: h,
                r1: a,
                r2: b,
                phi,
                h_range_mm: range,
            });
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn superlevel_matches_sampling() {
        for (u, v, s) in [
            (1.0, 0.5, -0.3),
            (-2.0, 1.0, 0.5),
            (0.3, -1.0, 0.9),
            (1.0, 1.0, -2.0),
            (1.0, 1.0, 2.0),
            (-0.2, 0.1, 0.0),
        ] {
            let set = superlevel(u, v, s, (0.0, FRAC_PI_2));
            for i in 0..=1000 {
                let b = FRAC_PI_2 * f64::from(i) / 1000.0;
                let val = u * b.cos() + v * b.sin() + s;
                let inside = set
                    .iter()
                    .any(|(lo, hi)| b >= lo - 1e-12 && b <= hi + 1e-12);
                if val > 1e-9 {
                    assert!(inside, "{u} {v} {s} b={b}");
                }
                if val < -1e-9 {
                    assert!(!inside, "{u} {v} {s} b={b}");
                }
            }
        }
    }

    #[test]
    fn interval_set_algebra() {
        let a = IntervalSet::from_slice(&[(0.0, 1.0), (2.0, 3.0)]);
        let b = IntervalSet::from_slice(&[(0.5, 2.5)]);
        let v = |s: IntervalSet| s.iter().collect::<Vec<_>>();
        assert_eq!(v(a.intersect(&b)), vec![(0.5, 1.0), (2.0, 2.5)]);
        assert_eq!(v(a.union(&b)), vec![(0.0, 3.0)]);
        // Beyond the inline capacity the intervals spill and stay in order.
        let many: Vec<(f64, f64)> = (0..40)
            .map(|k| (f64::from(k), f64::from(k) + 0.5))
            .collect();
        let m = IntervalSet::from_slice(&many);
        assert_eq!(v(m.intersect(&IntervalSet::single(-1.0, 100.0))), many);
        assert_eq!(v(m.union(&IntervalSet::default())), many);
        assert_eq!(m.intersect(&b).len(), 3); // [0.5, 0.5], [1, 1.5], [2, 2.5]
    }
}
