//! Errors of the measurement model. Every variant names the joint and the
//! quantity, so a message can say *what* is wrong and *where*.

use crate::angle::Angle;
use crate::constraints::Constraint;

/// An error of the four-bar measurement model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// A length is NaN, infinite, negative or (where it must be positive) zero.
    #[error(
        "{joint}: {quantity} = {value_mm} mm is not a valid length (must be finite and {requirement})"
    )]
    InvalidLength {
        /// Joint name.
        joint: String,
        /// Which length (`l1`, `h1`, ..., `r1`).
        quantity: &'static str,
        /// The offending value, mm.
        value_mm: f64,
        /// What it must be ("> 0", ">= 0").
        requirement: &'static str,
    },
    /// An angle or force is NaN or infinite, or a model coefficient is
    /// (lengths so far out of scale that it overflows).
    #[error("{joint}: {quantity} is not a finite number ({value})")]
    NotFinite {
        /// Joint name.
        joint: String,
        /// Which input (`alpha`, `theta`, `force`) or coefficient (`c0 = ...`).
        quantity: &'static str,
        /// The offending raw value (radians for angles, N for forces).
        value: f64,
    },
    /// The linkage cannot be assembled: no link angle closes the four-bar.
    #[error(
        "{joint}: the linkage cannot be assembled: |r1 - r2| = {gap_mm:.4} mm exceeds 2*l1 = {reach_mm:.4} mm"
    )]
    CannotAssemble {
        /// Joint name.
        joint: String,
        /// `|r1 - r2|`, mm.
        gap_mm: f64,
        /// `2 l1`, mm.
        reach_mm: f64,
    },
    /// The link angle alpha is outside what the linkage can reach.
    #[error("{joint}: alpha = {alpha:.4} is outside the reachable range [{min:.4}, {max:.4}]")]
    AlphaOutOfRange {
        /// Joint name.
        joint: String,
        /// The requested alpha.
        alpha: Angle,
        /// Smallest reachable alpha.
        min: Angle,
        /// Largest reachable alpha.
        max: Angle,
    },
    /// The flexion angle theta is outside what the linkage can reach.
    #[error("{joint}: theta = {theta:.4} is outside the reachable range [{min:.4}, {max:.4}]")]
    ThetaOutOfRange {
        /// Joint name.
        joint: String,
        /// The requested theta.
        theta: Angle,
        /// Smallest reachable theta.
        min: Angle,
        /// Largest reachable theta.
        max: Angle,
    },
    /// A quantity is singular at this configuration (e.g. k at alpha = 180 deg,
    /// or the force for a torque where the moment arm is zero).
    #[error("{joint}: {quantity} is singular at {at:.4}")]
    Singular {
        /// Joint name.
        joint: String,
        /// Which quantity.
        quantity: &'static str,
        /// Where (alpha or theta).
        at: Angle,
    },
    /// A design constraint (Eqs 7-10) fails.
    #[error("{joint}: design constraint {constraint} fails: margin {margin_mm:.4} mm, must be > 0")]
    ConstraintViolated {
        /// Joint name.
        joint: String,
        /// Which constraint.
        constraint: Constraint,
        /// Its margin (negative or zero: violated), mm.
        margin_mm: f64,
    },
    /// (A, B, C) of Eq 11 do not come from any real (r1, r2).
    #[error(
        "{joint}: Eq 11 coefficients A = {a_mm2:.4}, B = {b_mm2:.4}, C = {c_mm2:.4} mm^2 do not come from a real linkage (need A >= sqrt(B^2 + C^2) > 0)"
    )]
    NotALinkage {
        /// Joint name.
        joint: String,
        /// A, mm^2.
        a_mm2: f64,
        /// B, mm^2.
        b_mm2: f64,
        /// C, mm^2.
        c_mm2: f64,
    },
    /// A phalanx length from the paper's rule ([`crate::PhalanxRule`]) is NaN,
    /// infinite, zero or negative.
    #[error(
        "{phalanx} phalanx = {rule} = {value_mm} mm is not a valid length (must be finite and > 0)"
    )]
    InvalidPhalanx {
        /// Which phalanx (`mp`, `pip`, `dip`).
        phalanx: &'static str,
        /// The rule's terms for it (`h4(PIP) + h2(MP) + base`).
        rule: &'static str,
        /// The offending value, mm.
        value_mm: f64,
    },
}
