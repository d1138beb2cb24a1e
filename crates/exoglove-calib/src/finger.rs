//! A whole finger: DIP postures from the PIP block angle (Eq 16), chaining
//! bounds from a calibrated neighbour, and phalanx lengths.
//!
//! The paper: index and middle fingers have MP, PIP and DIP joints
//! (l1 = 35, 30, 25 mm), the thumb PIP and DIP (35, 25 mm). Phalanx lengths:
//! MP phalanx = h4(PIP) + h2(MP) + base, PIP phalanx = h4(DIP) + h2(PIP) + base
//! (base 10 mm, the distance between the two axes of a base), DIP phalanx
//! from a ratio to the PIP phalanx.

use crate::error::CalibError;
use crate::problem::{Bounds, HParam, Posture};
use crate::report::JointCalibration;
use exoglove_core::Angle;
use exoglove_core::hand::dip_from_pip;

/// Link length l1 of the paper's joints, mm.
pub fn paper_l1_mm(joint: JointKind) -> f64 {
    match joint {
        JointKind::Mp => 35.0,
        JointKind::Pip => 30.0,
        JointKind::Dip => 25.0,
    }
}

/// Which joint of a finger.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JointKind {
    /// Metacarpophalangeal.
    Mp,
    /// Proximal interphalangeal.
    Pip,
    /// Distal interphalangeal.
    Dip,
}

impl JointKind {
    /// Reads the joint kind from a name `finger.joint` (`index.pip` -> `Pip`).
    pub fn of_name(name: &str) -> Option<(String, JointKind)> {
        let (finger, joint) = name.rsplit_once('.')?;
        let kind = match joint.to_ascii_lowercase().as_str() {
            "mp" | "mcp" => JointKind::Mp,
            "pip" => JointKind::Pip,
            "dip" => JointKind::Dip,
            _ => return None,
        };
        Some((finger.to_owned(), kind))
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

/// Options of the phalanx lengths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhalanxOptions {
    /// Distance between the two axes of a base, mm (paper: 10).
    pub base_mm: f64,
    /// DIP phalanx = this times the PIP phalanx. The paper takes the ratio
    /// from An et al. without printing it; the default 16.72 / 24.2 = 0.6909
    /// reproduces its figures.
    pub dip_to_pip_ratio: f64,
}

impl Default for PhalanxOptions {
    fn default() -> Self {
        PhalanxOptions {
            base_mm: 10.0,
            dip_to_pip_ratio: 16.72 / 24.2,
        }
    }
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

fn sum(a: &JointCalibration, ia: usize, b: &JointCalibration, ib: usize, base: f64) -> Length {
    Length {
        value_mm: a.geometry.h_mm[ia] + b.geometry.h_mm[ib] + base,
        range_mm: (
            a.h_range_mm[ia].0 + b.h_range_mm[ib].0 + base,
            a.h_range_mm[ia].1 + b.h_range_mm[ib].1 + base,
        ),
    }
}

/// Phalanx lengths from calibrated joints (`mp` absent for the thumb).
pub fn phalanges(
    mp: Option<&JointCalibration>,
    pip: &JointCalibration,
    dip: &JointCalibration,
    o: &PhalanxOptions,
) -> Phalanges {
    let mpl = mp.map(|m| sum(pip, 3, m, 1, o.base_mm));
    let pipl = sum(dip, 3, pip, 1, o.base_mm);
    let k = o.dip_to_pip_ratio;
    Phalanges {
        mp: mpl,
        pip: pipl,
        dip: Length {
            value_mm: k * pipl.value_mm,
            range_mm: (k * pipl.range_mm.0, k * pipl.range_mm.1),
        },
    }
}
