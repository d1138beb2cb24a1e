//! The host's side of the Stop latch (protocol version 2): every path that
//! ends force does so, and the host cannot undo it by itself.
//!
//! * A `STOP_LATCHED` flag in the samples that this host did not cause (an
//!   `exoglove stop` from elsewhere, a button on the glove) latches the host
//!   too: no more Actuate, heartbeats only, the force loop vented, a
//!   [`SafetyEvent::ExternalStop`] for the console and `stop_latched` in
//!   the status.
//! * The host lifts its latch only through a [`SafetyHandle::rearm`] (the
//!   dashboard's re-arm, a user's action) or a restart of `exoglove run`.
//! * [`SafetyHandle::stop`] asks the pipeline, which owns the link, to send
//!   a Stop and waits for the glove's Ack.
//! * Rising edges of `WATCHDOG_TRIPPED` are counted and reported.
//!
//! [`SafetyState`] is the logic, free of I/O; the pipeline feeds it samples,
//! Acks and requests, and sends what it says.

use exoglove_protocol::{Ack, AckResult, FrameKind, Sample, StatusFlags};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// How long a [`SafetyHandle`] call waits for the pipeline's answer.
pub const REPLY_TIMEOUT: Duration = Duration::from_secs(5);
/// Sends of one Stop or Rearm before giving up on its Ack.
pub const MAX_SENDS: u32 = 3;
/// Wait for an Ack before sending again (3 sends: about 1 s in all).
pub const RESEND_AFTER: Duration = Duration::from_millis(350);

/// What a user asks of the glove's safety state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SafetyRequestKind {
    /// Vent everything and latch (send Stop).
    Stop,
    /// Lift the latch (send Rearm).
    Rearm,
}

impl SafetyRequestKind {
    fn name(self) -> &'static str {
        match self {
            SafetyRequestKind::Stop => "Stop",
            SafetyRequestKind::Rearm => "Rearm",
        }
    }
}

/// The answer to a request: `Ok` a line saying what the glove answered.
pub type SafetyReply = Result<String, String>;

/// One request with the channel its answer goes to.
#[derive(Debug)]
pub struct SafetyRequest {
    /// What is asked.
    pub kind: SafetyRequestKind,
    /// Where the answer goes (`None`: nobody waits, as for the start's Rearm).
    pub reply: Option<mpsc::Sender<SafetyReply>>,
}

/// Asks the pipeline (from any thread) to stop or re-arm the glove.
#[derive(Debug, Clone)]
pub struct SafetyHandle {
    tx: mpsc::Sender<SafetyRequest>,
}

/// The pipeline's end of the request channel.
#[derive(Debug)]
pub struct SafetyInbox {
    rx: mpsc::Receiver<SafetyRequest>,
}

/// A connected pair of handle and inbox.
pub fn safety_channel() -> (SafetyHandle, SafetyInbox) {
    let (tx, rx) = mpsc::channel();
    (SafetyHandle { tx }, SafetyInbox { rx })
}

impl SafetyHandle {
    /// Vents every muscle and releases every brake through the pipeline's
    /// link (a latched Stop), waiting for the glove's Ack.
    pub fn stop(&self) -> SafetyReply {
        self.request(SafetyRequestKind::Stop)
    }

    /// Lifts the Stop latch (sends Rearm), waiting for the glove's Ack.
    pub fn rearm(&self) -> SafetyReply {
        self.request(SafetyRequestKind::Rearm)
    }

    fn request(&self, kind: SafetyRequestKind) -> SafetyReply {
        let (tx, rx) = mpsc::channel();
        self.tx
            .send(SafetyRequest {
                kind,
                reply: Some(tx),
            })
            .map_err(|_| "the pipeline has ended".to_owned())?;
        rx.recv_timeout(REPLY_TIMEOUT).unwrap_or_else(|_| {
            Err(format!(
                "no answer from the pipeline within {} s",
                REPLY_TIMEOUT.as_secs()
            ))
        })
    }
}

impl SafetyInbox {
    /// The next waiting request, if any.
    pub fn try_next(&self) -> Option<SafetyRequest> {
        self.rx.try_recv().ok()
    }
}

/// Something the console and the status should report.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SafetyEvent {
    /// The glove reports `STOP_LATCHED` and this host did not send a Stop:
    /// the host stopped commanding until a user re-arms.
    ExternalStop {
        /// Device time of the first latched sample, us.
        device_time_us: u64,
    },
    /// This host sent a Stop (a user's request) and the glove acked it.
    Stopped,
    /// This host sent a Stop of its own accord (its exit, a lost link, a
    /// fault): it commands no force until a user re-arms.
    HostStop,
    /// The glove accepted a Rearm: force feedback may resume.
    Rearmed,
    /// A rising edge of `WATCHDOG_TRIPPED`: the glove vented on its own.
    WatchdogTrip {
        /// Device time of the sample, us.
        device_time_us: u64,
        /// Trips so far.
        total: u64,
    },
}

/// A Stop or Rearm sent and not yet acked.
#[derive(Debug)]
struct Pending {
    kind: SafetyRequestKind,
    seqs: Vec<u32>,
    last_sent: Instant,
    reply: Option<mpsc::Sender<SafetyReply>>,
}

/// `a` is `b` or after it, modulo 2^32.
fn seq_reached(a: u32, b: u32) -> bool {
    a.wrapping_sub(b) < 1 << 31
}

/// The latch logic. Feed it every sample ([`SafetyState::on_sample`]),
/// every Ack ([`SafetyState::on_ack`]) and every request; it says which
/// commands to send ([`SafetyState::take_sends`]) and whether Actuate may
/// go out ([`SafetyState::latched`]).
#[derive(Debug, Default)]
pub struct SafetyState {
    latched: bool,
    /// A Rearm sent whose effect the samples may not show yet.
    rearm_seq: Option<u32>,
    watchdog_flag: bool,
    watchdog_trips: u64,
    pending: Vec<Pending>,
    /// A session of this host ended with its Stop before this state began:
    /// the glove's latch, if the first samples show it, is this host's own.
    own_latch_expected: bool,
    /// Requests whose command is to go out now.
    to_send: Vec<SafetyRequestKind>,
    events: Vec<SafetyEvent>,
}

impl SafetyState {
    /// A fresh state: not latched.
    pub fn new() -> SafetyState {
        SafetyState::default()
    }

    /// True while no Actuate may be sent.
    pub fn latched(&self) -> bool {
        self.latched
    }

    /// Watchdog trips seen so far.
    pub fn watchdog_trips(&self) -> u64 {
        self.watchdog_trips
    }

    /// Events since the last call.
    pub fn take_events(&mut self) -> Vec<SafetyEvent> {
        std::mem::take(&mut self.events)
    }

    /// A user's request (or the start's Rearm, with no reply channel). A
    /// Stop latches the host at once, before the glove has even seen it, and
    /// cancels a Rearm still waiting for its Ack.
    pub fn request(&mut self, req: SafetyRequest) {
        if req.kind == SafetyRequestKind::Stop {
            self.latched = true;
            self.rearm_seq = None;
            let mut kept = Vec::new();
            for p in self.pending.drain(..) {
                if p.kind == SafetyRequestKind::Rearm {
                    if let Some(r) = &p.reply {
                        let _ = r.send(Err("superseded by a Stop: not re-armed".into()));
                    }
                } else {
                    kept.push(p);
                }
            }
            self.pending = kept;
            self.to_send.retain(|k| *k == SafetyRequestKind::Stop);
        }
        self.to_send.push(req.kind);
        self.pending.push(Pending {
            kind: req.kind,
            seqs: Vec::new(),
            last_sent: Instant::now(),
            reply: req.reply,
        });
    }

    /// The host sent a Stop of its own accord (an exit, set-points the wire
    /// cannot carry): it latches without a request.
    pub fn note_own_stop(&mut self) {
        if !self.latched {
            self.events.push(SafetyEvent::HostStop);
        }
        self.latched = true;
        self.rearm_seq = None;
    }

    /// An earlier session of this host (a startup calibration, a profile's
    /// check) ended with the Stop every session end sends: if the glove's
    /// first samples show `STOP_LATCHED`, that latch is this host's own, so
    /// it latches without reporting a Stop that "this host did not send".
    pub fn expect_own_latch(&mut self) {
        self.own_latch_expected = true;
    }

    /// The commands to send now, oldest first; give each one's sequence
    /// number back through [`SafetyState::sent`].
    pub fn take_sends(&mut self) -> Vec<SafetyRequestKind> {
        let now = Instant::now();
        let mut out = std::mem::take(&mut self.to_send);
        let mut kept = Vec::new();
        for mut p in self.pending.drain(..) {
            if p.seqs.is_empty() || now.duration_since(p.last_sent) < RESEND_AFTER {
                kept.push(p);
                continue;
            }
            if p.seqs.len() >= usize::try_from(MAX_SENDS).unwrap_or(usize::MAX) {
                if let Some(r) = p.reply.take() {
                    let _ = r.send(Err(format!(
                        "no Ack from the glove to {} after {} sends over {:.1} s",
                        p.kind.name(),
                        p.seqs.len(),
                        RESEND_AFTER.as_secs_f64() * f64::from(MAX_SENDS)
                    )));
                }
                continue;
            }
            // Stops and Rearms are idempotent: send again.
            p.last_sent = now;
            out.push(p.kind);
            kept.push(p);
        }
        self.pending = kept;
        out
    }

    /// `kind` went out with sequence number `seq`.
    pub fn sent(&mut self, kind: SafetyRequestKind, seq: u32) {
        if kind == SafetyRequestKind::Rearm {
            self.rearm_seq = Some(seq);
        }
        // The oldest pending request of this kind that is waiting for this send.
        if let Some(p) = self
            .pending
            .iter_mut()
            .filter(|p| p.kind == kind)
            .min_by_key(|p| p.seqs.len().min(1))
        {
            p.seqs.push(seq);
            p.last_sent = Instant::now();
        }
    }

    /// The link went away: the requests waiting for an Ack fail (a Stop
    /// leaves the host latched).
    pub fn disconnected(&mut self, why: &str) {
        for p in self.pending.drain(..) {
            if let Some(r) = p.reply {
                let _ = r.send(Err(format!(
                    "{} not confirmed: the glove is not connected ({why}){}",
                    p.kind.name(),
                    if p.kind == SafetyRequestKind::Stop {
                        "; this host commands no force until re-armed"
                    } else {
                        ""
                    }
                )));
            }
        }
        self.to_send.clear();
        self.rearm_seq = None;
    }

    /// An Ack from the glove.
    pub fn on_ack(&mut self, ack: &Ack) {
        let kind = match ack.command.kind() {
            FrameKind::Stop => SafetyRequestKind::Stop,
            FrameKind::Rearm => SafetyRequestKind::Rearm,
            _ => return,
        };
        let Some(i) = self
            .pending
            .iter()
            .position(|p| p.kind == kind && p.seqs.contains(&ack.seq))
        else {
            return; // not ours, or already answered
        };
        let p = self.pending.remove(i);
        let answer = if ack.result == AckResult::Accepted {
            match kind {
                SafetyRequestKind::Stop => {
                    self.events.push(SafetyEvent::Stopped);
                    Ok(
                        "glove acked Stop: muscles vented, brakes released; latched until re-armed"
                            .to_owned(),
                    )
                }
                SafetyRequestKind::Rearm => {
                    // Only a Rearm sent after every Stop lifts the latch: a
                    // later Stop request removed earlier Rearms from `pending`.
                    self.latched = false;
                    self.events.push(SafetyEvent::Rearmed);
                    Ok("glove acked Rearm: force feedback may resume".to_owned())
                }
            }
        } else {
            Err(format!(
                "glove answered {} with {:?}",
                kind.name(),
                ack.result
            ))
        };
        if let Some(r) = p.reply {
            let _ = r.send(answer);
        }
    }

    /// A sample from the glove.
    pub fn on_sample(&mut self, s: &Sample) {
        if let Some(rs) = self.rearm_seq
            && seq_reached(s.ack_seq, rs)
        {
            self.rearm_seq = None;
        }
        // While a Rearm is on its way, a latched flag is the old state.
        let latched = s.status.contains(StatusFlags::STOP_LATCHED);
        if self.rearm_seq.is_none() && latched && !self.latched {
            self.latched = true;
            if !self.own_latch_expected {
                self.events.push(SafetyEvent::ExternalStop {
                    device_time_us: s.device_time_us,
                });
            }
        }
        if self.rearm_seq.is_none() {
            // Only the first samples can show the earlier session's latch.
            self.own_latch_expected = false;
        }
        let wd = s.status.contains(StatusFlags::WATCHDOG_TRIPPED);
        if wd && !self.watchdog_flag {
            self.watchdog_trips += 1;
            self.events.push(SafetyEvent::WatchdogTrip {
                device_time_us: s.device_time_us,
                total: self.watchdog_trips,
            });
        }
        self.watchdog_flag = wd;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use exoglove_protocol::CommandKind;

    fn sample(ack_seq: u32, status: StatusFlags) -> Sample {
        Sample {
            ack_seq,
            status,
            ..Sample::default()
        }
    }

    fn ack(seq: u32, kind: FrameKind, result: AckResult) -> Ack {
        Ack {
            seq,
            command: CommandKind::new(kind).unwrap(),
            result,
        }
    }

    fn req(st: &mut SafetyState, kind: SafetyRequestKind) -> mpsc::Receiver<SafetyReply> {
        let (tx, rx) = mpsc::channel();
        st.request(SafetyRequest {
            kind,
            reply: Some(tx),
        });
        rx
    }

    #[test]
    fn the_latch_an_earlier_session_of_this_host_left_is_not_reported_as_foreign() {
        let mut st = SafetyState::new();
        st.expect_own_latch();
        st.on_sample(&sample(0, StatusFlags::STOP_LATCHED | StatusFlags::VENTED));
        assert!(st.latched(), "still latched: nothing may be commanded");
        assert!(st.take_events().is_empty());
        // Once the first samples are past, a new latch is someone else's.
        let mut st = SafetyState::new();
        st.expect_own_latch();
        st.on_sample(&sample(0, StatusFlags::STREAMING));
        st.on_sample(&sample(0, StatusFlags::STOP_LATCHED));
        assert!(matches!(
            st.take_events()[..],
            [SafetyEvent::ExternalStop { .. }]
        ));
    }

    #[test]
    fn an_external_latch_latches_the_host_until_an_acked_rearm() {
        let mut st = SafetyState::new();
        st.on_sample(&sample(3, StatusFlags::STREAMING));
        assert!(!st.latched());
        st.on_sample(&sample(3, StatusFlags::STOP_LATCHED | StatusFlags::VENTED));
        assert!(st.latched());
        assert!(matches!(
            st.take_events()[..],
            [SafetyEvent::ExternalStop { .. }]
        ));
        // The glove unlatching by itself (someone else's Rearm, a power
        // cycle) does not unlatch this host.
        st.on_sample(&sample(4, StatusFlags::STREAMING));
        assert!(st.latched());
        let rx = req(&mut st, SafetyRequestKind::Rearm);
        assert_eq!(st.take_sends(), vec![SafetyRequestKind::Rearm]);
        st.sent(SafetyRequestKind::Rearm, 10);
        // Samples sent before the glove saw the Rearm still show the latch.
        st.on_sample(&sample(9, StatusFlags::STOP_LATCHED));
        assert!(st.latched());
        st.on_ack(&ack(10, FrameKind::Rearm, AckResult::Accepted));
        assert!(!st.latched());
        assert!(rx.recv().unwrap().is_ok());
        st.on_sample(&sample(9, StatusFlags::STOP_LATCHED));
        assert!(!st.latched(), "a sample older than the Rearm");
        st.on_sample(&sample(10, StatusFlags::STREAMING));
        st.on_sample(&sample(11, StatusFlags::STOP_LATCHED));
        assert!(st.latched(), "a new latch after the Rearm");
    }

    #[test]
    fn a_stop_supersedes_a_rearm_waiting_for_its_ack() {
        let mut st = SafetyState::new();
        let rearm = req(&mut st, SafetyRequestKind::Rearm);
        assert_eq!(st.take_sends(), vec![SafetyRequestKind::Rearm]);
        st.sent(SafetyRequestKind::Rearm, 1);
        let stop = req(&mut st, SafetyRequestKind::Stop);
        assert!(st.latched());
        assert!(rearm.recv().unwrap().is_err());
        assert_eq!(st.take_sends(), vec![SafetyRequestKind::Stop]);
        st.sent(SafetyRequestKind::Stop, 2);
        // The Rearm's Ack arrives late: it changes nothing.
        st.on_ack(&ack(1, FrameKind::Rearm, AckResult::Accepted));
        assert!(st.latched());
        st.on_ack(&ack(2, FrameKind::Stop, AckResult::Accepted));
        assert!(st.latched());
        assert!(stop.recv().unwrap().is_ok());
    }

    #[test]
    fn watchdog_trips_count_rising_edges() {
        let mut st = SafetyState::new();
        for f in [false, true, true, false, true] {
            let flags = if f {
                StatusFlags::WATCHDOG_TRIPPED
            } else {
                StatusFlags::empty()
            };
            st.on_sample(&sample(0, flags));
        }
        assert_eq!(st.watchdog_trips(), 2);
    }

    #[test]
    fn an_unanswered_stop_fails_after_three_sends_and_stays_latched() {
        let mut st = SafetyState::new();
        let rx = req(&mut st, SafetyRequestKind::Stop);
        let mut seq = 0;
        let t = Instant::now();
        while rx.try_recv().is_err() && t.elapsed() < Duration::from_secs(5) {
            for k in st.take_sends() {
                seq += 1;
                st.sent(k, seq);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        assert_eq!(seq, 3);
        assert!(st.latched());
        // Acks for seqs never sent, for other kinds, refused ones: no effect.
        st.on_ack(&ack(99, FrameKind::Rearm, AckResult::Accepted));
        st.on_ack(&ack(1, FrameKind::Rearm, AckResult::Accepted));
        assert!(st.latched());
    }
}
