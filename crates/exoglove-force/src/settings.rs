//! Settings of the force loop: controller gains and timing, muscle
//! parameters and per-channel limits, with defaults, optionally from TOML.
//!
//! ```toml
//! [controller]
//! kp = 1.0                  # proportional gain, N of command per N of error
//! ki_per_s = 33.3           # integral gain, 1/s (kp / plant_tau: no overshoot)
//! plant_tau_us = 30000      # the muscles' pressure time constant (reference model)
//! slew_n_per_s = 150.0      # largest change of a force set-point, N/s
//! period_us = 1000          # command period (1 kHz)
//! stale_after_us = 20000    # no sample for this long: command zero force
//! velocity_cutoff_hz = 10.0 # low-pass on joint rates (contact damping)
//! brake_release_gap_mm = 0.5
//! sensor_range_n = 200.0    # |force reading| above this is garbage
//! command_headroom = 1.5    # the PI may command at most 1.5 x the force limit (model force)
//!
//! [muscle]                  # every muscle, unless overridden per joint
//! resting_length_mm = 120.0
//! braid_angle_deg = 25.0
//! diameter_mm = 6.0
//! operating_contraction = 0.05
//! max_force_n = 15.0
//! # max_pressure_kpa = 300.0   # optional; the glove description's limit always applies
//!
//! [joint."index.pip"]      # overrides, same keys as [muscle]
//! max_force_n = 10.0
//! ```

use crate::error::{ForceError, invalid};
use exoglove_core::Angle;
use serde::Deserialize;
use std::collections::BTreeMap;

/// Controller gains, timing and safety thresholds.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSettings {
    /// Proportional gain (N of force command per N of error).
    pub kp: f64,
    /// Integral gain, 1/s. With `kp = 1`, `ki = 1 / plant_tau` makes the
    /// closed loop first order without overshoot (see [`crate::controller`]).
    pub ki_per_s: f64,
    /// Time constant of the muscles' pressure response, microseconds: the
    /// reference model the error is taken against (0: none, a plain PI).
    pub plant_tau_us: u64,
    /// Largest rate of change of a force set-point, N/s.
    pub slew_n_per_s: f64,
    /// Command period, microseconds (1000: 1 kHz).
    pub period_us: u64,
    /// The sensor stream is stale after this long without a sample; the loop
    /// then commands zero force and releases the brakes. Must be below the
    /// glove's watchdog (50 ms by default) so the host acts first.
    pub stale_after_us: u64,
    /// Cut-off of the first-order low-pass on joint rates, Hz.
    pub velocity_cutoff_hz: f64,
    /// A brake engaged on contact releases only once the phalanx is this far
    /// clear of every object, mm (hysteresis against sensor noise).
    pub brake_release_gap_mm: f64,
    /// A force reading outside `[-sensor_range_n, sensor_range_n]` is garbage.
    pub sensor_range_n: f64,
    /// The controller may command at most this multiple of a channel's force
    /// limit (as model force): room to correct a muscle weaker than its model,
    /// and a bound on what a dead sensor (reading zero while the integral
    /// grows) can make the muscle pull. At least 1.
    pub command_headroom: f64,
}

impl Default for ControllerSettings {
    fn default() -> Self {
        ControllerSettings {
            kp: 1.0,
            ki_per_s: 1e6 / 30_000.0,
            plant_tau_us: 30_000,
            slew_n_per_s: 150.0,
            period_us: 1000,
            stale_after_us: 20_000,
            velocity_cutoff_hz: 10.0,
            brake_release_gap_mm: 0.5,
            sensor_range_n: 200.0,
            command_headroom: 1.5,
        }
    }
}

/// One muscle's model parameters and limits.
///
/// todo(issue 6): issue 6 wants these in the glove description
/// (`config/glove.toml`, `[muscle_defaults]`); they live here until the
/// exoglove-glove crate grows the fields.
#[derive(Debug, Clone, PartialEq)]
pub struct MuscleSettings {
    /// Resting length, mm.
    pub resting_length_mm: f64,
    /// Resting braid angle.
    pub braid_angle: Angle,
    /// Resting diameter, mm.
    pub diameter_mm: f64,
    /// Contraction ratio of the muscle while its brake holds it (isometric).
    pub operating_contraction: f64,
    /// Largest force set-point, N.
    pub max_force_n: f64,
    /// Extra pressure limit, kPa (the glove description's always applies).
    pub max_pressure_kpa: Option<f64>,
}

impl Default for MuscleSettings {
    /// A small McKibben muscle (6 mm, 25 deg braid, 120 mm): about 5 N per
    /// 25 kPa at 5 % contraction, so the default 15 N limit needs ~78 kPa.
    fn default() -> Self {
        MuscleSettings {
            resting_length_mm: 120.0,
            braid_angle: Angle::from_deg(25.0),
            diameter_mm: 6.0,
            operating_contraction: 0.05,
            max_force_n: 15.0,
            max_pressure_kpa: None,
        }
    }
}

/// Everything the force loop is tuned by.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ForceSettings {
    /// Gains, timing, thresholds.
    pub controller: ControllerSettings,
    /// The muscle of every joint without an override.
    pub muscle: MuscleSettings,
    /// Per-joint muscle overrides (`index.pip`).
    pub joints: BTreeMap<String, MuscleSettings>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct SettingsDto {
    #[serde(default)]
    controller: ControllerDto,
    #[serde(default)]
    muscle: MuscleDto,
    #[serde(default)]
    joint: BTreeMap<String, MuscleDto>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ControllerDto {
    kp: Option<f64>,
    ki_per_s: Option<f64>,
    plant_tau_us: Option<u64>,
    slew_n_per_s: Option<f64>,
    period_us: Option<u64>,
    stale_after_us: Option<u64>,
    velocity_cutoff_hz: Option<f64>,
    brake_release_gap_mm: Option<f64>,
    sensor_range_n: Option<f64>,
    command_headroom: Option<f64>,
}

#[derive(Debug, Deserialize, Default, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct MuscleDto {
    resting_length_mm: Option<f64>,
    braid_angle_deg: Option<f64>,
    diameter_mm: Option<f64>,
    operating_contraction: Option<f64>,
    max_force_n: Option<f64>,
    max_pressure_kpa: Option<f64>,
}

impl MuscleDto {
    fn over(self, base: &MuscleSettings) -> MuscleSettings {
        MuscleSettings {
            resting_length_mm: self.resting_length_mm.unwrap_or(base.resting_length_mm),
            braid_angle: self
                .braid_angle_deg
                .map_or(base.braid_angle, Angle::from_deg),
            diameter_mm: self.diameter_mm.unwrap_or(base.diameter_mm),
            operating_contraction: self
                .operating_contraction
                .unwrap_or(base.operating_contraction),
            max_force_n: self.max_force_n.unwrap_or(base.max_force_n),
            max_pressure_kpa: self.max_pressure_kpa.or(base.max_pressure_kpa),
        }
    }
}

impl ControllerSettings {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), ForceError> {
        let loc = "controller";
        for (field, v, nonneg) in [
            ("kp", self.kp, true),
            ("ki_per_s", self.ki_per_s, true),
            ("slew_n_per_s", self.slew_n_per_s, false),
            ("velocity_cutoff_hz", self.velocity_cutoff_hz, false),
            ("brake_release_gap_mm", self.brake_release_gap_mm, true),
            ("sensor_range_n", self.sensor_range_n, false),
        ] {
            let ok = v.is_finite() && if nonneg { v >= 0.0 } else { v > 0.0 };
            if !ok {
                return Err(invalid(
                    loc,
                    field,
                    v,
                    if nonneg {
                        "must be finite and >= 0"
                    } else {
                        "must be finite and > 0"
                    },
                ));
            }
        }
        if !(self.command_headroom.is_finite() && self.command_headroom >= 1.0) {
            return Err(invalid(
                loc,
                "command_headroom",
                self.command_headroom,
                "must be finite and >= 1",
            ));
        }
        if self.period_us == 0 {
            return Err(invalid(loc, "period_us", 0, "must be > 0"));
        }
        if self.stale_after_us < self.period_us {
            return Err(invalid(
                loc,
                "stale_after_us",
                self.stale_after_us,
                "must be at least one period",
            ));
        }
        Ok(())
    }
}

impl MuscleSettings {
    /// Checks every value (the muscle model checks its own parameters).
    pub fn validate(&self, location: &str) -> Result<(), ForceError> {
        if !(self.max_force_n.is_finite() && self.max_force_n > 0.0) {
            return Err(invalid(
                location,
                "max_force_n",
                self.max_force_n,
                "must be > 0",
            ));
        }
        if let Some(p) = self.max_pressure_kpa
            && !(p.is_finite() && p > 0.0)
        {
            return Err(invalid(location, "max_pressure_kpa", p, "must be > 0"));
        }
        if !(self.operating_contraction.is_finite() && self.operating_contraction >= 0.0) {
            return Err(invalid(
                location,
                "operating_contraction",
                self.operating_contraction,
                "must be >= 0",
            ));
        }
        let pam = crate::pam::Pam::new(
            location,
            self.resting_length_mm,
            self.braid_angle,
            self.diameter_mm,
        )?;
        if self.operating_contraction >= pam.max_contraction() {
            return Err(invalid(
                location,
                "operating_contraction",
                self.operating_contraction,
                "must be below the muscle's largest contraction",
            ));
        }
        Ok(())
    }
}

impl ForceSettings {
    /// Parses and validates settings from TOML text (see the module docs);
    /// every key is optional.
    pub fn from_toml_str(text: &str) -> Result<ForceSettings, ForceError> {
        let dto: SettingsDto = toml::from_str(text).map_err(|e| ForceError::Parse {
            what: "force settings",
            message: e.to_string().replace('\n', " "),
        })?;
        let d = ControllerSettings::default();
        let c = dto.controller;
        let controller = ControllerSettings {
            kp: c.kp.unwrap_or(d.kp),
            ki_per_s: c.ki_per_s.unwrap_or(d.ki_per_s),
            plant_tau_us: c.plant_tau_us.unwrap_or(d.plant_tau_us),
            slew_n_per_s: c.slew_n_per_s.unwrap_or(d.slew_n_per_s),
            period_us: c.period_us.unwrap_or(d.period_us),
            stale_after_us: c.stale_after_us.unwrap_or(d.stale_after_us),
            velocity_cutoff_hz: c.velocity_cutoff_hz.unwrap_or(d.velocity_cutoff_hz),
            brake_release_gap_mm: c.brake_release_gap_mm.unwrap_or(d.brake_release_gap_mm),
            sensor_range_n: c.sensor_range_n.unwrap_or(d.sensor_range_n),
            command_headroom: c.command_headroom.unwrap_or(d.command_headroom),
        };
        let muscle = dto.muscle.over(&MuscleSettings::default());
        let mut joints = BTreeMap::new();
        for (name, m) in dto.joint {
            if exoglove_glove::JointName::parse(&name).is_none() {
                return Err(invalid(
                    format!("joint {name}"),
                    "name",
                    &name,
                    "must be finger.joint in lower case",
                ));
            }
            joints.insert(name, m.over(&muscle));
        }
        let s = ForceSettings {
            controller,
            muscle,
            joints,
        };
        s.validate()?;
        Ok(s)
    }

    /// Checks every value.
    pub fn validate(&self) -> Result<(), ForceError> {
        self.controller.validate()?;
        self.muscle.validate("muscle")?;
        for (name, m) in &self.joints {
            m.validate(&format!("joint {name}"))?;
        }
        Ok(())
    }

    /// The muscle settings of joint `name`.
    pub fn muscle_for(&self, name: &str) -> &MuscleSettings {
        self.joints.get(name).unwrap_or(&self.muscle)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_text_gives_the_defaults() {
        assert_eq!(
            ForceSettings::from_toml_str("").unwrap(),
            ForceSettings::default()
        );
    }

    #[test]
    fn overrides_inherit_from_the_muscle_table() {
        let s = ForceSettings::from_toml_str(
            "[muscle]\ndiameter_mm = 8.0\n[joint.\"index.pip\"]\nmax_force_n = 5.0\n",
        )
        .unwrap();
        let m = s.muscle_for("index.pip");
        assert!((m.diameter_mm - 8.0).abs() < 1e-15 && (m.max_force_n - 5.0).abs() < 1e-15);
        assert!((s.muscle_for("index.mp").max_force_n - 15.0).abs() < 1e-15);
    }

    #[test]
    fn bad_values_are_errors() {
        for (t, needle) in [
            ("[controller]\nkp = -1.0", "kp"),
            ("[controller]\nperiod_us = 0", "period_us"),
            ("[controller]\nstale_after_us = 10", "stale_after_us"),
            ("[muscle]\nbraid_angle_deg = 70.0", "braid_angle"),
            (
                "[muscle]\noperating_contraction = 0.5",
                "operating_contraction",
            ),
            ("[joint.\"index.knee\"]\nmax_force_n = 1.0", "index.knee"),
            ("[joint.\"index.pip\"]\nmax_force_n = 0.0", "max_force_n"),
            ("[controller]\ngain = 1.0", "gain"),
        ] {
            let e = ForceSettings::from_toml_str(t).unwrap_err().to_string();
            assert!(e.contains(needle), "{needle}: {e}");
        }
    }
}
