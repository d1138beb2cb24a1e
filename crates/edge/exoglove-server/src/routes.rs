//! The HTTP routes: embedded assets, the WebSocket, the wizard's API.

use crate::api::{Commands, Control, Info, SaveProfileResponse};
use crate::hub::Hub;
use crate::request::{self, MAX_BODY_BYTES, MAX_WS_CLIENTS, MAX_WS_MESSAGE_BYTES, RequestError};
use crate::security::{HostPolicy, TOKEN_HEADER, Token};
use crate::ws;
use axum::Json;
use axum::Router;
use axum::body::Bytes;
use axum::extract::rejection::{BytesRejection, FailedToBufferBody};
use axum::extract::ws::WebSocketUpgrade;
use axum::extract::{DefaultBodyLimit, Query, Request, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use exoglove_schema::Hand;
use serde::Deserialize;
use serde_json::json;
use std::sync::Arc;
use tokio::sync::{Semaphore, watch};
use tokio_util::task::TaskTracker;

#[derive(Clone)]
pub(crate) struct AppState {
    pub hub: Hub,
    pub controls: Arc<Controls>,
    pub stop: watch::Receiver<bool>,
    /// The WebSocket client tasks, which shutdown waits for.
    pub clients: TaskTracker,
    /// Who may drive the server: the Host allow-list and the run's token.
    pub policy: Arc<HostPolicy>,
    pub token: Arc<Token>,
    /// The WebSocket clients' places ([`MAX_WS_CLIENTS`]).
    pub ws_slots: Arc<ws::Slots>,
    /// One calibration at a time.
    pub calibration: Arc<Semaphore>,
}

/// Who answers the API: the one glove's control, or one per hand of a
/// two-glove run (named by `?hand=` on every request that acts on a hand)
/// with the run's one haptics command router.
pub(crate) enum Controls {
    One(Arc<dyn Control>),
    Hands {
        hands: Vec<(Hand, Arc<dyn Control>)>,
        commands: Arc<dyn Commands>,
    },
}

/// `?hand=left` on an `/api/` request.
#[derive(Debug, Deserialize)]
pub(crate) struct HandQuery {
    hand: Option<String>,
}

impl Controls {
    /// The control a request acts on: the one glove's (its `hand` ignored,
    /// as before two gloves), or the hand the request names.
    fn pick(&self, route: &str, q: &HandQuery) -> Result<Arc<dyn Control>, Response> {
        match self {
            Controls::One(c) => Ok(Arc::clone(c)),
            Controls::Hands { hands, .. } => {
                let names = || {
                    hands
                        .iter()
                        .map(|(n, _)| format!("?hand={n}"))
                        .collect::<Vec<_>>()
                        .join(" or ")
                };
                match q.hand.as_deref() {
                    None => Err(error(
                        StatusCode::BAD_REQUEST,
                        format!("{route}: this run has two hands: name one with {}", names()),
                    )),
                    Some(h) => hands
                        .iter()
                        .find(|(n, _)| Hand::parse(h) == Some(*n))
                        .map(|(_, c)| Arc::clone(c))
                        .ok_or_else(|| {
                            error(
                                StatusCode::BAD_REQUEST,
                                format!(
                                    "{route}: no hand {:?} in this run: name one with {}",
                                    h.chars().take(16).collect::<String>(),
                                    names()
                                ),
                            )
                        }),
                }
            }
        }
    }

    /// The first hand's control (the one glove's): what the wizard's
    /// settings (`stillness`, `simulated`) come from.
    fn first(&self) -> &Arc<dyn Control> {
        match self {
            Controls::One(c) => c,
            Controls::Hands { hands, .. } => &hands[0].1,
        }
    }

    fn hands(&self) -> Vec<String> {
        match self {
            Controls::One(_) => Vec::new(),
            Controls::Hands { hands, .. } => hands.iter().map(|(n, _)| n.to_string()).collect(),
        }
    }

    fn haptics(&self, client: &str, message: &str) -> String {
        match self {
            Controls::One(c) => c.haptics(client, message),
            Controls::Hands { commands, .. } => commands.haptics(client, message),
        }
    }

    fn haptics_closed(&self, client: &str) {
        match self {
            Controls::One(c) => c.haptics_closed(client),
            Controls::Hands { commands, .. } => commands.haptics_closed(client),
        }
    }
}

/// The meta tag of `index.html` that carries the token, as embedded.
const TOKEN_META: &str = r#"<meta name="exoglove-token" content="">"#;

/// The dashboard's files, embedded at compile time.
const ASSETS: &[(&str, &str, &str)] = &[
    (
        "/",
        "text/html; charset=utf-8",
        include_str!("../assets/index.html"),
    ),
    (
        "/app.js",
        "text/javascript; charset=utf-8",
        include_str!("../assets/app.js"),
    ),
    (
        "/js/connection.js",
        "text/javascript; charset=utf-8",
        include_str!("../assets/js/connection.js"),
    ),
    (
        "/js/hand.js",
        "text/javascript; charset=utf-8",
        include_str!("../assets/js/hand.js"),
    ),
    (
        "/js/skeleton.js",
        "text/javascript; charset=utf-8",
        include_str!("../assets/js/skeleton.js"),
    ),
    (
        "/js/design.js",
        "text/javascript; charset=utf-8",
        include_str!("../assets/js/design.js"),
    ),
    (
        "/js/force.js",
        "text/javascript; charset=utf-8",
        include_str!("../assets/js/force.js"),
    ),
    (
        "/js/wizard.js",
        "text/javascript; charset=utf-8",
        include_str!("../assets/js/wizard.js"),
    ),
    (
        "/js/hands.js",
        "text/javascript; charset=utf-8",
        include_str!("../assets/js/hands.js"),
    ),
    (
        "/js/main.js",
        "text/javascript; charset=utf-8",
        include_str!("../assets/js/main.js"),
    ),
    (
        "/style.css",
        "text/css; charset=utf-8",
        include_str!("../assets/style.css"),
    ),
    (
        "/favicon.svg",
        "image/svg+xml",
        include_str!("../assets/favicon.svg"),
    ),
];

pub(crate) fn router(state: AppState) -> Router {
    // The page carries the run's token: a page of another origin cannot
    // read it (the same-origin policy, and the Host check below).
    let page: Arc<str> = ASSETS[0]
        .2
        .replace(
            TOKEN_META,
            &format!(
                r#"<meta name="exoglove-token" content="{}">"#,
                state.token.as_hex()
            ),
        )
        .into();
    let mut router = Router::new().route(
        "/",
        get(move || async move {
            (
                [
                    (header::CONTENT_TYPE, "text/html; charset=utf-8"),
                    // It holds the token: never stored by a cache.
                    (header::CACHE_CONTROL, "no-store"),
                    (header::X_CONTENT_TYPE_OPTIONS, "nosniff"),
                ],
                page.to_string(),
            )
        }),
    );
    for &(path, mime, body) in &ASSETS[1..] {
        router = router.route(
            path,
            get(move || async move {
                (
                    [
                        (header::CONTENT_TYPE, mime),
                        // Always revalidate, so a new binary's page shows up on reload.
                        (header::CACHE_CONTROL, "no-cache"),
                        (header::X_CONTENT_TYPE_OPTIONS, "nosniff"),
                    ],
                    body,
                )
            }),
        );
    }
    router
        .route(
            "/index.html",
            get(|| async { axum::response::Redirect::permanent("/") }),
        )
        .route("/ws", get(ws))
        .route("/api/info", get(info))
        .route("/api/calibrate", post(calibrate))
        .route("/api/profile", post(save_profile))
        .route("/api/sim/place", post(sim_place))
        .route("/api/sim/release", post(sim_release))
        .route("/api/force/pause", post(force_pause))
        .route("/api/stop", post(stop))
        .route("/api/rearm", post(rearm))
        .fallback(|| async { error(StatusCode::NOT_FOUND, "no such page".into()) })
        // Any extractor of a body (this file's, or a route added later) stops
        // reading at the limit.
        .layer(DefaultBodyLimit::max(MAX_BODY_BYTES))
        // Every request, routed or not, passes the Host, Origin and token checks.
        .layer(axum::middleware::from_fn_with_state(state.clone(), guard))
        .with_state(state)
}

fn error(status: StatusCode, message: String) -> Response {
    (status, Json(json!({ "error": message }))).into_response()
}

fn refuse(message: String) -> Response {
    error(StatusCode::FORBIDDEN, message)
}

/// The checks every request passes before its route: one `Host`, on the
/// allow-list, and the same of a request line's own host (absolute form),
/// `Origin` (when sent) a page of this server, the token on any
/// state-changing method, and an announced body within the limit.
async fn guard(State(app): State<AppState>, req: Request, next: Next) -> Response {
    let headers = req.headers();
    // One Host, naming this server: with two, a proxy or a framework could
    // read the other one.
    let mut hosts = headers.get_all(header::HOST).iter();
    let host = hosts.next().map(|h| h.to_str());
    if hosts.next().is_some() {
        return refuse(format!(
            "refused: the request has more than one Host header (one is allowed: {})",
            app.policy.allowed()
        ));
    }
    match host {
        Some(Ok(h)) if app.policy.allows_host(h) => {}
        Some(Ok(h)) => {
            return refuse(format!(
                "refused: Host {h:?} is not this server (allowed: {})",
                app.policy.allowed()
            ));
        }
        _ => return refuse("refused: the request has no valid Host header".into()),
    }
    // An absolute-form target (`GET http://evil.example/ HTTP/1.1`) names
    // its host in the request line, which HTTP puts before `Host`: it must
    // be this server too.
    if let Some(authority) = req.uri().authority()
        && !app.policy.allows_host(authority.as_str())
    {
        return refuse(format!(
            "refused: the request line names host {:?}, which is not this server (allowed: {})",
            authority.as_str(),
            app.policy.allowed()
        ));
    }
    if let Some(origin) = headers.get(header::ORIGIN)
        && !origin.to_str().is_ok_and(|o| app.policy.allows_origin(o))
    {
        return refuse(format!(
            "refused: Origin {:?} is not a page of this server",
            String::from_utf8_lossy(origin.as_bytes())
        ));
    }
    if !req.method().is_safe() {
        match headers.get(TOKEN_HEADER) {
            Some(t) if app.token.matches(t.as_bytes()) => {}
            Some(_) => {
                return refuse(
                    "refused: wrong X-Exoglove-Token (it changes every run: see the server's console or its run file)".into(),
                );
            }
            None => {
                return refuse(
                    "refused: a state-changing request needs the run's token in the X-Exoglove-Token header (printed by the server at start, and in its run file)".into(),
                );
            }
        }
    }
    let announced = headers
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    if req.uri().path().starts_with("/api/") && announced.is_some_and(|n| n > MAX_BODY_BYTES as u64)
    {
        return request_error(&RequestError::TooLarge {
            route: "api",
            limit_bytes: MAX_BODY_BYTES,
        });
    }
    next.run(req).await
}

fn request_error(e: &RequestError) -> Response {
    let status = StatusCode::from_u16(e.status_code()).unwrap_or(StatusCode::BAD_REQUEST);
    error(status, e.to_string())
}

/// A JSON body, read within [`MAX_BODY_BYTES`] and decoded by `decode`.
fn decoded<T>(
    route: &'static str,
    headers: &HeaderMap,
    body: Result<Bytes, BytesRejection>,
    decode: fn(&[u8]) -> Result<T, RequestError>,
) -> Result<T, Response> {
    let json = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| {
            v.trim_start()
                .to_ascii_lowercase()
                .starts_with("application/json")
        });
    if !json {
        return Err(error(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            format!("{route}: expected a request with Content-Type: application/json"),
        ));
    }
    let body = match body {
        Ok(b) => b,
        Err(BytesRejection::FailedToBufferBody(FailedToBufferBody::LengthLimitError(_))) => {
            return Err(request_error(&RequestError::TooLarge {
                route,
                limit_bytes: MAX_BODY_BYTES,
            }));
        }
        Err(e) => return Err(error(StatusCode::BAD_REQUEST, format!("{route}: {e}"))),
    };
    decode(&body).map_err(|e| request_error(&e))
}

/// Runs a blocking [`Control`] call off the async workers.
async fn blocking<T: Send + 'static>(
    f: impl FnOnce() -> Result<T, String> + Send + 'static,
) -> Result<T, Response> {
    match tokio::task::spawn_blocking(f).await {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(message)) => Err(error(StatusCode::UNPROCESSABLE_ENTITY, message)),
        Err(e) => Err(error(
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("the pipeline's handler failed: {e}"),
        )),
    }
}

async fn info(State(app): State<AppState>) -> Json<Info> {
    Json(Info {
        software_version: env!("CARGO_PKG_VERSION").to_owned(),
        simulated: app.controls.first().simulated(),
        clients: app.hub.clients(),
        stillness: app.controls.first().stillness(),
        hands: app.controls.hands(),
    })
}

async fn calibrate(
    State(app): State<AppState>,
    Query(hand): Query<HandQuery>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Response {
    let control = match app.controls.pick("calibrate", &hand) {
        Ok(c) => c,
        Err(r) => return r,
    };
    let req = match decoded("calibrate", &headers, body, request::decode_calibrate) {
        Ok(r) => r,
        Err(r) => return r,
    };
    let Ok(permit) = app.calibration.clone().try_acquire_owned() else {
        return error(
            StatusCode::TOO_MANY_REQUESTS,
            "calibrate: another calibration is running; try again when it has finished".into(),
        );
    };
    match crate::worker::calibrate(control, req, permit).await {
        Ok(resp) => Json(resp).into_response(),
        Err(crate::worker::Failed::Refused(message)) => {
            error(StatusCode::UNPROCESSABLE_ENTITY, message)
        }
        Err(crate::worker::Failed::Crashed(message)) => {
            error(StatusCode::INTERNAL_SERVER_ERROR, message)
        }
    }
}

async fn save_profile(
    State(app): State<AppState>,
    Query(hand): Query<HandQuery>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Response {
    let control = match app.controls.pick("profile", &hand) {
        Ok(c) => c,
        Err(r) => return r,
    };
    let req = match decoded("profile", &headers, body, request::decode_save_profile) {
        Ok(r) => r,
        Err(r) => return r,
    };
    match blocking(move || control.save_profile(&req.user)).await {
        Ok(path) => Json(SaveProfileResponse { path }).into_response(),
        Err(r) => r,
    }
}

async fn sim_place(
    State(app): State<AppState>,
    Query(hand): Query<HandQuery>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Response {
    let control = match app.controls.pick("sim/place", &hand) {
        Ok(c) => c,
        Err(r) => return r,
    };
    let req = match decoded("sim/place", &headers, body, request::decode_sim_place) {
        Ok(r) => r,
        Err(r) => return r,
    };
    match blocking(move || control.sim_place(req.block_deg)).await {
        Ok(()) => Json(json!({ "ok": true })).into_response(),
        Err(r) => r,
    }
}

async fn sim_release(State(app): State<AppState>, Query(hand): Query<HandQuery>) -> Response {
    let control = match app.controls.pick("sim/release", &hand) {
        Ok(c) => c,
        Err(r) => return r,
    };
    match blocking(move || control.sim_release()).await {
        Ok(()) => Json(json!({ "ok": true })).into_response(),
        Err(r) => r,
    }
}

async fn force_pause(
    State(app): State<AppState>,
    Query(hand): Query<HandQuery>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Response {
    let control = match app.controls.pick("force/pause", &hand) {
        Ok(c) => c,
        Err(r) => return r,
    };
    let req = match decoded("force/pause", &headers, body, request::decode_force_pause) {
        Ok(r) => r,
        Err(r) => return r,
    };
    match blocking(move || control.pause_force_feedback(req.for_s)).await {
        Ok(()) => Json(json!({ "ok": true })).into_response(),
        Err(r) => r,
    }
}

/// A Stop is never refused: one that names no hand in a two-glove run
/// stops both (and fails if either did not confirm); an unknown hand is
/// refused only because it names no glove.
async fn stop(State(app): State<AppState>, Query(hand): Query<HandQuery>) -> Response {
    let all: Vec<(String, Arc<dyn Control>)> = match (&*app.controls, &hand.hand) {
        (Controls::Hands { hands, .. }, None) => hands
            .iter()
            .map(|(h, c)| (h.to_string(), Arc::clone(c)))
            .collect(),
        _ => match app.controls.pick("stop", &hand) {
            Ok(c) => vec![(String::new(), c)],
            Err(r) => return r,
        },
    };
    let stopped = blocking(move || {
        let mut ok = Vec::new();
        let mut failed = Vec::new();
        for (name, c) in &all {
            let label = |s: String| {
                if name.is_empty() {
                    s
                } else {
                    format!("{name}: {s}")
                }
            };
            match c.stop() {
                Ok(d) => ok.push(label(d)),
                Err(e) => failed.push(label(e)),
            }
        }
        if failed.is_empty() {
            Ok(ok.join("; "))
        } else {
            failed.extend(ok);
            Err(failed.join("; "))
        }
    });
    match stopped.await {
        Ok(detail) => Json(json!({ "ok": true, "detail": detail })).into_response(),
        Err(r) => r,
    }
}

/// A re-arm must be deliberate: its body must be a JSON object (`{}`), so a
/// malformed or truncated request never lifts a Stop. A Stop takes any body:
/// it must never be refused.
async fn rearm(
    State(app): State<AppState>,
    Query(hand): Query<HandQuery>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Response {
    let control = match app.controls.pick("rearm", &hand) {
        Ok(c) => c,
        Err(r) => return r,
    };
    if let Err(r) = decoded("rearm", &headers, body, request::decode_rearm) {
        return r;
    }
    match blocking(move || control.rearm()).await {
        Ok(detail) => Json(json!({ "ok": true, "detail": detail })).into_response(),
        Err(r) => r,
    }
}

#[derive(Debug, Deserialize)]
struct WsQuery {
    /// Most samples per second this client wants (none: every sample).
    max_rate_hz: Option<f64>,
}

/// True when the request comes from a page of this server (or from no page
/// at all: a non-browser client sends no `Origin`). The guard has checked
/// that both are on the allow-list; the WebSocket wants the page's own.
fn same_origin(headers: &HeaderMap) -> bool {
    let Some(origin) = headers.get(header::ORIGIN) else {
        return true;
    };
    let (Ok(origin), Some(Ok(host))) = (
        origin.to_str(),
        headers.get(header::HOST).map(|h| h.to_str()),
    ) else {
        return false;
    };
    origin
        .strip_prefix("http://")
        .or_else(|| origin.strip_prefix("https://"))
        .is_some_and(|o| o.eq_ignore_ascii_case(host))
}

async fn ws(
    upgrade: WebSocketUpgrade,
    headers: HeaderMap,
    Query(q): Query<WsQuery>,
    State(app): State<AppState>,
) -> Response {
    if !same_origin(&headers) {
        return error(
            StatusCode::FORBIDDEN,
            "WebSocket from another origin refused".into(),
        );
    }
    let min_interval = match request::rate_interval(q.max_rate_hz) {
        Ok(i) => i,
        Err(e) => return request_error(&e),
    };
    let Some(slot) = app.ws_slots.take() else {
        return error(
            StatusCode::SERVICE_UNAVAILABLE,
            format!(
                "too many WebSocket clients (at most {MAX_WS_CLIENTS}); close one and retry (a client that does not read is closed within {} s)",
                (request::WS_READ_TIMEOUT + request::WS_PING_INTERVAL).as_secs()
            ),
        );
    };
    // Tracked from here, not from inside the task: between this response
    // and the upgraded task's first poll, shutdown must already wait for it.
    let tracked = app.clients.token();
    // The stream is one way: a client sends pings and a close, never more
    // than a few bytes, so a large frame is refused before it is buffered.
    upgrade
        .max_message_size(MAX_WS_MESSAGE_BYTES)
        .max_frame_size(MAX_WS_MESSAGE_BYTES)
        .on_upgrade(move |socket| async move {
            let key = format!(
                "ws #{}",
                NEXT_CLIENT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
            );
            let controls = Arc::clone(&app.controls);
            let client = ws::Client {
                hub: &app.hub,
                stop: app.stop.clone(),
                min_interval,
                key: &key,
                haptics: |text: &str| controls.haptics(&key, text),
                slot,
            };
            ws::run(socket, client).await;
            // However the client ended, its haptics claim ends with it (and
            // its slot was freed with it).
            controls.haptics_closed(&key);
            drop(tracked);
        })
}

/// Numbers WebSocket clients (`ws #N`), for the haptics holder's name.
static NEXT_CLIENT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
