//! Where a glove's samples go: the datagram streams (`osc`, `udp_out`)
//! behind an [`Announcer`] that gives them `hello` and `status`, the CSV
//! recording with its `hello` sidecar, the dashboard's hub; in a two-glove
//! run the streams behind the stage that names every joint with its hand,
//! and with the skeleton every publisher behind the skeleton stage.

use crate::error::{Result, RuntimeError};
use crate::plan::StreamsPlan;
use exoglove_core::Hand;
use exoglove_live::LiveState;
use exoglove_live::streams::{Announcer, PrefixStage, SkeletonStage};
use exoglove_publish::Publisher;
use exoglove_server::Hub;
use std::path::Path;
use std::sync::Arc;

/// The announcer over the datagram streams `plan` asks for (none: an
/// announcer with nothing to send to).
pub fn announcer(plan: &StreamsPlan) -> Result<Announcer> {
    let mut publishers: Vec<Box<dyn Publisher>> = Vec::new();
    if let Some(t) = &plan.osc {
        publishers.push(Box::new(
            exoglove_publish::osc::OscPublisher::new(t)
                .map_err(|e| RuntimeError::step("--osc", e))?,
        ));
    }
    if let Some(t) = &plan.udp_out {
        publishers.push(Box::new(
            exoglove_publish::udp_json::UdpJsonPublisher::new(t)
                .map_err(|e| RuntimeError::step("--udp-out", e))?,
        ));
    }
    Ok(Announcer::new(publishers))
}

/// A glove's publishers: the datagram streams (behind `announcer`), the
/// recording at `record` (with its `hello` sidecar) and the dashboard's
/// `hub`; named by `hand` in a two-glove run; behind the skeleton stage
/// when `plan` asks for it.
pub fn publishers(
    plan: &StreamsPlan,
    state: &Arc<LiveState>,
    hub: Option<&Hub>,
    announcer: &Announcer,
    record: Option<&Path>,
    named: Option<Hand>,
) -> Result<Vec<Box<dyn Publisher>>> {
    let mut publishers: Vec<Box<dyn Publisher>> = vec![Box::new(announcer.publisher())];
    announcer.hello(state.hello());
    if let Some(p) = record {
        let mut rec = exoglove_publish::csv::CsvRecorder::create(p)?;
        // The calibration the recording is measured with, beside it
        // (`FILE.hello.json`), so a replay shows it.
        rec.record_hello(&state.hello())?;
        state.set_recording(Some(p.to_path_buf()));
        // Every later hello goes to the recording's history at its row.
        state.set_recording_rows(rec.row_counter());
        publishers.push(Box::new(rec));
    }
    if let Some(h) = hub {
        h.set_hello(state.hello());
        publishers.push(Box::new(h.publisher()));
    }
    arrange(plan.skeleton, named, state, publishers)
}

/// `publishers` as the pipeline gets them: in a two-glove run, the datagram
/// streams and the dashboard's (one stream for both hands) behind the stage
/// that names joints with `named`'s hand (each hand records its own file,
/// whose sidecar names the hand, with the names as they are); with the
/// skeleton, everything behind the skeleton stage.
fn arrange(
    skeleton: bool,
    named: Option<Hand>,
    state: &Arc<LiveState>,
    publishers: Vec<Box<dyn Publisher>>,
) -> Result<Vec<Box<dyn Publisher>>> {
    let publishers = match named {
        None => publishers,
        Some(hand) => {
            let (csv, rest): (Vec<_>, Vec<_>) =
                publishers.into_iter().partition(|x| x.name() == "csv");
            let mut v: Vec<Box<dyn Publisher>> =
                vec![Box::new(PrefixStage::new(hand.as_str(), rest))];
            v.extend(csv);
            v
        }
    };
    Ok(if skeleton {
        vec![Box::new(
            SkeletonStage::new(publishers, Arc::clone(state))
                .map_err(|e| RuntimeError::step("--skeleton openxr", e))?,
        )]
    } else {
        publishers
    })
}
