//! The live pipeline: decode -> counts to alpha -> theta for every joint ->
//! publish, with reconnection and status.
//!
//! One thread does it all, synchronously: read what the link has, decode,
//! convert each frame into its sample message (the pure
//! [`SampleConverter`]: counts -> alpha -> theta through the hand model,
//! smoothing, forces), serialise once, and hand the sample to every
//! publisher in turn. Publishers must not block (UDP sends, buffered writes,
//! channel sends), so the capture-to-publish latency is the time to do the
//! arithmetic, not the time any client takes.

use crate::safety::{SafetyEvent, SafetyInbox, SafetyRequest, SafetyRequestKind, SafetyState};
use exoglove_device::{Captured, GloveSession, Link, LinkError, SessionConfig, unix_ns};
use exoglove_glove::{HandModel, OneEuro};
use exoglove_protocol::CommandBody;
use exoglove_publish::Publisher;
use exoglove_schema::{SampleConverter, StatusMsg, sample_json};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, RwLock};
use std::time::{Duration, Instant};

/// Opens a link to the device; called again for every reconnection.
pub type Connector = Box<dyn FnMut() -> Result<Box<dyn Link>, LinkError> + Send>;

/// Optional per-joint smoothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Smoothing {
    /// One Euro cutoff at rest, Hz.
    pub min_cutoff_hz: f64,
    /// One Euro speed coefficient, per (rad/s).
    pub beta: f64,
}

impl Smoothing {
    /// The filter's lag for slow motion, seconds.
    pub fn slow_motion_lag_s(&self) -> f64 {
        OneEuro::new(self.min_cutoff_hz, self.beta, 1.0).slow_motion_lag_s()
    }
}

/// Settings of the pipeline.
#[derive(Debug, Clone, Copy)]
pub struct PipelineConfig {
    /// Session settings (rate, watchdog, handshake).
    pub session: SessionConfig,
    /// Smoothing, off by default.
    pub smoothing: Option<Smoothing>,
    /// How often to emit a status message.
    pub status_interval: Duration,
    /// Stop after this long (for scripts); `None` runs until stopped.
    pub duration: Option<Duration>,
    /// A link silent for this long counts as gone.
    pub silence_timeout: Duration,
    /// First reconnection delay; doubles up to `max_backoff`.
    pub min_backoff: Duration,
    /// Longest reconnection delay.
    pub max_backoff: Duration,
}

impl Default for PipelineConfig {
    fn default() -> Self {
        PipelineConfig {
            session: SessionConfig::default(),
            smoothing: None,
            status_interval: Duration::from_secs(1),
            duration: None,
            silence_timeout: Duration::from_millis(1000),
            min_backoff: Duration::from_millis(200),
            max_backoff: Duration::from_secs(4),
        }
    }
}

/// What a run did, for the final summary and benchmarks.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct PipelineReport {
    /// Samples published.
    pub published: u64,
    /// Samples lost (sequence gaps).
    pub drops: u64,
    /// Corrupt frames.
    pub corrupt_frames: u64,
    /// Reconnections.
    pub reconnects: u64,
    /// Capture-to-publish latency percentiles over the whole run, microseconds.
    pub latency_p50_us: f64,
    /// 99th percentile.
    pub latency_p99_us: f64,
    /// Maximum.
    pub latency_max_us: f64,
    /// Publisher errors (counted, not fatal).
    pub publish_errors: u64,
    /// Device sessions (successful connections) of the run; the samples of
    /// the n-th carry `session` n.
    pub sessions: u32,
    /// Set when an essential publisher (the recording) failed: the run
    /// ended there, and this says why.
    pub fatal_error: Option<String>,
}

/// Callbacks for events the caller may want (a terminal status line, the
/// dashboard's hello when the device changes).
pub trait Observer: Send {
    /// Every status interval.
    fn status(&mut self, _status: &StatusMsg) {}
    /// After a successful handshake.
    fn connected(&mut self, _device_id: u64, _firmware: &str, _link: &str) {}
    /// When the link fails or a connection attempt does.
    fn disconnected(&mut self, _why: &str) {}
    /// A Stop latched (by this host or another sender), a Rearm, a
    /// watchdog trip ([`crate::safety`]).
    fn safety(&mut self, _event: &SafetyEvent) {}
}

impl Observer for () {}

/// Something that acts on the glove from the live stream (force feedback):
/// it sees every sample and may answer with commands, which the pipeline
/// sends on the same session.
pub trait Actuator: Send {
    /// After each sample is evaluated. `now_us` is the host's monotonic
    /// clock; `forces_n` is per joint (description order). Push commands to `out`.
    fn on_sample(
        &mut self,
        now_us: u64,
        hand: &HandModel,
        sample: &exoglove_protocol::Sample,
        readings: &[exoglove_glove::JointReading],
        forces_n: &[f64],
        out: &mut Vec<exoglove_protocol::CommandBody>,
    );
    /// Every loop iteration, with or without samples (staleness).
    fn on_tick(&mut self, now_us: u64, out: &mut Vec<exoglove_protocol::CommandBody>);
    /// Stopping, or the link was lost: what makes the glove safe.
    fn on_stop(&mut self, out: &mut Vec<exoglove_protocol::CommandBody>);
    /// State to publish with the latest sample.
    fn state(&self) -> Option<exoglove_schema::ForceMsg>;
    /// A Stop latched (`true`: vent the set-points and command nothing
    /// until called with `false`) or was lifted by a user's Rearm. While
    /// latched the pipeline drops any Actuate anyway.
    fn on_latch(&mut self, _latched: bool) {}
}

/// The pipeline.
pub struct Pipeline {
    hand: Arc<RwLock<HandModel>>,
    publishers: Vec<Box<dyn Publisher>>,
    observer: Box<dyn Observer>,
    config: PipelineConfig,
    actuator: Option<Box<dyn Actuator>>,
    origin: Instant,
    safety: SafetyState,
    inbox: Option<SafetyInbox>,
    /// Send a Rearm after configuring the first session (`run --force-feedback`).
    rearm_at_start: bool,
    /// The actuator was last told this latch state.
    actuator_latched: bool,
    /// The current device session (0 before the first connection).
    session_no: u32,
    /// An essential publisher's failure: the run ends.
    fatal: Option<String>,
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    // Nearest-rank percentile.
    #[allow(
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss,
        reason = "0 < q <= 1: the rank is in 1..=len"
    )]
    let rank = (q * sorted.len() as f64).ceil().max(1.0) as usize;
    sorted[rank.min(sorted.len()) - 1]
}

struct Stats {
    interval_start: Instant,
    interval_samples: u64,
    interval_latency_us: Vec<f64>,
    all_latency_us: Vec<f64>,
}

impl Pipeline {
    /// A pipeline measuring with `hand` (shared, so a new calibration can be
    /// swapped in while it runs) and publishing to `publishers`.
    pub fn new(
        hand: Arc<RwLock<HandModel>>,
        publishers: Vec<Box<dyn Publisher>>,
        observer: Box<dyn Observer>,
        config: PipelineConfig,
    ) -> Pipeline {
        Pipeline {
            hand,
            publishers,
            observer,
            config,
            actuator: None,
            origin: Instant::now(),
            safety: SafetyState::new(),
            inbox: None,
            rearm_at_start: false,
            actuator_latched: false,
            session_no: 0,
            fatal: None,
        }
    }

    /// Takes Stop and Rearm requests from `inbox` ([`crate::safety`]),
    /// checked every loop iteration.
    pub fn with_safety(mut self, inbox: SafetyInbox) -> Pipeline {
        self.inbox = Some(inbox);
        self
    }

    /// Sends Rearm once, after configuring the first session: a restart of
    /// the host is the user's action that lifts an earlier Stop. Reconnects
    /// never re-arm.
    pub fn rearm_at_start(mut self) -> Pipeline {
        self.rearm_at_start = true;
        self
    }

    /// Serves the safety requests and Acks, sends what they call for, and
    /// reports what happened. Called every loop iteration.
    fn safety_step(&mut self, session: &mut GloveSession) -> Result<(), String> {
        while let Some(req) = self.inbox.as_ref().and_then(SafetyInbox::try_next) {
            self.safety.request(req);
        }
        for ack in session.take_acks() {
            self.safety.on_ack(&ack);
        }
        for kind in self.safety.take_sends() {
            let body = match kind {
                SafetyRequestKind::Stop => CommandBody::Stop,
                SafetyRequestKind::Rearm => CommandBody::Rearm,
            };
            let seq = session
                .send(body)
                .map_err(|e| format!("device gone: {e}"))?;
            self.safety.sent(kind, seq);
        }
        self.report_safety();
        Ok(())
    }

    /// Passes safety events to the observer and latch changes to the actuator.
    fn report_safety(&mut self) {
        for ev in self.safety.take_events() {
            self.observer.safety(&ev);
        }
        let latched = self.safety.latched();
        if latched != self.actuator_latched {
            self.actuator_latched = latched;
            if let Some(a) = &mut self.actuator {
                a.on_latch(latched);
            }
        }
    }

    /// Requests that arrive while no glove is connected: a Stop latches this
    /// host (and is sent as soon as a glove connects); both are answered
    /// with an error saying so.
    fn safety_disconnected(&mut self, why: &str) {
        while let Some(req) = self.inbox.as_ref().and_then(SafetyInbox::try_next) {
            let kind = req.kind;
            self.safety.request(req);
            if kind == SafetyRequestKind::Stop {
                self.safety.note_own_stop();
            }
        }
        self.safety.disconnected(why);
        self.report_safety();
    }

    /// An earlier session of this process ended with its Stop (a startup
    /// calibration, a profile's check): the glove's latch at the start is
    /// this host's own, not reported as a foreign Stop
    /// ([`SafetyState::expect_own_latch`]).
    pub fn after_own_session(mut self) -> Pipeline {
        self.safety.expect_own_latch();
        self
    }

    /// Adds an actuator (force feedback) that commands the glove from the stream.
    pub fn with_actuator(mut self, actuator: Box<dyn Actuator>) -> Pipeline {
        self.actuator = Some(actuator);
        self
    }

    /// Sends what the actuator asks; a failed send ends the session like a lost link.
    fn send_all(
        session: &mut GloveSession,
        cmds: &mut Vec<exoglove_protocol::CommandBody>,
    ) -> Result<(), String> {
        for c in cmds.drain(..) {
            session.send(c).map_err(|e| format!("device gone: {e}"))?;
        }
        Ok(())
    }

    /// Sends the actuator's commands, minus every Actuate while a Stop is
    /// latched; a Stop among them latches this host.
    fn send_commands(
        &mut self,
        session: &mut GloveSession,
        cmds: &mut Vec<CommandBody>,
    ) -> Result<(), String> {
        if cmds.iter().any(|c| matches!(c, CommandBody::Stop)) {
            self.safety.note_own_stop();
            self.report_safety();
        }
        if self.safety.latched() {
            cmds.retain(|c| !matches!(c, CommandBody::Actuate(_)));
        }
        Self::send_all(session, cmds)
    }

    /// Runs until `stop` is set or the configured duration passes,
    /// reconnecting with back-off whenever the device goes away.
    pub fn run(mut self, mut connect: Connector, stop: &AtomicBool) -> PipelineReport {
        // The stages are arranged: a two-glove run's prefix stage tells the
        // publishers behind it their hand.
        for p in &mut self.publishers {
            p.start(None);
        }
        let start = Instant::now();
        let mut report = PipelineReport::default();
        let mut backoff = self.config.min_backoff;
        let mut ever_connected = false;
        let mut stats = Stats {
            interval_start: Instant::now(),
            interval_samples: 0,
            interval_latency_us: Vec::with_capacity(16_384),
            all_latency_us: Vec::new(),
        };
        let mut base = (0u64, 0u64); // drops, corrupt carried over from earlier sessions
        let duration = self.config.duration;
        let done = |stop: &AtomicBool| {
            stop.load(Ordering::Relaxed) || duration.is_some_and(|d| start.elapsed() >= d)
        };
        while !done(stop) {
            let session = connect().map_err(|e| e.to_string()).and_then(|link| {
                GloveSession::open(link, &self.config.session).map_err(|e| e.to_string())
            });
            let mut session = match session {
                Ok(s) => s,
                Err(why) => {
                    self.observer.disconnected(&why);
                    self.safety_disconnected(&why);
                    self.emit_status(
                        &mut stats,
                        &report,
                        false,
                        Some(format!("{why}; retrying in {:.1} s", backoff.as_secs_f64())),
                    );
                    let until = Instant::now() + backoff;
                    while Instant::now() < until && !stop.load(Ordering::Relaxed) {
                        std::thread::sleep(Duration::from_millis(20).min(until - Instant::now()));
                        self.safety_disconnected(&why);
                    }
                    backoff = (backoff * 2).min(self.config.max_backoff);
                    continue;
                }
            };
            if ever_connected {
                report.reconnects += 1;
            }
            self.session_no += 1;
            report.sessions = self.session_no;
            ever_connected = true;
            backoff = self.config.min_backoff;
            let info = session.info().clone();
            self.observer.connected(
                info.device_id,
                &info.firmware.to_string(),
                &session.describe(),
            );
            let why = match self.start_session(&mut session) {
                Ok(()) => self.stream(&mut session, &mut stats, &mut report, base, stop, start),
                Err(why) => Some(why),
            };
            let mut cmds = Vec::new();
            if let Some(a) = &mut self.actuator {
                a.on_stop(&mut cmds);
            }
            // Its vent, and no Actuate at all while a Stop is latched.
            let _ = self.send_commands(&mut session, &mut cmds);
            self.safety_disconnected(why.as_deref().unwrap_or("the run is ending"));
            let s = session.stats();
            base = (base.0 + s.lost, base.1 + s.corrupt_frames);
            match why {
                None => {
                    session.close();
                    break;
                }
                Some(why) => {
                    self.observer.disconnected(&why);
                    self.emit_status(&mut stats, &report, false, Some(why));
                }
            }
        }
        self.flush_all(&mut report);
        report.fatal_error = self.fatal.take();
        let mut all = std::mem::take(&mut stats.all_latency_us);
        all.sort_by(f64::total_cmp);
        report.latency_p50_us = percentile(&all, 0.50);
        report.latency_p99_us = percentile(&all, 0.99);
        report.latency_max_us = all.last().copied().unwrap_or(0.0);
        report
    }

    /// Right after configuring a session: a host latched before (a Stop
    /// requested while disconnected, or from an earlier session) sends Stop
    /// again; otherwise the first session of a `rearm_at_start` run sends
    /// the start's Rearm.
    fn start_session(&mut self, session: &mut GloveSession) -> Result<(), String> {
        if self.safety.latched() {
            session
                .send(CommandBody::Stop)
                .map_err(|e| format!("device gone: {e}"))?;
        } else if std::mem::take(&mut self.rearm_at_start) {
            self.safety.request(SafetyRequest {
                kind: SafetyRequestKind::Rearm,
                reply: None,
            });
        }
        self.safety_step(session)
    }

    /// Streams one session; returns `None` when asked to stop, or why the link was lost.
    fn stream(
        &mut self,
        session: &mut GloveSession,
        stats: &mut Stats,
        report: &mut PipelineReport,
        base: (u64, u64),
        stop: &AtomicBool,
        start: Instant,
    ) -> Option<String> {
        let mut captured: Vec<Captured> = Vec::with_capacity(256);
        let mut convert = SampleConverter::new(
            self.config
                .smoothing
                .map(|s| OneEuro::new(s.min_cutoff_hz, s.beta, 1.0)),
        );
        let mut last_bytes = Instant::now();
        let mut last_flush = Instant::now();
        let mut cmds = Vec::new();
        loop {
            if stop.load(Ordering::Relaxed)
                || self.config.duration.is_some_and(|d| start.elapsed() >= d)
            {
                return None;
            }
            if let Err(why) = self.safety_step(session) {
                return Some(why);
            }
            captured.clear();
            match session.poll(&mut captured) {
                Ok(true) => last_bytes = Instant::now(),
                Ok(false) => {
                    if last_bytes.elapsed() > self.config.silence_timeout {
                        return Some(format!(
                            "{}: device silent for {:.1} s",
                            session.describe(),
                            last_bytes.elapsed().as_secs_f64()
                        ));
                    }
                }
                Err(e) => return Some(format!("device gone: {e}")),
            }
            if let Some(a) = &mut self.actuator {
                a.on_tick(
                    u64::try_from(self.origin.elapsed().as_micros()).unwrap_or(u64::MAX),
                    &mut cmds,
                );
            }
            if !captured.is_empty() {
                // Read the model once per batch; a recalibration swaps it between batches.
                let hand = self
                    .hand
                    .read()
                    .unwrap_or_else(std::sync::PoisonError::into_inner);
                for c in &captured {
                    self.safety.on_sample(&c.sample);
                    let Ok(mut msg) =
                        convert.convert(&hand, &c.sample, self.session_no, c.capture_ns)
                    else {
                        // A frame with too few channels: counted with the rejected frames.
                        continue;
                    };
                    let force = match &mut self.actuator {
                        Some(a) => {
                            let now_us = u64::try_from(self.origin.elapsed().as_micros())
                                .unwrap_or(u64::MAX);
                            a.on_sample(
                                now_us,
                                &hand,
                                &c.sample,
                                convert.readings(),
                                &msg.forces_n,
                                &mut cmds,
                            );
                            a.state()
                        }
                        None => None,
                    };
                    msg.force = force;
                    msg.publish_ns = unix_ns();
                    let json = sample_json(&msg);
                    for p in &mut self.publishers {
                        if let Err(e) = p.publish(&msg, &json) {
                            report.publish_errors += 1;
                            if e.ends_run() && self.fatal.is_none() {
                                self.fatal = Some(e.to_string());
                            }
                        }
                    }
                    report.published += 1;
                    let lat_us = msg.publish_ns.saturating_sub(msg.capture_ns) as f64 / 1000.0;
                    stats.interval_latency_us.push(lat_us);
                    stats.interval_samples += 1;
                }
            }
            self.report_safety();
            if !cmds.is_empty()
                && let Err(why) = self.send_commands(session, &mut cmds)
            {
                return Some(why);
            }
            let s = session.stats();
            report.drops = base.0 + s.lost;
            report.corrupt_frames = base.1 + s.corrupt_frames;
            if last_flush.elapsed() >= Duration::from_secs(1) {
                self.flush_all(report);
                last_flush = Instant::now();
            }
            if self.fatal.is_some() {
                // An essential publisher failed: end the run (the caller
                // reports `fatal_error`), as a stop request would.
                return None;
            }
            if stats.interval_start.elapsed() >= self.config.status_interval {
                self.emit_status(stats, report, true, None);
            }
        }
    }

    /// Flushes every publisher; an essential one's failure ends the run.
    fn flush_all(&mut self, report: &mut PipelineReport) {
        for p in &mut self.publishers {
            if let Err(e) = p.flush() {
                report.publish_errors += 1;
                if e.ends_run() && self.fatal.is_none() {
                    self.fatal = Some(e.to_string());
                }
            }
        }
    }

    fn emit_status(
        &mut self,
        stats: &mut Stats,
        report: &PipelineReport,
        connected: bool,
        note: Option<String>,
    ) {
        let secs = stats.interval_start.elapsed().as_secs_f64().max(1e-9);
        let lat = &mut stats.interval_latency_us;
        lat.sort_by(f64::total_cmp);
        let status = StatusMsg {
            connected,
            rate_hz: stats.interval_samples as f64 / secs,
            drops: report.drops,
            corrupt_frames: report.corrupt_frames,
            latency_p50_us: percentile(lat, 0.50),
            latency_p99_us: percentile(lat, 0.99),
            latency_max_us: lat.last().copied().unwrap_or(0.0),
            reconnects: report.reconnects,
            note,
            stop_latched: self.safety.latched(),
            watchdog_trips: self.safety.watchdog_trips(),
            session: self.session_no,
            haptics: None,
        };
        // Keep at most a million latencies for the run's percentiles.
        if stats.all_latency_us.len() < 1_000_000 {
            stats.all_latency_us.extend_from_slice(lat);
        }
        lat.clear();
        stats.interval_samples = 0;
        stats.interval_start = Instant::now();
        self.observer.status(&status);
    }
}
