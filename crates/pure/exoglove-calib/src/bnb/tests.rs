//! Properties of the parts of the branch and bound on random noisy joints:
//! the centred form encloses the residuals, and no feasible point of a box
//! beats the box's bound. (The whole solver is checked against frozen
//! results in [`super::golden`].)

use super::interval::Interval;
use super::vertex;
use super::*;
use crate::family;
use crate::problem::{Bounds, HParam, JointProblem, Options, Posture, Relation};
use crate::residual;
use exoglove_core::{Angle, Geometry, JointModel};
use proptest::prelude::*;

/// The parameters of [`noisy`] that most properties draw: `l1`, the true
/// `h1..h4`, the bounds' distances below and above them (mm), and the
/// block noise per posture (deg).
fn joint_params() -> impl Strategy<Value = (f64, [f64; 4], [f64; 4], [f64; 4], [f64; 4])> {
    (
        25.0..35.0f64,
        [15.0..30.0f64, 4.0..25.0, 15.0..30.0, 4.0..20.0],
        [0.05..4.0f64, 0.05..4.0, 0.05..4.0, 0.05..4.0],
        [0.05..4.0f64, 0.05..4.0, 0.05..4.0, 0.05..4.0],
        [-0.5..0.5f64, -0.5..0.5, -0.5..0.5, -0.5..0.5],
    )
}

/// A noisy four-posture problem around a random valid geometry (as in
/// `tests/properties.rs`), prepared, or `None` when a posture is out of reach.
fn noisy(
    l1: f64,
    h: [f64; 4],
    below: [f64; 4],
    above: [f64; 4],
    noise_deg: [f64; 4],
) -> Option<Prepared> {
    noisy_problem(l1, h, below, above, noise_deg)?
        .prepare(&Options::default())
        .ok()
}

/// The problem of [`noisy`], before it is prepared.
fn noisy_problem(
    l1: f64,
    h: [f64; 4],
    below: [f64; 4],
    above: [f64; 4],
    noise_deg: [f64; 4],
) -> Option<JointProblem> {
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
    Some(JointProblem {
        name: "t.pip".into(),
        l1_mm: l1,
        postures,
        bounds,
        relations,
        nominal_mm: None,
    })
}

/// The starts `optimal()` gives the branch and bound for minimax.
fn starts(p: &Prepared) -> Vec<(f64, f64)> {
    crate::lp::unconstrained_minimax(p)
        .map(|r| vec![(r.r1, r.r2), (r.r2, r.r1)])
        .unwrap_or_default()
}

/// Gap tolerance (rad, of E_max or of the RMS error), as `Options::default()`.
const TOL: f64 = 1e-5 * core::f64::consts::PI / 180.0;

/// An `(s, q)` box of sides `10^-e_s`, `10^-e_q` mm around the point `(s, q)`,
/// which sits at fractions `f` of its sides.
fn box_around(s: f64, q: f64, e: (f64, f64), f: (f64, f64)) -> (Interval, Interval) {
    let (ws, wq) = (10f64.powf(-e.0), 10f64.powf(-e.1));
    (
        Interval::new(s - f.0 * ws, s + (1.0 - f.0) * ws),
        Interval::new(q - f.1 * wq, q + (1.0 - f.1) * wq),
    )
}

/// Checks that the centred form `c` of the box `(bs, bq)` encloses every
/// `a_i` (within `slack`, rad) at the points `pts` of the box (fractions of
/// its sides) and at its corners.
fn encloses(
    p: &Prepared,
    c: &bounds::Centred,
    bs: Interval,
    bq: Interval,
    pts: &[(f64, f64)],
    slack: f64,
) -> Result<(), TestCaseError> {
    let (cs, cq) = (bs.mid(), bq.mid());
    let mut a = Vec::new();
    for (u, v) in pts
        .iter()
        .copied()
        .chain([(0.0, 0.0), (1.0, 1.0), (0.0, 1.0), (1.0, 0.0)])
    {
        let (x, y) = (bs.lo + u * bs.width(), bq.lo + v * bq.width());
        if !residual::a_values(p, 0.5 * (x + y), 0.5 * (x - y), &mut a) {
            continue;
        }
        for (i, (ai, (r, w))) in a.iter().zip(c.rows.iter().zip(&c.w)).enumerate() {
            let lin = r[0] + r[1] * (x - cs) + r[2] * (y - cq);
            prop_assert!(
                (ai - lin).abs() <= w + slack,
                "posture {i}: a = {ai} vs {lin} +- {w} on s {bs:?} q {bq:?} at ({x}, {y})"
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// The centred form encloses every `a_i` at points of the box: the
    /// remainder intervals (mean-value and Lagrange) are rigorous.
    #[test]
    fn centred_form_encloses_every_residual(
        (l1, h, below, above, noise) in joint_params(),
        e in (-0.7..4.0f64, -0.7..4.0f64),
        f in (0.0..1.0f64, 0.0..1.0f64),
        pts in proptest::collection::vec((0.0..=1.0f64, 0.0..=1.0f64), 16),
    ) {
        let p = noisy(l1, h, below, above, noise);
        prop_assume!(p.is_some(), "no valid problem");
        let p = p.unwrap();
        let mut s = Solver::new(&p, Objective::Minimax);
        let (bs, bq) = box_around(h[0].hypot(h[1]) + h[2].hypot(h[3]), h[0].hypot(h[1]) - h[2].hypot(h[3]), e, f);
        prop_assume!(s.lower_bound(bs, bq, None, None).is_some());
        let Some(c) = s.centred(bs, bq) else { return Ok(()) };
        encloses(&p, &c, bs, bq, &pts, 1e-14)?;
    }

    /// No feasible point of a box beats its lower bound, on boxes of all
    /// sizes around the optimum (where the bound is tightest) and around
    /// the truth.
    #[test]
    fn no_feasible_point_of_a_box_beats_its_bound(
        (l1, h, below, above, noise) in joint_params(),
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
        let mut s = Solver::new(&p, obj);
        let (bs, bq) = box_around(r1 + r2, r1 - r2, e, f);
        let bound = s.lower_bound(bs, bq, None, None).map(|b| b.lb);
        let mut a = Vec::new();
        // The optimum (or truth) itself, then points of the box over a grid of phi.
        let mut cands = vec![(r1, r2, Some(phi))];
        for (u, v) in pts {
            let (x, y) = (bs.lo + u * bs.width(), bq.lo + v * bq.width());
            cands.push((0.5 * (x + y), 0.5 * (x - y), None));
        }
        for (x, y, phi) in cands {
            if !(bs.contains(x + y) && bq.contains(x - y)) {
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

    /// The range of `phi` that a sub-box's cell search finds from the cells
    /// its parent box's search ended with holds every feasible `phi` of the
    /// sub-box, on boxes of all sizes around the truth.
    #[test]
    fn the_phi_range_from_the_parents_cells_holds_every_feasible_phi(
        (l1, h, below, above, noise) in joint_params(),
        e in (-0.7..3.0f64, -0.7..3.0f64),
        f in (0.0..1.0f64, 0.0..1.0f64),
    ) {
        let p = noisy(l1, h, below, above, noise);
        prop_assume!(p.is_some(), "no valid problem");
        let p = p.unwrap();
        let s = Solver::new(&p, Objective::Minimax);
        let (r1, r2) = (h[0].hypot(h[1]), h[2].hypot(h[3]));
        let (bs, bq) = box_around(r1 + r2, r1 - r2, e, f);
        let phi_of = |bs: Interval, bq: Interval| {
            let (x, y) = s.r_ranges(bs, bq)?;
            let (b2, b3) = s.beta_hulls(x, y)?;
            s.grid_phi(x, y, b2, b3)
        };
        prop_assume!(phi_of(bs, bq).is_some());
        let parent = s.new_cells.take();
        prop_assume!(parent.is_some(), "the parent's search kept no cells");
        for cs in bs.halves() {
            for cq in bq.halves() {
                s.warm_cells.set(parent.clone());
                let range = phi_of(cs, cq);
                for u in 0..=6 {
                    for v in 0..=6 {
                        let x = cs.lo + cs.width() * f64::from(u) / 6.0;
                        let y = cq.lo + cq.width() * f64::from(v) / 6.0;
                        let (a, b) = (0.5 * (x + y), 0.5 * (x - y));
                        if !s.in_root(a, b) {
                            continue;
                        }
                        for k in 0..=64 {
                            let ph = 0.2 + 2.8 * f64::from(k) / 64.0;
                            if family::is_feasible(&p, a, b, ph) {
                                let r = range.expect("a sub-box with a feasible point called infeasible");
                                prop_assert!(
                                    r.lo <= ph + 1e-12 && ph <= r.hi + 1e-12,
                                    "feasible phi {ph} at ({a}, {b}) outside {r:?} on s {cs:?} q {cq:?}"
                                );
                            }
                        }
                    }
                }
            }
        }
    }
}

/// The largest feasible `phi` at `(r1, r2)` above the feasible `start` by
/// the exact test: a fine scan of `phi`, then bisection from the largest
/// feasible sample towards the next.
fn max_feasible_phi(p: &Prepared, r1: f64, r2: f64, start: f64) -> Option<f64> {
    let (lo, hi) = (start, core::f64::consts::PI);
    let n = 2000;
    let mut phis = (0..=n).map(|k| lo + (hi - lo) * f64::from(k) / f64::from(n));
    let best = phis.rfind(|ph| family::is_feasible(p, r1, r2, *ph))?;
    let (mut good, mut bad) = (best, best + (hi - lo) / f64::from(n));
    for _ in 0..50 {
        let m = 0.5 * (good + bad);
        if family::is_feasible(p, r1, r2, m) {
            good = m;
        } else {
            bad = m;
        }
    }
    Some(good)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// The vertex bounds hold at every feasible point (sampled along phi at
    /// points around the truth), and where a bound and a relation pin the
    /// upper end the closed form is that end: it agrees with the bisection
    /// on the exact test whenever it is itself feasible (less the margin).
    #[test]
    fn vertex_bounds_hold_and_match_the_bisection(
        l1 in 25.0..35.0f64,
        h in [15.0..30.0f64, 4.0..25.0, 15.0..30.0, 4.0..20.0],
        below in [0.05..4.0f64, 0.05..4.0, 0.05..4.0, 0.05..4.0],
        above in [0.05..4.0f64, 0.05..4.0, 0.05..4.0, 0.05..4.0],
        dr in proptest::collection::vec((-1.0..1.0f64, -1.0..1.0f64), 8),
    ) {
        let p = noisy(l1, h, below, above, [0.0; 4]);
        prop_assume!(p.is_some(), "no valid problem");
        let p = p.unwrap();
        let s = Solver::new(&p, Objective::Minimax);
        let (t1, t2) = (h[0].hypot(h[1]), h[2].hypot(h[3]));
        for (d1, d2) in dr {
            let (r1, r2) = (t1 + d1, t2 + d2);
            let ends: Vec<(bool, f64)> = s
                .vertices
                .iter()
                .filter_map(|v| v.at([r1, r2], 0.0).map(|e| (v.upper, e)))
                .collect();
            for k in 0..=400 {
                let ph = core::f64::consts::PI * f64::from(k) / 400.0;
                if family::is_feasible(&p, r1, r2, ph) {
                    for &(upper, e) in &ends {
                        prop_assert!(if upper { ph <= e + 1e-12 } else { ph >= e - 1e-12 },
                            "phi {ph} beyond the vertex bound {e} (upper {upper}) at ({r1}, {r2})");
                    }
                }
            }
        }
        // Points all over the root box, where the ends are pinned somewhere.
        let (ra, rb) = s.root;
        let m = 1.01 * crate::problem::STRICT_MARGIN_MM;
        for (i, k) in (0..12).flat_map(|i| (0..12).map(move |k| (i, k))) {
            let r1 = ra.lo + ra.width() * (f64::from(i) + 0.5) / 12.0;
            let r2 = rb.lo + rb.width() * (f64::from(k) + 0.5) / 12.0;
            for v in s.vertices.iter().filter(|v| v.upper) {
                let (Some(tight), Some(bound)) = (v.at([r1, r2], m), v.at([r1, r2], 0.0)) else {
                    continue;
                };
                if family::is_feasible(&p, r1, r2, tight) {
                    // Feasible and a bound up to the margin: it is the end.
                    let end = max_feasible_phi(&p, r1, r2, tight).unwrap();
                    prop_assert!(end >= tight - 1e-12 && end <= bound + 1e-12 && bound - tight < 1e-6,
                        "closed form {tight}..{bound}, bisection {end} at ({r1}, {r2})");
                }
            }
        }
    }

    /// The affine form of each vertex bound on a box, with its remainder,
    /// bounds the vertex bound at points of the box (above for the upper
    /// end, below for the lower).
    #[test]
    fn vertex_linear_forms_enclose_the_bounds(
        l1 in 25.0..35.0f64,
        h in [15.0..30.0f64, 4.0..25.0, 15.0..30.0, 4.0..20.0],
        below in [0.05..4.0f64, 0.05..4.0, 0.05..4.0, 0.05..4.0],
        above in [0.05..4.0f64, 0.05..4.0, 0.05..4.0, 0.05..4.0],
        e in (-0.7..4.0f64, -0.7..4.0f64),
        f in (0.0..1.0f64, 0.0..1.0f64),
        pts in proptest::collection::vec((0.0..=1.0f64, 0.0..=1.0f64), 16),
    ) {
        let p = noisy(l1, h, below, above, [0.0; 4]);
        prop_assume!(p.is_some(), "no valid problem");
        let p = p.unwrap();
        let s = Solver::new(&p, Objective::Minimax);
        let (t1, t2) = (h[0].hypot(h[1]), h[2].hypot(h[3]));
        let (bs, bq) = box_around(t1 + t2, t1 - t2, e, f);
        let Some((r1, r2)) = s.r_ranges(bs, bq) else { return Ok(()) };
        let (cs, cq) = (bs.mid(), bq.mid());
        let k = [0.5 * (cs + cq), 0.5 * (cs - cq)];
        for v in &s.vertices {
            let Some(l) = v.linear(k, [r1, r2]) else { continue };
            for (u, w) in pts.iter().copied().chain([(0.0, 0.0), (1.0, 1.0), (0.0, 1.0), (1.0, 0.0)]) {
                let (x, y) = (bs.lo + u * bs.width(), bq.lo + w * bq.width());
                let (a, b) = (0.5 * (x + y), 0.5 * (x - y));
                if !(r1.contains(a) && r2.contains(b)) {
                    continue;
                }
                let Some(at) = v.at([a, b], 0.0) else { continue };
                let lin = l.value + l.ds * (x - cs) + l.dq * (y - cq);
                if v.upper {
                    prop_assert!(at <= lin + l.rem + 1e-13, "{v:?}: {at} above {lin} + {}", l.rem);
                } else {
                    prop_assert!(at >= lin - l.rem - 1e-13, "{v:?}: {at} below {lin} - {}", l.rem);
                }
            }
        }
    }

    /// Near the reach limit of a posture (`r1 + r2` at `AC_i`, `g_i = -1`, or
    /// `|r1 - r2|` at it, `g_i = 1`), where the chord form replaces the
    /// centred one, the rows still enclose every `a_i` at reachable points of the box.
    #[test]
    fn rows_enclose_the_residuals_at_the_reach_limit(
        (l1, h, below, above, noise) in joint_params(),
        posture in 0usize..4,
        reach in 1e-4..0.5f64,
        offset in -1e-2..1e-2f64,
        e in (0.5..6.0f64, -0.5..4.0f64),
        f in (0.0..1.0f64, 0.0..1.0f64),
        pts in proptest::collection::vec((0.0..=1.0f64, 0.0..=1.0f64), 24),
    ) {
        let (t1, t2) = (h[0].hypot(h[1]), h[2].hypot(h[3]));
        let j = noisy_problem(l1, h, below, above, noise);
        prop_assume!(j.is_some(), "no valid problem");
        let mut j = j.unwrap();
        // One posture moved to `AC = r1 + r2 - reach` of the truth: nearly straight.
        let ac = t1 + t2 - reach;
        prop_assume!(ac < 2.0 * l1, "out of reach of the sensor");
        j.postures[posture].alpha_samples = vec![Angle::from_rad(2.0 * (ac / (2.0 * l1)).asin())];
        let p = j.prepare(&Options::default());
        prop_assume!(p.is_ok(), "not a valid problem");
        let p = p.unwrap();
        let mut s = Solver::new(&p, Objective::Minimax);
        let (bs, bq) = box_around(p.d[posture].sqrt() + offset, t1 - t2, e, f);
        let Some((r1, r2)) = s.r_ranges(bs, bq) else { return Ok(()) };
        if s.a_ranges(bs, bq, r1, r2).is_none() {
            return Ok(());
        }
        let Some(c) = s.centred(bs, bq) else { return Ok(()) };
        encloses(&p, &c, bs, bq, &pts, 1e-13)?;
    }

    /// The incumbent of a search, local solves included, is feasible by the
    /// exact test and has the objective reported.
    #[test]
    fn the_incumbent_is_feasible(
        (l1, h, below, above, noise) in joint_params(),
        lsq in any::<bool>(),
    ) {
        let p = noisy(l1, h, below, above, noise);
        prop_assume!(p.is_some(), "no valid problem");
        let p = p.unwrap();
        let obj = if lsq { Objective::LeastSquares } else { Objective::Minimax };
        if let BnbOutcome::Found(r) = solve(&p, obj, TOL, 2_000, &starts(&p)) {
            prop_assert!(family::is_feasible(&p, r.r1, r.r2, r.phi));
            let mut a = Vec::new();
            prop_assert!(residual::a_values(&p, r.r1, r.r2, &mut a));
            prop_assert!((residual::objective(&a, r.phi, obj) - r.value).abs() <= 1e-15 * (1.0 + r.value));
            prop_assert!(r.lower <= r.value);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// The Eq 8 ends hold wherever Eq 8 does (`phi` above 90 deg above the
    /// lower end, below 90 deg below the upper), and their affine forms with
    /// the remainder enclose them at points of a box.
    #[test]
    fn eq8_ends_hold_and_their_affine_forms_enclose_them(
        l1 in 25.0..35.0f64,
        h in [15.0..30.0f64, 4.0..25.0, 15.0..30.0, 4.0..20.0],
        below in [0.05..4.0f64, 0.05..4.0, 0.05..4.0, 0.05..4.0],
        above in [0.05..4.0f64, 0.05..4.0, 0.05..4.0, 0.05..4.0],
        grow in 1.0..1.6f64,
        e in (-0.7..4.0f64, -0.7..4.0f64),
        f in (0.0..1.0f64, 0.0..1.0f64),
        pts in proptest::collection::vec((0.0..=1.0f64, 0.0..=1.0f64), 16),
    ) {
        prop_assume!(noisy(l1, h, below, above, [0.0; 4]).is_some(), "no valid problem");
        // Longer links bring Eq 8 closer to binding.
        let (t1, t2) = (grow * h[0].hypot(h[1]), grow * h[2].hypot(h[3]));
        let (bs, bq) = box_around(t1 + t2, t1 - t2, e, f);
        let (cs, cq) = (bs.mid(), bq.mid());
        let k = [0.5 * (cs + cq), 0.5 * (cs - cq)];
        let ri = [
            Interval::new(0.5 * (bs.lo + bq.lo), 0.5 * (bs.hi + bq.hi)),
            Interval::new(0.5 * (bs.lo - bq.hi), 0.5 * (bs.hi - bq.lo)),
        ];
        for (u, w) in pts.iter().copied().chain([(0.0, 0.0), (1.0, 1.0), (0.0, 1.0), (1.0, 0.0)]) {
            let (x, y) = (bs.lo + u * bs.width(), bq.lo + w * bq.width());
            let (a, b) = (0.5 * (x + y), 0.5 * (x - y));
            if !(a > 0.0 && b > 0.0) {
                continue;
            }
            for lower in [true, false] {
                let Some(end) = vertex::eq8_at(l1, a, b, lower, 0.0) else { continue };
                for kk in 0..=64 {
                    let ph = core::f64::consts::PI * f64::from(kk) / 64.0;
                    // Every feasible point passes Eqs 8 and 9.
                    if family::eq8_eq9_hold(l1, a, b, ph, 0.0) && (ph >= core::f64::consts::FRAC_PI_2) == lower {
                        prop_assert!(if lower { ph >= end } else { ph <= end }, "phi {ph} beyond the Eq 8 end {end}");
                    }
                }
                if let Some(l) = vertex::eq8_linear(l1, k, ri, lower) {
                    let lin = l.value + l.ds * (x - cs) + l.dq * (y - cq);
                    if lower {
                        prop_assert!(end >= lin - l.rem - 1e-13, "{end} below {lin} - {}", l.rem);
                    } else {
                        prop_assert!(end <= lin + l.rem + 1e-13, "{end} above {lin} + {}", l.rem);
                    }
                }
            }
        }
    }
}
