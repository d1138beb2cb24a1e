//! Robust combination of the alpha samples of one posture.
//!
//! Median, then outlier rejection by the median absolute deviation (MAD,
//! scaled by 1.4826 so that it estimates a normal standard deviation), then
//! the mean of the samples kept. A posture whose kept samples still spread
//! more than a limit is rejected: the finger moved on the block.

use crate::error::CalibError;
use crate::problem::{Options, Posture};
use exoglove_core::Angle;

/// The MAD is floored at this (rad, 0.01 deg) so that a quantised sensor that
/// repeats one value does not turn its neighbours into outliers.
const MAD_FLOOR_RAD: f64 = 0.01 * core::f64::consts::PI / 180.0;

/// One posture after combining its samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CombinedPosture {
    /// The block angle.
    pub theta: Angle,
    /// The combined link angle (mean of the samples kept).
    pub alpha: Angle,
    /// Samples kept.
    pub samples_used: usize,
    /// Samples rejected as outliers.
    pub samples_rejected: usize,
    /// Spread (max - min) of the samples kept.
    pub spread: Angle,
}

fn median(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    }
}

/// Combines the samples of posture `index` of joint `joint`.
pub fn combine(
    joint: &str,
    index: usize,
    p: &Posture,
    opts: &Options,
) -> Result<CombinedPosture, CalibError> {
    if p.alpha_samples.is_empty() {
        return Err(CalibError::NoSamples {
            joint: joint.to_owned(),
            posture: index,
        });
    }
    let mut x = Vec::with_capacity(p.alpha_samples.len());
    for (k, a) in p.alpha_samples.iter().enumerate() {
        let r = a.rad();
        if !(r.is_finite() && r > 0.0 && r <= core::f64::consts::PI) {
            return Err(CalibError::InvalidValue {
                joint: joint.to_owned(),
                field: format!("posture[{index}].alpha_deg[{k}]"),
                value: a.deg(),
                requirement: "must be a finite angle in (0, 180] deg".into(),
            });
        }
        x.push(r);
    }
    x.sort_by(f64::total_cmp);
    let m = median(&x);
    let mut dev: Vec<f64> = x.iter().map(|v| (v - m).abs()).collect();
    dev.sort_by(f64::total_cmp);
    let mad = (1.4826 * median(&dev)).max(MAD_FLOOR_RAD);
    let limit = opts.outlier_mads * mad;
    let kept: Vec<f64> = x
        .iter()
        .copied()
        .filter(|v| (v - m).abs() <= limit)
        .collect();
    // The median itself is always within the limit, so `kept` is not empty.
    let lo = kept.first().copied().unwrap_or(m);
    let hi = kept.last().copied().unwrap_or(m);
    let spread = hi - lo;
    if spread > opts.max_spread.rad() {
        return Err(CalibError::FingerMoved {
            joint: joint.to_owned(),
            posture: index,
            spread_deg: spread.to_degrees(),
            limit_deg: opts.max_spread.deg(),
        });
    }
    let mean = kept.iter().sum::<f64>() / kept.len() as f64;
    Ok(CombinedPosture {
        theta: p.theta,
        alpha: Angle::from_rad(mean),
        samples_used: kept.len(),
        samples_rejected: x.len() - kept.len(),
        spread: Angle::from_rad(spread),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn posture(deg: &[f64]) -> Posture {
        Posture {
            theta: Angle::ZERO,
            alpha_samples: deg.iter().map(|d| Angle::from_deg(*d)).collect(),
        }
    }

    #[test]
    fn a_glitch_is_rejected_and_the_rest_averaged() {
        let p = posture(&[58.30, 58.34, 58.38, 58.36, 71.0, 58.32]);
        let c = combine("j", 0, &p, &Options::default()).unwrap();
        assert_eq!((c.samples_used, c.samples_rejected), (5, 1));
        assert!((c.alpha.deg() - 58.34).abs() < 1e-9);
    }

    #[test]
    fn a_moving_finger_is_an_error() {
        let p = posture(&[58.0, 58.5, 59.0, 59.5, 60.0, 60.5]);
        let e = combine("index.pip", 2, &p, &Options::default()).unwrap_err();
        assert!(e.to_string().contains("finger moved"), "{e}");
        assert!(e.to_string().contains("posture[2]"), "{e}");
    }

    #[test]
    fn one_sample_is_taken_as_is() {
        let c = combine("j", 0, &posture(&[34.43]), &Options::default()).unwrap();
        assert!((c.alpha.deg() - 34.43).abs() < 1e-12);
        assert_eq!(c.samples_used, 1);
    }

    #[test]
    fn nan_and_out_of_range_samples_are_errors() {
        let e = combine("j", 1, &posture(&[30.0, f64::NAN]), &Options::default()).unwrap_err();
        assert!(e.to_string().contains("posture[1].alpha_deg[1]"), "{e}");
        assert!(combine("j", 0, &posture(&[190.0]), &Options::default()).is_err());
        assert!(combine("j", 0, &posture(&[]), &Options::default()).is_err());
    }
}
