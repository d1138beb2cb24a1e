//! # exoglove-server
//!
//! The dashboard server. Edge crate: it owns a tokio runtime on its own
//! thread, so that the synchronous pipeline only ever calls non-blocking
//! [`Hub`] methods.
//!
//! ```no_run
//! use exoglove_server::{serve, Control, Hub};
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
//! let server = serve("127.0.0.1:8080".parse()?, hub.clone(), std::sync::Arc::new(Pipeline))?;
//! println!("dashboard on {}", server.url());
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
//!   another origin is refused (403), so no other site can read the stream;
//! - `/api/...` the wizard's JSON endpoints, listed in [`api`].

pub mod api;
pub mod hub;
mod routes;

pub use api::{
    CalibrateRequest, CalibrateResponse, Control, ForcePauseRequest, Info, JointFit,
    PostureSamples, SaveProfileRequest, SaveProfileResponse, SimPlaceRequest,
};
pub use hub::{Hub, HubPublisher};

use std::net::SocketAddr;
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

/// A running server. Dropping it (or [`ServerHandle::shutdown`]) stops it:
/// WebSocket clients get a close frame (1001, going away), then the runtime
/// ends.
#[derive(Debug)]
pub struct ServerHandle {
    addr: SocketAddr,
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
    }
}

impl Drop for ServerHandle {
    fn drop(&mut self) {
        self.stop_and_join();
    }
}

/// Starts the dashboard server on `bind` (whatever it is given: the CLI
/// defaults to `127.0.0.1`), feeding WebSocket clients from `hub` and
/// answering the wizard's API with `control`.
///
/// The socket is bound before this returns, so a port in use is an
/// immediate [`ServerError::AddrInUse`]. The server runs on a thread of its
/// own with a two-worker tokio runtime.
pub fn serve(
    bind: SocketAddr,
    hub: Hub,
    control: Arc<dyn Control>,
) -> Result<ServerHandle, ServerError> {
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
        control,
        stop: stop_rx.clone(),
        clients: clients.clone(),
    });
    let thread = std::thread::Builder::new()
        .name("exoglove-server".into())
        .spawn(move || {
            runtime.block_on(async move {
                let listener = match tokio::net::TcpListener::from_std(listener) {
                    Ok(l) => l,
                    Err(e) => {
                        eprintln!("exoglove-server: {e}");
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
                    eprintln!("exoglove-server: {e}");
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
    Ok(ServerHandle {
        addr,
        stop: Some(stop_tx),
        thread: Some(thread),
    })
}
