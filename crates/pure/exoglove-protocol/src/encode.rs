//! Frame -> bytes: layout, CRC-32C, COBS, delimiters.

use crate::error::EncodeError;
use crate::frame::Frame;
use crate::limits::{MAX_COBS_LEN, MAX_ENCODED_LEN};
use crate::wire::serialize;

/// The frame delimiter. COBS-encoded bytes never contain it.
pub const DELIMITER: u8 = 0x00;

#[cfg(feature = "std")]
/// Append the line encoding of `frame` to `out`: `0x00`, COBS(header, body,
/// CRC-32C), `0x00`. At most [`MAX_ENCODED_LEN`] bytes.
///
/// The leading delimiter makes any garbage sent before the frame a separate
/// (corrupt) run, so it cannot take the frame down with it.
///
/// ```
/// use exoglove_protocol::{encode, Command, CommandBody, Decoder, Frame};
/// let frame = Frame::Command(Command { seq: 1, body: CommandBody::Heartbeat });
/// let mut bytes = Vec::new();
/// encode(&frame, &mut bytes);
/// let mut dec = Decoder::new();
/// let got: Vec<_> = dec.push(&bytes).collect();
/// assert_eq!(got, vec![Ok(frame)]);
/// ```
pub fn encode(frame: &Frame, out: &mut Vec<u8>) {
    let mut buf = [0u8; MAX_ENCODED_LEN];
    let n = encode_into_array(frame, &mut buf);
    out.extend_from_slice(&buf[..n]);
}

/// Write the line encoding of `frame` to the front of `dest`; returns the
/// number of bytes written. For firmware-style callers without a `Vec`.
///
/// # Errors
/// [`EncodeError::BufferTooSmall`] when `dest` is shorter than the encoding
/// (a `dest` of [`MAX_ENCODED_LEN`] bytes always suffices). `dest` is left
/// unchanged then.
pub fn encode_to_slice(frame: &Frame, dest: &mut [u8]) -> Result<usize, EncodeError> {
    let mut buf = [0u8; MAX_ENCODED_LEN];
    let n = encode_into_array(frame, &mut buf);
    let available = dest.len();
    let target = dest.get_mut(..n).ok_or(EncodeError::BufferTooSmall {
        kind: frame.kind(),
        needed: n,
        available,
    })?;
    target.copy_from_slice(&buf[..n]);
    Ok(n)
}

/// The number of bytes [`encode`] produces for `frame`.
pub fn encoded_len(frame: &Frame) -> usize {
    let mut buf = [0u8; MAX_ENCODED_LEN];
    encode_into_array(frame, &mut buf)
}

fn encode_into_array(frame: &Frame, buf: &mut [u8; MAX_ENCODED_LEN]) -> usize {
    let raw = serialize(frame);
    buf[0] = DELIMITER;
    // A raw frame is at most MAX_FRAME_LEN bytes, whose COBS encoding is at
    // most MAX_COBS_LEN: the slice is always large enough, so `encode` (which
    // panics only on a too-small destination) cannot panic.
    let n = cobs::encode(raw.as_bytes(), &mut buf[1..=MAX_COBS_LEN]);
    buf[1 + n] = DELIMITER;
    n + 2
}

/// A reusable encoder: encodes into an internal buffer it keeps between
/// calls, so a steady stream of frames allocates nothing after the first.
///
/// ```
/// use exoglove_protocol::{Encoder, Command, CommandBody, Frame};
/// let mut enc = Encoder::new();
/// let bytes = enc.encode(&Frame::Command(Command { seq: 7, body: CommandBody::Stop }));
/// assert_eq!((bytes[0], bytes[bytes.len() - 1]), (0, 0));
/// // port.write_all(bytes)?;
/// ```
#[cfg(feature = "std")]
#[derive(Debug, Clone, Default)]
pub struct Encoder {
    buf: Vec<u8>,
}

#[cfg(feature = "std")]
impl Encoder {
    /// An encoder with room for one frame of any kind.
    pub fn new() -> Encoder {
        Encoder {
            buf: Vec::with_capacity(MAX_ENCODED_LEN),
        }
    }

    /// The line encoding of `frame`, valid until the next call.
    pub fn encode(&mut self, frame: &Frame) -> &[u8] {
        self.buf.clear();
        encode(frame, &mut self.buf);
        &self.buf
    }

    /// Append the line encoding of `frame` to the batch being built (see [`Encoder::batch`]).
    pub fn push(&mut self, frame: &Frame) {
        encode(frame, &mut self.buf);
    }

    /// Every frame pushed since the last [`Encoder::clear`] or [`Encoder::encode`],
    /// back to back (one UDP datagram or one serial write).
    pub fn batch(&self) -> &[u8] {
        &self.buf
    }

    /// Forget the batch.
    pub fn clear(&mut self) {
        self.buf.clear();
    }
}
