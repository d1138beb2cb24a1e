//! Two gloves in one `exoglove run` (`--hands FILE`, `demo --hands 2`):
//! each hand runs the whole single-glove path (its own device, glove
//! description, calibration, pipeline) on its own thread; its streams name
//! every joint with the hand first (`left.index.pip`), its recording is
//! `FILE.<hand>.csv`, and its profiles are keyed by user and hand.
//!
//! Both hands share one dashboard: one server, one token, one WebSocket
//! stream whose messages carry their `hand` (through a [`Hub::for_hand`]
//! view each), and every `/api/` request that acts on a glove names its
//! hand (`?hand=left`); each hand's [`Control`] is handed to the server
//! once that hand has built it ([`HandSlot`]).
//! A two-glove user's profiles are saved by `exoglove calibrate --device D
//! --user NAME --hand left` or from the dashboard's wizard, which names the
//! hand.

use super::run::RunArgs;
use anyhow::{Context, Result, bail};
use clap::Args;
use exoglove_device::DeviceSpec;
use exoglove_glove::{GloveDescription, Hand};
use exoglove_live::ProfileStore;
use exoglove_live::haptics::{HapticsHub, HapticsListener, Wire};
use exoglove_live::haptics_hands::HandsRouter;
use exoglove_publish::StillnessMsg;
use exoglove_server::api::{CalibrateRequest, CalibrateResponse, Cancel, Commands, Control};
use exoglove_server::{Hub, ServeConfig, ServerHandle, Token};
use serde::Deserialize;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

/// Options of `exoglove run` for two gloves.
#[derive(Debug, Args, Clone, Default)]
pub struct HandsArgs {
    /// Two gloves in one run: a TOML file with one `[[hand]]` table per glove,
    /// each with `hand` ("left" or "right": the glove's handedness, the
    /// streams' prefix, the profile's key), `device` and optionally `glove`
    /// (its description). Replaces --device and --glove.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["device", "glove", "profile"])]
    pub hands: Option<PathBuf>,
    /// The hands to run, when given in code (`demo --hands 2`).
    #[arg(skip)]
    pub entries: Vec<HandEntry>,
    /// Set on each hand's own run: which hand it is.
    #[arg(skip)]
    pub this_hand: Option<Hand>,
    /// Set on each hand's own run: what it shares with the other hand.
    #[arg(skip)]
    pub shared: Option<Arc<HandRun>>,
}

/// What a hand of a two-glove run shares with the run: the dashboard (its
/// view of the one hub, and the slot its control goes in), the run's one
/// token, and its haptics hub behind the run's one command router.
#[derive(Clone)]
pub struct HandRun {
    /// This hand's view of the hub ([`Hub::for_hand`]) and its control's
    /// slot; `None` with `--no-web`.
    pub dashboard: Option<HandView>,
    /// The run's token (the dashboard's, or one made for the run).
    pub token: Token,
    /// This hand's haptics state, which the run's router feeds.
    pub haptics: HapticsHub,
}

impl std::fmt::Debug for HandRun {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HandRun")
            .field("web", &self.dashboard.is_some())
            .finish_non_exhaustive()
    }
}

/// One hand's control on the shared dashboard: empty (every request
/// refused, saying the hand is starting) until the hand's run has built
/// its control.
pub struct HandSlot {
    hand: &'static str,
    /// Whether the hand's device is the simulator, known from its entry
    /// before its control exists (the dashboard asks at once).
    simulated: bool,
    control: OnceLock<Arc<dyn Control>>,
}

impl HandSlot {
    fn new(hand: &'static str, simulated: bool) -> HandSlot {
        HandSlot {
            hand,
            simulated,
            control: OnceLock::new(),
        }
    }

    /// Puts the hand's control in (once; a second is ignored).
    pub fn fill(&self, control: Arc<dyn Control>) {
        let _ = self.control.set(control);
    }

    fn get(&self) -> Result<&Arc<dyn Control>, String> {
        self.control.get().ok_or_else(|| {
            format!(
                "the {} hand is still starting; try again in a moment",
                self.hand
            )
        })
    }
}

impl Control for HandSlot {
    fn calibrate(&self, request: CalibrateRequest) -> Result<CalibrateResponse, String> {
        self.get()?.calibrate(request)
    }
    fn calibrate_cancellable(
        &self,
        request: CalibrateRequest,
        cancel: &Cancel,
    ) -> Result<CalibrateResponse, String> {
        self.get()?.calibrate_cancellable(request, cancel)
    }
    fn save_profile(&self, user: &str) -> Result<String, String> {
        self.get()?.save_profile(user)
    }
    fn sim_place(&self, block_deg: f64) -> Result<(), String> {
        self.get()?.sim_place(block_deg)
    }
    fn sim_release(&self) -> Result<(), String> {
        self.get()?.sim_release()
    }
    fn stillness(&self) -> StillnessMsg {
        match self.get() {
            Ok(c) => c.stillness(),
            Err(_) => exoglove_live::guided::GuidedConfig::default()
                .stillness
                .to_msg(),
        }
    }
    fn simulated(&self) -> bool {
        self.control.get().map_or(self.simulated, |c| c.simulated())
    }
    fn pause_force_feedback(&self, for_s: f64) -> Result<(), String> {
        self.get()?.pause_force_feedback(for_s)
    }
    fn stop(&self) -> Result<String, String> {
        self.get()?.stop()
    }
    fn rearm(&self) -> Result<String, String> {
        self.get()?.rearm()
    }
}

/// One glove of a two-glove run.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandEntry {
    /// `left` or `right`.
    pub hand: Hand,
    /// The glove (as `--device`).
    pub device: String,
    /// Its description (as `--glove`); default: the shipped one.
    #[serde(default)]
    pub glove: Option<PathBuf>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HandsFile {
    hand: Vec<HandEntry>,
}

/// `left` or `right`.
pub fn hand_name(h: Hand) -> &'static str {
    match h {
        Hand::Left => "left",
        Hand::Right => "right",
    }
}

/// The hands of `path`: two, one of each.
pub fn read_hands(path: &Path) -> Result<Vec<HandEntry>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("--hands: cannot read {}", path.display()))?;
    let file: HandsFile =
        toml::from_str(&text).with_context(|| format!("--hands {}", path.display()))?;
    check_hands(&file.hand).with_context(|| format!("--hands {}", path.display()))?;
    Ok(file.hand)
}

fn check_hands(hands: &[HandEntry]) -> Result<()> {
    if hands.len() != 2 || hands[0].hand == hands[1].hand {
        bail!(
            "needs two [[hand]] tables, one with hand = \"left\" and one with hand = \"right\" (got {})",
            hands
                .iter()
                .map(|h| hand_name(h.hand))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(())
}

/// `path` with the hand before its extension: `s.csv` -> `s.left.csv`.
fn per_hand(path: &Path, hand: &str) -> PathBuf {
    match (path.file_stem(), path.extension()) {
        (Some(stem), Some(ext)) => path.with_file_name(format!(
            "{}.{hand}.{}",
            stem.to_string_lossy(),
            ext.to_string_lossy()
        )),
        _ => PathBuf::from(format!("{}.{hand}", path.display())),
    }
}

/// With `--hands` (or hands given in code): runs both and returns `Some`
/// with how it went; `None` for a one-glove run.
pub fn dispatch(args: &RunArgs) -> Option<Result<()>> {
    if args.hands.this_hand.is_some() {
        return None;
    }
    let hands = match (&args.hands.hands, args.hands.entries.is_empty()) {
        (Some(p), _) => match read_hands(p) {
            Ok(h) => h,
            Err(e) => return Some(Err(e)),
        },
        (None, false) => args.hands.entries.clone(),
        (None, true) => {
            if args.device.is_empty() {
                return Some(Err(anyhow::anyhow!(
                    "--device is required (or --hands FILE for two gloves)"
                )));
            }
            return None;
        }
    };
    if let Err(e) = check_hands(&hands) {
        return Some(Err(e));
    }
    Some(run_both(args, &hands))
}

/// A hand's view of the shared hub, and its control's slot.
type HandView = (Hub, Arc<HandSlot>);

/// The dashboard of a two-glove run, unless `--no-web`: the server (on
/// `--port`, before either hand starts, so a port in use fails at once)
/// and each hand's view of its hub and its control's slot.
fn shared_dashboard(
    args: &RunArgs,
    hands: &[HandEntry],
    token: &Token,
    commands: Arc<dyn Commands>,
) -> Result<Option<(ServerHandle, Vec<HandView>)>> {
    if args.no_web {
        return Ok(None);
    }
    let hub = Hub::new();
    let slots: Vec<Arc<HandSlot>> = hands
        .iter()
        .map(|h| {
            let sim = h
                .device
                .parse::<DeviceSpec>()
                .is_ok_and(|d| d == DeviceSpec::Sim);
            Arc::new(HandSlot::new(hand_name(h.hand), sim))
        })
        .collect();
    let controls = slots
        .iter()
        .map(|s| (s.hand.to_owned(), Arc::clone(s) as Arc<dyn Control>))
        .collect();
    // The run file names every device (`exoglove stop --device D` finds
    // the run by any of them).
    let devices = hands
        .iter()
        .map(|h| h.device.as_str())
        .collect::<Vec<_>>()
        .join(" ");
    let addr = SocketAddr::new(args.bind, args.port);
    let config = ServeConfig::new(addr, token.clone(), devices);
    let server = exoglove_server::serve_hands(config, hub.clone(), controls, commands)
        .with_context(|| {
            format!(
                "cannot serve the dashboard on {addr} (use --port to pick another, or --no-web)"
            )
        })?;
    if !args.quiet {
        eprintln!("dashboard: {} (both hands)", server.url());
    }
    eprintln!("{}", server.banner());
    let views = slots
        .into_iter()
        .map(|slot| (hub.for_hand(slot.hand), slot))
        .collect();
    Ok(Some((server, views)))
}

/// The listeners of the run's one haptics command router (`--haptics-in`,
/// `--osc-in`), and, with force feedback, the line saying where commands go.
fn command_listeners(
    args: &RunArgs,
    router: &HandsRouter,
    token: &Token,
) -> Result<Vec<HapticsListener>> {
    let mut listeners = Vec::new();
    if !args.force_feedback {
        return Ok(listeners);
    }
    let mut on = Vec::new();
    if let Some(addr) = args.haptics.haptics_in {
        let l = HapticsListener::bind(addr, Wire::JsonLines, router.clone())
            .with_context(|| format!("--haptics-in {addr}: cannot listen"))?;
        on.push(format!("JSON lines on udp {}", l.local_addr()));
        listeners.push(l);
    }
    if let Some(port) = args.haptics.osc_in {
        let addr = SocketAddr::from((std::net::Ipv4Addr::LOCALHOST, port));
        let l = HapticsListener::bind(addr, Wire::Osc, router.clone())
            .with_context(|| format!("--osc-in {port}: cannot listen on {addr}"))?;
        on.push(format!("OSC on udp {}", l.local_addr()));
        listeners.push(l);
    }
    if !args.no_web {
        on.push("the dashboard's WebSocket".into());
    }
    if on.is_empty() {
        if !args.quiet {
            eprintln!("haptics: no command channel (--haptics-in, --osc-in or the dashboard)");
        }
        return Ok(listeners);
    }
    let token_note = if args.no_web {
        format!("token {}", token.as_hex())
    } else {
        "the dashboard token (also in the run file)".to_owned()
    };
    // Printed even when quiet: a client needs the token.
    eprintln!(
        "haptics: commands from applications on {}, joints named with their hand ({}); every message carries {token_note}",
        on.join(", "),
        router
            .names()
            .iter()
            .map(|h| format!("{h}.index.pip"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(listeners)
}

fn run_both(args: &RunArgs, hands: &[HandEntry]) -> Result<()> {
    let token = Token::generate()?;
    let router = HandsRouter::new(
        hands
            .iter()
            .map(|h| (hand_name(h.hand).to_owned(), HapticsHub::default()))
            .collect(),
    );
    let dashboard = shared_dashboard(
        args,
        hands,
        &token,
        Arc::new(RouterCommands(router.clone())),
    )?;
    let listeners = command_listeners(args, &router, &token)?;
    let mut views = dashboard
        .as_ref()
        .map(|(_, v)| v.clone())
        .unwrap_or_default()
        .into_iter();
    let subs: Vec<RunArgs> = hands
        .iter()
        .enumerate()
        .map(|(i, h)| {
            let name = hand_name(h.hand);
            let mut a = args.clone();
            a.device = h.device.clone();
            a.glove = h.glove.clone();
            a.hands = HandsArgs {
                this_hand: Some(h.hand),
                shared: Some(Arc::new(HandRun {
                    dashboard: views.next(),
                    token: token.clone(),
                    haptics: router.hub(name).cloned().unwrap_or_default(),
                })),
                ..HandsArgs::default()
            };
            // The run listens for commands (one router for both hands).
            a.haptics = super::run_haptics::HapticsArgs::default();
            a.record = args.record.as_deref().map(|p| per_hand(p, name));
            a.seed = args.seed.wrapping_add(i as u64);
            // The run serves the dashboard; a hand serves none of its own.
            a.no_web = true;
            a
        })
        .collect();
    let results: Vec<(Hand, Result<()>)> = std::thread::scope(|s| {
        let running: Vec<_> = subs
            .iter()
            .map(|a| (a.hands.this_hand, s.spawn(|| super::run::run(a))))
            .collect();
        running
            .into_iter()
            .map(|(h, t)| {
                let r = t
                    .join()
                    .unwrap_or_else(|_| Err(anyhow::anyhow!("the hand's thread panicked")));
                (h.unwrap_or(Hand::Right), r)
            })
            .collect()
    });
    drop(listeners);
    drop(dashboard);
    let mut first_err = None;
    for (h, r) in results {
        if let Err(e) = r {
            eprintln!("error: {} hand: {e:#}", hand_name(h));
            first_err.get_or_insert(e.context(format!("{} hand", hand_name(h))));
        }
    }
    first_err.map_or(Ok(()), Err)
}

/// The dashboard's WebSocket commands of a two-glove run: the run's router.
struct RouterCommands(HandsRouter);

impl Commands for RouterCommands {
    fn haptics(&self, client: &str, message: &str) -> String {
        self.0.handle(client, message.as_bytes()).to_json()
    }
    fn haptics_closed(&self, client: &str) {
        self.0.disconnect(client);
    }
}

/// The glove description of this run, with the hand of a two-glove run.
pub fn glove_for(args: &RunArgs, mut desc: GloveDescription) -> GloveDescription {
    if let Some(h) = args.hands.this_hand {
        desc.handedness = h;
    }
    desc
}

/// The profile store of this run: keyed by hand in a two-glove run.
pub fn store(args: &RunArgs) -> Result<ProfileStore> {
    let store = ProfileStore::new(args.profile_dir.clone());
    Ok(match args.hands.this_hand {
        Some(h) => store.with_hand(hand_name(h))?,
        None => store,
    })
}

/// The streams' joint-name prefix: the hand, in a two-glove run.
pub fn prefix(args: &RunArgs) -> Option<&'static str> {
    args.hands.this_hand.map(hand_name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_starting_hand_says_whether_its_glove_is_simulated() {
        // Before the hand's control exists, its entry decides: the
        // dashboard asks at once, to offer the wizard's unattended mode.
        assert!(HandSlot::new("left", true).simulated());
        assert!(!HandSlot::new("right", false).simulated());
        assert!(
            HandSlot::new("left", true)
                .stop()
                .unwrap_err()
                .contains("left hand is still starting")
        );
    }
}
