//! What an application asks of one joint at runtime (the haptics command
//! channel), as the force loop takes it: [`JointOverride`].
//!
//! **Precedence (one rule):** a joint with a force, torque or brake command
//! from the application is the application's: the scene's contact force and
//! brake on that joint are ignored while the command lasts, and every other
//! joint renders the scene as before. A curl limit is a constraint, not a
//! force: it adds to whichever source commands the joint (the brake engages
//! while the joint is at or past the limit). Every target, whatever its
//! source, then passes the same per-channel force and pressure limits, slew
//! limit and command headroom ([`crate::ForceChannel`]).

use exoglove_core::Angle;

/// A force target from the application.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ClientForce {
    /// Tendon force set-point, N (>= 0).
    Newtons(f64),
    /// Joint torque resisting flexion, N mm (>= 0), turned into a tendon
    /// force through Eq 5 of the joint's calibrated linkage at its current
    /// link angle.
    TorqueNmm(f64),
}

/// The application's commands on one joint (all `None`: the scene's joint).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointOverride {
    /// A force target. A positive force engages the joint's brake (the
    /// muscle pulls through the locked carriage; with the brake released no
    /// force reaches the finger).
    pub force: Option<ClientForce>,
    /// Brake locked (`true`) or released (`false`). With a force target,
    /// a release wins: no force then reaches the finger.
    pub brake: Option<bool>,
    /// The joint may not flex past this: the brake engages at or past it
    /// (and releases once the joint is back below it by
    /// `brake_release_gap` worth of hysteresis, [`CURL_HYSTERESIS_RAD`]).
    pub curl_limit: Option<Angle>,
}

/// Hysteresis of a curl limit's brake, radians (1 deg): engaged at the
/// limit, released below `limit - CURL_HYSTERESIS_RAD`.
pub const CURL_HYSTERESIS_RAD: f64 = 0.017_453_292_519_943_295;

impl JointOverride {
    /// Whether the application commands this joint's force or brake (the
    /// scene's contribution is then ignored).
    pub fn owns_joint(&self) -> bool {
        self.force.is_some() || self.brake.is_some()
    }

    /// Whether nothing is commanded.
    pub fn is_empty(&self) -> bool {
        !self.owns_joint() && self.curl_limit.is_none()
    }
}
