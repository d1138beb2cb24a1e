//! `exoglove sim`: the simulated glove as its own process, on a
//! pseudo-terminal (what a USB-serial glove looks like) or a UDP port.

use anyhow::{Context, Result};
use clap::Args;
use exoglove_runtime::simulator::{self, CommandLog, LineFaults, SimEndpoint, SimSettings};
use exoglove_runtime::{Angle, NoiseModel};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

/// Arguments of `exoglove sim`.
#[derive(Debug, Args)]
pub struct SimArgs {
    /// Serve on UDP at this address instead of a pseudo-terminal (e.g. 127.0.0.1:9750).
    #[arg(long, value_name = "ADDR")]
    pub udp: Option<SocketAddr>,
    /// Also create this symlink to the pseudo-terminal, stable across restarts.
    #[arg(long, value_name = "PATH", conflicts_with = "udp")]
    pub link: Option<PathBuf>,
    /// Glove description (TOML); default: the shipped one.
    #[arg(long, value_name = "FILE")]
    pub glove: Option<PathBuf>,
    /// Motion: hold, open-close, grasp or blocks.
    #[arg(long, default_value = "open-close")]
    pub script: String,
    /// Flexion for hold (and the grasp's closed angle), degrees.
    #[arg(
        long = "theta-deg",
        alias = "theta",
        value_name = "DEG",
        default_value_t = 45.0
    )]
    pub theta_deg: f64,
    /// Period of open-close and grasp, or time per block posture, seconds.
    #[arg(
        long = "period-s",
        alias = "period",
        value_name = "SECS",
        default_value_t = 2.0
    )]
    pub period_s: f64,
    /// Angle-sensor noise (standard deviation), degrees.
    #[arg(
        long = "sensor-sd-deg",
        alias = "sensor-noise",
        value_name = "DEG",
        default_value_t = 0.1,
        allow_negative_numbers = true
    )]
    pub sensor_sd_deg: f64,
    /// Finger placement error on the block (standard deviation), degrees.
    #[arg(
        long = "placement-sd-deg",
        alias = "placement",
        value_name = "DEG",
        default_value_t = 0.5,
        allow_negative_numbers = true
    )]
    pub placement_sd_deg: f64,
    /// Seed of the simulation's random numbers.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Probability that the simulated line corrupts a byte (to watch the host cope).
    #[arg(long = "line-corrupt", value_name = "P", default_value_t = 0.0)]
    pub line_corrupt: f64,
    /// Probability that the simulated line drops a byte.
    #[arg(long = "line-drop", value_name = "P", default_value_t = 0.0)]
    pub line_drop: f64,
    /// Stop after this many seconds (default: until Ctrl-C).
    #[arg(long = "duration-s", alias = "duration", value_name = "SECS")]
    pub duration_s: Option<f64>,
    /// Write every command the glove receives to FILE, one JSON line each
    /// (device time, seq, command, the glove's answer, status flags, highest
    /// pressure set-point, brakes), and a line per watchdog trip.
    #[arg(long, value_name = "FILE")]
    pub log_commands: Option<PathBuf>,
}

/// Runs `exoglove sim`.
pub fn run(args: &SimArgs) -> Result<()> {
    simulator::check_settings(
        args.sensor_sd_deg,
        args.placement_sd_deg,
        args.line_corrupt,
        args.line_drop,
    )?;
    let desc = exoglove_runtime::files::load_glove(args.glove.as_deref())?;
    let settings = SimSettings {
        script: simulator::parse_script(
            &args.script,
            Angle::from_deg(args.theta_deg),
            args.period_s,
        )?,
        noise: NoiseModel {
            sensor_sd: Angle::from_deg(args.sensor_sd_deg),
            placement_sd: Angle::from_deg(args.placement_sd_deg),
            ..NoiseModel::default()
        },
        seed: args.seed,
    };
    let endpoint = match args.udp {
        Some(bind) => SimEndpoint::Udp { bind },
        None => SimEndpoint::Pty {
            link: args.link.clone(),
        },
    };
    let faults = LineFaults {
        corrupt_probability: args.line_corrupt,
        drop_probability: args.line_drop,
        seed: args.seed,
    };
    let log: Option<CommandLog> = match &args.log_commands {
        Some(p) => Some(Box::new(std::fs::File::create(p).with_context(|| {
            format!("cannot create --log-commands {}", p.display())
        })?)),
        None => None,
    };
    let sim = simulator::start_logged(&desc, &settings, endpoint, faults, log)?;
    let mut line = match args.udp {
        Some(_) => format!("udp:{}", sim.address()),
        None => format!("serial:{}", sim.address()),
    };
    if let Some(l) = sim.link() {
        line += &format!(" (also serial:{})", l.display());
    }
    // The path goes to stdout (scripts read it); the rest to stderr.
    crate::out::line(&line)?;
    eprintln!(
        "exoglove sim: {} joints, script {}, seed {}, device id {:016x}; Ctrl-C to stop",
        desc.joints.len(),
        args.script,
        args.seed,
        simulator::sim_device_id(desc.handedness)
    );
    let stop = exoglove_runtime::signals::stop_flag();
    let served = simulator::serve_until(sim, &stop, args.duration_s.map(Duration::from_secs_f64))?;
    eprintln!(
        "exoglove sim: stopped after {:.1} s; watchdog trips: {}; stop latched: {}",
        served.elapsed.as_secs_f64(),
        served.watchdog_trips,
        served.stop_latched
    );
    Ok(())
}
