//! Applications' haptics commands (`docs/haptics.md`): the listeners on
//! loopback (UDP JSON lines, OSC), all feeding the run's one command sink
//! (one glove's hub, or the router of a two-glove run, which sends each
//! command to the hand its joint names start with).

use crate::error::{Result, RuntimeError};
use crate::plan::HapticsPlan;
use exoglove_live::haptics::{CommandSink, HapticsListener, Wire};
use std::net::{Ipv4Addr, SocketAddr};

/// The run's listeners, served until dropped (the end of the run).
#[derive(Default)]
pub struct Listeners {
    listeners: Vec<HapticsListener>,
    /// Each channel, described for the user.
    pub channels: Vec<String>,
}

impl Listeners {
    /// Binds the listeners `plan` asks for, feeding `sink`.
    pub fn bind(plan: &HapticsPlan, sink: &CommandSink) -> Result<Listeners> {
        let mut l = Listeners::default();
        if let Some(addr) = plan.json_in {
            let h =
                HapticsListener::bind(addr, Wire::JsonLines, sink.clone()).map_err(|source| {
                    RuntimeError::Listen {
                        option: "--haptics-in",
                        given: addr.to_string(),
                        on: None,
                        source,
                    }
                })?;
            l.channels
                .push(format!("JSON lines on udp {}", h.local_addr()));
            l.listeners.push(h);
        }
        if let Some(port) = plan.osc_in {
            let addr = SocketAddr::from((Ipv4Addr::LOCALHOST, port));
            let h = HapticsListener::bind(addr, Wire::Osc, sink.clone()).map_err(|source| {
                RuntimeError::Listen {
                    option: "--osc-in",
                    given: port.to_string(),
                    on: Some(addr),
                    source,
                }
            })?;
            l.channels.push(format!("OSC on udp {}", h.local_addr()));
            l.listeners.push(h);
        }
        Ok(l)
    }
}
