//! Replay of a CSV recording (`exoglove replay FILE [--speed X]`): the
//! recorded samples with their original timing.
//!
//! The pace is the recording's **capture** clock (`capture_ns`, when the host
//! received each frame), so gaps where the device was away replay as gaps.
//! [`Recording::play`] yields each sample when it is due; what the caller
//! does with it (re-stamping `publish_ns`, publishing) is up to the caller.
//! [`Recording::hello`] is the recorded `hello` from the recording's
//! sidecar, to send before the samples; `None` for a recording without one.
//!
//! ```no_run
//! let rec = exoglove_publish::Recording::open("session.csv")?;
//! for sample in rec.play(2.0)? {
//!     // due now, at twice the recorded pace
//!     println!("{}", sample.seq);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::SampleMsg;
use crate::csv::{RecordingError, read_recording};
pub use crate::recording::Recording;
use std::path::Path;
use std::time::{Duration, Instant};

/// The slowest replay speed accepted: 1/100 of the recorded pace.
pub const MIN_SPEED: f64 = 0.01;
/// The fastest finite replay speed accepted: 100 times the recorded pace
/// (`inf` replays with no waiting at all).
pub const MAX_SPEED: f64 = 100.0;
/// The largest step of the capture clock between two rows that a replay
/// waits for, either way: a longer one (a clock set by hours, a corrupted
/// stamp) is not waited for (the row follows the previous one at once) and
/// is reported in [`Recording::clock_jumps`].
pub const MAX_CLOCK_STEP: Duration = Duration::from_secs(10);

/// An invalid replay request.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ReplayError {
    /// The speed factor is outside what a replay can honour.
    #[error(
        "replay speed {speed} is invalid: it must be within [{MIN_SPEED}, {MAX_SPEED}] (1 = recorded pace) or inf (as fast as possible)"
    )]
    InvalidSpeed {
        /// The speed given.
        speed: f64,
    },
}

/// Checks a replay speed: `inf`, or finite within
/// [[`MIN_SPEED`], [`MAX_SPEED`]].
pub fn check_speed(speed: f64) -> Result<(), ReplayError> {
    if speed == f64::INFINITY || (MIN_SPEED..=MAX_SPEED).contains(&speed) {
        Ok(())
    } else {
        Err(ReplayError::InvalidSpeed { speed })
    }
}

/// A step of the capture clock between two rows longer than
/// [`MAX_CLOCK_STEP`], which a replay does not wait for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClockJump {
    /// The row after the jump: its index in [`Recording::samples`] plus 1
    /// (row 1 is the first sample after the header).
    pub row: usize,
    /// `capture_ns` of the row before.
    pub from_ns: u64,
    /// `capture_ns` of this row.
    pub to_ns: u64,
}

impl ClockJump {
    /// The step in seconds: positive forwards, negative backwards.
    pub fn step_s(&self) -> f64 {
        // Exact enough for a message; i128 holds any difference of u64s.
        #[allow(
            clippy::cast_precision_loss,
            reason = "a message's seconds, not arithmetic"
        )]
        let ns = (i128::from(self.to_ns) - i128::from(self.from_ns)) as f64;
        ns * 1e-9
    }
}

impl Recording {
    /// Reads the recording at `path` and its `hello` sidecar
    /// ([`read_recording`]).
    pub fn open(path: impl AsRef<Path>) -> Result<Recording, RecordingError> {
        read_recording(path)
    }

    /// Each sample's offset from the first on the recorded capture clock.
    /// Should the clock have stepped back (a wall-clock adjustment during
    /// the recording), the offset holds at its previous value rather than
    /// going back in time. A step of more than [`MAX_CLOCK_STEP`] either way
    /// ([`Recording::clock_jumps`]) is not waited for: that row's offset is
    /// the previous row's, and the clock goes on from there.
    pub fn offsets(&self) -> Vec<Duration> {
        self.timeline().0
    }

    /// The steps of the capture clock longer than [`MAX_CLOCK_STEP`], in
    /// file order (which [`Recording::offsets`] does not wait for).
    pub fn clock_jumps(&self) -> Vec<ClockJump> {
        self.timeline().1
    }

    /// The offsets and the jumps.
    fn timeline(&self) -> (Vec<Duration>, Vec<ClockJump>) {
        let Some(first) = self.samples.first() else {
            return (Vec::new(), Vec::new());
        };
        let max_step = i128::try_from(MAX_CLOCK_STEP.as_nanos()).unwrap_or(i128::MAX);
        let first_ns = i128::from(first.capture_ns);
        // offset = capture_ns - first + shift, never below the last offset;
        // a jump moves `shift` so that its row follows the previous at once.
        let mut shift = 0i128;
        let mut last = 0i128;
        let mut prev_ns = first.capture_ns;
        let mut jumps = Vec::new();
        let offsets = self
            .samples
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let step = i128::from(s.capture_ns) - i128::from(prev_ns);
                if step.abs() > max_step {
                    jumps.push(ClockJump {
                        row: i + 1,
                        from_ns: prev_ns,
                        to_ns: s.capture_ns,
                    });
                    shift = last - (i128::from(s.capture_ns) - first_ns);
                }
                prev_ns = s.capture_ns;
                last = last.max(i128::from(s.capture_ns) - first_ns + shift);
                // Each step adds at most MAX_CLOCK_STEP: within u64 ns for any
                // file that fits in memory.
                Duration::from_nanos(u64::try_from(last).unwrap_or(u64::MAX))
            })
            .collect();
        (offsets, jumps)
    }

    /// The recorded duration (first to last sample).
    pub fn duration(&self) -> Duration {
        self.offsets().last().copied().unwrap_or_default()
    }

    /// Plays the samples back at `speed` times the recorded pace (`1.0`:
    /// as recorded; `f64::INFINITY`: no waiting; else within
    /// [[`MIN_SPEED`], [`MAX_SPEED`]]). The clock starts now.
    pub fn play(&self, speed: f64) -> Result<ReplayClock<'_>, ReplayError> {
        Ok(ReplayClock {
            schedule: self.schedule(speed)?,
            samples: &self.samples,
            start: Instant::now(),
            next: 0,
        })
    }

    /// When each sample is due, from the start of the replay, at `speed`.
    pub fn schedule(&self, speed: f64) -> Result<Vec<Duration>, ReplayError> {
        check_speed(speed)?;
        Ok(self
            .offsets()
            .into_iter()
            .map(|d| {
                if speed.is_infinite() {
                    Duration::ZERO
                } else {
                    d.div_f64(speed)
                }
            })
            .collect())
    }
}

/// Iterator over a recording's samples that blocks (sleeps) until each is
/// due. A consumer that falls behind gets the late samples at once, never
/// skipped.
#[derive(Debug)]
pub struct ReplayClock<'a> {
    schedule: Vec<Duration>,
    samples: &'a [SampleMsg],
    start: Instant,
    next: usize,
}

impl ReplayClock<'_> {
    /// When the next sample is due, if any is left.
    pub fn next_due(&self) -> Option<Instant> {
        self.schedule.get(self.next).map(|d| self.start + *d)
    }
}

impl<'a> Iterator for ReplayClock<'a> {
    type Item = &'a SampleMsg;

    fn next(&mut self) -> Option<&'a SampleMsg> {
        let due = self.next_due()?;
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        }
        let sample = self.samples.get(self.next);
        self.next += 1;
        sample
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = self.samples.len().saturating_sub(self.next);
        (left, Some(left))
    }
}
