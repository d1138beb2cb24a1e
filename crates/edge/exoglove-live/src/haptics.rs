//! Haptics for applications on the live glove: the pure
//! [`exoglove_haptics::Haptics`] shared between the transports that receive
//! commands (UDP JSON lines, OSC, the dashboard's WebSocket) and the force
//! loop that renders them.
//!
//! * [`HapticsHub`]: the shared state. A transport calls
//!   [`HapticsHub::handle`] per message and sends the answer back; the force
//!   loop ([`crate::force::ForceFeedback::with_haptics`]) advances its leases
//!   in device time at every sample and takes one override per joint.
//! * [`HapticsListener`]: a thread per UDP socket (`--haptics-in`, JSON
//!   lines; `--osc-in`, OSC), loopback only, every message answered with one
//!   JSON line to its sender.
//!
//! **Traffic without the token cannot starve the holder.** A listener
//! drains its socket in batches. A datagram that may carry the run's token
//! (its text occurs in it: [`Haptics::may_carry_token`], a scan, no
//! decoding) is handled at once, the holder's renewals among them. A
//! datagram that cannot is charged to its source address's budget
//! ([`SOURCE_BURST`] messages, refilled at [`SOURCE_RATE_HZ`]), kept to be
//! handled (and answered, e.g. `bad_token` or `bad_json`) after the batch,
//! or, over the budget or the batch's room, dropped unanswered and counted
//! ([`HapticsHub::counters`], `dropped_unauthenticated`).
//!
//! The Stop latch, the dashboard's pause, a stale stream and a vent inhibit
//! every client (its leases dropped, its commands refused saying why); the
//! glove's own watchdog vents whatever the host does.

use crate::haptics_osc::decode_osc;
use exoglove_force::{ForceLoop, JointOverride, Scene, SceneObject};
use exoglove_glove::HandModel;
use exoglove_haptics::{Ack, Code, Counters, Haptics, JointInfo, MAX_MESSAGE_BYTES, Refusal};
use std::collections::HashMap;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Most JSON lines one UDP datagram may carry; the rest are refused.
pub const MAX_LINES_PER_DATAGRAM: usize = 64;
/// Messages without the token one source address may send at once before
/// its datagrams are dropped unanswered.
pub const SOURCE_BURST: f64 = 256.0;
/// Messages without the token per second one source address is answered
/// on average (its budget refills at this rate, in wall time).
pub const SOURCE_RATE_HZ: f64 = 256.0;
/// Source addresses a listener keeps a budget for; a new one beyond this,
/// while every budget is in use, has none.
pub const MAX_SOURCES: usize = 1024;
/// Most datagrams a listener takes off its socket before it handles the
/// ones without the token that it kept.
const MAX_BATCH: usize = 256;
/// Most datagrams without the token kept per batch, and their bytes.
const MAX_KEPT: usize = 16;
const MAX_KEPT_BYTES: usize = 512 * 1024;

/// The haptics state shared by the transports and the force loop. Empty
/// (every command refused, saying force feedback is off) until a force
/// loop installs itself.
#[derive(Clone, Default)]
pub struct HapticsHub(Arc<Mutex<Option<Haptics>>>);

impl HapticsHub {
    fn lock(&self) -> MutexGuard<'_, Option<Haptics>> {
        self.0
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Installs the state for a force loop (`token`: the run's token every
    /// message must carry).
    pub fn install(&self, haptics: Haptics) {
        *self.lock() = Some(haptics);
    }

    /// Whether a force loop takes commands.
    pub fn is_installed(&self) -> bool {
        self.lock().is_some()
    }

    /// Decodes and applies one message from client `key`; the answer to send back.
    pub fn handle(&self, key: &str, bytes: &[u8]) -> Ack {
        match self.lock().as_mut() {
            Some(h) => h.handle(key, bytes),
            None => off(),
        }
    }

    /// Applies one decoded (or refused) message, e.g. from OSC.
    pub fn apply(&self, key: &str, m: Result<exoglove_haptics::Message, Refusal>) -> Ack {
        match (self.lock().as_mut(), m) {
            (Some(h), Ok(m)) => h.apply(key, m),
            (Some(h), Err(r)) => {
                h.refused += 1;
                Ack::refused(r, None)
            }
            (None, _) => off(),
        }
    }

    /// Client `key` is gone (its connection closed): its claim ends.
    pub fn disconnect(&self, key: &str) {
        if let Some(h) = self.lock().as_mut() {
            h.disconnect(key);
        }
    }

    /// Advances the leases to device time `now_us` (the force loop does
    /// this at every sample; for tests and other drivers).
    pub fn set_time(&self, now_us: u64) {
        if let Some(h) = self.lock().as_mut() {
            h.set_time(now_us);
        }
    }

    /// Who holds the glove, as `name (key)`.
    pub fn holder(&self) -> Option<String> {
        self.lock()
            .as_ref()
            .and_then(|h| h.holder().map(exoglove_haptics::Holder::describe))
    }

    /// The message counters (accepted, refused, refused for the token,
    /// dropped unanswered without it); `None` before a force loop installs
    /// its state.
    pub fn counters(&self) -> Option<Counters> {
        self.lock().as_ref().map(Haptics::counters)
    }

    /// Whether `bytes` may carry the run's token (see
    /// [`Haptics::may_carry_token`]); true before a force loop installs its
    /// state (every message is then refused anyway).
    pub fn may_carry_token(&self, bytes: &[u8]) -> bool {
        self.lock()
            .as_ref()
            .is_none_or(|h| h.may_carry_token(bytes))
    }

    /// A transport dropped `n` messages without the token unanswered.
    pub fn note_dropped(&self, n: u64) {
        if let Some(h) = self.lock().as_mut() {
            h.note_dropped(n);
        }
    }

    /// Runs `f` on the state (the force loop's side).
    pub fn with<R>(&self, f: impl FnOnce(&mut Haptics) -> R) -> Option<R> {
        self.lock().as_mut().map(f)
    }
}

fn off() -> Ack {
    Ack::refused(
        Refusal::new(
            Code::Inhibited,
            "force feedback is off: start exoglove run with --force-feedback",
        ),
        None,
    )
}

/// The joints of `hand` with the force loop's limits, for [`Haptics::new`].
/// A torque is refused above what the force limit makes at the joint's
/// largest moment arm over 0..120 deg of flexion.
pub fn joint_infos(hand: &HandModel, lp: &ForceLoop) -> Vec<JointInfo> {
    hand.joints()
        .zip(lp.max_force_n())
        .map(|((spec, model), max_force_n)| {
            let arm = (0..=24)
                .filter_map(|k| {
                    let theta = exoglove_core::Angle::from_deg(f64::from(k) * 5.0);
                    let alpha = model.alpha(theta).ok()?;
                    model.moment_arm_mm(alpha).ok()
                })
                .fold(0.0f64, |a, b| a.max(b.abs()));
            JointInfo {
                name: spec.name,
                max_force_n,
                max_torque_nmm: max_force_n * arm,
            }
        })
        .collect()
}

/// The force loop's side of the hub: advances leases, keeps the scene's
/// objects in step with the client's, inhibits when the host vetoes.
pub(crate) struct ClientLink {
    hub: HapticsHub,
    base: Vec<SceneObject>,
    version: u64,
    overrides: Vec<JointOverride>,
    pub(crate) holder: Option<String>,
}

impl ClientLink {
    pub(crate) fn new(hub: HapticsHub, scene: &Scene) -> ClientLink {
        ClientLink {
            hub,
            base: scene.objects.clone(),
            version: 0,
            overrides: Vec::new(),
            holder: None,
        }
    }

    /// Inhibits every client with `why`, or lifts it (`None`).
    pub(crate) fn veto(&mut self, why: Option<&'static str>) {
        self.hub.with(|h| {
            if h.inhibited() != why {
                h.inhibit(why);
            }
        });
    }

    /// Before a step at device time `sample_us`: the overrides to render.
    pub(crate) fn before_step(&mut self, lp: &mut ForceLoop, sample_us: u64) -> &[JointOverride] {
        self.overrides.clear();
        let mut objects = None;
        let version = self.version;
        let got = self.hub.with(|h| {
            h.set_time(sample_us);
            let (v, objs) = h.objects();
            if v != version {
                objects = Some((v, objs.to_vec()));
            }
            (
                h.overrides().to_vec(),
                h.holder().map(exoglove_haptics::Holder::describe),
            )
        });
        if let Some((ov, holder)) = got {
            if ov.len() == lp.len() {
                self.overrides = ov;
            }
            self.holder = holder;
        }
        if let Some((v, objs)) = objects {
            let mut all = self.base.clone();
            all.extend(objs);
            // Names were checked against the scene's; a failure keeps the old objects.
            if lp.set_objects(all).is_ok() {
                self.version = v;
            }
        }
        &self.overrides
    }
}

/// A thread receiving haptics commands on a UDP socket.
pub struct HapticsListener {
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

/// What a listener decodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wire {
    /// JSON lines (one or more messages per datagram, newline-separated).
    JsonLines,
    /// OSC packets under `/exoglove/haptics/...`.
    Osc,
}

/// What takes a listener's messages: one glove's [`HapticsHub`], or the
/// router of a two-glove run (`haptics_hands`, names that start with the
/// hand: `left.index.pip`).
pub trait CommandHandler: Send + Sync {
    /// One JSON message from client `key`; its answer.
    fn handle(&self, key: &str, bytes: &[u8]) -> Ack;

    /// One OSC packet from client `key`; an answer per message.
    fn handle_osc(&self, key: &str, bytes: &[u8]) -> Vec<Ack>;

    /// Client `key` is gone: its claim ends.
    fn disconnect(&self, key: &str);

    /// False when `bytes` cannot carry the run's token (a cheap scan, no
    /// decoding): a listener puts such traffic last and budgets it.
    fn may_carry_token(&self, _bytes: &[u8]) -> bool {
        true
    }

    /// A listener dropped `n` messages without the token unanswered.
    fn note_dropped(&self, _n: u64) {}
}

impl CommandHandler for HapticsHub {
    fn handle(&self, key: &str, bytes: &[u8]) -> Ack {
        HapticsHub::handle(self, key, bytes)
    }

    fn handle_osc(&self, key: &str, bytes: &[u8]) -> Vec<Ack> {
        decode_osc(bytes)
            .into_iter()
            .map(|m| self.apply(key, m))
            .collect()
    }

    fn disconnect(&self, key: &str) {
        HapticsHub::disconnect(self, key);
    }

    fn may_carry_token(&self, bytes: &[u8]) -> bool {
        HapticsHub::may_carry_token(self, bytes)
    }

    fn note_dropped(&self, n: u64) {
        HapticsHub::note_dropped(self, n);
    }
}

/// Where a listener's messages go: any [`CommandHandler`] (a
/// [`HapticsHub`] or the two-glove router converts into one).
#[derive(Clone)]
pub struct CommandSink(Arc<dyn CommandHandler>);

impl<T: CommandHandler + 'static> From<T> for CommandSink {
    fn from(h: T) -> CommandSink {
        CommandSink(Arc::new(h))
    }
}

impl CommandSink {
    /// One JSON message from client `key`; its answer.
    pub fn handle(&self, key: &str, bytes: &[u8]) -> Ack {
        self.0.handle(key, bytes)
    }

    /// One OSC packet from client `key`; an answer per message.
    pub fn handle_osc(&self, key: &str, bytes: &[u8]) -> Vec<Ack> {
        self.0.handle_osc(key, bytes)
    }

    /// Client `key` is gone: its claim ends.
    pub fn disconnect(&self, key: &str) {
        self.0.disconnect(key);
    }

    /// Whether `bytes` may carry the run's token.
    pub fn may_carry_token(&self, bytes: &[u8]) -> bool {
        self.0.may_carry_token(bytes)
    }

    /// A listener dropped `n` messages without the token unanswered.
    pub fn note_dropped(&self, n: u64) {
        self.0.note_dropped(n);
    }
}

impl HapticsListener {
    /// Binds `addr` (loopback only) and serves `hub` (a [`HapticsHub`], the
    /// two-glove router, any [`CommandHandler`]) until dropped.
    pub fn bind(
        addr: SocketAddr,
        wire: Wire,
        hub: impl Into<CommandSink>,
    ) -> std::io::Result<HapticsListener> {
        let hub = hub.into();
        if !addr.ip().is_loopback() {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!(
                    "{addr}: haptics commands are taken on a loopback address only (127.0.0.1 or [::1])"
                ),
            ));
        }
        let sock = UdpSocket::bind(addr)?;
        sock.set_read_timeout(Some(Duration::from_millis(50)))?;
        let addr = sock.local_addr()?;
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        let thread = std::thread::Builder::new()
            .name(format!("haptics-{addr}"))
            .spawn(move || serve(&sock, wire, &hub, &flag))?;
        Ok(HapticsListener {
            addr,
            stop,
            thread: Some(thread),
        })
    }

    /// The bound address.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }
}

impl Drop for HapticsListener {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The budgets of the source addresses that sent datagrams without the
/// token: a token bucket each, in wall time (the listener's own pacing; the
/// glove's leases run in device time).
#[derive(Default)]
struct Budgets {
    by_source: HashMap<SocketAddr, (f64, Instant)>,
}

impl Budgets {
    /// Takes `cost` messages from `from`'s budget; false when it has not
    /// that many left.
    fn take(&mut self, from: SocketAddr, cost: f64, now: Instant) -> bool {
        let level = |(level, at): (f64, Instant)| {
            (level + now.saturating_duration_since(at).as_secs_f64() * SOURCE_RATE_HZ)
                .min(SOURCE_BURST)
        };
        if !self.by_source.contains_key(&from) && self.by_source.len() >= MAX_SOURCES {
            // A full budget is the same as a new one: forget those.
            self.by_source.retain(|_, b| level(*b) < SOURCE_BURST);
            if self.by_source.len() >= MAX_SOURCES {
                return false;
            }
        }
        let b = self.by_source.entry(from).or_insert((SOURCE_BURST, now));
        let have = level(*b);
        if have < cost {
            *b = (have, now);
            return false;
        }
        *b = (have - cost, now);
        true
    }
}

/// How many messages a datagram without the token costs its source: its
/// lines (JSON), or one per 64 bytes (OSC), at most a datagram's answers.
fn cost(wire: Wire, bytes: &[u8]) -> usize {
    let n = match wire {
        Wire::JsonLines => {
            let newlines = bytes.iter().filter(|&&b| b == b'\n').count();
            newlines + usize::from(bytes.last().is_some_and(|&b| b != b'\n'))
        }
        Wire::Osc => bytes.len().div_ceil(64),
    };
    n.clamp(1, MAX_LINES_PER_DATAGRAM + 1)
}

fn serve(sock: &UdpSocket, wire: Wire, hub: &CommandSink, stop: &AtomicBool) {
    // One byte more than the largest message: a datagram that fills it is too large.
    let mut buf = vec![0u8; MAX_MESSAGE_BYTES * MAX_LINES_PER_DATAGRAM + 1];
    let mut reply = String::with_capacity(256);
    let mut budgets = Budgets::default();
    let mut kept: Vec<(SocketAddr, Vec<u8>)> = Vec::new();
    while !stop.load(Ordering::Relaxed) {
        let Ok(first) = sock.recv_from(&mut buf) else {
            continue; // timeout (checks stop) or a transient error
        };
        // Take what is waiting without blocking: the traffic that may carry
        // the token is handled as it comes, the rest after the batch.
        let nonblocking = sock.set_nonblocking(true).is_ok();
        let mut got = Some(first);
        let mut dropped = 0u64;
        let mut kept_bytes = 0;
        for _ in 0..MAX_BATCH {
            let Some((n, from)) = got.take() else { break };
            let bytes = &buf[..n];
            if hub.may_carry_token(bytes) {
                handle(sock, wire, hub, bytes, n == buf.len(), from, &mut reply);
            } else {
                let c = cost(wire, bytes);
                let room = kept.len() < MAX_KEPT && kept_bytes + n <= MAX_KEPT_BYTES;
                if room && budgets.take(from, c as f64, Instant::now()) {
                    kept_bytes += n;
                    kept.push((from, bytes.to_vec()));
                } else {
                    dropped += c as u64;
                }
            }
            if !nonblocking {
                break;
            }
            got = sock.recv_from(&mut buf).ok();
        }
        if nonblocking {
            let _ = sock.set_nonblocking(false);
        }
        if let Some((n, from)) = got {
            // The batch was full: the datagram taken last is handled like the rest.
            let bytes = &buf[..n];
            if hub.may_carry_token(bytes) {
                handle(sock, wire, hub, bytes, n == buf.len(), from, &mut reply);
            } else {
                dropped += cost(wire, bytes) as u64;
            }
        }
        if dropped > 0 {
            hub.note_dropped(dropped);
        }
        for (from, bytes) in kept.drain(..) {
            let full = bytes.len() == buf.len();
            handle(sock, wire, hub, &bytes, full, from, &mut reply);
        }
    }
}

/// Handles one datagram from `from` and sends its answers back.
fn handle(
    sock: &UdpSocket,
    wire: Wire,
    hub: &CommandSink,
    bytes: &[u8],
    full: bool,
    from: SocketAddr,
    reply: &mut String,
) {
    let key = format!("udp {from}");
    reply.clear();
    let answer = |a: Ack, reply: &mut String| {
        reply.push_str(&a.to_json());
        reply.push('\n');
    };
    match wire {
        Wire::JsonLines if full => answer(
            Ack::refused(Refusal::new(Code::TooLarge, "datagram too large"), None),
            reply,
        ),
        Wire::JsonLines => {
            let mut lines = bytes
                .split(|&b| b == b'\n')
                .filter(|l| !l.iter().all(u8::is_ascii_whitespace));
            for line in lines.by_ref().take(MAX_LINES_PER_DATAGRAM) {
                answer(hub.handle(&key, line), reply);
            }
            if lines.next().is_some() {
                answer(
                    Ack::refused(
                        Refusal::new(
                            Code::TooLarge,
                            format!(
                                "more than {MAX_LINES_PER_DATAGRAM} lines in one datagram: the rest ignored"
                            ),
                        ),
                        None,
                    ),
                    reply,
                );
            }
        }
        Wire::Osc => {
            for a in hub.handle_osc(&key, bytes) {
                answer(a, reply);
            }
        }
    }
    // Best effort: a client that does not read its answers loses them.
    if !reply.is_empty() {
        let _ = sock.send_to(reply.as_bytes(), from);
    }
}
