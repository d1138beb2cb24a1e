//! The guided calibration of one glove that saves a profile (`exoglove
//! calibrate --device D --user NAME`): the block postures asked of the
//! person at the glove (or done by the simulated user), every joint solved,
//! the table reported, the profile saved.

use crate::calibration::{CalibrationTable, ExpectedSpec, SimulatedUser};
use crate::error::{Result, RuntimeError};
use crate::events::{Event, Reporter};
use exoglove_device::{DeviceSpec, GloveSession, SessionConfig};
use exoglove_live::guided::{self, Participant};
use exoglove_live::profile::ProfileStore;
use std::sync::Arc;

/// A guided calibration of one glove that saves a profile
/// (`exoglove calibrate --device D --user NAME`).
#[derive(Debug, Clone)]
pub struct DevicePlan {
    /// `serial:PATH`, `udp:HOST:PORT` or `sim` (then the simulated user
    /// places the fingers and the table shows the error against the truth).
    pub device: DeviceSpec,
    /// Whose profile.
    pub user: String,
    /// Which of the user's two gloves, if one of two: its profile is keyed
    /// by the hand, and the glove is of that hand.
    pub hand: Option<exoglove_core::Hand>,
    /// Where profiles live.
    pub profile_dir: Option<std::path::PathBuf>,
    /// Glove description.
    pub glove: Option<std::path::PathBuf>,
    /// Simulator seed.
    pub seed: u64,
    /// Samples per posture.
    pub samples: usize,
    /// The expected error's stated noise and sessions per joint, when asked.
    pub expected: Option<(exoglove_calib::MapOptions, usize)>,
}

/// Runs the guided calibration of `plan`, reports its table
/// ([`crate::Event::Calibrated`]) and saves the profile; returns the path
/// saved. The user name and the profile directory are checked before anyone
/// is asked to hold still.
pub fn calibrate_device(plan: &DevicePlan, reporter: &dyn Reporter) -> Result<std::path::PathBuf> {
    let mut desc = crate::files::load_glove(plan.glove.as_deref())?;
    let mut store = ProfileStore::new(plan.profile_dir.clone());
    if let Some(h) = plan.hand {
        // One of two gloves: its hand's profile, and the glove of that hand
        // (as a two-glove run runs it).
        store = store.for_hand(h);
        desc.handedness = h;
    }
    exoglove_live::profile::valid_user(&plan.user)?;
    crate::files::profile_dir_writable(&store, &plan.user)?;
    let sim = match plan.device {
        DeviceSpec::Sim => {
            let h = crate::simulator::start_at_rest(&desc, plan.seed)?;
            reporter.event(
                None,
                Event::SimStarted {
                    address: h.address(),
                    seed: plan.seed,
                },
            );
            Some(Arc::new(h))
        }
        _ => None,
    };
    let mut connect = match &sim {
        Some(h) => crate::connect::sim_connector(std::path::PathBuf::from(h.address())),
        None => crate::connect::connector_for(&plan.device)?,
    };
    let cfg = SessionConfig {
        need_angle_channels: desc.angle_channels(),
        ..SessionConfig::default()
    };
    let mut session = GloveSession::open(connect()?, &cfg)?;
    let info = session.info().clone();
    reporter.event(
        None,
        Event::DeviceOpened {
            link: &session.describe(),
            device_id: info.device_id,
            firmware: &info.firmware.to_string(),
        },
    );
    let shown = reporter.participant(None, sim.is_some());
    let mut user: Box<dyn Participant> = match &sim {
        Some(h) => Box::new(SimulatedUser::new(Arc::clone(h), shown)),
        None => shown,
    };
    let gcfg = guided::GuidedConfig {
        samples_per_posture: plan.samples,
        ..guided::GuidedConfig::default()
    };
    let result = guided::run(&mut session, &desc, user.as_mut(), &gcfg)?;
    session.close();
    let expected = plan.expected.map(|(noise, trials)| ExpectedSpec {
        noise,
        trials,
        ..ExpectedSpec::for_guided(&gcfg, trials, plan.seed)
    });
    let table = CalibrationTable::new(&desc, &result, sim.as_deref(), expected.as_ref())?;
    reporter.event(None, Event::Calibrated(&table));
    let state = exoglove_live::LiveState::new(desc)?;
    state.set_device(exoglove_live::DeviceIdentity {
        id: Some(info.device_id),
        firmware: Some(info.firmware.to_string()),
    });
    state.install(result.joints)?;
    let profile = state.profile(&plan.user);
    let path = store
        .save(&profile)
        .map_err(|e| RuntimeError::step(format!("cannot save the profile of {}", plan.user), e))?;
    Ok(path)
}
