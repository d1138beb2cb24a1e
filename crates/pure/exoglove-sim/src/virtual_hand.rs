//! The simulated hand: hidden true geometry per joint, motion scripts, the
//! finger placement of a simulated user on the standard block, sensor noise
//! and quantisation. Pure: time is an argument (microseconds of device time),
//! noise a function of the caller's seed, the time on the hand's clock (or
//! the placement number) and the channel, so a seed gives the same session
//! whatever the host's timing.
//!
//! **The hand's clock** is device time since the glove's stream started
//! ([`VirtualHand::start_clock`], which [`crate::SimDevice`] calls when a
//! `StartStreaming` starts a stream): the motion script, the tremor and the
//! sensor noise play on it. A host starts the stream whenever its handshake
//! is done, at a device time that depends on the host's timing; on the
//! hand's clock every stream starts at 0, so the `k`-th sample of a stream
//! reads the same hand however late the host asked for it.

use crate::noise;
use exoglove_core::anatomy::dip_from_pip;
use exoglove_core::{Angle, Geometry, JointModel};
use exoglove_glove::{AngleSensor, GloveDescription, GloveError, JointKind};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// What the simulated fingers do.
#[derive(Debug, Clone, PartialEq)]
pub enum Script {
    /// Every MP and PIP joint holds `theta`; DIP follows Eq 16.
    Hold {
        /// Flexion of MP and PIP joints.
        theta: Angle,
    },
    /// Fingers open and close between `lo` and `hi` with period `period_us`,
    /// each finger a little out of phase with the others.
    OpenClose {
        /// Fully open.
        lo: Angle,
        /// Fully closed.
        hi: Angle,
        /// Period, microseconds.
        period_us: u64,
    },
    /// Close onto an object (reach `hi` in `close_us`), hold `hold_us`, open
    /// again in `close_us`, rest `hold_us`; repeat.
    Grasp {
        /// Flexion at the object.
        hi: Angle,
        /// Closing (and opening) time, microseconds.
        close_us: u64,
        /// Holding (and resting) time, microseconds.
        hold_us: u64,
    },
    /// The simulated user places the fingers on the standard block at each
    /// angle in turn, `hold_us` per posture; see [`VirtualHand::place`].
    Blocks {
        /// Block angles (paper: 0, 30, 60, 90 deg).
        angles: Vec<Angle>,
        /// Time per posture, microseconds.
        hold_us: u64,
    },
}

/// Noise and placement model of the simulated glove and user.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseModel {
    /// Standard deviation of the angle sensor's noise on alpha.
    pub sensor_sd: Angle,
    /// Standard deviation of how far a finger sits off the block angle.
    pub placement_sd: Angle,
    /// Amplitude of physiological tremor (about 8 Hz).
    pub tremor: Angle,
}

impl Default for NoiseModel {
    /// 0.1 deg sensor noise, 0.5 deg placement error, 0.03 deg tremor: the
    /// reference setting of the accuracy evaluation (`exoglove evaluate`).
    fn default() -> Self {
        NoiseModel {
            sensor_sd: Angle::from_deg(0.1),
            placement_sd: Angle::from_deg(0.5),
            tremor: Angle::from_deg(0.03),
        }
    }
}

/// How long a finger takes to move to a new posture, microseconds.
pub const MOVE_TIME_US: u64 = 400_000;

#[derive(Debug, Clone)]
struct SimJoint {
    name: String,
    finger: String,
    kind: JointKind,
    truth: Geometry,
    model: JointModel,
    sensor: AngleSensor,
    /// Placement error of the current posture.
    placement: Angle,
    phase: f64,
}

/// The simulated hand inside the glove.
#[derive(Debug, Clone)]
pub struct VirtualHand {
    joints: Vec<SimJoint>,
    script: Script,
    noise: NoiseModel,
    seed: u64,
    /// Placements so far (the key of the next placement's errors).
    placements: u64,
    rng: ChaCha8Rng,
    /// Posture chosen by `place` (block angle), the device time it was
    /// chosen at and the flexion the fingers moved from.
    placed: Option<(Angle, u64, Vec<Angle>)>,
    /// Device time at which the hand's clock reads 0 (the stream's start).
    epoch_us: u64,
    channels: usize,
}

/// The default hidden truth: the paper's Table 1 for the index finger; the
/// middle finger is the index with a different wearing (h shifted by a
/// millimetre or so); the thumb is its nominal geometry shifted likewise.
pub fn default_truth(desc: &GloveDescription, name: &str) -> Option<Geometry> {
    match name {
        "index.mp" => Some(Geometry::PAPER_INDEX_MP),
        "index.pip" => Some(Geometry::PAPER_INDEX_PIP),
        "index.dip" => Some(Geometry::PAPER_INDEX_DIP),
        "middle.mp" | "middle.pip" | "middle.dip" => {
            let base = match name {
                "middle.mp" => Geometry::PAPER_INDEX_MP,
                "middle.pip" => Geometry::PAPER_INDEX_PIP,
                _ => Geometry::PAPER_INDEX_DIP,
            };
            let [h1, h2, h3, h4] = base.h_mm;
            Some(Geometry::new(
                base.l1_mm,
                [h1 + 0.8, h2 - 0.4, h3 + 0.6, h4 + 0.7],
            ))
        }
        _ => desc.joint(name).map(|j| {
            let [h1, h2, h3, h4] = j.nominal.h_mm;
            Geometry::new(j.nominal.l1_mm, [h1 + 0.7, h2 + 0.3, h3 - 0.5, h4 + 0.6])
        }),
    }
}

impl VirtualHand {
    /// A simulated hand for `desc`, with hidden truth `truth(name)` (or
    /// [`default_truth`] where that returns `None`), seeded by `seed`.
    pub fn new(
        desc: &GloveDescription,
        truth: impl Fn(&str) -> Option<Geometry>,
        script: Script,
        noise: NoiseModel,
        seed: u64,
    ) -> Result<VirtualHand, GloveError> {
        let mut joints = Vec::with_capacity(desc.joints.len());
        for (i, spec) in desc.joints.iter().enumerate() {
            let name = spec.name.to_string();
            let g = truth(&name)
                .or_else(|| default_truth(desc, &name))
                .unwrap_or(spec.nominal);
            let model = JointModel::new(name.clone(), &g)?;
            let finger_index = spec.name.finger as usize;
            joints.push(SimJoint {
                name,
                finger: spec.name.finger.as_str().to_owned(),
                kind: spec.name.kind,
                truth: g,
                model,
                sensor: spec.sensor,
                placement: Angle::ZERO,
                phase: 0.35 * finger_index as f64 + 0.05 * i as f64,
            });
        }
        Ok(VirtualHand {
            joints,
            script,
            noise,
            seed,
            placements: 0,
            rng: ChaCha8Rng::seed_from_u64(seed),
            placed: None,
            epoch_us: 0,
            channels: desc.angle_channels(),
        })
    }

    /// Restarts the hand's clock: from device time `device_time_us` on, the
    /// motion script, the tremor and the sensor noise play from their time 0
    /// (see the module docs). [`crate::SimDevice`] calls it at the start of
    /// every stream. A placement keeps its device time.
    pub fn start_clock(&mut self, device_time_us: u64) {
        self.epoch_us = device_time_us;
    }

    /// The hand's clock at device time `device_time_us`: microseconds since
    /// the clock was last started (0 before it).
    pub fn clock_us(&self, device_time_us: u64) -> u64 {
        device_time_us.saturating_sub(self.epoch_us)
    }

    /// Joint names in description order.
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.joints.iter().map(|j| j.name.as_str())
    }

    /// The hidden true geometry of a joint (for scoring a calibration).
    pub fn truth(&self, name: &str) -> Option<Geometry> {
        self.joints.iter().find(|j| j.name == name).map(|j| j.truth)
    }

    /// Replaces the motion script (and forgets any placed posture).
    pub fn set_script(&mut self, script: Script) {
        self.script = script;
        self.placed = None;
    }

    /// The simulated user puts the fingers on the standard block at `block`
    /// at device time `now_us`: every MP and PIP joint moves (over
    /// [`MOVE_TIME_US`]) to `block` plus its own placement error, DIP joints to
    /// Eq 16 of the block angle plus theirs. The placement errors are drawn
    /// from the seed and the number of the placement, not from the time.
    ///
    /// A sample of a device time before `now_us` sees the fingers as they
    /// were; one at or after it sees the move, also when it is read later. A
    /// caller that wants the same session from the same seed places at a
    /// device time its protocol determines (the guided calibration's
    /// simulated user: the device time of the last sample the calibration
    /// saw), not at whatever time it is when it gets round to it.
    pub fn place(&mut self, block: Angle, now_us: u64) {
        let from: Vec<Angle> = (0..self.joints.len())
            .map(|i| self.target_theta(i, now_us))
            .collect();
        let sd = self.noise.placement_sd.rad().max(0.0);
        let k = self.placements;
        self.placements += 1;
        for (i, j) in self.joints.iter_mut().enumerate() {
            let z = noise::normal(self.seed, noise::PLACE_STREAM, k, i as u64);
            j.placement = Angle::from_rad(sd * z);
        }
        self.placed = Some((block, now_us, from));
    }

    /// The user lets go of the block: the script takes over again.
    pub fn release(&mut self) {
        self.placed = None;
    }

    fn nominal_of(kind: JointKind, pip: Angle) -> Angle {
        match kind {
            JointKind::Dip => dip_from_pip(pip),
            _ => pip,
        }
    }

    /// The true flexion of joint `i` at device time `t_us`, without tremor.
    fn target_theta(&self, i: usize, t_us: u64) -> Angle {
        let j = &self.joints[i];
        // A placement acts from its device time on: a sample for an earlier
        // time (read late, in a burst) sees the script, as it would have then.
        if let Some((block, since, from)) = self.placed.as_ref().filter(|p| t_us >= p.1) {
            let goal = Self::nominal_of(j.kind, *block) + j.placement;
            let u = (t_us.saturating_sub(*since) as f64 / MOVE_TIME_US as f64).min(1.0);
            let s = 0.5 - 0.5 * (core::f64::consts::PI * u).cos();
            return from[i] + (goal - from[i]) * s;
        }
        // The script plays on the hand's clock.
        let t_us = self.clock_us(t_us);
        let t = t_us as f64 * 1e-6;
        let pip = match &self.script {
            Script::Hold { theta } => *theta,
            Script::OpenClose { lo, hi, period_us } => {
                let w = core::f64::consts::TAU / (*period_us as f64 * 1e-6);
                *lo + (*hi - *lo) * (0.5 - 0.5 * (w * t - j.phase).cos())
            }
            Script::Grasp {
                hi,
                close_us,
                hold_us,
            } => {
                let cycle = 2 * (close_us + hold_us);
                let p = t_us % cycle.max(1);
                let s = if p < *close_us {
                    p as f64 / *close_us as f64
                } else if p < close_us + hold_us {
                    1.0
                } else if p < 2 * close_us + hold_us {
                    1.0 - (p - close_us - hold_us) as f64 / *close_us as f64
                } else {
                    0.0
                };
                *hi * (0.5 - 0.5 * (core::f64::consts::PI * s).cos())
            }
            Script::Blocks { angles, hold_us } => {
                let n = angles.len().max(1) as u64;
                let k = usize::try_from((t_us / (*hold_us).max(1)) % n).unwrap_or(0);
                angles.get(k).copied().unwrap_or(Angle::ZERO)
            }
        };
        Self::nominal_of(j.kind, pip)
    }

    /// The true flexion of every joint at device time `t_us` (with tremor,
    /// on the hand's clock), description order.
    pub fn true_theta(&self, t_us: u64, out: &mut Vec<Angle>) {
        out.clear();
        let t = self.clock_us(t_us) as f64 * 1e-6;
        for (i, j) in self.joints.iter().enumerate() {
            let tremor =
                self.noise.tremor * (core::f64::consts::TAU * 8.3 * t + 3.0 * j.phase).sin();
            out.push(self.target_theta(i, t_us) + tremor);
        }
    }

    /// The raw angle-sensor counts at device time `t_us`: true theta through
    /// the true linkage to alpha, plus sensor noise, quantised by the sensor.
    /// A flexion outside the linkage's reach saturates at the end of the
    /// reach. The noise is a function of (seed, the hand's clock at `t_us`,
    /// channel): the same time gives the same counts, however often and in
    /// whatever order it is asked.
    pub fn sample_counts(&mut self, t_us: u64, counts: &mut Vec<u32>) {
        let mut thetas = Vec::with_capacity(self.joints.len());
        self.true_theta(t_us, &mut thetas);
        counts.clear();
        counts.resize(self.channels, 0);
        let sd = self.noise.sensor_sd.rad().max(0.0);
        for (j, theta) in self.joints.iter().zip(thetas) {
            let (lo, hi) = j.model.theta_range();
            let alpha = j
                .model
                .alpha(theta.max(lo).min(hi))
                .unwrap_or_else(|_| j.model.alpha_range().0);
            let z = noise::normal(
                self.seed,
                noise::ANGLE_STREAM,
                self.clock_us(t_us),
                j.sensor.channel as u64,
            );
            let noisy = alpha + Angle::from_rad(sd * z);
            let max = j.sensor.max_counts();
            counts[j.sensor.channel] = j
                .sensor
                .counts(noisy)
                .unwrap_or(if noisy.rad() <= j.sensor.offset.rad() {
                    0
                } else {
                    max
                })
                .min(max);
        }
    }

    /// A uniform random number in `[0, 1)` from the hand's own generator
    /// (seeded like the hand; the sensor noise does not draw from it).
    pub fn uniform(&mut self) -> f64 {
        self.rng.random::<f64>()
    }

    /// The finger of joint `i`.
    pub fn finger(&self, i: usize) -> Option<&str> {
        self.joints.get(i).map(|j| j.finger.as_str())
    }
}
