//! The hardware the firmware core drives, as traits a board implements.
//!
//! Each trait is one kind of part, addressed by channel number (the
//! channel numbers of `docs/protocol.md` and of the glove description). A
//! board implements them over its HAL's `embedded-hal` 1.0 types, usually
//! with the adapters of this crate ([`crate::outputs`], [`crate::as5600`],
//! [`crate::adc`]); the simulator implements them over its physics.
//!
//! Every method reports a failed part as [`Fault`]; the core reacts (a
//! sensor fault is flagged in the samples, an output fault vents everything
//! and latches, see [`crate::Firmware`]).

use exoglove_protocol::{ChannelMask, Pressure};

/// A part that did not answer or answered nonsense (bus error, magnet out
/// of range, ADC at a rail, a driver fault pin).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fault;

/// The angle sensors of the linkages, one per angle channel.
pub trait AngleSensors {
    /// Called once before the channels of one sample are read, with the
    /// device time the sample is for (a board may start its conversions
    /// here; the simulator computes the hand at that time).
    fn begin_sample(&mut self, t_us: u64) {
        let _ = t_us;
    }

    /// The raw count of angle channel `channel`.
    ///
    /// # Errors
    /// [`Fault`] when the sensor failed; the count is then not used.
    fn read_angle(&mut self, channel: usize) -> Result<u16, Fault>;
}

/// The tendon force sensors, one per force channel, in signed device counts.
pub trait ForceSensors {
    /// The raw reading of force channel `channel`.
    ///
    /// # Errors
    /// [`Fault`] when the sensor failed.
    fn read_force(&mut self, channel: usize) -> Result<i32, Fault>;
}

/// The muscle pressure sensors, one per pressure channel (a glove without
/// them announces 0 pressure channels and is never asked).
pub trait PressureSensors {
    /// The measured gauge pressure of pressure channel `channel`.
    ///
    /// # Errors
    /// [`Fault`] when the sensor failed.
    fn read_pressure(&mut self, channel: usize) -> Result<Pressure, Fault>;
}

/// The pressure valves, one set-point per muscle channel.
pub trait Valves {
    /// Drives muscle channel `channel` towards `pressure` (zero: vent). The
    /// core never passes a pressure above the configured limit.
    ///
    /// # Errors
    /// [`Fault`] when the valve driver failed.
    fn set_pressure(&mut self, channel: usize, pressure: Pressure) -> Result<(), Fault>;
}

/// The brake chambers, as one mask (bit i = chamber i engaged).
pub trait Brakes {
    /// Engages the chambers in `engaged` and releases every other one. The
    /// core never passes a bit at or above the brake count.
    ///
    /// # Errors
    /// [`Fault`] when a brake driver failed.
    fn set_brakes(&mut self, engaged: ChannelMask) -> Result<(), Fault>;
}

/// Every part the core needs: a board implements the five traits.
pub trait Hardware: AngleSensors + ForceSensors + PressureSensors + Valves + Brakes {}

impl<T: AngleSensors + ForceSensors + PressureSensors + Valves + Brakes> Hardware for T {}

/// A monotonic microsecond clock since power-up (a hardware timer; it
/// must not go backwards).
pub trait Clock {
    /// Microseconds since power-up.
    fn now_us(&mut self) -> u64;
}

/// The byte line to the host (UART, USB CDC): non-blocking both ways.
pub trait Transport {
    /// Copies the bytes received so far (at most `buf.len()`) into `buf`
    /// and returns how many; 0 when none are waiting.
    fn read(&mut self, buf: &mut [u8]) -> usize;

    /// Queues `bytes` for sending and returns how many were taken; a line
    /// that cannot take a whole frame drops the rest of it (the host sees a
    /// corrupt frame, then the sample numbers' gap).
    fn write(&mut self, bytes: &[u8]) -> usize;
}

/// The board parts as five separate values, each implementing its trait:
/// the usual way to assemble a [`Hardware`] from this crate's adapters.
#[derive(Debug)]
pub struct Parts<A, F, P, V, B> {
    /// Angle sensors.
    pub angles: A,
    /// Force sensors.
    pub forces: F,
    /// Pressure sensors ([`NoSensors`] when the glove has none).
    pub pressures: P,
    /// Valves.
    pub valves: V,
    /// Brakes.
    pub brakes: B,
}

impl<A: AngleSensors, F, P, V, B> AngleSensors for Parts<A, F, P, V, B> {
    fn begin_sample(&mut self, t_us: u64) {
        self.angles.begin_sample(t_us);
    }
    fn read_angle(&mut self, channel: usize) -> Result<u16, Fault> {
        self.angles.read_angle(channel)
    }
}

impl<A, F: ForceSensors, P, V, B> ForceSensors for Parts<A, F, P, V, B> {
    fn read_force(&mut self, channel: usize) -> Result<i32, Fault> {
        self.forces.read_force(channel)
    }
}

impl<A, F, P: PressureSensors, V, B> PressureSensors for Parts<A, F, P, V, B> {
    fn read_pressure(&mut self, channel: usize) -> Result<Pressure, Fault> {
        self.pressures.read_pressure(channel)
    }
}

impl<A, F, P, V: Valves, B> Valves for Parts<A, F, P, V, B> {
    fn set_pressure(&mut self, channel: usize, pressure: Pressure) -> Result<(), Fault> {
        self.valves.set_pressure(channel, pressure)
    }
}

impl<A, F, P, V, B: Brakes> Brakes for Parts<A, F, P, V, B> {
    fn set_brakes(&mut self, engaged: ChannelMask) -> Result<(), Fault> {
        self.brakes.set_brakes(engaged)
    }
}

/// No sensors of a kind: every read is a [`Fault`] (a glove announces 0
/// channels of that kind, so the core never reads them).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoSensors;

impl PressureSensors for NoSensors {
    fn read_pressure(&mut self, _channel: usize) -> Result<Pressure, Fault> {
        Err(Fault)
    }
}

impl ForceSensors for NoSensors {
    fn read_force(&mut self, _channel: usize) -> Result<i32, Fault> {
        Err(Fault)
    }
}

/// An array of single-channel angle sensors is a bank: channel i is element i.
pub trait AngleSensor {
    /// The raw count.
    ///
    /// # Errors
    /// [`Fault`] when the sensor failed.
    fn read_counts(&mut self) -> Result<u16, Fault>;
}

impl<S: AngleSensor, const N: usize> AngleSensors for [S; N] {
    fn read_angle(&mut self, channel: usize) -> Result<u16, Fault> {
        self.get_mut(channel).ok_or(Fault)?.read_counts()
    }
}

/// An array of single-channel force sensors is a bank: channel i is element i.
pub trait ForceSensor {
    /// The raw signed reading.
    ///
    /// # Errors
    /// [`Fault`] when the sensor failed.
    fn read_counts(&mut self) -> Result<i32, Fault>;
}

impl<S: ForceSensor, const N: usize> ForceSensors for [S; N] {
    fn read_force(&mut self, channel: usize) -> Result<i32, Fault> {
        self.get_mut(channel).ok_or(Fault)?.read_counts()
    }
}
