//! The expected full-range error of a calibration (`--expected-error`) for
//! people: `exoglove_eval::expected` computes it (a Monte Carlo of the same
//! protocol on the calibrated linkage) and its document
//! ([`ExpectedReport`]); this renders it.

use exoglove_eval::expected::ExpectedReport;

/// A degree figure for tables, or `fail` where every session failed.
pub fn deg_cell(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "fail".to_owned(), |v| format!("{v:.decimals$}"))
}

/// One line for people.
pub fn describe(e: &ExpectedReport) -> String {
    let d = |v| deg_cell(v, 3);
    format!(
        "expected full-range error over {:.0}..{:.0} deg: RMS {} deg (90% of sessions below {}), max {} deg \
         ({} simulated sessions of this protocol on this linkage: placement sd {} deg, sensor sd {} deg x {} samples, seed {}{})",
        e.scored_from_deg,
        e.scored_to_deg,
        d(e.rms_median_deg),
        d(e.rms_p90_deg),
        d(e.max_median_deg),
        e.trials,
        e.placement_sd_deg,
        e.sensor_sd_deg,
        e.samples_per_posture,
        e.seed,
        if e.failures > 0 {
            format!("; {} failed", e.failures)
        } else {
            String::new()
        }
    )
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
