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

use crate::csv::{RecordingError, read_recording};
use crate::{HelloMsg, SampleMsg};
use std::path::Path;
use std::time::{Duration, Instant};

/// A recording read back: whole rows only.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Joint names, in column order.
    pub joints: Vec<String>,
    /// Number of force channels.
    pub force_channels: usize,
    /// The samples, in file order.
    pub samples: Vec<SampleMsg>,
    /// Bytes of a trailing partial line that were skipped (0 for a file
    /// closed normally).
    pub skipped_partial_bytes: usize,
    /// The recorded `hello` (calibration, device, phalanx lengths) from the
    /// recording's sidecar `FILE.hello.json` ([`crate::sidecar`]); `None`
    /// for a recording without one.
    pub hello: Option<HelloMsg>,
}

/// An invalid replay request.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ReplayError {
    /// The speed factor is not a positive number.
    #[error(
        "replay speed {speed} is invalid: it must be > 0 (1 = recorded pace, inf = as fast as possible)"
    )]
    InvalidSpeed {
        /// The speed given.
        speed: f64,
    },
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
    /// going back in time.
    pub fn offsets(&self) -> Vec<Duration> {
        let Some(first) = self.samples.first() else {
            return Vec::new();
        };
        let mut last = 0u64;
        self.samples
            .iter()
            .map(|s| {
                last = last.max(s.capture_ns.saturating_sub(first.capture_ns));
                Duration::from_nanos(last)
            })
            .collect()
    }

    /// The recorded duration (first to last sample).
    pub fn duration(&self) -> Duration {
        self.offsets().last().copied().unwrap_or_default()
    }

    /// Plays the samples back at `speed` times the recorded pace (`1.0`:
    /// as recorded; `f64::INFINITY`: no waiting). The clock starts now.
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
        if speed.is_nan() || speed <= 0.0 {
            return Err(ReplayError::InvalidSpeed { speed });
        }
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
