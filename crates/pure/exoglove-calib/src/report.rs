//! The result of calibrating one joint.

use crate::problem::Objective;
use crate::samples::CombinedPosture;
use exoglove_core::{Angle, ConstraintReport, Geometry, Identifiable};

/// How a result's optimality was established.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CertificateKind {
    /// The unconstrained minimax optimum (exact linear feasibility, see
    /// the crate docs, "How optimal works") has a member inside the bounds,
    /// relations and Eqs 7-10: it is the global optimum of the constrained problem.
    LinearProgram,
    /// Branch and bound over `(r1, r2)` with rigorous lower bounds.
    BranchAndBound,
}

impl CertificateKind {
    /// `lp` or `branch-and-bound`.
    pub fn name(self) -> &'static str {
        match self {
            CertificateKind::LinearProgram => "lp",
            CertificateKind::BranchAndBound => "branch-and-bound",
        }
    }
}

/// A proof of (near-)optimality: no feasible `h` has an objective below
/// `lower_bound`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Certificate {
    /// How it was obtained.
    pub kind: CertificateKind,
    /// Proven lower bound of the objective over the feasible set: of `E_max`
    /// for minimax, of the RMS error for least squares.
    pub lower_bound: Angle,
    /// The result's objective minus `lower_bound` (same units): how far from
    /// the global optimum the result can at most be.
    pub gap: Angle,
    /// Whether the gap reached the requested tolerance (else the budget ran out).
    pub closed: bool,
    /// Boxes evaluated by the branch and bound (0 for `LinearProgram`).
    pub boxes: usize,
}

/// Statistics of a GA run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GaStats {
    /// The seed used.
    pub seed: u64,
    /// Generations run.
    pub generations: usize,
    /// Objective evaluations.
    pub evaluations: usize,
}

/// How the two-posture method got its `h2, h4`.
#[derive(Debug, Clone, PartialEq)]
pub enum TwoPostureSolution {
    /// A root of Eq 11 at 0 and 90 deg (the method as published).
    Root,
    /// Eq 11 at 90 deg has no usable root (`reason`: none real, or none with
    /// `h2, h4 >= 0`, which noise causes in about half of the sessions
    /// where the true `h4` sits near the vertex of its parabola): `h1, h3`
    /// stay at the ruler values and `(h2, h4)` minimise the squared theta
    /// errors at the postures (Levenberg-Marquardt from the ruler values),
    /// as a user of the method would do. The result then does not satisfy
    /// Eq 11 exactly; its residuals say by how much.
    LeastSquares {
        /// Why the roots could not be used.
        reason: String,
    },
}

/// The calibration of one joint: the `h` returned, what the data determine,
/// how well it fits, and how sure we are that nothing fits better.
#[derive(Debug, Clone, PartialEq)]
pub struct JointCalibration {
    /// Joint name.
    pub name: String,
    /// `optimal`, `ga` or `two-posture`.
    pub method: &'static str,
    /// What was minimised.
    pub objective: Objective,
    /// `l1` and the `h1..h4` returned. They satisfy every bound, relation and
    /// Eq 7-10 (checked strictly before returning).
    pub geometry: Geometry,
    /// `(r1, r2, phi)`: all that the postures determine.
    pub identifiable: Identifiable,
    /// The postures as combined from their samples.
    pub postures: Vec<CombinedPosture>,
    /// `theta(alpha_i) - theta_block_i` of the returned `h`, one per posture.
    pub residuals: Vec<Angle>,
    /// `max |residual|` (the paper's `E_max`).
    pub e_max: Angle,
    /// RMS of the residuals.
    pub e_rms: Angle,
    /// For each `h`, the range it can take with the same `(r1, r2, phi)` (so
    /// fitting exactly as well) inside bounds, relations and Eqs 7-10; either
    /// order of `r1, r2` counts. A narrow range means the data pin it down.
    pub h_range_mm: [(f64, f64); 4],
    /// Margins of Eqs 7-10 for the returned `h`.
    pub constraints: ConstraintReport,
    /// Optimality certificate (`optimal` only).
    pub certificate: Option<Certificate>,
    /// GA statistics (`ga` only).
    pub ga: Option<GaStats>,
    /// How `h2, h4` were found (`two-posture` only).
    pub two_posture: Option<TwoPostureSolution>,
}
