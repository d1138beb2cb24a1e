//! # exoglove-eval
//!
//! How accurate is a calibration protocol, before a subject sits through
//! it? This crate simulates the four-posture calibration of the paper (Sun,
//! Bao et al., "Angle measurement and calibration of force feedback
//! dataglove") many times and measures what each method gets wrong over the
//! *whole* flexion range, not just at the blocks.
//!
//! One trial: a true hand (fixed, or drawn from ranges), ruler values of
//! h1..h4 (truth + N(0, sd)), and for each method a session on its blocks:
//! the finger rests at `block + N(0, s)`, each of the `samples` alpha
//! readings carries N(0, sd) sensor noise. The method calibrates
//! `(r1, r2, phi)`; the score is `theta_calibrated(alpha_true(theta)) - theta`
//! over a grid of the scored range (RMS and max). Over the trials:
//! median, quartiles, p90 ([`stats::Summary`]).
//!
//! * [`setting`]: truth, noise, bounds, scored range; [`Setting::paper_pip`]
//!   is the reference setting.
//! * [`method`]: the methods (`optimal`, `optimal-lsq`, `ga`,
//!   `three-posture`, `two-posture`, `seven-posture`, `N-posture`,
//!   `ruler-map`, or `ESTIMATOR@A/B/...`).
//! * [`map`]: the ruler-prior (MAP) estimator.
//! * [`montecarlo`]: [`evaluate_serial`] (and `evaluate_parallel` with the
//!   `parallel` feature).
//! * [`advise`]: which block angles minimise the expected full-range RMS.
//! * [`expected`]: the expected full-range error of one calibration, a
//!   Monte Carlo of its own protocol on its calibrated linkage.
//! * [`mod@reference`]: the reference figures (an independent cross-check,
//!   `crates/pure/exoglove-eval/cross-check/reference_mc.py`), and how our order of
//!   the methods compares with theirs.
//! * [`report`]: the documents of a comparison and of an advice (what
//!   `exoglove evaluate --json` prints), built from the results.
//! * [`uncertainty`]: bootstrap intervals of the medians and paired
//!   comparisons; the ranking says which neighbours the data cannot order.
//!
//! **This crate does no I/O and reads no clock.** Every random number comes
//! from a ChaCha8 stream keyed by the caller's seed, its purpose and the
//! trial ([`simulate`]), so a result depends on the seed alone: not on the
//! thread count, the order the trials run in, or the other methods run
//! alongside.
//!
//! ```
//! use exoglove_core::Angle;
//! use exoglove_eval::{MethodSpec, NoiseModel, Plan, Setting, evaluate_serial};
//!
//! let setting = Setting::paper_pip(NoiseModel::reference(Angle::from_deg(0.5)));
//! let methods = vec![MethodSpec::parse("optimal-lsq")?, MethodSpec::parse("three-posture")?];
//! let eval = evaluate_serial(&Plan::new(setting, methods, 8, 1), &|| {})?;
//! let (four, three) = (&eval.summaries[0], &eval.summaries[1]);
//! // Extrapolating from 60 to 90 deg costs accuracy.
//! assert!(four.rms.median < three.rms.median);
//! # Ok::<(), exoglove_eval::EvalError>(())
//! ```

pub mod advise;
pub mod error;
pub mod expected;
/// The small fits, now in `exoglove-calib` (re-exported for the evaluation
/// API and its tests).
pub use exoglove_calib::fit;
/// The ruler-prior estimator, now `exoglove_calib::Method::Map`.
pub use exoglove_calib::map;
pub mod method;
pub mod montecarlo;
pub mod reference;
pub mod report;
pub mod setting;
pub mod simulate;
pub mod stats;
pub mod uncertainty;

pub use error::EvalError;
pub use expected::{ExpectedError, expected_error};
pub use method::{Estimator, MethodSpec};
#[cfg(feature = "parallel")]
pub use montecarlo::evaluate_parallel;
pub use montecarlo::{
    Evaluation, MethodSummary, Outcome, Plan, Score, TrialOutcome, evaluate_serial, run_trial,
};
pub use setting::{BoundsRule, NoiseModel, Setting, Truth};
