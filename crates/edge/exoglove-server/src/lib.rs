//! # exoglove-server
//!
//! The dashboard server. Edge crate: it owns a tokio runtime on its own
//! thread, so that the synchronous pipeline only ever calls non-blocking
//! [`Hub`] methods.
//!
//! ```no_run
//! use exoglove_server::{serve, Control, Hub, ServeConfig, Token};
//! # struct Pipeline;
//! # impl Control for Pipeline {
//! #     fn calibrate(&self, _: exoglove_server::CalibrateRequest) -> Result<exoglove_server::CalibrateResponse, String> { Err("no".into()) }
//! #     fn save_profile(&self, _: &str) -> Result<String, String> { Err("no".into()) }
//! #     fn sim_place(&self, _: f64) -> Result<(), String> { Err("no".into()) }
//! #     fn stillness(&self) -> exoglove_publish::StillnessMsg {
//! #         exoglove_publish::StillnessMsg { window_ms: 150.0, sd_max_deg: 0.2, min_settle_ms: 300.0 }
//! #     }
//! # }
//! let hub = Hub::new();
//! let config = ServeConfig::new("127.0.0.1:8080".parse()?, Token::generate()?, "sim");
//! let server = serve(config, hub.clone(), std::sync::Arc::new(Pipeline))?;
//! println!("dashboard on {}", server.url());
//! // Local programs find the address and the token in the run file.
//! println!("token {} (in {:?})", server.token().as_hex(), server.run_file());
//! // pipeline loop: hub.set_hello(..) once, hub.publish_json(..) per sample,
//! // hub.set_status(..) about once a second; or use hub.publisher().
//! server.shutdown();
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## Routes
//!
//! - `GET /` the dashboard (HTML, JS, CSS and SVG embedded in the binary:
//!   it works offline, no CDN, no build step);
//! - `GET /ws` WebSocket: `hello` on connect, then the latest `status`, then
//!   every `sample` and `status` as JSON text (the schema is
//!   [`exoglove_publish::message`]). `?max_rate_hz=N` thins samples to at
//!   most N per second for that client (the dashboard asks for 120);
//!   `hello` and `status` always go through. A WebSocket opened by a page of
//!   another origin is refused (403), so no other site can read the stream.
//!   A text message from the client is a haptics command (docs/haptics.md,
//!   carrying the run's token itself), answered with one text message by
//!   [`Control::haptics`]. A client that does not read (a send that
//!   cannot go out, or, while the slots are scarce and the server pings
//!   every client, no pong) is closed and its slot freed, and one slot is
//!   kept for a new page ([`request::MAX_WS_CLIENTS`]);
//! - `/api/...` the wizard's JSON endpoints, listed in [`api`].
//!
//! ## Who may drive it
//!
//! Every request must name this server in its one `Host` (in its request
//! line too, when that names a host, and in `Origin`, when sent), and
//! every state-changing one must carry the run's [`Token`] in
//! `X-Exoglove-Token` ([`security`]); the token is in the page the server
//! serves and in the run file ([`runfile`]). Work is bounded per request
//! and per client ([`request`]): body size (and no body that repeats a
//! key), postures and samples, one calibration at a time on its own
//! thread, WebSocket message size, client count and how long a client may
//! go without reading, `max_rate_hz` range.

/// A line on stderr that never panics: a closed stderr (`exoglove run ...
/// 2>&1 | head`) must not end the server's thread, and with it the run.
macro_rules! log {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

pub mod api;
pub mod hub;
pub mod request;
mod routes;
pub mod runfile;
pub mod security;
mod worker;
mod ws;

pub use api::{
    CalibrateRequest, CalibrateResponse, Cancel, Commands, Control, ForcePauseRequest, Info,
    JointFit, PostureSamples, SaveProfileRequest, SaveProfileResponse, SimPlaceRequest,
};
pub use hub::{Hub, HubPublisher};
pub use request::RequestError;
pub use runfile::{RunFile, RunFileError, RunInfo};
pub use security::{HostPolicy, TOKEN_HEADER, Token, TokenError};

use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;
use tokio_util::task::TaskTracker;

/// The server could not start.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ServerError {
    /// Something else listens on the address already.
    #[error(
        "cannot serve the dashboard on {addr}: the address is already in use (another exoglove, or another server, listens there); choose another port"
    )]
    AddrInUse {
        /// The address asked for.
        addr: SocketAddr,
    },
    /// Any other failure to listen (no such interface, permission denied).
    #[error("cannot serve the dashboard on {addr}: {source}")]
    Bind {
        /// The address asked for.
        addr: SocketAddr,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// The run file could not be written.
    #[error(transparent)]
    RunFile(#[from] RunFileError),
    /// The async runtime or its thread could not start.
    #[error("cannot start the dashboard server's runtime: {source}")]
    Runtime {
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
}

/// How long shutdown waits for the WebSocket clients to be sent their close
/// frame (and to answer it) before the runtime drops what is left: a client
/// that reads nothing, with its socket buffer full, cannot be told.
const CLIENTS_GRACE: Duration = Duration::from_secs(1);

/// How to serve: where, with which token, for which device, and where the
/// run file goes.
#[derive(Debug, Clone)]
pub struct ServeConfig {
    /// The address to bind (the CLI defaults to `127.0.0.1`).
    pub bind: SocketAddr,
    /// The run's secret, required on every state-changing request.
    pub token: Token,
    /// The device the pipeline reads, for the run file (`serial:/dev/pts/3`).
    pub device: String,
    /// The run file's directory; `None` writes no run file.
    pub run_dir: Option<PathBuf>,
}

impl ServeConfig {
    /// Serving on `bind` with `token`, the run file in
    /// [`runfile::default_dir`].
    pub fn new(bind: SocketAddr, token: Token, device: impl Into<String>) -> ServeConfig {
        ServeConfig {
            bind,
            token,
            device: device.into(),
            run_dir: Some(runfile::default_dir()),
        }
    }

    /// The same with the run file in `dir` (`None`: no run file).
    pub fn run_dir(mut self, dir: Option<PathBuf>) -> ServeConfig {
        self.run_dir = dir;
        self
    }
}

/// A running server. Dropping it (or [`ServerHandle::shutdown`]) stops it:
/// WebSocket clients get a close frame (1001, going away), then the runtime
/// ends.
#[derive(Debug)]
pub struct ServerHandle {
    addr: SocketAddr,
    token: Token,
    run_file: Option<RunFile>,
    stop: Option<tokio::sync::watch::Sender<bool>>,
    thread: Option<JoinHandle<()>>,
}

impl ServerHandle {
    /// The address actually bound (the port is the real one when 0 was asked).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// `http://ADDR/`, the dashboard's address.
    pub fn url(&self) -> String {
        format!("http://{}/", self.addr)
    }

    /// Where a local client reaches the server: the bound address, or
    /// loopback when bound to every interface (`http://127.0.0.1:8080`, no
    /// trailing slash), as in the run file.
    pub fn local_url(&self) -> String {
        let ip = match self.addr.ip() {
            IpAddr::V4(ip) if ip.is_unspecified() => IpAddr::V4(Ipv4Addr::LOCALHOST),
            IpAddr::V6(ip) if ip.is_unspecified() => IpAddr::V6(Ipv6Addr::LOCALHOST),
            ip => ip,
        };
        format!("http://{}", SocketAddr::new(ip, self.addr.port()))
    }

    /// The run's token.
    pub fn token(&self) -> &Token {
        &self.token
    }

    /// The run file, while the server runs (`None` when not asked for).
    pub fn run_file(&self) -> Option<&Path> {
        self.run_file.as_ref().map(RunFile::path)
    }

    /// What to print at start: the token and where the run file is, and
    /// the warning of [`security::exposure_warning`] when bound to an
    /// address other machines can reach.
    pub fn banner(&self) -> String {
        let mut text = format!(
            "dashboard token: {} (required in X-Exoglove-Token on every POST)",
            self.token.as_hex()
        );
        if let Some(p) = self.run_file() {
            text.push_str(&format!("\nrun file: {}", p.display()));
        }
        if let Some(w) = security::exposure_warning(self.addr) {
            text.push('\n');
            text.push_str(&w);
        }
        text
    }

    /// Stops the server and waits for its thread: about two seconds at most
    /// (one for the WebSocket clients' close, one for a calibration still
    /// solving), usually a few milliseconds, a quarter second more when a
    /// client does not answer its close frame at once.
    pub fn shutdown(mut self) {
        self.stop_and_join();
    }

    fn stop_and_join(&mut self) {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(true);
        }
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
        // Gone once the server is: no client finds a dead server's token.
        self.run_file.take();
    }
}

impl Drop for ServerHandle {
    fn drop(&mut self) {
        self.stop_and_join();
    }
}

/// Starts the dashboard server on `config.bind` (whatever it is given: the
/// CLI defaults to `127.0.0.1`), feeding WebSocket clients from `hub` and
/// answering the wizard's API with `control`, and writes the run file.
///
/// The socket is bound before this returns, so a port in use is an
/// immediate [`ServerError::AddrInUse`]. The server runs on a thread of its
/// own with a two-worker tokio runtime.
pub fn serve(
    config: ServeConfig,
    hub: Hub,
    control: Arc<dyn Control>,
) -> Result<ServerHandle, ServerError> {
    serve_controls(config, hub, routes::Controls::One(control))
}

/// As [`serve`], for two gloves in one run: one server, one token, one
/// WebSocket stream carrying both hands (fed through [`Hub::for_hand`]
/// views of `hub`); `hands` are each hand's name (`left`, `right`) and
/// control, which every `/api/` request acting on a glove names
/// (`?hand=left`, see [`api`]); `commands` takes the WebSocket's haptics
/// commands for both hands.
///
/// # Panics
///
/// If `hands` is empty (a caller's error: there is nothing to serve).
pub fn serve_hands(
    config: ServeConfig,
    hub: Hub,
    hands: Vec<(exoglove_schema::Hand, Arc<dyn Control>)>,
    commands: Arc<dyn Commands>,
) -> Result<ServerHandle, ServerError> {
    assert!(!hands.is_empty(), "serve_hands: no hands to serve");
    serve_controls(config, hub, routes::Controls::Hands { hands, commands })
}

fn serve_controls(
    config: ServeConfig,
    hub: Hub,
    controls: routes::Controls,
) -> Result<ServerHandle, ServerError> {
    let bind = config.bind;
    let listener = std::net::TcpListener::bind(bind).map_err(|source| {
        if source.kind() == std::io::ErrorKind::AddrInUse {
            ServerError::AddrInUse { addr: bind }
        } else {
            ServerError::Bind { addr: bind, source }
        }
    })?;
    let addr = listener
        .local_addr()
        .map_err(|source| ServerError::Bind { addr: bind, source })?;
    listener
        .set_nonblocking(true)
        .map_err(|source| ServerError::Bind { addr: bind, source })?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .thread_name("exoglove-server")
        .enable_all()
        .build()
        .map_err(|source| ServerError::Runtime { source })?;
    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    // axum's graceful shutdown waits for HTTP connections only: an upgraded
    // WebSocket leaves its connection and lives on in a task of its own, so
    // the tasks are tracked here, or the runtime's shutdown would drop them
    // before they send their close frame.
    let clients = TaskTracker::new();
    let app = routes::router(routes::AppState {
        hub,
        controls: Arc::new(controls),
        stop: stop_rx.clone(),
        clients: clients.clone(),
        policy: Arc::new(HostPolicy::for_bound(addr)),
        token: Arc::new(config.token.clone()),
        ws_slots: Arc::new(ws::Slots::new()),
        calibration: Arc::new(tokio::sync::Semaphore::new(1)),
    });
    let thread = std::thread::Builder::new()
        .name("exoglove-server".into())
        .spawn(move || {
            runtime.block_on(async move {
                let listener = match tokio::net::TcpListener::from_std(listener) {
                    Ok(l) => l,
                    Err(e) => {
                        log!("exoglove-server: {e}");
                        return;
                    }
                };
                let mut stop = stop_rx;
                let result = axum::serve(listener, app)
                    .with_graceful_shutdown(async move {
                        let _ = stop.wait_for(|s| *s).await;
                    })
                    .await;
                if let Err(e) = result {
                    log!("exoglove-server: {e}");
                }
                // No new client can start now; wait for the connected ones
                // to close (they saw the stop signal too).
                clients.close();
                let _ = tokio::time::timeout(CLIENTS_GRACE, clients.wait()).await;
            });
            // A calibration still solving on a blocking thread is not waited for.
            runtime.shutdown_timeout(Duration::from_secs(1));
        })
        .map_err(|source| ServerError::Runtime { source })?;
    let mut handle = ServerHandle {
        addr,
        token: config.token,
        run_file: None,
        stop: Some(stop_tx),
        thread: Some(thread),
    };
    if let Some(dir) = &config.run_dir {
        let info = RunInfo {
            schema_version: runfile::RUN_FILE_SCHEMA_VERSION,
            url: handle.local_url(),
            token: handle.token.as_hex().to_owned(),
            device: config.device,
            pid: std::process::id(),
        };
        // On failure the handle is dropped, which stops the server.
        handle.run_file = Some(RunFile::create(dir, addr.port(), &info)?);
    }
    Ok(handle)
}
