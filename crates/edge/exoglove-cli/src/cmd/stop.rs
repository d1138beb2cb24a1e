//! `exoglove stop`: vent every muscle and release every brake now, and
//! latch (protocol 2): the glove refuses force until a user re-arms it.
//!
//! When a running `exoglove run` owns the device (its run file names it),
//! the Stop goes through that run's control endpoint, so that the host that
//! reads the glove sends it on its own link and sees the Ack; otherwise
//! `stop` talks to the device itself. Either way it succeeds only when the
//! glove answered.

use anyhow::Result;
use clap::Args;
use exoglove_runtime::stop::{Stopped, stop_glove};

/// Arguments of `exoglove stop`.
#[derive(Debug, Args)]
pub struct StopArgs {
    /// The glove: serial:PATH or udp:HOST:PORT.
    #[arg(long, value_name = "DEVICE")]
    pub device: String,
    /// The outcome as JSON on stdout (`confirmed`: `acked`,
    /// `latched_in_sample` or `through_host`).
    #[arg(long)]
    pub json: bool,
}

/// Sends Stop and waits for the glove's answer; exit status 1 without one.
pub fn run(args: &StopArgs) -> Result<()> {
    let stopped = stop_glove(&args.device)?;
    if args.json {
        let device = &args.device;
        return crate::out::json(&serde_json::json!({ "device": device, "stopped": stopped }));
    }
    let line = match stopped {
        Stopped::ThroughHost { pid, detail } => {
            format!(
                "{} (through exoglove run, pid {pid}): {detail}",
                args.device
            )
        }
        Stopped::Acked { link, waited_ms } => format!(
            "{link}: glove acked Stop after {waited_ms:.0} ms: muscles vented, brakes released; latched until re-armed (a restart of exoglove run --force-feedback, or the dashboard's re-arm)"
        ),
        Stopped::LatchedInSample { link, waited_ms } => format!(
            "{link}: glove reports its Stop latched after {waited_ms:.0} ms: muscles vented, brakes released; latched until re-armed"
        ),
    };
    crate::out::line(&line)
}
