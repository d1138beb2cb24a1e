//! Pareto search over l1 and h1..h4 for three objectives:
//!
//! 1. **min k**: the smallest sensitivity `k = |d alpha / d theta|` over the
//!    flexion range (larger is better: the worst-resolved angle is resolved best);
//! 2. **min torque per newton**: the smallest joint torque per newton of
//!    muscle force over the range, N mm / N (larger is better: the weakest
//!    angle is strongest);
//! 3. **size**: `2 l1 + h1 + h2 + h3 + h4`, mm (smaller is better). This is
//!    the total length of the two links and of the four offsets that place A
//!    and C, the paper's "the values of every link parameter should be as
//!    small as possible" as one number, and a proxy for weight.
//!
//! subject to Eqs 7-10 over the whole flexion range: the along-theta forms
//! (see [`crate::checks`]) with a margin, plus the printed forms.
//!
//! **l1 is not searched.** For fixed h1..h4 the torque does not depend on l1
//! (Eq 5) while k falls strictly as l1 grows (Eq 6, see
//! [`crate::linkage`]) and the size grows: every Pareto-optimal design uses
//! the *smallest* l1 that satisfies the closure constraint with the margin,
//! `l1 = (max |AC| + margin) / 2` (or the lower end of the l1 range). So the
//! search runs over h1..h4 only and sets l1 from them, which is exact.
//!
//! **Algorithm.** A full grid over the free h axes, then `rounds` rounds of
//! seeded local refinement: around every member of the current front,
//! `samples` uniform perturbations within a box that starts at one grid
//! spacing and halves each round. Candidates are merged into a
//! non-dominated archive (exact dominance). The archive is thinned to
//! `max_front` by farthest-point selection in normalised objective space,
//! which is deterministic. With the same spec and the same seed the result is
//! bit-for-bit the same.
//!
//! There is no well-kept multi-objective optimisation crate whose API fits a
//! 4-dimensional, cheap, exactly-reducible problem like this one; the method
//! above is a few dozen lines and its front is checked against a dense
//! brute-force grid in the tests.

use crate::checks::MARGIN_TOLERANCE_MM;
use crate::error::DesignError;
use crate::grid::ThetaGrid;
use crate::linkage::Linkage;
use exoglove_core::{Angle, ConstraintReport, Geometry};
use rand::{Rng, RngExt};

const H_NAMES: [&str; 4] = ["h1", "h2", "h3", "h4"];

/// Largest number of grid designs a search may start from.
pub const MAX_GRID_DESIGNS: usize = 5_000_000;

/// A closed range `[lo, hi]` of one parameter, mm. `lo == hi` fixes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamRange {
    /// Lower end, mm.
    pub lo_mm: f64,
    /// Upper end, mm.
    pub hi_mm: f64,
}

impl ParamRange {
    /// `[lo_mm, hi_mm]` for the parameter named `quantity` (for the error).
    /// Errors unless finite, `0 <= lo <= hi` (and `lo > 0` for l1).
    pub fn new(quantity: &'static str, lo_mm: f64, hi_mm: f64) -> Result<Self, DesignError> {
        let positive = quantity == "l1";
        let lo_ok = if positive { lo_mm > 0.0 } else { lo_mm >= 0.0 };
        if !(lo_mm.is_finite() && hi_mm.is_finite() && lo_ok && lo_mm <= hi_mm) {
            return Err(DesignError::InvalidRange {
                quantity,
                from: lo_mm,
                to: hi_mm,
                unit: "mm",
                requirement: if positive {
                    "> 0 and <="
                } else {
                    ">= 0 and <="
                },
            });
        }
        Ok(ParamRange { lo_mm, hi_mm })
    }

    /// Whether the parameter is fixed (`lo == hi`).
    pub fn is_fixed(&self) -> bool {
        self.hi_mm <= self.lo_mm
    }

    fn width(&self) -> f64 {
        self.hi_mm - self.lo_mm
    }

    fn contains(&self, v: f64) -> bool {
        v >= self.lo_mm - 1e-12 && v <= self.hi_mm + 1e-12
    }
}

/// What to search and how.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchSpec {
    /// Range of the link length l1.
    pub l1_mm: ParamRange,
    /// Ranges of h1..h4.
    pub h_mm: [ParamRange; 4],
    /// The flexion range and the angles the objectives are evaluated at.
    pub flexion: ThetaGrid,
    /// Margin for the along-theta Eqs 7-9: `2 l1 - |AC| >= margin` and
    /// distance from O1 to AC `>= margin`, everywhere on the range, mm. Must
    /// be > 0: at 0 the optimum has alpha = 180 deg, where k is singular.
    pub margin_mm: f64,
    // todo: a limit on the link angle alpha (the sensor's usable range, or the
    // distance from the toggle at 180 deg) as an alternative to `margin_mm`;
    // the sensor's range is not modelled yet.
    /// Grid points per free h axis (at least 2).
    pub grid_points: usize,
    /// Refinement rounds.
    pub rounds: usize,
    /// Perturbations per front member per round.
    pub samples: usize,
    /// The archive is thinned to at most this many designs (at least 3).
    pub max_front: usize,
}

impl SearchSpec {
    /// The index PIP joint's ranges: the paper's ruler bounds (Eq 12)
    /// `20..30, 5..12, 20..30, 7..15` mm for h1..h4, l1 in 20..40 mm,
    /// 0..90 deg in 1 deg steps, margin 1 mm, a 10-point grid, 6 rounds of 6 samples.
    pub fn paper_pip() -> Self {
        let r = |lo, hi| ParamRange {
            lo_mm: lo,
            hi_mm: hi,
        };
        SearchSpec {
            l1_mm: r(20.0, 40.0),
            h_mm: [r(20.0, 30.0), r(5.0, 12.0), r(20.0, 30.0), r(7.0, 15.0)],
            flexion: ThetaGrid::new(Angle::ZERO, Angle::RIGHT, Angle::from_deg(1.0))
                .unwrap_or_else(|_| ThetaGrid::paper()),
            margin_mm: 1.0,
            grid_points: 10,
            rounds: 6,
            samples: 6,
            max_front: 300,
        }
    }

    /// Checks the counts and the margin (ranges are checked by [`ParamRange::new`]).
    pub fn validate(&self) -> Result<(), DesignError> {
        let bad = |quantity, value: f64, unit, requirement| DesignError::InvalidValue {
            quantity,
            value,
            unit,
            requirement,
        };
        if !(self.margin_mm.is_finite() && self.margin_mm > 0.0) {
            return Err(bad(
                "margin",
                self.margin_mm,
                "mm",
                "finite and > 0 (at 0 the best l1 puts alpha at 180 deg, where k is singular)",
            ));
        }
        if self.grid_points < 2 {
            return Err(bad("grid points", self.grid_points as f64, "", ">= 2"));
        }
        if self.max_front < 3 {
            return Err(bad("max front", self.max_front as f64, "", ">= 3"));
        }
        let free = self.h_mm.iter().filter(|r| !r.is_fixed()).count();
        let total = (self.grid_points as f64).powf(free as f64);
        if total > MAX_GRID_DESIGNS as f64 {
            return Err(bad(
                "grid points",
                self.grid_points as f64,
                "",
                "small enough that grid_points^(free h axes) <= 5000000",
            ));
        }
        Ok(())
    }
}

/// The three objectives of one design, and where the minima sit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Objectives {
    /// Smallest k over the flexion grid (maximised).
    pub min_k: f64,
    /// Where it is.
    pub theta_at_min_k: Angle,
    /// Smallest torque per newton over the grid, N mm / N (maximised).
    pub min_torque_per_newton_nmm: f64,
    /// Where it is.
    pub theta_at_min_torque: Angle,
    /// `2 l1 + h1 + h2 + h3 + h4`, mm (minimised).
    pub size_mm: f64,
}

impl Objectives {
    /// Whether `self` is at least as good as `other` in every objective and
    /// strictly better in one.
    pub fn dominates(&self, other: &Objectives) -> bool {
        let ge = self.min_k >= other.min_k
            && self.min_torque_per_newton_nmm >= other.min_torque_per_newton_nmm
            && self.size_mm <= other.size_mm;
        let gt = self.min_k > other.min_k
            || self.min_torque_per_newton_nmm > other.min_torque_per_newton_nmm
            || self.size_mm < other.size_mm;
        ge && gt
    }

    fn same(&self, other: &Objectives) -> bool {
        self.min_k.total_cmp(&other.min_k).is_eq()
            && self
                .min_torque_per_newton_nmm
                .total_cmp(&other.min_torque_per_newton_nmm)
                .is_eq()
            && self.size_mm.total_cmp(&other.size_mm).is_eq()
    }
}

/// One feasible design with its objectives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Design {
    /// l1 and h1..h4.
    pub geometry: Geometry,
    /// The objectives.
    pub objectives: Objectives,
    /// Link angle alpha at the start of the flexion range.
    pub alpha_from: Angle,
    /// Link angle alpha at the end of the flexion range.
    pub alpha_to: Angle,
}

/// Why a candidate h was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Infeasible {
    /// A length is negative or not finite, or r1 or r2 is zero.
    InvalidGeometry,
    /// Eq 10 fails.
    Eq10,
    /// O1 crosses line AC inside the range (Eq 9 along theta).
    DeadPoint,
    /// O1 comes closer than the margin to line AC (Eq 9 along theta, margin).
    ArmBelowMargin,
    /// The links would have to be longer than the l1 range allows (Eqs 7-8).
    L1AboveRange,
    /// A printed form of Eqs 7-10 fails (outside the range's own checks).
    PrintedForm,
}

impl Infeasible {
    /// A short description.
    pub fn describe(self) -> &'static str {
        match self {
            Infeasible::InvalidGeometry => "invalid geometry",
            Infeasible::Eq10 => "Eq 10 fails (h1 <= h2 and h3 <= h4)",
            Infeasible::DeadPoint => "dead point inside the range (Eq 9 along theta)",
            Infeasible::ArmBelowMargin => "O1 closer than the margin to line AC (Eq 9 along theta)",
            Infeasible::L1AboveRange => {
                "closing the links needs l1 above its range (Eqs 7-8 along theta)"
            }
            Infeasible::PrintedForm => "a printed form of Eqs 7-9 fails",
        }
    }
}

/// `2 l1 + h1 + h2 + h3 + h4`, mm.
pub fn size_mm(g: &Geometry) -> f64 {
    2.0 * g.l1_mm + g.h_mm.iter().sum::<f64>()
}

/// Evaluates the design with offsets `h_mm` and the best l1 for them.
pub fn evaluate(h_mm: [f64; 4], spec: &SearchSpec) -> Result<Design, Infeasible> {
    let probe = Geometry::new(1.0, h_mm);
    if probe.validate("design").is_err() {
        return Err(Infeasible::InvalidGeometry);
    }
    let [h1, h2, h3, h4] = h_mm;
    if (h1 - h2).max(h3 - h4) <= MARGIN_TOLERANCE_MM {
        return Err(Infeasible::Eq10);
    }
    let base = Linkage::new(&probe);
    let (t0, t1) = (spec.flexion.from(), spec.flexion.to());
    let phi = base.phi().rad();
    // O1 on the measuring side of AC at every theta: 0 < phi - theta < 180 deg.
    if !(phi - t1.rad() > 0.0 && phi - t0.rad() < core::f64::consts::PI) {
        return Err(Infeasible::DeadPoint);
    }
    // Closure with the margin, along theta and in the printed forms of Eqs 7-8.
    let widest = base
        .max_ac_mm(t0, t1)
        .max(h2 + h4)
        .max(base.ac_mm(Angle::RIGHT));
    let l1 = spec.l1_mm.lo_mm.max(0.5 * (widest + spec.margin_mm));
    if l1 > spec.l1_mm.hi_mm {
        return Err(Infeasible::L1AboveRange);
    }
    let geometry = Geometry::new(l1, h_mm);
    if !ConstraintReport::of(&geometry).all_hold() {
        return Err(Infeasible::PrintedForm);
    }
    let link = base.with_l1(l1);
    let mut min_k = (Angle::ZERO, f64::INFINITY);
    let mut min_t = (Angle::ZERO, f64::INFINITY);
    for theta in spec.flexion.points() {
        let arm = link.arm_mm(theta);
        if arm < min_t.1 {
            min_t = (theta, arm);
        }
        // Closure holds with the margin by the choice of l1, so k is defined.
        let k = link.k(theta).ok_or(Infeasible::L1AboveRange)?;
        if k < min_k.1 {
            min_k = (theta, k);
        }
    }
    if min_t.1 < spec.margin_mm {
        return Err(Infeasible::ArmBelowMargin);
    }
    let alpha = |t: Angle| Angle::from_rad(2.0 * (link.ac_mm(t) / (2.0 * l1)).min(1.0).asin());
    Ok(Design {
        geometry,
        objectives: Objectives {
            min_k: min_k.1,
            theta_at_min_k: min_k.0,
            min_torque_per_newton_nmm: min_t.1,
            theta_at_min_torque: min_t.0,
            size_mm: size_mm(&geometry),
        },
        alpha_from: alpha(t0),
        alpha_to: alpha(t1),
    })
}

/// Progress of a search: `done` of about `total` candidate evaluations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Candidates evaluated so far.
    pub done: usize,
    /// Estimated total (grows when the front grows).
    pub total: usize,
}

/// The result of a search.
#[derive(Debug, Clone, PartialEq)]
pub struct Front {
    /// The non-dominated designs, by increasing size.
    pub designs: Vec<Design>,
    /// Candidates evaluated.
    pub evaluated: usize,
    /// Of which feasible.
    pub feasible: usize,
}

/// Inserts `d` into the non-dominated archive; returns whether it was kept.
pub fn insert(front: &mut Vec<Design>, d: Design) -> bool {
    if front
        .iter()
        .any(|f| f.objectives.dominates(&d.objectives) || f.objectives.same(&d.objectives))
    {
        return false;
    }
    front.retain(|f| !d.objectives.dominates(&f.objectives));
    front.push(d);
    true
}

/// Indices of up to `n` designs spread over the front: the best of each
/// objective first, then repeatedly the design farthest (in objectives
/// normalised to the front's span) from those already chosen. Deterministic.
pub fn spread(designs: &[Design], n: usize) -> Vec<usize> {
    if designs.len() <= n {
        return (0..designs.len()).collect();
    }
    let coords: Vec<[f64; 3]> = {
        let raw: Vec<[f64; 3]> = designs
            .iter()
            .map(|d| {
                let o = &d.objectives;
                [o.min_k, o.min_torque_per_newton_nmm, o.size_mm]
            })
            .collect();
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for c in &raw {
            for j in 0..3 {
                lo[j] = lo[j].min(c[j]);
                hi[j] = hi[j].max(c[j]);
            }
        }
        raw.iter()
            .map(|c| {
                let mut out = [0.0; 3];
                for j in 0..3 {
                    let w = hi[j] - lo[j];
                    out[j] = if w > 0.0 { (c[j] - lo[j]) / w } else { 0.0 };
                }
                out
            })
            .collect()
    };
    let argbest = |j: usize, maximise: bool| {
        let mut best = 0;
        for (i, c) in coords.iter().enumerate() {
            let better = if maximise {
                c[j] > coords[best][j]
            } else {
                c[j] < coords[best][j]
            };
            if better {
                best = i;
            }
        }
        best
    };
    let dist2 = |a: &[f64; 3], b: &[f64; 3]| {
        (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
    };
    let mut chosen: Vec<usize> = Vec::with_capacity(n);
    for i in [argbest(2, false), argbest(0, true), argbest(1, true)] {
        // An extreme within 2% of one already chosen adds nothing to a table.
        let near = chosen.iter().any(|&c| dist2(&coords[c], &coords[i]) < 4e-4);
        if !near && chosen.len() < n {
            chosen.push(i);
        }
    }
    let mut nearest: Vec<f64> = coords
        .iter()
        .map(|c| {
            chosen
                .iter()
                .map(|&s| dist2(c, &coords[s]))
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    while chosen.len() < n {
        let mut far = 0;
        for i in 0..coords.len() {
            if nearest[i] > nearest[far] {
                far = i;
            }
        }
        chosen.push(far);
        for i in 0..coords.len() {
            nearest[i] = nearest[i].min(dist2(&coords[i], &coords[far]));
        }
    }
    chosen
}

fn thin(front: &mut Vec<Design>, n: usize) {
    if front.len() > n {
        let mut keep = spread(front, n);
        keep.sort_unstable();
        let mut it = keep.into_iter().peekable();
        let mut i = 0;
        front.retain(|_| {
            let k = it.peek() == Some(&i);
            if k {
                it.next();
            }
            i += 1;
            k
        });
    }
}

/// Runs the search. `rng` drives the refinement (seed it; the CLI prints the
/// seed); `progress` is called after every batch of evaluations.
pub fn search<R: Rng + ?Sized>(
    spec: &SearchSpec,
    rng: &mut R,
    progress: &mut dyn FnMut(Progress),
) -> Result<Front, DesignError> {
    spec.validate()?;
    for (i, r) in spec.h_mm.iter().enumerate() {
        ParamRange::new(H_NAMES[i], r.lo_mm, r.hi_mm)?;
    }
    ParamRange::new("l1", spec.l1_mm.lo_mm, spec.l1_mm.hi_mm)?;

    let free: Vec<usize> = (0..4).filter(|&j| !spec.h_mm[j].is_fixed()).collect();
    let n = spec.grid_points;
    // At most 4 free axes, and validate() bounded n^free.
    let grid_total: usize = (0..free.len()).map(|_| n).product();
    let mut stats = Stats::default();
    let mut front: Vec<Design> = Vec::new();
    let mut done = 0;
    let estimate = |done: usize, front_len: usize, rounds_left: usize| {
        done + rounds_left * spec.samples * front_len.clamp(1, spec.max_front)
    };

    // Stage 1: the full grid over the free axes.
    let mut idx = vec![0usize; free.len()];
    for count in 0..grid_total {
        let mut h = spec.h_mm.map(|r| r.lo_mm);
        for (a, &j) in free.iter().enumerate() {
            let r = spec.h_mm[j];
            h[j] = r.lo_mm + r.width() * idx[a] as f64 / (n - 1) as f64;
        }
        stats.add(&evaluate(h, spec), &mut front);
        // Odometer increment over the free axes.
        for slot in idx.iter_mut() {
            *slot += 1;
            if *slot < n {
                break;
            }
            *slot = 0;
        }
        done = count + 1;
        if done % 4096 == 0 {
            progress(Progress {
                done,
                total: grid_total + estimate(0, front.len(), spec.rounds),
            });
        }
    }
    thin(&mut front, spec.max_front);
    progress(Progress {
        done,
        total: estimate(done, front.len(), spec.rounds),
    });

    // Stage 2: seeded local refinement with a shrinking box.
    for round in 0..spec.rounds {
        let scale = 0.5_f64.powf(round as f64) / (n - 1) as f64;
        let parents: Vec<[f64; 4]> = front.iter().map(|d| d.geometry.h_mm).collect();
        for parent in parents {
            for _ in 0..spec.samples {
                let mut h = parent;
                for &j in &free {
                    let r = spec.h_mm[j];
                    let radius = r.width() * scale;
                    let v = h[j] + rng.random_range(-radius..=radius);
                    h[j] = v.clamp(r.lo_mm, r.hi_mm);
                }
                stats.add(&evaluate(h, spec), &mut front);
                done += 1;
            }
        }
        thin(&mut front, spec.max_front);
        progress(Progress {
            done,
            total: estimate(done, front.len(), spec.rounds - round - 1),
        });
    }

    if front.is_empty() {
        return Err(DesignError::NoFeasibleDesign {
            evaluated: done,
            theta_from_deg: spec.flexion.from().deg(),
            theta_to_deg: spec.flexion.to().deg(),
            margin_mm: spec.margin_mm,
            most_common: stats.most_common().describe(),
        });
    }
    debug_assert!(front.iter().all(|d| {
        spec.l1_mm.contains(d.geometry.l1_mm)
            && d.geometry
                .h_mm
                .iter()
                .zip(&spec.h_mm)
                .all(|(h, r)| r.contains(*h))
    }));
    front.sort_by(|a, b| a.objectives.size_mm.total_cmp(&b.objectives.size_mm));
    Ok(Front {
        designs: front,
        evaluated: done,
        feasible: stats.feasible,
    })
}

#[derive(Default)]
struct Stats {
    feasible: usize,
    reasons: [usize; 6],
}

impl Stats {
    const ORDER: [Infeasible; 6] = [
        Infeasible::InvalidGeometry,
        Infeasible::Eq10,
        Infeasible::DeadPoint,
        Infeasible::ArmBelowMargin,
        Infeasible::L1AboveRange,
        Infeasible::PrintedForm,
    ];

    fn add(&mut self, r: &Result<Design, Infeasible>, front: &mut Vec<Design>) {
        match r {
            Ok(d) => {
                self.feasible += 1;
                insert(front, *d);
            }
            Err(why) => {
                if let Some(i) = Self::ORDER.iter().position(|w| w == why) {
                    self.reasons[i] += 1;
                }
            }
        }
    }

    fn most_common(&self) -> Infeasible {
        let mut best = 0;
        for i in 0..self.reasons.len() {
            if self.reasons[i] > self.reasons[best] {
                best = i;
            }
        }
        Self::ORDER[best]
    }
}
