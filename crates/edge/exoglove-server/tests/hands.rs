//! Two gloves on one server (`serve_hands`), over real loopback sockets:
//! one stream whose messages name their hand, every request acting on a
//! glove naming its hand, and the Host, Origin and token checks unchanged.

mod support;

use exoglove_publish::StillnessMsg;
use exoglove_publish::message::{HelloMsg, JointInfo, JointValue, SampleMsg, StatusMsg};
use exoglove_server::{
    CalibrateRequest, CalibrateResponse, Commands, Control, Hub, ServeConfig, ServerHandle, Token,
    serve_hands,
};
use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use support::{good, next_json, raw};

/// Records what reached it, as `HAND CALL`.
struct Hand {
    name: &'static str,
    calls: Arc<Mutex<Vec<String>>>,
}

impl Hand {
    fn log(&self, what: &str) {
        self.calls
            .lock()
            .unwrap()
            .push(format!("{} {what}", self.name));
    }
}

impl Control for Hand {
    fn calibrate(&self, _: CalibrateRequest) -> Result<CalibrateResponse, String> {
        self.log("calibrate");
        Ok(CalibrateResponse {
            joints: BTreeMap::new(),
        })
    }
    fn save_profile(&self, user: &str) -> Result<String, String> {
        self.log(&format!("save {user}"));
        Ok(format!("/profiles/{user}/hands/{}/p.json", self.name))
    }
    fn sim_place(&self, block_deg: f64) -> Result<(), String> {
        self.log(&format!("place {block_deg}"));
        Ok(())
    }
    fn stillness(&self) -> StillnessMsg {
        support::stillness()
    }
    fn simulated(&self) -> bool {
        true
    }
    fn stop(&self) -> Result<String, String> {
        self.log("stop");
        Ok("stopped".into())
    }
    fn rearm(&self) -> Result<String, String> {
        self.log("rearm");
        Ok("re-armed".into())
    }
}

struct Router(Arc<Mutex<Vec<String>>>);

impl Commands for Router {
    fn haptics(&self, client: &str, message: &str) -> String {
        self.0
            .lock()
            .unwrap()
            .push(format!("haptics {client} {message}"));
        r#"{"ack":null,"ok":true}"#.into()
    }
    fn haptics_closed(&self, _: &str) {}
}

fn token() -> Token {
    Token::from_bytes([0x7e; 16])
}

fn hello() -> HelloMsg {
    HelloMsg {
        schema_version: 1,
        software_version: "test".into(),
        device_id: None,
        firmware: None,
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

fn status() -> StatusMsg {
    StatusMsg {
        session: 1,
        haptics: None,
        connected: true,
        rate_hz: 1000.0,
        drops: 0,
        corrupt_frames: 0,
        latency_p50_us: 30.0,
        latency_p99_us: 70.0,
        latency_max_us: 120.0,
        reconnects: 0,
        note: None,
        stop_latched: false,
        watchdog_trips: 0,
    }
}

fn start() -> (ServerHandle, Hub, Arc<Mutex<Vec<String>>>) {
    let calls = Arc::new(Mutex::new(Vec::new()));
    let hub = Hub::new();
    let hands: Vec<(exoglove_core::Hand, Arc<dyn Control>)> = ["left", "right"]
        .into_iter()
        .map(|name| {
            let c: Arc<dyn Control> = Arc::new(Hand {
                name,
                calls: Arc::clone(&calls),
            });
            (exoglove_core::Hand::parse(name).unwrap(), c)
        })
        .collect();
    let config = ServeConfig::new("127.0.0.1:0".parse().unwrap(), token(), "a b").run_dir(None);
    let server = serve_hands(
        config,
        hub.clone(),
        hands,
        Arc::new(Router(Arc::clone(&calls))),
    )
    .unwrap();
    for h in ["left", "right"] {
        let h = exoglove_core::Hand::parse(h).unwrap();
        hub.for_hand(h).set_hello(hello());
        hub.for_hand(h).set_status(status());
    }
    (server, hub, calls)
}

fn post(addr: SocketAddr, path: &str, body: &str) -> (u16, String) {
    raw(addr, "POST", path, &good(addr, &token()), body)
}

fn taken(calls: &Mutex<Vec<String>>) -> Vec<String> {
    std::mem::take(&mut *calls.lock().unwrap())
}

#[test]
fn a_request_acts_on_the_hand_it_names_and_one_naming_none_is_refused() {
    let (server, _hub, calls) = start();
    let addr = server.local_addr();
    let (code, body) = post(addr, "/api/sim/place?hand=left", r#"{"block_deg":30}"#);
    assert_eq!(code, 200, "{body}");
    let (code, body) = post(addr, "/api/profile?hand=right", r#"{"user":"ada"}"#);
    assert_eq!(code, 200, "{body}");
    assert!(body.contains("hands/right"), "{body}");
    let (code, body) = post(addr, "/api/rearm?hand=left", "{}");
    assert_eq!(code, 200, "{body}");
    assert_eq!(
        taken(&calls),
        ["left place 30", "right save ada", "left rearm"]
    );
    // No hand, or one not in the run: refused naming the hands; nothing reached a hand.
    for path in [
        "/api/sim/place",
        "/api/sim/place?hand=both",
        "/api/sim/place?hand=",
    ] {
        let (code, body) = post(addr, path, r#"{"block_deg":30}"#);
        assert_eq!(code, 400, "{path}: {body}");
        assert!(
            body.contains("?hand=left") && body.contains("?hand=right"),
            "{body}"
        );
    }
    for path in [
        "/api/rearm",
        "/api/profile",
        "/api/calibrate",
        "/api/force/pause",
    ] {
        let (code, body) = post(addr, path, "{}");
        assert_eq!(code, 400, "{path}: {body}");
    }
    assert!(taken(&calls).is_empty());
    // The info lists the hands.
    let (code, body) = raw(addr, "GET", "/api/info", &format!("Host: {addr}\r\n"), "");
    assert_eq!(code, 200);
    let info: serde_json::Value = serde_json::from_str(&body).unwrap();
    assert_eq!(info["hands"], serde_json::json!(["left", "right"]));
    assert_eq!(info["simulated"], true);
}

#[test]
fn a_stop_naming_no_hand_stops_both_and_one_naming_a_hand_stops_that_one() {
    let (server, _hub, calls) = start();
    let addr = server.local_addr();
    let (code, body) = post(addr, "/api/stop", "");
    assert_eq!(code, 200, "{body}");
    assert!(
        body.contains("left: stopped") && body.contains("right: stopped"),
        "{body}"
    );
    assert_eq!(taken(&calls), ["left stop", "right stop"]);
    let (code, body) = post(addr, "/api/stop?hand=right", "");
    assert_eq!(code, 200, "{body}");
    assert_eq!(taken(&calls), ["right stop"]);
}

#[test]
fn the_host_origin_and_token_checks_hold_for_every_hand() {
    let (server, _hub, calls) = start();
    let addr = server.local_addr();
    let port = addr.port();
    let no_token = format!("Host: {addr}\r\nContent-Type: application/json\r\n");
    let wrong = format!(
        "{no_token}X-Exoglove-Token: {}\r\n",
        Token::from_bytes([0x7d; 16]).as_hex()
    );
    let foreign = format!(
        "Host: evil.example:{port}\r\nContent-Type: application/json\r\nX-Exoglove-Token: {}\r\n",
        token().as_hex()
    );
    let cross = format!("{}Origin: http://evil.example\r\n", good(addr, &token()));
    for hand in ["left", "right"] {
        for (path, body) in [
            (format!("/api/sim/place?hand={hand}"), r#"{"block_deg":30}"#),
            (format!("/api/stop?hand={hand}"), ""),
            ("/api/stop".to_owned(), ""),
            (format!("/api/rearm?hand={hand}"), "{}"),
        ] {
            for h in [&no_token, &wrong, &foreign, &cross] {
                let (code, answer) = raw(addr, "POST", &path, h, body);
                assert_eq!(code, 403, "{path} with {h:?}: {answer}");
            }
        }
    }
    assert!(taken(&calls).is_empty());
}

#[test]
fn one_stream_carries_both_hands_each_message_naming_its_hand() {
    let (server, hub, calls) = start();
    let addr = server.local_addr();
    let mut ws = support::ws(addr, "");
    // Both hellos (joints named with the hand), then both statuses.
    let greeting: Vec<serde_json::Value> = (0..4).map(|_| next_json(&mut ws)).collect();
    let kinds: Vec<(String, String)> = greeting
        .iter()
        .map(|m| {
            (
                m["type"].as_str().unwrap().to_owned(),
                m["hand"].as_str().unwrap().to_owned(),
            )
        })
        .collect();
    assert_eq!(
        kinds,
        [
            ("hello".into(), "left".into()),
            ("hello".into(), "right".into()),
            ("status".into(), "left".into()),
            ("status".into(), "right".into())
        ]
    );
    assert_eq!(greeting[0]["joints"][0]["name"], "left.index.pip");
    assert_eq!(greeting[1]["joints"][0]["name"], "right.index.pip");
    // A sample of each hand, tagged; the names as the hand's stage made them.
    for (h, seq) in [("left", 7u32), ("right", 8)] {
        let mut joints = BTreeMap::new();
        joints.insert(
            format!("{h}.index.pip"),
            JointValue {
                theta_rad: 0.5,
                alpha_rad: 1.4,
                ok: true,
            },
        );
        let s = SampleMsg {
            session: 1,
            seq,
            device_time_us: u64::from(seq) * 1000,
            capture_ns: 1,
            publish_ns: 2,
            joints,
            forces_n: vec![],
            force: None,
        };
        hub.for_hand(exoglove_core::Hand::parse(h).unwrap())
            .publish_str(&exoglove_publish::message::sample_json(&s));
    }
    for (h, seq) in [("left", 7), ("right", 8)] {
        let m: serde_json::Value = next_json(&mut ws);
        assert_eq!(m["type"], "sample");
        assert_eq!(m["hand"], h);
        assert_eq!(m["seq"], seq);
        assert!(m["joints"][format!("{h}.index.pip")].is_object(), "{m}");
    }
    // A haptics command on the WebSocket goes to the run's one router.
    ws.send(tungstenite::Message::Text(r#"{"op":"release"}"#.into()))
        .unwrap();
    assert_eq!(next_json::<serde_json::Value>(&mut ws)["ok"], true);
    let c = taken(&calls);
    assert!(
        c.len() == 1 && c[0].starts_with("haptics ws #") && c[0].ends_with(r#"{"op":"release"}"#),
        "{c:?}"
    );
}
