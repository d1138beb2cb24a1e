//! `exoglove stop`: vent every muscle and release every brake now, and
//! latch (protocol 2): the glove refuses force until a user re-arms it.
//!
//! When a running `exoglove run` owns the device (its run file names it),
//! the Stop goes through that run's control endpoint, so that the host that
//! reads the glove sends it on its own link and sees the Ack; otherwise
//! `stop` talks to the device itself. Either way it succeeds only when the
//! glove answered.

use crate::exit::RuntimeFailure;
use crate::live::{self, http, run_file};
use anyhow::{Result, bail};
use clap::Args;
use exoglove_device::{DeviceSpec, Link, StopConfirmation, send_stop};
use exoglove_protocol::AckResult;
use std::time::Duration;

/// Stop frames sent straight to a device before giving up.
const ATTEMPTS: u32 = 3;
/// Wait for the glove's answer after each (3 x 350 ms: about 1 s).
const WAIT_EACH: Duration = Duration::from_millis(350);
/// How long a running host has to answer (it retries the glove itself).
const HOST_TIMEOUT: Duration = Duration::from_secs(8);

/// Arguments of `exoglove stop`.
#[derive(Debug, Args)]
pub struct StopArgs {
    /// The glove: serial:PATH or udp:HOST:PORT.
    #[arg(long, value_name = "DEVICE")]
    pub device: String,
}

/// Sends Stop and waits for the glove's answer; exit status 1 without one.
pub fn run(args: &StopArgs) -> Result<()> {
    let spec: DeviceSpec = args.device.parse()?;
    if spec == DeviceSpec::Sim {
        bail!("--device sim is an in-process simulator; stop the process that runs it (Ctrl-C)");
    }
    if let Some(r) = run_file::find_live_run(&args.device) {
        return through_host(&args.device, &r);
    }
    let mut link: Box<dyn Link> = (live::connector_for(&spec)?)().map_err(|e| {
        RuntimeFailure(format!(
            "cannot open {}: {e}: the glove may NOT be vented (a run with --no-web that owns it has no control endpoint: stop that run with Ctrl-C, which vents)",
            args.device
        ))
    })?;
    let out = send_stop(link.as_mut(), ATTEMPTS, WAIT_EACH)
        .map_err(|e| RuntimeFailure(format!("cannot send Stop to {}: {e}", link.describe())))?;
    let ms = out.waited.as_secs_f64() * 1e3;
    match out.confirmation {
        Some(StopConfirmation::Acked(AckResult::Accepted)) => crate::out::line(&format!(
            "{}: glove acked Stop after {ms:.0} ms: muscles vented, brakes released; latched until re-armed (a restart of exoglove run --force-feedback, or the dashboard's re-arm)",
            link.describe()
        )),
        Some(StopConfirmation::LatchedInSample) => crate::out::line(&format!(
            "{}: glove reports its Stop latched after {ms:.0} ms: muscles vented, brakes released; latched until re-armed",
            link.describe()
        )),
        Some(StopConfirmation::Acked(other)) => Err(RuntimeFailure(format!(
            "{}: glove answered Stop with {other:?}: it may not be vented",
            link.describe()
        ))
        .into()),
        None => Err(RuntimeFailure(format!(
            "no answer from {} to {} Stop frames over {ms:.0} ms: the glove may NOT be vented (is it connected and powered?)",
            link.describe(),
            out.sent
        ))
        .into()),
    }
}

/// Asks the running host that owns `device` to stop its glove.
fn through_host(device: &str, r: &exoglove_server::RunInfo) -> Result<()> {
    let answer = http::post(&r.url, "/api/stop", &r.token, HOST_TIMEOUT).map_err(|e| {
        RuntimeFailure(format!(
            "{device} is owned by exoglove run (pid {}) but its control endpoint did not answer: {e:#}; the glove may NOT be vented",
            r.pid
        ))
    })?;
    if answer.status == 200 && answer.body["ok"] == true {
        let detail = answer.body["detail"].as_str().unwrap_or("stopped");
        return crate::out::line(&format!(
            "{device} (through exoglove run, pid {}): {detail}",
            r.pid
        ));
    }
    let why = answer.body["error"]
        .as_str()
        .map_or_else(|| format!("HTTP {}", answer.status), str::to_owned);
    Err(RuntimeFailure(format!(
        "{device} (through exoglove run, pid {}): Stop not confirmed: {why}",
        r.pid
    ))
    .into())
}
