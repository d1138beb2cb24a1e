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
//! The Stop latch, the dashboard's pause, a stale stream and a vent inhibit
//! every client (its leases dropped, its commands refused saying why); the
//! glove's own watchdog vents whatever the host does.

use crate::haptics_osc::decode_osc;
use exoglove_force::{ForceLoop, JointOverride, Scene, SceneObject};
use exoglove_glove::HandModel;
use exoglove_haptics::{Ack, Code, Haptics, JointInfo, MAX_MESSAGE_BYTES, Refusal};
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Duration;

/// Most JSON lines one UDP datagram may carry; the rest are refused.
pub const MAX_LINES_PER_DATAGRAM: usize = 64;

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

fn serve(sock: &UdpSocket, wire: Wire, hub: &CommandSink, stop: &AtomicBool) {
    // One byte more than the largest message: a datagram that fills it is too large.
    let mut buf = vec![0u8; MAX_MESSAGE_BYTES * MAX_LINES_PER_DATAGRAM + 1];
    let mut reply = String::with_capacity(256);
    while !stop.load(Ordering::Relaxed) {
        let (n, from) = match sock.recv_from(&mut buf) {
            Ok(x) => x,
            Err(_) => continue, // timeout (checks stop) or a transient error
        };
        let key = format!("udp {from}");
        reply.clear();
        let answer = |a: Ack, reply: &mut String| {
            reply.push_str(&a.to_json());
            reply.push('\n');
        };
        match wire {
            Wire::JsonLines if n == buf.len() => answer(
                Ack::refused(Refusal::new(Code::TooLarge, "datagram too large"), None),
                &mut reply,
            ),
            Wire::JsonLines => {
                let mut lines = buf[..n]
                    .split(|&b| b == b'\n')
                    .filter(|l| !l.iter().all(u8::is_ascii_whitespace));
                for line in lines.by_ref().take(MAX_LINES_PER_DATAGRAM) {
                    answer(hub.handle(&key, line), &mut reply);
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
                        &mut reply,
                    );
                }
            }
            Wire::Osc => {
                for a in hub.handle_osc(&key, &buf[..n]) {
                    answer(a, &mut reply);
                }
            }
        }
        // Best effort: a client that does not read its answers loses them.
        if !reply.is_empty() {
            let _ = sock.send_to(reply.as_bytes(), from);
        }
    }
}
