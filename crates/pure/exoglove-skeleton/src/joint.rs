//! The 26 joints of `XR_EXT_hand_tracking` (`XrHandJointEXT`), in the
//! specification's order and with its names.

use exoglove_core::Finger;
use std::fmt;

/// Number of joints of the OpenXR hand (`XR_HAND_JOINT_COUNT_EXT`).
pub const JOINT_COUNT: usize = 26;

/// A joint of the OpenXR hand. The discriminant is the `XrHandJointEXT`
/// value; [`XrJoint::ALL`] lists them in that order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[allow(missing_docs)] // the variants are the specification's names
pub enum XrJoint {
    Palm = 0,
    Wrist = 1,
    ThumbMetacarpal = 2,
    ThumbProximal = 3,
    ThumbDistal = 4,
    ThumbTip = 5,
    IndexMetacarpal = 6,
    IndexProximal = 7,
    IndexIntermediate = 8,
    IndexDistal = 9,
    IndexTip = 10,
    MiddleMetacarpal = 11,
    MiddleProximal = 12,
    MiddleIntermediate = 13,
    MiddleDistal = 14,
    MiddleTip = 15,
    RingMetacarpal = 16,
    RingProximal = 17,
    RingIntermediate = 18,
    RingDistal = 19,
    RingTip = 20,
    LittleMetacarpal = 21,
    LittleProximal = 22,
    LittleIntermediate = 23,
    LittleDistal = 24,
    LittleTip = 25,
}

use XrJoint::*;

impl XrJoint {
    /// Every joint, in `XrHandJointEXT` order (palm first, little tip last).
    pub const ALL: [XrJoint; JOINT_COUNT] = [
        Palm,
        Wrist,
        ThumbMetacarpal,
        ThumbProximal,
        ThumbDistal,
        ThumbTip,
        IndexMetacarpal,
        IndexProximal,
        IndexIntermediate,
        IndexDistal,
        IndexTip,
        MiddleMetacarpal,
        MiddleProximal,
        MiddleIntermediate,
        MiddleDistal,
        MiddleTip,
        RingMetacarpal,
        RingProximal,
        RingIntermediate,
        RingDistal,
        RingTip,
        LittleMetacarpal,
        LittleProximal,
        LittleIntermediate,
        LittleDistal,
        LittleTip,
    ];

    /// The `XrHandJointEXT` value (0 for the palm .. 25 for the little tip).
    pub fn index(self) -> usize {
        self as usize
    }

    /// The specification's name in lower case without prefix and suffix:
    /// `XR_HAND_JOINT_INDEX_PROXIMAL_EXT` is `index_proximal`.
    pub fn as_str(self) -> &'static str {
        NAMES[self.index()]
    }

    /// The joint named `s` (as [`XrJoint::as_str`] writes it).
    pub fn parse(s: &str) -> Option<XrJoint> {
        XrJoint::ALL.into_iter().find(|j| j.as_str() == s)
    }

    /// The finger this joint belongs to (`None` for the palm and the wrist).
    pub fn finger(self) -> Option<Finger> {
        match self.index() {
            0 | 1 => None,
            2..=5 => Some(Finger::Thumb),
            6..=10 => Some(Finger::Index),
            11..=15 => Some(Finger::Middle),
            16..=20 => Some(Finger::Ring),
            _ => Some(Finger::Little),
        }
    }

    /// The joints of `finger`, proximal first: metacarpal, (proximal,
    /// intermediate for the four fingers / proximal for the thumb), distal, tip.
    pub fn of_finger(finger: Finger) -> &'static [XrJoint] {
        match finger {
            Finger::Thumb => &XrJoint::ALL[2..6],
            Finger::Index => &XrJoint::ALL[6..11],
            Finger::Middle => &XrJoint::ALL[11..16],
            Finger::Ring => &XrJoint::ALL[16..21],
            Finger::Little => &XrJoint::ALL[21..26],
        }
    }

    /// Whether this is a fingertip (`*_tip`).
    pub fn is_tip(self) -> bool {
        matches!(self, ThumbTip | IndexTip | MiddleTip | RingTip | LittleTip)
    }
}

const NAMES: [&str; JOINT_COUNT] = [
    "palm",
    "wrist",
    "thumb_metacarpal",
    "thumb_proximal",
    "thumb_distal",
    "thumb_tip",
    "index_metacarpal",
    "index_proximal",
    "index_intermediate",
    "index_distal",
    "index_tip",
    "middle_metacarpal",
    "middle_proximal",
    "middle_intermediate",
    "middle_distal",
    "middle_tip",
    "ring_metacarpal",
    "ring_proximal",
    "ring_intermediate",
    "ring_distal",
    "ring_tip",
    "little_metacarpal",
    "little_proximal",
    "little_intermediate",
    "little_distal",
    "little_tip",
];

impl fmt::Display for XrJoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_and_names_are_the_specifications() {
        for (i, j) in XrJoint::ALL.into_iter().enumerate() {
            assert_eq!(j.index(), i);
            assert_eq!(XrJoint::parse(j.as_str()), Some(j));
        }
        assert_eq!(XrJoint::ALL[7].as_str(), "index_proximal");
        assert_eq!(XrJoint::ALL[25].as_str(), "little_tip");
        for f in Finger::ALL {
            let js = XrJoint::of_finger(f);
            assert!(js.iter().all(|j| j.finger() == Some(f)));
            assert!(js.last().is_some_and(|j| j.is_tip()));
            assert_eq!(js.iter().filter(|j| j.is_tip()).count(), 1);
        }
        assert_eq!(Palm.finger(), None);
        assert_eq!(XrJoint::parse("index.pip"), None);
    }
}
