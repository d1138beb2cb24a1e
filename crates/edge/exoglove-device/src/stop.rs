//! A Stop sent straight down a link, confirmed by the glove: what
//! `exoglove stop` does when no running host owns the device.
//!
//! Every Stop is acknowledged (protocol section 4), so a Stop counts as
//! delivered only when the glove answers: an Ack for one of ours, or a
//! sample whose status carries `STOP_LATCHED` (on a pseudo-terminal another
//! reader may take the Ack, but the latch then shows in the samples).

use crate::link::Link;
use exoglove_protocol::{AckResult, Command, CommandBody, Decoder, Frame, StatusFlags, encode};
use std::io;
use std::time::{Duration, Instant};

/// How the glove confirmed a Stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopConfirmation {
    /// The glove acknowledged our Stop with this result.
    Acked(AckResult),
    /// A sample reported `STOP_LATCHED`: the glove is stopped.
    LatchedInSample,
}

/// What a [`send_stop`] achieved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StopOutcome {
    /// Stop frames sent.
    pub sent: u32,
    /// The glove's answer, if any came.
    pub confirmation: Option<StopConfirmation>,
    /// From the first send to the answer (or to giving up).
    pub waited: Duration,
}

/// Sends Stop up to `attempts` times (numbered 1, 2, ...), waiting up to
/// `wait_each` after each for the glove's answer. Errors are the link's.
pub fn send_stop(
    link: &mut dyn Link,
    attempts: u32,
    wait_each: Duration,
) -> io::Result<StopOutcome> {
    let start = Instant::now();
    let mut decoder = Decoder::new();
    let mut buf = vec![0u8; 4096];
    let mut bytes = Vec::with_capacity(32);
    for seq in 1..=attempts.max(1) {
        bytes.clear();
        encode(
            &Frame::Command(Command {
                seq,
                body: CommandBody::Stop,
            }),
            &mut bytes,
        );
        link.send(&bytes)?;
        let deadline = Instant::now() + wait_each;
        while Instant::now() < deadline {
            let n = link.recv(&mut buf)?;
            for f in decoder.push(&buf[..n]).flatten() {
                let answer = match f {
                    Frame::Ack(a)
                        if a.seq >= 1
                            && a.seq <= seq
                            && a.command.kind() == exoglove_protocol::FrameKind::Stop =>
                    {
                        Some(StopConfirmation::Acked(a.result))
                    }
                    Frame::Sample(s) if s.status.contains(StatusFlags::STOP_LATCHED) => {
                        Some(StopConfirmation::LatchedInSample)
                    }
                    _ => None,
                };
                if answer.is_some() {
                    return Ok(StopOutcome {
                        sent: seq,
                        confirmation: answer,
                        waited: start.elapsed(),
                    });
                }
            }
        }
    }
    Ok(StopOutcome {
        sent: attempts.max(1),
        confirmation: None,
        waited: start.elapsed(),
    })
}
