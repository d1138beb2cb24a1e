//! Errors of the design analysis. Each variant names the quantity at fault.

use exoglove_core::ModelError;

/// An error of the design analysis.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DesignError {
    /// The measurement model rejected a geometry (invalid length, cannot assemble...).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A range `[from, to]` is not finite or not increasing.
    #[error(
        "{quantity}: range {from}..{to} {unit} is invalid (need finite values with from {requirement} to)"
    )]
    InvalidRange {
        /// Which range (`flexion range`, `l1`, `h3`, ...).
        quantity: &'static str,
        /// Lower end, in `unit`.
        from: f64,
        /// Upper end, in `unit`.
        to: f64,
        /// `deg` or `mm`.
        unit: &'static str,
        /// `<` or `<=`.
        requirement: &'static str,
    },
    /// A step, margin or count is out of its allowed domain.
    #[error("{quantity} = {value} {unit} is invalid (must be {requirement})")]
    InvalidValue {
        /// Which value (`theta step`, `margin`, `grid points`...).
        quantity: &'static str,
        /// The offending value.
        value: f64,
        /// Its unit (`deg`, `mm`, or empty).
        unit: &'static str,
        /// What it must be.
        requirement: &'static str,
    },
    /// A sweep was asked for with no curves.
    #[error("the sweep has no curves: give at least one geometry")]
    EmptySweep,
    /// Curves compared for a trend were not sampled at the same angles.
    #[error("curve {index} ({label}) is not sampled on the same theta grid as curve 0")]
    GridMismatch {
        /// Index of the offending curve.
        index: usize,
        /// Its label.
        label: String,
    },
    /// The search found no design that satisfies Eqs 7-10 over the flexion range.
    #[error(
        "no design in the given ranges satisfies Eqs 7-10 over {theta_from_deg}..{theta_to_deg} deg with margin {margin_mm} mm ({evaluated} evaluated; most common failure: {most_common})"
    )]
    NoFeasibleDesign {
        /// Designs evaluated.
        evaluated: usize,
        /// Start of the flexion range, deg.
        theta_from_deg: f64,
        /// End of the flexion range, deg.
        theta_to_deg: f64,
        /// The margin asked for, mm.
        margin_mm: f64,
        /// The reason most candidates failed.
        most_common: &'static str,
    },
}
