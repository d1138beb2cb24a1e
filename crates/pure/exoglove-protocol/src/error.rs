//! Error types: building values, encoding into a slice, and decoding.

use crate::frame::FrameKind;

/// A value that cannot go on the wire.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ValueError {
    /// A pressure outside 0 ..= 6553.5 kPa, or not a number.
    #[error("pressure {kpa} kPa is outside the wire's range 0 ..= {max_kpa} kPa")]
    PressureOutOfRange {
        /// The pressure asked for.
        kpa: f64,
        /// The largest pressure the wire carries.
        max_kpa: f64,
    },
    /// A channel number beyond a 32-bit mask.
    #[error("channel {channel} does not fit a channel mask (channels 0 ..< {max})")]
    ChannelOutOfRange {
        /// The channel asked for.
        channel: usize,
        /// The number of channels a mask holds.
        max: usize,
    },
    /// More channels of one kind than the wire carries.
    #[error("{count} {kind} channels exceed the wire's maximum of {max}")]
    TooManyChannels {
        /// `"angle"`, `"muscle"`, `"brake"`, `"force"` or `"pressure"`.
        kind: &'static str,
        /// The count asked for.
        count: usize,
        /// The maximum.
        max: usize,
    },
}

/// Encoding into a caller's slice failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum EncodeError {
    /// The slice is shorter than the encoded frame.
    #[error("the encoded {kind} frame needs {needed} bytes, the buffer has {available}")]
    BufferTooSmall {
        /// The frame being encoded.
        kind: FrameKind,
        /// Bytes the encoding takes.
        needed: usize,
        /// Bytes the buffer has.
        available: usize,
    },
}

/// Why a run of bytes between two delimiters did not decode into a frame.
///
/// Two families: *corrupt* frames (damaged on the line: bad COBS, bad CRC,
/// too short or too long; see [`DecodeError::is_corrupt`]) and *rejected*
/// frames (intact, CRC correct, but not something this decoder accepts:
/// another protocol version, an unknown kind, a malformed body).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum DecodeError {
    /// No delimiter within the longest possible frame: the bytes up to the next
    /// delimiter are skipped.
    #[error("no frame delimiter within {max_len} bytes; skipping to the next delimiter")]
    Oversized {
        /// The longest COBS-encoded frame.
        max_len: usize,
    },
    /// The bytes are not a valid COBS encoding.
    #[error("invalid COBS encoding in a {encoded_len}-byte frame")]
    Cobs {
        /// Encoded length between the delimiters.
        encoded_len: usize,
    },
    /// Too short to hold a header and a CRC.
    #[error("frame of {len} bytes is shorter than the minimum of {min_len}")]
    TooShort {
        /// Decoded length.
        len: usize,
        /// Header plus CRC.
        min_len: usize,
    },
    /// The CRC-32C over the frame does not match the frame's CRC.
    #[error(
        "CRC mismatch in a {len}-byte frame: frame says {received:#010x}, bytes give {computed:#010x}"
    )]
    Crc {
        /// Decoded length, CRC included.
        len: usize,
        /// The CRC the frame carries.
        received: u32,
        /// The CRC of the frame's bytes.
        computed: u32,
    },
    /// An intact frame of another protocol version.
    #[error("frame of protocol version {found}; this decoder speaks version {supported}")]
    UnsupportedVersion {
        /// The frame's version byte.
        found: u8,
        /// [`PROTOCOL_VERSION`](crate::PROTOCOL_VERSION).
        supported: u8,
    },
    /// An intact frame of a kind this version does not define.
    #[error("unknown frame kind 0x{code:02x}")]
    UnknownKind {
        /// The frame's kind byte.
        code: u8,
    },
    /// The body ends before its fields do.
    #[error("{kind} body of {len} bytes is truncated: its fields need at least {needed}")]
    Truncated {
        /// The frame kind.
        kind: FrameKind,
        /// Body length.
        len: usize,
        /// Bytes the fields read so far need.
        needed: usize,
    },
    /// The body has bytes after its last field.
    #[error("{kind} body of {len} bytes has trailing bytes: its fields take {expected}")]
    TrailingBytes {
        /// The frame kind.
        kind: FrameKind,
        /// Body length.
        len: usize,
        /// Bytes the fields take.
        expected: usize,
    },
    /// A channel count above the wire's maximum.
    #[error("{kind}: {field} = {count} exceeds the maximum of {max}")]
    TooManyChannels {
        /// The frame kind.
        kind: FrameKind,
        /// The field's name.
        field: &'static str,
        /// The count in the frame.
        count: usize,
        /// The maximum.
        max: usize,
    },
    /// A field whose value the protocol does not allow.
    #[error("{kind}: {field} = {value} is not allowed")]
    InvalidField {
        /// The frame kind.
        kind: FrameKind,
        /// The field's name.
        field: &'static str,
        /// The value in the frame.
        value: u64,
    },
}

impl DecodeError {
    /// Whether the bytes were damaged on the line (bad COBS, CRC, length), as
    /// opposed to an intact frame this decoder rejects.
    pub const fn is_corrupt(&self) -> bool {
        matches!(
            self,
            DecodeError::Oversized { .. }
                | DecodeError::Cobs { .. }
                | DecodeError::TooShort { .. }
                | DecodeError::Crc { .. }
        )
    }
}
