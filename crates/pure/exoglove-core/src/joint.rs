//! [`JointModel`]: the measurement model of one joint, with everything that
//! depends only on the geometry precomputed, so that `theta(alpha)` costs one
//! `cos` and one `acos`.

use crate::angle::Angle;
use crate::constraints::ConstraintReport;
use crate::error::ModelError;
use crate::geometry::{Geometry, Identifiable, LinearForm};
use core::f64::consts::PI;

/// Rounding slack (radians) accepted at the ends of the reachable range, so
/// that the exact endpoints round-trip. Anything further out is an error.
const ENDPOINT_SLACK_RAD: f64 = 1e-12;

/// The four-bar measurement model of one finger joint (Eqs 1-6).
#[derive(Debug, Clone, PartialEq)]
pub struct JointModel {
    name: String,
    id: Identifiable,
    /// `cos(beta1) = c0 + c1 cos(alpha)` (Eq 4 with `AC^2 = 2 l1^2 (1 - cos alpha)`).
    c0: f64,
    c1: f64,
    /// `theta = beta1 + phi - 180 deg`.
    offset_rad: f64,
    alpha_min: Angle,
    alpha_max: Angle,
    theta_max: Angle,
}

/// Points of the linkage O1, A, B, C in the proximal phalanx frame (mm):
/// x along the proximal bone towards the joint, y away from the palm,
/// origin at the joint centre O1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkagePoints {
    /// Joint centre O1 (the origin).
    pub o1_mm: [f64; 2],
    /// A, on the proximal phalanx.
    pub a_mm: [f64; 2],
    /// B, the link joint carrying the angle sensor.
    pub b_mm: [f64; 2],
    /// C, on the distal phalanx.
    pub c_mm: [f64; 2],
}

impl JointModel {
    /// Builds the model of joint `name` from the paper's parameters.
    ///
    /// Errors when a length is invalid, the linkage cannot be assembled, or
    /// the lengths are so far out of scale that the model's coefficients
    /// overflow ([`ModelError::NotFinite`]). The design constraints (Eqs 7-10) are *not* required here; see
    /// [`ConstraintReport`].
    pub fn new(name: impl Into<String>, geometry: &Geometry) -> Result<Self, ModelError> {
        let name = name.into();
        geometry.validate(&name)?;
        Self::from_identifiable(name, geometry.identifiable())
    }

    /// Builds the model from `(r1, r2, phi)`.
    pub fn from_identifiable(
        name: impl Into<String>,
        id: Identifiable,
    ) -> Result<Self, ModelError> {
        let name = name.into();
        for (quantity, value_mm) in [("l1", id.l1_mm), ("r1", id.r1_mm), ("r2", id.r2_mm)] {
            if !(value_mm.is_finite() && value_mm > 0.0) {
                return Err(ModelError::InvalidLength {
                    joint: name,
                    quantity,
                    value_mm,
                    requirement: "> 0",
                });
            }
        }
        if !id.phi.is_finite() {
            return Err(ModelError::NotFinite {
                joint: name,
                quantity: "phi",
                value: id.phi.rad(),
            });
        }
        let (l1, r1, r2) = (id.l1_mm, id.r1_mm, id.r2_mm);
        let reach = 2.0 * l1;
        let gap = (r1 - r2).abs();
        if gap >= reach {
            return Err(ModelError::CannotAssemble {
                joint: name,
                gap_mm: gap,
                reach_mm: reach,
            });
        }
        let a = r1 * r1 + r2 * r2;
        let two_r1r2 = 2.0 * r1 * r2;
        let c0 = (a - 2.0 * l1 * l1) / two_r1r2;
        let c1 = 2.0 * l1 * l1 / two_r1r2;
        // Finite, positive lengths far from a hand's (l1 = 1e308 mm, h1 =
        // 5e-324 mm) overflow or underflow l1^2 or r1 r2: theta would be NaN
        // for every alpha. With both coefficients finite it never is.
        for (quantity, value) in [
            (
                "c0 = (r1^2 + r2^2 - 2 l1^2) / (2 r1 r2), lengths out of range",
                c0,
            ),
            ("c1 = 2 l1^2 / (2 r1 r2), lengths out of range", c1),
        ] {
            if !value.is_finite() {
                return Err(ModelError::NotFinite {
                    joint: name,
                    quantity,
                    value,
                });
            }
        }
        let alpha_min = Angle::from_rad(2.0 * (gap / reach).asin());
        let alpha_max = Angle::from_rad(2.0 * ((r1 + r2).min(reach) / reach).asin());
        let offset_rad = id.phi.rad() - PI;
        let theta_max =
            Angle::from_rad((c0 + c1 * alpha_max.cos()).clamp(-1.0, 1.0).acos() + offset_rad);
        Ok(JointModel {
            name,
            id,
            c0,
            c1,
            offset_rad,
            alpha_min,
            alpha_max,
            theta_max,
        })
    }

    /// The joint's name (e.g. `index.pip`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// `(r1, r2, phi)`.
    pub fn identifiable(&self) -> Identifiable {
        self.id
    }

    /// The linear form of Eq 11.
    pub fn linear(&self) -> LinearForm {
        self.id.linear()
    }

    /// The reachable link angles `[alpha_min, alpha_max]`.
    pub fn alpha_range(&self) -> (Angle, Angle) {
        (self.alpha_min, self.alpha_max)
    }

    /// The reachable flexion angles `[phi - 180 deg, theta(alpha_max)]`.
    pub fn theta_range(&self) -> (Angle, Angle) {
        (Angle::from_rad(self.offset_rad), self.theta_max)
    }

    fn check_alpha(&self, alpha: Angle) -> Result<(), ModelError> {
        if !alpha.is_finite() {
            return Err(ModelError::NotFinite {
                joint: self.name.clone(),
                quantity: "alpha",
                value: alpha.rad(),
            });
        }
        if alpha.rad() < self.alpha_min.rad() - ENDPOINT_SLACK_RAD
            || alpha.rad() > self.alpha_max.rad() + ENDPOINT_SLACK_RAD
        {
            return Err(ModelError::AlphaOutOfRange {
                joint: self.name.clone(),
                alpha,
                min: self.alpha_min,
                max: self.alpha_max,
            });
        }
        Ok(())
    }

    /// `beta1` of Eq 4 for a link angle already known to be in range.
    #[inline]
    fn beta1_rad_unchecked(&self, alpha: Angle) -> f64 {
        // The clamp only absorbs rounding within ENDPOINT_SLACK_RAD of the ends.
        (self.c0 + self.c1 * alpha.cos()).clamp(-1.0, 1.0).acos()
    }

    /// The flexion angle theta for link angle alpha (Eqs 1-4).
    pub fn theta(&self, alpha: Angle) -> Result<Angle, ModelError> {
        self.check_alpha(alpha)?;
        Ok(Angle::from_rad(
            self.beta1_rad_unchecked(alpha) + self.offset_rad,
        ))
    }

    /// theta for a whole batch; `out` must be as long as `alphas`.
    ///
    /// Stops at the first alpha out of range and reports it (with its index in
    /// the error's `joint` field as `name[i]`).
    pub fn theta_batch(&self, alphas: &[Angle], out: &mut [Angle]) -> Result<(), ModelError> {
        assert_eq!(alphas.len(), out.len(), "theta_batch: length mismatch");
        let (lo, hi) = (
            self.alpha_min.rad() - ENDPOINT_SLACK_RAD,
            self.alpha_max.rad() + ENDPOINT_SLACK_RAD,
        );
        let mut all_ok = true;
        for (a, t) in alphas.iter().zip(out.iter_mut()) {
            let r = a.rad();
            // `>=`/`<=` are false for NaN, so NaN clears all_ok too.
            all_ok &= r >= lo && r <= hi;
            *t = Angle::from_rad(self.beta1_rad_unchecked(*a) + self.offset_rad);
        }
        if all_ok {
            return Ok(());
        }
        for (i, a) in alphas.iter().enumerate() {
            if let Err(e) = self.check_alpha(*a) {
                return Err(rename(e, format!("{}[{i}]", self.name)));
            }
        }
        Ok(())
    }

    /// The link angle alpha at flexion theta (inverse of Eqs 1-4):
    /// `AC^2 = r1^2 + r2^2 + 2 r1 r2 cos(theta - phi)`, `alpha = 2 asin(AC / 2 l1)`.
    pub fn alpha(&self, theta: Angle) -> Result<Angle, ModelError> {
        if !theta.is_finite() {
            return Err(ModelError::NotFinite {
                joint: self.name.clone(),
                quantity: "theta",
                value: theta.rad(),
            });
        }
        let (tmin, tmax) = self.theta_range();
        if theta.rad() < tmin.rad() - ENDPOINT_SLACK_RAD
            || theta.rad() > tmax.rad() + ENDPOINT_SLACK_RAD
        {
            return Err(ModelError::ThetaOutOfRange {
                joint: self.name.clone(),
                theta,
                min: tmin,
                max: tmax,
            });
        }
        let (r1, r2) = (self.id.r1_mm, self.id.r2_mm);
        let ac2 = (r1 * r1 + r2 * r2 + 2.0 * r1 * r2 * (theta - self.id.phi).cos()).max(0.0);
        let x = (ac2.sqrt() / (2.0 * self.id.l1_mm)).clamp(0.0, 1.0);
        Ok(Angle::from_rad(2.0 * x.asin()))
    }

    /// Sensitivity `k = |d alpha / d theta| = |r1 r2 sin(theta - phi) / (l1^2 sin alpha)|` (Eq 6),
    /// at flexion theta. Singular where alpha = 180 deg.
    pub fn sensitivity_k(&self, theta: Angle) -> Result<f64, ModelError> {
        let alpha = self.alpha(theta)?;
        let s = alpha.sin();
        let l1 = self.id.l1_mm;
        if s.abs() < 1e-12 {
            return Err(ModelError::Singular {
                joint: self.name.clone(),
                quantity: "sensitivity k",
                at: alpha,
            });
        }
        Ok((self.id.r1_mm * self.id.r2_mm * (theta - self.id.phi).sin() / (l1 * l1 * s)).abs())
    }

    /// Moment arm of the muscle force about O1 at link angle alpha: the
    /// distance from O1 to line AC, `r1 r2 sin(beta1) / AC` (Eq 5 per newton), mm.
    pub fn moment_arm_mm(&self, alpha: Angle) -> Result<f64, ModelError> {
        self.check_alpha(alpha)?;
        let ac = 2.0 * self.id.l1_mm * (alpha * 0.5).sin();
        if ac <= 0.0 {
            return Err(ModelError::Singular {
                joint: self.name.clone(),
                quantity: "moment arm (A and C coincide)",
                at: alpha,
            });
        }
        Ok(self.id.r1_mm * self.id.r2_mm * self.beta1_rad_unchecked(alpha).sin() / ac)
    }

    /// Joint torque for muscle force `force_n` at link angle alpha (Eq 5), N mm.
    pub fn torque_nmm(&self, alpha: Angle, force_n: f64) -> Result<f64, ModelError> {
        if !force_n.is_finite() {
            return Err(ModelError::NotFinite {
                joint: self.name.clone(),
                quantity: "force",
                value: force_n,
            });
        }
        Ok(force_n * self.moment_arm_mm(alpha)?)
    }

    /// The muscle force needed for joint torque `torque_nmm` at link angle
    /// alpha (inverse of Eq 5), N. Singular where the moment arm vanishes.
    pub fn force_for_torque_n(&self, alpha: Angle, torque_nmm: f64) -> Result<f64, ModelError> {
        if !torque_nmm.is_finite() {
            return Err(ModelError::NotFinite {
                joint: self.name.clone(),
                quantity: "torque",
                value: torque_nmm,
            });
        }
        let arm = self.moment_arm_mm(alpha)?;
        if arm.abs() < 1e-9 {
            return Err(ModelError::Singular {
                joint: self.name.clone(),
                quantity: "force for torque (zero moment arm)",
                at: alpha,
            });
        }
        Ok(torque_nmm / arm)
    }
}

impl Geometry {
    /// Eqs 7-10 with their margins.
    pub fn constraints(&self) -> ConstraintReport {
        ConstraintReport::of(self)
    }

    /// The linkage points O1, A, B, C at flexion theta, in the proximal frame.
    ///
    /// `A = (-h2, h1)`; the distal frame is the proximal one rotated by
    /// `-theta` (flexion turns the distal phalanx towards the palm), so
    /// `C = R(-theta) (h4, h3)`; B is the apex of the isosceles triangle
    /// `|AB| = |BC| = l1` on the side away from O1.
    pub fn linkage_points(&self, joint: &str, theta: Angle) -> Result<LinkagePoints, ModelError> {
        let model = JointModel::new(joint, self)?;
        let alpha = model.alpha(theta)?;
        let [h1, h2, h3, h4] = self.h_mm;
        let a = [-h2, h1];
        let (s, c) = (theta.sin(), theta.cos());
        let cpt = [h4 * c + h3 * s, -h4 * s + h3 * c];
        let mid = [(a[0] + cpt[0]) * 0.5, (a[1] + cpt[1]) * 0.5];
        let d = [cpt[0] - a[0], cpt[1] - a[1]];
        let ac = d[0].hypot(d[1]);
        let l1 = self.l1_mm;
        let height = l1 * (alpha * 0.5).cos();
        // Unit normal to AC; pick the one pointing away from O1.
        let mut n = if ac > 0.0 {
            [-d[1] / ac, d[0] / ac]
        } else {
            [0.0, 1.0]
        };
        if n[0] * mid[0] + n[1] * mid[1] < 0.0 {
            n = [-n[0], -n[1]];
        }
        Ok(LinkagePoints {
            o1_mm: [0.0, 0.0],
            a_mm: a,
            b_mm: [mid[0] + height * n[0], mid[1] + height * n[1]],
            c_mm: cpt,
        })
    }
}

fn rename(e: ModelError, new: String) -> ModelError {
    match e {
        ModelError::AlphaOutOfRange {
            alpha, min, max, ..
        } => ModelError::AlphaOutOfRange {
            joint: new,
            alpha,
            min,
            max,
        },
        ModelError::NotFinite {
            quantity, value, ..
        } => ModelError::NotFinite {
            joint: new,
            quantity,
            value,
        },
        other => other,
    }
}
