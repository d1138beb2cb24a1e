//! One glove of a session, on its own thread: its link, its live state and
//! control (into the dashboard's slot), its calibration (a profile checked
//! against the connected device, or the simulated user on the block), its
//! publishers, its force loop, and its pipeline, run until the session
//! stops. Every glove of every run takes this one path.

use crate::calibration::{CalibrationTable, ExpectedSpec, SimulatedUser};
use crate::connect::{connector_for, sim_connector};
use crate::control::{LiveControl, warn_on_sidecar};
use crate::error::{Result, RuntimeError};
use crate::events::{Event, Reporter};
use crate::plan::{ForcePlan, Plan};
use exoglove_core::Hand;
use exoglove_device::{DeviceSpec, GloveSession, SessionConfig};
use exoglove_glove::GloveDescription;
use exoglove_live::force::{ForceFeedback, PauseLease};
use exoglove_live::haptics::HapticsHub;
use exoglove_live::pipeline::Observer;
use exoglove_live::profile::{Profile, ProfileStore};
use exoglove_live::safety::{SafetyEvent, SafetyInbox, safety_channel};
use exoglove_live::streams::Announcer;
use exoglove_live::{
    Connector, DeviceIdentity, LiveState, Pipeline, PipelineConfig, PipelineReport, guided,
};
use exoglove_publish::StatusMsg;
use exoglove_publish::message::HapticsCounts;
use exoglove_server::Hub;
use exoglove_sim_runner::SimHandle;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// A glove as the session prepared it, before its thread builds the rest.
pub(crate) struct Prepared {
    /// Its hand, in a two-glove run (the name on its streams and events).
    pub named: Option<Hand>,
    /// The device, as given.
    pub device: DeviceSpec,
    /// The device, as the user wrote it.
    pub device_text: String,
    /// Its description (with the plan's hand).
    pub desc: GloveDescription,
    /// Its profiles (keyed by hand in a two-glove run).
    pub store: ProfileStore,
    /// The profile to measure with.
    pub profile: Option<(PathBuf, Profile)>,
    /// The in-process simulator, when its device is `sim`.
    pub sim: Option<Arc<SimHandle>>,
    /// Its recording.
    pub record: Option<PathBuf>,
    /// Its simulator's seed.
    pub seed: u64,
    /// Its haptics state (behind the run's command sink).
    pub haptics: HapticsHub,
}

/// A prepared glove with its live state, wired to the dashboard's hub and
/// the datagram streams: what its control (served at once) and its thread
/// share.
pub(crate) struct Wired {
    /// The glove as prepared.
    pub p: Prepared,
    /// The dashboard's hub (this glove's view), when served.
    pub hub: Option<Hub>,
    /// `hello` and `status` on the datagram streams.
    pub announcer: Announcer,
    /// The live state.
    pub state: Arc<LiveState>,
    /// The wizard's pause of force feedback, when force feedback runs.
    pub force_pause: Option<PauseLease>,
    /// The Stop and Rearm requests of its control, for its pipeline.
    pub inbox: SafetyInbox,
}

/// Wires `p`'s live state to `hub` and the plan's datagram streams, and
/// makes the dashboard's control of it.
pub(crate) fn wire(
    shared: &Shared<'_>,
    p: Prepared,
    hub: Option<Hub>,
) -> Result<(Wired, LiveControl)> {
    let announcer = crate::publishers::announcer(&shared.plan.streams)?;
    let state = Arc::new(live_state(p.desc.clone(), hub.as_ref(), &announcer)?);
    let force_pause = shared.plan.force.is_some().then(PauseLease::default);
    let (safety, inbox) = safety_channel();
    let control = LiveControl {
        state: Arc::clone(&state),
        sim: p.sim.clone(),
        store: p.store.clone(),
        force_pause: force_pause.clone(),
        safety: Some(safety),
        haptics: p.haptics.clone(),
        warn: warner(shared.reporter, p.named),
    };
    if let Some(h) = &hub {
        h.set_hello(state.hello());
    }
    Ok((
        Wired {
            p,
            hub,
            announcer,
            state,
            force_pause,
            inbox,
        },
        control,
    ))
}

/// What the gloves share: the plan, the face and the run's token.
pub(crate) struct Shared<'a> {
    /// The plan.
    pub plan: &'a Plan,
    /// The face.
    pub reporter: &'a Arc<dyn Reporter>,
    /// The run's token, which haptics commands carry.
    pub token_hex: &'a str,
    /// The scene and settings of force feedback, when it is on.
    pub force: Option<ForceFiles>,
}

/// Prints a glove's status, safety events and connections through the
/// reporter, and keeps the hub, the datagram streams and the live state
/// informed.
struct StatusObserver {
    named: Option<Hand>,
    reporter: Arc<dyn Reporter>,
    hub: Option<Hub>,
    state: Arc<LiveState>,
    announcer: Announcer,
    /// The glove's haptics state, whose counts every status carries.
    haptics: HapticsHub,
}

impl Observer for StatusObserver {
    fn status(&mut self, s: &StatusMsg) {
        let mut s = s.clone();
        s.haptics = self.haptics.counters().map(|c| HapticsCounts {
            accepted: c.accepted,
            refused: c.refused,
            refused_bad_token: c.refused_bad_token,
            dropped_unauthenticated: c.dropped_unauthenticated,
        });
        if let Some(h) = &self.hub {
            h.set_status(s.clone());
        }
        self.announcer.status(&s);
        self.reporter.event(self.named, Event::Status(&s));
    }
    fn safety(&mut self, event: &SafetyEvent) {
        self.reporter.event(self.named, Event::Safety(event));
    }
    fn connected(&mut self, device_id: u64, firmware: &str, link: &str) {
        self.state.set_device(DeviceIdentity {
            id: Some(device_id),
            firmware: Some(firmware.to_owned()),
        });
        // The dashboard and the recording's sidecar learn the device.
        if let Err(e) = self.state.announce() {
            self.reporter
                .event(self.named, Event::Warning(&e.to_string()));
        }
        self.reporter.event(
            self.named,
            Event::Connected {
                device_id,
                firmware,
                link,
            },
        );
    }
}

/// Connects the glove, calibrates it (a profile checked against the
/// device, or the simulated user on the block), builds its publishers and
/// force loop, and runs its pipeline until `stop` (or the plan's duration).
pub(crate) fn run(shared: &Shared<'_>, w: Wired, stop: &AtomicBool) -> Result<PipelineReport> {
    let plan = shared.plan;
    let reporter = shared.reporter;
    let Wired {
        p,
        hub,
        announcer,
        state,
        force_pause,
        inbox,
    } = w;
    let mut connect = match &p.sim {
        Some(h) => sim_connector(PathBuf::from(h.address())),
        None => connector_for(&p.device)?,
    };
    let session_cfg = SessionConfig {
        rate_hz: plan.rate_hz,
        need_angle_channels: p.desc.angle_channels(),
        ..SessionConfig::default()
    };
    let warn = warner(reporter, p.named);
    match (&p.profile, &p.sim) {
        (Some((path, profile)), sim) => {
            install_profile(&state, path, profile, &mut connect, &session_cfg, &*warn)?;
            reporter.event(
                p.named,
                Event::ProfileInstalled {
                    path,
                    user: &profile.user,
                    created: &profile.created,
                },
            );
            // Calibrated already: the simulator plays the script now.
            if let Some(h) = sim {
                h.device().hand_mut().set_script(plan.sim.script.clone());
            }
        }
        (None, Some(h)) => {
            reporter.event(p.named, Event::CalibratingOnSim);
            let table = calibrate_on_sim(
                shared,
                p.named,
                &state,
                h,
                p.seed,
                &mut connect,
                &session_cfg,
                &*warn,
            )?;
            reporter.event(p.named, Event::Calibrated(&table));
            h.device().hand_mut().set_script(plan.sim.script.clone());
        }
        (None, None) => reporter.event(
            p.named,
            Event::NominalGeometry {
                device: &p.device_text,
            },
        ),
    }
    let publishers = crate::publishers::publishers(
        &plan.streams,
        &state,
        hub.as_ref(),
        &announcer,
        p.record.as_deref(),
        p.named,
    )?;
    let mut force = match &shared.force {
        Some(f) => Some(force_loop(f, &state, force_pause)?),
        None => None,
    };
    if let Some(ff) = &force {
        reporter.event(p.named, Event::ForceOn { objects: ff.1 });
    }
    let hand_now = state
        .hand()
        .read()
        .map_or_else(|e| e.into_inner().clone(), |h| h.clone());
    let force = force
        .take()
        .map(|(ff, _)| ff.with_haptics(&p.haptics, &hand_now, Some(shared.token_hex.to_owned())));
    if let Some(s) = &plan.smoothing {
        reporter.event(p.named, Event::Smoothing(s));
    }
    let cfg = PipelineConfig {
        session: session_cfg,
        smoothing: plan.smoothing,
        duration: plan.duration,
        ..PipelineConfig::default()
    };
    let observer = StatusObserver {
        named: p.named,
        reporter: Arc::clone(reporter),
        hub,
        state: Arc::clone(&state),
        announcer,
        haptics: p.haptics.clone(),
    };
    let mut pipeline = Pipeline::new(
        Arc::clone(state.hand()),
        publishers,
        Box::new(observer),
        cfg,
    )
    .with_safety(inbox);
    if let Some(ff) = force {
        // The force loop re-arms the glove once at start: a restart of the
        // run is the user's action that lifts an earlier Stop.
        pipeline = pipeline.with_actuator(Box::new(ff)).rearm_at_start();
    }
    if p.profile.is_some() || p.sim.is_some() {
        // The profile's check or the startup calibration ended its session
        // with a Stop: the glove's latch is this run's own.
        pipeline = pipeline.after_own_session();
    }
    Ok(pipeline.run(connect, stop))
}

/// Warnings of glove `named`, through the reporter.
fn warner(reporter: &Arc<dyn Reporter>, named: Option<Hand>) -> Arc<dyn Fn(&str) + Send + Sync> {
    let r = Arc::clone(reporter);
    Arc::new(move |w: &str| r.event(named, Event::Warning(w)))
}

/// The live state of a glove on `desc`, announcing its `hello` to the
/// dashboard's hub when there is one and to the datagram streams.
fn live_state(
    desc: GloveDescription,
    hub: Option<&Hub>,
    announcer: &Announcer,
) -> Result<LiveState> {
    let state = LiveState::new(desc)?;
    let (hub, streams) = (hub.cloned(), announcer.clone());
    Ok(state.with_hello_sink(Box::new(move |hello| {
        if let Some(h) = &hub {
            h.set_hello(hello.clone());
        }
        streams.hello(hello);
    })))
}

/// Measures with the profile at `path`, once it is checked to belong to the
/// connected device and to name only joints of the glove.
fn install_profile(
    state: &LiveState,
    path: &Path,
    p: &Profile,
    connect: &mut Connector,
    session_cfg: &SessionConfig,
    warn: &dyn Fn(&str),
) -> Result<()> {
    let link = connect()
        .map_err(|e| RuntimeError::step("cannot open the device to check the profile", e))?;
    let session = GloveSession::open(link, session_cfg)?;
    p.check_device(path, session.info().device_id)?;
    session.close();
    if let Some(j) = p
        .joints
        .iter()
        .find(|j| state.desc().joint(&j.name).is_none())
    {
        return Err(RuntimeError::ProfileJoint {
            path: path.to_path_buf(),
            joint: j.name.clone(),
        });
    }
    // Into the shared state, not only the model: the dashboard's hello and
    // the recording's sidecar show the profile too.
    warn_on_sidecar(state.install_profile(p.joints.clone()), warn)?;
    Ok(())
}

/// Guided calibration against the simulator (the simulated user places the
/// fingers), installed; returns its table.
fn calibrate_on_sim(
    shared: &Shared<'_>,
    named: Option<Hand>,
    state: &LiveState,
    sim: &Arc<SimHandle>,
    seed: u64,
    connect: &mut Connector,
    session_cfg: &SessionConfig,
    warn: &dyn Fn(&str),
) -> Result<CalibrationTable> {
    let mut session = GloveSession::open(connect()?, session_cfg)?;
    let mut user = SimulatedUser::new(Arc::clone(sim), shared.reporter.participant(named, true));
    let gcfg = guided::GuidedConfig::default();
    let result = guided::run(&mut session, state.desc(), &mut user, &gcfg)?;
    session.close();
    sim.device().hand_mut().release();
    let expected = shared
        .plan
        .sim
        .expected_error
        .then(|| ExpectedSpec::for_guided(&gcfg, exoglove_eval::expected::LIVE_TRIALS, seed));
    let table = CalibrationTable::new(state.desc(), &result, Some(sim), expected.as_ref())?;
    warn_on_sidecar(state.install(result.joints), warn)?;
    Ok(table)
}

/// The scene and force-loop settings a plan names, read and checked before
/// anything starts (a bad scene must not wait for the startup calibration).
#[derive(Debug, Clone)]
pub(crate) struct ForceFiles {
    scene: exoglove_force::Scene,
    settings: exoglove_force::ForceSettings,
    objects: usize,
}

impl ForceFiles {
    /// Reads the scene and settings of `plan`.
    pub(crate) fn read(plan: &ForcePlan) -> Result<ForceFiles> {
        let scene_text = match &plan.scene {
            Some(p) => std::fs::read_to_string(p)
                .map_err(|e| RuntimeError::file("cannot read scene", p, e))?,
            None => exoglove_force::SPHERE_SCENE_TOML.to_owned(),
        };
        let scene = exoglove_force::Scene::from_toml_str(&scene_text).map_err(|e| {
            RuntimeError::step(
                plan.scene
                    .as_ref()
                    .map_or("built-in scene".into(), |p| p.display().to_string()),
                e,
            )
        })?;
        let settings = match &plan.settings {
            Some(p) => exoglove_force::ForceSettings::from_toml_str(&crate::files::read_text(
                "cannot read",
                p,
            )?)?,
            None => exoglove_force::ForceSettings::default(),
        };
        Ok(ForceFiles {
            scene,
            settings,
            objects: scene_text.matches("[[object]]").count(),
        })
    }
}

/// The force loop on the model in use now, paused through `pause` by the
/// wizard; with the scene's object count.
fn force_loop(
    files: &ForceFiles,
    state: &LiveState,
    pause: Option<PauseLease>,
) -> Result<(ForceFeedback, usize)> {
    let model = state
        .hand()
        .read()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .clone();
    let mut ff = ForceFeedback::new(&model, files.scene.clone(), &files.settings)?;
    if let Some(lease) = pause {
        ff = ff.with_pause(lease);
    }
    Ok((ff, files.objects))
}

/// Best effort after a fatal error: one more Stop straight to the device
/// (the sessions opened so far already sent theirs when they ended).
pub(crate) fn vent_after_error(spec: &DeviceSpec) -> Option<String> {
    if matches!(spec, DeviceSpec::Sim) {
        return None; // the in-process simulator ends with this process
    }
    let mut connect = connector_for(spec).ok()?;
    let mut link = connect().ok()?;
    exoglove_device::send_stop(link.as_mut(), 1, Duration::from_millis(200))
        .ok()
        .map(|_| link.describe())
}
