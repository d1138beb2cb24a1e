//! Guided calibration on a live device: the paper's block postures, one
//! after another, with stillness detection before each capture, then the
//! calibration engine on every joint.
//!
//! The whole hand rests on the standard block's face at each angle (MP and
//! PIP joints at the block angle; DIP joints at Eq 16 of it, as the paper
//! prescribes, since a DIP cannot be pressed onto the block).

use exoglove_calib::finger::{dip_posture, phalanges};
use exoglove_calib::{
    Bounds, CalibError, JointCalibration, JointProblem, Method, Objective, Options, Posture,
    calibrate_joint,
};
use exoglove_core::{Angle, PhalanxRule};
use exoglove_device::{Captured, GloveSession, SessionError};
use exoglove_glove::{GloveDescription, JointKind, JointSpec};
use std::collections::BTreeMap;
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

/// Whoever places the fingers: a person at a terminal or on the dashboard,
/// or the simulated user.
pub trait Participant {
    /// Posture `k` of `n`: ask for the fingers on the block at `block`.
    /// Returns when the participant is ready (a person presses Enter; the
    /// simulated user places the fingers and returns at once).
    fn place(&mut self, block: Angle, k: usize, n: usize) -> Result<(), GuidedError>;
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
    /// Samples in the stillness window.
    pub stillness_window: usize,
    /// Still when every joint's alpha sd over the window is below this.
    pub stillness_sd: Angle,
    /// Give up on a posture after this long.
    pub settle_timeout: Duration,
    /// Never capture sooner than this after a placement (samples from before
    /// it may still be on the line, and a finger takes time to arrive).
    pub min_settle: Duration,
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
            stillness_window: 150,
            stillness_sd: Angle::from_deg(0.2),
            settle_timeout: Duration::from_secs(20),
            min_settle: Duration::from_millis(300),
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

/// The result of a guided calibration.
#[derive(Debug, Clone)]
pub struct GuidedResult {
    /// One calibration per joint, in description order.
    pub joints: Vec<JointCalibration>,
    /// Phalanx lengths by finger and phalanx (`mp`, `pip`, `dip`), mm.
    pub phalanx_mm: BTreeMap<String, BTreeMap<String, f64>>,
}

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
pub fn run(
    session: &mut GloveSession,
    desc: &GloveDescription,
    participant: &mut dyn Participant,
    cfg: &GuidedConfig,
) -> Result<GuidedResult, GuidedError> {
    let n_joints = desc.joints.len();
    // per joint: list of (block, samples)
    let mut captured: Vec<Vec<(Angle, Vec<Angle>)>> = vec![Vec::new(); n_joints];
    let mut batch = Vec::new();
    for (k, &block) in cfg.blocks.iter().enumerate() {
        participant.place(block, k, cfg.blocks.len())?;
        let placed = Instant::now();
        let mut attempt = 0;
        let samples = loop {
            attempt += 1;
            let samples =
                settle_and_capture(session, desc, participant, cfg, block, placed, &mut batch)?;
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

/// Waits until every joint is still (and at least `min_settle` after the
/// placement), then captures `samples_per_posture` samples per joint.
fn settle_and_capture(
    session: &mut GloveSession,
    desc: &GloveDescription,
    participant: &mut dyn Participant,
    cfg: &GuidedConfig,
    block: Angle,
    placed: Instant,
    batch: &mut Vec<Captured>,
) -> Result<Vec<Vec<Angle>>, GuidedError> {
    let n_joints = desc.joints.len();
    let start = Instant::now();
    let mut window: Vec<Vec<f64>> = vec![Vec::new(); n_joints];
    let mut last_sample = Instant::now();
    // Settle.
    loop {
        batch.clear();
        session.poll(batch)?;
        if batch.is_empty() {
            if last_sample.elapsed() > Duration::from_secs(2) {
                return Err(GuidedError::NoSamples(last_sample.elapsed().as_secs_f64()));
            }
            continue;
        }
        last_sample = Instant::now();
        for c in batch.iter() {
            for (w, a) in window.iter_mut().zip(alphas(desc, c)) {
                w.push(a.rad());
                if w.len() > cfg.stillness_window {
                    w.remove(0);
                }
            }
        }
        let full = window.iter().all(|w| w.len() >= cfg.stillness_window);
        let (worst, worst_sd) = window
            .iter()
            .enumerate()
            .map(|(i, w)| (i, sd(w.iter().copied())))
            .fold((0, 0.0_f64), |a, b| if b.1 > a.1 { b } else { a });
        let fill =
            window.iter().map(Vec::len).min().unwrap_or(0) as f64 / cfg.stillness_window as f64;
        participant.progress(Phase::Settling, fill.min(1.0), Angle::from_rad(worst_sd));
        if full && worst_sd < cfg.stillness_sd.rad() && placed.elapsed() >= cfg.min_settle {
            break;
        }
        if start.elapsed() > cfg.settle_timeout {
            return Err(GuidedError::NotStill {
                block,
                waited_s: start.elapsed().as_secs_f64(),
                joint: desc.joints[worst].name.to_string(),
                sd: Angle::from_rad(worst_sd),
                limit: cfg.stillness_sd,
            });
        }
    }
    // Capture.
    let mut samples: Vec<Vec<Angle>> = vec![Vec::with_capacity(cfg.samples_per_posture); n_joints];
    while samples[0].len() < cfg.samples_per_posture {
        batch.clear();
        session.poll(batch)?;
        if batch.is_empty() && last_sample.elapsed() > Duration::from_secs(2) {
            return Err(GuidedError::NoSamples(last_sample.elapsed().as_secs_f64()));
        }
        for c in batch.iter() {
            last_sample = Instant::now();
            if samples[0].len() >= cfg.samples_per_posture {
                break;
            }
            for (s, a) in samples.iter_mut().zip(alphas(desc, c)) {
                s.push(a);
            }
        }
        participant.progress(
            Phase::Capturing,
            samples[0].len() as f64 / cfg.samples_per_posture as f64,
            Angle::ZERO,
        );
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
    let mut phalanx_mm: BTreeMap<String, BTreeMap<String, f64>> = BTreeMap::new();
    let find = |finger: &str, kind: JointKind| {
        desc.joints
            .iter()
            .zip(&joints)
            .find(|(s, _)| s.name.finger.as_str() == finger && s.name.kind == kind)
            .map(|(_, c)| c)
    };
    for spec in &desc.joints {
        let finger = spec.name.finger.as_str();
        if phalanx_mm.contains_key(finger) {
            continue;
        }
        if let (Some(pip), Some(dip)) = (find(finger, JointKind::Pip), find(finger, JointKind::Dip))
        {
            let p = phalanges(find(finger, JointKind::Mp), pip, dip, &cfg.phalanx);
            let mut m = BTreeMap::new();
            if let Some(mp) = p.mp {
                m.insert("mp".to_owned(), mp.value_mm);
            }
            m.insert("pip".to_owned(), p.pip.value_mm);
            m.insert("dip".to_owned(), p.dip.value_mm);
            phalanx_mm.insert(finger.to_owned(), m);
        }
    }
    Ok(GuidedResult { joints, phalanx_mm })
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
