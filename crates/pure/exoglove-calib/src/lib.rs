//! # exoglove-calib
//!
//! The calibration engine of the exoskeleton force-feedback data glove
//! (Sun, Bao et al., "Angle measurement and calibration of force feedback
//! dataglove", Eqs 11-16 and Table 1): fit `h1..h4` of one joint to block
//! postures `(theta_i, alpha_i)`, inside bounds, relations and Eqs 7-10.
//!
//! **This crate does no I/O and reads no clock.** Its only randomness is the
//! GA's ChaCha8 generator, seeded by the caller. Angles are
//! [`Angle`](exoglove_core::Angle); lengths carry `_mm`.
//!
//! ```
//! use exoglove_calib::{calibrate_joint, Bounds, HParam, JointProblem, Method, Options, Posture, Relation};
//! use exoglove_core::Angle;
//!
//! // The paper's index PIP joint (Fig 8, Eq 12, Eq 13).
//! let posture = |t: f64, a: f64| Posture { theta: Angle::from_deg(t), alpha_samples: vec![Angle::from_deg(a)] };
//! let pip = JointProblem {
//!     name: "index.pip".into(),
//!     l1_mm: 30.0,
//!     postures: vec![posture(0.0, 34.43), posture(30.0, 58.34), posture(60.0, 81.04), posture(90.0, 100.01)],
//!     bounds: Bounds::PAPER_INDEX_PIP,
//!     relations: vec![Relation { lhs: HParam::H1, rhs: HParam::H3 }, Relation { lhs: HParam::H2, rhs: HParam::H4 }],
//!     nominal_mm: None,
//! };
//! let cal = calibrate_joint(&pip, &Method::Optimal, &Options::default())?;
//! assert!(cal.e_max.deg() <= 0.1195);               // the paper's GA printed 0.3
//! let cert = cal.certificate.expect("optimal certifies");
//! assert!(cert.closed && cert.lower_bound.deg() > 0.1191); // nothing fits better
//! assert!(cal.h_range_mm[3].1 - cal.h_range_mm[3].0 > 3.0); // h4 is not determined
//! # Ok::<(), exoglove_calib::CalibError>(())
//! ```
//!
//! ## What the data determine
//!
//! The model depends on `h` only through `(r1, r2, phi)` (see
//! `exoglove_core::geometry`); every `h` of the one-parameter family
//! `h1 = r1 sin b, h2 = r1 cos b, h3 = r2 sin(phi - b), h4 = r2 cos(phi - b)`
//! fits equally well. Each result therefore reports, besides the `h`
//! returned, the range of each `h` over the members that satisfy the bounds,
//! relations and Eqs 7-10 ([`JointCalibration::h_range_mm`]). The `h`
//! returned is the member nearest to the ruler values
//! ([`JointProblem::nominal_mm`]) if given, else the middle of the longest
//! feasible stretch of the family.
//!
//! ## How `optimal` works
//!
//! 1. **Unconstrained minimax, exactly.** On the branch of the postures,
//!    `AC^2(theta) = A + B cos theta + C sin theta` is increasing in theta, so
//!    `E_max <= eps` is a set of linear inequalities in `(A, B, C)`. Bisection
//!    on `eps` over that feasibility problem (eliminating `A`, it is a
//!    2-variable LP) gives the best fit with a proof that nothing fits better.
//!    If a member of its family satisfies every bound, relation and Eq 7-10,
//!    it is the certified global optimum ([`CertificateKind::LinearProgram`]).
//! 2. **Otherwise, branch and bound** over `(r1, r2)` with `phi` in closed
//!    form and rigorous interval lower bounds ([`CertificateKind::BranchAndBound`]);
//!    it also serves the least-squares objective. The gap it proves is
//!    reported; when the box budget runs out first, it says so
//!    ([`Certificate::closed`]).
//!
//! Every result is checked strictly (bounds, relations, Eqs 7-10 with the
//! core's tolerance) before it is returned; relations and Eqs 7-10 are kept
//! with a margin of [`STRICT_MARGIN_MM`].

mod bnb;
mod calibrate;
pub mod error;
mod family;
pub mod file;
pub mod finger;
pub mod fit;
mod ga;
mod lp;
pub mod map;
mod method;
pub mod plausibility;
pub mod problem;
pub mod report;
mod residual;
pub mod samples;
pub mod testing;

pub use calibrate::calibrate_joint;
pub use error::CalibError;
pub use file::{CalibrationFile, parse_calibration_file};
pub use problem::{
    Bounds, GaOptions, HParam, JointProblem, MapOptions, Method, Objective, Options, Posture,
    Relation, STRICT_MARGIN_MM,
};
pub use report::{Certificate, CertificateKind, GaStats, JointCalibration, TwoPostureSolution};
pub use samples::CombinedPosture;
