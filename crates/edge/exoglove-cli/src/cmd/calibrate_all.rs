//! Every joint of a calibration file, on several threads: a joint starts as
//! soon as the joints its bounds chain from are calibrated (the joints are
//! independent problems otherwise), and the results and the first error are
//! those of calibrating in file order, whatever the number of threads.
//!
//! Written by hand rather than with a thread pool crate: the work is a few
//! thousand short independent jobs with a "wait for your chain source" rule,
//! which `std::thread::scope` with one counter and one condition variable
//! expresses in a few lines.

use exoglove_calib::file::FileJoint;
use exoglove_calib::{CalibError, JointCalibration, JointProblem, Method, Options};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::Instant;

/// One joint's outcome: the problem as solved (chained bounds applied), its
/// calibration and the wall time of the solve, us.
pub struct Solved {
    pub problem: JointProblem,
    pub calibration: JointCalibration,
    pub solve_us: u64,
}

/// The state of one joint while the file is calibrated.
enum Slot {
    Waiting,
    Done(Box<Solved>),
    /// Its own error, or a chain source that failed (the source's error is
    /// the one reported, as it comes first in the file).
    Failed(Option<CalibError>),
}

/// Calibrates `joints` on up to `threads` threads (1: in file order on this
/// thread). Returns the joints in file order, or the first error in file
/// order.
pub fn calibrate_all(
    joints: &[FileJoint],
    method: &Method,
    options: &Options,
    threads: usize,
) -> Result<Vec<Solved>, CalibError> {
    let threads = threads.clamp(1, joints.len().max(1));
    let slots: Mutex<Vec<Slot>> = Mutex::new(joints.iter().map(|_| Slot::Waiting).collect());
    let done = Condvar::new();
    let next = AtomicUsize::new(0);
    let work = || {
        loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            let Some(joint) = joints.get(i) else { return };
            let outcome = solve_one(joint, method, options, &slots, &done);
            slots.lock().unwrap_or_else(|e| e.into_inner())[i] = outcome;
            done.notify_all();
        }
    };
    if threads == 1 {
        work();
    } else {
        std::thread::scope(|s| {
            for _ in 0..threads {
                s.spawn(work);
            }
        });
    }
    let slots = slots.into_inner().unwrap_or_else(|e| e.into_inner());
    let mut out = Vec::with_capacity(slots.len());
    for slot in slots {
        match slot {
            Slot::Done(s) => out.push(*s),
            Slot::Failed(Some(e)) => return Err(e),
            // A joint whose chain source failed: that source's error came first.
            Slot::Failed(None) | Slot::Waiting => {
                unreachable!("a joint failed without an error before it")
            }
        }
    }
    Ok(out)
}

/// Waits for `joint`'s chain sources (all earlier in the file, so taken
/// before it by some thread: no deadlock), then solves it.
fn solve_one(
    joint: &FileJoint,
    method: &Method,
    options: &Options,
    slots: &Mutex<Vec<Slot>>,
    done: &Condvar,
) -> Slot {
    let problem = {
        let mut guard = slots.lock().unwrap_or_else(|e| e.into_inner());
        loop {
            let mut ready = true;
            for c in &joint.chain {
                match guard.get(c.from_index) {
                    Some(Slot::Waiting) => ready = false,
                    Some(Slot::Failed(_)) => return Slot::Failed(None),
                    Some(Slot::Done(_)) | None => {}
                }
            }
            if ready {
                break;
            }
            guard = done.wait(guard).unwrap_or_else(|e| e.into_inner());
        }
        joint.chained_problem_from(|i| match guard.get(i) {
            Some(Slot::Done(s)) => Some(&s.calibration),
            _ => None,
        })
    };
    let problem = match problem {
        Ok(p) => p,
        Err(e) => return Slot::Failed(Some(e)),
    };
    let start = Instant::now();
    match exoglove_calib::calibrate_joint(&problem, method, options) {
        Ok(calibration) => Slot::Done(Box::new(Solved {
            problem,
            calibration,
            solve_us: u64::try_from(start.elapsed().as_micros()).unwrap_or(u64::MAX),
        })),
        Err(e) => Slot::Failed(Some(e)),
    }
}
