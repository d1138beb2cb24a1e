//! The frames of the protocol, as plain values.
//!
//! Every frame is valid by construction: variable-length fields are
//! fixed-capacity (`ArrayVec`, `ArrayString`) bounded by the wire maxima, and
//! values that must not be zero are `NonZero*`. So encoding cannot fail, and
//! every decoded frame re-encodes to the same bytes.

use core::num::{NonZeroU16, NonZeroU32};

use arrayvec::{ArrayString, ArrayVec};

use crate::limits::{
    MAX_ANGLE_CHANNELS, MAX_FORCE_CHANNELS, MAX_MODEL_LEN, MAX_MUSCLE_CHANNELS,
    MAX_PRESSURE_CHANNELS,
};
use crate::types::{ChannelCounts, ChannelMask, FirmwareVersion, Pressure, StatusFlags};

/// One frame, in either direction.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Frame {
    /// Host -> glove: a numbered command.
    Command(Command),
    /// Glove -> host: one sample of every sensor.
    Sample(Sample),
    /// Glove -> host: the answer to [`CommandBody::Identify`].
    DeviceInfo(DeviceInfo),
    /// Glove -> host: the outcome of a configuration command, or of any rejected command.
    Ack(Ack),
}

/// Which way a frame travels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Direction {
    /// Host to glove (commands).
    HostToGlove,
    /// Glove to host (samples, device info, acks).
    GloveToHost,
}

/// The kind of a frame: its second byte on the wire.
///
/// Host -> glove kinds have the high bit clear, glove -> host kinds have it set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FrameKind {
    /// `0x01` command: identify yourself.
    Identify,
    /// `0x02` command: muscle pressure set-points and brake chambers.
    Actuate,
    /// `0x03` command: keep the watchdog from firing; changes nothing.
    Heartbeat,
    /// `0x04` command: vent every muscle, release every brake.
    Stop,
    /// `0x05` command: set the watchdog timeout.
    SetWatchdog,
    /// `0x06` command: set the sample rate.
    SetSampleRate,
    /// `0x07` command: start streaming samples.
    StartStreaming,
    /// `0x08` command: stop streaming samples.
    StopStreaming,
    /// `0x09` command: lift the latch a `Stop` set, so that `Actuate` is
    /// accepted again (outputs stay vented until the next `Actuate`).
    Rearm,
    /// `0x81`: a sample.
    Sample,
    /// `0x82`: device info.
    DeviceInfo,
    /// `0x83`: command acknowledgement.
    Ack,
}

impl FrameKind {
    /// Every kind, in code order.
    pub const ALL: [FrameKind; 12] = [
        FrameKind::Identify,
        FrameKind::Actuate,
        FrameKind::Heartbeat,
        FrameKind::Stop,
        FrameKind::SetWatchdog,
        FrameKind::SetSampleRate,
        FrameKind::StartStreaming,
        FrameKind::StopStreaming,
        FrameKind::Rearm,
        FrameKind::Sample,
        FrameKind::DeviceInfo,
        FrameKind::Ack,
    ];

    /// The wire code.
    pub const fn code(self) -> u8 {
        match self {
            FrameKind::Identify => 0x01,
            FrameKind::Actuate => 0x02,
            FrameKind::Heartbeat => 0x03,
            FrameKind::Stop => 0x04,
            FrameKind::SetWatchdog => 0x05,
            FrameKind::SetSampleRate => 0x06,
            FrameKind::StartStreaming => 0x07,
            FrameKind::StopStreaming => 0x08,
            FrameKind::Rearm => 0x09,
            FrameKind::Sample => 0x81,
            FrameKind::DeviceInfo => 0x82,
            FrameKind::Ack => 0x83,
        }
    }

    /// The kind with this wire code, if any.
    pub const fn from_code(code: u8) -> Option<FrameKind> {
        Some(match code {
            0x01 => FrameKind::Identify,
            0x02 => FrameKind::Actuate,
            0x03 => FrameKind::Heartbeat,
            0x04 => FrameKind::Stop,
            0x05 => FrameKind::SetWatchdog,
            0x06 => FrameKind::SetSampleRate,
            0x07 => FrameKind::StartStreaming,
            0x08 => FrameKind::StopStreaming,
            0x09 => FrameKind::Rearm,
            0x81 => FrameKind::Sample,
            0x82 => FrameKind::DeviceInfo,
            0x83 => FrameKind::Ack,
            _ => return None,
        })
    }

    /// Which way frames of this kind travel.
    pub const fn direction(self) -> Direction {
        if self.code() & 0x80 == 0 {
            Direction::HostToGlove
        } else {
            Direction::GloveToHost
        }
    }

    /// The name used in docs and error messages.
    pub const fn name(self) -> &'static str {
        match self {
            FrameKind::Identify => "Identify",
            FrameKind::Actuate => "Actuate",
            FrameKind::Heartbeat => "Heartbeat",
            FrameKind::Stop => "Stop",
            FrameKind::SetWatchdog => "SetWatchdog",
            FrameKind::SetSampleRate => "SetSampleRate",
            FrameKind::StartStreaming => "StartStreaming",
            FrameKind::StopStreaming => "StopStreaming",
            FrameKind::Rearm => "Rearm",
            FrameKind::Sample => "Sample",
            FrameKind::DeviceInfo => "DeviceInfo",
            FrameKind::Ack => "Ack",
        }
    }
}

impl core::fmt::Display for FrameKind {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{} (0x{:02x})", self.name(), self.code())
    }
}

impl Frame {
    /// The frame's kind.
    pub const fn kind(&self) -> FrameKind {
        match self {
            Frame::Command(c) => c.body.kind(),
            Frame::Sample(_) => FrameKind::Sample,
            Frame::DeviceInfo(_) => FrameKind::DeviceInfo,
            Frame::Ack(_) => FrameKind::Ack,
        }
    }

    /// Which way the frame travels.
    pub const fn direction(&self) -> Direction {
        self.kind().direction()
    }
}

/// A host -> glove command with its sequence number.
///
/// The host numbers its commands from 1 up (wrapping past `u32::MAX` to 0
/// and on); the glove echoes the number of the last command it accepted in
/// [`Sample::ack_seq`] and answers with it in [`Ack::seq`] and
/// [`DeviceInfo::ack_seq`]. Every valid command, of any kind, feeds the
/// watchdog.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Command {
    /// The host's sequence number for this command.
    pub seq: u32,
    /// What the glove is asked to do.
    pub body: CommandBody,
}

/// What a [`Command`] asks for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CommandBody {
    /// Answer with a [`DeviceInfo`] frame.
    Identify,
    /// Set every muscle's pressure and every brake chamber at once.
    Actuate(Actuate),
    /// Feed the watchdog without changing any output.
    Heartbeat,
    /// Vent every muscle and release every brake now, and latch: the glove
    /// refuses every `Actuate` (Ack `Refused`) until a `Rearm`.
    Stop,
    /// Vent and release everything when no valid host frame arrives for this long.
    SetWatchdog {
        /// The timeout, in milliseconds (at least 1: the watchdog cannot be switched off).
        timeout_ms: NonZeroU16,
    },
    /// Sample every sensor at this rate.
    SetSampleRate {
        /// Samples per second; at most the glove's `max_sample_rate_hz`.
        rate_hz: NonZeroU32,
    },
    /// Send a sample frame at every sample period.
    StartStreaming,
    /// Stop sending samples (outputs and watchdog are unaffected).
    StopStreaming,
    /// Lift the latch of a `Stop`: `Actuate` is accepted again. Outputs stay
    /// vented until the next `Actuate`.
    Rearm,
}

impl CommandBody {
    /// The frame kind of this command.
    pub const fn kind(&self) -> FrameKind {
        match self {
            CommandBody::Identify => FrameKind::Identify,
            CommandBody::Actuate(_) => FrameKind::Actuate,
            CommandBody::Heartbeat => FrameKind::Heartbeat,
            CommandBody::Stop => FrameKind::Stop,
            CommandBody::SetWatchdog { .. } => FrameKind::SetWatchdog,
            CommandBody::SetSampleRate { .. } => FrameKind::SetSampleRate,
            CommandBody::StartStreaming => FrameKind::StartStreaming,
            CommandBody::StopStreaming => FrameKind::StopStreaming,
            CommandBody::Rearm => FrameKind::Rearm,
        }
    }
}

/// Pressure set-points for the pneumatic muscles and the brake chambers to engage.
///
/// `pressures[i]` is muscle channel `i`; the glove rejects an `Actuate`
/// whose count differs from its muscle count (an [`Ack`] with
/// [`AckResult::ChannelCount`]) and keeps its previous outputs.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Actuate {
    /// Brake chambers to engage (set) or release (clear).
    pub brakes: ChannelMask,
    /// Gauge pressure set-point per muscle channel.
    pub pressures: ArrayVec<Pressure, MAX_MUSCLE_CHANNELS>,
}

/// One sample of every sensor, glove -> host.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Sample {
    /// The glove's sample number: +1 per sample period, wrapping. A gap means
    /// lost samples (see [`SequenceTracker`](crate::SequenceTracker)).
    pub seq: u32,
    /// The glove's clock when the sensors were read, in microseconds since its power-up.
    pub device_time_us: u64,
    /// The sequence number of the last host command the glove accepted (0 before any).
    pub ack_seq: u32,
    /// Status bits.
    pub status: StatusFlags,
    /// Brake chambers engaged right now.
    pub brakes: ChannelMask,
    /// Angle channels whose sensor reports a fault (their counts are not to be used).
    pub angle_faults: ChannelMask,
    /// Raw angle-sensor counts per angle channel (converted to alpha by the glove description).
    pub angle_counts: ArrayVec<u16, MAX_ANGLE_CHANNELS>,
    /// Raw signed force-sensor readings per force channel, in device counts
    /// (converted to newtons by the glove description).
    pub force_counts: ArrayVec<i32, MAX_FORCE_CHANNELS>,
    /// Measured muscle pressure per pressure channel (empty when the glove has no pressure sensors).
    pub pressures: ArrayVec<Pressure, MAX_PRESSURE_CHANNELS>,
}

/// Who the glove is and what it has: the answer to [`CommandBody::Identify`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DeviceInfo {
    /// The sequence number of the `Identify` command answered.
    pub ack_seq: u32,
    /// The glove's unique id (serial number); profiles are bound to it.
    pub device_id: u64,
    /// Firmware version.
    pub firmware: FirmwareVersion,
    /// The protocol version the glove speaks (the same as every frame's first byte).
    pub protocol_version: u8,
    /// Channel counts of every kind.
    pub channels: ChannelCounts,
    /// The fastest sample rate the glove supports.
    pub max_sample_rate_hz: u32,
    /// The sample rate now configured.
    pub sample_rate_hz: u32,
    /// The watchdog timeout now configured (50 ms after power-up).
    pub watchdog_timeout_ms: NonZeroU16,
    /// The highest pressure set-point the glove accepts.
    pub max_pressure: Pressure,
    /// Model name, UTF-8, e.g. `"exoglove-sim"`.
    pub model: ArrayString<MAX_MODEL_LEN>,
}

/// The glove's answer to a command: accepted, or why not.
///
/// Sent for every `Stop`, `SetWatchdog`, `SetSampleRate`, `StartStreaming`
/// and `StopStreaming`, and for every rejected command of any kind.
/// Accepted `Actuate` and `Heartbeat` commands (the 1 kHz traffic) are
/// acknowledged only through [`Sample::ack_seq`]; `Identify` through [`DeviceInfo`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Ack {
    /// The sequence number of the command answered.
    pub seq: u32,
    /// The kind of the command answered (always a host -> glove kind).
    pub command: CommandKind,
    /// The outcome.
    pub result: AckResult,
}

/// A host -> glove frame kind (the subset of [`FrameKind`] that [`Ack::command`] can name).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct CommandKind(FrameKind);

impl CommandKind {
    /// `kind` if it is a host -> glove kind.
    pub const fn new(kind: FrameKind) -> Option<CommandKind> {
        match kind.direction() {
            Direction::HostToGlove => Some(CommandKind(kind)),
            Direction::GloveToHost => None,
        }
    }

    /// The frame kind.
    pub const fn kind(self) -> FrameKind {
        self.0
    }
}

impl From<&CommandBody> for CommandKind {
    fn from(body: &CommandBody) -> CommandKind {
        CommandKind(body.kind())
    }
}

/// The outcome of a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AckResult {
    /// `0`: done.
    Accepted,
    /// `1`: a value is outside what this glove supports (e.g. a rate above its maximum,
    /// a pressure above `max_pressure`).
    OutOfRange,
    /// `2`: the channel count differs from the glove's (e.g. an `Actuate` with the wrong
    /// number of pressures, or a brake bit beyond its chambers).
    ChannelCount,
    /// `3`: the glove does not implement this command.
    Unsupported,
    /// `4`: not now (e.g. `Actuate` while a fault latches the outputs off).
    Refused,
}

impl AckResult {
    /// The wire code.
    pub const fn code(self) -> u8 {
        match self {
            AckResult::Accepted => 0,
            AckResult::OutOfRange => 1,
            AckResult::ChannelCount => 2,
            AckResult::Unsupported => 3,
            AckResult::Refused => 4,
        }
    }

    /// The result with this wire code, if any.
    pub const fn from_code(code: u8) -> Option<AckResult> {
        Some(match code {
            0 => AckResult::Accepted,
            1 => AckResult::OutOfRange,
            2 => AckResult::ChannelCount,
            3 => AckResult::Unsupported,
            4 => AckResult::Refused,
            _ => return None,
        })
    }
}

/// Numbers the host's commands: 1, 2, 3, ..., skipping 0 on wrapping, so an
/// `ack_seq` of 0 always means "no command yet".
///
/// ```
/// use exoglove_protocol::{CommandBody, CommandSequencer, Frame};
/// let mut cmds = CommandSequencer::new();
/// let Frame::Command(c) = cmds.command(CommandBody::Identify) else { unreachable!() };
/// assert_eq!(c.seq, 1);
/// assert_eq!(cmds.last(), 1);
/// ```
#[derive(Debug, Clone, Default)]
pub struct CommandSequencer {
    pub(crate) last: u32,
}

impl CommandSequencer {
    /// A sequencer whose first command is number 1.
    pub const fn new() -> CommandSequencer {
        CommandSequencer { last: 0 }
    }

    /// The next command frame with `body`.
    pub fn command(&mut self, body: CommandBody) -> Frame {
        self.last = match self.last.wrapping_add(1) {
            0 => 1,
            n => n,
        };
        Frame::Command(Command {
            seq: self.last,
            body,
        })
    }

    /// The number of the last command made (0 before any).
    pub const fn last(&self) -> u32 {
        self.last
    }
}
