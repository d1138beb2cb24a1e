//! The expected full-range error of a calibration (`--expected-error`): a
//! Monte Carlo of the same protocol on the calibrated linkage, through
//! `exoglove-eval`. The residuals at the blocks cannot say how wrong theta is
//! between and beyond them (with three postures they are zero); this says
//! what the same blocks, method and stated noise would get wrong if the
//! calibrated linkage were the truth.

use anyhow::{Context, Result};
use exoglove_calib::{JointCalibration, JointProblem, Method, Objective};
use exoglove_core::Angle;
use exoglove_eval::{
    BoundsRule, Estimator, MethodSpec, NoiseModel, Plan, Setting, Truth, evaluate_parallel,
};
use serde::Serialize;

/// The noise the user states for the protocol.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    /// The finger off each block, one sd, deg.
    pub placement_sd_deg: f64,
    /// Sensor noise of one alpha sample, one sd, deg.
    pub sensor_sd_deg: f64,
    /// Error of each ruler value, one sd, mm.
    pub ruler_sd_mm: f64,
}

impl Noise {
    /// The notes' reference protocol (the defaults of `--placement-sd-deg`,
    /// `--sensor-sd-deg` and `--ruler-sd-mm`, `exoglove_calib::MapOptions::REFERENCE`):
    /// what the live estimates (startup calibration, the wizard) assume.
    pub const REFERENCE: Noise = Noise {
        placement_sd_deg: 0.5,
        sensor_sd_deg: 0.1,
        ruler_sd_mm: 1.0,
    };
}

/// Simulated sessions per joint for the live estimates (the demo's startup
/// calibration and the wizard, where a person waits for them).
pub const LIVE_TRIALS: usize = 100;

/// A degree figure for tables, or `fail` where every session failed.
pub fn deg_cell(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "fail".to_owned(), |v| format!("{v:.decimals$}"))
}

/// The Monte Carlo estimate of a joint's full-range error.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ExpectedOut {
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

impl ExpectedOut {
    /// One line for people.
    pub fn describe(&self) -> String {
        let d = |v| deg_cell(v, 3);
        format!(
            "expected full-range error over {:.0}..{:.0} deg: RMS {} deg (90% of sessions below {}), max {} deg \
             ({} simulated sessions of this protocol on this linkage: placement sd {} deg, sensor sd {} deg x {} samples, seed {}{})",
            self.scored_from_deg,
            self.scored_to_deg,
            d(self.rms_median_deg),
            d(self.rms_p90_deg),
            d(self.max_median_deg),
            self.trials,
            self.placement_sd_deg,
            self.sensor_sd_deg,
            self.samples_per_posture,
            self.seed,
            if self.failures > 0 {
                format!("; {} failed", self.failures)
            } else {
                String::new()
            }
        )
    }
}

/// The expected full-range error of calibration `cal`, solved from
/// `problem` (its bounds and relations) with `method` and `objective`.
pub fn expected_error(
    cal: &JointCalibration,
    problem: &JointProblem,
    method: &Method,
    objective: Objective,
    noise: &Noise,
    trials: usize,
    seed: u64,
) -> Result<ExpectedOut> {
    let blocks: Vec<Angle> = cal.postures.iter().map(|p| p.theta).collect();
    let estimator = match (method, objective) {
        (Method::Optimal, Objective::Minimax) => Estimator::Minimax,
        (Method::Optimal, Objective::LeastSquares) => Estimator::LeastSquares,
        (Method::Ga(_), _) => Estimator::Ga,
        (Method::TwoPosture, _) => Estimator::TwoPosture,
        (Method::Map(_), _) => Estimator::RulerMap,
    };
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
            placement_sd: Angle::from_deg(noise.placement_sd_deg),
            sensor_sd: Angle::from_deg(noise.sensor_sd_deg),
            samples,
            ruler_sd_mm: noise.ruler_sd_mm,
        },
        score_from: from,
        score_to: to,
        score_step: Angle::from_deg(0.5),
    };
    let context = || format!("{}: --expected-error", cal.name);
    let spec = MethodSpec::new(estimator, blocks).with_context(context)?;
    let mut plan = Plan::new(setting, vec![spec], trials, seed);
    if let Method::Ga(o) = method {
        plan.ga = *o;
    }
    let eval = evaluate_parallel(&plan, &|| {}).with_context(context)?;
    let s = &eval.summaries[0];
    let fin = |r: f64| r.is_finite().then(|| r.to_degrees());
    Ok(ExpectedOut {
        scored_from_deg: from.deg(),
        scored_to_deg: to.deg(),
        trials: plan.trials,
        seed: plan.seed,
        placement_sd_deg: noise.placement_sd_deg,
        sensor_sd_deg: noise.sensor_sd_deg,
        samples_per_posture: samples,
        rms_median_deg: fin(s.rms.median),
        rms_p90_deg: fin(s.rms.p90),
        max_median_deg: fin(s.max.median),
        max_p90_deg: fin(s.max.p90),
        failures: s.failures,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_live_reference_noise_is_the_calibrators_reference() {
        let m = exoglove_calib::MapOptions::REFERENCE;
        let n = Noise::REFERENCE;
        assert!((n.placement_sd_deg - m.placement_sd.deg()).abs() < 1e-12);
        assert!((n.sensor_sd_deg - m.sensor_sd.deg()).abs() < 1e-12);
        assert!((n.ruler_sd_mm - m.ruler_sd_mm).abs() < 1e-12);
    }

    #[test]
    fn cells_say_fail_for_a_failed_estimate() {
        assert_eq!(deg_cell(Some(0.12345), 3), "0.123");
        assert_eq!(deg_cell(None, 3), "fail");
    }
}
