//! Hostile details of the command model: a key given twice, a claim across
//! a Stop and its rearm, the counters of refused traffic, and the cheap
//! token test a transport runs before decoding.
#![allow(
    clippy::float_cmp,
    reason = "JSON numbers of a few digits round-trip exactly"
)]

use exoglove_core::JointName;
use exoglove_force::ClientForce;
use exoglove_haptics::{Code, Haptics, JointInfo};
use proptest::prelude::*;
use serde_json::Value;

const A: &str = "udp 127.0.0.1:5000";

fn haptics() -> Haptics {
    let joints = ["index.mp", "index.pip", "middle.pip"]
        .iter()
        .map(|n| JointInfo {
            name: JointName::parse(n).unwrap(),
            max_force_n: 15.0,
            max_torque_nmm: 300.0,
        })
        .collect();
    let mut h = Haptics::new(joints, Some("tok".into()));
    h.set_time(10_000);
    let a = h.handle(A, br#"{"op":"claim","client":"app","token":"tok"}"#);
    assert!(a.ok, "{}", a.to_json());
    h
}

fn send(h: &mut Haptics, json: &str) -> exoglove_haptics::Ack {
    h.handle(A, json.as_bytes())
}

#[test]
fn a_repeated_key_is_refused_naming_it_and_changes_nothing() {
    let mut h = haptics();
    let a = send(
        &mut h,
        r#"{"op":"force","joint":"index.pip","force_n":3,"force_n":14,"token":"tok","id":5}"#,
    );
    assert!(!a.ok);
    assert_eq!(a.code, Some(Code::BadJson), "{}", a.to_json());
    let why = a.reason.unwrap();
    assert!(why.contains("`force_n`"), "{why}");
    assert!(
        h.overrides()[1].is_empty(),
        "no force from a refused message"
    );
    // Nested: a key twice in the scene object.
    let a = send(
        &mut h,
        r#"{"op":"scene_add","object":{"name":"wall","name":"ball","shape":"sphere","center_mm":[0,0,0],"radius_mm":10,"stiffness_n_per_mm":1},"token":"tok"}"#,
    );
    assert_eq!(a.code, Some(Code::BadJson), "{}", a.to_json());
    let why = a.reason.unwrap();
    assert!(why.contains("`name`") && why.contains("`object`"), "{why}");
    assert!(h.objects().1.is_empty());
    // Two tokens: neither is taken.
    let a = send(
        &mut h,
        r#"{"op":"force","joint":"index.pip","force_n":3,"token":"nope","token":"tok"}"#,
    );
    assert_eq!(a.code, Some(Code::BadJson), "{}", a.to_json());
    assert!(h.overrides()[1].is_empty());
    // The same message once is fine.
    let a = send(
        &mut h,
        r#"{"op":"force","joint":"index.pip","force_n":3,"token":"tok"}"#,
    );
    assert!(a.ok, "{}", a.to_json());
    assert_eq!(h.overrides()[1].force, Some(ClientForce::Newtons(3.0)));
}

#[test]
fn the_refusal_of_a_repeated_key_reads_as_the_docs_show_it() {
    let mut h = haptics();
    let a = send(
        &mut h,
        r#"{"op":"force","joint":"index.pip","force_n":3,"force_n":14,"token":"T"}"#,
    );
    assert_eq!(
        a.to_json(),
        r#"{"ack":null,"ok":false,"code":"bad_json","reason":"not a valid message: duplicate key `force_n` in the top-level object (line 1, column 55)"}"#
    );
}

/// Valid messages (each accepted by [`haptics`]'s holder).
fn messages() -> Vec<Value> {
    [
        r#"{"op":"force","joint":"index.pip","force_n":3,"ttl_ms":200,"token":"tok","id":1}"#,
        r#"{"op":"torque","joint":"index.mp","torque_nmm":40,"token":"tok"}"#,
        r#"{"op":"brake","joint":"middle.pip","lock":true,"token":"tok","id":2}"#,
        r#"{"op":"curl_limit","finger":"index","max_theta_deg":35,"token":"tok"}"#,
        r#"{"op":"scene_add","object":{"name":"wall","shape":"box","center_mm":[60,-20,0],"half_extents_mm":[40,5,40],"stiffness_n_per_mm":2.0},"token":"tok","id":3}"#,
        r#"{"op":"claim","client":"app","token":"tok","ttl_ms":300}"#,
    ]
    .iter()
    .map(|s| serde_json::from_str(s).unwrap())
    .collect()
}

/// Where to repeat a key: in the `object`-th object of the message (in
/// preorder), its `key`-th key, inserted before its `at`-th entry, with the
/// value `value`.
#[derive(Debug, Clone)]
struct Repeat {
    object: usize,
    key: usize,
    at: usize,
    value: String,
}

/// `v` as JSON text, with one key of one object given twice; the key.
fn with_repeat(v: &Value, r: &Repeat) -> (String, String) {
    fn count(v: &Value) -> usize {
        match v {
            Value::Object(m) => 1 + m.values().map(count).sum::<usize>(),
            Value::Array(a) => a.iter().map(count).sum(),
            _ => 0,
        }
    }
    fn write(v: &Value, r: &Repeat, seen: &mut usize, key: &mut String, out: &mut String) {
        match v {
            Value::Object(m) => {
                let mine = *seen == r.object;
                *seen += 1;
                let mut entries: Vec<String> = Vec::new();
                for (k, x) in m {
                    let mut s = format!("{}:", Value::String(k.clone()));
                    write(x, r, seen, key, &mut s);
                    entries.push(s);
                }
                if mine && !m.is_empty() {
                    let k = m.keys().nth(r.key % m.len()).unwrap();
                    k.clone_into(key);
                    let extra = format!("{}:{}", Value::String(k.clone()), r.value);
                    entries.insert(r.at % (entries.len() + 1), extra);
                }
                out.push('{');
                out.push_str(&entries.join(","));
                out.push('}');
            }
            Value::Array(a) => {
                out.push('[');
                for (i, x) in a.iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    write(x, r, seen, key, out);
                }
                out.push(']');
            }
            other => out.push_str(&other.to_string()),
        }
    }
    let r = Repeat {
        object: r.object % count(v).max(1),
        ..r.clone()
    };
    let (mut key, mut out) = (String::new(), String::new());
    write(v, &r, &mut 0, &mut key, &mut out);
    (out, key)
}

fn state(h: &Haptics) -> String {
    format!(
        "{:?} {:?} {:?} {}",
        h.overrides(),
        h.objects(),
        h.holder(),
        h.accepted
    )
}

proptest! {
    /// Inserting a repeated key anywhere in a valid message (any object,
    /// any key, any place, any value) is refused `bad_json` naming the key,
    /// and changes nothing.
    #[test]
    fn a_key_repeated_anywhere_is_refused_and_changes_nothing(
        which in 0usize..6,
        object in 0usize..4,
        key in 0usize..8,
        at in 0usize..8,
        value in prop_oneof![
            Just("3".to_owned()),
            Just("14".to_owned()),
            Just("\"tok\"".to_owned()),
            Just("\"index.mp\"".to_owned()),
            Just("null".to_owned()),
            Just("{\"k\":1}".to_owned()),
            Just("[1,2,3]".to_owned()),
            Just("true".to_owned()),
        ],
    ) {
        let msg = &messages()[which];
        let mut h = haptics();
        // The message as it is is accepted (on a copy of the state)...
        let mut copy = h.clone();
        let a = copy.handle(A, msg.to_string().as_bytes());
        prop_assert!(a.ok, "{}", a.to_json());
        // ... and with a key twice is refused, naming the key.
        let (text, repeated) = with_repeat(msg, &Repeat { object, key, at, value });
        let before = state(&h);
        let a = h.handle(A, text.as_bytes());
        prop_assert!(!a.ok, "{text}");
        prop_assert_eq!(a.code, Some(Code::BadJson), "{}", text);
        let why = a.reason.clone().unwrap();
        prop_assert!(why.contains(&format!("`{repeated}`")), "{why} for {text}");
        prop_assert_eq!(state(&h), before, "{}", text);
    }
}

#[test]
fn a_claim_stays_across_a_stop_and_its_rearm() {
    let mut h = haptics();
    let a = send(
        &mut h,
        r#"{"op":"force","joint":"index.pip","force_n":3,"token":"tok"}"#,
    );
    assert!(a.ok, "{}", a.to_json());
    // A Stop latches: every lease dropped at once, commands refused saying why.
    h.inhibit(Some("a Stop is latched"));
    assert!(h.overrides()[1].is_empty());
    let a = send(
        &mut h,
        r#"{"op":"force","joint":"index.pip","force_n":3,"token":"tok"}"#,
    );
    assert_eq!(a.code, Some(Code::Inhibited), "{}", a.to_json());
    // Long past every lease (the host may give samples or not while latched).
    h.set_time(5_000_000);
    assert!(
        h.holder().is_some(),
        "the claim does not lapse while latched"
    );
    assert!(h.overrides()[1].is_empty());
    // The rearm; the first sample comes much later in device time.
    h.inhibit(None);
    h.set_time(9_000_000);
    assert!(h.holder().is_some(), "the claim stays across the rearm");
    assert!(h.overrides()[1].is_empty(), "nothing moves by itself");
    let a = send(
        &mut h,
        r#"{"op":"force","joint":"index.pip","force_n":3,"token":"tok","id":7}"#,
    );
    assert!(
        a.ok,
        "the old holder's renewal is accepted: {}",
        a.to_json()
    );
    assert_eq!(h.overrides()[1].force, Some(ClientForce::Newtons(3.0)));
    // ... and if it had gone quiet, its claim would lapse one lease later.
    h.set_time(9_000_000 + 100_000);
    assert!(h.overrides()[1].is_empty());
    assert!(h.holder().is_none());
}

#[test]
fn a_holder_that_never_renews_after_a_rearm_loses_the_claim_one_lease_later() {
    let mut h = haptics();
    h.inhibit(Some("a Stop is latched"));
    h.inhibit(None);
    h.set_time(2_000_000);
    assert!(h.holder().is_some());
    h.set_time(2_000_000 + 99_999);
    assert!(h.holder().is_some());
    h.set_time(2_000_000 + 100_000);
    assert!(h.holder().is_none(), "the claim's lease (100 ms) ran out");
}

#[test]
fn counters_count_refusals_for_the_token_and_drops() {
    let mut h = haptics();
    let _ = send(
        &mut h,
        r#"{"op":"force","joint":"index.pip","force_n":3,"token":"x"}"#,
    );
    let _ = send(&mut h, r#"{"op":"force","joint":"index.pip","force_n":3}"#);
    let _ = send(&mut h, "not json");
    h.note_dropped(64);
    let c = h.counters();
    assert_eq!(c.accepted, 1, "the claim");
    assert_eq!(c.refused, 3);
    assert_eq!(c.refused_bad_token, 2);
    assert_eq!(c.dropped_unauthenticated, 64);
}

#[test]
fn the_token_test_is_a_necessary_condition() {
    let h = Haptics::new(Vec::new(), Some("5f3a9c".into()));
    assert!(h.may_carry_token(br#"{"op":"release","token":"5f3a9c"}"#));
    assert!(!h.may_carry_token(br#"{"op":"release","token":"5f3a9"}"#));
    assert!(!h.may_carry_token(br#"{"op":"release"}"#));
    assert!(!h.may_carry_token(b""));
    assert!(h.may_carry_token(b"5f5f3a9c"), "a partial match first");
    let open = Haptics::new(Vec::new(), None);
    assert!(open.may_carry_token(b"anything"));
}
