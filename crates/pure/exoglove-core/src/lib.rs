//! # exoglove-core
//!
//! The pure measurement model of the exoskeleton force-feedback data glove
//! (Sun, Bao et al., "Angle measurement and calibration of force feedback
//! dataglove"): each finger joint carries a planar four-bar linkage
//! O1-A-B-C whose link angle alpha a magnetoresistive sensor reads; the
//! joint flexion theta follows from alpha once `h1..h4` are known.
//!
//! **This crate does no I/O, reads no clock, and has no randomness.**
//! Angles are [`Angle`] (radians inside); lengths carry `_mm` in their names.
//!
//! ```
//! use exoglove_core::{Angle, Geometry, JointModel};
//!
//! // Table 1 of the paper, index PIP joint.
//! let pip = JointModel::new("index.pip", &Geometry::PAPER_INDEX_PIP)?;
//! let theta = pip.theta(Angle::from_deg(58.34))?;
//! assert!((theta.deg() - 29.870).abs() < 1e-3); // the block said 30 deg
//!
//! // Outside the linkage's reach is an error, not a NaN.
//! assert!(pip.theta(Angle::from_deg(5.0)).is_err());
//! # Ok::<(), exoglove_core::ModelError>(())
//! ```

pub mod anatomy;
pub mod angle;
pub mod constraints;
pub mod error;
pub mod geometry;
pub mod joint;
pub mod phalanx;

pub use anatomy::{BadHand, Finger, Hand, HandJoint, JointKind, JointName};
pub use angle::Angle;
pub use constraints::{Constraint, ConstraintReport};
pub use error::ModelError;
pub use geometry::{Geometry, Identifiable, LinearForm};
pub use joint::{JointModel, LinkagePoints};
pub use phalanx::{HandPhalanges, PhalanxLengths, PhalanxRule};
