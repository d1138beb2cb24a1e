//! Haptics commands as text messages on `/ws`: answered on the same
//! socket, token checked by the command model, one holder at a time, and a
//! closed socket ends its claim.

mod support;

use exoglove_core::JointName;
use exoglove_haptics::{Haptics, JointInfo};
use exoglove_live::haptics::HapticsHub;
use exoglove_publish::StillnessMsg;
use exoglove_server::{
    CalibrateRequest, CalibrateResponse, Control, Hub, ServeConfig, ServerHandle, Token, serve,
};
use serde_json::Value;
use std::sync::Arc;
use std::time::Duration;
use support::{Ws, ws};

struct WithHaptics(HapticsHub);

impl Control for WithHaptics {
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
        support::stillness()
    }
    fn haptics(&self, client: &str, message: &str) -> String {
        self.0.handle(client, message.as_bytes()).to_json()
    }
    fn haptics_closed(&self, client: &str) {
        self.0.disconnect(client);
    }
}

const TOKEN: &str = "11111111111111111111111111111111";

fn start() -> (ServerHandle, HapticsHub) {
    let hub = HapticsHub::default();
    let joints = vec![JointInfo {
        name: JointName::parse("index.pip").unwrap(),
        max_force_n: 12.0,
        max_torque_nmm: 300.0,
    }];
    hub.install(Haptics::new(joints, Some(TOKEN.into())));
    hub.set_time(1000);
    let config = ServeConfig::new(
        "127.0.0.1:0".parse().unwrap(),
        Token::from_bytes([0x11; 16]),
        "test",
    )
    .run_dir(None);
    let s = serve(config, Hub::new(), Arc::new(WithHaptics(hub.clone()))).unwrap();
    (s, hub)
}

/// Sends `msg` and returns the first answer (a message with `ack`).
fn ask(ws: &mut Ws, msg: &str) -> Value {
    ws.send(tungstenite::Message::Text(msg.into())).unwrap();
    loop {
        if let tungstenite::Message::Text(t) = ws.read().unwrap() {
            let v: Value = serde_json::from_str(t.as_str()).unwrap();
            if v.get("ack").is_some() {
                return v;
            }
        }
    }
}

#[test]
fn websocket_haptics_commands_are_answered_owned_and_released_on_close() {
    let (server, hub) = start();
    let addr = server.local_addr();
    let mut a = ws(addr, "");
    let r = ask(&mut a, r#"{"op":"claim","client":"unity","id":1}"#);
    assert_eq!(r["code"], "bad_token", "{r}");
    let r = ask(
        &mut a,
        &format!(r#"{{"op":"claim","client":"unity","id":2,"token":"{TOKEN}"}}"#),
    );
    assert_eq!(r["ok"], true, "{r}");
    assert_eq!(r["ack"], 2);
    let r = ask(
        &mut a,
        &format!(r#"{{"op":"force","joint":"index.pip","force_n":1e9,"token":"{TOKEN}"}}"#),
    );
    assert_eq!(r["code"], "out_of_range", "{r}");
    let r = ask(
        &mut a,
        &format!(r#"{{"op":"force","joint":"index.pip","force_n":2.5,"token":"{TOKEN}"}}"#),
    );
    assert_eq!(r["ok"], true, "{r}");
    let mut b = ws(addr, "");
    let r = ask(
        &mut b,
        &format!(r#"{{"op":"claim","client":"other","token":"{TOKEN}"}}"#),
    );
    assert_eq!(r["code"], "held", "{r}");
    assert!(
        r["holder"].as_str().unwrap().starts_with("unity (ws #"),
        "{r}"
    );
    assert!(hub.holder().is_some());
    a.close(None).unwrap();
    // The server notices the close and ends the claim.
    let t = std::time::Instant::now();
    while hub.holder().is_some() && t.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(hub.holder().is_none(), "the closed socket's claim ended");
    let r = ask(
        &mut b,
        &format!(r#"{{"op":"claim","client":"other","token":"{TOKEN}"}}"#),
    );
    assert_eq!(r["ok"], true, "{r}");
    server.shutdown();
}
