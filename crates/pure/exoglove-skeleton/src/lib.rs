//! # exoglove-skeleton
//!
//! The glove's hand as the OpenXR hand-tracking extension
//! (`XR_EXT_hand_tracking`) describes one: 26 joints ([`XrJoint`], the
//! specification's `XrHandJointEXT` order and names), each a position in
//! metres, an orientation (unit quaternion `[x, y, z, w]`) and a radius.
//! Built from the finger layout (where each finger sits and in which plane it
//! flexes; the force chain's [`exoglove_force::HandLayout`]), the calibrated
//! phalanx lengths ([`exoglove_core::PhalanxRule::hand_mm`]) and the live
//! joint angles.
//!
//! **This crate does no I/O, reads no clock and has no randomness.**
//!
//! ## Conventions
//!
//! * **Hand space**: right-handed, metres, origin at the wrist joint. With
//!   the hand flat, palm down and fingers forward, `+Y` is up (out of the
//!   back of the hand), `-Z` is forward (along the extended fingers) and
//!   `+X` points to the little-finger side of a right hand (the thumb side
//!   of a left hand). A right hand's thumb is at `-X`.
//! * **Joint axes** (the specification's): a joint's `+Z` points back along
//!   the bone that starts at the joint, away from the fingertip (its `-Z` is
//!   forward along the bone); `+Y` points out of the back of the finger
//!   (perpendicular to the nail at the open hand); `+X = Y x Z`. A tip joint
//!   has the orientation of the distal bone; the palm and the wrist have the
//!   hand space's axes. Flexion is a rotation about the joint's `+X` by
//!   minus the flexion angle (positive flexion turns `-Z` towards `-Y`, the
//!   palm).
//! * **Positions**: a finger joint sits at the base of its bone (`*_proximal`
//!   at the MP joint, `*_intermediate` at the PIP joint, `*_distal` at the
//!   DIP joint), `*_tip` at the end of the distal bone; the palm at the
//!   middle of the middle finger's metacarpal.
//! * **From the layout**: the layout's frame (origin at the index MP joint,
//!   `x` distal, `y` palmar, `z` radial) maps to hand space by `x -> -Z`,
//!   `y -> -Y`, `z -> -X` after moving the origin to the wrist
//!   ([`SkeletonModel::layout_to_hand_m`]). So the index fingertip is the
//!   force chain's planar forward kinematics, moved and rotated.
//! * **Left hands** are right hands mirrored exactly through `x = 0`
//!   ([`HandPose::mirrored`]): the layout is written once for both hands.
//! * **What the glove does not measure** ([`RestPose`], `measured: false`):
//!   the wrist and palm (the glove has no pose tracker: they are hand
//!   space's origin and axes), the metacarpals (at rest, each from a point a
//!   quarter of the way from the wrist to the finger's MP joint; the
//!   thumb's one layout thumb-metacarpal length behind its MCP), splay (the
//!   layout's fixed finger directions); a missing DIP angle is Eq 16 of its
//!   PIP angle; the ring and little fingers without sensors copy the middle
//!   finger's angles; anything else is straight. A pose is `measured` only
//!   when every flexion it depends on was measured.
//!
//! ```
//! use exoglove_core::{Angle, HandPhalanges, JointName};
//! use exoglove_force::HandLayout;
//! use exoglove_glove::Hand;
//! use exoglove_skeleton::{RestPose, SkeletonModel, XrJoint};
//! use std::collections::BTreeMap;
//!
//! let model = SkeletonModel::new(&HandLayout::default(), &HandPhalanges::new(), &RestPose::default())?;
//! let angles = BTreeMap::from([(JointName::parse("index.mp").unwrap(), Angle::from_deg(90.0))]);
//! let pose = model.pose(Hand::Right, &angles)?;
//! let tip = pose.joint(XrJoint::IndexTip);
//! // The index points down (-Y) after a 90 deg MP flexion.
//! assert!(tip.position_m[1] < -0.08 && tip.measured == false); // pip, dip not measured
//! assert!(pose.joint(XrJoint::IndexProximal).measured);
//! # Ok::<(), exoglove_skeleton::SkeletonError>(())
//! ```

pub mod joint;
pub mod math;
pub mod model;

pub use joint::{JOINT_COUNT, XrJoint};
pub use math::{Quat, Vec3, rotate};
pub use model::{HandPose, JointPose, RestPose, SkeletonModel};

use exoglove_core::{Finger, JointName};

/// An error building or posing a skeleton; every variant names what and where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SkeletonError {
    /// The layout has no entry for a finger.
    #[error("hand layout: no finger {finger}")]
    MissingFinger {
        /// Which finger.
        finger: Finger,
    },
    /// The layout of a finger is invalid.
    #[error("hand layout, finger {finger}: {source}")]
    Layout {
        /// Which finger.
        finger: Finger,
        /// What the layout's check said.
        #[source]
        source: exoglove_force::ForceError,
    },
    /// A length or rest value is not finite and positive.
    #[error("{what} = {value}: must be finite and > 0")]
    InvalidLength {
        /// Which value.
        what: String,
        /// The offending value.
        value: f64,
    },
    /// A joint angle is NaN or infinite.
    #[error("joint {joint}: flexion is not a finite number ({value} rad)")]
    NotFinite {
        /// Which joint.
        joint: JointName,
        /// The offending value, radians.
        value: f64,
    },
}
