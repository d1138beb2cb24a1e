//! Errors of the evaluation. Each variant names the quantity at fault.

use exoglove_core::ModelError;

/// `" deg"` for `"deg"`, nothing for a unitless value.
fn unit_suffix(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

/// An error of the Monte Carlo evaluation or the posture advice.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// A number of the setting is out of its domain.
    #[error(
        "{quantity} = {value}{} is invalid (must be {requirement})",
        unit_suffix(unit)
    )]
    InvalidValue {
        /// Which value (`placement sd`, `trials`, ...).
        quantity: &'static str,
        /// The offending value.
        value: f64,
        /// Its unit (`deg`, `mm`, or empty).
        unit: &'static str,
        /// What it must be.
        requirement: &'static str,
    },
    /// A method specification could not be understood.
    #[error("method {spec:?}: {reason}")]
    InvalidMethod {
        /// The text as given.
        spec: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The true geometry is not a usable linkage for this setting.
    #[error("true geometry l1 = {l1_mm} mm, h = {h_mm:?} mm: {reason}")]
    BadTruth {
        /// l1, mm.
        l1_mm: f64,
        /// h1..h4, mm.
        h_mm: [f64; 4],
        /// What is wrong.
        reason: String,
    },
    /// No sampled true geometry passed the checks.
    #[error(
        "no true geometry sampled from the ranges passed the checks in {tries} tries (trial {trial}); last problem: {last}"
    )]
    NoTruth {
        /// The trial.
        trial: usize,
        /// Attempts made.
        tries: usize,
        /// Why the last attempt was rejected.
        last: String,
    },
    /// The measurement model rejected a geometry.
    #[error(transparent)]
    Model(#[from] ModelError),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_unitless_value_has_no_stray_space() {
        let e = |unit| EvalError::InvalidValue {
            quantity: "trials",
            value: 0.0,
            unit,
            requirement: "1..=10",
        };
        assert_eq!(e("").to_string(), "trials = 0 is invalid (must be 1..=10)");
        assert_eq!(
            e("deg").to_string(),
            "trials = 0 deg is invalid (must be 1..=10)"
        );
    }
}
