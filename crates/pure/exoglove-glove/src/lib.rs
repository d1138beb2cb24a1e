//! # exoglove-glove
//!
//! The glove description (joints, sensor channels and their count-to-alpha
//! conversion, the pneumatic muscles with their Chou-Hannaford parameters
//! and limits, force sensors) and the hand model that turns one frame of raw
//! counts into alpha and theta for every joint.
//!
//! **Pure: no I/O, no clock.** [`GloveDescription::from_toml_str`] parses a
//! string; reading the file is the caller's job. Times enter as arguments.
//!
//! ```
//! use exoglove_glove::{GloveDescription, HandModel};
//!
//! let desc = GloveDescription::default_glove();
//! let hand = HandModel::nominal(&desc)?;
//! let pip = desc.joint("index.pip").unwrap();
//! let counts = pip.sensor.counts(exoglove_core::Angle::from_deg(58.34))?;
//! assert_eq!(hand.joint_names().count(), 8);
//! # let _ = counts;
//! # Ok::<(), exoglove_glove::GloveError>(())
//! ```

pub mod description;
pub mod filter;
pub mod hand_model;

pub use description::{
    AngleSensor, Finger, ForceSensor, GloveDescription, Hand, JointKind, JointName, JointSpec,
    MuscleSpec,
};
pub use filter::OneEuro;
pub use hand_model::{HandModel, JointReading, ReadingStatus};

/// Errors of the glove description and hand model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GloveError {
    /// The TOML does not parse or has unknown keys.
    #[error("glove description: {message}")]
    Parse {
        /// What the parser said (with line and column).
        message: String,
    },
    /// A field has an invalid value.
    #[error("glove description: {location}: {field} = {value}: {reason}")]
    Invalid {
        /// Which table (e.g. `joint index.pip`).
        location: String,
        /// Which field.
        field: &'static str,
        /// The offending value, as written.
        value: String,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// Two joints share a name or a channel.
    #[error("glove description: {what} {value} is used twice")]
    Duplicate {
        /// `joint name` or `angle channel`.
        what: &'static str,
        /// The duplicated value.
        value: String,
    },
    /// A joint's nominal geometry breaks one of the paper's design
    /// constraints (Eqs 7-10): it would load and then measure nothing.
    #[error(
        "glove description: joint {joint}: {keys} = {value}: breaks {constraint} by {violation_mm:.4} mm"
    )]
    Constraint {
        /// Joint name.
        joint: String,
        /// The keys the constraint involves (`l1_mm, nominal_h_mm` or `nominal_h_mm`).
        keys: &'static str,
        /// Their values, as read.
        value: String,
        /// Which constraint.
        constraint: exoglove_core::Constraint,
        /// How far it is from holding (minus its margin), mm.
        violation_mm: f64,
    },
    /// A joint's measurement model is invalid.
    #[error(transparent)]
    Model(#[from] exoglove_core::ModelError),
    /// Raw counts outside the sensor's resolution.
    #[error("{joint}: raw count {counts} exceeds the sensor's {resolution_bits}-bit range")]
    CountsOutOfRange {
        /// Joint name.
        joint: String,
        /// The counts received.
        counts: u32,
        /// The sensor's resolution.
        resolution_bits: u8,
    },
    /// An angle the sensor cannot represent (simulator side).
    #[error("{joint}: alpha {alpha:.3} is outside what the sensor can report")]
    AngleNotRepresentable {
        /// Joint name.
        joint: String,
        /// The angle.
        alpha: exoglove_core::Angle,
    },
    /// A frame has fewer channels than the description needs.
    #[error("frame has {got} angle channels, the glove description needs {need}")]
    MissingChannels {
        /// Channels in the frame.
        got: usize,
        /// Channels the description uses.
        need: usize,
    },
    /// No joint of that name.
    #[error("no joint named {0:?} in the glove description")]
    UnknownJoint(String),
}
