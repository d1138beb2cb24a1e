//! The in-process simulated glove: its settings from the command line
//! (`--script`, seed), its device id, and starting it.

use anyhow::{Context, Result, bail};
use exoglove_core::Angle;
use exoglove_glove::GloveDescription;
use exoglove_sim::{NoiseModel, Script, SimDevice, VirtualHand};
use exoglove_sim_runner::{SimEndpoint, SimHandle, SimRunner};

/// The device id the simulator announces.
pub const SIM_DEVICE_ID: u64 = 0x5eed_0000_e0e0_0001;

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
    start_sim_logged(desc, s, endpoint, faults, None)
}

/// Like [`start_sim`], writing every command the glove receives to `log`
/// (`exoglove sim --log-commands FILE`).
pub fn start_sim_logged(
    desc: &GloveDescription,
    s: &SimSettings,
    endpoint: SimEndpoint,
    faults: exoglove_sim_runner::LineFaults,
    log: Option<exoglove_sim_runner::CommandLog>,
) -> Result<SimHandle> {
    let hand = VirtualHand::new(desc, |_| None, s.script.clone(), s.noise, s.seed)?;
    SimRunner::start_logged(
        SimDevice::new(hand, desc, SIM_DEVICE_ID),
        endpoint,
        faults,
        log,
    )
    .context("cannot start the simulated glove")
}
