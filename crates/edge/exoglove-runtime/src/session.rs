//! A live run: [`Session::build`] checks the plan and prepares every glove
//! (its files, its profile, its simulator), serves the one dashboard and
//! binds the one set of haptics listeners; [`Session::run`] builds and runs
//! each glove on its own thread until [`Session::stop_flag`] is set or the
//! plan's duration ends, and returns each glove's outcome.
//!
//! One glove is the two-glove run with one hand: the same steps, the same
//! shared token, dashboard and command sink; only the names differ (with
//! two gloves every stream names its hand, and commands are routed by it).

use crate::commands::Listeners;
use crate::error::{Result, RuntimeError};
use crate::events::{Event, Reporter};
use crate::glove_run::{self, ForceFiles, Prepared, Shared, Wired};
use crate::plan::{Plan, ProfileSource, per_hand_path};
use exoglove_core::Hand;
use exoglove_device::DeviceSpec;
use exoglove_haptics::hands::PerHand;
use exoglove_live::PipelineReport;
use exoglove_live::haptics::{CommandSink, HapticsHub};
use exoglove_live::haptics_hands::HandsRouter;
use exoglove_live::profile::{Profile, ProfileStore};
use exoglove_server::api::Control;
use exoglove_server::{Hub, ServerHandle, Token};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A live run, built and ready to run.
pub struct Session {
    plan: Plan,
    reporter: Arc<dyn Reporter>,
    gloves: Vec<Wired>,
    token: Token,
    /// Force feedback's scene and settings, read at build.
    force: Option<ForceFiles>,
    /// Served until the run ends.
    dashboard: Option<ServerHandle>,
    /// Served until the run ends.
    _listeners: Listeners,
    stop: Arc<AtomicBool>,
}

/// A run's summary, as a face prints it (`exoglove run --json`).
#[derive(Debug, serde::Serialize)]
pub struct RunSummary {
    /// Each glove's, in plan order.
    pub gloves: Vec<GloveSummary>,
}

/// One glove's summary.
#[derive(Debug, serde::Serialize)]
pub struct GloveSummary {
    /// Its hand, in a two-glove run.
    pub hand: Option<Hand>,
    /// Its device, as given.
    pub device: String,
    /// The pipeline's report (absent when the glove could not be built).
    #[serde(flatten)]
    pub report: Option<PipelineReport>,
    /// Why the glove's run failed, if it did.
    pub error: Option<String>,
}

/// How one glove's run ended.
#[derive(Debug)]
pub struct GloveOutcome {
    /// Its hand, in a two-glove run.
    pub hand: Option<Hand>,
    /// Its device, as given.
    pub device: String,
    /// The pipeline's report, or why the glove could not be built.
    pub result: Result<PipelineReport>,
}

impl GloveOutcome {
    /// The outcome as a result: the glove's own error where it could not be
    /// built; a failure where its recording could not be written (the file
    /// keeps its whole rows) or where no sample arrived in the whole run.
    pub fn into_result(self) -> Result<PipelineReport> {
        let report = self.result?;
        if let Some(why) = &report.fatal_error {
            return Err(RuntimeError::Failed {
                what: format!("{why}; the run stopped"),
            });
        }
        if report.published == 0 {
            return Err(RuntimeError::Failed {
                what: format!(
                    "no sample arrived from {} in the whole run: is the glove connected, powered and streaming?",
                    self.device
                ),
            });
        }
        Ok(report)
    }
}

impl Session {
    /// Checks `plan`, reads the files it names, starts the simulated gloves,
    /// serves the dashboard and binds the haptics listeners. Nothing talks
    /// to a glove yet; an error here has moved no muscle.
    pub fn build(plan: Plan, reporter: Arc<dyn Reporter>) -> Result<Session> {
        plan.check()?;
        let force = plan.force.as_ref().map(ForceFiles::read).transpose()?;
        let named = plan.names_hands();
        let mut gloves = Vec::with_capacity(plan.gloves.len());
        for (i, g) in plan.gloves.iter().enumerate() {
            let hand = if named { g.hand } else { None };
            let prepared = prepare(&plan, i, hand).map_err(|e| in_hand(hand, e))?;
            gloves.push(prepared);
        }
        // The simulators first: the run file names their pseudo-terminals,
        // so that `exoglove stop --device serial:PATH` finds the run.
        for (p, g) in gloves.iter_mut().zip(&plan.gloves) {
            if g.device == DeviceSpec::Sim {
                let h = crate::simulator::start_at_rest(&p.desc, p.seed)
                    .map_err(|e| in_hand(p.named, e))?;
                reporter.event(
                    p.named,
                    Event::SimStarted {
                        address: h.address(),
                        seed: p.seed,
                    },
                );
                p.sim = Some(Arc::new(h));
            }
        }
        let token = Token::generate()?;
        let sink = match gloves.as_slice() {
            [one] => CommandSink::from(one.haptics.clone()),
            _ => CommandSink::from(HandsRouter::with_hubs(PerHand::from_fn(|hand| {
                gloves
                    .iter()
                    .find(|p| p.named == Some(hand))
                    .map(|p| p.haptics.clone())
                    .unwrap_or_default()
            }))),
        };
        // Each glove's live state and control, so that the dashboard
        // answers for every glove from its first request.
        let hub = plan.dashboard.as_ref().map(|_| Hub::new());
        let shared = Shared {
            plan: &plan,
            reporter: &reporter,
            token_hex: token.as_hex(),
            force: force.clone(),
        };
        let mut wired = Vec::with_capacity(gloves.len());
        let mut controls: Vec<(Option<Hand>, Arc<dyn Control>)> = Vec::new();
        for p in gloves {
            let named = p.named;
            let view = hub.as_ref().map(|h| crate::dashboard::hub_for(h, named));
            let (w, control) = glove_run::wire(&shared, p, view).map_err(|e| in_hand(named, e))?;
            controls.push((named, Arc::new(control)));
            wired.push(w);
        }
        let dashboard = match (&plan.dashboard, &hub) {
            (Some(d), Some(hub)) => {
                let devices = wired
                    .iter()
                    .map(|w| match &w.p.sim {
                        Some(h) => format!("serial:{}", h.address()),
                        None => w.p.device_text.clone(),
                    })
                    .collect::<Vec<_>>()
                    .join(" ");
                let server =
                    crate::dashboard::serve(d, hub, controls, &token, devices, sink.clone())?;
                reporter.event(
                    None,
                    Event::Dashboard {
                        url: &server.url(),
                        banner: &server.banner(),
                        gloves: wired.len(),
                    },
                );
                Some(server)
            }
            _ => None,
        };
        let listeners = match &plan.force {
            Some(f) => {
                let l = Listeners::bind(&f.haptics, &sink)?;
                let mut channels = l.channels.clone();
                if dashboard.is_some() {
                    channels.push("the dashboard's WebSocket".into());
                }
                if channels.is_empty() {
                    reporter.event(None, Event::NoHapticsChannel);
                } else {
                    let hands: Vec<Hand> = wired.iter().filter_map(|w| w.p.named).collect();
                    reporter.event(
                        None,
                        Event::HapticsChannels {
                            channels: &channels,
                            token: dashboard.is_none().then_some(token.as_hex()),
                            hands: &hands,
                        },
                    );
                }
                l
            }
            None => Listeners::default(),
        };
        Ok(Session {
            plan,
            reporter,
            gloves: wired,
            token,
            force,
            dashboard,
            _listeners: listeners,
            stop: Arc::new(AtomicBool::new(false)),
        })
    }

    /// The flag that ends the run when set (from any thread: a signal
    /// handler, a face's own stop button).
    pub fn stop_flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.stop)
    }

    /// Uses `flag` as the run's stop flag (a process-wide one set by
    /// signals, [`crate::signals::stop_flag`]).
    pub fn with_stop_flag(mut self, flag: Arc<AtomicBool>) -> Session {
        self.stop = flag;
        self
    }

    /// The run's token (the dashboard's, the haptics commands').
    pub fn token(&self) -> &Token {
        &self.token
    }

    /// The dashboard's URL, when served.
    pub fn dashboard_url(&self) -> Option<String> {
        self.dashboard.as_ref().map(ServerHandle::url)
    }

    /// Builds and runs every glove, each on its own thread, until the stop
    /// flag or the plan's duration; every way a glove's run ends vents it
    /// first (its pipeline sends Stop; a glove that fails to build is sent
    /// one more Stop straight to its device).
    pub fn run(self) -> Vec<GloveOutcome> {
        let Session {
            plan,
            reporter,
            gloves,
            token,
            force,
            dashboard,
            _listeners,
            stop,
        } = self;
        let shared = Shared {
            plan: &plan,
            reporter: &reporter,
            token_hex: token.as_hex(),
            force,
        };
        let outcomes = std::thread::scope(|s| {
            let running: Vec<_> = gloves
                .into_iter()
                .map(|w| {
                    let hand = w.p.named;
                    let spec = w.p.device.clone();
                    let device = w.p.device_text.clone();
                    let (shared, stop, reporter) = (&shared, &stop, &reporter);
                    let t = s.spawn(move || {
                        let r = glove_run::run(shared, w, stop);
                        if r.is_err()
                            && let Some(link) = glove_run::vent_after_error(&spec)
                        {
                            reporter.event(hand, Event::VentedAfterError { link: &link });
                        }
                        r
                    });
                    (hand, device, t)
                })
                .collect();
            running
                .into_iter()
                .map(|(hand, device, t)| GloveOutcome {
                    hand,
                    device,
                    result: t.join().unwrap_or_else(|_| {
                        Err(RuntimeError::Failed {
                            what: "the glove's thread panicked".into(),
                        })
                    }),
                })
                .collect()
        });
        // The other glove of a two-glove run whose build failed ends too.
        stop.store(true, Ordering::Relaxed);
        drop(dashboard);
        outcomes
    }
}

/// `e`, naming its hand in a two-glove run.
fn in_hand(hand: Option<Hand>, e: RuntimeError) -> RuntimeError {
    match hand {
        Some(hand) => RuntimeError::Hand {
            hand,
            source: Box::new(e),
        },
        None => e,
    }
}

/// Reads and checks what glove `i` of `plan` needs before anything starts:
/// the profile directory of the plan's user is writable (the dashboard's
/// wizard saves there), the recording can be created, the glove
/// description loads, the profile loads and fits the glove.
fn prepare(plan: &Plan, i: usize, named: Option<Hand>) -> Result<Prepared> {
    let g = &plan.gloves[i];
    let mut store = ProfileStore::new(plan.profile_dir.clone());
    if let Some(h) = named {
        store = store.for_hand(h);
    }
    let record = plan.record.as_deref().map(|p| match named {
        Some(h) => per_hand_path(p, h),
        None => p.to_path_buf(),
    });
    if let ProfileSource::User(user) = &plan.profile {
        crate::files::profile_dir_writable(&store, user)?;
    }
    if let Some(p) = &record {
        crate::files::record_path_writable(p)?;
    }
    let mut desc = crate::files::load_glove(g.glove.as_deref())?;
    if let Some(h) = g.hand {
        desc.handedness = h;
    }
    let profile = match &plan.profile {
        ProfileSource::File(p) => Some((p.clone(), Profile::load(p)?)),
        ProfileSource::User(u) => Some(latest_of(&store, u, named)?),
        ProfileSource::None => None,
    };
    if let Some((path, p)) = &profile {
        p.check_glove(path, &desc)?;
    }
    Ok(Prepared {
        named,
        device: g.device.clone(),
        device_text: g.device_text.clone(),
        desc,
        store,
        profile,
        sim: None,
        record,
        seed: plan.sim.seed.wrapping_add(i as u64),
        haptics: HapticsHub::default(),
    })
}

/// The latest profile of `user` in `store`; for one glove of a user who has
/// only per-hand profiles, an error that names them and how to use one.
fn latest_of(
    store: &ProfileStore,
    user: &str,
    named: Option<Hand>,
) -> Result<(std::path::PathBuf, Profile)> {
    let e = match store.latest(user) {
        Ok(found) => return Ok(found),
        Err(e) => e,
    };
    let hands = if named.is_none() {
        store.hands(user).unwrap_or_default()
    } else {
        Vec::new()
    };
    let found: Vec<String> = hands
        .iter()
        .filter_map(|h| {
            let (path, _) = store.clone().with_hand(h).ok()?.latest(user).ok()?;
            Some(format!("{h}: {}", path.display()))
        })
        .collect();
    if found.is_empty() {
        return Err(e.into());
    }
    Err(RuntimeError::plan(format!(
        "{user} has no one-glove profile in {}, only profiles of one of two gloves ({}): measure with one of them (--profile FILE), run both gloves (--hands FILE with --user {user}), or calibrate this glove (exoglove calibrate --device DEVICE --user {user})",
        store.root().display(),
        found.join("; ")
    )))
}
