//! Errors of the force chain. Every variant names what is wrong and where.

use exoglove_core::ModelError;

/// An error of the force-feedback chain.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ForceError {
    /// A TOML text (scene or settings) does not parse or has unknown keys.
    #[error("{what}: {message}")]
    Parse {
        /// `scene` or `force settings`.
        what: &'static str,
        /// What the parser said (with line and column).
        message: String,
    },
    /// A configured value is invalid.
    #[error("{location}: {field} = {value}: {reason}")]
    Invalid {
        /// Where (`object ball`, `muscle index.pip`, `controller`).
        location: String,
        /// Which field.
        field: &'static str,
        /// The offending value, as written.
        value: String,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// A live input (angle, force, pressure, contraction) is NaN or infinite.
    #[error("{location}: {quantity} is not a finite number ({value})")]
    NotFinite {
        /// Where (joint or muscle name).
        location: String,
        /// Which input.
        quantity: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A live input is finite but outside its valid range.
    #[error("{location}: {quantity} = {value} is outside [{min}, {max}]")]
    OutOfRange {
        /// Where (joint or muscle name).
        location: String,
        /// Which input.
        quantity: &'static str,
        /// The offending value.
        value: f64,
        /// Smallest valid value.
        min: f64,
        /// Largest valid value.
        max: f64,
    },
    /// A joint's reading is not usable (sensor fault or out of the linkage's reach).
    #[error("{joint}: reading is not usable ({status})")]
    BadReading {
        /// Joint name.
        joint: String,
        /// The reading's status.
        status: &'static str,
    },
    /// A slice has the wrong length.
    #[error("{what}: got {got} values, need {need}")]
    Length {
        /// Which input (`joint readings`, `forces`).
        what: &'static str,
        /// Values given.
        got: usize,
        /// Values needed.
        need: usize,
    },
    /// A name or channel is used twice.
    #[error("{what} {value} is used twice")]
    Duplicate {
        /// `muscle channel`, `object name`.
        what: &'static str,
        /// The duplicated value.
        value: String,
    },
    /// A list is longer than its cap.
    #[error("{what}: {count} given, at most {max} allowed")]
    TooMany {
        /// Which list (`scene objects`).
        what: &'static str,
        /// How many were given (counted as far as needed).
        count: usize,
        /// The cap.
        max: usize,
    },
    /// A settings or scene entry names a joint or finger the hand does not have.
    #[error("{what} {name:?} is not part of this hand")]
    Unknown {
        /// `joint` or `finger`.
        what: &'static str,
        /// The name.
        name: String,
    },
    /// The measurement model (Eq 5) failed.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A value cannot go on the wire.
    #[error("wire: {0}")]
    Wire(#[from] exoglove_protocol::ValueError),
}

/// A non-finite check that names the place.
pub(crate) fn finite(
    location: &str,
    quantity: &'static str,
    value: f64,
) -> Result<f64, ForceError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ForceError::NotFinite {
            location: location.to_owned(),
            quantity,
            value,
        })
    }
}

/// An `Invalid` error for configuration values.
pub(crate) fn invalid(
    location: impl Into<String>,
    field: &'static str,
    value: impl ToString,
    reason: &'static str,
) -> ForceError {
    ForceError::Invalid {
        location: location.into(),
        field,
        value: value.to_string(),
        reason,
    }
}
