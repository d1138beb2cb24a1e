//! `exoglove stop`: vent every muscle and release every brake now.

use crate::live;
use anyhow::{Context, Result, bail};
use clap::Args;
use exoglove_device::{DeviceSpec, Link};
use exoglove_protocol::{Command, CommandBody, Frame, encode};

/// Arguments of `exoglove stop`.
#[derive(Debug, Args)]
pub struct StopArgs {
    /// The glove: serial:PATH or udp:HOST:PORT.
    #[arg(long, value_name = "DEVICE")]
    pub device: String,
}

/// Sends Stop (three times: it is idempotent and the line may be noisy).
pub fn run(args: &StopArgs) -> Result<()> {
    let spec: DeviceSpec = args.device.parse()?;
    if spec == DeviceSpec::Sim {
        bail!("--device sim is an in-process simulator; stop the process that runs it (Ctrl-C)");
    }
    let mut link: Box<dyn Link> = (live::connector_for(&spec)?)()?;
    let mut bytes = Vec::new();
    for seq in 1..=3 {
        encode(
            &Frame::Command(Command {
                seq,
                body: CommandBody::Stop,
            }),
            &mut bytes,
        );
    }
    link.send(&bytes)
        .with_context(|| format!("cannot send Stop to {}", link.describe()))?;
    crate::out::line(&format!(
        "sent Stop to {}: muscles vented, brakes released",
        link.describe()
    ))
}
