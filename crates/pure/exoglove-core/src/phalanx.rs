//! Phalanx lengths from the calibrated linkages: the paper's rule, in one
//! place.
//!
//! Sun, Bao et al., last section: "The distance between the two axes of base
//! is 10mm. The length of MP Phalange, 42.96mm, is the sum of h4 for PIP
//! joint, h2 for MP joint and the base length. The length of PIP Phalange,
//! 24.2mm, is the sum of h4 for DIP joint, h2 for PIP joint and the base
//! length. [...] The length of DIP phalange, 16.72mm, can be calculated
//! according to the length of MP and PIP phalange and the ratio \[8\]."
//!
//! So a phalanx spanned by two linkages is `h4(distal joint) + h2(proximal
//! joint) + base`, and the distal phalanx, which no linkage spans, is a ratio
//! times the middle one. The paper does not print the ratio; [`PhalanxRule::PAPER`]
//! takes the ratio of its own figures, 16.72 / 24.2.
//!
//! Caveat: posture data determine only `(r1, r2, phi)` of each joint, not
//! `h2` and `h4` (the model depends on h1..h4 only through those three), so
//! these lengths inherit that ambiguity.

use crate::anatomy::{Finger, JointKind, JointName};
use crate::error::ModelError;
use std::collections::BTreeMap;

/// Phalanx lengths of every finger of a hand that has them, by finger: the
/// one typed map every crate builds with [`PhalanxRule::hand_mm`].
pub type HandPhalanges = BTreeMap<Finger, PhalanxLengths>;

/// The constants of the rule: the base between the two axes of a joint
/// mount, and the distal-to-middle phalanx ratio.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhalanxRule {
    /// Distance between the two axes of a base, mm (paper: 10).
    pub base_mm: f64,
    /// DIP (distal) phalanx = this times the PIP (middle) phalanx.
    pub dip_to_pip_ratio: f64,
}

/// Phalanx lengths of one finger, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhalanxLengths {
    /// MP (proximal) phalanx, `h4(PIP) + h2(MP) + base`; `None` without an MP
    /// joint (the paper's thumb has PIP and DIP only).
    pub mp_mm: Option<f64>,
    /// PIP (middle) phalanx, `h4(DIP) + h2(PIP) + base`.
    pub pip_mm: f64,
    /// DIP (distal) phalanx, `dip_to_pip_ratio x` the PIP phalanx.
    pub dip_mm: f64,
}

impl PhalanxRule {
    /// The paper's constants: base 10 mm; ratio 16.72 / 24.2 = 0.6909, which
    /// reproduces its DIP figure (it takes the ratio from An et al. \[8\]
    /// without printing it).
    pub const PAPER: PhalanxRule = PhalanxRule {
        base_mm: 10.0,
        dip_to_pip_ratio: 16.72 / 24.2,
    };

    /// Phalanx lengths from the `[h1, h2, h3, h4]` (mm) of a finger's joints
    /// (`mp_h_mm` absent for a finger without an MP linkage): MP phalanx =
    /// `h4(PIP) + h2(MP) + base`, PIP phalanx = `h4(DIP) + h2(PIP) + base`,
    /// DIP phalanx = `dip_to_pip_ratio x` PIP phalanx (paper, last section).
    ///
    /// Errors with [`ModelError::InvalidPhalanx`] when a length is not finite
    /// and positive (NaN or negative `h`, a negative base or ratio).
    ///
    /// ```
    /// use exoglove_core::{Geometry, PhalanxRule};
    /// // Table 1 of the paper, index finger.
    /// let l = PhalanxRule::PAPER.lengths_mm(
    ///     Some(&Geometry::PAPER_INDEX_MP.h_mm),
    ///     &Geometry::PAPER_INDEX_PIP.h_mm,
    ///     &Geometry::PAPER_INDEX_DIP.h_mm,
    /// )?;
    /// assert!((l.mp_mm.unwrap() - 42.96).abs() < 0.01); // paper: 42.96 mm
    /// assert!((l.pip_mm - 24.2).abs() < 0.02); // paper: 24.2 mm
    /// assert!((l.dip_mm - 16.72).abs() < 0.02); // paper: 16.72 mm
    /// # Ok::<(), exoglove_core::ModelError>(())
    /// ```
    pub fn lengths_mm(
        &self,
        mp_h_mm: Option<&[f64; 4]>,
        pip_h_mm: &[f64; 4],
        dip_h_mm: &[f64; 4],
    ) -> Result<PhalanxLengths, ModelError> {
        self.lengths_unchecked_mm(mp_h_mm, pip_h_mm, dip_h_mm)
            .validated()
    }

    /// The arithmetic of [`lengths_mm`](Self::lengths_mm) without its check:
    /// for callers whose API has no error path (a length may come out zero,
    /// negative or NaN on such input). Prefer `lengths_mm`.
    pub fn lengths_unchecked_mm(
        &self,
        mp_h_mm: Option<&[f64; 4]>,
        pip_h_mm: &[f64; 4],
        dip_h_mm: &[f64; 4],
    ) -> PhalanxLengths {
        // A phalanx spanned by two linkages: h4 of the distal joint's linkage
        // plus h2 of the proximal one's plus the base between them.
        let spanned =
            |proximal: &[f64; 4], distal: &[f64; 4]| distal[3] + proximal[1] + self.base_mm;
        let pip_mm = spanned(pip_h_mm, dip_h_mm);
        PhalanxLengths {
            mp_mm: mp_h_mm.map(|mp| spanned(mp, pip_h_mm)),
            pip_mm,
            dip_mm: pip_mm * self.dip_to_pip_ratio,
        }
    }
}

impl PhalanxRule {
    /// Phalanx lengths of a whole hand from its joints' `[h1, h2, h3, h4]`
    /// (mm): every finger with both a PIP and a DIP joint gets
    /// [`lengths_mm`](Self::lengths_mm) (with its MP joint when it has one);
    /// other fingers are absent. A joint given twice counts once, the last.
    pub fn hand_mm<'a, I>(&self, joints: I) -> Result<HandPhalanges, ModelError>
    where
        I: IntoIterator<Item = (JointName, &'a [f64; 4])>,
    {
        let by_joint: BTreeMap<JointName, &[f64; 4]> = joints.into_iter().collect();
        let mut out = HandPhalanges::new();
        for finger in Finger::ALL {
            let h = |kind| by_joint.get(&JointName::new(finger, kind)).copied();
            if let (Some(pip), Some(dip)) = (h(JointKind::Pip), h(JointKind::Dip)) {
                out.insert(finger, self.lengths_mm(h(JointKind::Mp), pip, dip)?);
            }
        }
        Ok(out)
    }
}

impl Default for PhalanxRule {
    /// [`PhalanxRule::PAPER`].
    fn default() -> Self {
        PhalanxRule::PAPER
    }
}

impl PhalanxLengths {
    /// The lengths by the joint whose phalanx they are (`mp` first, absent
    /// without an MP joint), mm.
    pub fn by_kind_mm(&self) -> impl Iterator<Item = (JointKind, f64)> + '_ {
        [
            (JointKind::Mp, self.mp_mm),
            (JointKind::Pip, Some(self.pip_mm)),
            (JointKind::Dip, Some(self.dip_mm)),
        ]
        .into_iter()
        .filter_map(|(k, v)| v.map(|v| (k, v)))
    }

    /// These lengths if every one is finite and positive, else
    /// [`ModelError::InvalidPhalanx`] naming the first that is not.
    pub fn validated(self) -> Result<Self, ModelError> {
        let all = [
            ("mp", "h4(PIP) + h2(MP) + base", self.mp_mm),
            ("pip", "h4(DIP) + h2(PIP) + base", Some(self.pip_mm)),
            ("dip", "dip_to_pip_ratio x PIP phalanx", Some(self.dip_mm)),
        ];
        for (phalanx, rule, value) in all {
            if let Some(value_mm) = value
                && !(value_mm.is_finite() && value_mm > 0.0)
            {
                return Err(ModelError::InvalidPhalanx {
                    phalanx,
                    rule,
                    value_mm,
                });
            }
        }
        Ok(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Geometry;
    use proptest::prelude::*;

    const MP: [f64; 4] = Geometry::PAPER_INDEX_MP.h_mm;
    const PIP: [f64; 4] = Geometry::PAPER_INDEX_PIP.h_mm;
    const DIP: [f64; 4] = Geometry::PAPER_INDEX_DIP.h_mm;

    #[test]
    fn table_1_index_finger() {
        let l = PhalanxRule::PAPER
            .lengths_mm(Some(&MP), &PIP, &DIP)
            .unwrap();
        // h4(PIP) + h2(MP) + 10 = 10.5156 + 22.4404 + 10 = 42.956 (paper: 42.96).
        assert!((l.mp_mm.unwrap() - 42.956).abs() < 1e-12, "{l:?}");
        // h4(DIP) + h2(PIP) + 10 = 7.1270 + 7.0564 + 10 = 24.1834 (the paper
        // prints 24.2, Table 1's rounding).
        assert!((l.pip_mm - 24.1834).abs() < 1e-12, "{l:?}");
        // 24.1834 x 16.72 / 24.2 = 16.7085 (paper: 16.72).
        assert!((l.dip_mm - 24.1834 * 16.72 / 24.2).abs() < 1e-12, "{l:?}");
        assert!((l.dip_mm - 16.72).abs() < 0.02, "{l:?}");
    }

    #[test]
    fn thumb_has_no_mp_phalanx() {
        let with = PhalanxRule::PAPER
            .lengths_mm(Some(&MP), &PIP, &DIP)
            .unwrap();
        let without = PhalanxRule::PAPER.lengths_mm(None, &PIP, &DIP).unwrap();
        assert_eq!(without.mp_mm, None);
        assert_eq!(without.pip_mm.to_bits(), with.pip_mm.to_bits());
        assert_eq!(without.dip_mm.to_bits(), with.dip_mm.to_bits());
    }

    #[test]
    fn invalid_lengths_are_errors_naming_the_phalanx() {
        let nan = [f64::NAN; 4];
        let e = PhalanxRule::PAPER
            .lengths_mm(Some(&nan), &PIP, &DIP)
            .unwrap_err();
        assert!(
            matches!(e, ModelError::InvalidPhalanx { phalanx: "mp", value_mm, .. } if value_mm.is_nan()),
            "{e:?}"
        );
        assert!(e.to_string().contains("mp phalanx"), "{e}");

        let zero = PhalanxRule {
            base_mm: 0.0,
            ..PhalanxRule::PAPER
        };
        let e = zero.lengths_mm(None, &[0.0; 4], &[0.0; 4]).unwrap_err();
        assert!(
            matches!(e, ModelError::InvalidPhalanx { phalanx: "pip", .. }),
            "{e:?}"
        );

        let negative_ratio = PhalanxRule {
            dip_to_pip_ratio: -0.5,
            ..PhalanxRule::PAPER
        };
        let e = negative_ratio.lengths_mm(None, &PIP, &DIP).unwrap_err();
        assert!(
            matches!(e, ModelError::InvalidPhalanx { phalanx: "dip", value_mm, .. } if value_mm < 0.0),
            "{e:?}"
        );

        // The unchecked arithmetic is the same rule.
        let u = zero.lengths_unchecked_mm(None, &[0.0; 4], &[0.0; 4]);
        assert_eq!(u.mp_mm, None);
        assert_eq!((u.pip_mm.to_bits(), u.dip_mm.to_bits()), (0, 0));
    }

    #[test]
    fn a_hand_gets_lengths_for_every_finger_with_pip_and_dip_and_only_those() {
        let (mp, pip, dip) = (
            Geometry::PAPER_INDEX_MP.h_mm,
            Geometry::PAPER_INDEX_PIP.h_mm,
            Geometry::PAPER_INDEX_DIP.h_mm,
        );
        let j = |s: &str| JointName::parse(s).unwrap();
        let hand = PhalanxRule::PAPER
            .hand_mm([
                (j("index.mp"), &mp),
                (j("index.pip"), &pip),
                (j("index.dip"), &dip),
                (j("thumb.pip"), &pip),
                (j("thumb.dip"), &dip),
                (j("middle.pip"), &pip), // no DIP: no lengths
            ])
            .unwrap();
        let fingers: Vec<Finger> = hand.keys().copied().collect();
        assert_eq!(fingers, [Finger::Thumb, Finger::Index]);
        let index = PhalanxRule::PAPER
            .lengths_mm(Some(&mp), &pip, &dip)
            .unwrap();
        assert_eq!(hand[&Finger::Index], index);
        assert_eq!(hand[&Finger::Thumb].mp_mm, None);
        let kinds: Vec<JointKind> = hand[&Finger::Thumb].by_kind_mm().map(|(k, _)| k).collect();
        assert_eq!(kinds, [JointKind::Pip, JointKind::Dip]);
        let nan = [f64::NAN; 4];
        let bad = PhalanxRule::PAPER.hand_mm([(j("ring.pip"), &nan), (j("ring.dip"), &nan)]);
        assert!(bad.is_err(), "{bad:?}");
    }

    proptest! {
        /// The rule term by term, and the checked and unchecked forms agree
        /// bit for bit on valid input.
        #[test]
        fn rule_term_by_term(
            mp in prop::array::uniform4(0.0..40.0f64),
            pip in prop::array::uniform4(0.0..40.0f64),
            dip in prop::array::uniform4(0.0..40.0f64),
            base_mm in 0.5..20.0f64,
            ratio in 0.1..2.0f64,
        ) {
            let rule = PhalanxRule { base_mm, dip_to_pip_ratio: ratio };
            let l = rule.lengths_mm(Some(&mp), &pip, &dip).unwrap();
            let u = rule.lengths_unchecked_mm(Some(&mp), &pip, &dip);
            prop_assert_eq!(l, u);
            prop_assert_eq!(l.mp_mm.map(f64::to_bits), Some((pip[3] + mp[1] + base_mm).to_bits()));
            prop_assert_eq!(l.pip_mm.to_bits(), (dip[3] + pip[1] + base_mm).to_bits());
            prop_assert_eq!(l.dip_mm.to_bits(), (l.pip_mm * ratio).to_bits());
        }
    }
}
