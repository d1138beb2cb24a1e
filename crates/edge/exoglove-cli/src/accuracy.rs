//! The expected full-range error of a calibration (`--expected-error`) in
//! degrees: `exoglove_eval::expected` computes it (a Monte Carlo of the same
//! protocol on the calibrated linkage); this renders it for JSON and people.

use exoglove_eval::expected::ExpectedError;
use serde::Serialize;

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

impl ExpectedOut {
    /// The estimate in degrees, the noise's sds as the user stated them
    /// (degrees as given, not converted back from radians).
    pub fn stated(e: &ExpectedError, placement_sd_deg: f64, sensor_sd_deg: f64) -> ExpectedOut {
        let deg = |a: Option<exoglove_core::Angle>| a.map(exoglove_core::Angle::deg);
        ExpectedOut {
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

    #[test]
    fn cells_say_fail_for_a_failed_estimate() {
        assert_eq!(deg_cell(Some(0.12345), 3), "0.123");
        assert_eq!(deg_cell(None, 3), "fail");
    }
}
