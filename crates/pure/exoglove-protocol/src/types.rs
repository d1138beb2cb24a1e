//! Value types carried inside frames: pressures, channel masks, status flags,
//! channel counts and firmware versions.

use crate::error::ValueError;
use crate::limits::{
    MAX_ANGLE_CHANNELS, MAX_BRAKE_CHANNELS, MAX_FORCE_CHANNELS, MAX_MUSCLE_CHANNELS,
    MAX_PRESSURE_CHANNELS,
};

/// A gauge pressure (above atmosphere) on the wire: an unsigned 16-bit
/// fixed-point number of 0.1 kPa steps, so 0 ..= 6553.5 kPa.
///
/// Pneumatic artificial muscles run at a few hundred kPa; 0.1 kPa is finer
/// than any proportional valve resolves. Every `u16` is a valid pressure, so
/// a decoded frame never holds an invalid one.
///
/// ```
/// use exoglove_protocol::Pressure;
/// let p = Pressure::from_kpa(250.04)?;
/// assert_eq!(p.deci_kpa(), 2500);
/// assert!((p.kpa() - 250.0).abs() < 1e-12);
/// assert!(Pressure::from_kpa(-1.0).is_err());
/// # Ok::<(), exoglove_protocol::ValueError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Pressure(u16);

impl Pressure {
    /// No pressure: the muscle is vented.
    pub const ZERO: Pressure = Pressure(0);
    /// The largest pressure the wire can carry.
    pub const MAX: Pressure = Pressure(u16::MAX);
    /// One step of the fixed-point representation, in kPa.
    pub const STEP_KPA: f64 = 0.1;

    /// The pressure of `deci_kpa` steps of 0.1 kPa (the wire value).
    pub const fn from_deci_kpa(deci_kpa: u16) -> Pressure {
        Pressure(deci_kpa)
    }

    /// The nearest wire pressure to `kpa`, rounding to the 0.1 kPa step.
    ///
    /// # Errors
    /// [`ValueError::PressureOutOfRange`] when `kpa` is not finite, negative,
    /// or above [`Pressure::MAX`] (6553.5 kPa). Never clamps.
    pub fn from_kpa(kpa: f64) -> Result<Pressure, ValueError> {
        let steps = round_half_away(kpa / Self::STEP_KPA);
        if !steps.is_finite() || steps < 0.0 || steps > f64::from(u16::MAX) {
            return Err(ValueError::PressureOutOfRange {
                kpa,
                max_kpa: Self::MAX.kpa(),
            });
        }
        // In range by the check above, so the cast neither truncates nor wraps.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let steps = steps as u16;
        Ok(Pressure(steps))
    }

    /// The wire value: steps of 0.1 kPa.
    pub const fn deci_kpa(self) -> u16 {
        self.0
    }

    /// The pressure in kPa.
    pub fn kpa(self) -> f64 {
        f64::from(self.0) * Self::STEP_KPA
    }
}

/// `x` rounded to the nearest integer, halves away from zero, as
/// `f64::round` does (which `core` lacks); non-finite values pass through.
pub(crate) fn round_half_away(x: f64) -> f64 {
    if !x.is_finite() || x.abs() >= 4_503_599_627_370_496.0 {
        // Beyond 2^52 every f64 is already an integer.
        return x;
    }
    // |x| < 2^52: the cast is exact in both directions.
    #[allow(clippy::cast_possible_truncation)]
    let t = x as i64;
    #[allow(clippy::cast_precision_loss)]
    let t = t as f64;
    let frac = x - t;
    if frac >= 0.5 {
        t + 1.0
    } else if frac <= -0.5 {
        t - 1.0
    } else {
        t
    }
}

/// A set of channels as a 32-bit mask: bit `i` is channel `i`.
///
/// Used for the brake chambers (engaged = set) and for per-channel sensor
/// faults. Channels are numbered from 0; at most [`MAX_BRAKE_CHANNELS`] (32).
///
/// ```
/// use exoglove_protocol::ChannelMask;
/// let m = ChannelMask::from_channels([0, 3])?;
/// assert!(m.contains(3) && !m.contains(1));
/// assert_eq!(m.bits(), 0b1001);
/// assert_eq!(m.iter().collect::<Vec<_>>(), vec![0, 3]);
/// assert!(ChannelMask::from_channels([32]).is_err());
/// # Ok::<(), exoglove_protocol::ValueError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct ChannelMask(u32);

impl ChannelMask {
    /// No channel.
    pub const EMPTY: ChannelMask = ChannelMask(0);

    /// The mask with exactly these bits (the wire value).
    pub const fn from_bits(bits: u32) -> ChannelMask {
        ChannelMask(bits)
    }

    /// The mask holding the given channels.
    ///
    /// # Errors
    /// [`ValueError::ChannelOutOfRange`] for a channel `>= 32`.
    pub fn from_channels(
        channels: impl IntoIterator<Item = usize>,
    ) -> Result<ChannelMask, ValueError> {
        let mut m = ChannelMask::EMPTY;
        for ch in channels {
            m = m.with(ch)?;
        }
        Ok(m)
    }

    /// This mask with `channel` added.
    ///
    /// # Errors
    /// [`ValueError::ChannelOutOfRange`] for a channel `>= 32`.
    pub fn with(self, channel: usize) -> Result<ChannelMask, ValueError> {
        if channel >= MAX_BRAKE_CHANNELS {
            return Err(ValueError::ChannelOutOfRange {
                channel,
                max: MAX_BRAKE_CHANNELS,
            });
        }
        Ok(ChannelMask(self.0 | (1u32 << channel)))
    }

    /// The wire value.
    pub const fn bits(self) -> u32 {
        self.0
    }

    /// Whether `channel` is in the set (channels `>= 32` never are).
    pub const fn contains(self, channel: usize) -> bool {
        channel < MAX_BRAKE_CHANNELS && self.0 & (1u32 << channel) != 0
    }

    /// Whether no channel is set.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// How many channels are set.
    pub const fn count(self) -> u32 {
        self.0.count_ones()
    }

    /// The set channels, ascending.
    pub fn iter(self) -> impl Iterator<Item = usize> {
        (0..MAX_BRAKE_CHANNELS).filter(move |&ch| self.contains(ch))
    }
}

bitflags::bitflags! {
    /// The glove's status bits, sent in every [`Sample`](crate::Sample).
    ///
    /// Unknown bits are kept (`from_bits_retain`), so a host built for an
    /// older firmware still round-trips a newer firmware's flags. Brake state
    /// is per chamber in [`Sample::brakes`](crate::Sample::brakes), sensor
    /// faults per angle channel in [`Sample::angle_faults`](crate::Sample::angle_faults).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
    pub struct StatusFlags: u16 {
        /// The glove is streaming samples (between `StartStreaming` and `StopStreaming`).
        const STREAMING = 1 << 0;
        /// The watchdog fired: no valid host frame for the watchdog timeout while
        /// outputs were active. All muscles were vented and all brakes released.
        /// Latched until the next `Actuate` command.
        const WATCHDOG_TRIPPED = 1 << 1;
        /// Every muscle is vented and every brake released (after power-up, `Stop`
        /// or a watchdog trip), until an `Actuate` command sets outputs again.
        const VENTED = 1 << 2;
        /// At least one angle sensor reports a fault; which ones is in `angle_faults`.
        const ANGLE_SENSOR_FAULT = 1 << 3;
        /// At least one force sensor reports a fault; its readings must not close a loop.
        const FORCE_SENSOR_FAULT = 1 << 4;
        /// At least one pressure sensor reports a fault.
        const PRESSURE_SENSOR_FAULT = 1 << 5;
        /// The glove's own pressure limit cut a muscle's pressure.
        const OVERPRESSURE = 1 << 6;
        /// The most recent command was rejected; the glove answers every rejected
        /// command with an `Ack` naming the reason. Cleared by the next accepted command.
        const COMMAND_REJECTED = 1 << 7;
        /// The glove could not send every sample at the configured rate and skipped
        /// some; the skipped sequence numbers show as a gap on the host.
        const OVERRUN = 1 << 8;
        /// A `Stop` latched the glove: every output is vented and every
        /// `Actuate` is refused (Ack `Refused`) until the host sends `Rearm`.
        /// Set by every `Stop`, whoever sent it, so a host sees a Stop it did
        /// not send.
        const STOP_LATCHED = 1 << 9;
    }
}

/// Channel counts a glove announces in its [`DeviceInfo`](crate::DeviceInfo).
///
/// Each count is bounded by the wire's maximum for that kind, so a glove
/// that announces counts can also send them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct ChannelCounts {
    angle: u8,
    muscle: u8,
    brake: u8,
    force: u8,
    pressure: u8,
}

impl ChannelCounts {
    /// Counts of angle sensors, pneumatic muscles, brake chambers, force
    /// sensors and muscle-pressure sensors.
    ///
    /// # Errors
    /// [`ValueError::TooManyChannels`] naming the first count above its maximum.
    pub fn new(
        angle: usize,
        muscle: usize,
        brake: usize,
        force: usize,
        pressure: usize,
    ) -> Result<ChannelCounts, ValueError> {
        Ok(ChannelCounts {
            angle: bounded("angle", angle, MAX_ANGLE_CHANNELS)?,
            muscle: bounded("muscle", muscle, MAX_MUSCLE_CHANNELS)?,
            brake: bounded("brake", brake, MAX_BRAKE_CHANNELS)?,
            force: bounded("force", force, MAX_FORCE_CHANNELS)?,
            pressure: bounded("pressure", pressure, MAX_PRESSURE_CHANNELS)?,
        })
    }

    /// Angle-sensor channels (raw counts in every sample).
    pub const fn angle(&self) -> usize {
        self.angle as usize
    }
    /// Pneumatic-muscle channels (pressure set-points in `Actuate`).
    pub const fn muscle(&self) -> usize {
        self.muscle as usize
    }
    /// Brake chambers (bits of the brake mask).
    pub const fn brake(&self) -> usize {
        self.brake as usize
    }
    /// Force-sensor channels.
    pub const fn force(&self) -> usize {
        self.force as usize
    }
    /// Muscle-pressure sensor channels (0 when the glove measures none).
    pub const fn pressure(&self) -> usize {
        self.pressure as usize
    }
}

fn bounded(kind: &'static str, count: usize, max: usize) -> Result<u8, ValueError> {
    if count > max {
        return Err(ValueError::TooManyChannels { kind, count, max });
    }
    u8::try_from(count).map_err(|_| ValueError::TooManyChannels { kind, count, max })
}

/// A firmware version, `major.minor.patch`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct FirmwareVersion {
    /// Major version.
    pub major: u8,
    /// Minor version.
    pub minor: u8,
    /// Patch level.
    pub patch: u16,
}

impl core::fmt::Display for FirmwareVersion {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}.{}.{}", self.major, self.minor, self.patch)
    }
}
