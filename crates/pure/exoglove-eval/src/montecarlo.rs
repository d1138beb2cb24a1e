//! The Monte Carlo: for each trial, a hand, ruler values and one simulated
//! session per method, calibrated and scored over the full flexion range.

use crate::error::EvalError;
use crate::method::{Estimator, MethodSpec};
use crate::setting::{JOINT, Setting};
use crate::simulate::{self, TrialHand};
use crate::stats::Summary;
use crate::uncertainty::{Interval, Ranking, median_interval};
use exoglove_calib::{
    Bounds, GaOptions, JointProblem, MapOptions, Method, Objective, Options, calibrate_joint,
};
use exoglove_core::{Angle, Geometry, Identifiable, JointModel};

/// Most trials one run may have.
pub const MAX_TRIALS: usize = 10_000_000;

/// A Monte Carlo run: setting, methods, trial count and seed.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// What is simulated.
    pub setting: Setting,
    /// The methods compared (each gets its own session of every trial).
    pub methods: Vec<MethodSpec>,
    /// Number of trials.
    pub trials: usize,
    /// Master seed (every random stream derives from it and the trial).
    pub seed: u64,
    /// GA options (the seed is replaced by one derived per trial).
    pub ga: GaOptions,
    /// Optimality tolerance handed to the engine's branch and bound.
    pub gap_tol: Angle,
}

impl Plan {
    /// A plan with the engine's default GA and a branch-and-bound gap
    /// tolerance of 1e-3 deg (of the posture E_max or RMS; it moves the
    /// medians of the full-range errors by less than 0.5%, and halves the
    /// cost of the least-squares methods against 1e-5 deg).
    pub fn new(setting: Setting, methods: Vec<MethodSpec>, trials: usize, seed: u64) -> Plan {
        Plan {
            setting,
            methods,
            trials,
            seed,
            ga: GaOptions::default(),
            gap_tol: Angle::from_deg(1e-3),
        }
    }

    /// Checks the setting, the trial count and that there is a method.
    pub fn validate(&self) -> Result<(), EvalError> {
        self.setting.validate()?;
        if !(1..=MAX_TRIALS).contains(&self.trials) {
            return Err(EvalError::InvalidValue {
                quantity: "trials",
                value: self.trials as f64,
                unit: "",
                requirement: "1..=10000000",
            });
        }
        if self.methods.is_empty() {
            return Err(EvalError::InvalidMethod {
                spec: String::new(),
                reason: "no method to evaluate".into(),
            });
        }
        if !(self.gap_tol.is_finite() && self.gap_tol.rad() > 0.0) {
            return Err(EvalError::InvalidValue {
                quantity: "gap tolerance",
                value: self.gap_tol.deg(),
                unit: "deg",
                requirement: "finite and > 0",
            });
        }
        Ok(())
    }

    /// Every block angle any method uses (the true hand must reach them).
    pub fn all_blocks(&self) -> Vec<Angle> {
        self.methods
            .iter()
            .flat_map(|m| m.blocks.iter().copied())
            .collect()
    }
}

/// The full-range error of one calibration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Score {
    /// RMS over the scoring grid of `theta_calibrated(alpha) - theta_true`.
    pub rms: Angle,
    /// Largest absolute error over the grid.
    pub max: Angle,
}

/// What one method did in one trial.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Calibrated and scored.
    Scored(Score),
    /// The method returned an error (ranked as worse than any score).
    Failed(String),
}

impl Outcome {
    /// The RMS in radians, or infinity for a failure.
    pub fn rms_rad(&self) -> f64 {
        match self {
            Outcome::Scored(s) => s.rms.rad(),
            Outcome::Failed(_) => f64::INFINITY,
        }
    }

    /// The max in radians, or infinity for a failure.
    pub fn max_rad(&self) -> f64 {
        match self {
            Outcome::Scored(s) => s.max.rad(),
            Outcome::Failed(_) => f64::INFINITY,
        }
    }
}

/// One trial: the hand and one outcome per method, in plan order.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialOutcome {
    /// Trial index.
    pub trial: usize,
    /// The true geometry.
    pub truth: Geometry,
    /// The ruler values, mm.
    pub ruler_mm: [f64; 4],
    /// One per method.
    pub outcomes: Vec<Outcome>,
}

/// The distribution of one method's figures over the trials.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodSummary {
    /// Method id.
    pub id: String,
    /// Trials in which the method failed.
    pub failures: usize,
    /// The first failure's message, if any.
    pub first_failure: Option<String>,
    /// Full-range RMS, radians (failures count as infinite).
    pub rms: Summary,
    /// Full-range max, radians (failures count as infinite).
    pub max: Summary,
    /// 95% bootstrap interval of the median RMS, radians.
    pub rms_median_interval: Interval,
    /// 95% bootstrap interval of the median max, radians.
    pub max_median_interval: Interval,
}

/// A finished run.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Every trial, in order.
    pub trials: Vec<TrialOutcome>,
    /// One per method, in plan order.
    pub summaries: Vec<MethodSummary>,
    /// The methods by median RMS, with paired-bootstrap steps.
    pub ranking: Ranking,
}

/// Bootstrap stream indices: intervals of method `i` use `2 i` (RMS) and
/// `2 i + 1` (max); ranking steps start at this base.
const RANKING_STREAMS: u64 = 1 << 32;

impl Evaluation {
    /// Every method's per-trial RMS, radians (failures infinite), in plan
    /// order: `figures[method][trial]`.
    pub fn rms_figures(&self) -> Vec<Vec<f64>> {
        rms_figures(&self.trials, self.summaries.len())
    }
}

/// The true hand's alpha on the scoring grid.
pub(crate) struct TruthGrid {
    pub theta: Vec<Angle>,
    pub alpha: Vec<Angle>,
}

impl TruthGrid {
    pub(crate) fn new(model: &JointModel, grid: &[Angle]) -> Result<TruthGrid, EvalError> {
        let alpha = grid
            .iter()
            .map(|t| model.alpha(*t))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(TruthGrid {
            theta: grid.to_vec(),
            alpha,
        })
    }

    /// Scores a calibrated `(r1, r2, phi)`.
    pub(crate) fn score(&self, id: Identifiable) -> Result<Score, String> {
        let model = JointModel::from_identifiable(JOINT, id).map_err(|e| e.to_string())?;
        let (mut ss, mut mx) = (0.0f64, 0.0f64);
        for (t, a) in self.theta.iter().zip(&self.alpha) {
            let cal = model.theta(*a).map_err(|_| {
                format!(
                    "the calibrated model cannot reach alpha = {:.3} deg (true theta {:.2} deg)",
                    a.deg(),
                    t.deg()
                )
            })?;
            let e = (cal - *t).rad();
            ss += e * e;
            mx = mx.max(e.abs());
        }
        Ok(Score {
            rms: Angle::from_rad((ss / self.theta.len() as f64).sqrt()),
            max: Angle::from_rad(mx),
        })
    }
}

/// Options of the engine for simulated sessions: the finger does not move
/// on the block, so the spread check is off (it would reject high sensor
/// noise settings).
fn engine_options(plan: &Plan, objective: Objective) -> Options {
    Options {
        objective,
        max_spread: Angle::from_deg(180.0),
        gap_tol: plan.gap_tol,
        ..Options::default()
    }
}

/// `(r1, r2, phi)` calibrated by method `m` from `postures`, or why not.
pub fn calibrate(
    plan: &Plan,
    hand: &TrialHand,
    m: &MethodSpec,
    postures: Vec<exoglove_calib::Posture>,
    trial: usize,
) -> Result<Identifiable, String> {
    let s = &plan.setting;
    let l1 = hand.truth.l1_mm;
    // The earlier two-posture method knows no bounds (the paper: it "supposed
    // that the values of h1, h3 are known"): its two roots for h4 straddle
    // the vertex of a parabola, and the paper's bounds would reject most of
    // its answers. It gets only h >= 0 and Eqs 7-10 (which the engine keeps).
    let (bounds, relations) = if m.estimator == Estimator::TwoPosture {
        let wide = Bounds {
            h_mm: [(0.0, 4.0 * l1); 4],
        };
        (wide, Vec::new())
    } else {
        (s.bounds.bounds(&hand.ruler_mm), s.relations.clone())
    };
    let (method, objective) = match m.estimator {
        Estimator::Minimax => (Method::Optimal, Objective::Minimax),
        Estimator::LeastSquares => (Method::Optimal, Objective::LeastSquares),
        Estimator::Ga => (
            Method::Ga(GaOptions {
                seed: simulate::ga_seed(plan.seed, trial),
                ..plan.ga
            }),
            Objective::Minimax,
        ),
        Estimator::TwoPosture => (Method::TwoPosture, Objective::Minimax),
        Estimator::RulerMap => (
            Method::Map(MapOptions {
                placement_sd: s.noise.placement_sd,
                sensor_sd: s.noise.sensor_sd,
                ruler_sd_mm: s.noise.ruler_sd_mm,
            }),
            Objective::LeastSquares,
        ),
    };
    let problem = JointProblem {
        name: JOINT.into(),
        l1_mm: l1,
        postures,
        bounds,
        relations,
        nominal_mm: m.estimator.uses_ruler().then_some(hand.ruler_mm),
    };
    let opts = engine_options(plan, objective);
    // The two-posture method's no-root case is the engine's least-squares
    // fallback (reported in the result as `TwoPostureSolution::LeastSquares`).
    calibrate_joint(&problem, &method, &opts)
        .map(|c| c.identifiable)
        .map_err(|e| e.to_string())
}

/// Runs trial `trial` of `plan` (does not validate the plan).
pub fn run_trial(plan: &Plan, trial: usize) -> Result<TrialOutcome, EvalError> {
    let s = &plan.setting;
    let hand = simulate::hand(s, plan.seed, trial, &plan.all_blocks())?;
    let truth = TruthGrid::new(&hand.model, &s.score_grid())?;
    let outcomes = plan
        .methods
        .iter()
        .map(|m| {
            let result = simulate::postures(s, &hand, &m.blocks, plan.seed, trial)
                .map_err(|e| e.to_string())
                .and_then(|p| calibrate(plan, &hand, m, p, trial))
                .and_then(|id| truth.score(id));
            match result {
                Ok(score) => Outcome::Scored(score),
                Err(why) => Outcome::Failed(why),
            }
        })
        .collect();
    Ok(TrialOutcome {
        trial,
        truth: hand.truth,
        ruler_mm: hand.ruler_mm,
        outcomes,
    })
}

/// Summaries per method of finished trials, and their ranking.
pub fn summarise(plan: &Plan, trials: Vec<TrialOutcome>) -> Evaluation {
    let rms_all = rms_figures(&trials, plan.methods.len());
    let summaries = plan
        .methods
        .iter()
        .zip(&rms_all)
        .enumerate()
        .map(|(i, (m, rms))| {
            let max: Vec<f64> = trials.iter().map(|t| t.outcomes[i].max_rad()).collect();
            let failed = trials.iter().filter_map(|t| match &t.outcomes[i] {
                Outcome::Failed(w) => Some(w),
                Outcome::Scored(_) => None,
            });
            MethodSummary {
                id: m.id.clone(),
                failures: failed.clone().count(),
                first_failure: failed.into_iter().next().cloned(),
                rms: Summary::of(rms),
                max: Summary::of(&max),
                rms_median_interval: median_interval(rms, plan.seed, 2 * i as u64),
                max_median_interval: median_interval(&max, plan.seed, 2 * i as u64 + 1),
            }
        })
        .collect();
    let ranking = Ranking::of(&rms_all, plan.seed, RANKING_STREAMS);
    Evaluation {
        trials,
        summaries,
        ranking,
    }
}

/// `figures[method][trial]`: every method's per-trial RMS, radians
/// (failures infinite).
fn rms_figures(trials: &[TrialOutcome], methods: usize) -> Vec<Vec<f64>> {
    (0..methods)
        .map(|i| trials.iter().map(|t| t.outcomes[i].rms_rad()).collect())
        .collect()
}

/// Runs every trial on this thread, calling `progress` after each.
pub fn evaluate_serial(plan: &Plan, progress: &dyn Fn()) -> Result<Evaluation, EvalError> {
    plan.validate()?;
    let trials = (0..plan.trials)
        .map(|t| {
            let r = run_trial(plan, t);
            progress();
            r
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(summarise(plan, trials))
}

/// Runs every trial on rayon's pool, calling `progress` after each (from
/// any thread). The result is identical to [`evaluate_serial`]'s: each trial
/// depends only on the plan and its index, and the trials are collected in
/// order.
#[cfg(feature = "parallel")]
pub fn evaluate_parallel(
    plan: &Plan,
    progress: &(dyn Fn() + Sync),
) -> Result<Evaluation, EvalError> {
    use rayon::prelude::*;
    plan.validate()?;
    let trials = (0..plan.trials)
        .into_par_iter()
        .map(|t| {
            let r = run_trial(plan, t);
            progress();
            r
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(summarise(plan, trials))
}
