//! `calibrate_toml`: `exoglove calibrate FILE --json` as a function, on the
//! text of a calibration file, through the parser and the whole-file
//! calibration the CLI uses (`exoglove_calib::file`): this module only turns
//! the keyword arguments into the run.

use crate::value_error;
use exoglove_calib::file::{
    FileReport, FileRequest, MethodName, Untimed, calibrate_file, parse_calibration_file,
};
use exoglove_calib::{GaOptions, MapOptions, Objective, Options};
use pyo3::prelude::*;

/// The options of `exoglove calibrate`, with its defaults.
#[derive(Debug, Clone)]
struct Settings {
    method: String,
    objective: String,
    seed: u64,
    generations: usize,
    population: usize,
    max_spread_deg: f64,
    gap_tol_deg: f64,
    max_boxes: usize,
    placement_sd_deg: f64,
    sensor_sd_deg: f64,
    ruler_sd_mm: f64,
}

/// Calibrates every joint of a calibration file's text; returns the CLI's
/// `--json` document ([`FileReport`]: `method`, `objective`, `prior` with
/// `map`, `seed`, `joints`, `fingers`, `warnings` when there are any),
/// without the solve times, as a JSON string. `source` names the file in messages (as
/// the CLI prefixes parse errors with the path); every error is a
/// `ValueError`.
#[pyfunction]
#[pyo3(signature = (
    text, source, method = "optimal".to_owned(), objective = "minimax".to_owned(),
    seed = GaOptions::DEFAULT_SEED, generations = GaOptions::default().generations,
    population = GaOptions::default().population, max_spread_deg = 1.0,
    gap_tol_deg = Options::default().gap_tol.deg(), max_boxes = Options::default().max_boxes,
    placement_sd_deg = MapOptions::REFERENCE.placement_sd.deg(),
    sensor_sd_deg = MapOptions::REFERENCE.sensor_sd.deg(),
    ruler_sd_mm = MapOptions::REFERENCE.ruler_sd_mm,
))]
pub fn calibrate_toml(
    py: Python<'_>,
    text: &str,
    source: &str,
    method: String,
    objective: String,
    seed: u64,
    generations: usize,
    population: usize,
    max_spread_deg: f64,
    gap_tol_deg: f64,
    max_boxes: usize,
    placement_sd_deg: f64,
    sensor_sd_deg: f64,
    ruler_sd_mm: f64,
) -> PyResult<String> {
    let settings = Settings {
        method,
        objective,
        seed,
        generations,
        population,
        max_spread_deg,
        gap_tol_deg,
        max_boxes,
        placement_sd_deg,
        sensor_sd_deg,
        ruler_sd_mm,
    };
    let text = text.to_owned();
    let source = source.to_owned();
    py.detach(move || run(&text, &source, &settings))
        .map_err(value_error)
}

fn run(text: &str, source: &str, s: &Settings) -> Result<String, String> {
    let parsed = parse_calibration_file(text).map_err(|e| format!("{source}: {e}"))?;
    let objective = match s.objective.as_str() {
        "minimax" => Objective::Minimax,
        "lsq" => Objective::LeastSquares,
        other => {
            return Err(format!(
                "objective = {other:?} is not one of \"minimax\", \"lsq\""
            ));
        }
    };
    let method = MethodName::parse(&s.method).ok_or_else(|| {
        format!(
            "method = {:?} is not one of \"optimal\", \"ga\", \"two-posture\", \"map\"",
            s.method
        )
    })?;
    let request = FileRequest {
        method,
        objective,
        seed: s.seed,
        generations: s.generations,
        population: s.population,
        max_spread_deg: s.max_spread_deg,
        gap_tol_deg: s.gap_tol_deg,
        max_boxes: s.max_boxes,
        placement_sd_deg: s.placement_sd_deg,
        sensor_sd_deg: s.sensor_sd_deg,
        ruler_sd_mm: s.ruler_sd_mm,
    };
    let run = request.run().map_err(|e| e.to_string())?;
    let report: FileReport = calibrate_file(&parsed, &run, &Untimed).map_err(|e| e.to_string())?;
    serde_json::to_string(&report).map_err(|e| e.to_string())
}

/// The TOML text of a calibration file given as the JSON of a Python dict
/// (the file's schema: `phalanx`, `joint` = list of tables), for
/// [`calibrate_toml`]: the dict goes through the same parser as a file.
#[pyfunction]
pub fn dict_json_to_toml(json_text: &str) -> PyResult<String> {
    let value: toml::Value = serde_json::from_str(json_text)
        .map_err(|e| value_error(format!("calibration dict: {e}")))?;
    if !value.is_table() {
        return Err(value_error(
            "calibration dict: expected a dict with a \"joint\" list",
        ));
    }
    toml::to_string(&value).map_err(|e| value_error(format!("calibration dict: {e}")))
}
