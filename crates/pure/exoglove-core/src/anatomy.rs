//! The hand's vocabulary, one for every crate: hands, fingers, joint kinds,
//! joint names (`index.pip`) and a hand's joint names (`left.index.pip`),
//! and the DIP-PIP coupling of Eq 16.
//!
//! Names are lower case on every edge (TOML, JSON, CSV, OSC addresses):
//! hands `left`, `right`; fingers `thumb`, `index`, `middle`, `ring`,
//! `little`; joints `mp`, `pip`, `dip`; a joint name is `finger.joint`, and
//! with its hand `hand.finger.joint`.

use crate::angle::Angle;
use std::fmt;

/// Eq 16 (Lee and Rim): `theta_DIP = 0.46 theta_PIP + 0.083 theta_PIP^2`,
/// with both angles in **radians**. (Read in degrees the formula gives
/// 713 deg at 90 deg, which is absurd; in radians it gives 53.13 deg.)
pub fn dip_from_pip(theta_pip: Angle) -> Angle {
    let t = theta_pip.rad();
    Angle::from_rad(0.46 * t + 0.083 * t * t)
}

/// Which hand: a glove's handedness, the key of a two-glove run's streams,
/// profiles and commands. Written `left` or `right` on every edge.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Hand {
    /// The left hand.
    Left,
    /// The right hand.
    Right,
}

impl Hand {
    /// Both hands, left first.
    pub const ALL: [Hand; 2] = [Hand::Left, Hand::Right];

    /// `left` or `right`.
    pub fn as_str(self) -> &'static str {
        match self {
            Hand::Left => "left",
            Hand::Right => "right",
        }
    }

    /// The hand named `s` (`left` or `right`, lower case).
    pub fn parse(s: &str) -> Option<Hand> {
        Hand::ALL.into_iter().find(|h| h.as_str() == s)
    }

    /// The other hand (a mirror image).
    pub fn other(self) -> Hand {
        match self {
            Hand::Left => Hand::Right,
            Hand::Right => Hand::Left,
        }
    }
}

impl fmt::Display for Hand {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A hand that is not `left` or `right`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("hand {got:?}: expected \"left\" or \"right\"")]
pub struct BadHand {
    /// What was given.
    pub got: String,
}

impl std::str::FromStr for Hand {
    type Err = BadHand;
    fn from_str(s: &str) -> Result<Hand, BadHand> {
        Hand::parse(s).ok_or_else(|| BadHand { got: s.to_owned() })
    }
}

/// A finger, thumb to little finger (the order of [`Finger::ALL`], which is
/// also the order of `Ord`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Finger {
    /// The thumb.
    Thumb,
    /// The index finger.
    Index,
    /// The middle finger.
    Middle,
    /// The ring finger.
    Ring,
    /// The little finger.
    Little,
}

impl Finger {
    /// Every finger, thumb first.
    pub const ALL: [Finger; 5] = [
        Finger::Thumb,
        Finger::Index,
        Finger::Middle,
        Finger::Ring,
        Finger::Little,
    ];

    /// `thumb`, `index`, `middle`, `ring` or `little`.
    pub fn as_str(self) -> &'static str {
        match self {
            Finger::Thumb => "thumb",
            Finger::Index => "index",
            Finger::Middle => "middle",
            Finger::Ring => "ring",
            Finger::Little => "little",
        }
    }

    /// The finger named `s` (lower case, as [`Finger::as_str`] writes it).
    pub fn parse(s: &str) -> Option<Finger> {
        Finger::ALL.into_iter().find(|f| f.as_str() == s)
    }
}

impl fmt::Display for Finger {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Which joint of a finger, proximal to distal (the order of `Ord`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum JointKind {
    /// Metacarpophalangeal.
    Mp,
    /// Proximal interphalangeal.
    Pip,
    /// Distal interphalangeal.
    Dip,
}

impl JointKind {
    /// Every joint kind, proximal first.
    pub const ALL: [JointKind; 3] = [JointKind::Mp, JointKind::Pip, JointKind::Dip];

    /// `mp`, `pip` or `dip`.
    pub fn as_str(self) -> &'static str {
        match self {
            JointKind::Mp => "mp",
            JointKind::Pip => "pip",
            JointKind::Dip => "dip",
        }
    }

    /// The joint kind named `s` (`mp`, `pip` or `dip`, lower case).
    pub fn parse(s: &str) -> Option<JointKind> {
        JointKind::ALL.into_iter().find(|k| k.as_str() == s)
    }
}

impl fmt::Display for JointKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A joint of the hand, `finger.joint` (e.g. `index.pip`). Orders by finger,
/// then proximal to distal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct JointName {
    /// The finger.
    pub finger: Finger,
    /// Which of its joints.
    pub kind: JointKind,
}

impl JointName {
    /// The joint `kind` of `finger`.
    pub const fn new(finger: Finger, kind: JointKind) -> JointName {
        JointName { finger, kind }
    }

    /// Parses `finger.joint` in lower case (`index.pip`); `None` for anything
    /// else (an unknown finger or joint, another case, a missing dot).
    pub fn parse(s: &str) -> Option<JointName> {
        let (finger, kind) = s.split_once('.')?;
        Some(JointName {
            finger: Finger::parse(finger)?,
            kind: JointKind::parse(kind)?,
        })
    }
}

impl fmt::Display for JointName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.finger, self.kind)
    }
}

/// A joint of one hand, `hand.finger.joint` (e.g. `left.index.pip`): the
/// names of a two-glove run's streams and commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct HandJoint {
    /// The hand.
    pub hand: Hand,
    /// The joint of that hand.
    pub joint: JointName,
}

impl HandJoint {
    /// The joint `joint` of `hand`.
    pub const fn new(hand: Hand, joint: JointName) -> HandJoint {
        HandJoint { hand, joint }
    }

    /// Parses `hand.finger.joint` in lower case (`left.index.pip`); `None`
    /// for anything else.
    pub fn parse(s: &str) -> Option<HandJoint> {
        let (hand, joint) = s.split_once('.')?;
        Some(HandJoint {
            hand: Hand::parse(hand)?,
            joint: JointName::parse(joint)?,
        })
    }

    /// Splits a name that may start with a hand (`left.index.pip` or
    /// `left.anything`) into the hand and the rest; `None` when it starts
    /// with no hand.
    pub fn split_hand(s: &str) -> Option<(Hand, &str)> {
        let (hand, rest) = s.split_once('.')?;
        Some((Hand::parse(hand)?, rest))
    }

    /// `name` with `hand.` before it: the stream's spelling of any name
    /// (a joint, a muscle channel) of one hand in a two-glove run.
    pub fn qualify(hand: Hand, name: &str) -> String {
        format!("{}.{name}", hand.as_str())
    }
}

impl fmt::Display for HandJoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.hand, self.joint)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq16_in_radians_matches_the_paper_figures() {
        // DIP flexion 15.10, 32.82, 53.13 deg at PIP 30, 60, 90 deg.
        for (pip, dip) in [(30.0, 15.10), (60.0, 32.82), (90.0, 53.13)] {
            let got = dip_from_pip(Angle::from_deg(pip)).deg();
            assert!((got - dip).abs() < 0.005, "pip {pip}: {got}");
        }
    }

    #[test]
    fn every_name_parses_back_and_nothing_else_does() {
        for finger in Finger::ALL {
            for kind in JointKind::ALL {
                let n = JointName::new(finger, kind);
                assert_eq!(JointName::parse(&n.to_string()), Some(n));
            }
        }
        for bad in [
            "index",
            "index.",
            ".pip",
            "Index.pip",
            "index.PIP",
            "index.mcp",
            "toe.pip",
            "index.pip.x",
            "index pip",
            "",
        ] {
            assert_eq!(JointName::parse(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn names_order_by_finger_then_proximal_to_distal() {
        let mut v = [
            JointName::parse("middle.mp").unwrap(),
            JointName::parse("index.dip").unwrap(),
            JointName::parse("thumb.pip").unwrap(),
            JointName::parse("index.mp").unwrap(),
        ];
        v.sort();
        let s: Vec<String> = v.iter().map(ToString::to_string).collect();
        assert_eq!(s, ["thumb.pip", "index.mp", "index.dip", "middle.mp"]);
    }
    #[test]
    fn hands_and_hand_joints_parse_back_and_nothing_else_does() {
        for hand in Hand::ALL {
            assert_eq!(Hand::parse(hand.as_str()), Some(hand));
            assert_eq!(hand.as_str().parse::<Hand>(), Ok(hand));
            assert_eq!(hand.other().other(), hand);
            for finger in Finger::ALL {
                for kind in JointKind::ALL {
                    let j = HandJoint::new(hand, JointName::new(finger, kind));
                    assert_eq!(HandJoint::parse(&j.to_string()), Some(j));
                    assert_eq!(
                        HandJoint::split_hand(&j.to_string()),
                        Some((hand, j.joint.to_string().as_str()))
                    );
                }
            }
        }
        for bad in ["Left", "LEFT", "l", "", "both", " left"] {
            assert_eq!(Hand::parse(bad), None, "{bad:?}");
            assert!(
                bad.parse::<Hand>()
                    .unwrap_err()
                    .to_string()
                    .contains("left")
            );
        }
        for bad in [
            "index.pip",
            "left.index",
            "left..pip",
            "right.index.pip.x",
            "up.index.pip",
        ] {
            assert_eq!(HandJoint::parse(bad), None, "{bad:?}");
        }
        assert_eq!(HandJoint::split_hand("index.pip"), None);
        assert_eq!(
            HandJoint::qualify(Hand::Left, "index.pip"),
            "left.index.pip"
        );
    }
}
