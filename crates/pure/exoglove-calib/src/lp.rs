//! The unconstrained minimax fit, exactly: a search on `eps` (bisection,
//! sped up by extrapolation) over a linear feasibility problem.
//!
//! On the branch `theta in [phi - 180 deg, phi]`, `AC^2(theta) = A + B cos theta + C sin theta`
//! is increasing in theta, so `|theta_model_i - theta_i| <= eps` is
//!
//! ```text
//! A + B cos(theta_i - eps) + C sin(theta_i - eps) <= AC_i^2 <= A + B cos(theta_i + eps) + C sin(theta_i + eps)
//! ```
//!
//! as long as `[theta_i - eps, theta_i + eps]` stays on the branch, which holds for
//! every posture when `phi` lies in the window `W = [theta_max + eps, theta_min - eps + 180 deg]`
//! (two half-planes in `(B, C)`). For fixed `eps` that is linear in `(A, B, C)`.
//! Eliminating `A` (Fourier-Motzkin: every lower row against every upper row)
//! leaves `N^2` half-planes in `(B, C)` plus the window.
//!
//! Every linkage with `E_max <= eps` has `phi` in `[theta_max - eps, theta_min + eps + 180 deg]`
//! (the model's theta never leaves its branch), which is `W` plus two slivers of
//! width `2 eps` at the ends. On each sliver the constraints that stay valid there
//! form a relaxation; when `W` and both relaxations are infeasible at `eps_lo`,
//! no linkage at all fits better than `eps_lo`: that is the certificate.
//!
//! Why a hand-written 2-variable LP: after eliminating `A` the problem has two
//! variables and about `N^2 + 6` half-planes (22 for four postures). Clipping a
//! box by each half-plane in turn (the intersection of half-planes is a convex
//! polygon) decides feasibility exactly in `O(m)` steps of a few flops, with no
//! pivoting rules, no tolerances beyond rounding and no dependency; an LP crate
//! (simplex or interior point) would add all three for a problem this small.

use crate::problem::Prepared;
use crate::residual;
use core::f64::consts::PI;
use exoglove_core::LinearForm;

/// Box on `|B|, |C|` (mm^2) so that a non-empty feasible set always has a vertex:
/// `2 r1 r2 <= 1e9 mm^2` is far beyond any finger (r <= 22 m).
const BC_BOX_MM2: f64 = 1e9;

/// Result of the unconstrained minimax fit.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LpResult {
    /// `r1 >= r2`, mm.
    pub r1: f64,
    /// mm.
    pub r2: f64,
    /// rad, on the branch of the postures.
    pub phi: f64,
    /// Exact `E_max` of `(r1, r2, phi)`, rad.
    pub e_max: f64,
    /// Proven lower bound of `E_max` over every linkage, rad (`0` if not proven).
    pub lower: f64,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Region {
    Window,
    High,
    Low,
}

/// The buffers of [`rows`] and [`feasible_point`], reused by every step of
/// one fit (allocating them per step cost a sixth of the fit).
#[derive(Default)]
pub(crate) struct Scratch {
    lower: Vec<(f64, f64, f64)>,
    upper: Vec<(f64, f64, f64)>,
    /// The half-planes `a x + b y <= c` in `(B, C)`.
    cons: Vec<(f64, f64, f64)>,
    poly: Vec<(f64, f64)>,
    next: Vec<(f64, f64)>,
    side: Vec<f64>,
    /// The size of the last feasible polygon: the largest distance of a
    /// vertex from the centroid along `B` or `C`, mm^2.
    size: f64,
}

/// Fills `w.cons` with the rows of `region` at `eps`; returns whether every
/// row had both a valid lower and upper constraint (else A is free on a side).
fn rows(p: &Prepared, eps: f64, region: Region, tmin: f64, tmax: f64, w: &mut Scratch) -> bool {
    let (pa, pb) = region_ends(eps, region, tmin, tmax);
    // Lower row i (A <= d_i - B cos(t_i - eps) - C sin(t_i - eps)) is valid when
    // theta_i - eps >= phi - pi for every phi in the region, upper row j
    // (A >= d_j - B cos(t_j + eps) - C sin(t_j + eps)) when theta_j + eps <= phi.
    let (lower, upper) = (&mut w.lower, &mut w.upper);
    lower.clear();
    upper.clear();
    for (t, d) in p.t.iter().zip(&p.d) {
        if t - eps >= pb - PI - 1e-15 {
            let (s, c) = (t - eps).sin_cos();
            lower.push((c, s, *d));
        }
        if t + eps <= pa + 1e-15 {
            let (s, c) = (t + eps).sin_cos();
            upper.push((c, s, *d));
        }
    }
    let paired = !lower.is_empty() && !upper.is_empty();
    // On a sliver of width 2 eps around direction u, (B, C) . u >= rho cos(eps),
    // so every posture's reach, |r1 - r2| <= AC_i <= r1 + r2, i.e.
    // rho >= d_i - A and rho >= A - d_i, gives linear rows (a relaxation of it).
    let k = 1.0 / eps.cos();
    match region {
        Region::Window => {}
        Region::High | Region::Low => {
            let (s, c) = (0.5 * (pa + pb)).sin_cos();
            for d in &p.d {
                // A >= d - (B, C) . u / cos(eps)
                upper.push((c * k, s * k, *d));
                // A <= d + (B, C) . u / cos(eps)
                lower.push((-c * k, -s * k, *d));
            }
        }
    }
    eliminate(w, pa, pb);
    paired
}

/// The ends of `phi` of `region` at `eps`.
fn region_ends(eps: f64, region: Region, tmin: f64, tmax: f64) -> (f64, f64) {
    match region {
        Region::Window => (tmax + eps, tmin - eps + PI),
        Region::High => (tmax - eps, tmax + eps),
        Region::Low => (tmin + PI - eps, tmin + PI + eps),
    }
}

/// Fills `w.cons` from `w.lower` and `w.upper` (eliminating `A`), with the
/// sector `[pa, pb]` of the direction of `(B, C)` and the box on `B, C`.
fn eliminate(w: &mut Scratch, pa: f64, pb: f64) {
    let (lower, upper) = (&w.lower, &w.upper);
    let cons = &mut w.cons;
    cons.clear();
    for &(cl, sl, di) in lower.iter() {
        for &(cu, su, dj) in upper.iter() {
            cons.push((cl - cu, sl - su, di - dj));
        }
    }
    let (sa, ca) = pa.sin_cos();
    let (sb, cb) = pb.sin_cos();
    cons.push((sa, -ca, 0.0));
    cons.push((-sb, cb, 0.0));
    cons.push((1.0, 0.0, BC_BOX_MM2));
    cons.push((-1.0, 0.0, BC_BOX_MM2));
    cons.push((0.0, 1.0, BC_BOX_MM2));
    cons.push((0.0, -1.0, BC_BOX_MM2));
}

/// Whether no linkage with `r1 + r2` in `s`, `|r1 - r2|` in `qa` and `phi`
/// in `phi` (mm, mm, rad) fits every posture within `eps`: then `eps` is a
/// lower bound of `E_max` on that box.
///
/// It is the feasibility test of [`unconstrained_minimax`] on each region
/// of `phi` the box meets, with the box as more rows in `(A, B, C)`: with
/// `A = r1^2 + r2^2` and `rho = |(B, C)| = 2 r1 r2`, `(r1 + r2)^2 = A + rho`
/// and `(r1 - r2)^2 = A - rho`. For any unit `u`, `(B, C) . u <= rho`, so
/// `A + rho <= s_hi^2` gives `A <= s_hi^2 - (B, C) . u` and
/// `A - rho >= qa_lo^2` gives `A >= qa_lo^2 + (B, C) . u` (with `u` at the
/// ends and the middle of the sector of `phi`, the direction of `(B, C)`);
/// within a sector of width `2 delta < 180 deg` around `m`,
/// `rho <= (B, C) . m / cos delta`, which gives the other two ends. Every
/// row holds at every linkage of the box, so the test is a relaxation: it
/// is exact in the data term, and only the box and the constraints on
/// `h1..h4` are relaxed. The clipping of [`feasible_point`] errs towards
/// feasible, so rounding can only make the test say no.
pub(crate) fn box_excludes(
    p: &Prepared,
    eps: f64,
    s: (f64, f64),
    qa: (f64, f64),
    phi: (f64, f64),
    w: &mut Scratch,
) -> bool {
    // The rows of the slivers divide by cos(eps): keep eps well below 90 deg.
    if !(eps > 0.0 && eps < 1.0 && s.0 > 0.0 && s.0 <= s.1 && qa.0 >= 0.0 && qa.0 <= qa.1) {
        return false;
    }
    let (tmin, tmax) = residual::minmax(&p.t);
    let (up, down) = (1.0 + 1e-12, 1.0 - 1e-12);
    for region in [Region::Window, Region::High, Region::Low] {
        let (pa, pb) = region_ends(eps, region, tmin, tmax);
        let (x0, x1) = ((phi.0 - 1e-12).max(pa), (phi.1 + 1e-12).min(pb));
        if x0 > x1 {
            // No phi of the box in this region.
            continue;
        }
        rows(p, eps, region, tmin, tmax, w);
        // The box's rows first: the polygon of a box they exclude empties sooner.
        let (nl, nu) = (w.lower.len(), w.upper.len());
        let (uy, ux) = (0.5 * (x0 + x1)).sin_cos();
        w.lower.push((ux, uy, s.1 * s.1 * up));
        w.upper.push((-ux, -uy, qa.0 * qa.0 * down));
        let half = 0.5 * (x1 - x0);
        if half < 0.45 * PI {
            let k = up / half.cos();
            w.upper.push((k * ux, k * uy, s.0 * s.0 * down));
            w.lower.push((-k * ux, -k * uy, qa.1 * qa.1 * up));
        }
        w.lower.rotate_left(nl);
        w.upper.rotate_left(nu);
        eliminate(w, x0, x1);
        // The sector and the box on (B, C) first, then the box's rows.
        w.cons.rotate_right(6);
        if feasible_point(w).is_some() {
            return false;
        }
    }
    true
}

/// A point of `{a x + b y <= c}` for the half-planes in `w.cons` (bounded
/// by the box), or `None` if empty: the box is clipped by each half-plane in
/// turn (a convex polygon stays convex), and the average of the remaining
/// vertices is returned.
fn feasible_point(w: &mut Scratch) -> Option<(f64, f64)> {
    let m = BC_BOX_MM2;
    let Scratch {
        cons,
        poly,
        next,
        side: sides,
        ..
    } = w;
    poly.clear();
    poly.extend([(-m, -m), (m, -m), (m, m), (-m, m)]);
    for &(a, b, c) in cons.iter() {
        let tol = 1e-12 * (a.abs() + b.abs()) * m.min(1e4) + 1e-12 * c.abs();
        sides.clear();
        sides.extend(poly.iter().map(|p| a * p.0 + b * p.1 - c - tol));
        if sides.iter().all(|&x| x <= 0.0) {
            // Every vertex satisfies it: the polygon stays as it is.
            continue;
        }
        next.clear();
        let n = poly.len();
        for k in 0..n {
            let k1 = if k + 1 == n { 0 } else { k + 1 };
            let (p, q) = (poly[k], poly[k1]);
            let (sp, sq) = (sides[k], sides[k1]);
            if sp <= 0.0 {
                next.push(p);
            }
            if (sp < 0.0 && sq > 0.0) || (sp > 0.0 && sq < 0.0) {
                let f = sp / (sp - sq);
                next.push((p.0 + f * (q.0 - p.0), p.1 + f * (q.1 - p.1)));
            }
        }
        core::mem::swap(poly, next);
        if poly.is_empty() {
            return None;
        }
    }
    let n = poly.len() as f64;
    let (sx, sy) = poly.iter().fold((0.0, 0.0), |(x, y), p| (x + p.0, y + p.1));
    let (cx, cy) = (sx / n, sy / n);
    w.size = poly.iter().fold(0.0_f64, |m, p| {
        m.max((p.0 - cx).abs()).max((p.1 - cy).abs())
    });
    Some((cx, cy))
}

/// Solves the unconstrained minimax problem; `None` when the structure does
/// not apply (fewer than 3 postures, postures spanning nearly 180 deg, or a
/// best fit that is no real linkage), in which case the branch and bound is used.
pub(crate) fn unconstrained_minimax(p: &Prepared) -> Option<LpResult> {
    if p.t.len() < 3 {
        return None;
    }
    let (tmin, tmax) = residual::minmax(&p.t);
    let cap = 0.45 * (PI - (tmax - tmin));
    if cap <= 0.0 {
        return None;
    }
    let mut w = Scratch::default();
    let feas = |eps: f64, w: &mut Scratch| {
        rows(p, eps, Region::Window, tmin, tmax, w);
        feasible_point(w)
    };
    // Invariant: W(lo) infeasible (or lo = 0), W(hi) feasible.
    let mut lo = 0.0;
    let mut hi = 1e-3_f64.min(cap);
    let mut best = loop {
        if let Some(v) = feas(hi, &mut w) {
            break v;
        }
        if hi >= cap {
            return None;
        }
        lo = hi;
        hi = (hi * 4.0).min(cap);
    };
    // The threshold to 1e-11 rad. Near it the feasible polygon shrinks to
    // the point where three rows meet, about linearly in `eps`, so two
    // feasible `eps` and their polygons' sizes extrapolate to it; the next
    // steps test just below and just above that estimate. A round that does
    // not halve the bracket is followed by a bisection, so at worst three
    // tests halve it (bisection: one). On the random joints the whole fit
    // takes about 17 feasibility tests per joint, against 35 with bisection
    // alone. Only `feas`'s answers move `lo` and `hi`, so the certificate
    // below is as before.
    let mut size = w.size;
    let mut prev: Option<(f64, f64)> = None;
    let mut bisect = false;
    while hi - lo > 1e-11 {
        let width = hi - lo;
        let mut tries = [0.5 * (lo + hi), f64::NAN];
        if let Some((e1, m1)) = prev.filter(|_| !bisect)
            && m1 > size
            && size > 0.0
        {
            let est = hi - size * (e1 - hi) / (m1 - size);
            let margin = (1e-3 * (hi - est)).max(2e-12);
            tries = [est - margin, est + margin];
        }
        for x in tries {
            if !(x > lo && x < hi) {
                continue;
            }
            match feas(x, &mut w) {
                Some(v) => {
                    prev = Some((hi, size));
                    hi = x;
                    best = v;
                    size = w.size;
                }
                None => lo = x,
            }
        }
        bisect = hi - lo > 0.5 * width;
    }
    let (b, c) = best;
    // A from the eliminated rows: [max_j (d_j - B cu_j - C su_j), min_i (d_i - B cl_i - C sl_i)].
    let (mut alo, mut ahi) = (f64::NEG_INFINITY, f64::INFINITY);
    for (t, d) in p.t.iter().zip(&p.d) {
        let (sl, cl) = (t - hi).sin_cos();
        let (su, cu) = (t + hi).sin_cos();
        ahi = ahi.min(d - b * cl - c * sl);
        alo = alo.max(d - b * cu - c * su);
    }
    let a = 0.5 * (alo + ahi);
    let lf = LinearForm {
        a_mm2: a,
        b_mm2: b,
        c_mm2: c,
    };
    let id = lf.identifiable(&p.name, p.l1_mm).ok()?;
    // phi on the branch of the window (atan2 gives (-180, 180] deg).
    let centre = 0.5 * (tmax + tmin + PI);
    let mut phi = id.phi.rad();
    while phi > centre + PI {
        phi -= 2.0 * PI;
    }
    while phi <= centre - PI {
        phi += 2.0 * PI;
    }
    let res = residual::residuals(p, id.r1_mm, id.r2_mm, phi)?;
    let e_max = res.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let lower = if lo <= 0.0 {
        0.0
    } else {
        let proven = feas(lo, &mut w).is_none()
            && rows(p, lo, Region::High, tmin, tmax, &mut w)
            && feasible_point(&mut w).is_none()
            && rows(p, lo, Region::Low, tmin, tmax, &mut w)
            && feasible_point(&mut w).is_none();
        if proven { lo } else { 0.0 }
    };
    Some(LpResult {
        r1: id.r1_mm,
        r2: id.r2_mm,
        phi,
        e_max,
        lower,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Options;
    use proptest::prelude::*;

    /// The best `E_max` over `phi` in `[plo, phi_hi]` at `(r1, r2)`, if it is a linkage.
    fn e_max_at(p: &Prepared, r1: f64, r2: f64, (plo, phi_hi): (f64, f64)) -> Option<f64> {
        let mut a = Vec::new();
        if !(r1 > 0.0 && r2 > 0.0 && residual::a_values(p, r1, r2, &mut a)) {
            return None;
        }
        let (lo, hi) = residual::minmax(&a);
        let phi = (-0.5 * (lo + hi)).clamp(plo, phi_hi);
        Some(a.iter().fold(0.0_f64, |m, x| m.max((x + phi).abs())))
    }

    /// A box in `(s, q, phi)` around the middle of a joint's bounds, moved
    /// by `d` and `w` wide.
    fn a_box(p: &Prepared, d: [f64; 3], w: [f64; 3]) -> [(f64, f64); 3] {
        let h: Vec<f64> = p.bounds.h_mm.iter().map(|b| 0.5 * (b.0 + b.1)).collect();
        let (r1, r2) = (h[0].hypot(h[1]), h[2].hypot(h[3]));
        let phi = h[0].atan2(h[1]) + h[2].atan2(h[3]);
        let at = |c: f64, i: usize| (c + d[i], c + d[i] + w[i]);
        [at(r1 + r2, 0), at(r1 - r2, 1), at(phi, 2)]
    }

    /// The range of `|q|` over `q`.
    fn abs_range(q: (f64, f64)) -> (f64, f64) {
        if q.0 <= 0.0 && q.1 >= 0.0 {
            (0.0, q.1.max(-q.0))
        } else {
            (q.0.abs().min(q.1.abs()), q.0.abs().max(q.1.abs()))
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        /// A box that holds a point fitting within `eps` (with `phi` in the
        /// box) is never excluded at `eps`, on boxes near and far from the
        /// joint's middle, narrow and wide.
        #[test]
        fn a_box_with_a_point_within_eps_is_not_excluded(
            seed in 0u64..40,
            k in 0usize..10,
            d in [-4.0..4.0f64, -4.0..4.0, -0.4..0.4],
            w in [0.001..6.0f64, 0.001..6.0, 0.0005..0.8],
            pts in proptest::collection::vec((0.0..=1.0f64, 0.0..=1.0f64), 32),
        ) {
            let j = &crate::testing::random_joints(seed, 10)[k];
            let p = j.prepare(&Options::default()).unwrap();
            let [s, q, phi] = a_box(&p, d, w);
            let mut best = f64::INFINITY;
            for (u, v) in pts {
                let (x, y) = (s.0 + u * (s.1 - s.0), q.0 + v * (q.1 - q.0));
                if let Some(e) = e_max_at(&p, 0.5 * (x + y), 0.5 * (x - y), phi) {
                    best = best.min(e);
                }
            }
            prop_assume!(best.is_finite() && best < 0.4);
            let mut w = Scratch::default();
            prop_assert!(
                !box_excludes(&p, best * (1.0 + 1e-9) + 1e-12, s, abs_range(q), phi, &mut w),
                "{}: excluded at {best} rad, attained at a point of s {s:?} q {q:?} phi {phi:?}",
                j.name
            );
        }
    }

    /// The test does exclude boxes: a quarter at least of the boxes away
    /// from the optimum (half on these joints), at
    /// the best `E_max` of their points less a tenth.
    #[test]
    fn boxes_away_from_the_optimum_are_excluded() {
        let (mut tried, mut excluded) = (0, 0);
        let mut w = Scratch::default();
        for j in crate::testing::random_joints(3, 40) {
            let p = j.prepare(&Options::default()).unwrap();
            for (ds, dq) in [(-3.0, -0.5), (2.0, -0.5), (-0.5, 2.0), (-0.5, -3.0)] {
                let [s, q, phi] = a_box(&p, [ds, dq, -0.2], [1.0, 1.0, 0.4]);
                let mut best = f64::INFINITY;
                for u in 0..=20 {
                    for v in 0..=20 {
                        let (x, y) = (s.0 + u as f64 * 0.05, q.0 + v as f64 * 0.05);
                        if let Some(e) = e_max_at(&p, 0.5 * (x + y), 0.5 * (x - y), phi) {
                            best = best.min(e);
                        }
                    }
                }
                if best.is_finite() {
                    tried += 1;
                    excluded +=
                        usize::from(box_excludes(&p, 0.9 * best, s, abs_range(q), phi, &mut w));
                }
            }
        }
        assert!(tried > 50, "only {tried} boxes with a linkage");
        assert!(
            4 * excluded > tried,
            "only {excluded} of {tried} boxes excluded"
        );
    }

    /// The threshold by the plain bisection of the same feasibility test:
    /// the infeasible end of a bracket 1e-11 wide.
    fn bisection(p: &Prepared) -> Option<f64> {
        let (tmin, tmax) = residual::minmax(&p.t);
        let cap = 0.45 * (PI - (tmax - tmin));
        let mut w = Scratch::default();
        let mut feas = |eps: f64| {
            rows(p, eps, Region::Window, tmin, tmax, &mut w);
            feasible_point(&mut w).is_some()
        };
        let (mut lo, mut hi) = (0.0, 1e-3_f64.min(cap));
        while !feas(hi) {
            if hi >= cap {
                return None;
            }
            lo = hi;
            hi = (hi * 4.0).min(cap);
        }
        while hi - lo > 1e-11 {
            let mid = 0.5 * (lo + hi);
            if feas(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Some(lo)
    }

    #[test]
    fn the_extrapolated_search_ends_where_bisection_does() {
        let mut proven = 0;
        for j in crate::testing::random_joints(7, 300) {
            let p = j.prepare(&Options::default()).unwrap();
            let Some(r) = unconstrained_minimax(&p) else {
                continue;
            };
            let reference = bisection(&p).expect("bisection brackets what the search found");
            // Both brackets are 1e-11 wide around the same threshold.
            assert!(
                (r.lower.max(reference) - r.lower.min(reference)) <= 2e-11 || r.lower == 0.0,
                "{}: search {} bisection {}",
                j.name,
                r.lower,
                reference
            );
            if r.lower > 0.0 {
                proven += 1;
                assert!(
                    r.e_max >= r.lower,
                    "{}: E_max {} below its bound {}",
                    j.name,
                    r.e_max,
                    r.lower
                );
                assert!(
                    r.e_max - r.lower < 1e-9,
                    "{}: gap {} rad",
                    j.name,
                    r.e_max - r.lower
                );
            }
        }
        assert!(proven > 100, "only {proven} joints proven by the LP");
    }
}
