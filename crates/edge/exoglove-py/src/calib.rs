//! `calibrate_toml`: `exoglove calibrate FILE --json` as a function, on the
//! text of a calibration file, through the parser the CLI uses
//! (`exoglove_calib::file`).

use crate::value_error;
use exoglove_calib::file::parse_calibration_file;
use exoglove_calib::finger::Phalanges;
use exoglove_calib::{
    GaOptions, JointCalibration, MapOptions, Method, Objective, Options, calibrate_joint,
};
use exoglove_core::{Angle, Finger};
use pyo3::prelude::*;
use serde_json::{Value, json};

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
/// `--json` document (`method`, `objective`, `seed`, `joints`, `fingers`,
/// `warnings`) as a JSON string. `source` names the file in messages (as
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
    if !(s.gap_tol_deg.is_finite() && s.gap_tol_deg > 0.0) {
        return Err(format!(
            "gap_tol_deg = {} must be finite and > 0",
            s.gap_tol_deg
        ));
    }
    let noise = MapOptions {
        placement_sd: Angle::from_deg(s.placement_sd_deg),
        sensor_sd: Angle::from_deg(s.sensor_sd_deg),
        ruler_sd_mm: s.ruler_sd_mm,
    };
    let method = match s.method.as_str() {
        "optimal" => Method::Optimal,
        "ga" => Method::Ga(GaOptions {
            seed: s.seed,
            generations: s.generations,
            population: s.population,
            ..GaOptions::default()
        }),
        "two-posture" => Method::TwoPosture,
        "map" => Method::Map(noise),
        other => {
            return Err(format!(
                "method = {other:?} is not one of \"optimal\", \"ga\", \"two-posture\", \"map\""
            ));
        }
    };
    let options = Options {
        objective,
        max_spread: Angle::from_deg(s.max_spread_deg),
        gap_tol: Angle::from_deg(s.gap_tol_deg),
        max_boxes: s.max_boxes.max(1),
        ..Options::default()
    };
    let mut calibrated: Vec<JointCalibration> = Vec::with_capacity(parsed.joints.len());
    for joint in &parsed.joints {
        let problem = joint
            .chained_problem(&calibrated)
            .map_err(|e| e.to_string())?;
        let cal = calibrate_joint(&problem, &method, &options).map_err(|e| e.to_string())?;
        calibrated.push(cal);
    }
    let fingers = parsed
        .complete_fingers(&calibrated)
        .map_err(|e| e.to_string())?;
    let mut joints: Vec<Value> = calibrated.iter().map(joint_json).collect();
    for (j, fj) in joints.iter_mut().zip(&parsed.joints) {
        let Some(hand) = fj.hand else { continue };
        if let Some((_, ph)) = fingers.iter().find(|(f, _)| *f == hand.finger)
            && let Some(l) = ph.of(hand.kind)
        {
            j["phalanx_mm"] = json!(l.value_mm);
            j["phalanx_range_mm"] = json!([l.range_mm.0, l.range_mm.1]);
        }
    }
    let warnings: Vec<Value> = calibrated
        .iter()
        .filter_map(exoglove_calib::plausibility::check)
        .map(|w| {
            json!({
                "joint": w.joint,
                "e_max_deg": w.e_max.deg(),
                "threshold_deg": exoglove_calib::plausibility::IMPLAUSIBLE_E_MAX_DEG,
                "message": w.message(),
            })
        })
        .collect();
    let map = s.method == "map";
    let out = json!({
        "method": s.method,
        "objective": if map { "lsq + ruler prior" } else { objective.name() },
        "seed": s.seed,
        "joints": joints,
        "fingers": fingers.iter().map(|(f, ph)| finger_json(*f, ph)).collect::<Vec<_>>(),
        "warnings": warnings,
    });
    Ok(out.to_string())
}

fn joint_json(c: &JointCalibration) -> Value {
    let id = c.identifiable;
    let m = c.constraints;
    json!({
        "name": c.name,
        "method": c.method,
        "objective": c.objective.name(),
        "l1_mm": c.geometry.l1_mm,
        "h_mm": c.geometry.h_mm,
        "r1_mm": id.r1_mm,
        "r2_mm": id.r2_mm,
        "phi_deg": id.phi.deg(),
        "e_max_deg": c.e_max.deg(),
        "e_rms_deg": c.e_rms.deg(),
        "residuals_deg": c.residuals.iter().map(|r| r.deg()).collect::<Vec<_>>(),
        "h_range_mm": c.h_range_mm.map(|(a, b)| [a, b]),
        "constraints_satisfied": m.all_hold(),
        "constraint_margins_mm": {
            "eq7_mm": m.eq7_margin_mm,
            "eq8_mm": m.eq8_margin_mm,
            "eq9_mm": m.eq9_margin_mm,
            "eq10_mm": m.eq10_margin_mm,
        },
        "postures": c.postures.iter().map(|p| json!({
            "theta_deg": p.theta.deg(),
            "alpha_deg": p.alpha.deg(),
            "samples_used": p.samples_used,
            "samples_rejected": p.samples_rejected,
            "spread_deg": p.spread.deg(),
        })).collect::<Vec<_>>(),
        "certificate": c.certificate.map(|k| json!({
            "kind": k.kind.name(),
            "lower_bound_deg": k.lower_bound.deg(),
            "certified_gap_deg": k.gap.deg(),
            "closed": k.closed,
            "boxes": k.boxes,
        })),
        "ga": c.ga.map(|g| json!({
            "seed": g.seed,
            "generations": g.generations,
            "evaluations": g.evaluations,
        })),
        "phalanx_mm": null,
        "phalanx_range_mm": null,
    })
}

fn finger_json(f: Finger, ph: &Phalanges) -> Value {
    let mut v = serde_json::Map::new();
    let mut r = serde_json::Map::new();
    for (kind, l) in ph.by_kind() {
        v.insert(kind.as_str().to_owned(), json!(l.value_mm));
        r.insert(
            kind.as_str().to_owned(),
            json!([l.range_mm.0, l.range_mm.1]),
        );
    }
    json!({ "finger": f.as_str(), "phalanx_mm": v, "phalanx_range_mm": r })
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
