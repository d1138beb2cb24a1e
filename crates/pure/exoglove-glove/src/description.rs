//! The glove description: a TOML file at the edge, validated into typed,
//! radian-based structs here.

use crate::GloveError;
use exoglove_core::{Angle, Geometry};
use exoglove_protocol::{MAX_ANGLE_CHANNELS, MAX_FORCE_CHANNELS, MAX_MUSCLE_CHANNELS};
use serde::Deserialize;

/// The default description shipped with exoglove (`config/glove.toml`).
pub const DEFAULT_GLOVE_TOML: &str = include_str!("../../../../config/glove.toml");

pub use exoglove_core::anatomy::{Finger, Hand, JointKind, JointName};

/// The magnetoresistive angle sensor of one joint:
/// `alpha = offset + direction * gain * counts`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AngleSensor {
    /// Index of this sensor in a sample frame's angle channels (below
    /// [`exoglove_protocol::MAX_ANGLE_CHANNELS`], checked on load).
    pub channel: usize,
    /// alpha at zero counts.
    pub offset: Angle,
    /// Angle per count.
    pub gain_per_count: Angle,
    /// +1 or -1.
    pub direction: i8,
    /// ADC resolution; counts run `0 ..= 2^bits - 1`.
    pub resolution_bits: u8,
}

impl AngleSensor {
    /// Largest valid count.
    pub fn max_counts(&self) -> u32 {
        (1u32 << self.resolution_bits) - 1
    }

    /// alpha from raw counts. `joint` names the joint in the error.
    pub fn alpha(&self, joint: &str, counts: u32) -> Result<Angle, GloveError> {
        if counts > self.max_counts() {
            return Err(GloveError::CountsOutOfRange {
                joint: joint.to_owned(),
                counts,
                resolution_bits: self.resolution_bits,
            });
        }
        Ok(self.alpha_unchecked(counts))
    }

    #[inline]
    pub(crate) fn alpha_unchecked(&self, counts: u32) -> Angle {
        self.offset + self.gain_per_count * (f64::from(self.direction) * f64::from(counts))
    }

    /// The counts a perfect sensor reports for `alpha` (rounded to the
    /// nearest count): the simulator's side of the conversion.
    pub fn counts(&self, alpha: Angle) -> Result<u32, GloveError> {
        let c = ((alpha - self.offset).rad()
            / (f64::from(self.direction) * self.gain_per_count.rad()))
        .round();
        if !(c.is_finite() && c >= 0.0 && c <= f64::from(self.max_counts())) {
            return Err(GloveError::AngleNotRepresentable {
                joint: format!("channel {}", self.channel),
                alpha,
            });
        }
        // In range 0..=2^bits-1 by the check above.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        Ok(c as u32)
    }
}

/// A force sensor: `force = gain * (counts - offset)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceSensor {
    /// Index in a sample frame's force channels (below
    /// [`exoglove_protocol::MAX_FORCE_CHANNELS`], checked on load).
    pub channel: usize,
    /// Newtons per count.
    pub gain_n_per_count: f64,
    /// Counts at zero force.
    pub offset_counts: i32,
}

impl ForceSensor {
    /// Force in newtons from raw counts.
    pub fn force_n(&self, counts: i32) -> f64 {
        self.gain_n_per_count * f64::from(counts - self.offset_counts)
    }
}

/// The pneumatic artificial muscle (McKibben) that drives one joint: the
/// parameters of its Chou-Hannaford static model and its limits.
///
/// In the file: `[muscle_defaults]` for every joint, a `[[muscle]]` with
/// `joint = "finger.joint"` for one joint; keys `resting_length_mm`,
/// `diameter_mm`, `braid_angle_deg`, `operating_contraction_ratio`,
/// `max_force_n`, `max_pressure_kpa`. Absent keys take the built-in
/// [`MuscleSpec::default`] (the reference glove's muscle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MuscleSpec {
    /// Resting (uninflated, uncontracted) length, mm.
    pub resting_length_mm: f64,
    /// Resting diameter, mm.
    pub diameter_mm: f64,
    /// Resting braid angle, between the threads and the muscle's axis; below
    /// `acos(1 / sqrt 3)` = 54.74 deg (at or above it the muscle cannot pull).
    pub braid_angle: Angle,
    /// Contraction ratio `(L0 - L) / L0` of the muscle while its brake holds
    /// the tendon (it then pulls isometrically); below
    /// [`MuscleSpec::max_contraction`].
    pub operating_contraction: f64,
    /// Largest force set-point, N.
    pub max_force_n: f64,
    /// Largest pressure the muscle may be commanded, kPa.
    pub max_pressure_kpa: f64,
}

impl Default for MuscleSpec {
    /// The reference glove's muscle: a small McKibben muscle (120 mm, 6 mm,
    /// 25 deg braid) held at 5 % contraction, 15 N and 400 kPa limits; about
    /// 5 N per 25 kPa.
    fn default() -> Self {
        MuscleSpec {
            resting_length_mm: 120.0,
            diameter_mm: 6.0,
            braid_angle: Angle::from_deg(25.0),
            operating_contraction: 0.05,
            max_force_n: 15.0,
            max_pressure_kpa: 400.0,
        }
    }
}

impl MuscleSpec {
    /// The contraction at which the Chou-Hannaford force vanishes,
    /// `1 - 1 / (sqrt 3 cos theta0)`.
    pub fn max_contraction(&self) -> f64 {
        1.0 - 1.0 / (3f64.sqrt() * self.braid_angle.cos())
    }

    /// Checks every field; `location` names the muscle in the error
    /// (`muscle index.pip`).
    pub fn validate(&self, location: &str) -> Result<(), GloveError> {
        let invalid = |field, value: f64, reason| GloveError::Invalid {
            location: location.to_owned(),
            field,
            value: value.to_string(),
            reason,
        };
        for (field, v) in [
            ("resting_length_mm", self.resting_length_mm),
            ("diameter_mm", self.diameter_mm),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(field, v, "must be finite and > 0"));
            }
        }
        // 3 cos^2 - 1 > 0  <=>  theta0 < acos(1/sqrt 3).
        let limit = (1.0 / 3f64.sqrt()).acos();
        let th = self.braid_angle.rad();
        if !(th.is_finite() && th > 0.0 && th < limit) {
            return Err(invalid(
                "braid_angle_deg",
                self.braid_angle.deg(),
                "must be in (0, 54.74) deg: at or above it the muscle cannot pull",
            ));
        }
        let eps = self.operating_contraction;
        if !(eps.is_finite() && eps >= 0.0) {
            return Err(invalid(
                "operating_contraction_ratio",
                eps,
                "must be finite and >= 0",
            ));
        }
        if eps >= self.max_contraction() {
            return Err(invalid(
                "operating_contraction_ratio",
                eps,
                "must be below the largest contraction of the muscle, 1 - 1/(sqrt 3 cos braid_angle)",
            ));
        }
        for (field, v) in [
            ("max_force_n", self.max_force_n),
            ("max_pressure_kpa", self.max_pressure_kpa),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(field, v, "must be finite and > 0"));
            }
        }
        Ok(())
    }
}

/// One joint of the glove.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpec {
    /// `finger.joint`.
    pub name: JointName,
    /// Link length and ruler geometry, used until a calibration replaces it.
    pub nominal: Geometry,
    /// Angle sensor.
    pub sensor: AngleSensor,
    /// Pneumatic muscle (and brake chamber) channel (below
    /// [`exoglove_protocol::MAX_MUSCLE_CHANNELS`], checked on load).
    pub muscle_channel: usize,
    /// The muscle on that channel: model parameters and limits.
    pub muscle: MuscleSpec,
    /// Force sensor on this joint's tendon.
    pub force: ForceSensor,
}

/// A validated glove description.
#[derive(Debug, Clone, PartialEq)]
pub struct GloveDescription {
    /// Free-form name.
    pub name: String,
    /// Which hand.
    pub handedness: Hand,
    /// Joints in file order.
    pub joints: Vec<JointSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileDto {
    name: String,
    handedness: Hand,
    #[serde(default)]
    sensor_defaults: SensorDto,
    #[serde(default)]
    muscle_defaults: MuscleDto,
    #[serde(default)]
    force_sensor_defaults: ForceDto,
    joint: Vec<JointDto>,
    #[serde(default)]
    muscle: Vec<MuscleEntryDto>,
}

#[derive(Debug, Default, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct SensorDto {
    resolution_bits: Option<u8>,
    gain_deg_per_count: Option<f64>,
    offset_deg: Option<f64>,
    direction: Option<i8>,
}

#[derive(Debug, Default, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct MuscleDto {
    resting_length_mm: Option<f64>,
    diameter_mm: Option<f64>,
    braid_angle_deg: Option<f64>,
    operating_contraction_ratio: Option<f64>,
    max_force_n: Option<f64>,
    max_pressure_kpa: Option<f64>,
}

impl MuscleDto {
    /// These values over `base`.
    fn over(self, base: &MuscleSpec) -> MuscleSpec {
        MuscleSpec {
            resting_length_mm: self.resting_length_mm.unwrap_or(base.resting_length_mm),
            diameter_mm: self.diameter_mm.unwrap_or(base.diameter_mm),
            braid_angle: self
                .braid_angle_deg
                .map_or(base.braid_angle, Angle::from_deg),
            operating_contraction: self
                .operating_contraction_ratio
                .unwrap_or(base.operating_contraction),
            max_force_n: self.max_force_n.unwrap_or(base.max_force_n),
            max_pressure_kpa: self.max_pressure_kpa.unwrap_or(base.max_pressure_kpa),
        }
    }
}

/// A `[[muscle]]` entry: the joint it drives and its own values (the keys
/// of [`MuscleDto`]; spelled out because serde's `flatten` would lose
/// `deny_unknown_fields`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MuscleEntryDto {
    joint: String,
    resting_length_mm: Option<f64>,
    diameter_mm: Option<f64>,
    braid_angle_deg: Option<f64>,
    operating_contraction_ratio: Option<f64>,
    max_force_n: Option<f64>,
    max_pressure_kpa: Option<f64>,
}

impl MuscleEntryDto {
    fn values(&self) -> MuscleDto {
        MuscleDto {
            resting_length_mm: self.resting_length_mm,
            diameter_mm: self.diameter_mm,
            braid_angle_deg: self.braid_angle_deg,
            operating_contraction_ratio: self.operating_contraction_ratio,
            max_force_n: self.max_force_n,
            max_pressure_kpa: self.max_pressure_kpa,
        }
    }
}

#[derive(Debug, Default, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct ForceDto {
    gain_n_per_count: Option<f64>,
    offset_counts: Option<i32>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointDto {
    name: String,
    l1_mm: f64,
    nominal_h_mm: [f64; 4],
    channel: usize,
    #[serde(default)]
    sensor: SensorDto,
    muscle_channel: Option<usize>,
    force_channel: Option<usize>,
    max_pressure_kpa: Option<f64>,
    #[serde(default)]
    force_sensor: ForceDto,
}

// The reasons below name the wire protocol's channel maxima; this fails to
// build when those change, so that the messages are updated with them.
const _: () =
    assert!(MAX_ANGLE_CHANNELS == 32 && MAX_MUSCLE_CHANNELS == 16 && MAX_FORCE_CHANNELS == 16);
const ANGLE_CHANNEL_REASON: &str =
    "must be below 32, the most angle channels a sample frame carries";
const MUSCLE_CHANNEL_REASON: &str = "must be below 16, the most muscle channels an actuate frame carries (it defaults to the joint's channel)";
const FORCE_CHANNEL_REASON: &str = "must be below 16, the most force channels a sample frame carries (it defaults to the joint's channel)";

/// Checks the `[[muscle]]` entries: each names a joint of the file, at most once.
fn check_muscle_entries(dto: &FileDto) -> Result<(), GloveError> {
    for (i, m) in dto.muscle.iter().enumerate() {
        let invalid = |reason| GloveError::Invalid {
            location: format!("muscle {}", m.joint),
            field: "joint",
            value: m.joint.clone(),
            reason,
        };
        if JointName::parse(&m.joint).is_none() {
            return Err(invalid(
                "must be finger.joint in lower case (thumb|index|middle|ring|little . mp|pip|dip)",
            ));
        }
        if !dto.joint.iter().any(|j| j.name == m.joint) {
            return Err(invalid(
                "names no [[joint]] of this glove: a muscle drives one of its joints",
            ));
        }
        if dto.muscle[..i].iter().any(|o| o.joint == m.joint) {
            return Err(GloveError::Duplicate {
                what: "[[muscle]] joint",
                value: m.joint.clone(),
            });
        }
    }
    Ok(())
}

/// The muscle of joint `j`: its `[[muscle]]` entry over the joint's own
/// `max_pressure_kpa` over `[muscle_defaults]` (already over the built-in
/// defaults), validated.
fn muscle_of(
    j: &JointDto,
    defaults: &MuscleSpec,
    entries: &[MuscleEntryDto],
) -> Result<MuscleSpec, GloveError> {
    let location = format!("muscle {}", j.name);
    let entry = entries.iter().find(|m| m.joint == j.name);
    if let (Some(p), Some(_)) = (j.max_pressure_kpa, entry.and_then(|e| e.max_pressure_kpa)) {
        return Err(GloveError::Invalid {
            location,
            field: "max_pressure_kpa",
            value: p.to_string(),
            reason: "is set both in the [[joint]] and in its [[muscle]]: keep one",
        });
    }
    let base = MuscleDto {
        max_pressure_kpa: j.max_pressure_kpa,
        ..MuscleDto::default()
    }
    .over(defaults);
    let muscle = entry.map_or(base, |e| e.values().over(&base));
    muscle.validate(&location)?;
    Ok(muscle)
}

/// Eqs 7-10 on a joint's nominal geometry: a joint that breaks one loads
/// and then measures nothing (`ok: false` on every sample), so it is
/// refused here, naming the keys the constraint involves.
fn check_constraints(joint: &str, g: &Geometry) -> Result<(), GloveError> {
    let report = exoglove_core::ConstraintReport::of(g);
    let Some((constraint, margin_mm)) = report.violations().next() else {
        return Ok(());
    };
    let h = g.h_mm.map(|h| h.to_string()).join(", ");
    let (keys, value) = match constraint {
        exoglove_core::Constraint::Eq7 | exoglove_core::Constraint::Eq8 => {
            ("l1_mm, nominal_h_mm", format!("{}, [{h}]", g.l1_mm))
        }
        _ => ("nominal_h_mm", format!("[{h}]")),
    };
    Err(GloveError::Constraint {
        joint: joint.to_owned(),
        keys,
        value,
        constraint,
        violation_mm: -margin_mm,
    })
}

impl GloveDescription {
    /// The description shipped with exoglove.
    pub fn default_glove() -> GloveDescription {
        #[allow(clippy::expect_used, reason = "the shipped file is tested to parse")]
        GloveDescription::from_toml_str(DEFAULT_GLOVE_TOML).expect("config/glove.toml parses")
    }

    /// Parses and validates a description.
    pub fn from_toml_str(text: &str) -> Result<GloveDescription, GloveError> {
        let dto: FileDto = toml::from_str(text).map_err(|e| GloveError::Parse {
            message: e.to_string().replace('\n', " "),
        })?;
        let muscle_defaults = dto.muscle_defaults.over(&MuscleSpec::default());
        muscle_defaults.validate("muscle_defaults")?;
        check_muscle_entries(&dto)?;
        let mut joints = Vec::with_capacity(dto.joint.len());
        for j in &dto.joint {
            let location = format!("joint {}", j.name);
            let invalid = |field, value: String, reason| GloveError::Invalid {
                location: location.clone(),
                field,
                value,
                reason,
            };
            let name = JointName::parse(&j.name).ok_or_else(|| {
                invalid(
                    "name",
                    j.name.clone(),
                    "must be finger.joint in lower case (thumb|index|middle|ring|little . mp|pip|dip)",
                )
            })?;
            let nominal = Geometry::new(j.l1_mm, j.nominal_h_mm);
            exoglove_core::JointModel::new(j.name.clone(), &nominal)?;
            check_constraints(&j.name, &nominal)?;
            let s = SensorDto {
                resolution_bits: j
                    .sensor
                    .resolution_bits
                    .or(dto.sensor_defaults.resolution_bits),
                gain_deg_per_count: j
                    .sensor
                    .gain_deg_per_count
                    .or(dto.sensor_defaults.gain_deg_per_count),
                offset_deg: j.sensor.offset_deg.or(dto.sensor_defaults.offset_deg),
                direction: j.sensor.direction.or(dto.sensor_defaults.direction),
            };
            let bits = s.resolution_bits.unwrap_or(12);
            if !(1..=24).contains(&bits) {
                return Err(invalid(
                    "resolution_bits",
                    bits.to_string(),
                    "must be 1..=24",
                ));
            }
            let gain = s.gain_deg_per_count.unwrap_or(360.0 / 4096.0);
            // Checked in radians too: a subnormal gain in degrees is 0 rad.
            if !(gain.is_finite() && gain > 0.0 && Angle::from_deg(gain).rad() > 0.0) {
                return Err(invalid(
                    "gain_deg_per_count",
                    gain.to_string(),
                    "must be > 0, also once converted to radians",
                ));
            }
            let offset = s.offset_deg.unwrap_or(0.0);
            if !offset.is_finite() {
                return Err(invalid("offset_deg", offset.to_string(), "must be finite"));
            }
            let direction = s.direction.unwrap_or(1);
            if direction != 1 && direction != -1 {
                return Err(invalid(
                    "direction",
                    direction.to_string(),
                    "must be 1 or -1",
                ));
            }
            let muscle_channel = j.muscle_channel.unwrap_or(j.channel);
            let force_channel = j.force_channel.unwrap_or(j.channel);
            // A channel no frame can carry would load and never measure (or
            // overflow `angle_channels()`, and size the simulator's frames).
            for (field, value, max, reason) in [
                (
                    "channel",
                    j.channel,
                    MAX_ANGLE_CHANNELS,
                    ANGLE_CHANNEL_REASON,
                ),
                (
                    "muscle_channel",
                    muscle_channel,
                    MAX_MUSCLE_CHANNELS,
                    MUSCLE_CHANNEL_REASON,
                ),
                (
                    "force_channel",
                    force_channel,
                    MAX_FORCE_CHANNELS,
                    FORCE_CHANNEL_REASON,
                ),
            ] {
                if value >= max {
                    return Err(invalid(field, value.to_string(), reason));
                }
            }
            let muscle = muscle_of(j, &muscle_defaults, &dto.muscle)?;
            let gain_n = j
                .force_sensor
                .gain_n_per_count
                .or(dto.force_sensor_defaults.gain_n_per_count)
                .unwrap_or(0.01);
            if !(gain_n.is_finite() && gain_n > 0.0) {
                return Err(invalid(
                    "gain_n_per_count",
                    gain_n.to_string(),
                    "must be > 0",
                ));
            }
            joints.push(JointSpec {
                name,
                nominal,
                sensor: AngleSensor {
                    channel: j.channel,
                    offset: Angle::from_deg(offset),
                    gain_per_count: Angle::from_deg(gain),
                    direction,
                    resolution_bits: bits,
                },
                muscle_channel,
                muscle,
                force: ForceSensor {
                    channel: force_channel,
                    gain_n_per_count: gain_n,
                    offset_counts: j
                        .force_sensor
                        .offset_counts
                        .or(dto.force_sensor_defaults.offset_counts)
                        .unwrap_or(0),
                },
            });
        }
        // todo: two joints on one muscle channel (explicit
        // `muscle_channel`s) are refused only by `ForceLoop::new`
        // (exoglove-force): such a file loads but cannot run force feedback.
        // Refuse it here on load, naming both joints.
        for (i, a) in joints.iter().enumerate() {
            for b in &joints[..i] {
                if a.name == b.name {
                    return Err(GloveError::Duplicate {
                        what: "joint name",
                        value: a.name.to_string(),
                    });
                }
                if a.sensor.channel == b.sensor.channel {
                    return Err(GloveError::Duplicate {
                        what: "angle channel",
                        value: a.sensor.channel.to_string(),
                    });
                }
            }
        }
        if joints.is_empty() {
            return Err(GloveError::Invalid {
                location: "file".into(),
                field: "joint",
                value: "[]".into(),
                reason: "needs at least one [[joint]]",
            });
        }
        Ok(GloveDescription {
            name: dto.name,
            handedness: dto.handedness,
            joints,
        })
    }

    /// The joint called `name`.
    pub fn joint(&self, name: &str) -> Option<&JointSpec> {
        self.joints.iter().find(|j| j.name.to_string() == name)
    }

    /// Number of angle channels a sample frame must carry.
    pub fn angle_channels(&self) -> usize {
        self.joints
            .iter()
            .map(|j| j.sensor.channel + 1)
            .max()
            .unwrap_or(0)
    }

    /// Number of muscle channels.
    pub fn muscle_channels(&self) -> usize {
        self.joints
            .iter()
            .map(|j| j.muscle_channel + 1)
            .max()
            .unwrap_or(0)
    }

    /// Number of force channels.
    pub fn force_channels(&self) -> usize {
        self.joints
            .iter()
            .map(|j| j.force.channel + 1)
            .max()
            .unwrap_or(0)
    }
}
