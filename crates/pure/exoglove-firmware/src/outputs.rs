//! Valves and brakes over `embedded-hal` 1.0 outputs: a proportional valve
//! per muscle driven by PWM duty ([`SetDutyCycle`]), a brake chamber per
//! solenoid valve on a digital pin ([`OutputPin`]).

use embedded_hal::digital::OutputPin;
use embedded_hal::pwm::SetDutyCycle;
use exoglove_protocol::{ChannelMask, Pressure};

use crate::hal::{Brakes, Fault, Valves};

/// Proportional valves on PWM channels: duty is linear in the set-point,
/// 0 % (vent) at zero pressure and 100 % at `full_scale`.
#[derive(Debug)]
pub struct DutyValves<P, const N: usize> {
    pwm: [P; N],
    full_scale: Pressure,
}

impl<P: SetDutyCycle, const N: usize> DutyValves<P, N> {
    /// Valves on `pwm` (channel i is element i) reaching `full_scale` at 100 % duty.
    pub fn new(pwm: [P; N], full_scale: Pressure) -> DutyValves<P, N> {
        DutyValves { pwm, full_scale }
    }

    /// Gives the PWM channels back.
    pub fn release(self) -> [P; N] {
        self.pwm
    }
}

impl<P: SetDutyCycle, const N: usize> Valves for DutyValves<P, N> {
    /// # Errors
    /// [`Fault`] for a channel the board does not have, a pressure above
    /// `full_scale` (never clamped) or a PWM error.
    fn set_pressure(&mut self, channel: usize, pressure: Pressure) -> Result<(), Fault> {
        let pwm = self.pwm.get_mut(channel).ok_or(Fault)?;
        if pressure > self.full_scale {
            return Err(Fault);
        }
        let full = u32::from(self.full_scale.deci_kpa());
        if full == 0 {
            return pwm.set_duty_cycle_fully_off().map_err(|_| Fault);
        }
        let max = u32::from(pwm.max_duty_cycle());
        // pressure <= full_scale, so duty <= max <= u16::MAX.
        let duty = u16::try_from(u32::from(pressure.deci_kpa()) * max / full).map_err(|_| Fault)?;
        pwm.set_duty_cycle(duty).map_err(|_| Fault)
    }
}

/// Brake chambers on digital pins, high = engaged (a board with inverted
/// drivers wraps its pins).
#[derive(Debug)]
pub struct PinBrakes<P, const N: usize> {
    pins: [P; N],
}

impl<P: OutputPin, const N: usize> PinBrakes<P, N> {
    /// Brakes on `pins` (chamber i is element i).
    pub fn new(pins: [P; N]) -> PinBrakes<P, N> {
        PinBrakes { pins }
    }

    /// Gives the pins back.
    pub fn release(self) -> [P; N] {
        self.pins
    }
}

impl<P: OutputPin, const N: usize> Brakes for PinBrakes<P, N> {
    /// Sets every pin, releases first then engages, so that a failing pin
    /// never leaves a chamber engaged that should not be; the first error
    /// is reported after every pin was tried.
    fn set_brakes(&mut self, engaged: ChannelMask) -> Result<(), Fault> {
        if engaged.iter().any(|ch| ch >= N) {
            return Err(Fault);
        }
        let mut result = Ok(());
        for (i, pin) in self.pins.iter_mut().enumerate() {
            if !engaged.contains(i) && pin.set_low().is_err() {
                result = Err(Fault);
            }
        }
        for (i, pin) in self.pins.iter_mut().enumerate() {
            if engaged.contains(i) && pin.set_high().is_err() {
                result = Err(Fault);
            }
        }
        result
    }
}
