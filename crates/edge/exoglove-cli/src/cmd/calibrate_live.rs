//! `exoglove calibrate --device DEVICE --user NAME`: guided calibration on
//! a live glove. Walks through the standard block's postures (terminal
//! prompts; a progress bar while the fingers settle and samples are
//! captured), solves every joint, prints E_max per joint, and saves the
//! profile. With `--device sim` the simulated user places the fingers, so
//! it runs unattended and the table shows the error against the hidden truth.

use crate::live::{self, SimSettings, TerminalUser};
use anyhow::{Context, Result};
use exoglove_device::{DeviceSpec, GloveSession, SessionConfig};
use exoglove_live::guided;
use exoglove_live::profile::ProfileStore;
use exoglove_live::{DeviceIdentity, LiveState};
use exoglove_sim::{NoiseModel, Script};
use exoglove_sim_runner::{SimEndpoint, SimHandle};
use std::path::PathBuf;
use std::sync::Arc;

/// What guided calibration needs from the command line.
#[derive(Debug, Clone)]
pub struct LiveCalibration {
    /// `serial:PATH`, `udp:HOST:PORT` or `sim`.
    pub device: String,
    /// Whose profile.
    pub user: String,
    /// Which of the user's two gloves (`left`, `right`), if one of two.
    pub hand: Option<String>,
    /// Where profiles live.
    pub profile_dir: Option<PathBuf>,
    /// Glove description.
    pub glove: Option<PathBuf>,
    /// Simulator seed.
    pub seed: u64,
    /// Samples per posture.
    pub samples: usize,
    /// With `--expected-error`: the stated noise and the sessions per joint.
    pub expected: Option<(exoglove_calib::MapOptions, usize)>,
}

/// Runs guided calibration and saves the profile.
pub fn run(c: &LiveCalibration) -> Result<()> {
    let spec: DeviceSpec = c.device.parse()?;
    let mut desc = live::load_glove(c.glove.as_deref())?;
    let mut store = ProfileStore::new(c.profile_dir.clone());
    if let Some(h) = &c.hand {
        // One of two gloves: its hand's profile, and the glove of that hand
        // (as `exoglove run --hands` runs it).
        store = store.with_hand(h)?;
        desc.handedness = match h.as_str() {
            "left" => exoglove_glove::Hand::Left,
            _ => exoglove_glove::Hand::Right,
        };
    }
    // Check the user name and that the profile can be saved before asking
    // anyone to hold still.
    exoglove_live::profile::valid_user(&c.user)?;
    live::preflight::profile_dir_writable(&store, &c.user)?;
    let sim: Option<Arc<SimHandle>> = match spec {
        DeviceSpec::Sim => {
            let s = SimSettings {
                script: Script::Hold {
                    theta: exoglove_core::Angle::ZERO,
                },
                noise: NoiseModel::default(),
                seed: c.seed,
            };
            let h = live::start_sim(
                &desc,
                &s,
                SimEndpoint::Pty { link: None },
                Default::default(),
            )?;
            eprintln!("sim: simulated glove on {} (seed {})", h.address(), c.seed);
            Some(Arc::new(h))
        }
        _ => None,
    };
    let mut connect = match &sim {
        Some(h) => live::sim_connector(PathBuf::from(h.address())),
        None => live::connector_for(&spec)?,
    };
    let cfg = SessionConfig {
        need_angle_channels: desc.angle_channels(),
        ..SessionConfig::default()
    };
    let mut session = GloveSession::open(connect()?, &cfg)?;
    let info = session.info().clone();
    eprintln!(
        "device: {} id {:016x}, firmware {}",
        session.describe(),
        info.device_id,
        info.firmware
    );
    let mut user = TerminalUser::new(sim.clone(), false);
    let gcfg = guided::GuidedConfig {
        samples_per_posture: c.samples,
        ..guided::GuidedConfig::default()
    };
    let result = guided::run(&mut session, &desc, &mut user, &gcfg)?;
    session.close();
    let expected = c.expected.map(|(noise, trials)| live::ExpectedSpec {
        noise,
        trials,
        seed: c.seed,
        method: gcfg.method,
        objective: gcfg.options.objective,
        bounds_margin_mm: gcfg.bounds_margin_mm,
    });
    live::print_calibration(&desc, &result, sim.as_deref(), expected.as_ref())?;
    let state = LiveState::new(desc)?;
    state.set_device(DeviceIdentity {
        id: Some(info.device_id),
        firmware: Some(info.firmware.to_string()),
    });
    state.install(result.joints)?;
    let profile = state.profile(&c.user);
    let path = store
        .save(&profile)
        .with_context(|| format!("cannot save the profile of {}", c.user))?;
    crate::out::line(&format!("profile saved: {}", path.display()))
}
