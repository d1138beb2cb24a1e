//! [`calibrate_file`]: every joint of a decoded calibration file, the
//! chained ones once the joints they chain from are calibrated, into one
//! [`FileReport`].
//!
//! The joints are solved in waves: a joint is in the wave after the last of
//! the joints its bounds chain from, and the joints of a wave are
//! independent problems. With the `parallel` feature a wave runs on the
//! current rayon pool (the caller chooses the threads by installing one);
//! without it, on the caller's thread. The report, and the error of a file
//! that fails, are those of calibrating in file order, whatever the threads.
//!
//! The crate reads no clock: the per-joint solve time comes from the
//! caller's [`Stopwatch`], or is absent ([`Untimed`]).

use super::report::{FileReport, FingerReport, JointReport, PriorReport, implausible};
use super::{CalibrationFile, FileJoint};
use crate::calibrate::calibrate_joint;
use crate::error::CalibError;
use crate::problem::{JointProblem, Method, Options};
use crate::report::JointCalibration;

/// How the joints of a file are calibrated, and what the report states of
/// the run besides its results.
#[derive(Debug, Clone, PartialEq)]
pub struct FileRun {
    /// The method, for every joint.
    pub method: Method,
    /// Its options.
    pub options: Options,
    /// The seed the report states: the GA's ([`GaOptions::seed`](crate::GaOptions::seed)),
    /// and whatever else the caller draws from it.
    pub seed: u64,
    /// The noise model of [`Method::Map`] as the caller stated it (the
    /// report's `prior`, given with `map` only).
    pub prior: PriorReport,
}

/// Measures the solve of each joint for [`calibrate_file`]: the crate reads
/// no clock, so the caller that wants times brings one. The measurement
/// starts and ends on the same thread.
pub trait Stopwatch: Sync {
    /// A measurement under way.
    type Started;
    /// Starts a measurement, just before a joint is solved.
    fn start(&self) -> Self::Started;
    /// The time since `started`, microseconds, just after the solve
    /// (`None`: not measured).
    fn elapsed_us(&self, started: Self::Started) -> Option<u64>;
}

/// No times: the report's joints have no `solve_time_us`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Untimed;

impl Stopwatch for Untimed {
    type Started = ();
    fn start(&self) {}
    fn elapsed_us(&self, (): ()) -> Option<u64> {
        None
    }
}

/// Calibrates every joint of `file` with `run`'s method and options, the
/// chained joints with their bounds narrowed by the calibrations they chain
/// from ([`FileJoint::chained_problem`]), and returns the report: the
/// joints in file order with their phalanx lengths where their finger is
/// complete, the fingers, and the implausible joints as warnings.
///
/// With the `parallel` feature the joints are solved on the current rayon
/// pool; the report (but for the times) is the same for any number of
/// threads. Errors name the joint: the first failing joint in file order.
///
/// ```
/// use exoglove_calib::file::{FileReport, FileRun, PriorReport, Untimed, calibrate_file, parse_calibration_file};
/// use exoglove_calib::{MapOptions, Method, Options};
///
/// let text = r#"
/// [[joint]]
/// name = "index.pip"
/// l1_mm = 30.0
/// relations = ["h1 < h3", "h2 < h4"]
/// bounds_mm = { h1 = [20.0, 30.0], h2 = [5.0, 12.0], h3 = [20.0, 30.0], h4 = [7.0, 15.0] }
/// posture = [ { theta_deg = 0.0, alpha_deg = [34.43] }, { theta_deg = 30.0, alpha_deg = [58.34] },
///             { theta_deg = 60.0, alpha_deg = [81.04] }, { theta_deg = 90.0, alpha_deg = [100.01] } ]
/// "#;
/// let run = FileRun {
///     method: Method::Optimal,
///     options: Options::default(),
///     seed: 2008,
///     prior: PriorReport::from(&MapOptions::REFERENCE), // reported with `map` only
/// };
/// let report: FileReport = calibrate_file(&parse_calibration_file(text)?, &run, &Untimed)?;
/// assert_eq!((report.method, report.objective), ("optimal", "minimax"));
/// assert!((report.joints[0].e_max_deg - 0.1192).abs() < 1e-4); // the paper's index PIP
/// assert!(report.joints[0].solve_time_us.is_none()); // no stopwatch, no time
/// # Ok::<(), exoglove_calib::CalibError>(())
/// ```
pub fn calibrate_file<X, S: Stopwatch>(
    file: &CalibrationFile,
    run: &FileRun,
    stopwatch: &S,
) -> Result<FileReport<X>, CalibError> {
    let solved = solve_all(&file.joints, &run.method, &run.options, stopwatch)?;
    let mut calibrated: Vec<JointCalibration> = Vec::with_capacity(solved.len());
    let mut rest = Vec::with_capacity(solved.len());
    for s in solved {
        calibrated.push(s.calibration);
        rest.push((s.problem, s.solve_time_us));
    }
    let fingers = file.complete_fingers(&calibrated)?;
    let warnings = implausible(&calibrated);
    let mut joints: Vec<JointReport<X>> = calibrated
        .into_iter()
        .zip(rest)
        .map(|(c, (problem, us))| JointReport::new(problem, c, us))
        .collect();
    for (j, fj) in joints.iter_mut().zip(&file.joints) {
        let Some(hand) = fj.hand else { continue };
        if let Some((_, ph)) = fingers.iter().find(|(f, _)| *f == hand.finger)
            && let Some(l) = ph.of(hand.kind)
        {
            j.phalanx_mm = Some(l.value_mm);
            j.phalanx_range_mm = Some([l.range_mm.0, l.range_mm.1]);
        }
    }
    let map = matches!(run.method, Method::Map(_));
    Ok(FileReport {
        method: run.method.name(),
        objective: if map {
            "lsq + ruler prior"
        } else {
            run.options.objective.name()
        },
        prior: map.then_some(run.prior),
        seed: run.seed,
        joints,
        fingers: fingers
            .iter()
            .map(|(f, ph)| FingerReport::new(*f, ph))
            .collect(),
        warnings,
    })
}

/// One joint solved: the problem as solved (chained bounds applied), its
/// calibration and the time the solve took.
struct Solved {
    problem: JointProblem,
    calibration: JointCalibration,
    solve_time_us: Option<u64>,
}

/// The state of one joint while the file is calibrated.
enum Slot {
    Waiting,
    Done(Box<Solved>),
    Failed(CalibError),
    /// A joint it chains from failed (that error is the one reported: it
    /// comes first in the file).
    SourceFailed,
}

/// Solves `joints` wave by wave; the joints in file order, or the first
/// error in file order.
fn solve_all<S: Stopwatch>(
    joints: &[FileJoint],
    method: &Method,
    options: &Options,
    stopwatch: &S,
) -> Result<Vec<Solved>, CalibError> {
    let waves = waves(joints);
    let mut slots: Vec<Slot> = joints.iter().map(|_| Slot::Waiting).collect();
    for wave in waves {
        let solve = |&i: &usize| solve_one(i, joints, &slots, method, options, stopwatch);
        #[cfg(feature = "parallel")]
        let outcomes: Vec<Slot> = {
            use rayon::prelude::*;
            wave.par_iter().map(solve).collect()
        };
        #[cfg(not(feature = "parallel"))]
        let outcomes: Vec<Slot> = wave.iter().map(solve).collect();
        for (i, outcome) in wave.into_iter().zip(outcomes) {
            slots[i] = outcome;
        }
    }
    let mut out = Vec::with_capacity(slots.len());
    for (slot, joint) in slots.into_iter().zip(joints) {
        match slot {
            Slot::Done(s) => out.push(*s),
            Slot::Failed(e) => return Err(e),
            // Not reached: a failed source comes earlier in the file, and
            // its error has been returned.
            Slot::SourceFailed | Slot::Waiting => {
                return Err(CalibError::BadChain {
                    joint: joint.problem.name.clone(),
                    index: 0,
                    from: "an earlier joint".into(),
                    reason: "not calibrated before this joint",
                });
            }
        }
    }
    Ok(out)
}

/// The file indices by wave: a joint is one wave after the latest of the
/// earlier joints it chains from (a chain to a later joint, which the
/// parser does not produce, is left to [`FileJoint::chained_problem_from`]
/// to report).
fn waves(joints: &[FileJoint]) -> Vec<Vec<usize>> {
    let mut wave_of: Vec<usize> = Vec::with_capacity(joints.len());
    let mut waves: Vec<Vec<usize>> = Vec::new();
    for (i, joint) in joints.iter().enumerate() {
        let w = joint
            .chain
            .iter()
            .filter_map(|c| wave_of.get(c.from_index).map(|w| w + 1))
            .max()
            .unwrap_or(0);
        wave_of.push(w);
        if waves.len() <= w {
            waves.resize_with(w + 1, Vec::new);
        }
        if let Some(wave) = waves.get_mut(w) {
            wave.push(i);
        }
    }
    waves
}

/// Solves joint `i`, whose chain sources (all in earlier waves) are in
/// `slots`.
fn solve_one<S: Stopwatch>(
    i: usize,
    joints: &[FileJoint],
    slots: &[Slot],
    method: &Method,
    options: &Options,
    stopwatch: &S,
) -> Slot {
    let Some(joint) = joints.get(i) else {
        return Slot::Waiting;
    };
    let earlier = |k: usize| if k < i { slots.get(k) } else { None };
    if joint.chain.iter().any(|c| {
        matches!(
            earlier(c.from_index),
            Some(Slot::Failed(_) | Slot::SourceFailed)
        )
    }) {
        return Slot::SourceFailed;
    }
    let problem = match joint.chained_problem_from(|k| match earlier(k) {
        Some(Slot::Done(s)) => Some(&s.calibration),
        _ => None,
    }) {
        Ok(p) => p,
        Err(e) => return Slot::Failed(e),
    };
    let started = stopwatch.start();
    let outcome = calibrate_joint(&problem, method, options);
    let solve_time_us = stopwatch.elapsed_us(started);
    match outcome {
        Ok(calibration) => Slot::Done(Box::new(Solved {
            problem,
            calibration,
            solve_time_us,
        })),
        Err(e) => Slot::Failed(e),
    }
}
