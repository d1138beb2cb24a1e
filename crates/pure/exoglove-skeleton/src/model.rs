//! [`SkeletonModel`]: the hand's fixed geometry in OpenXR hand space, and
//! [`SkeletonModel::pose`], the 26 joint poses for one set of joint angles.

use crate::SkeletonError;
use crate::joint::{JOINT_COUNT, XrJoint};
use crate::math::{Quat, Vec3, add, cross, dot, norm, quat_from_axes, scale, sub};
use exoglove_core::anatomy::dip_from_pip;
use exoglove_core::{Angle, Finger, HandPhalanges, JointKind, JointName};
use exoglove_force::HandLayout;
use exoglove_glove::Hand;
use std::collections::BTreeMap;

/// The rule for what the glove does not measure: where the wrist is, where
/// the metacarpal joints are, and the palm's and wrist's radii. Positions
/// are in the layout's hand frame (the force chain's: origin at the index
/// MP joint, `x` distal, `y` palmar, `z` radial), mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestPose {
    /// Centre of the wrist joint, layout frame, mm. It is the origin of the
    /// skeleton's hand space.
    pub wrist_mm: Vec3,
    /// Where the metacarpal joint (carpometacarpal) of the index, middle,
    /// ring and little finger lies on the line from the wrist (0) to the
    /// finger's MP joint (1). The thumb's lies one thumb metacarpal (the
    /// layout's first thumb phalanx) behind its first measured joint, along
    /// its extended direction.
    pub carpal_fraction: f64,
    /// Radius of the palm joint (half the palm's thickness), mm.
    pub palm_radius_mm: f64,
    /// Radius of the wrist joint, mm.
    pub wrist_radius_mm: f64,
}

impl Default for RestPose {
    /// Wrist 68 mm proximal of the index MP joint, level with the middle
    /// finger (`[-68, 0, -20]`); metacarpal joints a quarter of the way from
    /// the wrist; palm radius 15 mm, wrist radius 20 mm (an adult hand).
    fn default() -> Self {
        RestPose {
            wrist_mm: [-68.0, 0.0, -20.0],
            carpal_fraction: 0.25,
            palm_radius_mm: 15.0,
            wrist_radius_mm: 20.0,
        }
    }
}

/// One joint's pose in OpenXR hand space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointPose {
    /// Position, metres.
    pub position_m: Vec3,
    /// Orientation, unit quaternion `[x, y, z, w]` (`w >= 0`).
    pub orientation_xyzw: Quat,
    /// Distance from the joint centre to the skin, metres.
    pub radius_m: f64,
    /// True when every flexion angle this pose depends on was measured by the
    /// glove (OpenXR's valid and tracked bits); false for a pose from the rest
    /// rule (palm, wrist, metacarpals, a finger or joint without a sensor).
    pub measured: bool,
}

/// The 26 joint poses of one hand, in `XrHandJointEXT` order.
#[derive(Debug, Clone, PartialEq)]
pub struct HandPose {
    /// Which hand.
    pub handedness: Hand,
    /// Joint poses; `joints[j.index()]` is joint `j`.
    pub joints: [JointPose; JOINT_COUNT],
}

impl HandPose {
    /// The pose of joint `j`.
    pub fn joint(&self, j: XrJoint) -> &JointPose {
        &self.joints[j.index()]
    }

    /// This pose reflected through the hand space's `x = 0` plane into the
    /// other hand: `x` of every position negated, and every orientation
    /// conjugated by the reflection (`[x, y, z, w]` becomes
    /// `[x, -y, -z, w]`, which keeps each joint's frame right-handed with +Y
    /// out of the back of the hand and +Z towards the wrist).
    pub fn mirrored(&self) -> HandPose {
        let mut joints = self.joints;
        for j in &mut joints {
            j.position_m[0] = -j.position_m[0];
            let q = j.orientation_xyzw;
            j.orientation_xyzw = [q[0], -q[1], -q[2], q[3]];
        }
        HandPose {
            handedness: self.handedness.other(),
            joints,
        }
    }
}

/// One finger in right-hand hand space, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Chain {
    /// The metacarpal (carpometacarpal) joint.
    cmc_mm: Vec3,
    /// The first flexing joint (MP; the thumb's PIP, its MCP).
    base_mm: Vec3,
    /// The extended finger's direction.
    forward: Vec3,
    /// Where flexion turns it.
    palmar: Vec3,
    /// The flexing bones, proximal first (three; the thumb's two, then 0).
    bones_mm: [f64; 3],
    radius_mm: f64,
}

/// The hand's geometry in OpenXR hand space: finger bases and flexion planes
/// from a [`HandLayout`], bone lengths from the calibrated phalanges (the
/// layout's where a finger has none), and the [`RestPose`].
#[derive(Debug, Clone, PartialEq)]
pub struct SkeletonModel {
    rest: RestPose,
    chains: BTreeMap<Finger, Chain>,
}

/// The layout frame to right-hand hand space, a rotation: layout `x`
/// (distal) is `-Z`, `y` (palmar) is `-Y`, `z` (radial, towards the thumb)
/// is `-X`.
fn rotate_layout(v: Vec3) -> Vec3 {
    [-v[2], -v[1], -v[0]]
}

/// Bone lengths of the flexing bones of one finger (mm), the thumb's third 0.
fn bones(
    finger: Finger,
    layout: [f64; 3],
    calibrated: Option<&exoglove_core::PhalanxLengths>,
) -> [f64; 3] {
    match (finger, calibrated) {
        (Finger::Thumb, Some(l)) => [l.pip_mm, l.dip_mm, 0.0],
        (Finger::Thumb, None) => [layout[1], layout[2], 0.0],
        (_, Some(l)) => [l.mp_mm.unwrap_or(layout[0]), l.pip_mm, l.dip_mm],
        (_, None) => layout,
    }
}

impl SkeletonModel {
    /// The skeleton of the hand `layout` describes (all five fingers needed),
    /// with `phalanges` (mm; [`exoglove_core::PhalanxRule::hand_mm`] of the
    /// calibrated joints) for the fingers that have them, and `rest` for what
    /// the glove does not measure.
    ///
    /// Errors: a finger missing from the layout, an invalid layout, or a bone
    /// length or rest value that is not finite and positive.
    pub fn new(
        layout: &HandLayout,
        phalanges: &HandPhalanges,
        rest: &RestPose,
    ) -> Result<SkeletonModel, SkeletonError> {
        let check = |what: String, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(SkeletonError::InvalidLength { what, value })
            }
        };
        if rest.wrist_mm.iter().any(|x| !x.is_finite()) {
            return Err(SkeletonError::InvalidLength {
                what: "rest.wrist_mm".into(),
                value: rest
                    .wrist_mm
                    .into_iter()
                    .find(|x| !x.is_finite())
                    .unwrap_or(f64::NAN),
            });
        }
        check("rest.carpal_fraction".into(), rest.carpal_fraction)?;
        if rest.carpal_fraction >= 1.0 {
            return Err(SkeletonError::InvalidLength {
                what: "rest.carpal_fraction (must be < 1)".into(),
                value: rest.carpal_fraction,
            });
        }
        check("rest.palm_radius_mm".into(), rest.palm_radius_mm)?;
        check("rest.wrist_radius_mm".into(), rest.wrist_radius_mm)?;
        let to_hand = |p: Vec3| rotate_layout(sub(p, rest.wrist_mm));
        let mut chains = BTreeMap::new();
        for finger in Finger::ALL {
            let f = layout
                .finger(finger.as_str())
                .ok_or(SkeletonError::MissingFinger { finger })?
                .validated(finger.as_str())
                .map_err(|source| SkeletonError::Layout { finger, source })?;
            let bones_mm = bones(finger, f.phalanx_mm, phalanges.get(&finger));
            let n = if finger == Finger::Thumb { 2 } else { 3 };
            for (k, b) in bones_mm.iter().take(n).enumerate() {
                check(format!("{finger} bone {k} length, mm"), *b)?;
            }
            let base_mm = to_hand(f.base_mm);
            let forward = rotate_layout(f.direction);
            let palmar = rotate_layout(f.palmar);
            let cmc_mm = if finger == Finger::Thumb {
                check(
                    "thumb metacarpal (layout phalanx_mm[0]), mm".into(),
                    f.phalanx_mm[0],
                )?;
                sub(base_mm, scale(forward, f.phalanx_mm[0]))
            } else {
                // The wrist is the origin of hand space.
                scale(base_mm, rest.carpal_fraction)
            };
            if norm(sub(base_mm, cmc_mm)) < 1e-9 {
                return Err(SkeletonError::InvalidLength {
                    what: format!("{finger} metacarpal (its MP joint is at the wrist), mm"),
                    value: 0.0,
                });
            }
            chains.insert(
                finger,
                Chain {
                    cmc_mm,
                    base_mm,
                    forward,
                    palmar,
                    bones_mm,
                    radius_mm: f.radius_mm,
                },
            );
        }
        Ok(SkeletonModel {
            rest: *rest,
            chains,
        })
    }

    /// The rest rule in use.
    pub fn rest(&self) -> &RestPose {
        &self.rest
    }

    /// The flexing bones of `finger`, proximal first, mm: proximal,
    /// intermediate and distal phalanx (the thumb: proximal and distal).
    pub fn bone_lengths_mm(&self, finger: Finger) -> &[f64] {
        let c = &self.chains[&finger];
        let n = if finger == Finger::Thumb { 2 } else { 3 };
        &c.bones_mm[..n]
    }

    /// A point of the layout's hand frame (mm) in `hand`'s hand space,
    /// metres: what the layout (and the force chain's kinematics) calls
    /// `p_mm`, where the skeleton puts it.
    pub fn layout_to_hand_m(&self, hand: Hand, p_mm: Vec3) -> Vec3 {
        let mut p = scale(rotate_layout(sub(p_mm, self.rest.wrist_mm)), 1e-3);
        if hand == Hand::Left {
            p[0] = -p[0];
        }
        p
    }

    /// The 26 joint poses of `hand` at `angles` (flexion by glove joint).
    ///
    /// Each finger's flexion comes from the first of: its own measured angle
    /// (`measured`); for a DIP joint, Eq 16 on the same finger's PIP angle;
    /// for the ring and little finger, the middle finger's angle so found;
    /// zero (straight). Only measured angles make a pose `measured`. The
    /// thumb flexes at `thumb.pip` (its MCP) and `thumb.dip` (its IP joint);
    /// its carpometacarpal joint is at rest (a `thumb.mp` angle is not used).
    ///
    /// Errors when an angle is not finite.
    pub fn pose(
        &self,
        hand: Hand,
        angles: &BTreeMap<JointName, Angle>,
    ) -> Result<HandPose, SkeletonError> {
        for (joint, a) in angles {
            if !a.is_finite() {
                return Err(SkeletonError::NotFinite {
                    joint: *joint,
                    value: a.rad(),
                });
            }
        }
        let own = |finger: Finger, kind: JointKind| -> Option<(f64, bool)> {
            let get = |k| angles.get(&JointName::new(finger, k)).map(|a| a.rad());
            if let Some(a) = get(kind) {
                return Some((a, true));
            }
            if kind == JointKind::Dip {
                return get(JointKind::Pip)
                    .map(|p| (dip_from_pip(Angle::from_rad(p)).rad(), false));
            }
            None
        };
        let flexion = |finger: Finger, kind: JointKind| -> (f64, bool) {
            if let Some(a) = own(finger, kind) {
                return a;
            }
            if matches!(finger, Finger::Ring | Finger::Little)
                && let Some((a, _)) = own(Finger::Middle, kind)
            {
                return (a, false);
            }
            (0.0, false)
        };
        let rest_joint = |position_mm: Vec3, orientation_xyzw: Quat, radius_mm: f64| JointPose {
            position_m: scale(position_mm, 1e-3),
            orientation_xyzw,
            radius_m: radius_mm * 1e-3,
            measured: false,
        };
        let identity = [0.0, 0.0, 0.0, 1.0];
        let mut joints = [rest_joint([0.0; 3], identity, self.rest.wrist_radius_mm); JOINT_COUNT];
        let middle = &self.chains[&Finger::Middle];
        joints[XrJoint::Palm.index()] = rest_joint(
            scale(add(middle.cmc_mm, middle.base_mm), 0.5),
            identity,
            self.rest.palm_radius_mm,
        );
        for (finger, c) in &self.chains {
            let ids = XrJoint::of_finger(*finger);
            let kinds: &[JointKind] = if *finger == Finger::Thumb {
                &[JointKind::Pip, JointKind::Dip]
            } else {
                &JointKind::ALL
            };
            // The metacarpal bone, at rest: -Z along it, +Y the finger's
            // dorsal direction made perpendicular to it.
            let m = scale(
                sub(c.base_mm, c.cmc_mm),
                1.0 / norm(sub(c.base_mm, c.cmc_mm)),
            );
            let dorsal = scale(c.palmar, -1.0);
            let up = sub(dorsal, scale(m, dot(dorsal, m)));
            let up = scale(up, 1.0 / norm(up));
            let back = scale(m, -1.0);
            joints[ids[0].index()] = rest_joint(
                c.cmc_mm,
                quat_from_axes(cross(up, back), up, back),
                c.radius_mm,
            );
            // The flexing bones: bone k points cos q forward + sin q palmar,
            // q the sum of the flexions up to joint k.
            let mut p = c.base_mm;
            let mut q = 0.0;
            let mut measured = true;
            for (k, kind) in kinds.iter().enumerate() {
                let (theta, m) = flexion(*finger, *kind);
                q += theta;
                measured &= m;
                let (s, co) = q.sin_cos();
                let dir = add(scale(c.forward, co), scale(c.palmar, s));
                let up = sub(scale(c.forward, s), scale(c.palmar, co));
                let back = scale(dir, -1.0);
                let orientation_xyzw = quat_from_axes(cross(up, back), up, back);
                let radius_m = c.radius_mm * 1e-3;
                joints[ids[k + 1].index()] = JointPose {
                    position_m: scale(p, 1e-3),
                    orientation_xyzw,
                    radius_m,
                    measured,
                };
                p = add(p, scale(dir, c.bones_mm[k]));
                if k + 1 == kinds.len() {
                    // The tip: the end of the distal bone, oriented as it.
                    joints[ids[k + 2].index()] = JointPose {
                        position_m: scale(p, 1e-3),
                        orientation_xyzw,
                        radius_m,
                        measured,
                    };
                }
            }
        }
        let right = HandPose {
            handedness: Hand::Right,
            joints,
        };
        Ok(match hand {
            Hand::Right => right,
            Hand::Left => right.mirrored(),
        })
    }
}
