//! The in-process simulated glove: its motion scripts by name, its device
//! id, and starting it on a real pseudo-terminal (or UDP port) through
//! `exoglove-sim-runner`, so the host opens it as it opens a USB glove.

use crate::error::{Result, RuntimeError};
use exoglove_core::{Angle, Hand};
use exoglove_glove::GloveDescription;
use exoglove_sim::{NoiseModel, Script, SimDevice, VirtualHand};
pub use exoglove_sim_runner::{CommandLog, LineFaults, SimEndpoint, SimHandle};

/// The device id a simulated right-hand glove announces.
pub const SIM_DEVICE_ID: u64 = 0x5eed_0000_e0e0_0001;

/// The device id of a simulated glove of `hand`: the two gloves of a
/// two-glove run are two devices (a right glove keeps [`SIM_DEVICE_ID`],
/// so its profiles stay valid).
pub fn sim_device_id(hand: Hand) -> u64 {
    match hand {
        Hand::Right => SIM_DEVICE_ID,
        Hand::Left => SIM_DEVICE_ID + 1,
    }
}

/// Settings of a simulated glove.
#[derive(Debug, Clone)]
pub struct SimSettings {
    /// Motion script.
    pub script: Script,
    /// Noise.
    pub noise: NoiseModel,
    /// Seed.
    pub seed: u64,
}

/// A motion script by name (`hold`, `open-close`, `grasp`, `blocks`), with
/// the flexion of `hold` (and the grasp's closed angle) and the period of
/// `open-close` and `grasp` (or the time per block posture).
pub fn parse_script(name: &str, theta: Angle, period_s: f64) -> Result<Script> {
    if !(period_s.is_finite() && period_s > 0.0) {
        return Err(RuntimeError::plan(format!(
            "--period must be a positive number of seconds, got {period_s}"
        )));
    }
    if period_s > 3600.0 {
        return Err(RuntimeError::plan(format!(
            "--period must be at most an hour, got {period_s} s"
        )));
    }
    #[allow(
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss,
        reason = "0 < period_s <= 3600 checked above"
    )]
    let period_us = (period_s * 1e6) as u64;
    Ok(match name {
        "hold" => Script::Hold { theta },
        "open-close" => Script::OpenClose {
            lo: Angle::from_deg(5.0),
            hi: Angle::from_deg(80.0),
            period_us,
        },
        "grasp" => Script::Grasp {
            hi: Angle::from_rad(theta.rad().max(Angle::from_deg(10.0).rad())),
            close_us: period_us / 4,
            hold_us: period_us / 4,
        },
        "blocks" => Script::Blocks {
            angles: [0.0, 30.0, 60.0, 90.0].map(Angle::from_deg).to_vec(),
            hold_us: period_us,
        },
        other => {
            return Err(RuntimeError::plan(format!(
                "--script {other:?}: expected hold, open-close, grasp or blocks"
            )));
        }
    })
}

/// Starts the simulated glove in this process.
pub fn start(
    desc: &GloveDescription,
    s: &SimSettings,
    endpoint: SimEndpoint,
    faults: LineFaults,
) -> Result<SimHandle> {
    start_logged(desc, s, endpoint, faults, None)
}

/// Like [`start`], writing every command the glove receives to `log`.
pub fn start_logged(
    desc: &GloveDescription,
    s: &SimSettings,
    endpoint: SimEndpoint,
    faults: LineFaults,
    log: Option<CommandLog>,
) -> Result<SimHandle> {
    let hand = VirtualHand::new(desc, |_| None, s.script.clone(), s.noise, s.seed)?;
    exoglove_sim_runner::SimRunner::start_logged(
        SimDevice::new(hand, desc, sim_device_id(desc.handedness)),
        endpoint,
        faults,
        log,
    )
    .map_err(|e| RuntimeError::step("cannot start the simulated glove", e))
}

/// A simulated glove at rest (flexion 0) on a pseudo-terminal, for a run
/// or a guided calibration (which places its fingers).
pub fn start_at_rest(desc: &GloveDescription, seed: u64) -> Result<SimHandle> {
    let s = SimSettings {
        script: Script::Hold { theta: Angle::ZERO },
        noise: NoiseModel::default(),
        seed,
    };
    start(
        desc,
        &s,
        SimEndpoint::Pty { link: None },
        LineFaults::default(),
    )
}

/// How a served simulator ended ([`serve_until`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Served {
    /// How long it ran.
    pub elapsed: std::time::Duration,
    /// Its watchdog's trips.
    pub watchdog_trips: usize,
    /// Whether its Stop was latched at the end.
    pub stop_latched: bool,
}

/// Serves `sim` until `stop` is set or `limit` has passed, then stops it.
pub fn serve_until(
    sim: SimHandle,
    stop: &std::sync::atomic::AtomicBool,
    limit: Option<std::time::Duration>,
) -> Result<Served> {
    let start = std::time::Instant::now();
    while !stop.load(std::sync::atomic::Ordering::Relaxed)
        && limit.is_none_or(|l| start.elapsed() < l)
    {
        if !sim.is_running() {
            return Err(RuntimeError::Failed {
                what: "the simulator thread stopped".into(),
            });
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let (watchdog_trips, status) = {
        let d = sim.device();
        (d.watchdog_trips().len(), d.status())
    };
    sim.stop()
        .map_err(|e| RuntimeError::step("cannot stop the simulated glove", e))?;
    Ok(Served {
        elapsed: start.elapsed(),
        watchdog_trips,
        stop_latched: status.contains(exoglove_protocol::StatusFlags::STOP_LATCHED),
    })
}

/// The noise and line faults of a simulated glove, checked: sds are
/// non-negative degrees, probabilities within [0, 1] (each named as the
/// command line names it).
pub fn check_settings(
    sensor_sd_deg: f64,
    placement_sd_deg: f64,
    line_corrupt: f64,
    line_drop: f64,
) -> Result<()> {
    for (name, v) in [
        ("--sensor-sd-deg", sensor_sd_deg),
        ("--placement-sd-deg", placement_sd_deg),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(RuntimeError::plan(format!(
                "{name} must be a non-negative number of degrees, got {v}"
            )));
        }
    }
    for (name, p) in [("--line-corrupt", line_corrupt), ("--line-drop", line_drop)] {
        if !(0.0..=1.0).contains(&p) {
            return Err(RuntimeError::plan(format!(
                "{name} must be a probability in [0, 1], got {p}"
            )));
        }
    }
    Ok(())
}
