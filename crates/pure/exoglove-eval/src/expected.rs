//! The expected full-range error of one calibration: a Monte Carlo of the
//! same protocol (its blocks, method and samples per posture) on the
//! calibrated linkage, taken as the truth.
//!
//! The residuals at the blocks cannot say how wrong theta is between and
//! beyond them (with three postures they are zero); this says what the same
//! blocks, method and stated noise would get wrong if the calibrated linkage
//! were the hand's.
//!
//! ```
//! use exoglove_calib::{Bounds, HParam, JointProblem, MapOptions, Method, Options, Posture, Relation, calibrate_joint};
//! use exoglove_core::Angle;
//! use exoglove_eval::expected::expected_error;
//!
//! // The paper's index PIP joint (Fig 8, Eqs 12-13).
//! let posture = |t: f64, a: f64| Posture { theta: Angle::from_deg(t), alpha_samples: vec![Angle::from_deg(a)] };
//! let pip = JointProblem {
//!     name: "index.pip".into(),
//!     l1_mm: 30.0,
//!     postures: vec![posture(0.0, 34.43), posture(30.0, 58.34), posture(60.0, 81.04), posture(90.0, 100.01)],
//!     bounds: Bounds::PAPER_INDEX_PIP,
//!     relations: vec![Relation { lhs: HParam::H1, rhs: HParam::H3 }, Relation { lhs: HParam::H2, rhs: HParam::H4 }],
//!     nominal_mm: None,
//! };
//! let options = Options::default();
//! let cal = calibrate_joint(&pip, &Method::Optimal, &options)?;
//! let e = expected_error(&cal, &pip, &Method::Optimal, options.objective, &MapOptions::REFERENCE, 8, 1)?;
//! assert_eq!((e.scored_from, e.scored_to), (Angle::ZERO, Angle::RIGHT));
//! assert_eq!(e.samples_per_posture, 1);
//! let rms = e.rms_median.expect("no session failed").deg();
//! assert!(rms > 0.1 && rms < 1.0, "{rms}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::error::EvalError;
use crate::method::{Estimator, MethodSpec};
use crate::montecarlo::Plan;
use crate::setting::{BoundsRule, NoiseModel, Setting, Truth};
use exoglove_calib::{JointCalibration, JointProblem, MapOptions, Method, Objective};
use exoglove_core::Angle;

/// Simulated sessions per joint for estimates a person waits for (a live
/// glove's startup calibration, the dashboard's wizard).
pub const LIVE_TRIALS: usize = 100;

/// The estimator of calibration `method` with `objective` (the objective
/// matters to `Method::Optimal` only: the GA minimises E_max, two-posture
/// solves, `Method::Map` is least squares with the ruler prior).
pub fn estimator_of(method: &Method, objective: Objective) -> Estimator {
    match (method, objective) {
        (Method::Optimal, Objective::Minimax) => Estimator::Minimax,
        (Method::Optimal, Objective::LeastSquares) => Estimator::LeastSquares,
        (Method::Ga(_), _) => Estimator::Ga,
        (Method::TwoPosture, _) => Estimator::TwoPosture,
        (Method::Map(_), _) => Estimator::RulerMap,
    }
}

/// The Monte Carlo estimate of a joint's full-range error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpectedError {
    /// Start of the flexion range scored: the smallest block angle.
    pub scored_from: Angle,
    /// End of the range scored: the largest block angle.
    pub scored_to: Angle,
    /// Simulated sessions.
    pub trials: usize,
    /// Their seed.
    pub seed: u64,
    /// The noise simulated.
    pub noise: MapOptions,
    /// Samples per posture simulated: the fewest kept in the real session.
    pub samples_per_posture: usize,
    /// Median of the full-range RMS; `None` when it is a failure (more than
    /// half the sessions failed).
    pub rms_median: Option<Angle>,
    /// 90th percentile of the full-range RMS (`None`: a failure).
    pub rms_p90: Option<Angle>,
    /// Median of the full-range max (`None`: a failure).
    pub max_median: Option<Angle>,
    /// 90th percentile of the full-range max (`None`: a failure).
    pub max_p90: Option<Angle>,
    /// Sessions whose calibration failed.
    pub failures: usize,
}

/// The expected full-range error of calibration `cal`, solved from
/// `problem` (its bounds and relations) with `method` and `objective`:
/// `trials` simulated sessions of the same blocks on `cal`'s linkage, with
/// the placement, sensor and ruler noise of `noise`
/// ([`MapOptions::REFERENCE`] is the reference protocol), seeded by `seed`.
/// Scored over the blocks' range in 0.5 deg steps.
///
/// Errors when the protocol cannot be simulated (no posture, a noise or
/// trial count out of range, a linkage the model rejects).
pub fn expected_error(
    cal: &JointCalibration,
    problem: &JointProblem,
    method: &Method,
    objective: Objective,
    noise: &MapOptions,
    trials: usize,
    seed: u64,
) -> Result<ExpectedError, EvalError> {
    let blocks: Vec<Angle> = cal.postures.iter().map(|p| p.theta).collect();
    let samples = cal
        .postures
        .iter()
        .map(|p| p.samples_used)
        .min()
        .unwrap_or(1)
        .max(1);
    let (from, to) = blocks
        .iter()
        .fold((Angle::RIGHT * 2.0, -Angle::RIGHT * 2.0), |(lo, hi), b| {
            (lo.min(*b), hi.max(*b))
        });
    let setting = Setting {
        name: cal.name.clone(),
        truth: Truth::Fixed(cal.geometry),
        bounds: BoundsRule::Fixed(problem.bounds),
        relations: problem.relations.clone(),
        noise: NoiseModel {
            placement_sd: noise.placement_sd,
            sensor_sd: noise.sensor_sd,
            samples,
            ruler_sd_mm: noise.ruler_sd_mm,
        },
        score_from: from,
        score_to: to,
        score_step: Angle::from_deg(0.5),
    };
    let spec = MethodSpec::new(estimator_of(method, objective), blocks)?;
    let mut plan = Plan::new(setting, vec![spec], trials, seed);
    if let Method::Ga(o) = method {
        plan.ga = *o;
    }
    #[cfg(feature = "parallel")]
    let eval = crate::montecarlo::evaluate_parallel(&plan, &|| {})?;
    #[cfg(not(feature = "parallel"))]
    let eval = crate::montecarlo::evaluate_serial(&plan, &|| {})?;
    let s = &eval.summaries[0];
    let fin = |r: f64| r.is_finite().then(|| Angle::from_rad(r));
    Ok(ExpectedError {
        scored_from: from,
        scored_to: to,
        trials: plan.trials,
        seed: plan.seed,
        noise: *noise,
        samples_per_posture: samples,
        rms_median: fin(s.rms.median),
        rms_p90: fin(s.rms.p90),
        max_median: fin(s.max.median),
        max_p90: fin(s.max.p90),
        failures: s.failures,
    })
}

/// The Monte Carlo estimate of a joint's full-range error as documents
/// carry it (`calibrate --expected-error --json`): degrees, the noise's sds
/// as the caller stated them.
#[derive(Debug, Clone, serde::Serialize, PartialEq)]
pub struct ExpectedReport {
    /// Start of the flexion range scored (the blocks' range), deg.
    pub scored_from_deg: f64,
    /// End of the range scored, deg.
    pub scored_to_deg: f64,
    /// Simulated sessions.
    pub trials: usize,
    /// Their seed.
    pub seed: u64,
    /// Placement sd simulated, deg.
    pub placement_sd_deg: f64,
    /// Sensor sd simulated, deg.
    pub sensor_sd_deg: f64,
    /// Samples per posture simulated (the fewest kept in the real session).
    pub samples_per_posture: usize,
    /// Median full-range RMS, deg.
    pub rms_median_deg: Option<f64>,
    /// 90th percentile of the full-range RMS, deg.
    pub rms_p90_deg: Option<f64>,
    /// Median full-range max, deg.
    pub max_median_deg: Option<f64>,
    /// 90th percentile of the full-range max, deg.
    pub max_p90_deg: Option<f64>,
    /// Sessions whose calibration failed.
    pub failures: usize,
}

impl ExpectedReport {
    /// The estimate in degrees, the noise's sds as the user stated them
    /// (degrees as given, not converted back from radians).
    pub fn stated(e: &ExpectedError, placement_sd_deg: f64, sensor_sd_deg: f64) -> ExpectedReport {
        let deg = |a: Option<exoglove_core::Angle>| a.map(exoglove_core::Angle::deg);
        ExpectedReport {
            scored_from_deg: e.scored_from.deg(),
            scored_to_deg: e.scored_to.deg(),
            trials: e.trials,
            seed: e.seed,
            placement_sd_deg,
            sensor_sd_deg,
            samples_per_posture: e.samples_per_posture,
            rms_median_deg: deg(e.rms_median),
            rms_p90_deg: deg(e.rms_p90),
            max_median_deg: deg(e.max_median),
            max_p90_deg: deg(e.max_p90),
            failures: e.failures,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use exoglove_calib::{Bounds, GaOptions, HParam, Options, Posture, Relation, calibrate_joint};

    fn pip() -> JointProblem {
        let posture = |t: f64, a: &[f64]| Posture {
            theta: Angle::from_deg(t),
            alpha_samples: a.iter().map(|a| Angle::from_deg(*a)).collect(),
        };
        JointProblem {
            name: "index.pip".into(),
            l1_mm: 30.0,
            postures: vec![
                posture(0.0, &[34.43, 34.43, 34.44]),
                posture(30.0, &[58.34, 58.34]),
                posture(60.0, &[81.04, 81.05, 81.04]),
                posture(90.0, &[100.01, 100.01, 100.0]),
            ],
            bounds: Bounds::PAPER_INDEX_PIP,
            relations: vec![
                Relation {
                    lhs: HParam::H1,
                    rhs: HParam::H3,
                },
                Relation {
                    lhs: HParam::H2,
                    rhs: HParam::H4,
                },
            ],
            nominal_mm: Some([22.4, 7.0, 25.0, 10.5]),
        }
    }

    #[test]
    fn every_method_maps_to_its_estimator() {
        use Objective::{LeastSquares as Lsq, Minimax};
        let ga = Method::Ga(GaOptions::default());
        let map = Method::Map(MapOptions::REFERENCE);
        for (m, o, want) in [
            (&Method::Optimal, Minimax, Estimator::Minimax),
            (&Method::Optimal, Lsq, Estimator::LeastSquares),
            (&ga, Minimax, Estimator::Ga),
            (&ga, Lsq, Estimator::Ga),
            (&Method::TwoPosture, Lsq, Estimator::TwoPosture),
            (&map, Minimax, Estimator::RulerMap),
        ] {
            assert_eq!(estimator_of(m, o), want, "{} {}", m.name(), o.name());
        }
    }

    /// The protocol simulated is the session's: its blocks (scored over
    /// their range), the fewest samples it kept, the stated noise and seed;
    /// seeded, and growing with the placement noise.
    #[test]
    fn the_session_is_simulated_as_it_was_run() {
        let problem = pip();
        let options = Options {
            objective: Objective::LeastSquares,
            ..Options::default()
        };
        let cal = calibrate_joint(&problem, &Method::Optimal, &options).unwrap();
        let run = |noise: &MapOptions, seed| {
            expected_error(
                &cal,
                &problem,
                &Method::Optimal,
                options.objective,
                noise,
                12,
                seed,
            )
            .unwrap()
        };
        let e = run(&MapOptions::REFERENCE, 3);
        assert_eq!((e.scored_from, e.scored_to), (Angle::ZERO, Angle::RIGHT));
        assert_eq!((e.trials, e.seed, e.samples_per_posture), (12, 3, 2));
        assert_eq!(e.noise, MapOptions::REFERENCE);
        assert_eq!(e.failures, 0);
        let (rms, p90, max) = (
            e.rms_median.unwrap(),
            e.rms_p90.unwrap(),
            e.max_median.unwrap(),
        );
        assert!(p90 > rms && max > rms, "{e:?}");
        assert_eq!(run(&MapOptions::REFERENCE, 3), e);
        assert_ne!(run(&MapOptions::REFERENCE, 4).rms_median, e.rms_median);
        let shaky = MapOptions {
            placement_sd: MapOptions::REFERENCE.placement_sd * 3.0,
            ..MapOptions::REFERENCE
        };
        assert!(run(&shaky, 3).rms_median.unwrap() > rms * 1.5);
    }

    #[test]
    fn a_noise_out_of_range_is_an_error() {
        let problem = pip();
        let cal = calibrate_joint(&problem, &Method::Optimal, &Options::default()).unwrap();
        let bad = MapOptions {
            ruler_sd_mm: f64::NAN,
            ..MapOptions::REFERENCE
        };
        let e = expected_error(
            &cal,
            &problem,
            &Method::Optimal,
            Objective::Minimax,
            &bad,
            4,
            1,
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                EvalError::InvalidValue {
                    quantity: "ruler sd",
                    ..
                }
            ),
            "{e:?}"
        );
        let e = expected_error(
            &cal,
            &problem,
            &Method::Optimal,
            Objective::Minimax,
            &MapOptions::REFERENCE,
            0,
            1,
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                EvalError::InvalidValue {
                    quantity: "trials",
                    ..
                }
            ),
            "{e:?}"
        );
    }
}
