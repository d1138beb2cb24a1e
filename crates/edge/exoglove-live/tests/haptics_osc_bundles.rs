//! Malformed OSC bundles are answered: one `bad_osc` refusal naming what
//! is wrong, and nothing of the packet applied (decoded directly, through
//! the two-glove router, and over a real loopback listener).

use exoglove_core::JointName;
use exoglove_haptics::{Code, Haptics, JointInfo};
use exoglove_live::haptics::{HapticsHub, HapticsListener, Wire};
use exoglove_live::haptics_hands::HandsRouter;
use exoglove_live::haptics_osc::{MAX_BUNDLE_DEPTH, decode_osc};
use rosc::{OscMessage, OscPacket, OscType};
use serde_json::Value;
use std::net::UdpSocket;
use std::time::Duration;

fn force_message() -> Vec<u8> {
    rosc::encoder::encode(&OscPacket::Message(OscMessage {
        addr: "/exoglove/haptics/force/index/pip".into(),
        args: vec![OscType::String("tok".into()), OscType::Float(3.0)],
    }))
    .unwrap()
}

fn header() -> Vec<u8> {
    let mut b = b"#bundle\0".to_vec();
    b.extend_from_slice(&[0, 0, 0, 0, 0, 0, 0, 1]);
    b
}

/// A bundle of a good message, then an element of size `size` with `tail`
/// bytes after its size.
fn with_element(size: u32, tail: usize) -> Vec<u8> {
    let m = force_message();
    let mut b = header();
    b.extend_from_slice(&u32::try_from(m.len()).unwrap().to_be_bytes());
    b.extend_from_slice(&m);
    b.extend_from_slice(&size.to_be_bytes());
    b.extend(std::iter::repeat_n(0u8, tail));
    b
}

/// 1 000 bundles, each the only element of the one around it, cut at 4 096 bytes.
fn nested() -> Vec<u8> {
    let mut inner = force_message();
    for _ in 0..1000 {
        let mut b = header();
        b.extend_from_slice(&u32::try_from(inner.len()).unwrap().to_be_bytes());
        b.extend_from_slice(&inner);
        inner = b;
    }
    inner.truncate(4096);
    inner
}

/// As many bundles, each the only element of the one around it, as fit 4 096 bytes.
fn nested_whole() -> Vec<u8> {
    let mut inner = force_message();
    while inner.len() + 20 <= 4096 {
        let mut b = header();
        b.extend_from_slice(&u32::try_from(inner.len()).unwrap().to_be_bytes());
        b.extend_from_slice(&inner);
        inner = b;
    }
    inner
}

fn cases() -> Vec<(&'static str, Vec<u8>, &'static str)> {
    vec![
        (
            "size 0x7fffffff",
            with_element(0x7fff_ffff, 8),
            "past the end",
        ),
        ("size -1", with_element(0xffff_ffff, 8), "negative"),
        ("size i32::MIN", with_element(0x8000_0000, 8), "negative"),
        ("size past the end", with_element(64, 20), "past the end"),
        ("size 0", with_element(0, 8), "positive multiple of 4"),
        (
            "size 0x7ffffffc",
            with_element(0x7fff_fffc, 8),
            "past the end",
        ),
        ("size 6", with_element(6, 8), "positive multiple of 4"),
        (
            "a size cut short",
            with_element(16, 0)[..].split_last().unwrap().1.to_vec(),
            "too few",
        ),
        ("an empty bundle", header(), "empty"),
        (
            "a short bundle",
            header()[..12].to_vec(),
            "shorter than its header",
        ),
        (
            "1000 nested bundles cut at 4096 bytes",
            nested(),
            "past the end",
        ),
        (
            "nested bundles that fit 4096 bytes",
            nested_whole(),
            "nested deeper",
        ),
        ("not OSC", b"\xff\xfe not osc".to_vec(), "not an OSC packet"),
        (
            "bytes after a message",
            [force_message(), vec![0, 0, 0, 0]].concat(),
            "after its end",
        ),
    ]
}

#[test]
fn every_malformed_bundle_gets_one_bad_osc_refusal_naming_it() {
    for (what, bytes, says) in cases() {
        let out = decode_osc(&bytes);
        assert_eq!(out.len(), 1, "{what}: {out:?}");
        let r = out[0].as_ref().expect_err(what);
        assert_eq!(r.code, Code::BadOsc, "{what}: {r:?}");
        assert!(r.reason.contains(says), "{what}: {}", r.reason);
    }
}

#[test]
fn the_refusal_reads_as_the_docs_show_it() {
    let out = decode_osc(&with_element(0x7fff_ffff, 8));
    let r = out[0].as_ref().unwrap_err();
    assert_eq!(
        r.reason,
        "bundle element at byte 68: size 2147483647 runs past the end of the packet (8 bytes left)"
    );
}

#[test]
fn well_formed_nesting_up_to_the_limit_is_decoded_in_order() {
    let mut inner = force_message();
    for _ in 0..MAX_BUNDLE_DEPTH {
        let mut b = header();
        b.extend_from_slice(&u32::try_from(inner.len()).unwrap().to_be_bytes());
        b.extend_from_slice(&inner);
        let m = force_message();
        b.extend_from_slice(&u32::try_from(m.len()).unwrap().to_be_bytes());
        b.extend_from_slice(&m);
        inner = b;
    }
    let out = decode_osc(&inner);
    assert_eq!(out.len(), MAX_BUNDLE_DEPTH + 1, "{out:?}");
    assert!(out.iter().all(Result::is_ok), "{out:?}");
    // One level more is refused whole.
    let mut b = header();
    b.extend_from_slice(&u32::try_from(inner.len()).unwrap().to_be_bytes());
    b.extend_from_slice(&inner);
    let out = decode_osc(&b);
    assert_eq!(out.len(), 1);
    assert_eq!(out[0].as_ref().unwrap_err().code, Code::BadOsc);
}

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

#[test]
fn a_malformed_bundle_is_answered_over_loopback_and_applies_nothing() {
    let hub = hub();
    let l = HapticsListener::bind("127.0.0.1:0".parse().unwrap(), Wire::Osc, hub.clone()).unwrap();
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    s.connect(l.local_addr()).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    let claim = rosc::encoder::encode(&OscPacket::Message(OscMessage {
        addr: "/exoglove/haptics/claim".into(),
        args: vec![OscType::String("tok".into()), OscType::String("osc".into())],
    }))
    .unwrap();
    let mut buf = vec![0u8; 65_536];
    s.send(&claim).unwrap();
    let n = s.recv(&mut buf).unwrap();
    assert!(String::from_utf8_lossy(&buf[..n]).contains("\"ok\":true"));
    for (what, bytes, _) in cases() {
        s.send(&bytes).unwrap();
        let n = s.recv(&mut buf).unwrap();
        let a: Vec<Value> = String::from_utf8_lossy(&buf[..n])
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(a.len(), 1, "{what}: {a:?}");
        assert_eq!(a[0]["code"], "bad_osc", "{what}: {a:?}");
        // The good message in front of the broken element was not applied.
        assert!(
            hub.with(|h| h.overrides()[1].force.is_none()).unwrap(),
            "{what}"
        );
    }
}

#[test]
fn the_two_glove_router_answers_a_malformed_bundle_too() {
    let r = HandsRouter::default();
    for (what, bytes, _) in cases() {
        let a = r.handle_osc("udp a", &bytes);
        assert_eq!(a.len(), 1, "{what}: {a:?}");
        assert_eq!(a[0].code, Some(Code::BadOsc), "{what}: {}", a[0].to_json());
    }
}
