//! # exoglove-protocol
//!
//! The wire protocol between the exoskeleton force-feedback glove (or its
//! simulator) and the host, as a **sans-I/O codec**: bytes in, frames out.
//! No port, no socket, no clock, no std I/O; the caller moves the bytes.
//! The full specification, with byte layouts and test vectors, is
//! `docs/protocol.md`.
//!
//! `no_std` without its default `std` feature (which adds only the
//! `Vec`-based [`encode`] and [`Encoder`]): the glove firmware
//! (`exoglove-firmware`) decodes and encodes with this same crate.
//!
//! * **Framing**: `0x00`, COBS(frame), `0x00`. The decoder resynchronises at
//!   the next `0x00` after any garbage; at most one frame is lost per burst.
//! * **Integrity**: CRC-32C over every frame ([`crc32c`]).
//! * **Versioning**: every frame starts with [`PROTOCOL_VERSION`]; the
//!   [`DeviceInfo`] answer to `Identify` repeats it with the channel counts.
//! * **Loss**: samples and commands carry `u32` sequence numbers;
//!   [`SequenceTracker`] reports gaps, duplicates, reordering and wraparound.
//!
//! ```
//! use exoglove_protocol::{encode, Decoder, Frame, Sample, SequenceTracker, SeqEvent};
//!
//! // Glove side: encode two samples, with line noise between them.
//! let mut line = Vec::new();
//! for seq in [41, 42] {
//!     let mut s = Sample { seq, device_time_us: u64::from(seq) * 100, ..Sample::default() };
//!     s.angle_counts.extend([2048, 1900, 3000]);
//!     encode(&Frame::Sample(s), &mut line);
//!     line.extend_from_slice(b"\xffnoise");
//! }
//!
//! // Host side: push whatever the port gave, take the frames.
//! let mut dec = Decoder::new();
//! let mut seqs = SequenceTracker::new();
//! for event in dec.push(&line) {
//!     match event {
//!         Ok(Frame::Sample(s)) => assert!(!matches!(seqs.observe(s.seq), SeqEvent::Gap { .. })),
//!         Ok(other) => panic!("unexpected {other:?}"),
//!         Err(e) => assert!(e.is_corrupt()), // the noise
//!     }
//! }
//! assert_eq!(dec.stats().frames_ok, 2);
//! assert_eq!(seqs.stats().lost, 0);
//! ```

#![cfg_attr(not(feature = "std"), no_std)]

mod decode;
mod encode;
pub mod error;
mod frame;
mod limits;
mod sequence;
mod types;
mod wire;

pub use arrayvec::{ArrayString, ArrayVec};

pub use decode::{Decoder, DecoderStats, Events};
pub use encode::{DELIMITER, encode_to_slice, encoded_len};
#[cfg(feature = "std")]
pub use encode::{Encoder, encode};
pub use error::{DecodeError, EncodeError, ValueError};
pub use frame::{
    Ack, AckResult, Actuate, Command, CommandBody, CommandKind, CommandSequencer, DeviceInfo,
    Direction, Frame, FrameKind, Sample,
};
pub use limits::{
    CRC_LEN, HEADER_LEN, MAX_ANGLE_CHANNELS, MAX_BRAKE_CHANNELS, MAX_COBS_LEN, MAX_ENCODED_LEN,
    MAX_FORCE_CHANNELS, MAX_FRAME_LEN, MAX_MODEL_LEN, MAX_MUSCLE_CHANNELS, MAX_PRESSURE_CHANNELS,
    MIN_FRAME_LEN, PROTOCOL_VERSION,
};
pub use sequence::{
    DEFAULT_RESTART_AFTER, REORDER_WINDOW, SeqEvent, SequenceStats, SequenceTracker,
};
pub use types::{ChannelCounts, ChannelMask, FirmwareVersion, Pressure, StatusFlags};
pub use wire::crc32c;

#[cfg(all(test, feature = "std"))]
mod tests;
