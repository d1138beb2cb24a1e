//! [`Linkage`]: closed forms of |AC|, the moment arm and k as functions of
//! flexion theta.
//!
//! Everything follows from `|AC|^2 = r1^2 + r2^2 + 2 r1 r2 cos(theta - phi)`
//! (the inverse of Eqs 1-4) and two identities:
//!
//! * **Torque per newton = |d AC / d theta|.** The muscle force acts along the
//!   tendon between A and C, so by virtual work the joint torque per newton is
//!   the rate at which |AC| changes with flexion. That rate is
//!   `r1 r2 sin(phi - theta) / |AC|`, which is also the distance from O1 to
//!   line AC: Eq 5 of the paper.
//! * **k = torque per newton / (l1 cos(alpha/2)).** Because
//!   `|AC| = 2 l1 sin(alpha/2)`, `d AC / d alpha = l1 cos(alpha/2)`, so
//!   `k = |d alpha / d theta| = |d AC / d theta| / sqrt(l1^2 - |AC|^2 / 4)`: Eq 6.
//!
//! So l1 enters k only through the factor `1 / sqrt(l1^2 - AC^2/4)` and does
//! not enter the torque at all: Fig 4 of the paper follows exactly.
//!
//! Why this exists beside [`exoglove_core::JointModel`]: the Pareto search
//! evaluates k and torque at ~100 angles for each of tens of thousands of
//! designs; the closed forms need one `cos`, one `sin` and two `sqrt` per
//! angle and no range checks. The sweeps use `JointModel`; a property test
//! pins that the two agree.

use exoglove_core::{Angle, Geometry, Identifiable};

/// Closed-form kinematics of one four-bar linkage as functions of theta.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linkage {
    l1_mm: f64,
    /// `r1 r2`, mm^2.
    p_mm2: f64,
    /// `r1^2 + r2^2`, mm^2.
    a_mm2: f64,
    phi_rad: f64,
}

impl Linkage {
    /// From the paper's parameters (not validated: pass a validated geometry).
    pub fn new(geometry: &Geometry) -> Self {
        Self::from_identifiable(&geometry.identifiable())
    }

    /// From `(r1, r2, phi)`.
    pub fn from_identifiable(id: &Identifiable) -> Self {
        Linkage {
            l1_mm: id.l1_mm,
            p_mm2: id.r1_mm * id.r2_mm,
            a_mm2: id.r1_mm * id.r1_mm + id.r2_mm * id.r2_mm,
            phi_rad: id.phi.rad(),
        }
    }

    /// The same linkage with link length `l1_mm` (nothing else depends on l1).
    pub fn with_l1(self, l1_mm: f64) -> Self {
        Linkage { l1_mm, ..self }
    }

    /// Link length l1, mm.
    pub fn l1_mm(&self) -> f64 {
        self.l1_mm
    }

    /// `phi = beta2 + beta3`.
    pub fn phi(&self) -> Angle {
        Angle::from_rad(self.phi_rad)
    }

    /// `|AC|` at flexion theta, mm.
    #[inline]
    pub fn ac_mm(&self, theta: Angle) -> f64 {
        (self.a_mm2 + 2.0 * self.p_mm2 * (theta.rad() - self.phi_rad).cos())
            .max(0.0)
            .sqrt()
    }

    /// The largest `|AC|` over `[from, to]`, mm: at `theta = phi` when that is
    /// inside, else at an end (|AC|^2 is `A + 2 r1 r2 cos(theta - phi)`).
    pub fn max_ac_mm(&self, from: Angle, to: Angle) -> f64 {
        let ends = self.ac_mm(from).max(self.ac_mm(to));
        // phi + 2 pi n inside [from, to] for some n gives the peak r1 + r2.
        let tau = core::f64::consts::TAU;
        let n = ((from.rad() - self.phi_rad) / tau).ceil();
        if self.phi_rad + n * tau <= to.rad() {
            (self.a_mm2 + 2.0 * self.p_mm2).sqrt()
        } else {
            ends
        }
    }

    /// Signed distance from O1 to line AC at flexion theta, mm:
    /// `r1 r2 sin(phi - theta) / |AC|`. Positive while `beta1 = theta - phi + 180 deg`
    /// lies strictly between 0 and 180 deg, which is where Eq 1 measures theta
    /// unambiguously; zero at a dead point (A, O1, C collinear). Equal to the
    /// joint torque per newton of muscle force (Eq 5), N mm / N.
    #[inline]
    pub fn arm_mm(&self, theta: Angle) -> f64 {
        let ac = self.ac_mm(theta);
        if ac <= 0.0 {
            return 0.0;
        }
        self.p_mm2 * (self.phi_rad - theta.rad()).sin() / ac
    }

    /// `2 l1 - |AC|` at theta, mm: positive while links AB and BC can close
    /// the gap from A to C with `alpha < 180 deg` (Eqs 7-8 along theta).
    #[inline]
    pub fn closure_margin_mm(&self, theta: Angle) -> f64 {
        2.0 * self.l1_mm - self.ac_mm(theta)
    }

    /// Sensitivity `k = |d alpha / d theta|` (Eq 6) at theta, or `None` where
    /// the linkage does not close (`|AC| >= 2 l1`).
    #[inline]
    pub fn k(&self, theta: Angle) -> Option<f64> {
        let ac = self.ac_mm(theta);
        let half = 0.5 * ac;
        let d2 = self.l1_mm * self.l1_mm - half * half;
        if d2.is_nan() || d2 <= 0.0 || ac <= 0.0 {
            return None;
        }
        let arm = self.p_mm2 * (self.phi_rad - theta.rad()).sin() / ac;
        Some(arm.abs() / d2.sqrt())
    }
}
