//! The byte layout of a frame before COBS: header, body, CRC-32C.
//!
//! Hand-written rather than derived (serde/postcard): the layout is a
//! contract with firmware written in C, so it is spelled out field by field
//! here and in `docs/protocol.md`, little-endian, fixed-width, no varints.

use core::num::{NonZeroU16, NonZeroU32};

use arrayvec::{ArrayString, ArrayVec};

use crate::error::DecodeError;
use crate::frame::{
    Ack, AckResult, Actuate, Command, CommandBody, CommandKind, DeviceInfo, Frame, FrameKind,
    Sample,
};
use crate::limits::{
    CRC_LEN, HEADER_LEN, MAX_ANGLE_CHANNELS, MAX_BRAKE_CHANNELS, MAX_FORCE_CHANNELS, MAX_FRAME_LEN,
    MAX_MODEL_LEN, MAX_MUSCLE_CHANNELS, MAX_PRESSURE_CHANNELS, MIN_FRAME_LEN, PROTOCOL_VERSION,
};
use crate::types::{ChannelCounts, ChannelMask, FirmwareVersion, Pressure, StatusFlags};

/// CRC-32C (Castagnoli; `crc` catalogue name CRC_32_ISCSI): poly 0x1EDC6F41,
/// reflected, init and xorout 0xFFFFFFFF, check value 0xE3069283.
/// Slice-by-16 tables: the fastest software variant the `crc` crate has.
pub(crate) static CRC32C: crc::Crc<u32, crc::Table<16>> =
    crc::Crc::<u32, crc::Table<16>>::new(&crc::CRC_32_ISCSI);

/// The CRC-32C of `bytes` as this protocol computes it (for test vectors and firmware ports).
pub fn crc32c(bytes: &[u8]) -> u32 {
    CRC32C.checksum(bytes)
}

/// A frame laid out before COBS: header, body, CRC.
pub(crate) struct Raw {
    buf: [u8; MAX_FRAME_LEN],
    len: usize,
}

impl Raw {
    pub(crate) fn as_bytes(&self) -> &[u8] {
        // len <= MAX_FRAME_LEN by construction (see `put`).
        &self.buf[..self.len]
    }

    // Indexing here cannot go out of bounds: every frame's fields are bounded
    // by fixed capacities, and MAX_FRAME_LEN is the sum of the largest
    // frame's fields (checked by the `largest_frames_fit` test). Decoding
    // never comes here; it reads with `get`.
    fn put(&mut self, bytes: &[u8]) {
        let end = self.len + bytes.len();
        self.buf[self.len..end].copy_from_slice(bytes);
        self.len = end;
    }
    fn u8(&mut self, v: u8) {
        self.put(&[v]);
    }
    fn u16(&mut self, v: u16) {
        self.put(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.put(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.put(&v.to_le_bytes());
    }
    fn count(&mut self, n: usize) {
        // Counts come from ArrayVecs of capacity <= 32, so they fit a u8.
        self.u8(u8::try_from(n).unwrap_or(u8::MAX));
    }
}

/// Lay out `frame` with its header and CRC.
pub(crate) fn serialize(frame: &Frame) -> Raw {
    let mut w = Raw {
        buf: [0; MAX_FRAME_LEN],
        len: 0,
    };
    w.u8(PROTOCOL_VERSION);
    w.u8(frame.kind().code());
    match frame {
        Frame::Command(Command { seq, body }) => {
            w.u32(*seq);
            match body {
                CommandBody::Identify
                | CommandBody::Heartbeat
                | CommandBody::Stop
                | CommandBody::StartStreaming
                | CommandBody::StopStreaming
                | CommandBody::Rearm => {}
                CommandBody::Actuate(a) => {
                    w.u32(a.brakes.bits());
                    w.count(a.pressures.len());
                    for p in &a.pressures {
                        w.u16(p.deci_kpa());
                    }
                }
                CommandBody::SetWatchdog { timeout_ms } => w.u16(timeout_ms.get()),
                CommandBody::SetSampleRate { rate_hz } => w.u32(rate_hz.get()),
            }
        }
        Frame::Sample(s) => {
            w.u32(s.seq);
            w.u64(s.device_time_us);
            w.u32(s.ack_seq);
            w.u16(s.status.bits());
            w.u32(s.brakes.bits());
            w.u32(s.angle_faults.bits());
            w.count(s.angle_counts.len());
            for c in &s.angle_counts {
                w.u16(*c);
            }
            w.count(s.force_counts.len());
            for f in &s.force_counts {
                w.put(&f.to_le_bytes());
            }
            w.count(s.pressures.len());
            for p in &s.pressures {
                w.u16(p.deci_kpa());
            }
        }
        Frame::DeviceInfo(d) => {
            w.u32(d.ack_seq);
            w.u64(d.device_id);
            w.u8(d.firmware.major);
            w.u8(d.firmware.minor);
            w.u16(d.firmware.patch);
            w.u8(d.protocol_version);
            w.count(d.channels.angle());
            w.count(d.channels.muscle());
            w.count(d.channels.brake());
            w.count(d.channels.force());
            w.count(d.channels.pressure());
            w.u32(d.max_sample_rate_hz);
            w.u32(d.sample_rate_hz);
            w.u16(d.watchdog_timeout_ms.get());
            w.u16(d.max_pressure.deci_kpa());
            w.count(d.model.len());
            w.put(d.model.as_bytes());
        }
        Frame::Ack(a) => {
            w.u32(a.seq);
            w.u8(a.command.kind().code());
            w.u8(a.result.code());
        }
    }
    let crc = CRC32C.checksum(w.as_bytes());
    w.u32(crc);
    w
}

/// Check and parse a decoded (post-COBS) frame: CRC, version, kind, body.
pub(crate) fn parse(raw: &[u8]) -> Result<Frame, DecodeError> {
    let len = raw.len();
    if len < MIN_FRAME_LEN {
        return Err(DecodeError::TooShort {
            len,
            min_len: MIN_FRAME_LEN,
        });
    }
    let (content, crc_bytes) = raw.split_at(len - CRC_LEN);
    let received = u32::from_le_bytes(array(crc_bytes).ok_or(DecodeError::TooShort {
        len,
        min_len: MIN_FRAME_LEN,
    })?);
    let computed = CRC32C.checksum(content);
    if received != computed {
        return Err(DecodeError::Crc {
            len,
            received,
            computed,
        });
    }
    let (header, body) = content.split_at(HEADER_LEN);
    let (version, code) = match header {
        [v, k] => (*v, *k),
        _ => {
            return Err(DecodeError::TooShort {
                len,
                min_len: MIN_FRAME_LEN,
            });
        }
    };
    if version != PROTOCOL_VERSION {
        return Err(DecodeError::UnsupportedVersion {
            found: version,
            supported: PROTOCOL_VERSION,
        });
    }
    let kind = FrameKind::from_code(code).ok_or(DecodeError::UnknownKind { code })?;
    let mut r = Reader { body, pos: 0, kind };
    let frame = match kind {
        FrameKind::Sample => Frame::Sample(r.sample()?),
        FrameKind::DeviceInfo => Frame::DeviceInfo(r.device_info()?),
        FrameKind::Ack => Frame::Ack(r.ack()?),
        _ => Frame::Command(r.command()?),
    };
    r.finish()?;
    Ok(frame)
}

fn array<const N: usize>(bytes: &[u8]) -> Option<[u8; N]> {
    bytes.try_into().ok()
}

/// Reads fields off an untrusted body: every read is checked, nothing panics.
struct Reader<'a> {
    body: &'a [u8],
    pos: usize,
    kind: FrameKind,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], DecodeError> {
        let end = self.pos.saturating_add(n);
        let bytes = self.body.get(self.pos..end).ok_or(DecodeError::Truncated {
            kind: self.kind,
            len: self.body.len(),
            needed: end,
        })?;
        self.pos = end;
        Ok(bytes)
    }
    fn fixed<const N: usize>(&mut self) -> Result<[u8; N], DecodeError> {
        let kind = self.kind;
        let len = self.body.len();
        let end = self.pos.saturating_add(N);
        array(self.take(N)?).ok_or(DecodeError::Truncated {
            kind,
            len,
            needed: end,
        })
    }
    fn u8(&mut self) -> Result<u8, DecodeError> {
        Ok(u8::from_le_bytes(self.fixed()?))
    }
    fn u16(&mut self) -> Result<u16, DecodeError> {
        Ok(u16::from_le_bytes(self.fixed()?))
    }
    fn u32(&mut self) -> Result<u32, DecodeError> {
        Ok(u32::from_le_bytes(self.fixed()?))
    }
    fn i32(&mut self) -> Result<i32, DecodeError> {
        Ok(i32::from_le_bytes(self.fixed()?))
    }
    fn u64(&mut self) -> Result<u64, DecodeError> {
        Ok(u64::from_le_bytes(self.fixed()?))
    }
    /// A count byte, checked against `max`.
    fn count(&mut self, field: &'static str, max: usize) -> Result<usize, DecodeError> {
        let count = usize::from(self.u8()?);
        if count > max {
            return Err(DecodeError::TooManyChannels {
                kind: self.kind,
                field,
                count,
                max,
            });
        }
        Ok(count)
    }
    fn finish(&self) -> Result<(), DecodeError> {
        if self.pos != self.body.len() {
            return Err(DecodeError::TrailingBytes {
                kind: self.kind,
                len: self.body.len(),
                expected: self.pos,
            });
        }
        Ok(())
    }
    fn invalid(&self, field: &'static str, value: u64) -> DecodeError {
        DecodeError::InvalidField {
            kind: self.kind,
            field,
            value,
        }
    }

    fn pressures<const N: usize>(
        &mut self,
        field: &'static str,
    ) -> Result<ArrayVec<Pressure, N>, DecodeError> {
        let n = self.count(field, N)?;
        let mut out = ArrayVec::new();
        for _ in 0..n {
            // n <= N, so this never overflows the ArrayVec.
            let p = Pressure::from_deci_kpa(self.u16()?);
            out.try_push(p).map_err(|_| self.too_many(field, n, N))?;
        }
        Ok(out)
    }
    fn too_many(&self, field: &'static str, count: usize, max: usize) -> DecodeError {
        DecodeError::TooManyChannels {
            kind: self.kind,
            field,
            count,
            max,
        }
    }

    fn command(&mut self) -> Result<Command, DecodeError> {
        let seq = self.u32()?;
        let body = match self.kind {
            FrameKind::Identify => CommandBody::Identify,
            FrameKind::Heartbeat => CommandBody::Heartbeat,
            FrameKind::Stop => CommandBody::Stop,
            FrameKind::StartStreaming => CommandBody::StartStreaming,
            FrameKind::StopStreaming => CommandBody::StopStreaming,
            FrameKind::Rearm => CommandBody::Rearm,
            FrameKind::Actuate => {
                let brakes = ChannelMask::from_bits(self.u32()?);
                let pressures = self.pressures::<MAX_MUSCLE_CHANNELS>("pressures")?;
                CommandBody::Actuate(Actuate { brakes, pressures })
            }
            FrameKind::SetWatchdog => {
                let v = self.u16()?;
                let timeout_ms =
                    NonZeroU16::new(v).ok_or_else(|| self.invalid("timeout_ms", u64::from(v)))?;
                CommandBody::SetWatchdog { timeout_ms }
            }
            FrameKind::SetSampleRate => {
                let v = self.u32()?;
                let rate_hz =
                    NonZeroU32::new(v).ok_or_else(|| self.invalid("rate_hz", u64::from(v)))?;
                CommandBody::SetSampleRate { rate_hz }
            }
            FrameKind::Sample | FrameKind::DeviceInfo | FrameKind::Ack => {
                return Err(DecodeError::UnknownKind {
                    code: self.kind.code(),
                });
            }
        };
        Ok(Command { seq, body })
    }

    fn sample(&mut self) -> Result<Sample, DecodeError> {
        let seq = self.u32()?;
        let device_time_us = self.u64()?;
        let ack_seq = self.u32()?;
        let status = StatusFlags::from_bits_retain(self.u16()?);
        let brakes = ChannelMask::from_bits(self.u32()?);
        let angle_faults = ChannelMask::from_bits(self.u32()?);

        let n = self.count("angle_counts", MAX_ANGLE_CHANNELS)?;
        let mut angle_counts = ArrayVec::new();
        for _ in 0..n {
            let c = self.u16()?;
            angle_counts
                .try_push(c)
                .map_err(|_| self.too_many("angle_counts", n, MAX_ANGLE_CHANNELS))?;
        }
        let n = self.count("force_counts", MAX_FORCE_CHANNELS)?;
        let mut force_counts = ArrayVec::new();
        for _ in 0..n {
            let f = self.i32()?;
            force_counts
                .try_push(f)
                .map_err(|_| self.too_many("force_counts", n, MAX_FORCE_CHANNELS))?;
        }
        let pressures = self.pressures::<MAX_PRESSURE_CHANNELS>("pressures")?;
        Ok(Sample {
            seq,
            device_time_us,
            ack_seq,
            status,
            brakes,
            angle_faults,
            angle_counts,
            force_counts,
            pressures,
        })
    }

    fn device_info(&mut self) -> Result<DeviceInfo, DecodeError> {
        let ack_seq = self.u32()?;
        let device_id = self.u64()?;
        let firmware = FirmwareVersion {
            major: self.u8()?,
            minor: self.u8()?,
            patch: self.u16()?,
        };
        let protocol_version = self.u8()?;
        let angle = self.count("angle_channels", MAX_ANGLE_CHANNELS)?;
        let muscle = self.count("muscle_channels", MAX_MUSCLE_CHANNELS)?;
        let brake = self.count("brake_channels", MAX_BRAKE_CHANNELS)?;
        let force = self.count("force_channels", MAX_FORCE_CHANNELS)?;
        let pressure = self.count("pressure_channels", MAX_PRESSURE_CHANNELS)?;
        let channels = ChannelCounts::new(angle, muscle, brake, force, pressure)
            .map_err(|_| self.too_many("channels", angle, MAX_ANGLE_CHANNELS))?;
        let max_sample_rate_hz = self.u32()?;
        let sample_rate_hz = self.u32()?;
        let wd = self.u16()?;
        let watchdog_timeout_ms = NonZeroU16::new(wd)
            .ok_or_else(|| self.invalid("watchdog_timeout_ms", u64::from(wd)))?;
        let max_pressure = Pressure::from_deci_kpa(self.u16()?);
        let n = self.count("model_len", MAX_MODEL_LEN)?;
        let bytes = self.take(n)?;
        let text = core::str::from_utf8(bytes)
            .map_err(|e| self.invalid("model", e.valid_up_to() as u64))?;
        let model =
            ArrayString::from(text).map_err(|_| self.too_many("model_len", n, MAX_MODEL_LEN))?;
        Ok(DeviceInfo {
            ack_seq,
            device_id,
            firmware,
            protocol_version,
            channels,
            max_sample_rate_hz,
            sample_rate_hz,
            watchdog_timeout_ms,
            max_pressure,
            model,
        })
    }

    fn ack(&mut self) -> Result<Ack, DecodeError> {
        let seq = self.u32()?;
        let code = self.u8()?;
        let command = FrameKind::from_code(code)
            .and_then(CommandKind::new)
            .ok_or_else(|| self.invalid("command", u64::from(code)))?;
        let rc = self.u8()?;
        let result =
            AckResult::from_code(rc).ok_or_else(|| self.invalid("result", u64::from(rc)))?;
        Ok(Ack {
            seq,
            command,
            result,
        })
    }
}
