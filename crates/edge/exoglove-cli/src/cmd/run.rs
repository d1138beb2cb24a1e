//! `exoglove run`: the live run, from one or two gloves to the publishers.
//!
//! [`run`] parses the arguments into the runtime's [`Plan`] once
//! ([`plan`]: nothing has started yet), builds the session, runs it, and
//! renders each glove's report. Every way it ends vents the gloves first
//! (see `exoglove_runtime::Session::run`).

use crate::console::Console;
use crate::exit::RuntimeFailure;
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use exoglove_runtime::plan::{dashboard_on, gloves_from_toml};
use exoglove_runtime::{
    Angle, DeviceSpec, ForcePlan, GlovePlan, HapticsPlan, PipelineReport, Plan, ProfileSource,
    Session, SimPlan, Smoothing, StreamsPlan,
};
use exoglove_runtime::{GloveSummary, RunSummary};
use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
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
    /// The run's summary as one JSON document on stdout (each glove's
    /// samples, drops, latency, error); the calibration table goes to stderr.
    #[arg(long)]
    pub json: bool,
    /// With --device sim and no profile: add the expected full-range error
    /// (a Monte Carlo of the protocol on each calibrated linkage, 100
    /// sessions, placement sd 0.5 deg) to the startup calibration's table,
    /// next to the error against the simulator's truth.
    #[arg(long)]
    pub expected_error: bool,
    /// Add the hand skeleton to every sample on every stream (WebSocket and
    /// UDP JSON `skeleton`, OSC `/exoglove/skeleton/<joint>`, CSV `xr.*`
    /// columns). Off by default: the stream stays small.
    #[arg(long, value_name = "FORMAT", value_enum)]
    pub skeleton: Option<SkeletonFormat>,
    /// Two gloves in one run: a TOML file with one `[[hand]]` table per glove,
    /// each with `hand` ("left" or "right": the glove's handedness, the
    /// streams' prefix, the profile's key), `device` and optionally `glove`
    /// (its description). Replaces --device and --glove.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["device", "glove", "profile"])]
    pub hands: Option<PathBuf>,
    /// Take haptics commands (JSON lines, docs/haptics.md) from applications on this UDP address (loopback only), e.g. 127.0.0.1:9010.
    #[arg(long, value_name = "HOST:PORT", requires = "force_feedback")]
    pub haptics_in: Option<SocketAddr>,
    /// Take haptics commands as OSC (/exoglove/haptics/...) on this UDP port of 127.0.0.1.
    #[arg(long, value_name = "PORT", requires = "force_feedback")]
    pub osc_in: Option<u16>,
}

/// A hand-skeleton format to add to every sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SkeletonFormat {
    /// The 26 joints of OpenXR's XR_EXT_hand_tracking: position (m),
    /// orientation (unit quaternion x, y, z, w), radius (m), measured.
    Openxr,
}

/// Runs `exoglove run`.
pub fn run(args: &RunArgs) -> Result<()> {
    // Signal handlers and the panic hook first, so no moment of the run
    // ends without the vent path; then the plan, checked before any work.
    let stop = exoglove_runtime::signals::stop_flag();
    let plan = plan(args)?;
    let shown = Shown {
        quiet: args.quiet,
        json: args.json,
    };
    execute(plan, shown, stop)
}

/// How a run is shown on the terminal.
#[derive(Debug, Clone, Copy, Default)]
pub struct Shown {
    /// Less output.
    pub quiet: bool,
    /// The summary as JSON on stdout.
    pub json: bool,
}

/// Builds and runs `plan`, rendering its events on the console; the one
/// path of `run` and `demo`.
pub fn execute(plan: Plan, shown: Shown, stop: Arc<std::sync::atomic::AtomicBool>) -> Result<()> {
    let console = Console::new(shown.quiet, plan.force.is_some()).table_on_stderr(shown.json);
    let session = Session::build(plan, Arc::new(console))?.with_stop_flag(stop);
    let outcomes = session.run();
    if exoglove_runtime::signals::panicked() {
        return Err(RuntimeFailure(
            "a thread panicked; the run ended and the glove was sent Stop".into(),
        )
        .into());
    }
    let named = outcomes.len() > 1;
    let mut first_err = None;
    let mut summary = Vec::new();
    for o in outcomes {
        let (hand, device) = (o.hand, o.device.clone());
        let report = o.result.as_ref().ok().cloned();
        if let (Ok(r), false) = (&o.result, shown.json) {
            render(hand, r)?;
        }
        let mut error = None;
        if let Err(e) = o.into_result() {
            let e = anyhow::Error::new(e);
            error = Some(format!("{e:#}"));
            match hand.filter(|_| named) {
                Some(h) => {
                    eprintln!("error: {h} hand: {e:#}");
                    first_err.get_or_insert(e.context(format!("{h} hand")));
                }
                None => {
                    first_err.get_or_insert(e);
                }
            }
        }
        summary.push(GloveSummary {
            hand,
            device,
            report,
            error,
        });
    }
    if shown.json {
        crate::out::json(&RunSummary { gloves: summary })?;
    }
    first_err.map_or(Ok(()), Err)
}

/// The runtime's plan of `args`: every value checked and every file of the
/// run's shape read (`--hands`), nothing started.
pub fn plan(args: &RunArgs) -> Result<Plan> {
    let gloves = match &args.hands {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("--hands: cannot read {}", p.display()))?;
            gloves_from_toml(&text, p)?
        }
        None => {
            if args.device.is_empty() {
                bail!("--device is required (or --hands FILE for two gloves)");
            }
            let device: DeviceSpec = args.device.parse()?;
            vec![GlovePlan {
                hand: None,
                device,
                device_text: args.device.clone(),
                glove: args.glove.clone(),
            }]
        }
    };
    let plan = Plan {
        gloves,
        rate_hz: args.rate_hz,
        dashboard: (!args.no_web).then(|| dashboard_on(args.bind, args.port)),
        streams: StreamsPlan {
            osc: args.osc.clone(),
            udp_out: args.udp_out.clone(),
            skeleton: args.skeleton == Some(SkeletonFormat::Openxr),
        },
        record: args.record.clone(),
        smoothing: smoothing(args)?,
        duration: duration(args.duration_s)?,
        profile: match (&args.profile, &args.user) {
            (Some(p), _) => ProfileSource::File(p.clone()),
            (None, Some(u)) => ProfileSource::User(u.clone()),
            (None, None) => ProfileSource::None,
        },
        profile_dir: args.profile_dir.clone(),
        force: args.force_feedback.then(|| ForcePlan {
            scene: args.scene.clone(),
            settings: args.force_settings.clone(),
            haptics: HapticsPlan {
                json_in: args.haptics_in,
                osc_in: args.osc_in,
            },
        }),
        sim: SimPlan {
            seed: args.seed,
            script: exoglove_runtime::simulator::parse_script(
                &args.script,
                Angle::from_deg(45.0),
                2.0,
            )?,
            expected_error: args.expected_error,
        },
    };
    plan.check()?;
    Ok(plan)
}

/// `--duration`: a positive number of seconds, or until stopped.
pub fn duration(s: Option<f64>) -> Result<Option<Duration>> {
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

/// A glove's report on stdout (naming its hand in a two-glove run).
fn render(hand: Option<exoglove_runtime::Hand>, report: &PipelineReport) -> Result<()> {
    let who = hand.map(|h| format!("{h}: ")).unwrap_or_default();
    crate::out::line(&format!(
        "{who}published {} samples; drops {}; corrupt frames {}; reconnects {}; latency p50 {:.0} us, p99 {:.0} us, max {:.0} us",
        report.published,
        report.drops,
        report.corrupt_frames,
        report.reconnects,
        report.latency_p50_us,
        report.latency_p99_us,
        report.latency_max_us
    ))
}
