//! Geometry of one joint's four-bar linkage in its three equivalent forms.
//!
//! * [`Geometry`]: the paper's parameters `l1, h1..h4` (Fig 3).
//! * [`Identifiable`]: `(r1, r2, phi)`, the only combination the model
//!   depends on (`r1 = |O1A|`, `r2 = |O1C|`, `phi = beta2 + beta3`).
//! * [`LinearForm`]: `(A, B, C)` of Eq 11, in which posture data are linear:
//!   `(2 l1 sin(alpha/2))^2 = A + B cos(theta) + C sin(theta)`.
//!
//! Conversions go both ways; going from `(r1, r2, phi)` back to `h` is a
//! one-parameter family ([`Identifiable::member`]), because posture data
//! cannot tell the members apart.

use crate::angle::Angle;
use crate::error::ModelError;
use core::f64::consts::FRAC_PI_2;

/// The paper's joint parameters: link length `l1` (|AB| = |BC|) and the
/// wearing-dependent `h1..h4`, all in millimetres.
///
/// In the frame of the proximal phalanx (x along the bone towards the joint
/// centre O1, y away from the palm), `A = O1 + (-h2, h1)`; in the frame of the
/// distal phalanx, `C = O1 + (h4, h3)`. At `theta = 0` both frames line up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    /// Link length `l1` = |AB| = |BC|, mm.
    pub l1_mm: f64,
    /// `[h1, h2, h3, h4]`, mm.
    pub h_mm: [f64; 4],
}

const H_NAMES: [&str; 4] = ["h1", "h2", "h3", "h4"];

impl Geometry {
    /// A geometry from `l1` and `h1..h4` (not yet validated).
    pub const fn new(l1_mm: f64, h_mm: [f64; 4]) -> Self {
        Geometry { l1_mm, h_mm }
    }

    /// Table 1 of the paper, index finger PIP joint (l1 = 30 mm).
    pub const PAPER_INDEX_PIP: Geometry = Geometry::new(30.0, [22.4364, 7.0564, 24.9915, 10.5156]);
    /// Table 1 of the paper, index finger MP joint (l1 = 35 mm).
    pub const PAPER_INDEX_MP: Geometry = Geometry::new(35.0, [24.9985, 22.4404, 28.6205, 11.9180]);
    /// Table 1 of the paper, index finger DIP joint (l1 = 25 mm).
    pub const PAPER_INDEX_DIP: Geometry = Geometry::new(25.0, [20.0002, 7.1250, 22.2694, 7.1270]);

    /// Checks that `l1 > 0`, every `h >= 0`, all finite, and `r1, r2 > 0`.
    pub fn validate(&self, joint: &str) -> Result<(), ModelError> {
        let bad = |quantity, value_mm, requirement| ModelError::InvalidLength {
            joint: joint.to_owned(),
            quantity,
            value_mm,
            requirement,
        };
        if !(self.l1_mm.is_finite() && self.l1_mm > 0.0) {
            return Err(bad("l1", self.l1_mm, "> 0"));
        }
        for (h, name) in self.h_mm.iter().zip(H_NAMES) {
            if !(h.is_finite() && *h >= 0.0) {
                return Err(bad(name, *h, ">= 0"));
            }
        }
        let [h1, h2, h3, h4] = self.h_mm;
        if h1.hypot(h2) <= 0.0 {
            return Err(bad("r1 = sqrt(h1^2 + h2^2)", 0.0, "> 0"));
        }
        if h3.hypot(h4) <= 0.0 {
            return Err(bad("r2 = sqrt(h3^2 + h4^2)", 0.0, "> 0"));
        }
        Ok(())
    }

    /// The identifiable form `(r1, r2, phi)` (Eqs 2-3: `beta2 = asin(h1/r1)`,
    /// `beta3 = asin(h3/r2)`, `phi = beta2 + beta3`).
    pub fn identifiable(&self) -> Identifiable {
        let [h1, h2, h3, h4] = self.h_mm;
        // atan2 equals the paper's asin(h/r) for h2, h4 >= 0 and stays exact near 90 deg.
        let beta2 = Angle::atan2(h1, h2);
        let beta3 = Angle::atan2(h3, h4);
        Identifiable {
            l1_mm: self.l1_mm,
            r1_mm: h1.hypot(h2),
            r2_mm: h3.hypot(h4),
            phi: beta2 + beta3,
        }
    }

    /// `beta2 = asin(h1 / r1)` (Eq 2).
    pub fn beta2(&self) -> Angle {
        Angle::atan2(self.h_mm[0], self.h_mm[1])
    }

    /// `beta3 = asin(h3 / r2)` (Eq 3).
    pub fn beta3(&self) -> Angle {
        Angle::atan2(self.h_mm[2], self.h_mm[3])
    }

    /// The linear form of Eq 11 directly from `h`:
    /// `A = sum h^2`, `B = 2 (h2 h4 - h1 h3)`, `C = 2 (h1 h4 + h2 h3)`.
    pub fn linear(&self) -> LinearForm {
        let [h1, h2, h3, h4] = self.h_mm;
        LinearForm {
            a_mm2: h1 * h1 + h2 * h2 + h3 * h3 + h4 * h4,
            b_mm2: 2.0 * (h2 * h4 - h1 * h3),
            c_mm2: 2.0 * (h1 * h4 + h2 * h3),
        }
    }
}

/// The identifiable form `(r1, r2, phi)`: everything the measurement model,
/// the sensitivity and the torque depend on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Identifiable {
    /// Link length, mm.
    pub l1_mm: f64,
    /// `r1 = |O1A| = sqrt(h1^2 + h2^2)`, mm.
    pub r1_mm: f64,
    /// `r2 = |O1C| = sqrt(h3^2 + h4^2)`, mm.
    pub r2_mm: f64,
    /// `phi = beta2 + beta3`.
    pub phi: Angle,
}

impl Identifiable {
    /// The linear form: `A = r1^2 + r2^2`, `B = 2 r1 r2 cos(phi)`, `C = 2 r1 r2 sin(phi)`.
    pub fn linear(&self) -> LinearForm {
        let p = 2.0 * self.r1_mm * self.r2_mm;
        LinearForm {
            a_mm2: self.r1_mm * self.r1_mm + self.r2_mm * self.r2_mm,
            b_mm2: p * self.phi.cos(),
            c_mm2: p * self.phi.sin(),
        }
    }

    /// The same model with `r1` and `r2` exchanged (the model is symmetric).
    pub fn swapped(&self) -> Self {
        Identifiable {
            r1_mm: self.r2_mm,
            r2_mm: self.r1_mm,
            ..*self
        }
    }

    /// The range of `beta2` for which the family member has every `h >= 0`:
    /// `[max(0, phi - 90 deg), min(90 deg, phi)]`, or `None` when empty.
    pub fn beta2_range(&self) -> Option<(Angle, Angle)> {
        let lo = (self.phi.rad() - FRAC_PI_2).max(0.0);
        let hi = self.phi.rad().min(FRAC_PI_2);
        (lo <= hi).then(|| (Angle::from_rad(lo), Angle::from_rad(hi)))
    }

    /// The member of the family with the given `beta2`:
    /// `h1 = r1 sin b2, h2 = r1 cos b2, h3 = r2 sin(phi - b2), h4 = r2 cos(phi - b2)`.
    ///
    /// Every member has the same `theta(alpha)`, `k` and torque. Members with
    /// negative entries exist mathematically; callers that need `h >= 0` keep
    /// `beta2` inside [`Identifiable::beta2_range`].
    pub fn member(&self, beta2: Angle) -> Geometry {
        let beta3 = self.phi - beta2;
        Geometry {
            l1_mm: self.l1_mm,
            h_mm: [
                self.r1_mm * beta2.sin(),
                self.r1_mm * beta2.cos(),
                self.r2_mm * beta3.sin(),
                self.r2_mm * beta3.cos(),
            ],
        }
    }
}

/// The coefficients of Eq 11: `AC^2 = A + B cos(theta) + C sin(theta)`, mm^2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearForm {
    /// `A = r1^2 + r2^2`, mm^2.
    pub a_mm2: f64,
    /// `B = 2 r1 r2 cos(phi)`, mm^2.
    pub b_mm2: f64,
    /// `C = 2 r1 r2 sin(phi)`, mm^2.
    pub c_mm2: f64,
}

impl LinearForm {
    /// `A + B cos(theta) + C sin(theta)`: the squared distance |AC|^2 at flexion theta, mm^2.
    pub fn ac_squared_mm2(&self, theta: Angle) -> f64 {
        self.a_mm2 + self.b_mm2 * theta.cos() + self.c_mm2 * theta.sin()
    }

    /// Back to `(r1, r2, phi)` for link length `l1_mm`, with `r1 >= r2`
    /// (the order is not identifiable: see [`Identifiable::swapped`]).
    ///
    /// `r1^2` and `r2^2` are the roots of `x^2 - A x + (B^2 + C^2)/4 = 0`.
    pub fn identifiable(&self, joint: &str, l1_mm: f64) -> Result<Identifiable, ModelError> {
        let not_a_linkage = || ModelError::NotALinkage {
            joint: joint.to_owned(),
            a_mm2: self.a_mm2,
            b_mm2: self.b_mm2,
            c_mm2: self.c_mm2,
        };
        let p = 0.5 * self.b_mm2.hypot(self.c_mm2); // r1 r2
        let a = self.a_mm2;
        if !(a.is_finite() && p.is_finite() && p > 0.0 && a >= 2.0 * p) {
            return Err(not_a_linkage());
        }
        let disc = ((a - 2.0 * p) * (a + 2.0 * p)).max(0.0).sqrt();
        let r1 = (0.5 * (a + disc)).sqrt();
        let r2 = p / r1;
        Ok(Identifiable {
            l1_mm,
            r1_mm: r1,
            r2_mm: r2,
            phi: Angle::atan2(self.c_mm2, self.b_mm2),
        })
    }
}
