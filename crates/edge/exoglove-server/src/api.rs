//! The calibration wizard's API: the [`Control`] trait the pipeline
//! implements, and the JSON bodies of the `/api/` endpoints.
//!
//! | method and path | body | answer |
//! |---|---|---|
//! | `GET /api/info` | | [`Info`] |
//! | `POST /api/calibrate` | [`CalibrateRequest`] | [`CalibrateResponse`] |
//! | `POST /api/profile` | [`SaveProfileRequest`] | [`SaveProfileResponse`] |
//! | `POST /api/sim/place` | [`SimPlaceRequest`] | `{"ok": true}` |
//! | `POST /api/sim/release` | `{}` | `{"ok": true}` |
//! | `POST /api/force/pause` | [`ForcePauseRequest`] | `{"ok": true}` |
//! | `POST /api/stop` | | `{"ok": true, "detail": "..."}` |
//! | `POST /api/rearm` | `{}` (a JSON object) | `{"ok": true, "detail": "..."}` |
//!
//! In a two-glove run ([`crate::serve_hands`]) every `POST` that acts on a
//! glove names its hand in the query, `?hand=left` or `?hand=right`, and is
//! refused (400) without one, naming the hands; `POST /api/stop` without a
//! hand stops both. [`Info::hands`] lists the hands.
//!
//! Errors answer `400` (the request is malformed, checked here: bad JSON,
//! a body that names a key twice in one object, a value out of range), `413` (a
//! body over [`crate::request::MAX_BODY_BYTES`]), `422` (a list over its
//! cap, or the pipeline refused it: [`Control`]'s message), `429` (a
//! calibration is already running) or `403` (a foreign `Host` or `Origin`,
//! or a POST without the run's token: see [`crate::security`]), with
//! `{"error": "..."}`. Every POST needs `Content-Type: application/json`
//! and the header `X-Exoglove-Token`.

use exoglove_publish::StillnessMsg;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Set when the client of a request went away: work for it may stop (a
/// calibration stops at the next joint) and its result is dropped. Cheap to
/// clone; every clone sees the same flag.
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// A flag not set.
    pub fn new() -> Cancel {
        Cancel::default()
    }

    /// Sets the flag.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// True once [`Cancel::cancel`] was called on any clone.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// The message of a calibration stopped because its client went away.
pub const CANCELLED: &str = "calibrate: cancelled (the client went away)";

/// What the dashboard asks of the pipeline. Implemented by the live
/// pipeline; each call runs on a blocking thread of the server's runtime,
/// so it may take its time (a calibration solve), but it must be
/// thread-safe: calls can overlap with each other and with the pipeline.
pub trait Control: Send + Sync + 'static {
    /// Solves the calibration of the joints in `request` from the postures
    /// the wizard captured, and (for the pipeline) starts using it.
    /// `Err` is shown to the user as is.
    fn calibrate(&self, request: CalibrateRequest) -> Result<CalibrateResponse, String>;

    /// As [`Control::calibrate`], for a client that may go away: the server
    /// sets `cancel` when it does, and an implementation should then stop
    /// at the next joint, install nothing and return `Err` (the result is
    /// dropped). The server runs one calibration at a time, on a thread of
    /// its own at a lower priority than the stream.
    ///
    /// Default: checks `cancel` once, before [`Control::calibrate`].
    fn calibrate_cancellable(
        &self,
        request: CalibrateRequest,
        cancel: &Cancel,
    ) -> Result<CalibrateResponse, String> {
        if cancel.is_cancelled() {
            return Err(CANCELLED.into());
        }
        self.calibrate(request)
    }

    /// Saves the current calibration as the profile of `user`; returns the
    /// path written.
    fn save_profile(&self, user: &str) -> Result<String, String>;

    /// Simulated device only: the simulated user puts the fingers on the
    /// standard block at `block_deg` (DIP joints follow Eq 16), so the
    /// wizard runs unattended. A real device answers `Err`.
    fn sim_place(&self, block_deg: f64) -> Result<(), String>;

    /// Simulated device only: the simulated user lets go of the block (the
    /// motion script takes over again). Default: not supported.
    fn sim_release(&self) -> Result<(), String> {
        Err("not a simulated device".into())
    }

    /// When a finger counts as held still, for the wizard to apply to the
    /// live stream before it captures a posture ([`Info::stillness`]). No
    /// default: the pipeline's own definition (guided calibration's), so
    /// that the page never holds a second one.
    fn stillness(&self) -> StillnessMsg;

    /// True when the device is the simulator (the wizard then places the
    /// fingers itself through [`Control::sim_place`]). Default false.
    fn simulated(&self) -> bool {
        false
    }

    /// Pauses force feedback for the next `for_s` seconds, or resumes it at
    /// once when `for_s` is 0. While paused the loop commands no force and
    /// releases every brake (mode `disabled` in the stream), so that a
    /// finger can rest on the calibration block instead of on a virtual
    /// object. The wizard pauses for a short lease and renews it while it
    /// runs, so a page that goes away cannot leave force feedback off.
    /// `Ok` when force feedback is not running at all.
    ///
    /// Default: not supported; the wizard then refuses to capture a finger
    /// whose brakes are engaged.
    fn pause_force_feedback(&self, for_s: f64) -> Result<(), String> {
        let _ = for_s;
        Err("this pipeline cannot pause force feedback from the dashboard".into())
    }

    /// Vents every muscle and releases every brake through the host's own link to the glove (a latched Stop), waiting for the glove's Ack. Ok: a line saying what the glove answered.
    fn stop(&self) -> Result<String, String> {
        Err("this pipeline has no glove to stop".into())
    }

    /// Lifts a Stop latch (sends Rearm) so that force feedback may resume; only a user's explicit action calls it.
    fn rearm(&self) -> Result<String, String> {
        Err("this pipeline has no glove to re-arm".into())
    }

    /// A haptics command (one JSON message, docs/haptics.md) from WebSocket
    /// client `client` (`ws #N`); returns the answer, one JSON object. The
    /// message carries the run's token itself. Default: refused.
    fn haptics(&self, client: &str, message: &str) -> String {
        let _ = (client, message);
        r#"{"ack":null,"ok":false,"code":"inhibited","reason":"this server takes no haptics commands"}"#.into()
    }

    /// WebSocket client `client` closed: its haptics claim ends.
    fn haptics_closed(&self, client: &str) {
        let _ = client;
    }
}

/// The haptics commands of a two-glove run: one router for the process,
/// which sends each command to the hand its joint names
/// (`left.index.pip`). [`Control::haptics`] of a one-glove run.
pub trait Commands: Send + Sync + 'static {
    /// As [`Control::haptics`].
    fn haptics(&self, client: &str, message: &str) -> String;
    /// As [`Control::haptics_closed`].
    fn haptics_closed(&self, client: &str);
}

/// One posture of one joint: the flexion the block imposes and the link
/// angles captured while the finger rested on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PostureSamples {
    /// Flexion the block imposes on this joint, degrees (for a DIP joint
    /// the wizard applies Eq 16 to the block angle).
    pub theta_deg: f64,
    /// Captured link angles alpha, degrees.
    pub alpha_deg: Vec<f64>,
}

/// `POST /api/calibrate`: per joint name (`index.pip`) its postures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrateRequest {
    /// Postures by joint name.
    pub joints: BTreeMap<String, Vec<PostureSamples>>,
}

/// One joint's calibration result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointFit {
    /// Largest flexion error over the postures, degrees.
    pub e_max_deg: f64,
    /// Flexion error at each posture (model minus block), degrees, in
    /// request order.
    pub residuals_deg: Vec<f64>,
    /// h1..h4, mm (one point of the family the data determine).
    pub h_mm: [f64; 4],
    /// r1 = |O1A|, mm.
    pub r1_mm: f64,
    /// r2 = |O1C|, mm.
    pub r2_mm: f64,
    /// phi = beta2 + beta3, degrees.
    pub phi_deg: f64,
    /// Expected full-range RMS error of this calibration (the median over a
    /// Monte Carlo of the protocol on the calibrated linkage), degrees;
    /// absent where the server does not estimate it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expected_rms_deg: Option<f64>,
    /// The 90th percentile of that RMS, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expected_rms_p90_deg: Option<f64>,
}

/// The answer to [`CalibrateRequest`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrateResponse {
    /// Results by joint name.
    pub joints: BTreeMap<String, JointFit>,
}

/// `POST /api/profile`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SaveProfileRequest {
    /// User name: 1-64 characters of letters, digits, `-`, `_`, `.`, space.
    pub user: String,
}

/// The answer to [`SaveProfileRequest`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SaveProfileResponse {
    /// Where the profile was written.
    pub path: String,
}

/// `POST /api/sim/place`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimPlaceRequest {
    /// Block angle, degrees (0..=120).
    pub block_deg: f64,
}

/// `POST /api/force/pause`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForcePauseRequest {
    /// How long to pause, seconds (0..=300; 0 resumes at once).
    pub for_s: f64,
}

/// Longest pause of force feedback one request may ask for, seconds.
pub const MAX_FORCE_PAUSE_S: f64 = 300.0;

/// `GET /api/info`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Info {
    /// exoglove-server's version.
    pub software_version: String,
    /// [`Control::simulated`].
    pub simulated: bool,
    /// WebSocket clients connected.
    pub clients: usize,
    /// [`Control::stillness`]: the wizard's thresholds of "held still".
    pub stillness: StillnessMsg,
    /// The hands of a two-glove run (`["left", "right"]`), which every
    /// request acting on a glove names (`?hand=left`); absent for one glove.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub hands: Vec<String>,
}

/// Checks a calibration request before it reaches [`Control`]: at least
/// one joint, at least one posture each, every number finite, every
/// posture with samples.
pub fn validate_calibrate(req: &CalibrateRequest) -> Result<(), String> {
    if req.joints.is_empty() {
        return Err("calibrate: no joints in the request".into());
    }
    for (joint, postures) in &req.joints {
        if postures.is_empty() {
            return Err(format!("calibrate: {joint}: no postures"));
        }
        for (i, p) in postures.iter().enumerate() {
            if !p.theta_deg.is_finite() {
                return Err(format!(
                    "calibrate: {joint}: posture {i}: theta_deg must be finite"
                ));
            }
            if p.alpha_deg.is_empty() {
                return Err(format!(
                    "calibrate: {joint}: posture {i} (theta {} deg): no alpha samples",
                    p.theta_deg
                ));
            }
            if let Some(a) = p.alpha_deg.iter().find(|a| !a.is_finite()) {
                return Err(format!(
                    "calibrate: {joint}: posture {i}: alpha sample {a} is not finite"
                ));
            }
        }
    }
    Ok(())
}

/// Checks a profile's user name (it becomes part of a file name).
pub fn validate_user(user: &str) -> Result<(), String> {
    let ok_char = |c: char| c.is_alphanumeric() || matches!(c, '-' | '_' | '.' | ' ');
    if user.trim().is_empty() || user.chars().count() > 64 {
        return Err("profile: the user name must have 1 to 64 characters".into());
    }
    if !user.chars().all(ok_char) || user.starts_with('.') {
        return Err(format!(
            "profile: user name {user:?} may hold only letters, digits, '-', '_', '.', spaces, and not start with '.'"
        ));
    }
    Ok(())
}

/// Checks a block angle.
pub fn validate_block(block_deg: f64) -> Result<(), String> {
    if !(block_deg.is_finite() && (0.0..=120.0).contains(&block_deg)) {
        return Err(format!(
            "sim/place: block_deg {block_deg} must be within 0..=120 deg"
        ));
    }
    Ok(())
}

/// Checks a force-feedback pause.
pub fn validate_force_pause(for_s: f64) -> Result<(), String> {
    if !(for_s.is_finite() && (0.0..=MAX_FORCE_PAUSE_S).contains(&for_s)) {
        return Err(format!(
            "force/pause: for_s {for_s} must be within 0..={MAX_FORCE_PAUSE_S} s"
        ));
    }
    Ok(())
}
