//! A whole finger: DIP postures from the PIP block angle (Eq 16), chaining
//! bounds from a calibrated neighbour, and phalanx lengths.
//!
//! The paper: index and middle fingers have MP, PIP and DIP joints
//! (l1 = 35, 30, 25 mm), the thumb PIP and DIP (35, 25 mm). Phalanx lengths:
//! MP phalanx = h4(PIP) + h2(MP) + base, PIP phalanx = h4(DIP) + h2(PIP) + base
//! (base 10 mm, the distance between the two axes of a base), DIP phalanx
//! from a ratio to the PIP phalanx (the rule itself is the core's
//! [`PhalanxRule`]).

use crate::error::CalibError;
use crate::problem::{Bounds, HParam, Posture};
use crate::report::JointCalibration;
use exoglove_core::anatomy::dip_from_pip;
use exoglove_core::{Angle, Finger, JointKind, JointName, PhalanxRule};
use std::collections::BTreeMap;

/// Link length l1 of the paper's index and middle finger joints, mm: MP 35,
/// PIP 30, DIP 25 (the paper's thumb has 35 mm at its PIP joint).
pub fn paper_l1_mm(joint: JointKind) -> f64 {
    match joint {
        JointKind::Mp => 35.0,
        JointKind::Pip => 30.0,
        JointKind::Dip => 25.0,
    }
}

/// A DIP posture recorded while the PIP joint rests on the block at
/// `pip_block`: the DIP flexion follows from Eq 16 (in radians).
pub fn dip_posture(pip_block: Angle, alpha_samples: Vec<Angle>) -> Posture {
    Posture {
        theta: dip_from_pip(pip_block),
        alpha_samples,
    }
}

/// Narrows `bounds` on `to` to the range of `from_param` in the calibration
/// `from` (its identifiability range, widened by `margin_mm`): the paper's
/// `h1(MP) ~ h3(PIP)` and `h3(DIP) ~ h1(PIP)`. Errors when the intersection is empty.
pub fn chain_bounds(
    joint: &str,
    bounds: Bounds,
    from: &JointCalibration,
    from_param: HParam,
    to: HParam,
    margin_mm: f64,
) -> Result<Bounds, CalibError> {
    if !(margin_mm.is_finite() && margin_mm >= 0.0) {
        return Err(CalibError::InvalidValue {
            joint: joint.to_owned(),
            field: "chain.margin_mm".into(),
            value: margin_mm,
            requirement: "must be finite and >= 0 mm".into(),
        });
    }
    let (rlo, rhi) = from.h_range_mm[from_param.index()];
    let (lo, hi) = bounds.h_mm[to.index()];
    let (nlo, nhi) = (lo.max(rlo - margin_mm), hi.min(rhi + margin_mm));
    if nlo >= nhi {
        return Err(CalibError::Infeasible {
            joint: joint.to_owned(),
            field: "bounds_mm",
            detail: format!(
                "chaining {} from {}.{} (range [{rlo:.4}, {rhi:.4}] mm, margin {margin_mm} mm) leaves nothing of [{lo}, {hi}] mm",
                to.name(),
                from.name,
                from_param.name()
            ),
        });
    }
    let mut out = bounds;
    out.h_mm[to.index()] = (nlo, nhi);
    Ok(out)
}

/// A length with the range implied by the identifiability report, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Length {
    /// From the returned `h`, mm.
    pub value_mm: f64,
    /// Every value consistent with equally good calibrations, mm.
    pub range_mm: (f64, f64),
}

/// Phalanx lengths of one finger.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phalanges {
    /// MP (proximal) phalanx: h4(PIP) + h2(MP) + base; `None` without an MP joint.
    pub mp: Option<Length>,
    /// PIP (middle) phalanx: h4(DIP) + h2(PIP) + base.
    pub pip: Length,
    /// DIP (distal) phalanx: ratio x PIP phalanx.
    pub dip: Length,
}

/// Phalanx lengths from calibrated joints (`mp` absent for the thumb), by the
/// core's [`PhalanxRule`] applied to the returned `h` and to the low and high
/// ends of each `h_range_mm` (every term of the rule grows with its `h`).
///
/// Unchecked: a zero base with zero `h` gives zero lengths, as before; use
/// [`hand_phalanges`] (or [`PhalanxRule::lengths_mm`]) for an error on
/// invalid lengths.
pub fn phalanges(
    mp: Option<&JointCalibration>,
    pip: &JointCalibration,
    dip: &JointCalibration,
    rule: &PhalanxRule,
) -> Phalanges {
    let apply = |h: fn(&JointCalibration) -> [f64; 4]| {
        rule.lengths_unchecked_mm(mp.map(h).as_ref(), &h(pip), &h(dip))
    };
    let value = apply(|c| c.geometry.h_mm);
    let lo = apply(|c| c.h_range_mm.map(|r| r.0));
    let hi = apply(|c| c.h_range_mm.map(|r| r.1));
    let length = |value_mm: f64, lo_mm: f64, hi_mm: f64| Length {
        value_mm,
        range_mm: (lo_mm, hi_mm),
    };
    Phalanges {
        mp: match (value.mp_mm, lo.mp_mm, hi.mp_mm) {
            (Some(v), Some(a), Some(b)) => Some(length(v, a, b)),
            _ => None,
        },
        pip: length(value.pip_mm, lo.pip_mm, hi.pip_mm),
        dip: length(value.dip_mm, lo.dip_mm, hi.dip_mm),
    }
}

/// Phalanx lengths with their ranges of every finger of a hand, by finger:
/// [`PhalanxRule::hand_mm`] applied to the returned `h` of the calibrated
/// joints and to the low and high ends of their `h_range_mm` (every term of
/// the rule grows with its `h`). A finger has lengths when it has both a PIP
/// and a DIP joint (its MP phalanx when it also has an MP joint); a joint
/// given twice counts once, the last.
///
/// Errors with [`CalibError::InvalidPhalanges`] naming the finger when a
/// length or a range end is not finite and positive.
pub fn hand_phalanges<'a, I>(
    joints: I,
    rule: &PhalanxRule,
) -> Result<BTreeMap<Finger, Phalanges>, CalibError>
where
    I: IntoIterator<Item = (JointName, &'a JointCalibration)>,
{
    let joints: Vec<(JointName, &JointCalibration)> = joints.into_iter().collect();
    let mut out = BTreeMap::new();
    for finger in Finger::ALL {
        let at = |h: fn(&JointCalibration) -> [f64; 4]| -> Vec<(JointName, [f64; 4])> {
            joints
                .iter()
                .filter(|(n, _)| n.finger == finger)
                .map(|(n, c)| (*n, h(c)))
                .collect()
        };
        let lengths = |h: &[(JointName, [f64; 4])]| {
            rule.hand_mm(h.iter().map(|(n, h)| (*n, h)))
                .map_err(|source| CalibError::InvalidPhalanges { finger, source })
                .map(|mut hand| hand.remove(&finger))
        };
        let value = lengths(&at(|c| c.geometry.h_mm))?;
        let lo = lengths(&at(|c| c.h_range_mm.map(|r| r.0)))?;
        let hi = lengths(&at(|c| c.h_range_mm.map(|r| r.1)))?;
        let (Some(value), Some(lo), Some(hi)) = (value, lo, hi) else {
            continue;
        };
        let length = |value_mm: f64, lo_mm: f64, hi_mm: f64| Length {
            value_mm,
            range_mm: (lo_mm, hi_mm),
        };
        out.insert(
            finger,
            Phalanges {
                mp: match (value.mp_mm, lo.mp_mm, hi.mp_mm) {
                    (Some(v), Some(a), Some(b)) => Some(length(v, a, b)),
                    _ => None,
                },
                pip: length(value.pip_mm, lo.pip_mm, hi.pip_mm),
                dip: length(value.dip_mm, lo.dip_mm, hi.dip_mm),
            },
        );
    }
    Ok(out)
}

impl Phalanges {
    /// The lengths by the joint whose phalanx they are (`mp` first, absent
    /// without an MP joint).
    pub fn by_kind(&self) -> impl Iterator<Item = (JointKind, Length)> + '_ {
        [
            (JointKind::Mp, self.mp),
            (JointKind::Pip, Some(self.pip)),
            (JointKind::Dip, Some(self.dip)),
        ]
        .into_iter()
        .filter_map(|(k, l)| l.map(|l| (k, l)))
    }

    /// The length of the phalanx of joint `kind` (`None` for an absent MP).
    pub fn of(&self, kind: JointKind) -> Option<Length> {
        match kind {
            JointKind::Mp => self.mp,
            JointKind::Pip => Some(self.pip),
            JointKind::Dip => Some(self.dip),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::Objective;
    use exoglove_core::{ConstraintReport, Geometry};

    fn cal(name: &str, g: Geometry, spread_mm: [f64; 4]) -> JointCalibration {
        let mut h_range_mm = [(0.0, 0.0); 4];
        for i in 0..4 {
            h_range_mm[i] = (g.h_mm[i] - spread_mm[i], g.h_mm[i] + 2.0 * spread_mm[i]);
        }
        JointCalibration {
            name: name.to_owned(),
            method: "test",
            objective: Objective::Minimax,
            geometry: g,
            identifiable: g.identifiable(),
            postures: Vec::new(),
            residuals: Vec::new(),
            e_max: Angle::ZERO,
            e_rms: Angle::ZERO,
            h_range_mm,
            constraints: ConstraintReport::of(&g),
            certificate: None,
            ga: None,
            two_posture: None,
        }
    }

    /// The values and ranges are the paper's sums, term by term, bit for bit
    /// (what `phalanges` computed before it called the core's rule).
    #[test]
    fn phalanges_are_the_papers_sums_with_ranges() {
        let mp = cal("index.mp", Geometry::PAPER_INDEX_MP, [0.1, 0.2, 0.3, 0.4]);
        let pip = cal("index.pip", Geometry::PAPER_INDEX_PIP, [0.5, 0.6, 0.7, 0.8]);
        let dip = cal("index.dip", Geometry::PAPER_INDEX_DIP, [0.9, 1.0, 1.1, 1.2]);
        let o = PhalanxRule {
            base_mm: 9.5,
            dip_to_pip_ratio: 0.7,
        };
        let p = phalanges(Some(&mp), &pip, &dip, &o);
        let sum = |a: &JointCalibration, ia: usize, b: &JointCalibration, ib: usize| Length {
            value_mm: a.geometry.h_mm[ia] + b.geometry.h_mm[ib] + o.base_mm,
            range_mm: (
                a.h_range_mm[ia].0 + b.h_range_mm[ib].0 + o.base_mm,
                a.h_range_mm[ia].1 + b.h_range_mm[ib].1 + o.base_mm,
            ),
        };
        let bits = |l: Length| [l.value_mm, l.range_mm.0, l.range_mm.1].map(f64::to_bits);
        let pipl = sum(&dip, 3, &pip, 1);
        assert_eq!(p.mp.map(bits), Some(bits(sum(&pip, 3, &mp, 1))));
        assert_eq!(bits(p.pip), bits(pipl));
        let k = o.dip_to_pip_ratio;
        assert_eq!(
            bits(p.dip),
            bits(Length {
                value_mm: k * pipl.value_mm,
                range_mm: (k * pipl.range_mm.0, k * pipl.range_mm.1),
            })
        );
        let thumb = phalanges(None, &pip, &dip, &o);
        assert_eq!(thumb.mp, None);
        assert_eq!(
            (bits(thumb.pip), bits(thumb.dip)),
            (bits(p.pip), bits(p.dip))
        );
    }

    #[test]
    fn the_papers_rule_gives_table_1() {
        let (mp, pip, dip) = (
            cal("index.mp", Geometry::PAPER_INDEX_MP, [0.0; 4]),
            cal("index.pip", Geometry::PAPER_INDEX_PIP, [0.0; 4]),
            cal("index.dip", Geometry::PAPER_INDEX_DIP, [0.0; 4]),
        );
        let p = phalanges(Some(&mp), &pip, &dip, &PhalanxRule::PAPER);
        // Table 1: 42.956 mm (paper 42.96), 24.1834 mm (paper 24.2), 16.7085 mm (paper 16.72).
        assert!((p.mp.unwrap().value_mm - 42.956).abs() < 1e-12);
        assert!((p.pip.value_mm - 24.1834).abs() < 1e-12);
        assert!((p.dip.value_mm - 16.72).abs() < 0.02);
    }

    /// The hand's lengths are the single-finger ones, bit for bit, keyed by
    /// finger; a finger without a DIP joint, and a label that is no hand
    /// joint, get none.
    #[test]
    fn a_hands_phalanges_are_each_fingers() {
        let j = |s: &str| JointName::parse(s).unwrap();
        let mp = cal("index.mp", Geometry::PAPER_INDEX_MP, [0.1, 0.2, 0.3, 0.4]);
        let pip = cal("index.pip", Geometry::PAPER_INDEX_PIP, [0.5, 0.6, 0.7, 0.8]);
        let dip = cal("index.dip", Geometry::PAPER_INDEX_DIP, [0.9, 1.0, 1.1, 1.2]);
        let rule = PhalanxRule {
            base_mm: 9.5,
            dip_to_pip_ratio: 0.7,
        };
        let hand = hand_phalanges(
            [
                (j("middle.pip"), &pip),
                (j("index.dip"), &dip),
                (j("thumb.pip"), &pip),
                (j("index.mp"), &mp),
                (j("thumb.dip"), &dip),
                (j("index.pip"), &pip),
            ],
            &rule,
        )
        .unwrap();
        let fingers: Vec<Finger> = hand.keys().copied().collect();
        assert_eq!(fingers, [Finger::Thumb, Finger::Index]);
        assert_eq!(
            hand[&Finger::Index],
            phalanges(Some(&mp), &pip, &dip, &rule)
        );
        assert_eq!(hand[&Finger::Thumb], phalanges(None, &pip, &dip, &rule));
        let kinds: Vec<JointKind> = hand[&Finger::Thumb].by_kind().map(|(k, _)| k).collect();
        assert_eq!(kinds, [JointKind::Pip, JointKind::Dip]);
        assert_eq!(
            hand[&Finger::Index].of(JointKind::Mp),
            hand[&Finger::Index].mp
        );
        assert_eq!(hand[&Finger::Thumb].of(JointKind::Mp), None);
    }

    #[test]
    fn an_invalid_phalanx_is_an_error_naming_the_finger() {
        let j = |s: &str| JointName::parse(s).unwrap();
        let zero = cal("ring.pip", Geometry::new(30.0, [0.0; 4]), [0.0; 4]);
        let rule = PhalanxRule {
            base_mm: 0.0,
            ..PhalanxRule::PAPER
        };
        let e =
            hand_phalanges([(j("ring.pip"), &zero), (j("ring.dip"), &zero)], &rule).unwrap_err();
        assert!(
            matches!(
                e,
                CalibError::InvalidPhalanges {
                    finger: Finger::Ring,
                    source: exoglove_core::ModelError::InvalidPhalanx { phalanx: "pip", .. }
                }
            ),
            "{e:?}"
        );
        assert!(e.to_string().starts_with("ring phalanges: "), "{e}");
    }
}
