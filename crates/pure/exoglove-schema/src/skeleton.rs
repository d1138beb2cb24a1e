//! The OpenXR hand skeleton on the wire (`exoglove run --skeleton openxr`):
//! the `skeleton` object of a `sample`, its OSC addresses and its CSV
//! columns. The poses come from `exoglove_skeleton` (conventions there and in
//! the README): hand space is right-handed, metres, origin at the wrist,
//! `+Y` up out of the back of the hand, `-Z` forward along the fingers;
//! each joint's `-Z` runs along its bone, `+Y` out of the back of the
//! finger; quaternions are `[x, y, z, w]`.

use exoglove_core::Hand;
use exoglove_skeleton::{HandPose, JOINT_COUNT, XrJoint};
use serde::{Deserialize, Serialize};

/// The value of `space`: OpenXR's hand joints (`XR_EXT_hand_tracking`).
pub const OPENXR_SPACE: &str = "openxr";

/// One joint of the skeleton.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkeletonJointMsg {
    /// The OpenXR joint name in lower case (`index_proximal`).
    pub name: String,
    /// Position in hand space, metres.
    pub position_m: [f64; 3],
    /// Orientation, unit quaternion `[x, y, z, w]`.
    pub orientation_xyzw: [f64; 4],
    /// Joint radius (centre to skin), metres.
    pub radius_m: f64,
    /// True when every flexion this pose depends on was measured this sample.
    pub measured: bool,
}

/// The `skeleton` object of a `sample`: 26 joints in `XrHandJointEXT` order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkeletonMsg {
    /// Always [`OPENXR_SPACE`].
    pub space: String,
    /// `left` or `right`.
    pub handedness: Hand,
    /// The 26 joints, palm first.
    pub joints: Vec<SkeletonJointMsg>,
}

impl SkeletonMsg {
    /// The wire form of `pose`.
    pub fn from_pose(pose: &HandPose) -> SkeletonMsg {
        SkeletonMsg {
            space: OPENXR_SPACE.to_owned(),
            handedness: pose.handedness,
            joints: XrJoint::ALL
                .iter()
                .map(|j| {
                    let p = pose.joint(*j);
                    // `+ 0.0` turns -0.0 into 0.0: the JSON reads `0.0`.
                    SkeletonJointMsg {
                        name: j.as_str().to_owned(),
                        position_m: p.position_m.map(|v| v + 0.0),
                        orientation_xyzw: p.orientation_xyzw.map(|v| v + 0.0),
                        radius_m: p.radius_m,
                        measured: p.measured,
                    }
                })
                .collect(),
        }
    }
}

/// `sample_json` (one tagged `sample` object, as
/// [`crate::sample_json`] makes it) with `"skeleton": skeleton`
/// added as its last member.
pub fn with_skeleton_json(sample_json: &str, skeleton: &SkeletonMsg) -> String {
    // Serialising this plain struct cannot fail.
    let skel = serde_json::to_string(skeleton).unwrap_or_default();
    let body = sample_json.strip_suffix('}').unwrap_or(sample_json);
    let mut out = String::with_capacity(body.len() + skel.len() + 16);
    out.push_str(body);
    out.push_str(",\"skeleton\":");
    out.push_str(&skel);
    out.push('}');
    out
}

/// The CSV columns of one joint, after its `xr.<joint>.` prefix.
pub const CSV_SUFFIXES: [&str; 9] = [
    "x_m", "y_m", "z_m", "qx", "qy", "qz", "qw", "radius_m", "measured",
];

/// Every skeleton CSV column, in order: `xr.<joint>.<suffix>` for the 26
/// joints in `XrHandJointEXT` order and each of [`CSV_SUFFIXES`].
pub fn csv_columns() -> Vec<String> {
    let mut v = Vec::with_capacity(JOINT_COUNT * CSV_SUFFIXES.len());
    for j in XrJoint::ALL {
        for s in CSV_SUFFIXES {
            v.push(format!("xr.{j}.{s}"));
        }
    }
    v
}

/// The OSC address of one joint's pose: `/exoglove/skeleton/<joint>`
/// (`/exoglove/<hand>/skeleton/<joint>` when `prefix` is `Some(hand)`).
pub fn osc_address(prefix: Option<&str>, joint: XrJoint) -> String {
    match prefix {
        Some(p) => format!("/exoglove/{p}/skeleton/{joint}"),
        None => format!("/exoglove/skeleton/{joint}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{JointValue, Message, SampleMsg, sample_json};
    use exoglove_core::{Angle, HandPhalanges, JointName};
    use exoglove_force::HandLayout;
    use exoglove_skeleton::{RestPose, SkeletonModel};
    use std::collections::BTreeMap;

    pub(crate) fn pose() -> HandPose {
        let m = SkeletonModel::new(
            &HandLayout::default(),
            &HandPhalanges::new(),
            &RestPose::default(),
        )
        .unwrap();
        let a = BTreeMap::from([(JointName::parse("index.mp").unwrap(), Angle::from_deg(30.0))]);
        m.pose(Hand::Left, &a).unwrap()
    }

    #[test]
    fn the_skeleton_joins_the_sample_and_parses_back() {
        let sample = SampleMsg {
            session: 1,
            seq: 7,
            device_time_us: 1,
            capture_ns: 2,
            publish_ns: 3,
            joints: BTreeMap::from([(
                "index.mp".to_owned(),
                JointValue {
                    theta_rad: 0.5,
                    alpha_rad: 1.0,
                    ok: true,
                },
            )]),
            forces_n: vec![0.25],
            force: None,
        };
        let skel = SkeletonMsg::from_pose(&pose());
        let json = with_skeleton_json(&sample_json(&sample), &skel);
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(v["type"], "sample");
        assert_eq!(v["skeleton"]["space"], "openxr");
        assert_eq!(v["skeleton"]["handedness"], "left");
        assert_eq!(v["skeleton"]["joints"].as_array().unwrap().len(), 26);
        assert_eq!(v["skeleton"]["joints"][10]["name"], "index_tip");
        let back: SkeletonMsg = serde_json::from_value(v["skeleton"].clone()).unwrap();
        assert_eq!(back, skel);
        // Clients that know nothing of the skeleton still read the sample.
        let Message::Sample(s) = serde_json::from_str::<Message>(&json).unwrap() else {
            panic!("not a sample")
        };
        assert_eq!(s, sample);
    }

    #[test]
    fn csv_columns_carry_units() {
        let c = csv_columns();
        assert_eq!(c.len(), 26 * 9);
        assert_eq!(c[0], "xr.palm.x_m");
        assert_eq!(c[9 * 10 + 7], "xr.index_tip.radius_m");
        assert_eq!(
            osc_address(Some("left"), XrJoint::IndexTip),
            "/exoglove/left/skeleton/index_tip"
        );
    }
}
