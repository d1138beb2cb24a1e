//! `read_recording_columns`: a CSV recording of `exoglove run --record`
//! read by `exoglove_publish::csv::read_recording` (the reader `exoglove
//! replay` uses: whole rows only, the `hello` sidecar checked against the
//! columns), returned column by column as numpy arrays.

use crate::value_error;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyList;

/// Reads the recording at `path`. Returns `(columns, hello_json,
/// skipped_partial_bytes)`: `columns` is a list of `(name, array)` in the
/// file's column order (`seq`, `device_time_us`, `capture_ns`, `publish_ns`,
/// `session` as uint64, `session` 0 for a file from before that column; per joint `theta_rad`, `alpha_rad` as float64 and `ok` as
/// bool; `force<i>_n` as float64), `hello_json` the sidecar's `hello` as
/// JSON or `None`. Every error is a `ValueError` with `exoglove replay`'s message.
#[pyfunction]
pub fn read_recording_columns<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
) -> PyResult<(Bound<'py, PyList>, Option<String>, usize)> {
    let rec = py
        .detach(|| exoglove_publish::csv::read_recording(&path))
        .map_err(value_error)?;
    let cols = PyList::empty(py);
    let s = &rec.samples;
    let u64s =
        |f: fn(&exoglove_schema::SampleMsg) -> u64| -> Vec<u64> { s.iter().map(f).collect() };
    cols.append(("seq", u64s(|m| u64::from(m.seq)).into_pyarray(py)))?;
    cols.append((
        "device_time_us",
        u64s(|m| m.device_time_us).into_pyarray(py),
    ))?;
    cols.append(("capture_ns", u64s(|m| m.capture_ns).into_pyarray(py)))?;
    cols.append(("publish_ns", u64s(|m| m.publish_ns).into_pyarray(py)))?;
    cols.append(("session", u64s(|m| u64::from(m.session)).into_pyarray(py)))?;
    for name in &rec.joints {
        let get = |m: &exoglove_schema::SampleMsg| m.joints.get(name).copied();
        let theta: Vec<f64> = s
            .iter()
            .map(|m| get(m).map_or(f64::NAN, |v| v.theta_rad))
            .collect();
        let alpha: Vec<f64> = s
            .iter()
            .map(|m| get(m).map_or(f64::NAN, |v| v.alpha_rad))
            .collect();
        let ok: Vec<bool> = s.iter().map(|m| get(m).is_some_and(|v| v.ok)).collect();
        cols.append((format!("{name}.theta_rad"), theta.into_pyarray(py)))?;
        cols.append((format!("{name}.alpha_rad"), alpha.into_pyarray(py)))?;
        cols.append((format!("{name}.ok"), ok.into_pyarray(py)))?;
    }
    for i in 0..rec.force_channels {
        let f: Vec<f64> = s
            .iter()
            .map(|m| m.forces_n.get(i).copied().unwrap_or(f64::NAN))
            .collect();
        cols.append((format!("force{i}_n"), f.into_pyarray(py)))?;
    }
    let hello = match &rec.hello {
        Some(h) => Some(serde_json::to_string(h).map_err(value_error)?),
        None => None,
    };
    Ok((cols, hello, rec.skipped_partial_bytes))
}
