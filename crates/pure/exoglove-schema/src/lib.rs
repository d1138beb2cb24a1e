//! # exoglove-schema
//!
//! The live stream's messages, as every client sees them (WebSocket JSON,
//! JSON lines over UDP, the CSV columns, the OSC values), and their JSON
//! forms. Units are in every key; times are nanoseconds since the Unix epoch
//! (`_ns`) or device microseconds (`_us`); angles are radians on the wire
//! (`_rad`).
//!
//! Each message has a `"type"` tag: `hello` (on connection, on every change,
//! and on the datagram streams about once a second), `sample` (every frame),
//! `status` (about once a second). In a two-glove run every message also
//! names its hand ([`hand`]: `"hand":"left"` first, joint names
//! `left.index.pip`).
//!
//! * [`skeleton`]: the OpenXR hand skeleton's wire forms (`--skeleton openxr`).
//! * [`convert`]: one device sample frame (raw counts) into a [`SampleMsg`]
//!   through the glove's [`HandModel`](exoglove_glove::HandModel).
//! * [`hand`]: a message of one glove of two (its `hand`, its names).
//! * [`json`]: checks of outside JSON a typed parse does not make
//!   ([`json::reject_duplicate_keys`]: no object names a key twice).
//!
//! **Pure: no I/O, no clock.** Messages are built from values (the caller
//! passes the capture and publish times) and serialised to strings; sending
//! them is the publishers' job (`exoglove-publish`).

pub mod convert;
pub mod hand;
pub mod json;
pub mod skeleton;

pub use convert::SampleConverter;
pub use exoglove_core::Hand;
pub use hand::HandedMessage;
pub use skeleton::{SkeletonJointMsg, SkeletonMsg};

use exoglove_core::{Finger, HandPhalanges, JointName, PhalanxRule};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Current schema version, in `hello`.
pub const SCHEMA_VERSION: u32 = 1;

/// One joint's live value.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointValue {
    /// Flexion angle, radians (meaningful when `ok`).
    pub theta_rad: f64,
    /// Link angle from the sensor, radians.
    pub alpha_rad: f64,
    /// False when the reading is invalid (sensor fault, out of the linkage's reach).
    pub ok: bool,
}

/// One published sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleMsg {
    /// Device sequence number. It restarts when the device does, so it is
    /// unique only within one [`session`](Self::session).
    pub seq: u32,
    /// Device session: 1 for the run's first connection to the glove, one
    /// more on every reconnect. `(session, seq)` names a sample uniquely
    /// within a run. 0 in messages from before sessions were counted.
    #[serde(default)]
    pub session: u32,
    /// Device timestamp, microseconds since the device started.
    pub device_time_us: u64,
    /// When the host received the frame's last byte, ns since the Unix epoch.
    pub capture_ns: u64,
    /// When the host published the sample, ns since the Unix epoch.
    pub publish_ns: u64,
    /// Joint values by name (`index.pip`), in name order.
    pub joints: BTreeMap<String, JointValue>,
    /// Force-sensor readings, newtons, by channel.
    pub forces_n: Vec<f64>,
    /// Force-feedback state, when force feedback runs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force: Option<ForceMsg>,
}

/// Force-feedback state of one sample (`exoglove run --force-feedback`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ForceMsg {
    /// `active`, `disabled`, `stale` or `vented`.
    pub mode: String,
    /// Per joint (description order): `finger.joint`.
    pub joints: Vec<String>,
    /// Per joint: the force set-point after limits and slew, N.
    pub setpoint_n: Vec<f64>,
    /// Per joint: the measured tendon force, N.
    pub measured_n: Vec<f64>,
    /// Per joint: the pressure commanded to its muscle, kPa.
    pub pressure_kpa: Vec<f64>,
    /// Per joint: whether its brake chamber is engaged.
    pub braked: Vec<bool>,
    /// Objects in contact, by name.
    pub contacts: Vec<String>,
    /// Per joint: who commands it: `idle`, `scene`, `client` (an
    /// application, through the haptics commands), `vented` or `stale`.
    #[serde(default)]
    pub joint_mode: Vec<String>,
    /// The application holding the glove's haptics (`name (address)`), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub holder: Option<String>,
}

/// Static description of one joint for drawing the hand and the linkage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointInfo {
    /// `finger.joint`.
    pub name: String,
    /// Link length, mm.
    pub l1_mm: f64,
    /// h1..h4 in use, mm.
    pub h_mm: [f64; 4],
    /// True when h comes from a calibration, false for nominal values.
    pub calibrated: bool,
    /// E_max of that calibration, degrees (display value), if calibrated.
    pub e_max_deg: Option<f64>,
}

/// Sent once when a client connects, and again when the calibration changes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HelloMsg {
    /// [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// exoglove's version.
    pub software_version: String,
    /// Device id as reported by the handshake (hex), if connected.
    pub device_id: Option<String>,
    /// Device firmware `major.minor.patch`, if connected.
    pub firmware: Option<String>,
    /// The joints, in description order.
    pub joints: Vec<JointInfo>,
    /// Phalanx lengths by finger and phalanx (`{"index": {"mp": 42.9, ...}}`), mm.
    pub phalanx_mm: PhalanxMmJson,
    /// Which hand the glove is for (the glove description's `handedness`);
    /// absent in recordings made before it was sent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub handedness: Option<Hand>,
}

/// Phalanx lengths as JSON writes them: by finger name, then by the name of
/// the joint whose phalanx it is (`{"index": {"dip": 16.7, "mp": 42.9,
/// "pip": 24.2}}`), mm. Built from the typed [`HandPhalanges`] by
/// [`phalanx_mm_json`] only.
pub type PhalanxMmJson = BTreeMap<String, BTreeMap<String, f64>>;

/// The JSON shape of a hand's phalanx lengths (the `phalanx_mm` of `hello`
/// and of a calibration profile): the one conversion from the typed map.
pub fn phalanx_mm_json(hand: &HandPhalanges) -> PhalanxMmJson {
    hand.iter()
        .map(|(finger, lengths)| {
            let by_kind = lengths
                .by_kind_mm()
                .map(|(kind, mm)| (kind.as_str().to_owned(), mm))
                .collect();
            (finger.as_str().to_owned(), by_kind)
        })
        .collect()
}

/// Phalanx lengths by `rule` from the h1..h4 of `joints`, finger by finger:
/// a finger whose joints are not named `finger.joint`, that lacks a PIP or
/// a DIP joint, or whose lengths come out invalid (not finite and positive)
/// is left out, so that a client draws its default lengths for it.
pub fn hand_phalanges(joints: &[JointInfo], rule: &PhalanxRule) -> HandPhalanges {
    let named: Vec<(JointName, &[f64; 4])> = joints
        .iter()
        .filter_map(|j| Some((JointName::parse(&j.name)?, &j.h_mm)))
        .collect();
    Finger::ALL
        .into_iter()
        .filter_map(|finger| {
            let of_finger = named.iter().filter(|(n, _)| n.finger == finger).copied();
            let mut hand = rule.hand_mm(of_finger).ok()?;
            hand.remove(&finger).map(|l| (finger, l))
        })
        .collect()
}

impl HelloMsg {
    /// The `hello` of a glove whose joints are `joints` (description order),
    /// with the phalanx lengths of [`PhalanxRule::PAPER`] on their h1..h4
    /// ([`hand_phalanges`]): what the live pipeline, a replay without a
    /// sidecar and the dashboard's synthetic example all send.
    pub fn new(
        software_version: String,
        device_id: Option<String>,
        firmware: Option<String>,
        joints: Vec<JointInfo>,
    ) -> HelloMsg {
        let phalanx_mm = phalanx_mm_json(&hand_phalanges(&joints, &PhalanxRule::PAPER));
        HelloMsg {
            schema_version: SCHEMA_VERSION,
            software_version,
            device_id,
            firmware,
            joints,
            phalanx_mm,
            handedness: None,
        }
    }

    /// This `hello` saying the glove is for `hand`.
    pub fn with_handedness(mut self, hand: Hand) -> HelloMsg {
        self.handedness = Some(hand);
        self
    }
}

/// Pipeline health, about once a second.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StatusMsg {
    /// Whether the device link is up.
    pub connected: bool,
    /// Frames per second over the last interval.
    pub rate_hz: f64,
    /// Frames lost (sequence gaps) since start.
    pub drops: u64,
    /// Frames that failed their integrity check since start.
    pub corrupt_frames: u64,
    /// Capture-to-publish latency percentiles over the last interval, microseconds.
    pub latency_p50_us: f64,
    /// 99th percentile.
    pub latency_p99_us: f64,
    /// Maximum.
    pub latency_max_us: f64,
    /// Reconnections since start.
    pub reconnects: u64,
    /// A human-readable note (e.g. "device gone, retrying in 1.0 s").
    pub note: Option<String>,
    /// True while a Stop is latched (the glove's `STOP_LATCHED`, or a Stop
    /// this host sent): no force is commanded until a user re-arms (the
    /// dashboard's re-arm, or a restart of `exoglove run`).
    #[serde(default)]
    pub stop_latched: bool,
    /// Watchdog trips the glove reported since start (rising edges of its
    /// `WATCHDOG_TRIPPED` flag in the samples).
    #[serde(default)]
    pub watchdog_trips: u64,
    /// The device session of the samples ([`SampleMsg::session`]); 0 before
    /// the first connection.
    #[serde(default)]
    pub session: u32,
    /// Applications' haptics commands since the run started, with force
    /// feedback on (absent without).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub haptics: Option<HapticsCounts>,
}

/// What became of applications' haptics commands (`status.haptics`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct HapticsCounts {
    /// Messages accepted.
    pub accepted: u64,
    /// Messages refused, with an answer naming why.
    pub refused: u64,
    /// Of those, refused for a missing or wrong token.
    pub refused_bad_token: u64,
    /// Messages without the token dropped unanswered, over their source's
    /// budget (a flood that does not cost the holder its commands).
    pub dropped_unauthenticated: u64,
}

/// Any message, tagged by `"type"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum Message {
    /// See [`HelloMsg`].
    Hello(HelloMsg),
    /// See [`SampleMsg`].
    Sample(SampleMsg),
    /// See [`StatusMsg`].
    Status(StatusMsg),
}

impl Message {
    /// One line of JSON.
    pub fn to_json(&self) -> String {
        // Serialising these plain structs cannot fail (no maps with non-string keys).
        serde_json::to_string(self).unwrap_or_default()
    }
}

/// Borrowed form of [`Message`], so that a message serialises without a clone.
#[derive(Serialize)]
#[serde(tag = "type", rename_all = "lowercase")]
enum MessageRef<'a> {
    Hello(&'a HelloMsg),
    Sample(&'a SampleMsg),
    Status(&'a StatusMsg),
}

impl MessageRef<'_> {
    fn to_json(&self) -> String {
        // As for `Message::to_json`: these plain structs always serialise.
        serde_json::to_string(self).unwrap_or_default()
    }
}

/// `hello` as pretty-printed tagged JSON (the recording's sidecar).
pub fn hello_json_pretty(hello: &HelloMsg) -> String {
    // As for `Message::to_json`: these plain structs always serialise.
    serde_json::to_string_pretty(&MessageRef::Hello(hello)).unwrap_or_default()
}

/// `sample` as one line of tagged JSON (`{"type":"sample",...}`), the form
/// `exoglove_publish::Publisher::publish` receives.
pub fn sample_json(sample: &SampleMsg) -> String {
    MessageRef::Sample(sample).to_json()
}

/// `hello` as one line of tagged JSON (`{"type":"hello",...}`).
pub fn hello_json(hello: &HelloMsg) -> String {
    MessageRef::Hello(hello).to_json()
}

/// `status` as one line of tagged JSON (`{"type":"status",...}`).
pub fn status_json(status: &StatusMsg) -> String {
    MessageRef::Status(status).to_json()
}

/// When a finger counts as held still, as the dashboard's calibration wizard
/// applies it to the live stream (`GET /api/info`, `stillness`): every
/// joint's link angle alpha has a standard deviation below `sd_max_deg` over
/// the last `window_ms` of samples (the samples span the whole window), and
/// at least `min_settle_ms` have passed since the finger was placed. The
/// definition and its values are guided calibration's
/// (`exoglove_live::guided::Stillness`); this is their wire form.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StillnessMsg {
    /// Length of the window, milliseconds.
    pub window_ms: f64,
    /// Largest standard deviation of alpha over the window, degrees.
    pub sd_max_deg: f64,
    /// Shortest time from the placement to a capture, milliseconds.
    pub min_settle_ms: f64,
}
