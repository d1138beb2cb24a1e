//! The haptics state: who holds the glove, what each joint was asked, and
//! until when (leases), evaluated against a time the caller passes in.
//!
//! **Time.** [`Haptics::set_time`] takes the glove's device time of the
//! latest sample (microseconds); a command's lease runs from that time, and a
//! lease is over once a later sample's device time reaches its end. A clock
//! that goes back (a reconnected glove) ends every lease and the claim.
//!
//! **Ownership.** One client at a time controls the glove: it sends `claim`
//! first; every other client's commands (and claim) are refused naming the
//! holder. The claim lives as long as the holder's leases: each accepted
//! command extends it to at least `now + ttl`; once it lapses (the client
//! crashed or went quiet), or on `release`, or when the client's connection
//! closes ([`Haptics::disconnect`]), every joint and object of that client
//! returns to idle at once. A command refused only because the host
//! inhibits clients (below) still keeps the holder's claim alive.
//!
//! **Overrides keep the claim.** While [`Haptics::inhibit`] holds a reason
//! the claim does not lapse (the host may stop giving samples, as during a
//! latched Stop); once it is lifted, the claim runs for at least the
//! holder's latest lease (`ttl_ms`) from the first [`Haptics::set_time`]
//! after, so the holder's next renewal is accepted. Its leases were dropped
//! when the override began: nothing moves until it commands again.
//!
//! **Safety.** Nothing here can exceed a limit: a force above the joint's
//! limit is refused (not clipped), and whatever is accepted still passes the
//! force loop's limits, slew and headroom. While [`Haptics::inhibit`] holds a
//! reason (force feedback off, paused, a Stop latched, a stale stream, a
//! vent) every lease is dropped and every control command is refused with it.

use crate::command::{Command, Message, Target, clip, decode};
use crate::refusal::{Ack, Code, Refusal};
use exoglove_core::{Angle, JointName};
use exoglove_force::{ClientForce, JointOverride, SceneObject};

/// Most objects one client may add.
pub const MAX_CLIENT_OBJECTS: usize = 32;
/// Commands per second the holder may send on average (a burst of
/// [`RATE_BURST`] more is allowed); the excess is refused.
pub const MAX_RATE_HZ: f64 = 20_000.0;
/// Burst allowance of the rate limit, commands.
pub const RATE_BURST: f64 = 200.0;

/// A joint the application may command, with its limits.
#[derive(Debug, Clone, PartialEq)]
pub struct JointInfo {
    /// The joint.
    pub name: JointName,
    /// Its force limit (the force loop's, after every setting), N.
    pub max_force_n: f64,
    /// The largest torque a command may ask, N mm.
    pub max_torque_nmm: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Leased<T> {
    value: T,
    expires_us: u64,
}

impl<T: Copy> Leased<T> {
    fn live(slot: &mut Option<Leased<T>>, now_us: u64) -> Option<T> {
        match slot {
            Some(l) if now_us < l.expires_us => Some(l.value),
            Some(_) => {
                *slot = None;
                None
            }
            None => None,
        }
    }
}

#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Slot {
    force: Option<Leased<ClientForce>>,
    brake: Option<Leased<bool>>,
    curl: Option<Leased<Angle>>,
}

/// The controlling client.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Holder {
    /// The transport's identity of the client (`udp 127.0.0.1:5000`, `ws #3`).
    pub key: String,
    /// The name it claimed with.
    pub name: String,
    /// When the claim lapses, device time, microseconds.
    pub expires_us: u64,
}

impl Holder {
    /// `name (key)`, as refusals and the dashboard show it.
    pub fn describe(&self) -> String {
        format!("{} ({})", self.name, self.key)
    }
}

/// The haptics state of one glove. See the module docs.
#[derive(Debug, Clone)]
pub struct Haptics {
    joints: Vec<JointInfo>,
    slots: Vec<Slot>,
    overrides: Vec<JointOverride>,
    token: Option<String>,
    holder: Option<Holder>,
    now_us: u64,
    /// A first [`Haptics::set_time`] came (until then nothing is accepted).
    started: bool,
    inhibit: Option<&'static str>,
    objects: Vec<Leased<()>>,
    object_list: Vec<SceneObject>,
    objects_version: u64,
    scene_names: Vec<String>,
    bucket: f64,
    bucket_at_us: u64,
    /// The lease of the holder's latest command, microseconds.
    holder_ttl_us: u64,
    /// An override was lifted and no sample has come since.
    resumed: bool,
    /// Messages accepted.
    pub accepted: u64,
    /// Messages refused.
    pub refused: u64,
    /// Messages refused for a missing or wrong token (counted in `refused` too).
    pub refused_bad_token: u64,
    /// Messages without the token a transport dropped unanswered (over
    /// their source's budget), as the transport reports them
    /// ([`Haptics::note_dropped`]).
    pub dropped_unauthenticated: u64,
}

/// The message counters of one glove's haptics, as a status reports them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Counters {
    /// Messages accepted.
    pub accepted: u64,
    /// Messages refused (every code).
    pub refused: u64,
    /// Of those, refused for a missing or wrong token.
    pub refused_bad_token: u64,
    /// Messages without the token dropped unanswered over their source's budget.
    pub dropped_unauthenticated: u64,
}

impl Haptics {
    /// The state for `joints` (in the force loop's order), accepting only
    /// messages that carry `token` (`None`: no token needed, for tests and
    /// in-process use).
    pub fn new(joints: Vec<JointInfo>, token: Option<String>) -> Haptics {
        let n = joints.len();
        Haptics {
            joints,
            slots: vec![Slot::default(); n],
            overrides: vec![JointOverride::default(); n],
            token,
            holder: None,
            now_us: 0,
            started: false,
            inhibit: None,
            objects: Vec::new(),
            object_list: Vec::new(),
            objects_version: 0,
            scene_names: Vec::new(),
            bucket: RATE_BURST,
            bucket_at_us: 0,
            holder_ttl_us: 0,
            resumed: false,
            accepted: 0,
            refused: 0,
            refused_bad_token: 0,
            dropped_unauthenticated: 0,
        }
    }

    /// Names of the scene file's objects: a client may not add one of the same name.
    pub fn with_scene_names(mut self, names: Vec<String>) -> Haptics {
        self.scene_names = names;
        self
    }

    /// The joints, in order.
    pub fn joints(&self) -> &[JointInfo] {
        &self.joints
    }

    /// The current time (device time of the latest sample), microseconds.
    pub fn now_us(&self) -> u64 {
        self.now_us
    }

    /// The controlling client, if any (and its claim has not lapsed).
    pub fn holder(&self) -> Option<&Holder> {
        self.holder.as_ref()
    }

    /// Why commands are refused now, if they are.
    pub fn inhibited(&self) -> Option<&'static str> {
        self.inhibit
    }

    /// The message counters.
    pub fn counters(&self) -> Counters {
        Counters {
            accepted: self.accepted,
            refused: self.refused,
            refused_bad_token: self.refused_bad_token,
            dropped_unauthenticated: self.dropped_unauthenticated,
        }
    }

    /// A transport dropped `n` messages without the token unanswered.
    pub fn note_dropped(&mut self, n: u64) {
        self.dropped_unauthenticated = self.dropped_unauthenticated.saturating_add(n);
    }

    /// False when `bytes` cannot carry the run's token: its text does not
    /// occur in them (as JSON and OSC carry it, unescaped). A cheap test
    /// before any decoding, for a transport to put traffic that may be
    /// authentic first; true when no token is needed.
    pub fn may_carry_token(&self, bytes: &[u8]) -> bool {
        match &self.token {
            None => true,
            Some(t) => contains(bytes, t.as_bytes()),
        }
    }

    /// Advances to `now_us` (device time) and ends every lease that is over.
    /// While inhibited the claim does not lapse; at the first call after
    /// the override is lifted it runs for at least the holder's latest lease.
    pub fn set_time(&mut self, now_us: u64) {
        if now_us < self.now_us {
            // A new device clock: nothing from before carries over.
            self.drop_holder();
        }
        self.now_us = now_us;
        self.started = true;
        if self.inhibit.is_none() {
            if std::mem::take(&mut self.resumed)
                && let Some(h) = &mut self.holder
            {
                h.expires_us = h.expires_us.max(now_us.saturating_add(self.holder_ttl_us));
            }
            if self.holder.as_ref().is_some_and(|h| now_us >= h.expires_us) {
                self.drop_holder();
            }
        }
        for (slot, ov) in self.slots.iter_mut().zip(&mut self.overrides) {
            *ov = JointOverride {
                force: Leased::live(&mut slot.force, now_us),
                brake: Leased::live(&mut slot.brake, now_us),
                curl_limit: Leased::live(&mut slot.curl, now_us),
            };
        }
        let before = self.objects.len();
        let mut i = 0;
        while i < self.objects.len() {
            if now_us >= self.objects[i].expires_us {
                self.objects.remove(i);
                self.object_list.remove(i);
            } else {
                i += 1;
            }
        }
        if self.objects.len() != before {
            self.objects_version += 1;
        }
    }

    /// What the application asks of each joint now (one per joint, in
    /// order), for [`exoglove_force::ForceLoop::step_with`]. Call
    /// [`Haptics::set_time`] first.
    pub fn overrides(&self) -> &[JointOverride] {
        &self.overrides
    }

    /// The objects the application added, and a number that changes
    /// whenever they do.
    pub fn objects(&self) -> (u64, &[SceneObject]) {
        (self.objects_version, &self.object_list)
    }

    /// Refuses every control command with `why` and drops every lease
    /// (`Some`), or accepts commands again (`None`). The claim stays.
    pub fn inhibit(&mut self, why: Option<&'static str>) {
        if why.is_some() {
            self.clear_leases();
        } else if self.inhibit.is_some() {
            self.resumed = true;
        }
        self.inhibit = why;
    }

    /// The client `key` is gone (its connection closed): its claim ends.
    pub fn disconnect(&mut self, key: &str) {
        if self.holder.as_ref().is_some_and(|h| h.key == key) {
            self.drop_holder();
        }
    }

    fn clear_leases(&mut self) {
        self.slots.iter_mut().for_each(|s| *s = Slot::default());
        self.overrides
            .iter_mut()
            .for_each(|o| *o = JointOverride::default());
        if !self.objects.is_empty() {
            self.objects.clear();
            self.object_list.clear();
            self.objects_version += 1;
        }
    }

    fn drop_holder(&mut self) {
        self.holder = None;
        self.clear_leases();
    }

    /// Decodes and applies one message from client `key`.
    pub fn handle(&mut self, key: &str, bytes: &[u8]) -> Ack {
        match decode(bytes) {
            Ok(m) => self.apply(key, m),
            Err(r) => {
                self.refused += 1;
                Ack::refused(r, None)
            }
        }
    }

    /// Applies one decoded message from client `key`: changes the state and
    /// answers accepted, or changes nothing and answers refused.
    pub fn apply(&mut self, key: &str, m: Message) -> Ack {
        let op = m.command.op();
        let id = m.id;
        match self.apply_inner(key, m) {
            Ok(mut ack) => {
                self.accepted += 1;
                ack.ack = id;
                ack
            }
            Err(r) => {
                self.refused += 1;
                if r.code == Code::BadToken {
                    self.refused_bad_token += 1;
                }
                let held = r.code == Code::Held;
                let mut ack = Ack::refused(r.with_id(id), Some(op));
                if held {
                    ack.holder = self.holder.as_ref().map(Holder::describe);
                }
                ack
            }
        }
    }

    fn check_token(&self, m: &Message) -> Result<(), Refusal> {
        let Some(want) = &self.token else {
            return Ok(());
        };
        match &m.token {
            Some(t) if same(t.as_bytes(), want.as_bytes()) => Ok(()),
            Some(_) => Err(Refusal::new(
                Code::BadToken,
                "wrong `token`: use the run's token (printed by exoglove run and in its run file)",
            )),
            None => Err(Refusal::new(
                Code::BadToken,
                "missing `token`: every command carries the run's token (printed by exoglove run and in its run file)",
            )),
        }
    }

    fn apply_inner(&mut self, key: &str, m: Message) -> Result<Ack, Refusal> {
        self.check_token(&m)?;
        if !self.started {
            return Err(Refusal::new(
                Code::Inhibited,
                "no sample from the glove yet: leases run in its device time",
            ));
        }
        let expires_us = self.now_us.saturating_add(m.ttl_us);
        let mine = self.holder.as_ref().is_some_and(|h| h.key == key);
        match &m.command {
            Command::Claim { client } => {
                if let Some(h) = &self.holder
                    && h.key != key
                {
                    return Err(Refusal::new(
                        Code::Held,
                        format!("the glove is held by {}", h.describe()),
                    ));
                }
                let h = Holder {
                    key: clip(key),
                    name: client.clone(),
                    expires_us: self
                        .holder
                        .as_ref()
                        .map_or(expires_us, |h| h.expires_us.max(expires_us)),
                };
                let mut ack = Ack::accepted(None, "claim");
                ack.holder = Some(h.describe());
                ack.expires_us = Some(h.expires_us);
                self.holder = Some(h);
                self.holder_ttl_us = m.ttl_us;
                return Ok(ack);
            }
            Command::Release => {
                if mine {
                    self.drop_holder();
                }
                return Ok(Ack::accepted(None, "release"));
            }
            _ => {}
        }
        if !mine {
            return Err(match &self.holder {
                Some(h) => {
                    Refusal::new(Code::Held, format!("the glove is held by {}", h.describe()))
                }
                None => Refusal::new(Code::NotHolder, "send `claim` first"),
            });
        }
        if let Some(why) = self.inhibit {
            // The holder is still there: its claim lives on through a pause,
            // a Stop or a trip (its commands do not).
            if let Some(h) = &mut self.holder {
                h.expires_us = h.expires_us.max(expires_us);
            }
            self.holder_ttl_us = m.ttl_us;
            return Err(Refusal::new(Code::Inhibited, why));
        }
        self.rate()?;
        let op = m.command.op();
        self.command(m.command, expires_us)?;
        if let Some(h) = &mut self.holder {
            h.expires_us = h.expires_us.max(expires_us);
        }
        self.holder_ttl_us = m.ttl_us;
        let mut ack = Ack::accepted(None, op);
        ack.expires_us = Some(expires_us);
        Ok(ack)
    }
}

impl Haptics {
    /// The holder's rate limit: a token bucket refilled in device time.
    fn rate(&mut self) -> Result<(), Refusal> {
        let dt_s = self.now_us.saturating_sub(self.bucket_at_us) as f64 * 1e-6;
        self.bucket_at_us = self.now_us;
        self.bucket = (self.bucket + dt_s * MAX_RATE_HZ).min(RATE_BURST);
        if self.bucket < 1.0 {
            return Err(Refusal::new(
                Code::RateLimited,
                format!("more than {MAX_RATE_HZ} commands per second"),
            ));
        }
        self.bucket -= 1.0;
        Ok(())
    }

    fn joint_index(&self, name: JointName) -> Result<usize, Refusal> {
        self.joints
            .iter()
            .position(|j| j.name == name)
            .ok_or_else(|| {
                Refusal::new(
                    Code::UnknownJoint,
                    format!("this glove has no joint {name}"),
                )
            })
    }

    fn command(&mut self, c: Command, expires_us: u64) -> Result<(), Refusal> {
        match c {
            Command::Force { joint, force_n } => {
                let i = self.joint_index(joint)?;
                let max = self.joints[i].max_force_n;
                if force_n > max {
                    return Err(Refusal::new(
                        Code::OutOfRange,
                        format!("force_n = {force_n} N exceeds {joint}'s limit of {max} N"),
                    ));
                }
                self.slots[i].force = Some(Leased {
                    value: ClientForce::Newtons(force_n),
                    expires_us,
                });
            }
            Command::Torque { joint, torque_nmm } => {
                let i = self.joint_index(joint)?;
                let max = self.joints[i].max_torque_nmm;
                if torque_nmm > max {
                    return Err(Refusal::new(
                        Code::OutOfRange,
                        format!(
                            "torque_nmm = {torque_nmm} N mm exceeds {joint}'s limit of {max:.0} N mm"
                        ),
                    ));
                }
                self.slots[i].force = Some(Leased {
                    value: ClientForce::TorqueNmm(torque_nmm),
                    expires_us,
                });
            }
            Command::Brake { joint, lock } => {
                let i = self.joint_index(joint)?;
                self.slots[i].brake = Some(Leased {
                    value: lock,
                    expires_us,
                });
            }
            Command::CurlLimit { target, max_theta } => {
                let idx: Vec<usize> = match target {
                    Target::Joint(j) => vec![self.joint_index(j)?],
                    Target::Finger(f) => {
                        let v: Vec<usize> = (0..self.joints.len())
                            .filter(|&i| self.joints[i].name.finger == f)
                            .collect();
                        if v.is_empty() {
                            return Err(Refusal::new(
                                Code::UnknownJoint,
                                format!("this glove has no joint on the {f} finger"),
                            ));
                        }
                        v
                    }
                };
                for i in idx {
                    self.slots[i].curl = Some(Leased {
                        value: max_theta,
                        expires_us,
                    });
                }
            }
            Command::SceneAdd { object } => {
                if self.scene_names.contains(&object.name) {
                    return Err(Refusal::new(
                        Code::BadField,
                        format!(
                            "the scene file has an object named {}: choose another name",
                            clip(&object.name)
                        ),
                    ));
                }
                let lease = Leased {
                    value: (),
                    expires_us,
                };
                match self.object_list.iter().position(|o| o.name == object.name) {
                    Some(i) => {
                        self.object_list[i] = object;
                        self.objects[i] = lease;
                    }
                    None => {
                        if self.object_list.len() >= MAX_CLIENT_OBJECTS {
                            return Err(Refusal::new(
                                Code::TooMany,
                                format!("at most {MAX_CLIENT_OBJECTS} objects per client"),
                            ));
                        }
                        self.object_list.push(object);
                        self.objects.push(lease);
                    }
                }
                self.objects_version += 1;
            }
            Command::SceneMove { name, center_mm } => {
                let i = self.object_index(&name)?;
                self.object_list[i].shape.set_center_mm(center_mm);
                self.objects[i].expires_us = expires_us;
                self.objects_version += 1;
            }
            Command::SceneRemove { name } => {
                let i = self.object_index(&name)?;
                self.object_list.remove(i);
                self.objects.remove(i);
                self.objects_version += 1;
            }
            Command::Claim { .. } | Command::Release => {}
        }
        // The new command is live at once (no need to wait for the next sample).
        let now = self.now_us;
        for (slot, ov) in self.slots.iter_mut().zip(&mut self.overrides) {
            *ov = JointOverride {
                force: Leased::live(&mut slot.force, now),
                brake: Leased::live(&mut slot.brake, now),
                curl_limit: Leased::live(&mut slot.curl, now),
            };
        }
        Ok(())
    }

    fn object_index(&self, name: &str) -> Result<usize, Refusal> {
        self.object_list
            .iter()
            .position(|o| o.name == name)
            .ok_or_else(|| {
                Refusal::new(
                    Code::UnknownObject,
                    format!("no object {} added by this client", clip(name)),
                )
            })
    }
}

/// Whether `needle` occurs in `hay` (a first-byte scan; the token is short).
fn contains(hay: &[u8], needle: &[u8]) -> bool {
    let Some((&first, rest)) = needle.split_first() else {
        return true;
    };
    let mut at = 0;
    while let Some(i) = hay[at..].iter().position(|&b| b == first) {
        let start = at + i + 1;
        if hay[start..].starts_with(rest) {
            return true;
        }
        at = start;
    }
    false
}

/// Compares without an early exit on the first differing byte.
fn same(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}
