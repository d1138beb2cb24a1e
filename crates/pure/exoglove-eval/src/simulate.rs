//! One simulated calibration session: the true hand, the ruler values and
//! the alpha samples read on each block.
//!
//! **Random streams.** Every random number comes from a ChaCha8 generator
//! whose key is `(seed, purpose, index)` and whose stream number is the
//! trial. So trial `t` sees the same numbers whichever thread runs it, in
//! whatever order, and whichever other methods run with it:
//!
//! * the ruler errors of h1..h4: purpose `RULER`;
//! * the placement error of posture `j` (the `j`-th block of a method, in
//!   increasing order): the `j`-th normal of purpose `PLACEMENT`, so methods
//!   that share leading blocks share their placement errors (common random
//!   numbers: differences between methods are not drowned by trial noise);
//! * the sensor noise of posture `j`: purpose `SENSOR`, index `j`;
//! * the true hand (ranges): purpose `TRUTH`; the GA's seed: purpose `GA`.

use crate::error::EvalError;
use crate::setting::{Setting, Truth};
use exoglove_calib::Posture;
use exoglove_core::{Angle, Geometry, JointModel};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// What a random stream is for (part of its key).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub(crate) enum Purpose {
    Ruler = 1,
    Placement = 2,
    Sensor = 3,
    Truth = 4,
    Ga = 5,
    Bootstrap = 6,
}

/// The generator for `(seed, purpose, index)` on stream `trial`.
pub(crate) fn stream(seed: u64, purpose: Purpose, index: u64, trial: u64) -> ChaCha8Rng {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    key[8..16].copy_from_slice(&(purpose as u64).to_le_bytes());
    key[16..24].copy_from_slice(&index.to_le_bytes());
    key[24..].copy_from_slice(b"exoglove");
    let mut rng = ChaCha8Rng::from_seed(key);
    rng.set_stream(trial);
    rng
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// Most attempts at drawing a true hand from ranges.
pub const MAX_TRUTH_TRIES: usize = 1000;

/// The true hand of one trial and its model.
#[derive(Debug, Clone)]
pub struct TrialHand {
    /// The true geometry.
    pub truth: Geometry,
    /// Its measurement model.
    pub model: JointModel,
    /// The ruler values of h1..h4, mm (truth plus ruler error, clipped at 0:
    /// a ruler reads no negative length).
    pub ruler_mm: [f64; 4],
}

/// The true hand and ruler values of trial `trial`. `blocks` are all block
/// angles any method of the run uses (the hand must reach them).
pub fn hand(
    setting: &Setting,
    seed: u64,
    trial: usize,
    blocks: &[Angle],
) -> Result<TrialHand, EvalError> {
    let t = trial as u64;
    let (truth, model) = match setting.truth {
        Truth::Fixed(g) => (g, setting.check_truth(&g, blocks)?),
        Truth::Ranges { l1_mm, h_mm } => {
            let mut rng = stream(seed, Purpose::Truth, 0, t);
            let mut draw = |(lo, hi): (f64, f64)| {
                if hi > lo {
                    rng.random_range(lo..=hi)
                } else {
                    lo
                }
            };
            let mut last = String::new();
            let mut found = None;
            for _ in 0..MAX_TRUTH_TRIES {
                let l1 = draw(l1_mm);
                let h = h_mm.map(&mut draw);
                let g = Geometry::new(l1, h);
                match setting.check_truth(&g, blocks) {
                    Ok(m) => {
                        found = Some((g, m));
                        break;
                    }
                    Err(e) => last = e.to_string(),
                }
            }
            found.ok_or(EvalError::NoTruth {
                trial,
                tries: MAX_TRUTH_TRIES,
                last,
            })?
        }
    };
    let mut rng = stream(seed, Purpose::Ruler, 0, t);
    let sd = setting.noise.ruler_sd_mm;
    let ruler_mm = truth.h_mm.map(|h| (h + sd * normal(&mut rng)).max(0.0));
    Ok(TrialHand {
        truth,
        model,
        ruler_mm,
    })
}

/// The postures of one session on `blocks` (increasing): for posture `j`
/// the finger sits at `blocks[j] + placement error`, and every sample reads
/// the true alpha there plus sensor noise.
pub fn postures(
    setting: &Setting,
    hand: &TrialHand,
    blocks: &[Angle],
    seed: u64,
    trial: usize,
) -> Result<Vec<Posture>, EvalError> {
    let t = trial as u64;
    let noise = &setting.noise;
    let mut place = stream(seed, Purpose::Placement, 0, t);
    let mut out = Vec::with_capacity(blocks.len());
    for (j, b) in blocks.iter().enumerate() {
        let actual = *b + noise.placement_sd * normal(&mut place);
        let alpha = hand.model.alpha(actual)?;
        let mut sensor = stream(seed, Purpose::Sensor, j as u64, t);
        let alpha_samples = (0..noise.samples)
            .map(|_| alpha + noise.sensor_sd * normal(&mut sensor))
            .collect();
        out.push(Posture {
            theta: *b,
            alpha_samples,
        });
    }
    Ok(out)
}

/// The GA seed of trial `trial`.
pub fn ga_seed(seed: u64, trial: usize) -> u64 {
    stream(seed, Purpose::Ga, 0, trial as u64).random()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::setting::NoiseModel;

    #[test]
    fn streams_differ_by_every_part_of_the_key() {
        let first = |s, p, i, t| stream(s, p, i, t).random::<u64>();
        let base = first(1, Purpose::Sensor, 0, 0);
        assert_ne!(base, first(2, Purpose::Sensor, 0, 0));
        assert_ne!(base, first(1, Purpose::Ruler, 0, 0));
        assert_ne!(base, first(1, Purpose::Sensor, 1, 0));
        assert_ne!(base, first(1, Purpose::Sensor, 0, 1));
        assert_eq!(base, first(1, Purpose::Sensor, 0, 0));
    }

    #[test]
    fn shared_leading_blocks_share_their_errors() {
        let s = Setting::paper_pip(NoiseModel::reference(Angle::from_deg(0.5)));
        let four = crate::method::MethodSpec::paper_blocks();
        let h = hand(&s, 7, 3, &four).unwrap();
        let p4 = postures(&s, &h, &four, 7, 3).unwrap();
        let p3 = postures(&s, &h, &four[..3], 7, 3).unwrap();
        assert_eq!(p3[..], p4[..3]);
        let other = postures(&s, &h, &four, 7, 4).unwrap();
        assert_ne!(other, p4);
    }
}
