//! The hand's vocabulary, one for every crate: fingers, joint kinds and joint
//! names (`index.pip`), and the DIP-PIP coupling of Eq 16.
//!
//! Names are lower case on every edge (TOML, JSON, CSV, OSC addresses):
//! fingers `thumb`, `index`, `middle`, `ring`, `little`; joints `mp`, `pip`,
//! `dip`; a joint name is `finger.joint`.

use crate::angle::Angle;
use std::fmt;

/// Eq 16 (Lee and Rim): `theta_DIP = 0.46 theta_PIP + 0.083 theta_PIP^2`,
/// with both angles in **radians**. (Read in degrees the formula gives
/// 713 deg at 90 deg, which is absurd; in radians it gives 53.13 deg.)
pub fn dip_from_pip(theta_pip: Angle) -> Angle {
    let t = theta_pip.rad();
    Angle::from_rad(0.46 * t + 0.083 * t * t)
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
}
