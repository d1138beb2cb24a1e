//! Pieces shared by the live-glove subcommands (`sim`, `run`, `demo`,
//! `stop`): the glove description, the device connector, the in-process
//! simulator, guided calibration on the terminal, Ctrl-C.

use anyhow::{Context, Result, bail};
use exoglove_core::Angle;
use exoglove_device::{DeviceSpec, Link, LinkError, SerialLink, UdpLink};
use exoglove_glove::{GloveDescription, JointKind};
use exoglove_live::guided::{self, GuidedError, GuidedResult, Participant, Phase};
use exoglove_sim::{NoiseModel, Script, SimDevice, VirtualHand};
use exoglove_sim_runner::{SimEndpoint, SimHandle, SimRunner};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// The device id the simulator announces.
pub const SIM_DEVICE_ID: u64 = 0x5eed_0000_e0e0_0001;

/// Loads `--glove FILE`, or the shipped description.
pub fn load_glove(path: Option<&Path>) -> Result<GloveDescription> {
    match path {
        None => Ok(GloveDescription::default_glove()),
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read glove description {}", p.display()))?;
            Ok(GloveDescription::from_toml_str(&text)?)
        }
    }
}

/// A stop flag set by Ctrl-C (once per process).
pub fn ctrl_c_flag() -> Arc<AtomicBool> {
    static FLAG: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| {
        let f = Arc::new(AtomicBool::new(false));
        let g = Arc::clone(&f);
        // If a handler is already installed, Ctrl-C keeps its default meaning.
        let _ = ctrlc::set_handler(move || g.store(true, Ordering::Relaxed));
        f
    })
    .clone()
}

/// Settings of the simulated glove from the command line.
#[derive(Debug, Clone)]
pub struct SimSettings {
    /// Motion script.
    pub script: Script,
    /// Noise.
    pub noise: NoiseModel,
    /// Seed.
    pub seed: u64,
}

/// Parses `--script`.
pub fn parse_script(name: &str, theta_deg: f64, period_s: f64) -> Result<Script> {
    if !(period_s.is_finite() && period_s > 0.0) {
        bail!("--period must be a positive number of seconds, got {period_s}");
    }
    if period_s > 3600.0 {
        bail!("--period must be at most an hour, got {period_s} s");
    }
    #[allow(
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss,
        reason = "0 < period_s <= 3600 checked above"
    )]
    let period_us = (period_s * 1e6) as u64;
    Ok(match name {
        "hold" => Script::Hold {
            theta: Angle::from_deg(theta_deg),
        },
        "open-close" => Script::OpenClose {
            lo: Angle::from_deg(5.0),
            hi: Angle::from_deg(80.0),
            period_us,
        },
        "grasp" => Script::Grasp {
            hi: Angle::from_deg(theta_deg.max(10.0)),
            close_us: period_us / 4,
            hold_us: period_us / 4,
        },
        "blocks" => Script::Blocks {
            angles: [0.0, 30.0, 60.0, 90.0].map(Angle::from_deg).to_vec(),
            hold_us: period_us,
        },
        other => bail!("--script {other:?}: expected hold, open-close, grasp or blocks"),
    })
}

/// Starts the simulated glove in this process.
pub fn start_sim(
    desc: &GloveDescription,
    s: &SimSettings,
    endpoint: SimEndpoint,
    faults: exoglove_sim_runner::LineFaults,
) -> Result<SimHandle> {
    let hand = VirtualHand::new(desc, |_| None, s.script.clone(), s.noise, s.seed)?;
    SimRunner::start_with_faults(SimDevice::new(hand, desc, SIM_DEVICE_ID), endpoint, faults)
        .context("cannot start the simulated glove")
}

/// Opens the link a `--device` names (not `sim`).
pub fn connector_for(spec: &DeviceSpec) -> Result<exoglove_live::Connector> {
    let timeout = Duration::from_millis(20);
    Ok(match spec.clone() {
        DeviceSpec::Serial(path) => Box::new(move || -> Result<Box<dyn Link>, LinkError> {
            Ok(Box::new(SerialLink::open(&path, timeout)?))
        }),
        DeviceSpec::Udp(addr) => Box::new(move || -> Result<Box<dyn Link>, LinkError> {
            Ok(Box::new(UdpLink::connect(&addr, timeout)?))
        }),
        DeviceSpec::Sim => bail!("internal: the simulator has no external connector"),
    })
}

/// The serial path of an in-process simulator, as a connector.
pub fn sim_connector(path: PathBuf) -> exoglove_live::Connector {
    Box::new(move || -> Result<Box<dyn Link>, LinkError> {
        Ok(Box::new(SerialLink::open(
            &path,
            Duration::from_millis(20),
        )?))
    })
}

/// Terminal participant: prompts, waits for Enter (unless `auto`), shows a progress bar.
pub struct TerminalUser {
    bar: Option<ProgressBar>,
    sim: Option<Arc<SimHandle>>,
    quiet: bool,
}

impl TerminalUser {
    /// A person at this terminal (`sim: None`), or the simulated user
    /// (`sim: Some`), who needs no Enter.
    pub fn new(sim: Option<Arc<SimHandle>>, quiet: bool) -> Self {
        TerminalUser {
            bar: None,
            sim,
            quiet,
        }
    }
}

impl Participant for TerminalUser {
    fn place(&mut self, block: Angle, k: usize, n: usize) -> Result<(), GuidedError> {
        let msg = format!(
            "posture {}/{}: rest the hand on the standard block's {:.0} deg face (MP and PIP joints at {:.0} deg; DIP follows)",
            k + 1,
            n,
            block.deg(),
            block.deg()
        );
        match &self.sim {
            Some(sim) => {
                if !self.quiet {
                    eprintln!("{msg} [simulated user]");
                }
                let now = sim.now_us();
                sim.device().hand_mut().place(block, now);
            }
            None => {
                eprintln!("{msg}, then press Enter (q + Enter to cancel)");
                let mut line = String::new();
                std::io::stdin()
                    .read_line(&mut line)
                    .map_err(|_| GuidedError::Cancelled)?;
                if line.trim() == "q" {
                    return Err(GuidedError::Cancelled);
                }
            }
        }
        if !self.quiet {
            let bar = ProgressBar::new(100);
            bar.set_style(
                ProgressStyle::with_template("  {prefix:>9} [{bar:30}] {pos:>3}% {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            self.bar = Some(bar);
        }
        Ok(())
    }

    fn progress(&mut self, phase: Phase, fraction: f64, stillness_sd: Angle) {
        if let Some(bar) = &self.bar {
            #[allow(
                clippy::cast_possible_truncation,
                clippy::cast_sign_loss,
                reason = "fraction is 0..=1"
            )]
            bar.set_position((fraction.clamp(0.0, 1.0) * 100.0) as u64);
            match phase {
                Phase::Settling => {
                    bar.set_prefix("settling");
                    bar.set_message(format!("stillness: alpha sd {:.3} deg", stillness_sd.deg()));
                }
                Phase::Capturing => {
                    bar.set_prefix("capturing");
                    bar.set_message(String::new());
                }
            }
        }
    }

    fn captured(&mut self, _block: Angle) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

/// The flexion range over which to score a joint: 0..90 deg, DIP 0..Eq 16(90 deg).
pub fn scoring_range(kind: JointKind) -> (Angle, Angle) {
    let hi = match kind {
        JointKind::Dip => exoglove_core::hand::dip_from_pip(Angle::from_deg(90.0)),
        _ => Angle::from_deg(90.0),
    };
    (Angle::ZERO, hi)
}

/// Prints the calibration table (like the paper's Table 1), with the error
/// against the simulator's hidden truth when `sim` is given.
/// What `--expected-error` needs to simulate a guided calibration.
#[derive(Debug, Clone)]
pub struct ExpectedSpec {
    /// The stated noise.
    pub noise: crate::accuracy::Noise,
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
    for (finger, m) in &result.phalanx_mm {
        let parts: Vec<String> = m.iter().map(|(k, v)| format!("{k} {v:.2}")).collect();
        t += &format!("\nphalanges {finger}: {} mm", parts.join(", "));
    }
    crate::out::line(&t)
}
