//! # exoglove-py
//!
//! The native core of the `exoglove` Python package (PyO3, built by maturin
//! into an abi3 wheel): the measurement model of `exoglove-core` with
//! numpy-vectorised functions, the calibration engine of `exoglove-calib`
//! fed by the same file parser as `exoglove calibrate`, and the recording
//! reader of `exoglove-publish`.
//!
//! Every error of the Rust crates reaches Python as a `ValueError` whose
//! message is the one the CLI prints after `error: `. The Python package
//! (`python/exoglove`) wraps this module (`exoglove._native`) in dataclasses,
//! a pandas reader, the live-stream client and the Lab Streaming Layer
//! bridge.

mod calib;
mod model;
mod recording;

use pyo3::prelude::*;

/// The extension module `exoglove._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<model::JointModel>()?;
    m.add_function(wrap_pyfunction!(calib::calibrate_toml, m)?)?;
    m.add_function(wrap_pyfunction!(calib::dict_json_to_toml, m)?)?;
    m.add_function(wrap_pyfunction!(recording::read_recording_columns, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

/// A Rust error as the `ValueError` carrying its message.
pub(crate) fn value_error(e: impl std::fmt::Display) -> PyErr {
    pyo3::exceptions::PyValueError::new_err(e.to_string())
}
