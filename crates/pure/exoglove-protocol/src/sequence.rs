//! Loss detection from 32-bit wrapping sequence numbers.
//!
//! Hand-written: this is a few lines of modular arithmetic plus a 128-bit
//! "seen" window (the anti-replay window of IPsec, RFC 4303 §3.4.3), and
//! no crate does it for a bare `u32` without bringing a network stack.

/// How many sequence numbers behind the highest one the tracker remembers,
/// to tell a duplicate from a late (reordered) frame.
pub const REORDER_WINDOW: u32 = 128;

/// Default for [`SequenceTracker::with_restart_after`].
pub const DEFAULT_RESTART_AFTER: u32 = 1024;

/// What one sequence number says about the stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SeqEvent {
    /// The first number seen (since creation or [`SequenceTracker::reset`]).
    First {
        /// The number.
        seq: u32,
    },
    /// The next number, as expected.
    InOrder {
        /// The number.
        seq: u32,
        /// It wrapped past `u32::MAX` to 0.
        wrapped: bool,
    },
    /// Ahead of the expected number: `missing` numbers were skipped (lost, or
    /// still to come out of order).
    Gap {
        /// The number that was expected.
        expected: u32,
        /// The number that came.
        got: u32,
        /// How many numbers lie between (`got - expected`, wrapping).
        missing: u32,
        /// The stream wrapped past `u32::MAX` to 0 on the way.
        wrapped: bool,
    },
    /// Seen before, within the reorder window.
    Duplicate {
        /// The number.
        seq: u32,
    },
    /// Behind the highest number, not seen before: a reordered frame that had
    /// been counted missing, now recovered.
    Late {
        /// The number.
        seq: u32,
        /// How far behind the highest number seen.
        behind: u32,
    },
    /// Further behind than the reorder window (or from before the first number
    /// seen): whether it is a duplicate or a late frame cannot be told; it is ignored.
    Stale {
        /// The number.
        seq: u32,
        /// How far behind the highest number seen.
        behind: u32,
    },
    /// So far behind that the sender must have restarted its numbering (a
    /// device reset): the tracker starts over from this number.
    Restart {
        /// The highest number before.
        previous: u32,
        /// The number the stream goes on from.
        seq: u32,
    },
}

/// Counters of a [`SequenceTracker`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SequenceStats {
    /// Numbers observed.
    pub received: u64,
    /// Numbers skipped by gaps and not (yet) recovered by late arrivals.
    pub lost: u64,
    /// Gap events.
    pub gaps: u64,
    /// Duplicate events.
    pub duplicates: u64,
    /// Late (reordered) events.
    pub late: u64,
    /// Stale events.
    pub stale: u64,
    /// Restart events.
    pub restarts: u64,
    /// Times the highest number wrapped past `u32::MAX`.
    pub wraps: u64,
}

/// Tracks one stream's sequence numbers (`u32`, +1 per frame, wrapping) and
/// classifies each: in order, gap, duplicate, late, stale or restart.
///
/// Differences are taken modulo 2^32: a number up to 2^31 - 1 ahead of the
/// highest one seen is ahead, anything else is behind. Behind by less than
/// [`REORDER_WINDOW`]: duplicate or late. Behind by up to the restart
/// threshold: stale. Further: the sender restarted.
///
/// ```
/// use exoglove_protocol::{SeqEvent, SequenceTracker};
/// let mut t = SequenceTracker::new();
/// assert_eq!(t.observe(u32::MAX), SeqEvent::First { seq: u32::MAX });
/// assert_eq!(t.observe(0), SeqEvent::InOrder { seq: 0, wrapped: true });
/// assert_eq!(t.observe(3), SeqEvent::Gap { expected: 1, got: 3, missing: 2, wrapped: false });
/// assert_eq!(t.observe(1), SeqEvent::Late { seq: 1, behind: 2 });
/// assert_eq!(t.observe(1), SeqEvent::Duplicate { seq: 1 });
/// assert_eq!(t.stats().lost, 1); // 2 is still missing
/// ```
#[derive(Debug, Clone)]
pub struct SequenceTracker {
    /// Highest number seen.
    highest: Option<u32>,
    /// Bit `i` set: `highest - i` was seen.
    seen: u128,
    /// How many window positions hold numbers at or after the first one
    /// (<= REORDER_WINDOW); positions beyond were never part of the stream.
    tracked: u32,
    restart_after: u32,
    stats: SequenceStats,
}

impl Default for SequenceTracker {
    fn default() -> Self {
        SequenceTracker::new()
    }
}

impl SequenceTracker {
    /// A tracker that has seen nothing, restarting after [`DEFAULT_RESTART_AFTER`].
    pub const fn new() -> SequenceTracker {
        SequenceTracker::with_restart_after(DEFAULT_RESTART_AFTER)
    }

    /// A tracker that treats a number more than `restart_after` behind the
    /// highest as a restart of the sender's numbering (values below
    /// [`REORDER_WINDOW`] count as [`REORDER_WINDOW`]; above 2^31 as 2^31).
    pub const fn with_restart_after(restart_after: u32) -> SequenceTracker {
        let restart_after = if restart_after < REORDER_WINDOW {
            REORDER_WINDOW
        } else if restart_after > 1 << 31 {
            1 << 31
        } else {
            restart_after
        };
        SequenceTracker {
            highest: None,
            seen: 0,
            tracked: 0,
            restart_after,
            stats: SequenceStats {
                received: 0,
                lost: 0,
                gaps: 0,
                duplicates: 0,
                late: 0,
                stale: 0,
                restarts: 0,
                wraps: 0,
            },
        }
    }

    /// Forget the stream (e.g. on reconnect), keeping the counters.
    pub fn reset(&mut self) {
        self.highest = None;
        self.seen = 0;
        self.tracked = 0;
    }

    /// The counters so far.
    pub const fn stats(&self) -> &SequenceStats {
        &self.stats
    }

    /// The highest number seen.
    pub const fn highest(&self) -> Option<u32> {
        self.highest
    }

    /// The number that would be in order next.
    pub const fn expected(&self) -> Option<u32> {
        match self.highest {
            Some(h) => Some(h.wrapping_add(1)),
            None => None,
        }
    }

    /// Classify `seq` and update the counters.
    pub fn observe(&mut self, seq: u32) -> SeqEvent {
        self.stats.received += 1;
        let Some(highest) = self.highest else {
            self.highest = Some(seq);
            self.seen = 1;
            self.tracked = 1;
            return SeqEvent::First { seq };
        };
        let ahead = seq.wrapping_sub(highest);
        if ahead != 0 && ahead < 1 << 31 {
            let wrapped = seq < highest;
            if wrapped {
                self.stats.wraps += 1;
            }
            self.seen = if ahead >= REORDER_WINDOW {
                0
            } else {
                self.seen << ahead
            } | 1;
            self.tracked = self.tracked.saturating_add(ahead).min(REORDER_WINDOW);
            self.highest = Some(seq);
            if ahead == 1 {
                return SeqEvent::InOrder { seq, wrapped };
            }
            let missing = ahead - 1;
            self.stats.gaps += 1;
            self.stats.lost += u64::from(missing);
            return SeqEvent::Gap {
                expected: highest.wrapping_add(1),
                got: seq,
                missing,
                wrapped,
            };
        }
        let behind = highest.wrapping_sub(seq);
        if behind < self.tracked {
            let bit = 1u128 << behind;
            if self.seen & bit != 0 {
                self.stats.duplicates += 1;
                return SeqEvent::Duplicate { seq };
            }
            self.seen |= bit;
            self.stats.late += 1;
            self.stats.lost = self.stats.lost.saturating_sub(1);
            return SeqEvent::Late { seq, behind };
        }
        if behind <= self.restart_after {
            self.stats.stale += 1;
            return SeqEvent::Stale { seq, behind };
        }
        self.stats.restarts += 1;
        self.highest = Some(seq);
        self.seen = 1;
        self.tracked = 1;
        SeqEvent::Restart {
            previous: highest,
            seq,
        }
    }
}
