//! The run's one dashboard: one server, one token, one WebSocket stream for
//! every glove of the run, served with each glove's [`Control`] before any
//! glove is connected (a port in use fails at once).
//!
//! With two gloves every message carries its `hand` (each glove publishes
//! through a [`Hub::for_hand`] view) and every `/api/` request that acts on
//! a glove names its hand (`?hand=left`).

use crate::error::{Result, RuntimeError};
use crate::plan::DashboardPlan;
use exoglove_core::Hand;
use exoglove_live::haptics::CommandSink;
use exoglove_server::api::{Commands, Control};
use exoglove_server::{Hub, ServeConfig, ServerHandle, Token};
use std::sync::Arc;

/// The WebSocket's haptics commands of a two-glove run: the run's router.
struct SinkCommands(CommandSink);

impl Commands for SinkCommands {
    fn haptics(&self, client: &str, message: &str) -> String {
        self.0.handle(client, message.as_bytes()).to_json()
    }
    fn haptics_closed(&self, client: &str) {
        self.0.disconnect(client);
    }
}

/// The hub every glove of a run publishes to: the hub itself for one
/// glove, the view of `hand` (every message with `"hand"`) for two.
pub fn hub_for(hub: &Hub, named: Option<Hand>) -> Hub {
    match named {
        Some(h) => hub.for_hand(h),
        None => hub.clone(),
    }
}

/// Serves the dashboard of `plan` on `hub` with each glove's control (one
/// glove: `None` for its hand; two: named hands, and `commands` takes the
/// WebSocket's haptics commands for both), with `token`; `devices` names
/// every device in the run file (space-separated), so that `exoglove stop
/// --device D` finds the run by any of them.
pub fn serve(
    plan: &DashboardPlan,
    hub: &Hub,
    controls: Vec<(Option<Hand>, Arc<dyn Control>)>,
    token: &Token,
    devices: String,
    commands: CommandSink,
) -> Result<ServerHandle> {
    let config = ServeConfig::new(plan.bind, token.clone(), devices);
    let served = match <[_; 1]>::try_from(controls) {
        Ok([(_, one)]) => exoglove_server::serve(config, hub.clone(), one),
        Err(controls) => exoglove_server::serve_hands(
            config,
            hub.clone(),
            controls
                .into_iter()
                .map(|(h, c)| (h.unwrap_or(Hand::Right), c))
                .collect(),
            Arc::new(SinkCommands(commands)),
        ),
    };
    served.map_err(|source| RuntimeError::Serve {
        addr: plan.bind,
        advice: "use --port to pick another, or --no-web",
        source,
    })
}
