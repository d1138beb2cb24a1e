//! `exoglove demo`: one command, no hardware. Starts the simulated glove,
//! calibrates every joint (the simulated user places the fingers on the
//! block), prints the calibration table with the expected full-range error
//! and the error against the simulator's hidden truth, then runs the live pipeline with the dashboard
//! on http://127.0.0.1:8080 until Ctrl-C.

use crate::cmd::run::{RunArgs, run as run_live};
use anyhow::Result;
use clap::Args;
use std::net::IpAddr;

/// Arguments of `exoglove demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Stop after this many seconds (for scripts; default: until Ctrl-C).
    #[arg(long = "duration", value_name = "SECS")]
    pub duration_s: Option<f64>,
    /// Dashboard port.
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Address the dashboard binds.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// Seed of the simulated glove.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Simulated gloves: 1 (a right hand) or 2 (both hands, on one dashboard).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=2))]
    pub hands: u8,
}

/// Fails early, with advice that fits `demo` (which always serves the
/// dashboard), when the dashboard's port is taken. (The run's own message
/// would suggest `--no-web`, a flag of `run`.)
fn port_free(args: &DemoArgs) -> Result<()> {
    let addr = std::net::SocketAddr::new(args.bind, args.port);
    match std::net::TcpListener::bind(addr) {
        Ok(probe) => {
            drop(probe);
            Ok(())
        }
        Err(e) => anyhow::bail!(
            "cannot serve the dashboard on {addr}: {e} (use --port to pick another, or --port 0 for any free one)"
        ),
    }
}

/// Runs the demo.
pub fn run(args: &DemoArgs) -> Result<()> {
    port_free(args)?;
    eprintln!(
        "exoglove demo: simulated glove (seed {}), calibration, live dashboard on http://{}:{}/",
        args.seed, args.bind, args.port
    );
    run_live(&RunArgs {
        device: "sim".into(),
        glove: None,
        profile: None,
        user: None,
        profile_dir: None,
        rate_hz: 1000,
        port: args.port,
        bind: args.bind,
        no_web: false,
        osc: None,
        udp_out: None,
        record: None,
        smooth: false,
        smooth_min_cutoff_hz: 5.0,
        smooth_beta: 0.5,
        duration_s: args.duration_s,
        seed: args.seed,
        script: "open-close".into(),
        force_feedback: false,
        scene: None,
        force_settings: None,
        quiet: false,
        expected_error: true,
        streams: Default::default(),
        hands: crate::cmd::run_hands::HandsArgs {
            entries: demo_hands(args.hands),
            ..Default::default()
        },
        haptics: Default::default(),
    })
}

/// The simulated gloves of `--hands N`: none for one (the plain run), a
/// right and a left one for two.
fn demo_hands(n: u8) -> Vec<crate::cmd::run_hands::HandEntry> {
    use exoglove_glove::Hand;
    if n < 2 {
        return Vec::new();
    }
    [Hand::Right, Hand::Left]
        .into_iter()
        .map(|hand| crate::cmd::run_hands::HandEntry {
            hand,
            device: "sim".into(),
            glove: None,
        })
        .collect()
}
