//! The server over real loopback sockets: assets, WebSocket stream, API.

mod support;

use exoglove_publish::message::sample_json;
use exoglove_publish::{
    HelloMsg, JointInfo, JointValue, Message, Publisher, SampleMsg, StatusMsg, StillnessMsg,
};
use exoglove_server::{
    CalibrateRequest, CalibrateResponse, Control, Hub, JointFit, ServeConfig, ServerError, Token,
    serve,
};
use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use support::{Ws, ws};
use tungstenite::Message as WsMessage;

#[derive(Default)]
struct MockControl {
    calls: Mutex<Vec<String>>,
}

impl Control for MockControl {
    fn calibrate(&self, request: CalibrateRequest) -> Result<CalibrateResponse, String> {
        self.calls.lock().unwrap().push(format!(
            "calibrate {:?}",
            request.joints.keys().collect::<Vec<_>>()
        ));
        if request.joints.contains_key("index.dip") {
            return Err("index.dip: the postures do not fit any linkage".into());
        }
        let joints = request
            .joints
            .iter()
            .map(|(name, postures)| {
                (
                    name.clone(),
                    JointFit {
                        e_max_deg: 0.12,
                        residuals_deg: postures.iter().map(|p| p.alpha_deg[0] * 1e-3).collect(),
                        h_mm: [22.0, 7.0, 25.0, 10.5],
                        r1_mm: 23.09,
                        r2_mm: 27.12,
                        phi_deg: 139.57,
                        expected_rms_deg: None,
                        expected_rms_p90_deg: None,
                    },
                )
            })
            .collect();
        Ok(CalibrateResponse { joints })
    }

    fn save_profile(&self, user: &str) -> Result<String, String> {
        self.calls.lock().unwrap().push(format!("save {user}"));
        Ok(format!("/profiles/{user}.json"))
    }

    fn sim_place(&self, block_deg: f64) -> Result<(), String> {
        self.calls
            .lock()
            .unwrap()
            .push(format!("place {block_deg}"));
        Ok(())
    }

    fn simulated(&self) -> bool {
        true
    }

    fn stillness(&self) -> StillnessMsg {
        FAKE_STILLNESS
    }

    fn pause_force_feedback(&self, for_s: f64) -> Result<(), String> {
        self.calls.lock().unwrap().push(format!("pause {for_s}"));
        Ok(())
    }
}

/// A Control with every default: no simulator, no force-feedback pause.
struct Bare;

impl Control for Bare {
    fn calibrate(&self, _: CalibrateRequest) -> Result<CalibrateResponse, String> {
        Err("no".into())
    }
    fn save_profile(&self, _: &str) -> Result<String, String> {
        Err("no".into())
    }
    fn sim_place(&self, _: f64) -> Result<(), String> {
        Err("no".into())
    }
    fn stillness(&self) -> StillnessMsg {
        FAKE_STILLNESS
    }
}

/// Thresholds no pipeline uses, so that a test sees they come from Control.
const FAKE_STILLNESS: StillnessMsg = StillnessMsg {
    window_ms: 250.0,
    sd_max_deg: 0.35,
    min_settle_ms: 125.0,
};

fn hello() -> HelloMsg {
    HelloMsg {
        schema_version: 1,
        software_version: "test".into(),
        device_id: Some("ab".into()),
        firmware: Some("1.0.0".into()),
        joints: vec![JointInfo {
            name: "index.pip".into(),
            l1_mm: 30.0,
            h_mm: [22.0, 7.0, 25.0, 10.5],
            calibrated: false,
            e_max_deg: None,
        }],
        phalanx_mm: BTreeMap::new(),
        handedness: None,
    }
}

fn status(connected: bool) -> StatusMsg {
    StatusMsg {
        session: 1,
        haptics: None,
        connected,
        rate_hz: 1000.0,
        drops: 1,
        corrupt_frames: 2,
        latency_p50_us: 30.0,
        latency_p99_us: 70.0,
        latency_max_us: 120.0,
        reconnects: 0,
        note: None,
        stop_latched: false,
        watchdog_trips: 0,
    }
}

fn sample(seq: u32) -> SampleMsg {
    let mut joints = BTreeMap::new();
    joints.insert(
        "index.pip".to_owned(),
        JointValue {
            theta_rad: 0.5,
            alpha_rad: 1.4,
            ok: true,
        },
    );
    SampleMsg {
        session: 1,
        seq,
        device_time_us: u64::from(seq) * 1000,
        capture_ns: 1,
        publish_ns: 2,
        joints,
        forces_n: vec![],
        force: None,
    }
}

/// The token of every test server here.
fn token() -> Token {
    Token::from_bytes([0x5a; 16])
}

/// Serving on `addr` with [`token`], no run file.
fn config(addr: SocketAddr) -> ServeConfig {
    ServeConfig::new(addr, token(), "test").run_dir(None)
}

fn start() -> (exoglove_server::ServerHandle, Hub, Arc<MockControl>) {
    let hub = Hub::new();
    hub.set_hello(hello());
    hub.set_status(status(true));
    let control = Arc::new(MockControl::default());
    let server = serve(
        config("127.0.0.1:0".parse().unwrap()),
        hub.clone(),
        control.clone(),
    )
    .unwrap();
    (server, hub, control)
}

/// A minimal HTTP/1.1 exchange that passes every check; returns (status
/// code, headers, body).
fn http(addr: SocketAddr, method: &str, path: &str, body: Option<&str>) -> (u16, String, String) {
    support::http(
        addr,
        method,
        path,
        &support::good(addr, &token()),
        body.unwrap_or(""),
    )
}

fn next_message(socket: &mut Ws) -> Message {
    support::next_json(socket)
}

#[test]
fn the_dashboard_is_served_from_the_binary() {
    let (server, _hub, _) = start();
    let addr = server.local_addr();
    let (code, head, body) = http(addr, "GET", "/", None);
    assert_eq!(code, 200);
    assert!(
        head.to_ascii_lowercase()
            .contains("content-type: text/html"),
        "{head}"
    );
    assert!(body.contains("<script src=\"/app.js\">"));
    assert!(
        !body.contains("https://"),
        "no CDN: the page loads nothing from elsewhere"
    );
    let (code, head, js) = http(addr, "GET", "/app.js", None);
    assert_eq!(code, 200);
    assert!(head.to_ascii_lowercase().contains("text/javascript"));
    assert!(js.contains("function linkagePoints"));
    assert!(
        !js.contains("https://") && !js.contains("import "),
        "no remote or module imports"
    );
    // Every script the page loads is served, as JavaScript, with no remote
    // or module imports.
    let scripts: Vec<&str> = body
        .split("<script src=\"")
        .skip(1)
        .filter_map(|s| s.split('"').next())
        .collect();
    assert!(scripts.len() >= 2 && scripts[0] == "/app.js", "{scripts:?}");
    assert_eq!(scripts.last(), Some(&"/js/main.js"), "main.js runs last");
    for path in scripts {
        let (code, head, js) = http(addr, "GET", path, None);
        assert_eq!(code, 200, "{path}");
        assert!(
            head.to_ascii_lowercase().contains("text/javascript"),
            "{path}: {head}"
        );
        assert!(
            !js.contains("https://") && !js.contains("import "),
            "{path}: no remote or module imports"
        );
    }
    assert_eq!(http(addr, "GET", "/style.css", None).0, 200);
    assert_eq!(http(addr, "GET", "/favicon.svg", None).0, 200);
    assert_eq!(http(addr, "GET", "/nope", None).0, 404);
    assert!(server.url().starts_with("http://127.0.0.1:"));
}

#[test]
fn a_client_gets_hello_then_status_then_the_stream() {
    let (server, hub, _) = start();
    let mut client = ws(server.local_addr(), "");
    assert_eq!(next_message(&mut client), Message::Hello(hello()));
    assert_eq!(next_message(&mut client), Message::Status(status(true)));
    // The pipeline side, through the Publisher impl.
    let mut publisher = hub.publisher();
    assert_eq!(publisher.name(), "websocket");
    for seq in 0..5 {
        let s = sample(seq);
        publisher.publish(&s, &sample_json(&s)).unwrap();
    }
    for seq in 0..5 {
        assert_eq!(next_message(&mut client), Message::Sample(sample(seq)));
    }
    // Status and a new hello (calibration changed) reach connected clients.
    hub.set_status(status(false));
    assert_eq!(next_message(&mut client), Message::Status(status(false)));
    let mut h = hello();
    h.joints[0].calibrated = true;
    h.joints[0].e_max_deg = Some(0.2);
    hub.set_hello(h.clone());
    assert_eq!(next_message(&mut client), Message::Hello(h));
    assert_eq!(hub.clients(), 1);
    assert_eq!(hub.samples_published(), 5);
}

#[test]
fn max_rate_thins_samples_but_not_status() {
    let (server, hub, _) = start();
    // 0.01 Hz: one sample per 100 s, so only the first of a burst goes out.
    let mut client = ws(server.local_addr(), "?max_rate_hz=0.01");
    next_message(&mut client);
    next_message(&mut client);
    for seq in 0..50 {
        hub.publish_json(sample_json(&sample(seq)).into());
    }
    hub.set_status(status(false));
    assert_eq!(next_message(&mut client), Message::Sample(sample(0)));
    assert_eq!(next_message(&mut client), Message::Status(status(false)));
}

#[test]
fn a_client_that_does_not_read_lags_and_never_blocks_the_pipeline() {
    let hub = Hub::with_capacity(16);
    hub.set_hello(hello());
    let server = serve(
        config("127.0.0.1:0".parse().unwrap()),
        hub.clone(),
        Arc::new(MockControl::default()),
    )
    .unwrap();
    let mut client = ws(server.local_addr(), "");
    next_message(&mut client);
    // Large samples, many more than the socket buffers and the ring hold,
    // while the client reads nothing: every call returns at once.
    let mut big = sample(0);
    big.forces_n = vec![1.0; 4000];
    let json: Arc<str> = sample_json(&big).into();
    for _ in 0..20_000 {
        hub.publish_json(json.clone());
    }
    // The client catches up: it was sent hello again after lagging.
    let mut saw_hello_again = false;
    // (What the socket buffers held comes first: a few megabytes on loopback.)
    for _ in 0..5_000 {
        if matches!(next_message(&mut client), Message::Hello(_)) {
            saw_hello_again = true;
            break;
        }
    }
    assert!(saw_hello_again);
    assert!(hub.lagged_messages() > 0);
}

#[test]
fn a_websocket_from_another_origin_is_refused() {
    let (server, _, _) = start();
    let addr = server.local_addr();
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let req = format!(
        "GET /ws HTTP/1.1\r\nHost: {addr}\r\nOrigin: http://evil.example\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n"
    );
    s.write_all(req.as_bytes()).unwrap();
    let mut buf = [0u8; 512];
    let n = s.read(&mut buf).unwrap();
    let head = String::from_utf8_lossy(&buf[..n]);
    assert!(head.starts_with("HTTP/1.1 403"), "{head}");
    // The same origin is fine.
    let mut ok = TcpStream::connect(addr).unwrap();
    ok.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let req = req.replace("http://evil.example", &format!("http://{addr}"));
    ok.write_all(req.as_bytes()).unwrap();
    let n = ok.read(&mut buf).unwrap();
    assert!(String::from_utf8_lossy(&buf[..n]).starts_with("HTTP/1.1 101"));
}

#[test]
fn the_wizard_api_reaches_control_and_checks_its_input() {
    let (server, _, control) = start();
    let addr = server.local_addr();
    let (code, _, body) = http(addr, "GET", "/api/info", None);
    assert_eq!(code, 200);
    let info: serde_json::Value = serde_json::from_str(&body).unwrap();
    assert_eq!(info["simulated"], true);
    // The wizard's stillness thresholds are the pipeline's, in named units.
    let still: StillnessMsg = serde_json::from_value(info["stillness"].clone()).unwrap();
    assert_eq!(still, FAKE_STILLNESS);

    let req = r#"{"joints":{"index.pip":[{"theta_deg":0,"alpha_deg":[34.4,34.5]},{"theta_deg":30,"alpha_deg":[58.3]}]}}"#;
    let (code, _, body) = http(addr, "POST", "/api/calibrate", Some(req));
    assert_eq!(code, 200, "{body}");
    let resp: CalibrateResponse = serde_json::from_str(&body).unwrap();
    let fit = &resp.joints["index.pip"];
    assert!((fit.e_max_deg - 0.12).abs() < 1e-12);
    assert_eq!(fit.residuals_deg.len(), 2);
    assert!((fit.residuals_deg[1] - 0.0583).abs() < 1e-12);

    // Control's refusal: 422 with its message.
    let bad = r#"{"joints":{"index.dip":[{"theta_deg":0,"alpha_deg":[1]}]}}"#;
    let (code, _, body) = http(addr, "POST", "/api/calibrate", Some(bad));
    assert_eq!(code, 422);
    assert!(body.contains("do not fit"), "{body}");
    // Checked before Control: no joints, no samples, unknown fields.
    for bad in [
        r#"{"joints":{}}"#,
        r#"{"joints":{"index.pip":[]}}"#,
        r#"{"joints":{"index.pip":[{"theta_deg":0,"alpha_deg":[]}]}}"#,
    ] {
        let (code, _, body) = http(addr, "POST", "/api/calibrate", Some(bad));
        assert_eq!(code, 400, "{bad}: {body}");
        assert!(body.contains("\"error\""));
    }
    let (code, _, _) = http(
        addr,
        "POST",
        "/api/calibrate",
        Some(r#"{"joints":{},"x":1}"#),
    );
    assert!((400..500).contains(&code));

    let (code, _, body) = http(addr, "POST", "/api/profile", Some(r#"{"user":"ada"}"#));
    assert_eq!(code, 200);
    assert!(body.contains("/profiles/ada.json"));
    let (code, _, _) = http(addr, "POST", "/api/profile", Some(r#"{"user":"../etc"}"#));
    assert_eq!(code, 400);

    assert_eq!(
        http(addr, "POST", "/api/sim/place", Some(r#"{"block_deg":60}"#)).0,
        200
    );
    assert_eq!(
        http(addr, "POST", "/api/sim/place", Some(r#"{"block_deg":-5}"#)).0,
        400
    );
    // sim_release has a default: not supported.
    assert_eq!(http(addr, "POST", "/api/sim/release", Some("{}")).0, 422);

    // Pausing force feedback for the wizard: a lease in seconds, 0 resumes.
    assert_eq!(
        http(addr, "POST", "/api/force/pause", Some(r#"{"for_s":30}"#)).0,
        200
    );
    assert_eq!(
        http(addr, "POST", "/api/force/pause", Some(r#"{"for_s":0}"#)).0,
        200
    );
    for bad in [r#"{"for_s":-1}"#, r#"{"for_s":301}"#, r#"{"for_s":1e400}"#] {
        let (code, _, body) = http(addr, "POST", "/api/force/pause", Some(bad));
        assert!((400..500).contains(&code), "{bad}: {code} {body}");
    }

    let calls = control.calls.lock().unwrap().clone();
    assert_eq!(
        calls,
        [
            "calibrate [\"index.pip\"]",
            "calibrate [\"index.dip\"]",
            "save ada",
            "place 60",
            "pause 30",
            "pause 0"
        ]
    );
}

#[test]
fn a_pipeline_that_cannot_pause_force_feedback_says_so() {
    let server = serve(
        config("127.0.0.1:0".parse().unwrap()),
        Hub::new(),
        Arc::new(Bare),
    )
    .unwrap();
    let (code, _, body) = http(
        server.local_addr(),
        "POST",
        "/api/force/pause",
        Some(r#"{"for_s":30}"#),
    );
    assert_eq!(code, 422);
    assert!(body.contains("cannot pause force feedback"), "{body}");
    let (_, _, info) = http(server.local_addr(), "GET", "/api/info", None);
    assert!(info.contains("\"simulated\":false"), "{info}");
}

#[test]
fn a_port_in_use_is_a_clear_error() {
    let (server, _, _) = start();
    let err = serve(
        config(server.local_addr()),
        Hub::new(),
        Arc::new(MockControl::default()),
    )
    .unwrap_err();
    assert!(matches!(err, ServerError::AddrInUse { addr } if addr == server.local_addr()));
    let text = err.to_string();
    assert!(
        text.contains("already in use") && text.contains(&server.local_addr().to_string()),
        "{text}"
    );
}

#[test]
fn shutdown_closes_clients_and_frees_the_port() {
    let (server, _, _) = start();
    let addr = server.local_addr();
    let mut client = ws(addr, "");
    next_message(&mut client);
    next_message(&mut client);
    let t = std::time::Instant::now();
    server.shutdown();
    // The client is told the server is going away (1001), and fast: a
    // server that kept the client open, or dropped it without a close
    // frame, fails here.
    let closed = loop {
        match client.read() {
            Ok(WsMessage::Close(frame)) => break frame.map(|f| u16::from(f.code)),
            Ok(_) => {}
            Err(e) => panic!("connection ended without a close frame: {e}"),
        }
    };
    assert_eq!(closed, Some(1001), "close code");
    assert!(
        t.elapsed() < std::time::Duration::from_secs(15),
        "client not closed for {:?}",
        t.elapsed()
    );
    // The port is free again.
    let again = serve(config(addr), Hub::new(), Arc::new(MockControl::default())).unwrap();
    again.shutdown();
}
