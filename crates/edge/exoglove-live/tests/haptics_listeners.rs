//! The haptics listeners on loopback: JSON lines (several per datagram,
//! each answered), OSC (messages and bundles), a non-loopback address
//! refused, and nothing accepted without the token.

use exoglove_core::JointName;
use exoglove_haptics::{Haptics, JointInfo};
use exoglove_live::haptics::{HapticsHub, HapticsListener, Wire};
use rosc::{OscBundle, OscMessage, OscPacket, OscTime, OscType};
use serde_json::Value;
use std::net::UdpSocket;
use std::time::Duration;

fn hub() -> HapticsHub {
    let hub = HapticsHub::default();
    let joints = ["index.mp", "index.pip"]
        .iter()
        .map(|n| JointInfo {
            name: JointName::parse(n).unwrap(),
            max_force_n: 12.0,
            max_torque_nmm: 300.0,
        })
        .collect();
    hub.install(Haptics::new(joints, Some("tok".into())));
    hub.set_time(5_000);
    hub
}

fn client(l: &HapticsListener) -> UdpSocket {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    s.connect(l.local_addr()).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    s
}

fn answers(s: &UdpSocket) -> Vec<Value> {
    let mut buf = vec![0u8; 65_536];
    let n = s.recv(&mut buf).unwrap();
    std::str::from_utf8(&buf[..n])
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn json_lines_are_answered_one_line_each() {
    let hub = hub();
    let l = HapticsListener::bind("127.0.0.1:0".parse().unwrap(), Wire::JsonLines, hub.clone())
        .unwrap();
    let s = client(&l);
    s.send(
        b"{\"op\":\"claim\",\"client\":\"t\",\"token\":\"tok\",\"id\":1}\n\n{\"op\":\"force\",\"joint\":\"index.pip\",\"force_n\":2,\"token\":\"tok\",\"id\":2}\n{\"op\":\"force\",\"joint\":\"index.pip\",\"force_n\":2,\"id\":3}\n",
    )
    .unwrap();
    let a = answers(&s);
    assert_eq!(a.len(), 3, "{a:?}");
    assert_eq!(a[0]["ok"], true);
    assert_eq!(a[1]["ok"], true);
    assert_eq!(a[2]["code"], "bad_token");
    assert!(hub.holder().unwrap().starts_with("t (udp 127.0.0.1:"));
}

#[test]
fn osc_messages_and_bundles_are_decoded_like_json() {
    let hub = hub();
    let l = HapticsListener::bind("127.0.0.1:0".parse().unwrap(), Wire::Osc, hub.clone()).unwrap();
    let s = client(&l);
    let msg = |addr: &str, args: Vec<OscType>| {
        OscPacket::Message(OscMessage {
            addr: addr.into(),
            args,
        })
    };
    let claim = msg(
        "/exoglove/haptics/claim",
        vec![OscType::String("tok".into()), OscType::String("osc".into())],
    );
    s.send(&rosc::encoder::encode(&claim).unwrap()).unwrap();
    assert_eq!(answers(&s)[0]["ok"], true);
    let bundle = OscPacket::Bundle(OscBundle {
        timetag: OscTime {
            seconds: 0,
            fractional: 1,
        },
        content: vec![
            msg(
                "/exoglove/haptics/force/index/pip",
                vec![
                    OscType::String("tok".into()),
                    OscType::Float(3.0),
                    OscType::Int(200),
                ],
            ),
            msg(
                "/exoglove/haptics/force/index/pip",
                vec![OscType::String("tok".into()), OscType::Float(f32::NAN)],
            ),
            msg(
                "/exoglove/haptics/brake/index/mp",
                vec![OscType::String("tok".into()), OscType::Int(1)],
            ),
            msg(
                "/exoglove/haptics/curl_limit/index",
                vec![OscType::String("tok".into()), OscType::Float(40.0)],
            ),
            msg("/exoglove/other", vec![]),
        ],
    });
    s.send(&rosc::encoder::encode(&bundle).unwrap()).unwrap();
    let a = answers(&s);
    assert_eq!(a.len(), 5, "{a:?}");
    assert_eq!(a[0]["ok"], true, "{a:?}");
    assert_eq!(a[0]["expires_us"], 205_000);
    assert_eq!(a[1]["ok"], false);
    assert_eq!(a[2]["ok"], true, "{a:?}");
    assert_eq!(a[3]["ok"], true, "{a:?}");
    assert_eq!(a[4]["code"], "unknown_op");
    assert!(hub.holder().unwrap().starts_with("osc "));
}

#[test]
fn a_non_loopback_address_is_refused() {
    let e = HapticsListener::bind("0.0.0.0:0".parse().unwrap(), Wire::JsonLines, hub())
        .err()
        .unwrap();
    assert!(e.to_string().contains("loopback"), "{e}");
}

#[test]
fn without_a_force_loop_every_command_is_refused_saying_so() {
    let hub = HapticsHub::default();
    let a = hub.handle("x", br#"{"op":"claim","client":"c","token":"tok"}"#);
    assert_eq!(a.code, Some(exoglove_haptics::Code::Inhibited));
    assert!(a.reason.unwrap().contains("--force-feedback"));
}
