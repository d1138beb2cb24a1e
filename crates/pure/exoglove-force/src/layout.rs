//! Where the fingers are: the hand frame, each finger's base and flexion
//! plane, its phalanx lengths and thickness; and the paper's rule for phalanx
//! lengths from the calibrated linkages.
//!
//! **The hand frame** (mm): origin at the centre of the index finger's MP
//! joint; `x` distal along the extended index finger, `y` palmar (the side the
//! fingers flex towards), `z` radial (towards the thumb). The same frame serves
//! a left or a right hand, so a scene written for one fits the other.
//!
//! Each finger flexes in a plane through its base spanned by `direction` (the
//! finger extended) and `palmar` (where flexion turns it). Positive flexion
//! turns `direction` towards `palmar`, as the paper's theta does.

use crate::error::{ForceError, invalid};
use crate::vec3::{Vec3, dot, norm, scale, sub};
use exoglove_core::{Geometry, PhalanxRule};
use std::collections::BTreeMap;

/// The length of the glove's base between the two axes of a joint mount, mm
/// (paper, last section: "The distance between the two axes of base is 10mm");
/// [`PhalanxRule::PAPER`]'s base.
pub const PAPER_BASE_MM: f64 = PhalanxRule::PAPER.base_mm;

/// The paper's index finger: MP phalanx 42.96 mm, PIP phalanx 24.2 mm, DIP
/// phalanx 16.72 mm (last section of the paper, from Table 1).
pub const PAPER_INDEX_PHALANX_MM: [f64; 3] = [42.96, 24.2, 16.72];

/// Ratio of the DIP (distal) phalanx to the PIP (middle) phalanx. The paper
/// derives the distal length "according to the length of MP and PIP phalange
/// and the ratio \[8\]" without printing the ratio; this is the ratio of its
/// own figures, 16.72 / 24.2 ([`PhalanxRule::PAPER`]'s ratio).
pub const PAPER_DIP_TO_PIP_RATIO: f64 = PhalanxRule::PAPER.dip_to_pip_ratio;

/// Phalanx lengths (after MP, after PIP, after DIP), mm, by the paper's rule
/// ([`PhalanxRule::PAPER`], the core's single statement of it):
/// MP phalanx = `h4(PIP) + h2(MP) + base`, PIP phalanx = `h4(DIP) + h2(PIP) +
/// base`, DIP phalanx = [`PAPER_DIP_TO_PIP_RATIO`] x PIP phalanx. Unchecked
/// (no error path); [`PhalanxRule::lengths_mm`] errors on invalid lengths.
///
/// Caveat: posture data determine only `(r1, r2, phi)` of each joint, not
/// `h2` and `h4` (the model depends on h1..h4 only through those three), so these
/// lengths inherit that ambiguity (about +-2 mm inside the paper's PIP bounds).
/// Use a ruler value in the scene's `[hand]` table when it is known better.
///
/// ```
/// use exoglove_core::Geometry;
/// let l = exoglove_force::phalanx_lengths_mm(
///     &Geometry::PAPER_INDEX_MP, &Geometry::PAPER_INDEX_PIP, &Geometry::PAPER_INDEX_DIP);
/// assert!((l[0] - 42.96).abs() < 0.01 && (l[1] - 24.2).abs() < 0.02 && (l[2] - 16.72).abs() < 0.02);
/// ```
pub fn phalanx_lengths_mm(mp: &Geometry, pip: &Geometry, dip: &Geometry) -> [f64; 3] {
    let l = PhalanxRule::PAPER.lengths_unchecked_mm(Some(&mp.h_mm), &pip.h_mm, &dip.h_mm);
    let Some(proximal) = l.mp_mm else {
        unreachable!("the rule gives an MP phalanx whenever an MP joint is given")
    };
    [proximal, l.pip_mm, l.dip_mm]
}

/// One finger's place in the hand frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FingerLayout {
    /// Centre of the finger's most proximal measured joint, mm.
    pub base_mm: Vec3,
    /// Unit direction of the extended finger.
    pub direction: Vec3,
    /// Unit direction flexion turns towards, perpendicular to `direction`.
    pub palmar: Vec3,
    /// Length of the phalanx after the MP, PIP and DIP joint, mm (the last one
    /// ends at the fingertip). A joint the glove does not measure is rigid at
    /// zero flexion; its phalanx still counts once the chain has started.
    pub phalanx_mm: [f64; 3],
    /// Half the finger's thickness: phalanges are capsules of this radius
    /// around the bone line, mm.
    pub radius_mm: f64,
}

impl FingerLayout {
    /// Checks finiteness, positive lengths, and orthonormalises `palmar`
    /// against `direction` (Gram-Schmidt); both are returned as unit vectors.
    pub fn validated(&self, finger: &str) -> Result<FingerLayout, ForceError> {
        let loc = format!("hand.{finger}");
        for (field, v) in [
            ("base_mm", self.base_mm),
            ("direction", self.direction),
            ("palmar", self.palmar),
        ] {
            if v.iter().any(|x| !x.is_finite()) {
                return Err(invalid(&loc, field, format!("{v:?}"), "must be finite"));
            }
        }
        for l in self.phalanx_mm {
            if !(l.is_finite() && l > 0.0) {
                return Err(invalid(
                    &loc,
                    "phalanx_mm",
                    format!("{:?}", self.phalanx_mm),
                    "every length must be > 0",
                ));
            }
        }
        if !(self.radius_mm.is_finite() && self.radius_mm > 0.0) {
            return Err(invalid(&loc, "radius_mm", self.radius_mm, "must be > 0"));
        }
        let nd = norm(self.direction);
        if nd < 1e-9 {
            return Err(invalid(
                &loc,
                "direction",
                format!("{:?}", self.direction),
                "must not be zero",
            ));
        }
        let d = scale(self.direction, 1.0 / nd);
        let p = sub(self.palmar, scale(d, dot(self.palmar, d)));
        let np = norm(p);
        if np < 1e-6 * norm(self.palmar).max(1e-300) || np < 1e-9 {
            return Err(invalid(
                &loc,
                "palmar",
                format!("{:?}", self.palmar),
                "must not be parallel to direction",
            ));
        }
        Ok(FingerLayout {
            direction: d,
            palmar: scale(p, 1.0 / np),
            ..self.clone()
        })
    }
}

/// Where every finger is.
#[derive(Debug, Clone, PartialEq)]
pub struct HandLayout {
    fingers: BTreeMap<String, FingerLayout>,
}

impl Default for HandLayout {
    /// An adult hand around the paper's index finger (phalanges 42.96, 24.2,
    /// 16.72 mm; the other fingers scaled from typical anthropometric ratios).
    /// The thumb sits palmar and radial of the index base and flexes across
    /// the palm (towards -z); its glove joints are `thumb.pip` (proximal
    /// phalanx, 32 mm) and `thumb.dip` (distal phalanx, 25 mm).
    fn default() -> Self {
        let straight = |base_mm: Vec3, phalanx_mm: [f64; 3], radius_mm: f64| FingerLayout {
            base_mm,
            direction: [1.0, 0.0, 0.0],
            palmar: [0.0, 1.0, 0.0],
            phalanx_mm,
            radius_mm,
        };
        let mut fingers = BTreeMap::new();
        fingers.insert(
            "index".to_owned(),
            straight([0.0, 0.0, 0.0], PAPER_INDEX_PHALANX_MM, 8.0),
        );
        fingers.insert(
            "middle".to_owned(),
            straight([2.0, 0.0, -20.0], [46.4, 27.6, 18.0], 8.0),
        );
        fingers.insert(
            "ring".to_owned(),
            straight([-2.0, 0.0, -39.0], [43.0, 26.0, 17.5], 7.5),
        );
        fingers.insert(
            "little".to_owned(),
            straight([-10.0, 0.0, -56.0], [34.0, 19.5, 16.0], 7.0),
        );
        fingers.insert(
            "thumb".to_owned(),
            FingerLayout {
                base_mm: [-10.0, 40.0, 45.0],
                direction: [1.0, 0.0, 0.0],
                palmar: [0.0, 0.0, -1.0],
                // The MP entry is unused: the glove measures the thumb's PIP and DIP.
                phalanx_mm: [45.0, 32.0, 25.0],
                radius_mm: 9.0,
            },
        );
        HandLayout { fingers }
    }
}

impl HandLayout {
    /// A layout with exactly these fingers (validated).
    pub fn new(
        fingers: impl IntoIterator<Item = (String, FingerLayout)>,
    ) -> Result<HandLayout, ForceError> {
        let mut map = BTreeMap::new();
        for (name, f) in fingers {
            let f = f.validated(&name)?;
            map.insert(name, f);
        }
        Ok(HandLayout { fingers: map })
    }

    /// The layout of `finger`.
    pub fn finger(&self, finger: &str) -> Option<&FingerLayout> {
        self.fingers.get(finger)
    }

    /// Replaces (or adds) one finger's layout (validated).
    pub fn set_finger(&mut self, finger: &str, layout: FingerLayout) -> Result<(), ForceError> {
        let f = layout.validated(finger)?;
        self.fingers.insert(finger.to_owned(), f);
        Ok(())
    }

    /// Finger names, sorted.
    pub fn finger_names(&self) -> impl Iterator<Item = &str> {
        self.fingers.keys().map(String::as_str)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_phalanx_lengths_from_table_1() {
        let l = phalanx_lengths_mm(
            &Geometry::PAPER_INDEX_MP,
            &Geometry::PAPER_INDEX_PIP,
            &Geometry::PAPER_INDEX_DIP,
        );
        // 10.5156 + 22.4404 + 10 = 42.956; 7.1270 + 7.0564 + 10 = 24.1834.
        assert!((l[0] - 42.956).abs() < 1e-9, "{l:?}");
        assert!((l[1] - 24.1834).abs() < 1e-9, "{l:?}");
        assert!((l[2] - 16.72).abs() < 0.02, "{l:?}");
    }

    #[test]
    fn phalanx_lengths_are_the_cores_rule_bit_for_bit() {
        let (mp, pip, dip) = (
            Geometry::new(35.0, [24.0, 21.75, 28.5, 12.25]),
            Geometry::new(30.0, [22.5, 7.375, 25.0, 10.125]),
            Geometry::new(25.0, [20.0, 7.0, 22.25, 6.875]),
        );
        let l = phalanx_lengths_mm(&mp, &pip, &dip);
        let c = PhalanxRule::PAPER
            .lengths_mm(Some(&mp.h_mm), &pip.h_mm, &dip.h_mm)
            .unwrap();
        let c = [c.mp_mm.unwrap(), c.pip_mm, c.dip_mm];
        assert_eq!(l.map(f64::to_bits), c.map(f64::to_bits));
        // And the sums as this function wrote them before the rule moved to core.
        let old_middle = dip.h_mm[3] + pip.h_mm[1] + PAPER_BASE_MM;
        let old = [
            pip.h_mm[3] + mp.h_mm[1] + PAPER_BASE_MM,
            old_middle,
            old_middle * PAPER_DIP_TO_PIP_RATIO,
        ];
        assert_eq!(l.map(f64::to_bits), old.map(f64::to_bits));
        assert_eq!(PAPER_BASE_MM.to_bits(), 10.0f64.to_bits());
        assert_eq!(
            PAPER_DIP_TO_PIP_RATIO.to_bits(),
            (16.72f64 / 24.2).to_bits()
        );
    }

    #[test]
    fn default_layout_is_valid_and_orthonormal() {
        let h = HandLayout::default();
        for name in ["thumb", "index", "middle", "ring", "little"] {
            let f = h.finger(name).unwrap().validated(name).unwrap();
            assert!((norm(f.direction) - 1.0).abs() < 1e-12);
            assert!(dot(f.direction, f.palmar).abs() < 1e-12);
        }
    }

    #[test]
    fn parallel_palmar_is_an_error() {
        let mut f = HandLayout::default().finger("index").unwrap().clone();
        f.palmar = [2.0, 0.0, 0.0];
        let e = f.validated("index").unwrap_err();
        assert!(e.to_string().contains("palmar"), "{e}");
    }
}
