//! The table a guided calibration prints (like the paper's Table 1), with
//! the error against the simulator's hidden truth and, when asked, the
//! expected full-range error.

use anyhow::{Context, Result};
use exoglove_core::Angle;
use exoglove_glove::{GloveDescription, JointKind};
use exoglove_live::guided::{self, GuidedResult};
use exoglove_sim_runner::SimHandle;

/// The flexion range over which to score a joint: 0..90 deg, DIP 0..Eq 16(90 deg).
pub fn scoring_range(kind: JointKind) -> (Angle, Angle) {
    let hi = match kind {
        JointKind::Dip => exoglove_core::hand::dip_from_pip(Angle::from_deg(90.0)),
        _ => Angle::from_deg(90.0),
    };
    (Angle::ZERO, hi)
}

/// What `--expected-error` needs to simulate a guided calibration.
#[derive(Debug, Clone)]
pub struct ExpectedSpec {
    /// The stated noise.
    pub noise: exoglove_calib::MapOptions,
    /// Sessions per joint.
    pub trials: usize,
    /// Seed.
    pub seed: u64,
    /// The guided calibration's method.
    pub method: exoglove_calib::Method,
    /// Its objective.
    pub objective: exoglove_calib::Objective,
    /// Its bounds: nominal h +- this, mm.
    pub bounds_margin_mm: f64,
}

/// Prints the table of a guided calibration (with the error against the
/// truth on the simulator, and the expected error when asked).
pub fn print_calibration(
    desc: &GloveDescription,
    result: &GuidedResult,
    sim: Option<&SimHandle>,
    expected: Option<&ExpectedSpec>,
) -> Result<()> {
    let mut t = String::new();
    t += &format!(
        "{:<11} {:>8} {:>8} {:>8} {:>8} {:>9} {:>9}",
        "joint", "h1_mm", "h2_mm", "h3_mm", "h4_mm", "E_max_deg", "rms_deg"
    );
    if expected.is_some() {
        t += &format!(" {:>16} {:>16}", "expected_rms_deg", "expected_p90_deg");
    }
    if sim.is_some() {
        t += &format!(" {:>15} {:>15}", "truth_rms_deg", "truth_max_deg");
    }
    let mut first_expected = None;
    for (spec, c) in desc.joints.iter().zip(&result.joints) {
        let h = c.geometry.h_mm;
        t += &format!(
            "\n{:<11} {:>8.4} {:>8.4} {:>8.4} {:>8.4} {:>9.3} {:>9.3}",
            c.name,
            h[0],
            h[1],
            h[2],
            h[3],
            c.e_max.deg(),
            c.e_rms.deg()
        );
        if let Some(x) = expected {
            let problem = guided::joint_problem(spec, &[], x.bounds_margin_mm);
            let e = exoglove_eval::expected_error(
                c,
                &problem,
                &x.method,
                x.objective,
                &x.noise,
                x.trials,
                x.seed,
            )
            .with_context(|| format!("{}: --expected-error", c.name))?;
            let d = |v| crate::accuracy::deg_cell(v, 3);
            let deg = |a: Option<Angle>| a.map(Angle::deg);
            t += &format!(" {:>16} {:>16}", d(deg(e.rms_median)), d(deg(e.rms_p90)));
            first_expected.get_or_insert(e);
        }
        if let Some(sim) = sim {
            let truth = sim.device().hand().truth(&c.name);
            match truth.and_then(|g| {
                guided::error_against_truth(c, &g, scoring_range(spec.name.kind), 180)
            }) {
                Some((rms, max)) => t += &format!(" {:>15.3} {:>15.3}", rms.deg(), max.deg()),
                None => t += &format!(" {:>15} {:>15}", "n/a", "n/a"),
            }
        }
    }
    if let Some(e) = &first_expected {
        t += &format!(
            "\n(expected_*: median and 90th percentile of the full-range RMS over {} simulated sessions of this protocol on each calibrated linkage, placement sd {} deg, sensor sd {} deg, seed {})",
            e.trials,
            e.noise.placement_sd.deg(),
            e.noise.sensor_sd.deg(),
            e.seed
        );
    }
    if sim.is_some() {
        t += "\n(truth_*: error of the calibrated theta(alpha) against the simulator's hidden geometry over the whole flexion range)";
    }
    for (finger, m) in &exoglove_publish::phalanx_mm_json(&result.phalanges) {
        let parts: Vec<String> = m.iter().map(|(k, v)| format!("{k} {v:.2}")).collect();
        t += &format!("\nphalanges {finger}: {} mm", parts.join(", "));
    }
    crate::out::line(&t)?;
    // After the table, on stderr: joints whose fit block placement and
    // sensor noise cannot explain.
    for w in result
        .joints
        .iter()
        .filter_map(exoglove_calib::plausibility::check)
    {
        eprintln!("warning: {}", w.message());
    }
    Ok(())
}
