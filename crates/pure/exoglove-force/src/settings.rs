//! Settings of the force loop: controller gains and timing, and optional
//! extra force and pressure limits for this session, with defaults,
//! optionally from TOML.
//!
//! The muscles themselves (resting length, diameter, braid angle, operating
//! contraction, and the glove's own force and pressure limits) belong to the
//! glove, so they are in the glove description (`[muscle_defaults]` and
//! `[[muscle]]` of `config/glove.toml`, [`exoglove_glove::MuscleSpec`]); a
//! settings file that still sets one is an error saying where it went.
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
//! [muscle]                  # optional extra limits for every muscle; the stricter of
//! max_force_n = 12.0        # these and the glove description's applies
//! # max_pressure_kpa = 300.0
//!
//! [joint."index.pip"]      # per joint, same keys as [muscle]
//! max_force_n = 10.0
//! ```

use crate::error::{ForceError, invalid};
use exoglove_glove::MuscleSpec;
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

/// Extra limits on one muscle for this session: they can only lower the
/// glove description's ([`exoglove_glove::MuscleSpec`]), whose limits always
/// apply. `None`: the description's.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MuscleLimits {
    /// Largest force set-point, N.
    pub max_force_n: Option<f64>,
    /// Largest pressure, kPa.
    pub max_pressure_kpa: Option<f64>,
}

impl MuscleLimits {
    /// The force limit for a muscle described as `muscle`: the stricter of
    /// this and the description's, N.
    pub fn max_force_n(&self, muscle: &MuscleSpec) -> f64 {
        self.max_force_n
            .map_or(muscle.max_force_n, |f| f.min(muscle.max_force_n))
    }

    /// The pressure limit for a muscle described as `muscle`: the stricter of
    /// this and the description's, kPa.
    pub fn max_pressure_kpa(&self, muscle: &MuscleSpec) -> f64 {
        self.max_pressure_kpa
            .map_or(muscle.max_pressure_kpa, |p| p.min(muscle.max_pressure_kpa))
    }

    /// Checks every value.
    pub fn validate(&self, location: &str) -> Result<(), ForceError> {
        for (field, v) in [
            ("max_force_n", self.max_force_n),
            ("max_pressure_kpa", self.max_pressure_kpa),
        ] {
            if let Some(v) = v
                && !(v.is_finite() && v > 0.0)
            {
                return Err(invalid(location, field, v, "must be finite and > 0"));
            }
        }
        Ok(())
    }
}

/// Everything the force loop is tuned by (the muscles are in the glove
/// description).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ForceSettings {
    /// Gains, timing, thresholds.
    pub controller: ControllerSettings,
    /// Extra limits on every joint's muscle without an override.
    pub muscle: MuscleLimits,
    /// Per-joint extra limits (`index.pip`), instead of `muscle`.
    pub joints: BTreeMap<String, MuscleLimits>,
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

#[derive(Debug, Deserialize, Default, Clone)]
#[serde(deny_unknown_fields)]
struct MuscleDto {
    max_force_n: Option<f64>,
    max_pressure_kpa: Option<f64>,
    // Moved to the glove description: read only to say so.
    resting_length_mm: Option<toml::Value>,
    braid_angle_deg: Option<toml::Value>,
    diameter_mm: Option<toml::Value>,
    operating_contraction: Option<toml::Value>,
    operating_contraction_ratio: Option<toml::Value>,
}

impl MuscleDto {
    /// These limits over `base`; an error for a key that moved to the glove
    /// description.
    fn over(&self, base: &MuscleLimits, location: &str) -> Result<MuscleLimits, ForceError> {
        for (field, v) in [
            ("resting_length_mm", &self.resting_length_mm),
            ("braid_angle_deg", &self.braid_angle_deg),
            ("diameter_mm", &self.diameter_mm),
            ("operating_contraction", &self.operating_contraction),
            (
                "operating_contraction_ratio",
                &self.operating_contraction_ratio,
            ),
        ] {
            if let Some(v) = v {
                return Err(invalid(
                    location,
                    field,
                    v,
                    "the muscle is part of the glove now: set it in the glove description \
                     ([muscle_defaults] or [[muscle]] of glove.toml; the contraction is \
                     operating_contraction_ratio there)",
                ));
            }
        }
        Ok(MuscleLimits {
            max_force_n: self.max_force_n.or(base.max_force_n),
            max_pressure_kpa: self.max_pressure_kpa.or(base.max_pressure_kpa),
        })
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
        let muscle = dto.muscle.over(&MuscleLimits::default(), "muscle")?;
        let mut joints = BTreeMap::new();
        for (name, m) in dto.joint {
            let location = format!("joint {name}");
            if exoglove_core::JointName::parse(&name).is_none() {
                return Err(invalid(
                    location,
                    "name",
                    &name,
                    "must be finger.joint in lower case",
                ));
            }
            let limits = m.over(&muscle, &location)?;
            joints.insert(name, limits);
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

    /// The extra limits on the muscle of joint `name`.
    pub fn limits_for(&self, name: &str) -> &MuscleLimits {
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
    #[allow(
        clippy::float_cmp,
        reason = "the limits are chosen values, not computed"
    )]
    fn overrides_inherit_from_the_muscle_table_and_only_lower_the_glove() {
        let s = ForceSettings::from_toml_str(
            "[muscle]\nmax_pressure_kpa = 300.0\n[joint.\"index.pip\"]\nmax_force_n = 5.0\n",
        )
        .unwrap();
        let glove = MuscleSpec::default();
        let m = s.limits_for("index.pip");
        assert_eq!(m.max_force_n(&glove), 5.0);
        assert_eq!(m.max_pressure_kpa(&glove), 300.0);
        let other = s.limits_for("index.mp");
        assert_eq!(other.max_force_n(&glove), glove.max_force_n);
        assert_eq!(other.max_pressure_kpa(&glove), 300.0);
        // Above the glove's own limit: the glove's applies.
        let high = MuscleLimits {
            max_force_n: Some(1e3),
            max_pressure_kpa: Some(1e4),
        };
        assert_eq!(high.max_force_n(&glove), 15.0);
        assert_eq!(high.max_pressure_kpa(&glove), 400.0);
    }

    #[test]
    fn muscle_parameters_here_point_to_the_glove_description() {
        for (t, field) in [
            ("[muscle]\ndiameter_mm = 8.0", "diameter_mm"),
            ("[muscle]\nbraid_angle_deg = 25.0", "braid_angle_deg"),
            ("[muscle]\nresting_length_mm = 120.0", "resting_length_mm"),
            (
                "[joint.\"index.pip\"]\noperating_contraction = 0.05",
                "operating_contraction",
            ),
        ] {
            let e = ForceSettings::from_toml_str(t).unwrap_err();
            assert!(
                matches!(&e, ForceError::Invalid { field: f, .. } if *f == field),
                "{e}"
            );
            assert!(e.to_string().contains("glove description"), "{e}");
        }
    }

    #[test]
    fn bad_values_are_errors() {
        for (t, needle) in [
            ("[controller]\nkp = -1.0", "kp"),
            ("[controller]\nperiod_us = 0", "period_us"),
            ("[controller]\nstale_after_us = 10", "stale_after_us"),
            ("[muscle]\nmax_pressure_kpa = -1.0", "max_pressure_kpa"),
            ("[joint.\"index.knee\"]\nmax_force_n = 1.0", "index.knee"),
            ("[joint.\"index.pip\"]\nmax_force_n = 0.0", "max_force_n"),
            ("[controller]\ngain = 1.0", "gain"),
        ] {
            let e = ForceSettings::from_toml_str(t).unwrap_err().to_string();
            assert!(e.contains(needle), "{needle}: {e}");
        }
    }
}
