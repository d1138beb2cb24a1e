//! `exoglove demo`: one command, no hardware. Starts the simulated glove,
//! calibrates every joint (the simulated user places the fingers on the
//! block), prints the calibration table with the expected full-range error
//! and the error against the simulator's hidden truth, then runs the live pipeline with the dashboard
//! on http://127.0.0.1:8080 until Ctrl-C.

use anyhow::Result;
use clap::Args;
use exoglove_runtime::{DeviceSpec, Plan, SimPlan};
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
    /// The run's summary as one JSON document on stdout (the calibration
    /// table goes to stderr).
    #[arg(long)]
    pub json: bool,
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
    let stop = exoglove_runtime::signals::stop_flag();
    port_free(args)?;
    eprintln!(
        "exoglove demo: simulated glove (seed {}), calibration, live dashboard on http://{}:{}/",
        args.seed, args.bind, args.port
    );
    let mut plan = Plan::one_glove(DeviceSpec::Sim, "sim");
    if args.hands == 2 {
        plan.gloves = exoglove_runtime::plan::two_simulated_gloves();
    }
    plan.dashboard = Some(exoglove_runtime::plan::dashboard_on(args.bind, args.port));
    plan.duration = crate::cmd::run::duration(args.duration_s)?;
    plan.sim = SimPlan {
        seed: args.seed,
        script: exoglove_runtime::simulator::parse_script(
            "open-close",
            exoglove_runtime::Angle::from_deg(45.0),
            2.0,
        )?,
        expected_error: true,
    };
    let shown = crate::cmd::run::Shown {
        quiet: false,
        json: args.json,
    };
    crate::cmd::run::execute(plan, shown, stop)
}
