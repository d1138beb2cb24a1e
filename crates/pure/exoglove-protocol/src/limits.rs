//! Protocol constants: the version, channel maxima and frame-length bounds.
//!
//! The length bounds follow from the layout in `docs/protocol.md`; a test
//! encodes the largest frame of every kind and checks them.

/// The protocol version this crate speaks; the first byte of every frame.
pub const PROTOCOL_VERSION: u8 = 2;

/// Most angle-sensor channels in one sample.
pub const MAX_ANGLE_CHANNELS: usize = 32;
/// Most pneumatic-muscle channels (pressure set-points in one `Actuate`).
pub const MAX_MUSCLE_CHANNELS: usize = 16;
/// Most brake chambers (bits of the 32-bit brake mask).
pub const MAX_BRAKE_CHANNELS: usize = 32;
/// Most force-sensor channels in one sample.
pub const MAX_FORCE_CHANNELS: usize = 16;
/// Most muscle-pressure sensor channels in one sample.
pub const MAX_PRESSURE_CHANNELS: usize = 16;
/// Longest device model name, in bytes of UTF-8.
pub const MAX_MODEL_LEN: usize = 32;

/// Header bytes: protocol version, frame kind.
pub const HEADER_LEN: usize = 2;
/// Trailer bytes: CRC-32C, little-endian.
pub const CRC_LEN: usize = 4;

/// Fixed part of a sample body: seq, device time, ack seq, status, brakes, angle faults.
pub(crate) const SAMPLE_FIXED_LEN: usize = 4 + 8 + 4 + 2 + 4 + 4;
/// Largest sample body.
pub(crate) const SAMPLE_MAX_BODY: usize = SAMPLE_FIXED_LEN
    + 1
    + 2 * MAX_ANGLE_CHANNELS
    + 1
    + 4 * MAX_FORCE_CHANNELS
    + 1
    + 2 * MAX_PRESSURE_CHANNELS;
/// Fixed part of a device-info body (everything but the model name bytes).
pub(crate) const INFO_FIXED_LEN: usize = 4 + 8 + 4 + 1 + 5 + 4 + 4 + 2 + 2 + 1;
/// Fixed part of an actuate body: seq, brakes, count.
pub(crate) const ACTUATE_FIXED_LEN: usize = 4 + 4 + 1;

const fn max(a: usize, b: usize) -> usize {
    if a > b { a } else { b }
}

/// Longest decoded frame (header + body + CRC): the largest sample.
pub const MAX_FRAME_LEN: usize = HEADER_LEN
    + max(
        SAMPLE_MAX_BODY,
        max(
            INFO_FIXED_LEN + MAX_MODEL_LEN,
            ACTUATE_FIXED_LEN + 2 * MAX_MUSCLE_CHANNELS,
        ),
    )
    + CRC_LEN;

/// Shortest decoded frame: header and CRC around an empty body.
pub const MIN_FRAME_LEN: usize = HEADER_LEN + CRC_LEN;

/// Longest COBS-encoded frame between two delimiters.
pub const MAX_COBS_LEN: usize = cobs::max_encoding_length(MAX_FRAME_LEN);

/// Longest frame on the line: a `0x00` delimiter, the COBS bytes, a `0x00` delimiter.
pub const MAX_ENCODED_LEN: usize = MAX_COBS_LEN + 2;
