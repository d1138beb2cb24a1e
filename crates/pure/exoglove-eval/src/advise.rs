//! Posture advice: which block angles minimise the expected full-range RMS
//! error for a given hand and noise model? (The paper's standard block has
//! 0/30/60/90 deg; nothing says it must.)
//!
//! **Objective.** The mean over `trials` simulated sessions of the
//! full-range RMS of the calibrated theta(alpha), with the fast
//! unconstrained least-squares fit ([`crate::fit::lsq_identifiable`], equal
//! to the engine's `optimal-lsq` inside the bounds) or the ruler-prior
//! estimator ([`crate::map`]). A failed fit counts as [`FAILURE_PENALTY_DEG`].
//! **Common random numbers:** every candidate set is scored on the same
//! hands, ruler values and per-posture noise draws (posture `j` of every set
//! gets the same placement and sensor noise), so differences between sets
//! are differences of the sets, not of the dice.
//!
//! **Search**, per number of blocks: every combination of a coarse grid over
//! the allowed range, then coordinate descent from the best few at steps
//! halving down to the fine step (each block moved by +-step while the set
//! improves). The best sets are then **re-scored on independent validation
//! trials** (with the baselines, again with common random numbers), which
//! removes the optimism of having picked the minimum of noisy estimates.

use crate::error::EvalError;
use crate::fit;
use crate::map::{self, MapWeights};
use crate::method::{blocks_text, evenly_spaced};
use crate::montecarlo::TruthGrid;
use crate::setting::{JOINT, Setting};
use crate::simulate::{self, TrialHand};
use crate::stats::Summary;
use exoglove_calib::{Options, samples};
use exoglove_core::Angle;
use std::collections::BTreeMap;

/// RMS charged for a failed fit in the objective, deg.
pub const FAILURE_PENALTY_DEG: f64 = 5.0;
/// Validation trials use trial indices from here on (independent streams).
pub const VALIDATION_OFFSET: usize = 1 << 40;
/// Most coarse combinations per size.
pub const MAX_COMBINATIONS: usize = 50_000;

/// The estimator the advice optimises for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AdviceEstimator {
    /// Least squares on the postures (like `optimal-lsq`).
    LeastSquares,
    /// Least squares with the ruler prior (like `ruler-map`).
    RulerMap,
}

impl AdviceEstimator {
    /// Its estimator's name in a method id (`lsq@...`, `map@...`).
    pub fn id(self) -> &'static str {
        match self {
            AdviceEstimator::LeastSquares => "lsq",
            AdviceEstimator::RulerMap => "map",
        }
    }
}

/// What to search.
#[derive(Debug, Clone, PartialEq)]
pub struct AdviceSpec {
    /// Numbers of blocks to advise on (each 3..=12).
    pub sizes: Vec<usize>,
    /// Lowest allowed block angle.
    pub block_from: Angle,
    /// Highest allowed block angle.
    pub block_to: Angle,
    /// Step of the exhaustive coarse grid.
    pub coarse_step: Angle,
    /// Finest step of the local search.
    pub fine_step: Angle,
    /// Smallest gap between two blocks (distinct faces of a real block).
    /// With a gap near 0 the optimum repeats postures: for a model with three
    /// unknowns, the best design re-seats the finger at three angles.
    pub min_gap: Angle,
    /// Search trials.
    pub trials: usize,
    /// Validation trials.
    pub validation_trials: usize,
    /// Estimator.
    pub estimator: AdviceEstimator,
    /// Best sets reported per size.
    pub keep: usize,
}

impl AdviceSpec {
    /// Sizes 3, 4, 5 over 0..90 deg, coarse 10 deg, fine 1 deg, least squares.
    pub fn new(trials: usize) -> AdviceSpec {
        AdviceSpec {
            sizes: vec![3, 4, 5],
            block_from: Angle::ZERO,
            block_to: Angle::RIGHT,
            coarse_step: Angle::from_deg(10.0),
            fine_step: Angle::from_deg(1.0),
            min_gap: Angle::from_deg(5.0),
            trials,
            validation_trials: trials,
            estimator: AdviceEstimator::LeastSquares,
            keep: 3,
        }
    }

    fn validate(&self) -> Result<(), EvalError> {
        let bad = |quantity, value: f64, unit, requirement| {
            Err(EvalError::InvalidValue {
                quantity,
                value,
                unit,
                requirement,
            })
        };
        if self.sizes.is_empty() || self.sizes.iter().any(|n| !(3..=12).contains(n)) {
            return bad(
                "number of blocks",
                self.sizes
                    .iter()
                    .copied()
                    .find(|n| !(3..=12).contains(n))
                    .unwrap_or(0) as f64,
                "",
                "3..=12 (at least one)",
            );
        }
        let (a, b) = (self.block_from.deg(), self.block_to.deg());
        if !(a.is_finite() && b.is_finite() && a < b && a >= -90.0 && b <= 180.0) {
            return bad(
                "block range end",
                b,
                "deg",
                "finite, above the start, within -90..180",
            );
        }
        let (c, f) = (self.coarse_step.deg(), self.fine_step.deg());
        if !(f.is_finite() && f >= 0.01 && c.is_finite() && c >= f && (b - a) / c <= 200.0) {
            return bad(
                "coarse step",
                c,
                "deg",
                "finite, >= the fine step (>= 0.01 deg), at most 200 steps over the range",
            );
        }
        if !(1..=1_000_000).contains(&self.trials)
            || !(1..=1_000_000).contains(&self.validation_trials)
        {
            return bad(
                "advice trials",
                self.trials.min(self.validation_trials) as f64,
                "",
                "1..=1000000",
            );
        }
        let g = self.min_gap.deg();
        if !(g.is_finite() && g >= 0.0) {
            return bad("minimum gap between blocks", g, "deg", "finite and >= 0");
        }
        for &n in &self.sizes {
            if (b - a) / g.max(f) < (n - 1) as f64 {
                return bad(
                    "minimum gap between blocks",
                    g,
                    "deg",
                    "small enough to fit every block into the range",
                );
            }
        }
        Ok(())
    }
}

/// One block set and how it did.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The blocks, increasing.
    pub blocks: Vec<Angle>,
    /// Mean full-range RMS (failures at the penalty), rad: the objective.
    pub objective_rad: f64,
    /// Full-range RMS over the trials, rad (failures infinite).
    pub rms: Summary,
    /// Full-range max over the trials, rad.
    pub max: Summary,
    /// Failed fits.
    pub failures: usize,
}

impl Candidate {
    /// `0/30/60/90` style.
    pub fn label(&self) -> String {
        blocks_text(&self.blocks)
    }
}

/// The advice for one number of blocks.
#[derive(Debug, Clone, PartialEq)]
pub struct SizeAdvice {
    /// Number of blocks.
    pub size: usize,
    /// The best sets, re-scored on the validation trials, best first.
    pub best: Vec<Candidate>,
    /// Evenly spaced blocks over the range, on the validation trials.
    pub evenly_spaced: Candidate,
    /// Sets scored during the search.
    pub evaluated: usize,
}

/// The advice.
#[derive(Debug, Clone, PartialEq)]
pub struct Advice {
    /// The paper's 0/30/60/90 on the validation trials (the reference point).
    pub paper: Candidate,
    /// Per size, in the order asked.
    pub sizes: Vec<SizeAdvice>,
}

struct Trials {
    hands: Vec<TrialHand>,
    truth: Vec<TruthGrid>,
    first: usize,
}

struct Scorer<'a> {
    setting: &'a Setting,
    spec: &'a AdviceSpec,
    seed: u64,
    opts: Options,
}

impl Scorer<'_> {
    fn trials(&self, first: usize, n: usize) -> Result<Trials, EvalError> {
        let range = [self.spec.block_from, self.spec.block_to];
        let grid = self.setting.score_grid();
        let mut hands = Vec::with_capacity(n);
        let mut truth = Vec::with_capacity(n);
        for t in first..first + n {
            let h = simulate::hand(self.setting, self.seed, t, &range)?;
            truth.push(TruthGrid::new(&h.model, &grid)?);
            hands.push(h);
        }
        Ok(Trials {
            hands,
            truth,
            first,
        })
    }

    /// RMS and max (rad) of one session, or `None` when the fit failed.
    fn session(&self, tr: &Trials, i: usize, blocks: &[Angle]) -> Option<(f64, f64)> {
        let hand = &tr.hands[i];
        let p = simulate::postures(self.setting, hand, blocks, self.seed, tr.first + i).ok()?;
        let l1 = hand.truth.l1_mm;
        let mut t = Vec::with_capacity(p.len());
        let mut a = Vec::with_capacity(p.len());
        for (j, q) in p.iter().enumerate() {
            let c = samples::combine(JOINT, j, q, &self.opts).ok()?;
            t.push(c.theta.rad());
            a.push(c.alpha);
        }
        let id = match self.spec.estimator {
            AdviceEstimator::LeastSquares => {
                let d: Vec<f64> = a.iter().map(|x| fit::ac2(l1, *x)).collect();
                fit::lsq_identifiable(l1, &t, &d)?
            }
            AdviceEstimator::RulerMap => {
                let n = &self.setting.noise;
                let w = MapWeights {
                    placement_rad: n.placement_sd.rad(),
                    alpha_rad: n.sensor_sd.rad() / (n.samples as f64).sqrt(),
                    ruler_mm: n.ruler_sd_mm,
                };
                let bounds = self.setting.bounds.bounds(&hand.ruler_mm);
                let ar: Vec<f64> = a.iter().map(|x| x.rad()).collect();
                map::fit(l1, &t, &ar, &hand.ruler_mm, &bounds, &w)?.1
            }
        };
        let s = tr.truth[i].score(id).ok()?;
        Some((s.rms.rad(), s.max.rad()))
    }

    fn candidate(&self, tr: &Trials, blocks: &[Angle]) -> Candidate {
        let mut rms = Vec::with_capacity(tr.hands.len());
        let mut max = Vec::with_capacity(tr.hands.len());
        let mut failures = 0;
        let mut sum = 0.0;
        for i in 0..tr.hands.len() {
            match self.session(tr, i, blocks) {
                Some((r, m)) => {
                    rms.push(r);
                    max.push(m);
                    sum += r;
                }
                None => {
                    failures += 1;
                    rms.push(f64::INFINITY);
                    max.push(f64::INFINITY);
                    sum += FAILURE_PENALTY_DEG.to_radians();
                }
            }
        }
        Candidate {
            blocks: blocks.to_vec(),
            objective_rad: sum / tr.hands.len() as f64,
            rms: Summary::of(&rms),
            max: Summary::of(&max),
            failures,
        }
    }

    /// Scores a batch (in parallel with the `parallel` feature; the result
    /// does not depend on it).
    fn batch(&self, tr: &Trials, sets: &[Vec<Angle>]) -> Vec<Candidate> {
        #[cfg(feature = "parallel")]
        {
            use rayon::prelude::*;
            sets.par_iter().map(|s| self.candidate(tr, s)).collect()
        }
        #[cfg(not(feature = "parallel"))]
        {
            sets.iter().map(|s| self.candidate(tr, s)).collect()
        }
    }
}

/// All `k`-subsets of `0..n` in lexicographic order (at most `cap`).
fn combinations(n: usize, k: usize, cap: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    if k > n {
        return out;
    }
    let mut idx: Vec<usize> = (0..k).collect();
    loop {
        out.push(idx.clone());
        if out.len() >= cap {
            return out;
        }
        let mut i = k;
        while i > 0 && idx[i - 1] == i - 1 + n - k {
            i -= 1;
        }
        if i == 0 {
            return out;
        }
        idx[i - 1] += 1;
        for j in i..k {
            idx[j] = idx[j - 1] + 1;
        }
    }
}

/// Map key of a set: its angles in millidegrees.
fn key(blocks: &[Angle]) -> Vec<i64> {
    blocks
        .iter()
        // Validated angles are within +-180 deg: the cast is exact.
        .map(|b| {
            #[allow(clippy::cast_possible_truncation)]
            let k = (b.deg() * 1000.0).round() as i64;
            k
        })
        .collect()
}

/// Searches block sets for every size of `spec`. `progress` is called with
/// the number of sets scored so far (from any thread).
pub fn advise(
    setting: &Setting,
    spec: &AdviceSpec,
    seed: u64,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Advice, EvalError> {
    setting.validate()?;
    spec.validate()?;
    let scorer = Scorer {
        setting,
        spec,
        seed,
        opts: Options {
            max_spread: Angle::from_deg(180.0),
            ..Options::default()
        },
    };
    let search = scorer.trials(0, spec.trials)?;
    let validation = scorer.trials(VALIDATION_OFFSET, spec.validation_trials)?;
    let (lo, hi) = (spec.block_from.deg(), spec.block_to.deg());
    let coarse: Vec<f64> = {
        let c = spec.coarse_step.deg();
        // Validated: at most 200 steps.
        #[allow(clippy::cast_possible_truncation)]
        let n = ((hi - lo) / c + 1e-9).floor() as usize;
        let mut g: Vec<f64> = (0..=n).map(|i| lo + c * i as f64).collect();
        if hi - g.last().copied().unwrap_or(lo) > 1e-9 {
            g.push(hi);
        }
        g
    };
    let fine = spec.fine_step.deg();
    let gap = spec.min_gap.deg().max(fine);
    let mut scored = 0usize;
    let mut sizes = Vec::new();
    for &n in &spec.sizes {
        let mut seen: BTreeMap<Vec<i64>, Candidate> = BTreeMap::new();
        let mut run = |sets: Vec<Vec<Angle>>, seen: &mut BTreeMap<Vec<i64>, Candidate>| {
            let fresh: Vec<Vec<Angle>> = sets
                .into_iter()
                .filter(|s| !seen.contains_key(&key(s)))
                .collect();
            let mut unique: Vec<Vec<Angle>> = Vec::new();
            for s in fresh {
                if !unique.iter().any(|u| key(u) == key(&s)) {
                    unique.push(s);
                }
            }
            for c in scorer.batch(&search, &unique) {
                seen.insert(key(&c.blocks), c);
            }
            scored += unique.len();
            progress(scored);
        };
        let combos = combinations(coarse.len(), n, MAX_COMBINATIONS);
        run(
            combos
                .iter()
                .map(|c| c.iter().map(|&i| coarse[i]).collect::<Vec<f64>>())
                .filter(|s| s.windows(2).all(|w| w[1] - w[0] >= gap - 1e-9))
                .map(|s| s.iter().map(|d| Angle::from_deg(*d)).collect())
                .collect(),
            &mut seen,
        );
        // Coordinate descent from the best three coarse sets.
        let mut ranked: Vec<&Candidate> = seen.values().collect();
        ranked.sort_by(|a, b| a.objective_rad.total_cmp(&b.objective_rad));
        let starts: Vec<Vec<f64>> = ranked
            .iter()
            .take(3)
            .map(|c| c.blocks.iter().map(|b| b.deg()).collect())
            .collect();
        for start in starts {
            let mut cur = start;
            let mut step = spec.coarse_step.deg() / 2.0;
            loop {
                let step_now = step.max(fine);
                loop {
                    let mut neigh: Vec<Vec<Angle>> = Vec::new();
                    for i in 0..n {
                        for dir in [-1.0, 1.0] {
                            let mut s = cur.clone();
                            s[i] = (s[i] + dir * step_now).clamp(lo, hi);
                            s.sort_by(f64::total_cmp);
                            if s.windows(2).all(|w| w[1] - w[0] >= gap - 1e-9) {
                                neigh.push(s.iter().map(|d| Angle::from_deg(*d)).collect());
                            }
                        }
                    }
                    run(neigh.clone(), &mut seen);
                    let cur_obj = seen
                        .get(&key(&cur
                            .iter()
                            .map(|d| Angle::from_deg(*d))
                            .collect::<Vec<_>>()))
                        .map_or(f64::INFINITY, |c| c.objective_rad);
                    let best = neigh
                        .iter()
                        .filter_map(|s| seen.get(&key(s)))
                        .min_by(|a, b| a.objective_rad.total_cmp(&b.objective_rad));
                    match best {
                        Some(b) if b.objective_rad < cur_obj => {
                            cur = b.blocks.iter().map(|x| x.deg()).collect();
                        }
                        _ => break,
                    }
                }
                if step_now <= fine {
                    break;
                }
                step /= 2.0;
            }
        }
        let mut ranked: Vec<&Candidate> = seen.values().collect();
        ranked.sort_by(|a, b| a.objective_rad.total_cmp(&b.objective_rad));
        let top: Vec<Vec<Angle>> = ranked
            .iter()
            .take(spec.keep.max(1))
            .map(|c| c.blocks.clone())
            .collect();
        let evaluated = seen.len();
        let mut best = scorer.batch(&validation, &top);
        best.sort_by(|a, b| a.objective_rad.total_cmp(&b.objective_rad));
        let evenly = scorer.candidate(
            &validation,
            &evenly_spaced(n, spec.block_from, spec.block_to),
        );
        sizes.push(SizeAdvice {
            size: n,
            best,
            evenly_spaced: evenly,
            evaluated,
        });
    }
    let paper = scorer.candidate(&validation, &crate::method::MethodSpec::paper_blocks());
    Ok(Advice { paper, sizes })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combinations_are_all_subsets() {
        let c = combinations(5, 3, 1000);
        assert_eq!(c.len(), 10);
        assert_eq!(c[0], vec![0, 1, 2]);
        assert_eq!(c[9], vec![2, 3, 4]);
        assert_eq!(combinations(10, 4, 1000).len(), 210);
        assert_eq!(combinations(10, 4, 7).len(), 7);
    }
}
