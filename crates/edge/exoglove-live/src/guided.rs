//! Guided calibration on a live device: the paper's block postures, one
//! after another, with stillness detection before each capture, then the
//! calibration engine on every joint.
//!
//! The whole hand rests on the standard block's face at each angle (MP and
//! PIP joints at the block angle; DIP joints at Eq 16 of it, as the paper
//! prescribes, since a DIP cannot be pressed onto the block).

use exoglove_calib::finger::dip_posture;
use exoglove_calib::{
    Bounds, CalibError, JointCalibration, JointProblem, Method, Objective, Options, Posture,
    calibrate_joint,
};
use exoglove_core::{Angle, HandPhalanges, ModelError, PhalanxRule};
use exoglove_device::{Captured, GloveSession, SessionError};
use exoglove_glove::{GloveDescription, JointKind, JointSpec};
use exoglove_publish::StillnessMsg;
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// What went wrong during guided calibration.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GuidedError {
    /// The device failed.
    #[error(transparent)]
    Session(#[from] SessionError),
    /// The fingers never held still.
    #[error(
        "posture {block:.0}: the fingers did not hold still within {waited_s:.0} s (most restless joint {joint}: {sd:.3} sd over the window, limit {limit:.3})"
    )]
    NotStill {
        /// Block angle.
        block: Angle,
        /// How long we waited, seconds.
        waited_s: f64,
        /// The joint that moved most.
        joint: String,
        /// Its standard deviation of alpha over the window.
        sd: Angle,
        /// The limit.
        limit: Angle,
    },
    /// The device stopped sending samples.
    #[error("no samples from the device for {0:.1} s")]
    NoSamples(f64),
    /// The calibration engine refused a joint.
    #[error(transparent)]
    Calib(#[from] CalibError),
    /// The calibrated linkages give a phalanx length that is not finite and
    /// positive.
    #[error(transparent)]
    Phalanx(#[from] ModelError),
    /// The participant gave up.
    #[error("calibration cancelled")]
    Cancelled,
}

/// Phase of a posture, for progress displays.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Waiting for the fingers to settle.
    Settling,
    /// Capturing samples.
    Capturing,
}

/// From when a placement counts ([`Participant::place_at`]): the settling
/// time ([`Stillness::min_settle`]) and the settling timeout are measured from
/// it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Placed {
    /// From when the participant said ready, on the host's clock (a person).
    Now,
    /// From this device time: samples up to it are from before the
    /// placement, and a sample's time since it is its device time minus this.
    At(u64),
}

/// Whoever places the fingers: a person at a terminal or on the dashboard,
/// or the simulated user.
pub trait Participant {
    /// Posture `k` of `n`: ask for the fingers on the block at `block`.
    /// Returns when the participant is ready (a person presses Enter; the
    /// simulated user places the fingers and returns at once).
    fn place(&mut self, block: Angle, k: usize, n: usize) -> Result<(), GuidedError>;
    /// Posture `k` of `n`, asked when the newest sample the calibration has
    /// used is from device time `seen_us`: asks for the fingers on the block
    /// and says from when the placement counts. The default asks
    /// [`place`](Self::place) and returns [`Placed::Now`] (a person: from
    /// their Enter, on the host's clock). A participant that moves the
    /// fingers itself places them at `seen_us` and returns
    /// [`Placed::At`]`(seen_us)`: settling, stillness and capture are then
    /// functions of the samples and their device times alone, so a seeded
    /// simulator gives the same calibration whatever the host's timing.
    fn place_at(
        &mut self,
        block: Angle,
        k: usize,
        n: usize,
        seen_us: u64,
    ) -> Result<Placed, GuidedError> {
        let _ = seen_us;
        self.place(block, k, n)?;
        Ok(Placed::Now)
    }
    /// Progress of the current posture: phase and fraction done (0..1), and
    /// the stillness measure (largest alpha sd over the window).
    fn progress(&mut self, _phase: Phase, _fraction: f64, _stillness_sd: Angle) {}
    /// The posture is captured.
    fn captured(&mut self, _block: Angle) {}
}

/// Settings of guided calibration.
#[derive(Debug, Clone)]
pub struct GuidedConfig {
    /// Block angles (paper: 0, 30, 60, 90 deg).
    pub blocks: Vec<Angle>,
    /// Samples captured per posture.
    pub samples_per_posture: usize,
    /// When the fingers count as held still (the dashboard's wizard applies
    /// the same, [`Stillness::to_msg`]).
    pub stillness: Stillness,
    /// Give up on a posture after this long.
    pub settle_timeout: Duration,
    /// Bounds are the nominal (ruler) h plus and minus this, mm.
    pub bounds_margin_mm: f64,
    /// Calibration method.
    pub method: Method,
    /// Calibration options.
    pub options: Options,
    /// Phalanx rule.
    pub phalanx: PhalanxRule,
}

impl Default for GuidedConfig {
    fn default() -> Self {
        GuidedConfig {
            blocks: [0.0, 30.0, 60.0, 90.0].map(Angle::from_deg).to_vec(),
            samples_per_posture: 200,
            stillness: Stillness::DEFAULT,
            settle_timeout: Duration::from_secs(20),
            bounds_margin_mm: 5.0,
            method: Method::Optimal,
            // Least squares, not the paper's minimax: over the whole flexion
            // range it is 8-16% more accurate on the same postures
            // (`exoglove evaluate`, README "Accuracy").
            options: Options {
                objective: Objective::LeastSquares,
                ..Options::default()
            },
            phalanx: PhalanxRule::PAPER,
        }
    }
}

/// The one definition of "held still", for guided calibration here and for
/// the dashboard's wizard (which receives these values as a
/// [`StillnessMsg`]): every joint's link angle alpha has a standard
/// deviation below [`sd_max`](Self::sd_max) over the last
/// [`window`](Self::window) of samples (device time; the samples must span
/// the whole window), and at least [`min_settle`](Self::min_settle) has
/// passed since the placement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stillness {
    /// The window over which alpha's spread is measured (device time).
    pub window: Duration,
    /// Still when every joint's alpha sd over the window is below this.
    pub sd_max: Angle,
    /// Never still sooner than this after a placement (samples from before
    /// it may still be on the line, and a finger takes time to arrive); in
    /// device time when the placement has one ([`Placed::At`]).
    pub min_settle: Duration,
}

impl Stillness {
    /// 150 ms (150 samples at the default 1 kHz), 0.2 deg, 300 ms.
    pub const DEFAULT: Stillness = Stillness {
        window: Duration::from_millis(150),
        sd_max: Angle::from_rad(0.2 * std::f64::consts::PI / 180.0),
        min_settle: Duration::from_millis(300),
    };

    /// Whether a finger is still: `window`'s samples span the whole window,
    /// its largest alpha sd is below [`sd_max`](Self::sd_max), and
    /// `since_placement` is at least [`min_settle`](Self::min_settle).
    pub fn is_still(&self, window: &StillnessWindow, since_placement: Duration) -> bool {
        window.full() && window.worst().1 < self.sd_max && since_placement >= self.min_settle
    }

    /// The wire form the dashboard reads (milliseconds and degrees).
    pub fn to_msg(&self) -> StillnessMsg {
        StillnessMsg {
            window_ms: self.window.as_secs_f64() * 1e3,
            sd_max_deg: self.sd_max.deg(),
            min_settle_ms: self.min_settle.as_secs_f64() * 1e3,
        }
    }
}

impl Default for Stillness {
    /// [`Stillness::DEFAULT`].
    fn default() -> Self {
        Stillness::DEFAULT
    }
}

/// The last [`Stillness::window`] of alpha, per joint, by device time.
#[derive(Debug, Clone)]
pub struct StillnessWindow {
    window_us: u64,
    /// `(device_time_us, alpha per joint in radians)`, oldest first.
    samples: VecDeque<(u64, Vec<f64>)>,
    /// A sample has fallen out of the window since the last clear: the
    /// samples kept span the whole window.
    spans: bool,
    joints: usize,
}

impl StillnessWindow {
    /// An empty window of `joints` joints.
    pub fn new(stillness: &Stillness, joints: usize) -> StillnessWindow {
        StillnessWindow {
            window_us: u64::try_from(stillness.window.as_micros()).unwrap_or(u64::MAX),
            samples: VecDeque::new(),
            spans: false,
            joints,
        }
    }

    /// Adds the alpha of every joint at `device_time_us`, dropping what falls
    /// out of the window. A time before the newest (a device that
    /// restarted) starts the window afresh.
    pub fn push(&mut self, device_time_us: u64, alphas: &[Angle]) {
        if self
            .samples
            .back()
            .is_some_and(|(t, _)| device_time_us < *t)
        {
            self.samples.clear();
            self.spans = false;
        }
        self.samples
            .push_back((device_time_us, alphas.iter().map(|a| a.rad()).collect()));
        while let Some((t, _)) = self.samples.front()
            && device_time_us - t > self.window_us
        {
            self.samples.pop_front();
            self.spans = true;
        }
    }

    /// Whether the samples span the whole window.
    pub fn full(&self) -> bool {
        self.spans && self.samples.len() >= 2
    }

    /// How much of the window the samples span, 0..=1.
    pub fn fill(&self) -> f64 {
        if self.full() {
            return 1.0;
        }
        match (self.samples.front(), self.samples.back()) {
            (Some((a, _)), Some((b, _))) if self.window_us > 0 => {
                ((b - a) as f64 / self.window_us as f64).min(1.0)
            }
            _ => 0.0,
        }
    }

    /// The joint (index) whose alpha has the largest sd over the window,
    /// and that sd (zero with fewer than two samples).
    pub fn worst(&self) -> (usize, Angle) {
        let (joint, sd_rad) = (0..self.joints)
            .map(|i| {
                let xs = self
                    .samples
                    .iter()
                    .filter_map(move |(_, a)| a.get(i).copied());
                (i, sd(xs))
            })
            .fold((0, 0.0_f64), |a, b| if b.1 > a.1 { b } else { a });
        (joint, Angle::from_rad(sd_rad))
    }
}

/// The result of a guided calibration.
#[derive(Debug, Clone)]
pub struct GuidedResult {
    /// One calibration per joint, in description order.
    pub joints: Vec<JointCalibration>,
    /// Phalanx lengths of every finger with calibrated PIP and DIP joints.
    pub phalanges: HandPhalanges,
}

/// Sample standard deviation.
fn sd(xs: impl Iterator<Item = f64> + Clone) -> f64 {
    let n = xs.clone().count() as f64;
    if n < 2.0 {
        return 0.0;
    }
    let mean = xs.clone().sum::<f64>() / n;
    (xs.map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0)).sqrt()
}

fn alphas(desc: &GloveDescription, c: &Captured) -> Vec<Angle> {
    desc.joints
        .iter()
        .map(|j| {
            let counts = c
                .sample
                .angle_counts
                .get(j.sensor.channel)
                .map_or(0, |&x| u32::from(x));
            // Out-of-range counts give an alpha the engine rejects by name.
            j.sensor
                .alpha(&j.name.to_string(), counts)
                .unwrap_or(Angle::from_rad(f64::NAN))
        })
        .collect()
}

/// The calibration problem of one joint from its captured postures.
pub fn joint_problem(
    spec: &JointSpec,
    per_block: &[(Angle, Vec<Angle>)],
    margin_mm: f64,
) -> JointProblem {
    let nominal = spec.nominal.h_mm;
    let bounds = Bounds {
        h_mm: nominal.map(|h| ((h - margin_mm).max(0.5), h + margin_mm)),
    };
    let postures = per_block
        .iter()
        .map(|(block, samples)| match spec.name.kind {
            JointKind::Dip => dip_posture(*block, samples.clone()),
            _ => Posture {
                theta: *block,
                alpha_samples: samples.clone(),
            },
        })
        .collect();
    JointProblem {
        name: spec.name.to_string(),
        l1_mm: spec.nominal.l1_mm,
        postures,
        bounds,
        relations: Vec::new(),
        nominal_mm: Some(nominal),
    }
}

/// Runs guided calibration on a streaming session.
///
/// The samples are taken one by one in device-time order, whatever batches
/// the line delivers them in: the stillness decision is made after each
/// sample, and a capture is the samples that follow the one found still.
/// With a participant that places at a device time ([`Placed::At`]) the
/// result is a function of the samples and their device times alone.
pub fn run(
    session: &mut GloveSession,
    desc: &GloveDescription,
    participant: &mut dyn Participant,
    cfg: &GuidedConfig,
) -> Result<GuidedResult, GuidedError> {
    let n_joints = desc.joints.len();
    // per joint: list of (block, samples)
    let mut captured: Vec<Vec<(Angle, Vec<Angle>)>> = vec![Vec::new(); n_joints];
    let mut feed = Feed::new(session);
    for (k, &block) in cfg.blocks.iter().enumerate() {
        let seen_us = feed.seen_us()?;
        let placed = participant.place_at(block, k, cfg.blocks.len(), seen_us)?;
        feed.participant_returned();
        let placed = match placed {
            Placed::Now => Origin::Host(Instant::now()),
            Placed::At(t_us) => Origin::Device(t_us),
        };
        let mut attempt = 0;
        let samples = loop {
            attempt += 1;
            let samples = settle_and_capture(&mut feed, desc, participant, cfg, block, placed)?;
            // A capture whose samples spread (the finger was still moving, or
            // samples from before the placement were still on the line) is
            // taken again, up to MAX_CAPTURE_ATTEMPTS times.
            let moved = desc
                .joints
                .iter()
                .zip(&samples)
                .enumerate()
                .find_map(|(i, (spec, s))| {
                    let posture = Posture {
                        theta: block,
                        alpha_samples: s.clone(),
                    };
                    exoglove_calib::samples::combine(
                        &spec.name.to_string(),
                        i,
                        &posture,
                        &cfg.options,
                    )
                    .err()
                });
            match moved {
                None => break samples,
                Some(e) if attempt >= MAX_CAPTURE_ATTEMPTS => return Err(e.into()),
                Some(_) => continue,
            }
        };
        for (per_joint, s) in captured.iter_mut().zip(samples) {
            per_joint.push((block, s));
        }
        participant.captured(block);
    }
    solve(desc, &captured, cfg)
}

/// Captures after a placement are retried this many times before the
/// posture is given up as "the finger moved".
const MAX_CAPTURE_ATTEMPTS: usize = 3;

/// The calibration gives up when no sample arrived for this long.
const NO_SAMPLES_AFTER: Duration = Duration::from_secs(2);

/// Where time is measured from: a host instant (a person's Enter) or a
/// device time (a placement at a sample's time, or the start of a settling).
#[derive(Debug, Clone, Copy)]
enum Origin {
    Host(Instant),
    Device(u64),
}

impl Origin {
    /// The time from the origin to the sample of device time `t_us`; `None`
    /// for a sample at or before a device-time origin.
    fn to_sample(self, t_us: u64) -> Option<Duration> {
        match self {
            Origin::Host(at) => Some(at.elapsed()),
            Origin::Device(at) => (t_us > at).then(|| Duration::from_micros(t_us - at)),
        }
    }
}

/// The session's samples one at a time, in the order they arrive, however
/// the line batches them.
struct Feed<'a> {
    session: &'a mut GloveSession,
    queue: VecDeque<Captured>,
    batch: Vec<Captured>,
    /// When a sample last arrived (or the participant last returned).
    last_arrival: Instant,
    /// Device time of the newest sample taken.
    seen_us: Option<u64>,
}

impl<'a> Feed<'a> {
    fn new(session: &'a mut GloveSession) -> Feed<'a> {
        Feed {
            session,
            queue: VecDeque::new(),
            batch: Vec::new(),
            last_arrival: Instant::now(),
            seen_us: None,
        }
    }

    /// The next sample that has arrived, if any.
    fn pop(&mut self) -> Option<Captured> {
        let c = self.queue.pop_front()?;
        self.seen_us = Some(c.sample.device_time_us);
        Some(c)
    }

    /// Polls until at least one more sample has arrived.
    fn refill(&mut self) -> Result<(), GuidedError> {
        loop {
            self.batch.clear();
            self.session.poll(&mut self.batch)?;
            if !self.batch.is_empty() {
                self.last_arrival = Instant::now();
                self.queue.extend(self.batch.drain(..));
                return Ok(());
            }
            let waited = self.last_arrival.elapsed();
            if waited > NO_SAMPLES_AFTER {
                return Err(GuidedError::NoSamples(waited.as_secs_f64()));
            }
        }
    }

    /// Device time of the newest sample taken; before the first, the first
    /// sample's (waiting for it).
    fn seen_us(&mut self) -> Result<u64, GuidedError> {
        while self.seen_us.is_none() {
            if self.pop().is_none() {
                self.refill()?;
            }
        }
        Ok(self.seen_us.unwrap_or_default())
    }

    /// The participant returned (a person may have taken a while): the wait
    /// for samples starts now.
    fn participant_returned(&mut self) {
        self.last_arrival = Instant::now();
    }
}

/// Waits until every joint is still (and at least `min_settle` after the
/// placement), then captures the next `samples_per_posture` samples per
/// joint.
fn settle_and_capture(
    feed: &mut Feed<'_>,
    desc: &GloveDescription,
    participant: &mut dyn Participant,
    cfg: &GuidedConfig,
    block: Angle,
    placed: Origin,
) -> Result<Vec<Vec<Angle>>, GuidedError> {
    let n_joints = desc.joints.len();
    // The settling timeout counts from here, on the placement's clock.
    let start = match placed {
        Origin::Host(_) => Origin::Host(Instant::now()),
        Origin::Device(_) => Origin::Device(feed.seen_us()?),
    };
    let mut window = StillnessWindow::new(&cfg.stillness, n_joints);
    // Settle: the stillness decision after every sample.
    'settle: loop {
        while let Some(c) = feed.pop() {
            let t_us = c.sample.device_time_us;
            let Some(since_placement) = placed.to_sample(t_us) else {
                continue; // from before the placement
            };
            window.push(t_us, &alphas(desc, &c));
            if cfg.stillness.is_still(&window, since_placement) {
                break 'settle;
            }
            let waited = start.to_sample(t_us).unwrap_or_default();
            if waited > cfg.settle_timeout {
                let (worst, worst_sd) = window.worst();
                return Err(GuidedError::NotStill {
                    block,
                    waited_s: waited.as_secs_f64(),
                    joint: desc
                        .joints
                        .get(worst)
                        .map(|j| j.name.to_string())
                        .unwrap_or_default(),
                    sd: worst_sd,
                    limit: cfg.stillness.sd_max,
                });
            }
        }
        participant.progress(Phase::Settling, window.fill(), window.worst().1);
        feed.refill()?;
    }
    let (_, still_sd) = window.worst();
    participant.progress(Phase::Settling, 1.0, still_sd);
    // Capture: the samples after the one found still.
    let mut samples: Vec<Vec<Angle>> = vec![Vec::with_capacity(cfg.samples_per_posture); n_joints];
    while samples[0].len() < cfg.samples_per_posture {
        while samples[0].len() < cfg.samples_per_posture
            && let Some(c) = feed.pop()
        {
            for (s, a) in samples.iter_mut().zip(alphas(desc, &c)) {
                s.push(a);
            }
        }
        participant.progress(
            Phase::Capturing,
            samples[0].len() as f64 / cfg.samples_per_posture as f64,
            Angle::ZERO,
        );
        if samples[0].len() < cfg.samples_per_posture {
            feed.refill()?;
        }
    }
    Ok(samples)
}

/// Calibrates every joint from captured postures (`captured[joint]` in
/// description order: `(block angle, alpha samples)`).
pub fn solve(
    desc: &GloveDescription,
    captured: &[Vec<(Angle, Vec<Angle>)>],
    cfg: &GuidedConfig,
) -> Result<GuidedResult, GuidedError> {
    let mut joints = Vec::with_capacity(desc.joints.len());
    for (spec, per_block) in desc.joints.iter().zip(captured) {
        let problem = joint_problem(spec, per_block, cfg.bounds_margin_mm);
        joints.push(calibrate_joint(&problem, &cfg.method, &cfg.options)?);
    }
    // The phalanx rule on the calibrated h1..h4.
    let phalanges = cfg.phalanx.hand_mm(
        desc.joints
            .iter()
            .zip(&joints)
            .map(|(spec, c)| (spec.name, &c.geometry.h_mm)),
    )?;
    Ok(GuidedResult { joints, phalanges })
}

/// A calibrated joint's error against a known true geometry over a flexion
/// range: (RMS, max) of `theta_calibrated(alpha_true(theta)) - theta`.
pub fn error_against_truth(
    cal: &JointCalibration,
    truth: &exoglove_core::Geometry,
    range: (Angle, Angle),
    steps: usize,
) -> Option<(Angle, Angle)> {
    let t = exoglove_core::JointModel::new("truth", truth).ok()?;
    let c = exoglove_core::JointModel::from_identifiable("cal", cal.identifiable).ok()?;
    let (mut sum2, mut max, mut n) = (0.0_f64, 0.0_f64, 0usize);
    for i in 0..=steps {
        let theta = range.0 + (range.1 - range.0) * (i as f64 / steps.max(1) as f64);
        let alpha = t.alpha(theta).ok()?;
        let e = (c.theta(alpha).ok()? - theta).rad();
        sum2 += e * e;
        max = max.max(e.abs());
        n += 1;
    }
    Some((
        Angle::from_rad((sum2 / n as f64).sqrt()),
        Angle::from_rad(max),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn deg(x: f64) -> Angle {
        Angle::from_deg(x)
    }

    /// Still once the samples span the window, their spread is below the
    /// limit and the finger has had `min_settle`; a restarted device clock
    /// starts the window afresh.
    #[test]
    fn stillness_needs_a_full_quiet_window_and_time_since_the_placement() {
        let s = Stillness::DEFAULT;
        let mut w = StillnessWindow::new(&s, 2);
        let settled = s.min_settle;
        for t_us in (0..=150_000).step_by(1000) {
            w.push(t_us, &[deg(10.0), deg(20.0)]);
        }
        // 0..=150 ms spans the window exactly: nothing fell out yet.
        assert!(!w.full());
        assert!(!s.is_still(&w, settled));
        w.push(151_000, &[deg(10.0), deg(20.0)]);
        assert!(w.full() && (w.fill() - 1.0).abs() < 1e-12);
        assert!(s.is_still(&w, settled));
        assert!(!s.is_still(&w, settled - Duration::from_millis(1)));
        // Joint 1 jumps by 5 deg: one sample of 151 gives an sd of about 0.4 deg.
        w.push(152_000, &[deg(10.0), deg(25.0)]);
        let (joint, sd) = w.worst();
        assert_eq!(joint, 1);
        assert!(sd > s.sd_max, "{sd:?}");
        assert!(!s.is_still(&w, settled));
        // The device restarted: a fresh, not yet full, window.
        w.push(5, &[deg(10.0), deg(20.0)]);
        assert!(!w.full());
        assert_eq!(w.worst().1, Angle::ZERO);
    }

    /// The dashboard's wire form carries the same values, in named units.
    #[test]
    fn stillness_on_the_wire_is_in_ms_and_degrees() {
        let m = Stillness::DEFAULT.to_msg();
        assert!((m.window_ms - 150.0).abs() < 1e-9, "{m:?}");
        assert!((m.sd_max_deg - 0.2).abs() < 1e-12, "{m:?}");
        assert!((m.min_settle_ms - 300.0).abs() < 1e-9, "{m:?}");
    }
}
