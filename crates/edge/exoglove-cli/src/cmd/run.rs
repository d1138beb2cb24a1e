//! `exoglove run`: the live pipeline, from a device to the publishers.

//!
//! [`run`] is four steps: [`check`] the arguments (nothing has started
//! yet), [`build`] the session (simulator, device connector, live state,
//! dashboard, geometry, publishers, force loop), run the pipeline, and
//! [`render`] its report.

use crate::live::control::warn_on_sidecar;
use crate::live::{self, LiveControl, SimSettings, TerminalUser};
use anyhow::{Context, Result, bail};
use clap::Args;
use exoglove_device::{DeviceSpec, GloveSession, SessionConfig};
use exoglove_glove::GloveDescription;
use exoglove_live::force::{ForceFeedback, PauseLease};
use exoglove_live::pipeline::Observer;
use exoglove_live::profile::{Profile, ProfileStore, device_id_hex};
use exoglove_live::safety::{SafetyEvent, SafetyInbox, safety_channel};
use exoglove_live::{
    Connector, DeviceIdentity, LiveState, Pipeline, PipelineConfig, PipelineReport, Smoothing,
    guided,
};
use exoglove_publish::{Publisher, StatusMsg};
use exoglove_server::{Hub, ServeConfig, ServerHandle, Token};
use exoglove_sim::{NoiseModel, Script};
use exoglove_sim_runner::{SimEndpoint, SimHandle};
use std::net::{IpAddr, SocketAddr};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

/// Arguments of `exoglove run`.
#[derive(Debug, Args, Clone)]
pub struct RunArgs {
    /// The glove: serial:PATH, udp:HOST:PORT, or sim (an in-process simulated glove on a pseudo-terminal).
    #[arg(
        long,
        value_name = "DEVICE",
        required_unless_present = "hands",
        default_value = ""
    )]
    pub device: String,
    /// Glove description (TOML); default: the shipped one.
    #[arg(long, value_name = "FILE")]
    pub glove: Option<PathBuf>,
    /// Calibration profile to measure with.
    #[arg(long, value_name = "FILE", conflicts_with = "user")]
    pub profile: Option<PathBuf>,
    /// Use the latest profile of this user.
    #[arg(long, value_name = "NAME")]
    pub user: Option<String>,
    /// Where profiles live (default: $EXOGLOVE_DATA_DIR or the platform data directory).
    #[arg(long, value_name = "DIR")]
    pub profile_dir: Option<PathBuf>,
    /// Sample rate to ask of the glove, Hz.
    #[arg(long = "rate", value_name = "HZ", default_value_t = 1000)]
    pub rate_hz: u32,
    /// Dashboard and WebSocket port.
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Address the dashboard binds.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// Do not serve the dashboard / WebSocket.
    #[arg(long)]
    pub no_web: bool,
    /// Publish OSC to HOST:PORT (`/exoglove/<finger>/<joint>`, radians).
    #[arg(long, value_name = "HOST:PORT")]
    pub osc: Option<String>,
    /// Publish one JSON line per sample over UDP to HOST:PORT.
    #[arg(long, value_name = "HOST:PORT")]
    pub udp_out: Option<String>,
    /// Record every sample to a CSV file (play it back with `exoglove replay`).
    #[arg(long, value_name = "FILE")]
    pub record: Option<PathBuf>,
    /// Smooth theta with a One Euro filter (adds about 1/(2 pi min_cutoff) of lag at rest).
    #[arg(long)]
    pub smooth: bool,
    /// One Euro cutoff at rest, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 5.0)]
    pub smooth_min_cutoff_hz: f64,
    /// One Euro speed coefficient.
    #[arg(long, default_value_t = 0.5)]
    pub smooth_beta: f64,
    /// Stop after this many seconds (default: until Ctrl-C).
    #[arg(long = "duration", value_name = "SECS")]
    pub duration_s: Option<f64>,
    /// Seed of the simulated glove (with --device sim).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Motion script of the simulated glove after calibration: hold, open-close, grasp, blocks.
    #[arg(long, default_value = "open-close")]
    pub script: String,
    /// Render a virtual scene through the muscles and brakes (off unless given).
    #[arg(long)]
    pub force_feedback: bool,
    /// The virtual scene (TOML); default: a 60 mm ball (examples/scenes/sphere.toml).
    #[arg(long, value_name = "FILE", requires = "force_feedback")]
    pub scene: Option<PathBuf>,
    /// Force-loop settings (TOML: controller gains and timing, lower force/pressure limits;
    /// the muscles are in the glove description, --glove); default: built in.
    #[arg(long, value_name = "FILE", requires = "force_feedback")]
    pub force_settings: Option<PathBuf>,
    /// Less output.
    #[arg(long, short)]
    pub quiet: bool,
    /// With --device sim and no profile: add the expected full-range error
    /// (a Monte Carlo of the protocol on each calibrated linkage, 100
    /// sessions, placement sd 0.5 deg) to the startup calibration's table,
    /// next to the error against the simulator's truth.
    #[arg(long)]
    pub expected_error: bool,
    /// Stream options (`--skeleton`).
    #[command(flatten)]
    pub streams: super::run_streams::StreamArgs,
    /// Two gloves (`--hands`).
    #[command(flatten)]
    pub hands: super::run_hands::HandsArgs,
    /// Haptics commands from applications.
    #[command(flatten)]
    pub haptics: super::run_haptics::HapticsArgs,
}

/// Prints a status line to stderr every interval.
struct StatusLine {
    quiet: bool,
    hub: Option<Hub>,
    state: Arc<LiveState>,
    /// `hello` and `status` on the datagram streams.
    announcer: exoglove_live::streams::Announcer,
}

impl Observer for StatusLine {
    fn status(&mut self, s: &StatusMsg) {
        if let Some(h) = &self.hub {
            h.set_status(s.clone());
        }
        self.announcer.status(s);
        if !self.quiet {
            let safety = match (s.stop_latched, s.watchdog_trips) {
                (false, 0) => String::new(),
                (latched, trips) => format!(
                    "{}, watchdog trips {trips}",
                    if latched { ", STOP LATCHED" } else { "" }
                ),
            };
            match (&s.note, s.connected) {
                (Some(n), false) => eprintln!("device: disconnected: {n}"),
                _ => eprintln!(
                    "status: {:.0} Hz, drops {}, corrupt {}, latency p50 {:.0} us p99 {:.0} us, reconnects {}{safety}",
                    s.rate_hz,
                    s.drops,
                    s.corrupt_frames,
                    s.latency_p50_us,
                    s.latency_p99_us,
                    s.reconnects
                ),
            }
        }
    }
    fn safety(&mut self, event: &SafetyEvent) {
        // Always printed, even with --quiet: these change what the glove does.
        match event {
            SafetyEvent::ExternalStop { device_time_us } => eprintln!(
                "safety: the glove reports a Stop latched (device time {device_time_us} us) that this host did not send: force feedback stopped, heartbeats only; re-arm from the dashboard or restart exoglove run"
            ),
            SafetyEvent::Stopped => eprintln!(
                "safety: Stop sent and acked: muscles vented, brakes released; latched until re-armed"
            ),
            SafetyEvent::Rearmed => eprintln!("safety: re-armed: force feedback may resume"),
            SafetyEvent::HostStop => eprintln!(
                "safety: this host sent Stop (its exit, a lost link or a fault): no force until re-armed from the dashboard or a restart of exoglove run"
            ),
            SafetyEvent::WatchdogTrip {
                device_time_us,
                total,
            } => eprintln!(
                "safety: the glove's watchdog tripped and vented everything (device time {device_time_us} us; trips so far {total})"
            ),
        }
    }
    fn connected(&mut self, device_id: u64, firmware: &str, link: &str) {
        self.state.set_device(DeviceIdentity {
            id: Some(device_id),
            firmware: Some(firmware.to_owned()),
        });
        // The dashboard and the recording's sidecar learn the device.
        if let Err(e) = self.state.announce() {
            eprintln!("warning: {e}");
        }
        if !self.quiet {
            eprintln!(
                "device: connected {link}: id {}, firmware {firmware}",
                device_id_hex(device_id)
            );
        }
    }
}

/// The arguments, checked: everything `run` reads before it starts anything.
struct Checked {
    spec: DeviceSpec,
    desc: GloveDescription,
    store: ProfileStore,
    duration: Option<Duration>,
    smoothing: Option<Smoothing>,
    /// A profile given on the command line (`--profile` or `--user`).
    profile: Option<(PathBuf, Profile)>,
    /// The simulator's motion after calibration.
    script: Script,
}

/// A session ready to run.
struct Session {
    pipeline: Pipeline,
    connect: Connector,
    /// The dashboard, served until the run ends.
    _server: Option<ServerHandle>,
    /// The in-process simulator, running until the run ends.
    _sim: Option<Arc<SimHandle>>,
    /// Haptics command listeners, served until the run ends.
    _haptics: super::run_haptics::Listeners,
}

/// Runs the pipeline as `args` say. With `--device sim` and no profile the
/// simulated user first goes through the block postures and the
/// calibration is printed (the demo's path).
///
/// Every way it ends vents the glove first: the pipeline's end (its
/// duration, Ctrl-C, SIGTERM, SIGHUP, a panic in any thread: all set the
/// same stop flag) sends Stop on its session, a session dropped by an error
/// or a panic sends Stop, and an error while building sends one more.
pub fn run(args: &RunArgs) -> Result<()> {
    // Signal handlers and the panic hook first, so no moment of the run
    // ends without the vent path; then what must hold before any work.
    let stop = live::ctrl_c_flag();
    if let Some(both) = super::run_hands::dispatch(args) {
        return both;
    }
    preflight(args)?;
    let checked = check(args)?;
    let spec = checked.spec.clone();
    let session = match build(args, checked) {
        Ok(s) => s,
        Err(e) => {
            vent_after_error(&spec);
            return Err(e);
        }
    };
    let report = session.pipeline.run(session.connect, &stop);
    if live::panicked() {
        return Err(crate::exit::RuntimeFailure(
            "a thread panicked; the run ended and the glove was sent Stop".into(),
        )
        .into());
    }
    render(args, &report)
}

/// Best effort after a fatal error: one more Stop straight to the device
/// (the sessions opened so far already sent theirs when they ended).
fn vent_after_error(spec: &DeviceSpec) {
    if matches!(spec, DeviceSpec::Sim) {
        return; // the in-process simulator ends with this process
    }
    if let Ok(mut connect) = live::connector_for(spec)
        && let Ok(mut link) = connect()
        && exoglove_device::send_stop(link.as_mut(), 1, Duration::from_millis(200)).is_ok()
    {
        eprintln!("safety: sent Stop to {} before exiting", link.describe());
    }
}

/// What must hold before any work (a calibration takes minutes): the
/// profile directory of `--user` is writable (the dashboard's wizard saves
/// there) and the `--record` file can be created.
fn preflight(args: &RunArgs) -> Result<()> {
    if let Some(user) = &args.user {
        let store = super::run_hands::store(args)?;
        live::preflight::profile_dir_writable(&store, user)?;
    }
    if let Some(p) = &args.record {
        live::preflight::record_path_writable(p)?;
    }
    Ok(())
}

/// Checks the arguments and reads the files they name, before anything starts.
fn check(args: &RunArgs) -> Result<Checked> {
    let spec: DeviceSpec = args.device.parse()?;
    let desc = super::run_hands::glove_for(args, live::load_glove(args.glove.as_deref())?);
    let store = super::run_hands::store(args)?;
    let duration = duration(args.duration_s)?;
    if args.rate_hz == 0 || args.rate_hz > 20_000 {
        bail!("--rate must be 1..=20000 Hz, got {}", args.rate_hz);
    }
    let smoothing = smoothing(args)?;
    let profile = match (&args.profile, &args.user) {
        (Some(p), _) => Some((p.clone(), Profile::load(p)?)),
        (None, Some(u)) => Some(store.latest(u)?),
        (None, None) => None,
    };
    if let Some((path, p)) = &profile {
        p.check_glove(path, &desc)?;
    }
    let script = live::parse_script(&args.script, 45.0, 2.0)?;
    Ok(Checked {
        spec,
        desc,
        store,
        duration,
        smoothing,
        profile,
        script,
    })
}

fn duration(s: Option<f64>) -> Result<Option<Duration>> {
    match s {
        None => Ok(None),
        Some(x) if x.is_finite() && x > 0.0 => Ok(Some(Duration::from_secs_f64(x))),
        Some(x) => bail!("--duration must be a positive number of seconds, got {x}"),
    }
}

/// `--smooth` and its parameters.
fn smoothing(args: &RunArgs) -> Result<Option<Smoothing>> {
    let smoothing = args.smooth.then_some(Smoothing {
        min_cutoff_hz: args.smooth_min_cutoff_hz,
        beta: args.smooth_beta,
    });
    if let Some(s) = smoothing
        && !(s.min_cutoff_hz.is_finite()
            && s.min_cutoff_hz > 0.0
            && s.beta.is_finite()
            && s.beta >= 0.0)
    {
        bail!("--smooth-min-cutoff-hz must be > 0 and --smooth-beta >= 0");
    }
    Ok(smoothing)
}

/// Builds the session: the simulator (if asked for), the connector, the
/// live state, the dashboard (first, so a port in use fails before anything
/// else happens), the geometry, the publishers and the force loop.
fn build(args: &RunArgs, c: Checked) -> Result<Session> {
    let sim = start_simulator(args, &c.spec, &c.desc)?;
    let mut connect = match &sim {
        Some(h) => live::sim_connector(PathBuf::from(h.address())),
        None => live::connector_for(&c.spec)?,
    };
    let session_cfg = SessionConfig {
        rate_hz: args.rate_hz,
        need_angle_channels: c.desc.angle_channels(),
        ..SessionConfig::default()
    };
    let shared = args.hands.shared.as_ref();
    let hub = match shared {
        Some(s) => s.dashboard.as_ref().map(|(hub, _)| hub.clone()),
        None => (!args.no_web).then(Hub::new),
    };
    let announcer = super::run_streams::announcer(args.osc.as_deref(), args.udp_out.as_deref())?;
    let state = Arc::new(live_state(c.desc, hub.as_ref(), &announcer)?);
    let force_pause = args.force_feedback.then(PauseLease::default);
    let (safety, inbox) = safety_channel();
    // A hand of a two-glove run: its hub is behind the run's router.
    let haptics_hub = shared.map(|s| s.haptics.clone()).unwrap_or_default();
    let control = LiveControl {
        state: Arc::clone(&state),
        sim: sim.clone(),
        store: c.store,
        force_pause: force_pause.clone(),
        safety: Some(safety),
        haptics: haptics_hub.clone(),
    };
    // The device the run file names, so that `exoglove stop --device D`
    // finds this run (with `--device sim`, D is the simulator's pty).
    let device = match sim.as_deref() {
        Some(h) => format!("serial:{}", h.address()),
        None => args.device.clone(),
    };
    let server = match shared {
        // A hand of a two-glove run: the run serves the dashboard.
        Some(s) => {
            if let Some((hub, slot)) = &s.dashboard {
                hub.set_hello(control.state.hello());
                slot.fill(Arc::new(control));
            }
            None
        }
        None => serve_dashboard(args, hub.as_ref(), control, device)?,
    };
    match (&c.profile, &sim) {
        (Some((path, p)), sim) => {
            install_profile(args, &state, path, p, &mut connect, &session_cfg)?;
            // Calibrated already: the simulator plays the script now.
            if let Some(h) = sim {
                h.device().hand_mut().set_script(c.script.clone());
            }
        }
        (None, Some(h)) => {
            calibrate_on_sim(args, &state, h, &c.script, &mut connect, &session_cfg)?
        }
        (None, None) => eprintln!(
            "warning: no --profile or --user: measuring with the glove description's nominal geometry; angles may be off by degrees until you calibrate (exoglove calibrate --device {} --user NAME)",
            args.device
        ),
    }
    let publishers = publishers(args, &state, hub.as_ref(), &announcer)?;
    let force = force_loop(args, &state, force_pause)?;
    let hand_now = state
        .hand()
        .read()
        .map_or_else(|e| e.into_inner().clone(), |h| h.clone());
    let (force, haptics) = match shared {
        // The run's router takes the commands, with the run's token.
        Some(s) => (
            force.map(|ff| {
                ff.with_haptics(&haptics_hub, &hand_now, Some(s.token.as_hex().to_owned()))
            }),
            super::run_haptics::Listeners::default(),
        ),
        None => super::run_haptics::attach(
            &args.haptics,
            force,
            &haptics_hub,
            &hand_now,
            server.as_ref().map(ServerHandle::token),
            args.quiet,
        )?,
    };
    let cfg = pipeline_config(args, c.smoothing, c.duration, session_cfg);
    let observer = StatusLine {
        quiet: args.quiet,
        hub,
        state: Arc::clone(&state),
        announcer,
    };
    let mut pipeline = pipeline(state.hand(), publishers, observer, cfg, force, inbox);
    if c.profile.is_some() || sim.is_some() {
        // The profile's check or the startup calibration ended its session
        // with a Stop: the glove's latch is this run's own.
        pipeline = pipeline.after_own_session();
    }
    Ok(Session {
        pipeline,
        connect,
        _server: server,
        _sim: sim,
        _haptics: haptics,
    })
}

/// The pipeline with its observer, its force loop (which re-arms the glove
/// once at start: a restart of `run` is the user's action that lifts an
/// earlier Stop) and its safety requests.
fn pipeline(
    hand: &Arc<std::sync::RwLock<exoglove_glove::HandModel>>,
    publishers: Vec<Box<dyn Publisher>>,
    observer: StatusLine,
    cfg: PipelineConfig,
    force: Option<ForceFeedback>,
    inbox: SafetyInbox,
) -> Pipeline {
    let mut pipeline =
        Pipeline::new(Arc::clone(hand), publishers, Box::new(observer), cfg).with_safety(inbox);
    if let Some(ff) = force {
        pipeline = pipeline.with_actuator(Box::new(ff)).rearm_at_start();
    }
    pipeline
}

/// The pipeline's settings (saying which smoothing, unless `--quiet`).
fn pipeline_config(
    args: &RunArgs,
    smoothing: Option<Smoothing>,
    duration: Option<Duration>,
    session: SessionConfig,
) -> PipelineConfig {
    if let Some(s) = smoothing
        && !args.quiet
    {
        eprintln!("{}", describe_smoothing(&s));
    }
    PipelineConfig {
        session,
        smoothing,
        duration,
        ..PipelineConfig::default()
    }
}

/// The live state of a session on `desc`, announcing its `hello` to the
/// dashboard's hub when there is one and to the datagram streams.
fn live_state(
    desc: GloveDescription,
    hub: Option<&Hub>,
    announcer: &exoglove_live::streams::Announcer,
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

/// One line on the smoothing in use.
fn describe_smoothing(s: &Smoothing) -> String {
    format!(
        "smoothing: One Euro, {:.1} Hz at rest (lag {:.0} ms for slow motion)",
        s.min_cutoff_hz,
        s.slow_motion_lag_s() * 1e3
    )
}

/// The in-process simulated glove on a real pseudo-terminal, with
/// `--device sim`.
fn start_simulator(
    args: &RunArgs,
    spec: &DeviceSpec,
    desc: &GloveDescription,
) -> Result<Option<Arc<SimHandle>>> {
    if !matches!(spec, DeviceSpec::Sim) {
        return Ok(None);
    }
    let s = SimSettings {
        script: Script::Hold {
            theta: exoglove_core::Angle::ZERO,
        },
        noise: NoiseModel::default(),
        seed: args.seed,
    };
    let h = live::start_sim(
        desc,
        &s,
        SimEndpoint::Pty { link: None },
        exoglove_sim_runner::LineFaults::default(),
    )?;
    if !args.quiet {
        eprintln!(
            "sim: simulated glove on {} (seed {})",
            h.address(),
            args.seed
        );
    }
    Ok(Some(Arc::new(h)))
}

/// Serves the dashboard unless `--no-web` (then `hub` is `None`).
fn serve_dashboard(
    args: &RunArgs,
    hub: Option<&Hub>,
    control: LiveControl,
    device: String,
) -> Result<Option<ServerHandle>> {
    let Some(hub) = hub else {
        return Ok(None);
    };
    hub.set_hello(control.state.hello());
    let addr = SocketAddr::new(args.bind, args.port);
    let config = ServeConfig::new(addr, Token::generate()?, device);
    let server =
        exoglove_server::serve(config, hub.clone(), Arc::new(control)).with_context(|| {
            format!(
                "cannot serve the dashboard on {addr} (use --port to pick another, or --no-web)"
            )
        })?;
    if !args.quiet {
        eprintln!("dashboard: {}", server.url());
    }
    // The token and the exposure warning even when quiet: without them a
    // local client cannot drive the server, and a network bind is loud.
    eprintln!("{}", server.banner());
    Ok(Some(server))
}

/// Measures with the profile at `path`, once it is checked to belong to the
/// connected device and to name only joints of the glove.
fn install_profile(
    args: &RunArgs,
    state: &LiveState,
    path: &Path,
    p: &Profile,
    connect: &mut Connector,
    session_cfg: &SessionConfig,
) -> Result<()> {
    let link = connect().context("cannot open the device to check the profile")?;
    let session = GloveSession::open(link, session_cfg)?;
    p.check_device(path, session.info().device_id)?;
    session.close();
    if let Some(j) = p
        .joints
        .iter()
        .find(|j| state.desc().joint(&j.name).is_none())
    {
        bail!(
            "profile {}: joint {} is not in the glove description",
            path.display(),
            j.name
        );
    }
    // Into the shared state, not only the model: the dashboard's hello and
    // the recording's sidecar show the profile too.
    warn_on_sidecar(state.install_profile(p.joints.clone()))?;
    if !args.quiet {
        eprintln!(
            "profile: {} (user {}, {})",
            path.display(),
            p.user,
            p.created
        );
    }
    Ok(())
}

/// Guided calibration against the simulator (the simulated user places the
/// fingers), printed and installed; then the simulator plays `script`.
fn calibrate_on_sim(
    args: &RunArgs,
    state: &LiveState,
    sim: &Arc<SimHandle>,
    script: &Script,
    connect: &mut Connector,
    session_cfg: &SessionConfig,
) -> Result<()> {
    if !args.quiet {
        eprintln!(
            "calibrating against the simulated glove (four block postures; the simulated user places the fingers)"
        );
    }
    let mut session = GloveSession::open(connect()?, session_cfg)?;
    let mut user = TerminalUser::new(Some(Arc::clone(sim)), args.quiet);
    let gcfg = guided::GuidedConfig::default();
    let result = guided::run(&mut session, state.desc(), &mut user, &gcfg)?;
    session.close();
    sim.device().hand_mut().release();
    let expected = args.expected_error.then_some(live::ExpectedSpec {
        noise: exoglove_calib::MapOptions::REFERENCE,
        trials: exoglove_eval::expected::LIVE_TRIALS,
        seed: args.seed,
        method: gcfg.method,
        objective: gcfg.options.objective,
        bounds_margin_mm: gcfg.bounds_margin_mm,
    });
    live::print_calibration(state.desc(), &result, Some(sim), expected.as_ref())?;
    warn_on_sidecar(state.install(result.joints))?;
    sim.device().hand_mut().set_script(script.clone());
    Ok(())
}

/// OSC and UDP JSON (behind `announcer`), the CSV recording (with its
/// `hello` sidecar) and the dashboard's stream, as asked; behind the
/// skeleton stage with `--skeleton`.
fn publishers(
    args: &RunArgs,
    state: &Arc<LiveState>,
    hub: Option<&Hub>,
    announcer: &exoglove_live::streams::Announcer,
) -> Result<Vec<Box<dyn Publisher>>> {
    let mut publishers: Vec<Box<dyn Publisher>> = vec![Box::new(announcer.publisher())];
    announcer.hello(state.hello());
    if let Some(p) = &args.record {
        let mut rec = exoglove_publish::csv::CsvRecorder::create(p)?;
        // The calibration the recording is measured with, beside it
        // (`FILE.hello.json`), so a replay shows it.
        rec.record_hello(&state.hello())?;
        state.set_recording(Some(p.clone()));
        // Every later hello goes to the recording's history at its row.
        state.set_recording_rows(rec.row_counter());
        publishers.push(Box::new(rec));
    }
    if let Some(h) = hub {
        h.set_hello(state.hello());
        publishers.push(Box::new(h.publisher()));
    }
    super::run_streams::arrange(
        &args.streams,
        super::run_hands::prefix(args),
        state,
        publishers,
    )
}

/// The force loop with `--force-feedback`: the scene and settings read,
/// on the model in use now, paused through `pause` by the wizard.
fn force_loop(
    args: &RunArgs,
    state: &LiveState,
    pause: Option<PauseLease>,
) -> Result<Option<ForceFeedback>> {
    if !args.force_feedback {
        return Ok(None);
    }
    let scene_text = match &args.scene {
        Some(p) => std::fs::read_to_string(p)
            .with_context(|| format!("cannot read scene {}", p.display()))?,
        None => exoglove_force::SPHERE_SCENE_TOML.to_owned(),
    };
    let scene = exoglove_force::Scene::from_toml_str(&scene_text).with_context(|| {
        args.scene
            .as_ref()
            .map_or("built-in scene".into(), |p| p.display().to_string())
    })?;
    let settings = match &args.force_settings {
        Some(p) => exoglove_force::ForceSettings::from_toml_str(
            &std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?,
        )?,
        None => exoglove_force::ForceSettings::default(),
    };
    let model = state
        .hand()
        .read()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .clone();
    let mut ff = ForceFeedback::new(&model, scene, &settings)?;
    if let Some(lease) = pause {
        ff = ff.with_pause(lease);
    }
    if !args.quiet {
        eprintln!(
            "force feedback: ON ({} objects); `exoglove stop` or Ctrl-C vents every muscle",
            ff_objects(&scene_text)
        );
    }
    Ok(Some(ff))
}

fn ff_objects(scene_toml: &str) -> usize {
    scene_toml.matches("[[object]]").count()
}

/// The run's report on stdout; a run in which no sample arrived fails.
fn render(args: &RunArgs, report: &PipelineReport) -> Result<()> {
    crate::out::line(&format!(
        "published {} samples; drops {}; corrupt frames {}; reconnects {}; latency p50 {:.0} us, p99 {:.0} us, max {:.0} us",
        report.published,
        report.drops,
        report.corrupt_frames,
        report.reconnects,
        report.latency_p50_us,
        report.latency_p99_us,
        report.latency_max_us
    ))?;
    if let Some(why) = &report.fatal_error {
        // Nothing lost without a word: a recording that cannot be written
        // ends the run (the file keeps its whole rows).
        return Err(crate::exit::RuntimeFailure(format!("{why}; the run stopped")).into());
    }
    if report.published == 0 {
        // A script that ran for its --duration and got nothing should not
        // see success (the reason was printed as the link was retried).
        return Err(crate::exit::RuntimeFailure(format!(
            "no sample arrived from {} in the whole run: is the glove connected, powered and streaming?",
            args.device
        ))
        .into());
    }
    Ok(())
}
