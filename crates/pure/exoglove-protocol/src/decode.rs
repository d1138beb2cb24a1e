//! Bytes -> frames: a streaming decoder that survives any byte stream.

use crate::encode::DELIMITER;
use crate::error::DecodeError;
use crate::frame::Frame;
use crate::limits::MAX_COBS_LEN;
use crate::wire::parse;

/// What a [`Decoder`] has seen since it was made (or [`Decoder::reset_stats`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DecoderStats {
    /// Bytes pushed.
    pub bytes_in: u64,
    /// Frames decoded (including any counted in `frames_unread`).
    pub frames_ok: u64,
    /// Runs of bytes damaged on the line: bad COBS, bad CRC, too short, too long.
    /// A burst of garbage between two frames counts as one.
    pub frames_corrupt: u64,
    /// Intact frames (CRC correct) rejected: another protocol version, an
    /// unknown kind, a malformed body.
    pub frames_rejected: u64,
    /// Bytes that belonged to no good frame (corrupt or rejected frames,
    /// garbage, and their closing delimiters). Idle delimiters are not counted.
    pub bytes_skipped: u64,
    /// Frames decoded but dropped because an [`Events`] iterator was dropped
    /// before it was read to the end.
    pub frames_unread: u64,
}

/// A streaming, sans-I/O decoder: push the bytes you read, iterate the frames.
///
/// * Never panics, whatever the bytes.
/// * Never allocates: it holds one frame's worth of bytes
///   ([`MAX_COBS_LEN`](crate::MAX_COBS_LEN)) in a fixed array. A run of bytes
///   without a delimiter longer than that is reported once as
///   [`DecodeError::Oversized`] and skipped up to the next delimiter.
/// * Resynchronises at the next `0x00`: garbage costs at most the frame it
///   lands in.
/// * Frames may be split across pushes at any byte.
///
/// ```
/// use exoglove_protocol::{encode, Command, CommandBody, Decoder, Frame};
/// let hb = Frame::Command(Command { seq: 1, body: CommandBody::Heartbeat });
/// let mut line = b"garbage".to_vec();
/// encode(&hb, &mut line);
/// let mut dec = Decoder::new();
/// let (first, second) = line.split_at(10);
/// let events: Vec<_> = dec.push(first).collect();
/// assert!(events.iter().all(|e| e.is_err())); // the garbage run
/// let events: Vec<_> = dec.push(second).collect();
/// assert_eq!(events, vec![Ok(hb)]);
/// assert_eq!(dec.stats().frames_ok, 1);
/// assert_eq!(dec.stats().frames_corrupt, 1);
/// ```
#[derive(Debug, Clone)]
pub struct Decoder {
    /// COBS bytes of the frame being received.
    buf: [u8; MAX_COBS_LEN],
    /// How many of `buf` are in use.
    len: usize,
    /// Skipping an oversized run up to the next delimiter.
    discarding: bool,
    stats: DecoderStats,
}

impl Default for Decoder {
    fn default() -> Self {
        Decoder::new()
    }
}

impl Decoder {
    /// A decoder waiting for the first frame.
    pub const fn new() -> Decoder {
        Decoder {
            buf: [0; MAX_COBS_LEN],
            len: 0,
            discarding: false,
            stats: DecoderStats {
                bytes_in: 0,
                frames_ok: 0,
                frames_corrupt: 0,
                frames_rejected: 0,
                bytes_skipped: 0,
                frames_unread: 0,
            },
        }
    }

    /// Feed `bytes` and iterate what they complete: a frame, or the reason a
    /// run of bytes was not one.
    ///
    /// The iterator scans lazily, straight from `bytes`. Read it to the end:
    /// dropping it early still consumes the rest of `bytes` (like
    /// [`Vec::drain`]), counting the frames it skips in
    /// [`DecoderStats::frames_unread`].
    pub fn push<'a>(&'a mut self, bytes: &'a [u8]) -> Events<'a> {
        self.stats.bytes_in += bytes.len() as u64;
        Events {
            dec: self,
            rest: bytes,
        }
    }

    /// The counters so far.
    pub const fn stats(&self) -> &DecoderStats {
        &self.stats
    }

    /// Zero the counters.
    pub fn reset_stats(&mut self) {
        self.stats = DecoderStats::default();
    }

    /// Drop a partly received frame (e.g. after reconnecting), keeping the counters.
    pub fn reset(&mut self) {
        self.len = 0;
        self.discarding = false;
    }

    /// Bytes of a partly received frame held now.
    pub const fn pending_len(&self) -> usize {
        self.len
    }

    /// Scan `rest` for the next event, consuming what it covers.
    fn next_event(&mut self, rest: &mut &[u8]) -> Option<Result<Frame, DecodeError>> {
        loop {
            let input: &[u8] = rest;
            if input.is_empty() {
                return None;
            }
            let delim = input.iter().position(|&b| b == DELIMITER);
            if self.discarding {
                match delim {
                    None => {
                        self.stats.bytes_skipped += input.len() as u64;
                        *rest = &[];
                        return None;
                    }
                    Some(p) => {
                        self.stats.bytes_skipped += p as u64 + 1;
                        *rest = input.get(p + 1..).unwrap_or_default();
                        self.discarding = false;
                        continue;
                    }
                }
            }
            let run = delim.unwrap_or(input.len());
            let total = self.len + run;
            if total > MAX_COBS_LEN {
                // Too long to be a frame: report once, skip to the next delimiter.
                self.stats.frames_corrupt += 1;
                self.stats.bytes_skipped += self.len as u64;
                self.len = 0;
                self.discarding = true;
                return Some(Err(DecodeError::Oversized {
                    max_len: MAX_COBS_LEN,
                }));
            }
            let (Some(dst), Some(src)) = (self.buf.get_mut(self.len..total), input.get(..run))
            else {
                // Unreachable: total <= MAX_COBS_LEN and run <= input.len().
                self.len = 0;
                *rest = &[];
                return None;
            };
            dst.copy_from_slice(src);
            let Some(p) = delim else {
                self.len = total;
                *rest = &[];
                return None;
            };
            *rest = input.get(p + 1..).unwrap_or_default();
            self.len = 0;
            if total == 0 {
                continue; // an idle delimiter (between frames, or leading)
            }
            let result = self.finish_frame(total);
            match &result {
                Ok(_) => self.stats.frames_ok += 1,
                Err(e) => {
                    if e.is_corrupt() {
                        self.stats.frames_corrupt += 1;
                    } else {
                        self.stats.frames_rejected += 1;
                    }
                    self.stats.bytes_skipped += total as u64 + 1;
                }
            }
            return Some(result);
        }
    }

    /// COBS-decode `buf[..len]` in place and parse it.
    fn finish_frame(&mut self, len: usize) -> Result<Frame, DecodeError> {
        let cobs_err = DecodeError::Cobs { encoded_len: len };
        let encoded = self.buf.get_mut(..len).ok_or(cobs_err)?;
        let decoded_len = cobs::decode_in_place(encoded).map_err(|_| cobs_err)?;
        let raw = self.buf.get(..decoded_len).ok_or(cobs_err)?;
        parse(raw)
    }
}

/// The events of one [`Decoder::push`]: a decoded frame or why a run of bytes was not one.
#[derive(Debug)]
#[must_use = "the frames are in the iterator; dropping it counts them as unread"]
pub struct Events<'a> {
    dec: &'a mut Decoder,
    rest: &'a [u8],
}

impl Iterator for Events<'_> {
    type Item = Result<Frame, DecodeError>;

    fn next(&mut self) -> Option<Self::Item> {
        self.dec.next_event(&mut self.rest)
    }
}

impl Drop for Events<'_> {
    fn drop(&mut self) {
        while let Some(event) = self.dec.next_event(&mut self.rest) {
            if event.is_ok() {
                self.dec.stats.frames_unread += 1;
            }
        }
    }
}
