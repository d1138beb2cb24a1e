//! Guided calibration on a glove, and what its table reports: E_max and RMS
//! per joint, and, when asked, the expected full-range error (a Monte Carlo
//! of the same protocol on each calibrated linkage) and, on the simulator,
//! the error against its hidden truth. The table's values are computed
//! here; a face renders them.

use crate::error::{Result, RuntimeError};
use exoglove_core::Angle;
use exoglove_eval::expected::ExpectedError;
use exoglove_glove::{GloveDescription, JointKind};
use exoglove_live::guided::{self, GuidedError, GuidedResult, Participant, Phase, Placed};
use exoglove_sim_runner::SimHandle;
use std::sync::Arc;

/// The flexion range over which to score a joint: 0..90 deg, DIP 0..Eq 16(90 deg).
pub fn scoring_range(kind: JointKind) -> (Angle, Angle) {
    let hi = match kind {
        JointKind::Dip => exoglove_core::anatomy::dip_from_pip(Angle::from_deg(90.0)),
        _ => Angle::from_deg(90.0),
    };
    (Angle::ZERO, hi)
}

/// What the expected error needs to simulate a guided calibration.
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

impl ExpectedSpec {
    /// The expected error of a guided calibration run with `cfg`, at the
    /// reference noise, `trials` sessions per joint.
    pub fn for_guided(cfg: &guided::GuidedConfig, trials: usize, seed: u64) -> ExpectedSpec {
        ExpectedSpec {
            noise: exoglove_calib::MapOptions::REFERENCE,
            trials,
            seed,
            method: cfg.method,
            objective: cfg.options.objective,
            bounds_margin_mm: cfg.bounds_margin_mm,
        }
    }
}

/// One joint's row of the table.
#[derive(Debug, Clone)]
pub struct TableRow {
    /// The joint.
    pub name: String,
    /// Its calibrated h1..h4, mm.
    pub h_mm: [f64; 4],
    /// Largest residual at the postures.
    pub e_max: Angle,
    /// RMS residual at the postures.
    pub e_rms: Angle,
    /// The expected full-range error, when asked.
    pub expected: Option<ExpectedError>,
    /// On the simulator: the (RMS, max) error against the hidden truth over
    /// the whole range (`Some(None)`: not computable).
    pub truth: Option<Option<(Angle, Angle)>>,
}

/// The table of a guided calibration.
#[derive(Debug, Clone)]
pub struct CalibrationTable {
    /// One row per joint, in description order.
    pub rows: Vec<TableRow>,
    /// Whether the rows carry the expected error.
    pub expected: bool,
    /// Whether the rows carry the error against the simulator's truth.
    pub simulated: bool,
    /// Phalanx lengths per finger (`finger`, [(`mp`|`pip`|`dip`, mm)]).
    pub phalanges: Vec<(String, Vec<(String, f64)>)>,
    /// Joints whose fit block placement and sensor noise cannot explain.
    pub warnings: Vec<String>,
}

impl CalibrationTable {
    /// The table of `result` on `desc` (with the truth of `sim` and the
    /// expected error of `expected` where given).
    pub fn new(
        desc: &GloveDescription,
        result: &GuidedResult,
        sim: Option<&SimHandle>,
        expected: Option<&ExpectedSpec>,
    ) -> Result<CalibrationTable> {
        let mut rows = Vec::new();
        for (spec, c) in desc.joints.iter().zip(&result.joints) {
            let expected = match expected {
                Some(x) => {
                    let problem = guided::joint_problem(spec, &[], x.bounds_margin_mm);
                    Some(
                        exoglove_eval::expected_error(
                            c,
                            &problem,
                            &x.method,
                            x.objective,
                            &x.noise,
                            x.trials,
                            x.seed,
                        )
                        .map_err(|e| {
                            RuntimeError::step(format!("{}: --expected-error", c.name), e)
                        })?,
                    )
                }
                None => None,
            };
            let truth = sim.map(|sim| {
                sim.device().hand().truth(&c.name).and_then(|g| {
                    guided::error_against_truth(c, &g, scoring_range(spec.name.kind), 180)
                })
            });
            rows.push(TableRow {
                name: c.name.clone(),
                h_mm: c.geometry.h_mm,
                e_max: c.e_max,
                e_rms: c.e_rms,
                expected,
                truth,
            });
        }
        let phalanges = exoglove_publish::phalanx_mm_json(&result.phalanges)
            .into_iter()
            .map(|(finger, m)| (finger, m.into_iter().collect()))
            .collect();
        let warnings = result
            .joints
            .iter()
            .filter_map(exoglove_calib::plausibility::check)
            .map(|w| w.message())
            .collect();
        Ok(CalibrationTable {
            rows,
            expected: expected.is_some(),
            simulated: sim.is_some(),
            phalanges,
            warnings,
        })
    }
}

/// The simulated user: places the simulated fingers on each block as the
/// calibration asks, and lets `shown` show the progress.
///
/// It places at the device time of the last sample the calibration used
/// ([`Participant::place_at`]), not at the glove's device time when the host
/// gets round to asking, which depends on the host's timing: with the
/// simulator's seed, the whole calibration is then a function of device
/// time, and the same seed gives the same table run after run.
pub struct SimulatedUser {
    sim: Arc<SimHandle>,
    shown: Box<dyn Participant + Send>,
}

impl SimulatedUser {
    /// The simulated user of `sim`, shown through `shown`.
    pub fn new(sim: Arc<SimHandle>, shown: Box<dyn Participant + Send>) -> SimulatedUser {
        SimulatedUser { sim, shown }
    }
}

impl Participant for SimulatedUser {
    fn place(&mut self, block: Angle, k: usize, n: usize) -> Result<(), GuidedError> {
        // Asked without a sample's time: the glove's time now.
        let now = self.sim.now_us();
        self.place_at(block, k, n, now).map(|_| ())
    }
    fn place_at(
        &mut self,
        block: Angle,
        k: usize,
        n: usize,
        seen_us: u64,
    ) -> Result<Placed, GuidedError> {
        self.shown.place(block, k, n)?;
        self.sim.device().hand_mut().place(block, seen_us);
        Ok(Placed::At(seen_us))
    }
    fn progress(&mut self, phase: Phase, fraction: f64, stillness_sd: Angle) {
        self.shown.progress(phase, fraction, stillness_sd);
    }
    fn captured(&mut self, block: Angle) {
        self.shown.captured(block);
    }
}

/// The table as text, like the paper's Table 1, with the
/// error against the simulator's hidden truth and, when asked, the
/// expected full-range error.
impl std::fmt::Display for CalibrationTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let table = self;
        let mut t = format!(
            "{:<11} {:>8} {:>8} {:>8} {:>8} {:>9} {:>9}",
            "joint", "h1_mm", "h2_mm", "h3_mm", "h4_mm", "E_max_deg", "rms_deg"
        );
        if table.expected {
            t += &format!(" {:>16} {:>16}", "expected_rms_deg", "expected_p90_deg");
        }
        if table.simulated {
            t += &format!(" {:>15} {:>15}", "truth_rms_deg", "truth_max_deg");
        }
        for r in &table.rows {
            let h = r.h_mm;
            t += &format!(
                "\n{:<11} {:>8.4} {:>8.4} {:>8.4} {:>8.4} {:>9.3} {:>9.3}",
                r.name,
                h[0],
                h[1],
                h[2],
                h[3],
                r.e_max.deg(),
                r.e_rms.deg()
            );
            if let Some(e) = &r.expected {
                let d = |v: Option<f64>| v.map_or_else(|| "fail".to_owned(), |v| format!("{v:.3}"));
                let deg = |a: Option<Angle>| a.map(Angle::deg);
                t += &format!(" {:>16} {:>16}", d(deg(e.rms_median)), d(deg(e.rms_p90)));
            }
            match r.truth {
                Some(Some((rms, max))) => t += &format!(" {:>15.3} {:>15.3}", rms.deg(), max.deg()),
                Some(None) => t += &format!(" {:>15} {:>15}", "n/a", "n/a"),
                None => {}
            }
        }
        if let Some(e) = table.rows.iter().find_map(|r| r.expected.as_ref()) {
            t += &format!(
                "\n(expected_*: median and 90th percentile of the full-range RMS over {} simulated sessions of this protocol on each calibrated linkage, placement sd {} deg, sensor sd {} deg, seed {})",
                e.trials,
                e.noise.placement_sd.deg(),
                e.noise.sensor_sd.deg(),
                e.seed
            );
        }
        if table.simulated {
            t += "\n(truth_*: error of the calibrated theta(alpha) against the simulator's hidden geometry over the whole flexion range)";
        }
        for (finger, m) in &table.phalanges {
            let parts: Vec<String> = m.iter().map(|(k, v)| format!("{k} {v:.2}")).collect();
            t += &format!("\nphalanges {finger}: {} mm", parts.join(", "));
        }
        f.write_str(&t)
    }
}
