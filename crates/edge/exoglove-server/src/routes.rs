//! The HTTP routes: embedded assets, the WebSocket, the wizard's API.

use crate::api::{
    self, CalibrateRequest, Control, ForcePauseRequest, Info, SaveProfileRequest,
    SaveProfileResponse, SimPlaceRequest,
};
use crate::hub::{Hub, Outgoing};
use axum::Json;
use axum::Router;
use axum::extract::ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Query, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use futures_util::{SinkExt, StreamExt};
use serde::Deserialize;
use serde_json::json;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::broadcast::error::RecvError;
use tokio::sync::watch;
use tokio_util::task::TaskTracker;

/// How long a client stopped by the server has to answer its close frame
/// (the closing handshake) before its socket is closed anyway.
const CLOSE_REPLY_WAIT: Duration = Duration::from_millis(250);

#[derive(Clone)]
pub(crate) struct AppState {
    pub hub: Hub,
    pub control: Arc<dyn Control>,
    pub stop: watch::Receiver<bool>,
    /// The WebSocket client tasks, which shutdown waits for.
    pub clients: TaskTracker,
}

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
    let mut router = Router::new();
    for &(path, mime, body) in ASSETS {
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
        .with_state(state)
}

fn error(status: StatusCode, message: String) -> Response {
    (status, Json(json!({ "error": message }))).into_response()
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
        simulated: app.control.simulated(),
        clients: app.hub.clients(),
        stillness: app.control.stillness(),
    })
}

async fn calibrate(State(app): State<AppState>, Json(req): Json<CalibrateRequest>) -> Response {
    if let Err(message) = api::validate_calibrate(&req) {
        return error(StatusCode::BAD_REQUEST, message);
    }
    let control = app.control.clone();
    match blocking(move || control.calibrate(req)).await {
        Ok(resp) => Json(resp).into_response(),
        Err(r) => r,
    }
}

async fn save_profile(
    State(app): State<AppState>,
    Json(req): Json<SaveProfileRequest>,
) -> Response {
    if let Err(message) = api::validate_user(&req.user) {
        return error(StatusCode::BAD_REQUEST, message);
    }
    let control = app.control.clone();
    match blocking(move || control.save_profile(&req.user)).await {
        Ok(path) => Json(SaveProfileResponse { path }).into_response(),
        Err(r) => r,
    }
}

async fn sim_place(State(app): State<AppState>, Json(req): Json<SimPlaceRequest>) -> Response {
    if let Err(message) = api::validate_block(req.block_deg) {
        return error(StatusCode::BAD_REQUEST, message);
    }
    let control = app.control.clone();
    match blocking(move || control.sim_place(req.block_deg)).await {
        Ok(()) => Json(json!({ "ok": true })).into_response(),
        Err(r) => r,
    }
}

async fn sim_release(State(app): State<AppState>) -> Response {
    let control = app.control.clone();
    match blocking(move || control.sim_release()).await {
        Ok(()) => Json(json!({ "ok": true })).into_response(),
        Err(r) => r,
    }
}

async fn force_pause(State(app): State<AppState>, Json(req): Json<ForcePauseRequest>) -> Response {
    if let Err(message) = api::validate_force_pause(req.for_s) {
        return error(StatusCode::BAD_REQUEST, message);
    }
    let control = app.control.clone();
    match blocking(move || control.pause_force_feedback(req.for_s)).await {
        Ok(()) => Json(json!({ "ok": true })).into_response(),
        Err(r) => r,
    }
}

async fn stop(State(app): State<AppState>) -> Response {
    let control = app.control.clone();
    match blocking(move || control.stop()).await {
        Ok(detail) => Json(json!({ "ok": true, "detail": detail })).into_response(),
        Err(r) => r,
    }
}

/// A re-arm must be deliberate: its body must be a JSON object (`{}`), so a
/// malformed or truncated request never lifts a Stop. A Stop takes any body:
/// it must never be refused.
async fn rearm(
    State(app): State<AppState>,
    Json(_): Json<serde_json::Map<String, serde_json::Value>>,
) -> Response {
    let control = app.control.clone();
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
/// at all: a non-browser client sends no `Origin`).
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
    let min_interval = q
        .max_rate_hz
        .filter(|r| r.is_finite() && *r > 0.0)
        .map(|r| Duration::from_secs_f64(1.0 / r));
    // Tracked from here, not from inside the task: between this response
    // and the upgraded task's first poll, shutdown must already wait for it.
    let tracked = app.clients.token();
    upgrade.on_upgrade(move |socket| async move {
        client(socket, app, min_interval).await;
        drop(tracked);
    })
}

/// One WebSocket client: `hello` and `status` first, then the stream.
async fn client(socket: WebSocket, app: AppState, min_interval: Option<Duration>) {
    // Subscribe before reading the stored hello, so nothing falls between.
    let mut rx = app.hub.subscribe();
    let mut stop = app.stop.clone();
    let (mut sink, mut incoming) = socket.split();
    for text in [app.hub.hello(), app.hub.status()].into_iter().flatten() {
        if sink.send(Message::Text(text)).await.is_err() {
            return;
        }
    }
    // Thinning: a sample goes out when it is due; the due time advances by
    // the interval but never lags more than two intervals behind, so the
    // average rate reaches max_rate_hz even when the pipeline publishes in
    // bursts, and a pause never turns into a flood.
    let mut next_due: Option<Instant> = None;
    // The server may have been stopped while hello and status went out: the
    // client is told so (below) rather than dropped without a close frame.
    while !*stop.borrow_and_update() {
        tokio::select! {
            msg = rx.recv() => {
                let text = match msg {
                    Ok(Outgoing::Sample(text)) => {
                        if let Some(min) = min_interval {
                            let now = Instant::now();
                            let due = next_due.unwrap_or(now);
                            if now < due {
                                continue;
                            }
                            next_due = Some((due + min).max(now.checked_sub(2 * min).unwrap_or(now)));
                        }
                        text
                    }
                    Ok(Outgoing::Hello(text) | Outgoing::Status(text)) => text,
                    Err(RecvError::Lagged(n)) => {
                        // Too slow: skipped n messages. Resend the state it may have missed.
                        app.hub.count_lagged(n);
                        let mut failed = false;
                        for text in [app.hub.hello(), app.hub.status()].into_iter().flatten() {
                            failed |= sink.send(Message::Text(text)).await.is_err();
                        }
                        if failed {
                            return;
                        }
                        continue;
                    }
                    Err(RecvError::Closed) => break,
                };
                if sink.send(Message::Text(text)).await.is_err() {
                    return;
                }
            }
            msg = incoming.next() => match msg {
                // Pings are answered by the library; anything else from the client is ignored.
                Some(Ok(Message::Close(_)) | Err(_)) | None => return,
                Some(Ok(_)) => {}
            },
            changed = stop.changed() => {
                // A closed channel means the server is gone too.
                if changed.is_err() {
                    break;
                }
            }
        }
    }
    let sent = sink
        .send(Message::Close(Some(CloseFrame {
            code: 1001,
            reason: "exoglove server stopping".into(),
        })))
        .await;
    if sent.is_ok() {
        // The closing handshake: read until the client's own close, so the
        // socket is not closed on data it sent (which would reset it).
        let _ = tokio::time::timeout(CLOSE_REPLY_WAIT, async {
            while let Some(Ok(msg)) = incoming.next().await {
                if matches!(msg, Message::Close(_)) {
                    break;
                }
            }
        })
        .await;
    }
}
