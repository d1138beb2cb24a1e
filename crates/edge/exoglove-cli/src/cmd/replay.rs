//! `exoglove replay`: plays a CSV recording back through the publishers at
//! the recorded pace (or `--speed X`), as if the glove were live.
//!
//! The recording's `hello` sidecar (`FILE.hello.json`, written by the CSV
//! recorder) is the dashboard's `hello`: it draws the recorded calibration
//! (h1..h4, E_max, phalanx lengths, device). `--udp-out` and `--osc` carry
//! samples only, as they do live (`exoglove run` sends them no `hello`), so
//! a client reads the same stream from a replay as from the glove; the
//! sidecar itself is that `hello` message, for a client that wants it.
//!
//! A recording whose calibration changed while it ran (a recalibration
//! from the dashboard, a reconnection) has every `hello` in its history
//! (`FILE.hellos.jsonl`, with the first row each applies to): the
//! dashboard then gets the first one at the start and each later one as
//! the replay reaches its row, so it draws each part of the recording with
//! the calibration it was measured with.
//!
//! A recording without a sidecar (made before sidecars existed) replays
//! exactly as before, with a one-line note: the dashboard draws the glove
//! description's nominal geometry. A sidecar that cannot be read or does not
//! fit the recording stops the replay with an error naming it, rather than
//! falling back: a researcher looking at a replay must not be shown,
//! silently, a calibration other than the recorded one. Moving the sidecar
//! aside replays on the nominal geometry, deliberately.
//!
//! Limits: `--speed` is `inf` or within [0.01, 100] (checked before the
//! file is read). A step of the capture clock of more than 10 s either way
//! between two rows is not waited for (the row follows the previous one at
//! once) and a note names the row. A file that ends mid-row (cut short)
//! replays its whole rows with a note naming the file and the rows; the
//! exit status stays 0, as the rows played are whole and correct.

use crate::console::Console;
use anyhow::Result;
use clap::Args;
use exoglove_runtime::replay::{ReplayPlan, replay};
use std::net::IpAddr;
use std::path::PathBuf;

/// Arguments of `exoglove replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// A recording made with `exoglove run --record FILE`.
    pub file: PathBuf,
    /// Pace: 1 = as recorded, 2 = twice as fast, inf = as fast as possible;
    /// finite speeds within 0.01..=100.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Publish OSC to HOST:PORT.
    #[arg(long, value_name = "HOST:PORT")]
    pub osc: Option<String>,
    /// Publish JSON lines over UDP to HOST:PORT.
    #[arg(long, value_name = "HOST:PORT")]
    pub udp_out: Option<String>,
    /// Serve the dashboard on this port.
    #[arg(long)]
    pub port: Option<u16>,
    /// Address the dashboard binds.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// Glove description (for drawing the hand when the recording has no
    /// hello sidecar); default: the shipped one.
    #[arg(long, value_name = "FILE")]
    pub glove: Option<PathBuf>,
    /// The outcome as JSON on stdout (`replayed`: the samples played).
    #[arg(long)]
    pub json: bool,
}

/// Runs `exoglove replay`.
pub fn run(args: &ReplayArgs) -> Result<()> {
    let stop = exoglove_runtime::signals::stop_flag();
    let plan = ReplayPlan {
        file: args.file.clone(),
        speed: args.speed,
        osc: args.osc.clone(),
        udp_out: args.udp_out.clone(),
        dashboard: args
            .port
            .map(|port| exoglove_runtime::plan::dashboard_on(args.bind, port)),
        glove: args.glove.clone(),
    };
    let n = replay(&plan, &Console::new(false, false), &stop)?;
    if args.json {
        return crate::out::json(&serde_json::json!({ "file": args.file, "replayed": n }));
    }
    crate::out::line(&format!("replayed {n} samples"))
}
