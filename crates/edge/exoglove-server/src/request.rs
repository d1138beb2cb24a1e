//! Bounded work per request and per client: the limits, and the decoders
//! of the API's request bodies (bytes in, a checked request or a
//! [`RequestError`] out; never a panic, work linear in the bytes).

use crate::api::{self, CalibrateRequest, ForcePauseRequest, SaveProfileRequest, SimPlaceRequest};
use serde::de::DeserializeOwned;
use std::time::Duration;

/// Largest request body of any `/api/*` route, bytes (413 beyond). The
/// wizard's largest request, a finger's three joints at four postures of 40
/// samples, is under 10 KiB; 256 KiB leaves room for longer captures
/// while a body is parsed in about a millisecond.
pub const MAX_BODY_BYTES: usize = 256 * 1024;

/// Most postures per joint in `POST /api/calibrate` (422 beyond). The
/// wizard captures four; the calibration file's protocols use up to ten.
pub const MAX_POSTURES_PER_JOINT: usize = 16;

/// Most alpha samples per posture in `POST /api/calibrate` (422 beyond):
/// two seconds at 1 kHz (the wizard sends 40).
pub const MAX_SAMPLES_PER_POSTURE: usize = 2000;

/// Largest message (and frame) a WebSocket client may send, bytes. The
/// stream is one way: a client has nothing to send but pings and close
/// frames, and the server would otherwise buffer up to 16 MiB per frame.
pub const MAX_WS_MESSAGE_BYTES: usize = 4 * 1024;

/// Most WebSocket clients at once (503 beyond): the dashboard is one or two
/// tabs, a few programs; each client costs its buffers and a task. The
/// last of them is kept for a new page: a client that takes it must answer
/// a ping within [`WS_RESERVE_PROBATION`], and moves to an ordinary slot
/// once one is free. A client that stops reading is closed
/// ([`WS_SEND_TIMEOUT`], [`WS_READ_TIMEOUT`]), so a slot is held only by a
/// client that reads.
pub const MAX_WS_CLIENTS: usize = 32;

/// How often the server pings each WebSocket client while the slots are
/// scarce (every ordinary one of [`MAX_WS_CLIENTS`] taken): a client of a
/// server with room is sent no ping.
pub const WS_PING_INTERVAL: Duration = Duration::from_secs(5);

/// A WebSocket client that has answered none of its pings for this long
/// (it does not read, or it holds a half-sent frame) is closed and its
/// slot freed. Checked every [`WS_PING_INTERVAL`], so it is closed within
/// one more interval.
pub const WS_READ_TIMEOUT: Duration = Duration::from_secs(15);

/// A message to a WebSocket client that cannot go out for this long (its
/// send queue and socket buffers full: it does not read) closes the client
/// and frees its slot.
pub const WS_SEND_TIMEOUT: Duration = Duration::from_secs(10);

/// A client on the slot kept for a new page is pinged at once; one that
/// has answered no ping this long after connecting is closed, so that the
/// slot is there for the next page. Checked every [`WS_PING_INTERVAL`].
pub const WS_RESERVE_PROBATION: Duration = WS_PING_INTERVAL;

/// Largest `?max_rate_hz` of `/ws`: more than the glove's sample rate.
pub const MAX_RATE_HZ: f64 = 10_000.0;

/// Smallest `?max_rate_hz` of `/ws`: one sample every 1000 s (lower rates
/// would make the interval between samples overflow).
pub const MIN_RATE_HZ: f64 = 0.001;

/// A request the server refuses before doing any work for it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RequestError {
    /// The body is over [`MAX_BODY_BYTES`] (413).
    #[error("{route}: the request body is over the limit of {limit_bytes} bytes")]
    TooLarge {
        /// The route (`calibrate`).
        route: &'static str,
        /// The limit.
        limit_bytes: usize,
    },
    /// The body is not the route's JSON (400).
    #[error("{route}: the body is not a valid request: {message}")]
    Malformed {
        /// The route.
        route: &'static str,
        /// What the JSON parser said.
        message: String,
    },
    /// An object of the body names a key twice (400), as bad JSON is.
    #[error("{route}: the body is not a valid request: {source}")]
    DuplicateKey {
        /// The route.
        route: &'static str,
        /// The key and where its object is.
        #[source]
        source: exoglove_schema::json::DuplicateKey,
    },
    /// A value is invalid (400): the message names the route and the value.
    #[error("{message}")]
    Invalid {
        /// The check's message.
        message: String,
    },
    /// A list of a calibration request is over its cap (422).
    #[error("calibrate: {joint}: {count} {what} given, at most {max} allowed")]
    OverCap {
        /// The joint (`index.pip`), with the posture for samples.
        joint: String,
        /// `postures` or `alpha samples`.
        what: &'static str,
        /// How many were given.
        count: usize,
        /// The cap.
        max: usize,
    },
    /// `?max_rate_hz` is not a number in range (400).
    #[error(
        "max_rate_hz must be a finite number of Hz within {MIN_RATE_HZ}..={MAX_RATE_HZ}, got {value}"
    )]
    RateOutOfRange {
        /// The value given.
        value: f64,
    },
}

impl RequestError {
    /// The HTTP status the server answers with.
    pub fn status_code(&self) -> u16 {
        match self {
            RequestError::TooLarge { .. } => 413,
            RequestError::OverCap { .. } => 422,
            RequestError::Malformed { .. }
            | RequestError::DuplicateKey { .. }
            | RequestError::Invalid { .. }
            | RequestError::RateOutOfRange { .. } => 400,
        }
    }
}

/// Parses the JSON body of `route`, refusing it over [`MAX_BODY_BYTES`] or
/// when an object of it names a key twice, at any depth
/// ([`exoglove_schema::json::reject_duplicate_keys`]: `{"for_s":0,"for_s":30}`
/// is a 400 naming `duplicate key "for_s"`, not a pause of 30 s).
pub fn decode<T: DeserializeOwned>(route: &'static str, body: &[u8]) -> Result<T, RequestError> {
    if body.len() > MAX_BODY_BYTES {
        return Err(RequestError::TooLarge {
            route,
            limit_bytes: MAX_BODY_BYTES,
        });
    }
    // A repeated key is refused before the typed parse, which would keep
    // the last one (in a map) or name it its own way (in a struct).
    if let Ok(text) = std::str::from_utf8(body) {
        exoglove_schema::json::reject_duplicate_keys(text)
            .map_err(|source| RequestError::DuplicateKey { route, source })?;
    }
    serde_json::from_slice(body).map_err(|e| RequestError::Malformed {
        route,
        message: e.to_string(),
    })
}

fn invalid(r: Result<(), String>) -> Result<(), RequestError> {
    r.map_err(|message| RequestError::Invalid { message })
}

/// Checks the caps of a calibration request ([`MAX_POSTURES_PER_JOINT`],
/// [`MAX_SAMPLES_PER_POSTURE`]).
pub fn check_calibrate_caps(req: &CalibrateRequest) -> Result<(), RequestError> {
    for (joint, postures) in &req.joints {
        if postures.len() > MAX_POSTURES_PER_JOINT {
            return Err(RequestError::OverCap {
                joint: joint.clone(),
                what: "postures",
                count: postures.len(),
                max: MAX_POSTURES_PER_JOINT,
            });
        }
        for (i, p) in postures.iter().enumerate() {
            if p.alpha_deg.len() > MAX_SAMPLES_PER_POSTURE {
                return Err(RequestError::OverCap {
                    joint: format!("{joint} posture {i}"),
                    what: "alpha samples",
                    count: p.alpha_deg.len(),
                    max: MAX_SAMPLES_PER_POSTURE,
                });
            }
        }
    }
    Ok(())
}

/// `POST /api/calibrate`'s body: parsed, within the caps, then checked by
/// [`api::validate_calibrate`].
pub fn decode_calibrate(body: &[u8]) -> Result<CalibrateRequest, RequestError> {
    let req: CalibrateRequest = decode("calibrate", body)?;
    check_calibrate_caps(&req)?;
    invalid(api::validate_calibrate(&req))?;
    Ok(req)
}

/// `POST /api/profile`'s body.
pub fn decode_save_profile(body: &[u8]) -> Result<SaveProfileRequest, RequestError> {
    let req: SaveProfileRequest = decode("profile", body)?;
    invalid(api::validate_user(&req.user))?;
    Ok(req)
}

/// `POST /api/sim/place`'s body.
pub fn decode_sim_place(body: &[u8]) -> Result<SimPlaceRequest, RequestError> {
    let req: SimPlaceRequest = decode("sim/place", body)?;
    invalid(api::validate_block(req.block_deg))?;
    Ok(req)
}

/// `POST /api/rearm`'s body: a JSON object (`{}`), so that a malformed or
/// truncated request never lifts a Stop.
pub fn decode_rearm(body: &[u8]) -> Result<(), RequestError> {
    let _: serde_json::Map<String, serde_json::Value> = decode("rearm", body)?;
    Ok(())
}

/// `POST /api/force/pause`'s body.
pub fn decode_force_pause(body: &[u8]) -> Result<ForcePauseRequest, RequestError> {
    let req: ForcePauseRequest = decode("force/pause", body)?;
    invalid(api::validate_force_pause(req.for_s))?;
    Ok(req)
}

/// `?max_rate_hz` of `/ws`: the least interval between two samples sent to
/// the client, `None` for every sample.
pub fn rate_interval(max_rate_hz: Option<f64>) -> Result<Option<Duration>, RequestError> {
    let Some(r) = max_rate_hz else {
        return Ok(None);
    };
    if !(r.is_finite() && (MIN_RATE_HZ..=MAX_RATE_HZ).contains(&r)) {
        return Err(RequestError::RateOutOfRange { value: r });
    }
    Duration::try_from_secs_f64(1.0 / r)
        .map(Some)
        .map_err(|_| RequestError::RateOutOfRange { value: r })
}
