//! The hand model: per-joint measurement models plus sensor conversion,
//! turning one frame of raw counts into alpha and theta for every joint.

use crate::GloveError;
use crate::description::{GloveDescription, JointSpec};
use exoglove_core::{Angle, Geometry, JointModel};

/// Whether a joint's reading is usable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReadingStatus {
    /// alpha and theta are valid.
    Ok,
    /// The counts exceed the sensor's range (a wire or sensor fault).
    CountsOutOfRange,
    /// alpha is outside the linkage's reach (sensor fault, slipped linkage,
    /// or a calibration that does not fit this wearing).
    OutOfReach,
}

/// One joint's reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointReading {
    /// Link angle from the sensor.
    pub alpha: Angle,
    /// Flexion angle; meaningful only when `status` is `Ok`.
    pub theta: Angle,
    /// Validity.
    pub status: ReadingStatus,
}

/// Sensors up to this resolution get a lookup table of theta for every
/// count (4096 entries at 12 bits): exact, since the sensor is discrete.
const LUT_MAX_BITS: u8 = 16;

/// Per-joint measurement models bound to the glove's channels.
#[derive(Debug, Clone)]
pub struct HandModel {
    joints: Vec<(JointSpec, JointModel)>,
    /// Per joint, the reading for every possible count (empty above [`LUT_MAX_BITS`]).
    luts: Vec<Vec<JointReading>>,
    need_channels: usize,
}

fn reading(spec: &JointSpec, model: &JointModel, counts: u32) -> JointReading {
    if counts > spec.sensor.max_counts() {
        return JointReading {
            alpha: Angle::ZERO,
            theta: Angle::ZERO,
            status: ReadingStatus::CountsOutOfRange,
        };
    }
    let alpha = spec.sensor.alpha_unchecked(counts);
    match model.theta(alpha) {
        Ok(theta) => JointReading {
            alpha,
            theta,
            status: ReadingStatus::Ok,
        },
        Err(_) => JointReading {
            alpha,
            theta: Angle::ZERO,
            status: ReadingStatus::OutOfReach,
        },
    }
}

impl HandModel {
    /// Every joint on its nominal (ruler) geometry.
    pub fn nominal(desc: &GloveDescription) -> Result<HandModel, GloveError> {
        Self::with_geometry(desc, |_| None)
    }

    /// Every joint on the geometry `calibrated(name)` returns, or its nominal
    /// geometry where that returns `None`.
    pub fn with_geometry(
        desc: &GloveDescription,
        calibrated: impl Fn(&str) -> Option<Geometry>,
    ) -> Result<HandModel, GloveError> {
        let mut joints = Vec::with_capacity(desc.joints.len());
        for spec in &desc.joints {
            let name = spec.name.to_string();
            let g = calibrated(&name).unwrap_or(spec.nominal);
            let model = JointModel::new(name, &g)?;
            joints.push((spec.clone(), model));
        }
        let luts = joints
            .iter()
            .map(|(spec, model)| {
                if spec.sensor.resolution_bits <= LUT_MAX_BITS {
                    (0..=spec.sensor.max_counts())
                        .map(|c| reading(spec, model, c))
                        .collect()
                } else {
                    Vec::new()
                }
            })
            .collect();
        Ok(HandModel {
            joints,
            luts,
            need_channels: desc.angle_channels(),
        })
    }

    /// Joint names in description order.
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.joints.iter().map(|(_, m)| m.name())
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// True when there are no joints.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// The joints, with their specs and models, in description order.
    pub fn joints(&self) -> impl Iterator<Item = (&JointSpec, &JointModel)> {
        self.joints.iter().map(|(s, m)| (s, m))
    }

    /// Evaluates one frame of angle-channel counts into `out` (one reading per
    /// joint, description order). A frame with too few channels is an error;
    /// a bad channel only marks its own joint.
    pub fn evaluate(&self, counts: &[u32], out: &mut Vec<JointReading>) -> Result<(), GloveError> {
        if counts.len() < self.need_channels {
            return Err(GloveError::MissingChannels {
                got: counts.len(),
                need: self.need_channels,
            });
        }
        out.clear();
        for ((spec, model), lut) in self.joints.iter().zip(&self.luts) {
            let c = counts[spec.sensor.channel];
            let r = match lut.get(c as usize) {
                Some(r) => *r,
                None => reading(spec, model, c),
            };
            out.push(r);
        }
        Ok(())
    }
}
