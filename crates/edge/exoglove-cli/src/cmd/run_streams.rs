//! `exoglove run`'s stream options (flattened into [`super::run::RunArgs`])
//! and how the publishers are arranged behind them: the datagram streams
//! (`--udp-out`, `--osc`) behind an [`Announcer`] that gives them `hello` and
//! `status`, and, with `--skeleton openxr`, every publisher behind the
//! skeleton stage.

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use exoglove_live::LiveState;
use exoglove_live::streams::{Announcer, PrefixStage, SkeletonStage};
use exoglove_publish::Publisher;
use std::sync::Arc;

/// A hand-skeleton format to add to every sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SkeletonFormat {
    /// The 26 joints of OpenXR's XR_EXT_hand_tracking: position (m),
    /// orientation (unit quaternion x, y, z, w), radius (m), measured.
    Openxr,
}

/// Stream options of `exoglove run`.
#[derive(Debug, Args, Clone, Default)]
pub struct StreamArgs {
    /// Add the hand skeleton to every sample on every stream (WebSocket and
    /// UDP JSON `skeleton`, OSC `/exoglove/skeleton/<joint>`, CSV `xr.*`
    /// columns). Off by default: the stream stays small.
    #[arg(long, value_name = "FORMAT", value_enum)]
    pub skeleton: Option<SkeletonFormat>,
}

/// The announcer over the datagram streams `--osc` and `--udp-out` ask for
/// (none: an announcer with nothing to send to).
pub fn announcer(osc: Option<&str>, udp_out: Option<&str>) -> Result<Announcer> {
    let mut publishers: Vec<Box<dyn Publisher>> = Vec::new();
    if let Some(t) = osc {
        publishers.push(Box::new(
            exoglove_publish::osc::OscPublisher::new(t).context("--osc")?,
        ));
    }
    if let Some(t) = udp_out {
        publishers.push(Box::new(
            exoglove_publish::udp_json::UdpJsonPublisher::new(t).context("--udp-out")?,
        ));
    }
    Ok(Announcer::new(publishers))
}

/// `publishers` as the pipeline gets them: as they are, or behind the
/// skeleton stage with `--skeleton`; in a two-glove run, the datagram
/// streams and the dashboard's (one stream for both hands) behind the stage
/// that prefixes joint names with `prefix` (each hand records its own file,
/// whose sidecar names the hand, with the names as they are).
pub fn arrange(
    args: &StreamArgs,
    prefix: Option<&str>,
    state: &Arc<LiveState>,
    publishers: Vec<Box<dyn Publisher>>,
) -> Result<Vec<Box<dyn Publisher>>> {
    let publishers = match prefix {
        None => publishers,
        Some(p) => {
            let (web, rest): (Vec<_>, Vec<_>) =
                publishers.into_iter().partition(|x| x.name() == "csv");
            let mut v: Vec<Box<dyn Publisher>> = vec![Box::new(PrefixStage::new(p, rest))];
            v.extend(web);
            v
        }
    };
    Ok(match args.skeleton {
        None => publishers,
        Some(SkeletonFormat::Openxr) => vec![Box::new(
            SkeletonStage::new(publishers, Arc::clone(state)).context("--skeleton openxr")?,
        )],
    })
}
