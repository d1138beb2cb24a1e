//! `exoglove run`'s haptics options: applications command the force
//! feedback at runtime (docs/haptics.md) over UDP JSON lines
//! (`--haptics-in`), OSC (`--osc-in`) and the dashboard's WebSocket.
//!
//! Every message carries the run's token (the dashboard's, in the run file;
//! with `--no-web`, a token made for the run and printed at start), so a
//! datagram from any other program on the machine changes nothing.

use anyhow::{Context, Result};
use clap::Args;
use exoglove_glove::HandModel;
use exoglove_live::force::ForceFeedback;
use exoglove_live::haptics::{HapticsHub, HapticsListener, Wire};
use exoglove_server::Token;
use std::net::{Ipv4Addr, SocketAddr};

/// Haptics options of `exoglove run`.
#[derive(Debug, Args, Clone, Default)]
pub struct HapticsArgs {
    /// Take haptics commands (JSON lines, docs/haptics.md) from applications on this UDP address (loopback only), e.g. 127.0.0.1:9010.
    #[arg(long, value_name = "HOST:PORT", requires = "force_feedback")]
    pub haptics_in: Option<SocketAddr>,
    /// Take haptics commands as OSC (/exoglove/haptics/...) on this UDP port of 127.0.0.1.
    #[arg(long, value_name = "PORT", requires = "force_feedback")]
    pub osc_in: Option<u16>,
}

/// The listeners, served until dropped (the end of the run).
#[derive(Default)]
pub struct Listeners {
    _listeners: Vec<HapticsListener>,
}

/// Connects force feedback (if on) to `hub` with the run's token (the
/// dashboard's, or a new one printed here) and binds the listeners asked for.
pub fn attach(
    args: &HapticsArgs,
    force: Option<ForceFeedback>,
    hub: &HapticsHub,
    hand: &HandModel,
    dashboard_token: Option<&Token>,
    quiet: bool,
) -> Result<(Option<ForceFeedback>, Listeners)> {
    let Some(ff) = force else {
        return Ok((None, Listeners::default()));
    };
    let own;
    let token = match dashboard_token {
        Some(t) => t,
        None => {
            own = Token::generate()?;
            &own
        }
    };
    let ff = ff.with_haptics(hub, hand, Some(token.as_hex().to_owned()));
    let mut listeners = Vec::new();
    let mut on = Vec::new();
    if let Some(addr) = args.haptics_in {
        let l = HapticsListener::bind(addr, Wire::JsonLines, hub.clone())
            .with_context(|| format!("--haptics-in {addr}: cannot listen"))?;
        on.push(format!("JSON lines on udp {}", l.local_addr()));
        listeners.push(l);
    }
    if let Some(port) = args.osc_in {
        let addr = SocketAddr::from((Ipv4Addr::LOCALHOST, port));
        let l = HapticsListener::bind(addr, Wire::Osc, hub.clone())
            .with_context(|| format!("--osc-in {port}: cannot listen on {addr}"))?;
        on.push(format!("OSC on udp {}", l.local_addr()));
        listeners.push(l);
    }
    if dashboard_token.is_some() {
        on.push("the dashboard's WebSocket".into());
    }
    if !on.is_empty() {
        // Printed even when quiet: a client needs the token.
        let token_note = match dashboard_token {
            Some(_) => "the dashboard token (also in the run file)".to_owned(),
            None => format!("token {}", token.as_hex()),
        };
        eprintln!(
            "haptics: commands from applications on {}; every message carries {token_note}",
            on.join(", ")
        );
    } else if !quiet {
        eprintln!("haptics: no command channel (--haptics-in, --osc-in or the dashboard)");
    }
    Ok((
        Some(ff),
        Listeners {
            _listeners: listeners,
        },
    ))
}
