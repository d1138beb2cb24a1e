//! The host's side of the line: handshake, configuration, streaming,
//! heartbeats, and the counters a status line needs. Synchronous; one
//! session per connection. Reconnecting is the caller's policy.

use crate::link::Link;
use core::num::{NonZeroU16, NonZeroU32};
use exoglove_protocol::{
    Ack, Command, CommandBody, Decoder, DeviceInfo, Frame, Sample, SeqEvent, SequenceTracker,
    encode,
};
use std::io;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// What can go wrong on a session.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SessionError {
    /// The link failed (the device went away).
    #[error("{link}: {source}")]
    Io {
        /// The link.
        link: String,
        /// What failed.
        #[source]
        source: io::Error,
    },
    /// No answer to Identify.
    #[error("{link}: no answer to the identify handshake within {waited_ms} ms")]
    NoHandshake {
        /// The link.
        link: String,
        /// How long we waited.
        waited_ms: u64,
    },
    /// The device speaks another protocol version.
    #[error("{link}: device speaks protocol version {device}, this host speaks {host}")]
    Version {
        /// The link.
        link: String,
        /// Device's version.
        device: u8,
        /// Ours.
        host: u8,
    },
    /// The device has fewer channels than the glove description needs.
    #[error("{link}: device has {device} angle channels, the glove description needs {need}")]
    Channels {
        /// The link.
        link: String,
        /// Device's count.
        device: usize,
        /// Needed.
        need: usize,
    },
}

/// Settings for a session.
#[derive(Debug, Clone, Copy)]
pub struct SessionConfig {
    /// Sample rate to ask for, Hz.
    pub rate_hz: u32,
    /// Watchdog timeout to set on the glove, ms.
    pub watchdog_ms: u16,
    /// Heartbeat period, normally well under the watchdog timeout.
    pub heartbeat: Duration,
    /// How long to wait for the handshake.
    pub handshake_timeout: Duration,
    /// Angle channels the glove description needs.
    pub need_angle_channels: usize,
}

impl Default for SessionConfig {
    fn default() -> Self {
        SessionConfig {
            rate_hz: 1000,
            watchdog_ms: 50,
            heartbeat: Duration::from_millis(15),
            handshake_timeout: Duration::from_millis(1500),
            need_angle_channels: 0,
        }
    }
}

/// Counters of a session.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SessionStats {
    /// Samples received.
    pub samples: u64,
    /// Samples missing from the sequence (lost on the line or skipped by the glove).
    pub lost: u64,
    /// Damaged frames (integrity check failed, garbage).
    pub corrupt_frames: u64,
    /// Intact frames rejected (unknown kind or version, malformed body).
    pub rejected_frames: u64,
    /// Bytes that belonged to no good frame.
    pub bytes_skipped: u64,
    /// Duplicate or stale sequence numbers ignored.
    pub duplicates: u64,
}

/// A sample with the host time its bytes arrived.
#[derive(Debug, Clone)]
pub struct Captured {
    /// The frame.
    pub sample: Sample,
    /// When the read that completed it returned, ns since the Unix epoch.
    pub capture_ns: u64,
}

/// Nanoseconds since the Unix epoch, now.
pub fn unix_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}

/// A connected, streaming glove.
pub struct GloveSession {
    link: Box<dyn Link>,
    decoder: Decoder,
    tracker: SequenceTracker,
    info: DeviceInfo,
    cmd_seq: u32,
    last_sent: Instant,
    heartbeat: Duration,
    buf: Vec<u8>,
    out: Vec<u8>,
    stats: SessionStats,
    /// Acks received and not yet taken ([`GloveSession::take_acks`]), oldest first.
    acks: Vec<Ack>,
    /// Set by [`GloveSession::close`]: the Stop was sent, dropping sends nothing more.
    closed: bool,
}

/// Most Acks kept for [`GloveSession::take_acks`]; older ones are dropped.
const MAX_PENDING_ACKS: usize = 64;

impl GloveSession {
    /// Identifies the glove, configures rate and watchdog, starts streaming.
    pub fn open(link: Box<dyn Link>, cfg: &SessionConfig) -> Result<GloveSession, SessionError> {
        let mut s = GloveSession {
            link,
            decoder: Decoder::new(),
            tracker: SequenceTracker::new(),
            info: placeholder_info(),
            cmd_seq: 0,
            last_sent: Instant::now(),
            heartbeat: cfg.heartbeat,
            buf: vec![0; 16 * 1024],
            out: Vec::with_capacity(256),
            stats: SessionStats::default(),
            acks: Vec::new(),
            closed: false,
        };
        // Stop any stream a previous host left running, then identify.
        s.send(CommandBody::StopStreaming)?;
        let start = Instant::now();
        let mut last_identify: Option<Instant> = None;
        let info = loop {
            if last_identify.is_none_or(|t| t.elapsed() > Duration::from_millis(250)) {
                s.send(CommandBody::Identify)?;
                last_identify = Some(Instant::now());
            }
            if start.elapsed() > cfg.handshake_timeout {
                return Err(SessionError::NoHandshake {
                    link: s.link.describe(),
                    waited_ms: u64::try_from(cfg.handshake_timeout.as_millis()).unwrap_or(0),
                });
            }
            let n = s.recv()?;
            let mut found = None;
            for f in s.decoder.push(&s.buf[..n]).flatten() {
                if let Frame::DeviceInfo(i) = f {
                    found = Some(i);
                }
            }
            if let Some(i) = found {
                break i;
            }
        };
        if info.protocol_version != exoglove_protocol::PROTOCOL_VERSION {
            return Err(SessionError::Version {
                link: s.link.describe(),
                device: info.protocol_version,
                host: exoglove_protocol::PROTOCOL_VERSION,
            });
        }
        if info.channels.angle() < cfg.need_angle_channels {
            return Err(SessionError::Channels {
                link: s.link.describe(),
                device: info.channels.angle(),
                need: cfg.need_angle_channels,
            });
        }
        s.info = info;
        if let Some(rate_hz) = NonZeroU32::new(cfg.rate_hz) {
            s.send(CommandBody::SetSampleRate { rate_hz })?;
        }
        if let Some(timeout_ms) = NonZeroU16::new(cfg.watchdog_ms) {
            s.send(CommandBody::SetWatchdog { timeout_ms })?;
        }
        s.send(CommandBody::StartStreaming)?;
        s.decoder.reset_stats();
        Ok(s)
    }

    /// What the glove said about itself.
    pub fn info(&self) -> &DeviceInfo {
        &self.info
    }

    /// The link, for messages.
    pub fn describe(&self) -> String {
        self.link.describe()
    }

    /// Counters so far.
    pub fn stats(&self) -> SessionStats {
        let d = self.decoder.stats();
        SessionStats {
            corrupt_frames: d.frames_corrupt,
            rejected_frames: d.frames_rejected,
            bytes_skipped: d.bytes_skipped,
            ..self.stats
        }
    }

    fn recv(&mut self) -> Result<usize, SessionError> {
        self.link
            .recv(&mut self.buf)
            .map_err(|source| SessionError::Io {
                link: self.link.describe(),
                source,
            })
    }

    /// Sends one command; returns the sequence number it was sent with (the
    /// glove echoes it in its Ack and in the samples' `ack_seq`).
    pub fn send(&mut self, body: CommandBody) -> Result<u32, SessionError> {
        self.cmd_seq = self.cmd_seq.wrapping_add(1);
        self.out.clear();
        encode(
            &Frame::Command(Command {
                seq: self.cmd_seq,
                body,
            }),
            &mut self.out,
        );
        self.last_sent = Instant::now();
        self.link
            .send(&self.out)
            .map_err(|source| SessionError::Io {
                link: self.link.describe(),
                source,
            })?;
        Ok(self.cmd_seq)
    }

    /// The Acks received since the last call, oldest first (at most 64 are
    /// kept between calls).
    pub fn take_acks(&mut self) -> Vec<Ack> {
        std::mem::take(&mut self.acks)
    }

    /// Waits for bytes (up to the link's timeout), decodes them, and appends
    /// every new sample to `out`. Sends a heartbeat when one is due.
    /// Returns whether any bytes arrived.
    pub fn poll(&mut self, out: &mut Vec<Captured>) -> Result<bool, SessionError> {
        if self.last_sent.elapsed() >= self.heartbeat {
            self.send(CommandBody::Heartbeat)?;
        }
        let n = self.recv()?;
        if n == 0 {
            return Ok(false);
        }
        let capture_ns = unix_ns();
        for f in self.decoder.push(&self.buf[..n]).flatten() {
            if let Frame::Ack(ack) = f {
                if self.acks.len() == MAX_PENDING_ACKS {
                    self.acks.remove(0);
                }
                self.acks.push(ack);
                continue;
            }
            if let Frame::Sample(sample) = f {
                match self.tracker.observe(sample.seq) {
                    SeqEvent::Duplicate { .. } | SeqEvent::Stale { .. } => {
                        self.stats.duplicates += 1;
                        continue;
                    }
                    SeqEvent::Gap { missing, .. } => self.stats.lost += u64::from(missing),
                    _ => {}
                }
                self.stats.samples += 1;
                out.push(Captured { sample, capture_ns });
            }
        }
        Ok(true)
    }

    /// Stops streaming and vents the glove (best effort). The Stop latches
    /// (protocol 2): the glove refuses Actuate until a Rearm.
    pub fn close(mut self) {
        let _ = self.send(CommandBody::StopStreaming);
        let _ = self.send(CommandBody::Stop);
        self.closed = true;
    }
}

impl Drop for GloveSession {
    /// A session that ends any other way than [`GloveSession::close`] (an
    /// error returned through it, a panic unwinding past it) still sends the
    /// glove a Stop, best effort.
    fn drop(&mut self) {
        if !self.closed {
            let _ = self.send(CommandBody::Stop);
        }
    }
}

fn placeholder_info() -> DeviceInfo {
    DeviceInfo {
        ack_seq: 0,
        device_id: 0,
        firmware: exoglove_protocol::FirmwareVersion::default(),
        protocol_version: exoglove_protocol::PROTOCOL_VERSION,
        channels: exoglove_protocol::ChannelCounts::default(),
        max_sample_rate_hz: 0,
        sample_rate_hz: 0,
        watchdog_timeout_ms: NonZeroU16::MIN,
        max_pressure: exoglove_protocol::Pressure::ZERO,
        model: exoglove_protocol::ArrayString::new(),
    }
}
