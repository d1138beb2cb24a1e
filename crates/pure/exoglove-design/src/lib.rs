//! # exoglove-design
//!
//! Design analysis of the glove's four-bar linkage (section "Analysis of
//! structure parameter" of Sun, Bao et al.): how the sensitivity
//! `k = |d alpha / d theta|` (Eq 6) and the joint torque per unit muscle
//! force (Eq 5) depend on l1 and h1..h4 over the flexion range, where the
//! design constraints Eqs 7-10 fail, and which linkages are Pareto-optimal.
//!
//! * [`mod@sweep`]: k(theta) and torque(theta) for a family of geometries, with
//!   the failing flexion ranges marked; [`Preset`] holds Figs 4, 5 and 6.
//! * [`mod@trend`]: over which angles k and torque grow or fall with the swept
//!   parameter: the paper's statements checked angle by angle.
//! * [`checks`]: Eqs 7-10 as printed (at 0 and 90 deg) and along theta.
//! * [`optimize`]: the Pareto front of (min k, min torque per newton, size).
//! * [`report`]: the documents of a sweep and of a search (what
//!   `exoglove design --json` prints), built from the results.
//!
//! **This crate does no I/O, reads no clock, and uses only randomness the
//! caller seeded** (the search takes `&mut impl rand::Rng`).
//!
//! ```
//! use exoglove_design::{Preset, ThetaGrid, sweep_all, trend::{trend, Direction}};
//!
//! let curves = sweep_all(&Preset::Fig4.members(), &ThetaGrid::paper())?;
//! let t = trend(&curves)?;
//! // Fig 4: k falls as l1 grows, at every angle; the torque does not change.
//! assert_eq!(t.k.len(), 1);
//! assert_eq!(t.k[0].direction, Direction::Decreasing);
//! assert_eq!(t.torque[0].direction, Direction::Unchanged);
//! # Ok::<(), exoglove_design::DesignError>(())
//! ```

pub mod checks;
pub mod error;
pub mod family;
pub mod grid;
pub mod linkage;
pub mod optimize;
pub mod preset;
pub mod report;
pub mod sweep;
pub mod trend;

pub use checks::{Check, ThetaMargins, Violation};
pub use error::DesignError;
pub use grid::ThetaGrid;
pub use linkage::Linkage;
pub use optimize::{Design, Front, Objectives, ParamRange, SearchSpec};
pub use preset::{PaperClaim, Preset};
pub use sweep::{Curve, SweepPoint, sweep, sweep_all};
pub use trend::{Direction, Trend, TrendSpan};
