//! One muscle channel's force controller: set-point limit and slew, PI on
//! the measured force with anti-windup, and the muscle model's inverse as
//! feed-forward, giving a pressure that never exceeds the channel's limit.
//!
//! The controller works in newtons (a two-degree-of-freedom, model-following
//! PI): the command force is `u = r + kp e + I`, with `r` the slewed
//! set-point fed forward, `e = m - measured` the error against `m`, the force
//! the muscle should show by now (`r` through a first-order lag of the
//! muscle's pressure time constant `plant_tau_us`), and `I' = ki e`. The
//! pressure is the Chou-Hannaford inverse of `u` at the operating
//! contraction; at a fixed contraction that inverse is linear, so this is a PI
//! in pressure units with exact feed-forward.
//!
//! Why model-following: on the plant "pressure lag `1/(tau s + 1)` times an
//! unknown gain `rho`" (the real muscle against the model), `kp = 1` and
//! `ki = 1/tau` give the closed loop `F = rho r / (tau s + rho)`: first order,
//! steady-state exact, and **without overshoot for any `rho`**, so a step to
//! the force limit does not carry the force past it. (A plain PI on `r -
//! measured` winds its integral up during the lag and overshoots.)
//!
//! `u` is held in `[0, u_max]`, `u_max` being the smaller of the model force
//! at the pressure limit and `command_headroom` times the force limit (so a
//! dead sensor reading zero cannot drive the muscle to full pressure); when it saturates, the integral is wound back by the excess
//! (back-calculation), so it never winds up. A zero set-point vents the
//! muscle and clears the integral.

use crate::error::{ForceError, finite};
use crate::pam::Pam;
use crate::settings::ControllerSettings;

/// How long (time constant, s) the integral outlives a zero set-point: a
/// flicker of a few milliseconds keeps it, a released contact forgets it.
pub const INTEGRAL_HOLD_S: f64 = 0.1;

/// What one controller step produced.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ChannelOutput {
    /// The limited, slewed force set-point, N.
    pub setpoint_n: f64,
    /// The force commanded to the muscle model (set-point plus PI), N.
    pub command_n: f64,
    /// The pressure set-point, kPa, in `[0, max_pressure_kpa]`.
    pub pressure_kpa: f64,
    /// The target exceeded the channel's force limit and was cut to it.
    pub force_limited: bool,
    /// The command hit 0 or the pressure limit (anti-windup active).
    pub saturated: bool,
}

/// The force controller of one muscle channel.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceChannel {
    pam: Pam,
    contraction: f64,
    max_force_n: f64,
    max_pressure_kpa: f64,
    max_command_n: f64,
    kp: f64,
    ki_per_s: f64,
    slew_n_per_s: f64,
    sensor_range_n: f64,
    plant_tau_s: f64,
    setpoint_n: f64,
    expected_n: f64,
    integral_n: f64,
}

impl ForceChannel {
    /// A controller for muscle `pam` held at `contraction`, with force limit
    /// `max_force_n` and pressure limit `max_pressure_kpa`.
    pub fn new(
        pam: Pam,
        contraction: f64,
        max_force_n: f64,
        max_pressure_kpa: f64,
        settings: &ControllerSettings,
    ) -> Result<ForceChannel, ForceError> {
        settings.validate()?;
        let loc = format!("muscle {}", pam.name());
        if !(max_force_n.is_finite() && max_force_n > 0.0) {
            return Err(crate::error::invalid(
                loc,
                "max_force_n",
                max_force_n,
                "must be > 0",
            ));
        }
        if !(max_pressure_kpa.is_finite() && max_pressure_kpa > 0.0) {
            return Err(crate::error::invalid(
                loc,
                "max_pressure_kpa",
                max_pressure_kpa,
                "must be > 0",
            ));
        }
        let max_command_n = pam
            .force_n(max_pressure_kpa, contraction)?
            .min(settings.command_headroom * max_force_n);
        if max_command_n <= 0.0 {
            return Err(crate::error::invalid(
                loc,
                "operating_contraction",
                contraction,
                "leaves the muscle no force",
            ));
        }
        Ok(ForceChannel {
            pam,
            contraction,
            max_force_n,
            max_pressure_kpa,
            max_command_n,
            kp: settings.kp,
            ki_per_s: settings.ki_per_s,
            slew_n_per_s: settings.slew_n_per_s,
            sensor_range_n: settings.sensor_range_n,
            plant_tau_s: settings.plant_tau_us as f64 * 1e-6,
            setpoint_n: 0.0,
            expected_n: 0.0,
            integral_n: 0.0,
        })
    }

    /// The muscle model.
    pub fn pam(&self) -> &Pam {
        &self.pam
    }

    /// The force limit, N.
    pub fn max_force_n(&self) -> f64 {
        self.max_force_n
    }

    /// The pressure limit, kPa.
    pub fn max_pressure_kpa(&self) -> f64 {
        self.max_pressure_kpa
    }

    /// The largest force the controller commands (model force), N.
    pub fn max_command_n(&self) -> f64 {
        self.max_command_n
    }

    /// The current (slewed) set-point, N.
    pub fn setpoint_n(&self) -> f64 {
        self.setpoint_n
    }

    /// Forgets the set-point and the integral (after a vent, a fault, a stale stream).
    pub fn reset(&mut self) {
        self.setpoint_n = 0.0;
        self.expected_n = 0.0;
        self.integral_n = 0.0;
    }

    /// One step: the wanted force `target_n` (>= 0), the measured force
    /// `measured_n`, and `dt_s` since the last step (>= 0).
    ///
    /// Errors (and changes nothing) on a non-finite or negative target, a
    /// non-finite or implausible measurement, or a bad `dt_s`.
    pub fn step(
        &mut self,
        target_n: f64,
        measured_n: f64,
        dt_s: f64,
    ) -> Result<ChannelOutput, ForceError> {
        let loc = self.pam.name();
        let target = finite(loc, "force target", target_n)?;
        let measured = finite(loc, "measured force", measured_n)?;
        let dt = finite(loc, "time step", dt_s)?;
        for (quantity, value, min, max) in [
            ("force target", target, 0.0, f64::INFINITY),
            (
                "measured force",
                measured,
                -self.sensor_range_n,
                self.sensor_range_n,
            ),
            ("time step", dt, 0.0, f64::INFINITY),
        ] {
            if !(min..=max).contains(&value) {
                return Err(ForceError::OutOfRange {
                    location: loc.to_owned(),
                    quantity,
                    value,
                    min,
                    max,
                });
            }
        }
        let force_limited = target > self.max_force_n;
        let goal = target.min(self.max_force_n);
        let max_step = self.slew_n_per_s * dt;
        self.setpoint_n += (goal - self.setpoint_n).clamp(-max_step, max_step);
        // Rounding must never leave the set-point outside [0, limit].
        self.setpoint_n = self.setpoint_n.clamp(0.0, self.max_force_n);
        // The force the muscle should show by now: the set-point through the pressure lag.
        let lag = if self.plant_tau_s > 0.0 {
            1.0 - (-dt / self.plant_tau_s).exp()
        } else {
            1.0
        };
        if self.setpoint_n <= 0.0 {
            // No force wanted: command none. The integral (what the muscle
            // model gets wrong at this contact) fades instead of being
            // cleared, so a set-point that flickers through zero on a light
            // contact keeps it, while a released contact forgets it within
            // a few INTEGRAL_HOLD_S. A vent, a fault or a stale stream
            // clears it at once (`reset`).
            self.integral_n *= (-dt / INTEGRAL_HOLD_S).exp();
            self.expected_n -= self.expected_n * lag;
            return Ok(ChannelOutput {
                force_limited,
                ..ChannelOutput::default()
            });
        }
        self.expected_n += (self.setpoint_n - self.expected_n) * lag;
        let e = self.expected_n - measured;
        self.integral_n += self.ki_per_s * e * dt;
        self.integral_n = self
            .integral_n
            .clamp(-self.max_command_n, self.max_command_n);
        let mut u = self.setpoint_n + self.kp * e + self.integral_n;
        let mut saturated = false;
        if u > self.max_command_n {
            self.integral_n -= u - self.max_command_n;
            u = self.max_command_n;
            saturated = true;
        } else if u < 0.0 {
            self.integral_n -= u;
            u = 0.0;
            saturated = true;
        }
        let pressure = self
            .pam
            .pressure_kpa_for_force(u, self.contraction)?
            .min(self.max_pressure_kpa);
        Ok(ChannelOutput {
            setpoint_n: self.setpoint_n,
            command_n: u,
            pressure_kpa: pressure,
            force_limited,
            saturated,
        })
    }
}
