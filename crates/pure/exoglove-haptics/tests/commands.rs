//! The command model against hostile and ordinary clients.
#![allow(
    clippy::float_cmp,
    reason = "JSON numbers of a few digits round-trip exactly"
)]

use exoglove_core::JointName;
use exoglove_force::ClientForce;
use exoglove_haptics::{Code, Haptics, JointInfo, MAX_MESSAGE_BYTES};

const A: &str = "udp 127.0.0.1:5000";
const B: &str = "udp 127.0.0.1:5001";

fn haptics() -> Haptics {
    let joints = ["index.mp", "index.pip", "middle.pip"]
        .iter()
        .map(|n| JointInfo {
            name: JointName::parse(n).unwrap(),
            max_force_n: 12.0,
            max_torque_nmm: 300.0,
        })
        .collect();
    let mut h = Haptics::new(joints, Some("tok".into())).with_scene_names(vec!["ball".into()]);
    let a = h.handle(A, br#"{"op":"claim","client":"early","token":"tok"}"#);
    assert_eq!(
        a.code,
        Some(Code::Inhibited),
        "nothing before the first sample"
    );
    h.set_time(10_000);
    h
}

fn send(h: &mut Haptics, who: &str, json: &str) -> exoglove_haptics::Ack {
    h.handle(who, json.as_bytes())
}

fn claim(h: &mut Haptics, who: &str) {
    let a = send(
        h,
        who,
        r#"{"op":"claim","client":"test","token":"tok","ttl_ms":1000}"#,
    );
    assert!(a.ok, "{}", a.to_json());
}

#[test]
fn a_force_is_leased_and_expires_to_nothing() {
    let mut h = haptics();
    claim(&mut h, A);
    let a = send(
        &mut h,
        A,
        r#"{"op":"force","joint":"index.pip","force_n":3.0,"ttl_ms":50,"token":"tok","id":9}"#,
    );
    assert!(a.ok && a.ack == Some(9), "{}", a.to_json());
    assert_eq!(a.expires_us, Some(60_000));
    assert_eq!(h.overrides()[1].force, Some(ClientForce::Newtons(3.0)));
    assert!(h.overrides()[0].is_empty());
    h.set_time(59_999);
    assert!(h.overrides()[1].force.is_some());
    h.set_time(60_000);
    assert!(h.overrides()[1].force.is_none(), "lease over at ttl");
}

#[test]
fn the_default_lease_is_100_ms_and_longer_than_1000_is_refused() {
    let mut h = haptics();
    claim(&mut h, A);
    let a = send(
        &mut h,
        A,
        r#"{"op":"brake","joint":"index.mp","lock":true,"token":"tok"}"#,
    );
    assert_eq!(a.expires_us, Some(110_000));
    let a = send(
        &mut h,
        A,
        r#"{"op":"brake","joint":"index.mp","lock":true,"token":"tok","ttl_ms":1001}"#,
    );
    assert_eq!(a.code, Some(Code::OutOfRange), "{}", a.to_json());
}

#[test]
fn hostile_commands_are_refused_and_change_nothing() {
    let mut h = haptics();
    claim(&mut h, A);
    let before = h.overrides().to_vec();
    let cases: &[(&str, Code)] = &[
        (
            r#"{"op":"force","joint":"index.pip","force_n":1e9,"token":"tok"}"#,
            Code::OutOfRange,
        ),
        (
            r#"{"op":"force","joint":"index.pip","force_n":12.5,"token":"tok"}"#,
            Code::OutOfRange,
        ),
        (
            r#"{"op":"force","joint":"index.pip","force_n":-1,"token":"tok"}"#,
            Code::OutOfRange,
        ),
        (
            r#"{"op":"force","joint":"index.pip","force_n":NaN,"token":"tok"}"#,
            Code::BadJson,
        ),
        (
            r#"{"op":"force","joint":"index.pip","force_n":"3","token":"tok"}"#,
            Code::BadField,
        ),
        (
            r#"{"op":"force","joint":"index.pip","force_n":1e999,"token":"tok"}"#,
            Code::BadJson,
        ),
        (
            r#"{"op":"force","joint":"index.xyz","force_n":1,"token":"tok"}"#,
            Code::UnknownJoint,
        ),
        (
            r#"{"op":"force","joint":"thumb.ip","force_n":1,"token":"tok"}"#,
            Code::UnknownJoint,
        ),
        (
            r#"{"op":"force","joint":7,"force_n":1,"token":"tok"}"#,
            Code::BadField,
        ),
        (
            r#"{"op":"force","force_n":1,"token":"tok"}"#,
            Code::BadField,
        ),
        (
            r#"{"op":"force","joint":"index.pip","force_n":1,"token":"tok","extra":1}"#,
            Code::BadField,
        ),
        (
            r#"{"op":"force","joint":"index.pip","force_n":1,"token":"nope"}"#,
            Code::BadToken,
        ),
        (
            r#"{"op":"force","joint":"index.pip","force_n":1}"#,
            Code::BadToken,
        ),
        (
            r#"{"op":"torque","joint":"index.pip","torque_nmm":1e5,"token":"tok"}"#,
            Code::OutOfRange,
        ),
        (
            r#"{"op":"brake","joint":"index.pip","lock":"yes","token":"tok"}"#,
            Code::BadField,
        ),
        (
            r#"{"op":"curl_limit","finger":"index","joint":"index.pip","max_theta_deg":10,"token":"tok"}"#,
            Code::BadField,
        ),
        (
            r#"{"op":"curl_limit","finger":"sixth","max_theta_deg":10,"token":"tok"}"#,
            Code::UnknownJoint,
        ),
        (
            r#"{"op":"curl_limit","finger":"index","max_theta_deg":1e300,"token":"tok"}"#,
            Code::OutOfRange,
        ),
        (r#"{"op":"fire","token":"tok"}"#, Code::UnknownOp),
        (
            r#"{"op":"force","joint":"index.pip","force_n":1,"token":"tok","ttl_ms":-5}"#,
            Code::OutOfRange,
        ),
        (
            r#"{"op":"force","joint":"index.pip","force_n":1,"token":"tok","ttl_ms":0}"#,
            Code::OutOfRange,
        ),
        (
            r#"{"op":"force","joint":"index.pip","force_n":1,"token":"tok","ttl_ms":1.5}"#,
            Code::OutOfRange,
        ),
        (r#"[1,2,3]"#, Code::BadJson),
        (r#"{"op":"force""#, Code::BadJson),
        ("", Code::BadJson),
        (
            r#"{"op":"scene_add","object":{"name":"ball","shape":"sphere","center_mm":[0,0,0],"radius_mm":5,"stiffness_n_per_mm":1},"token":"tok"}"#,
            Code::BadField,
        ),
        (
            r#"{"op":"scene_add","object":{"name":"w","shape":"sphere","center_mm":[0,0,0],"radius_mm":-5,"stiffness_n_per_mm":1},"token":"tok"}"#,
            Code::OutOfRange,
        ),
        (
            r#"{"op":"scene_add","object":{"shape":"sphere","center_mm":[0,0,0],"radius_mm":5,"stiffness_n_per_mm":1},"token":"tok"}"#,
            Code::BadField,
        ),
        (
            r#"{"op":"scene_move","name":"nothing","center_mm":[0,0,0],"token":"tok"}"#,
            Code::UnknownObject,
        ),
        (
            r#"{"op":"scene_move","name":"w","center_mm":[0,0],"token":"tok"}"#,
            Code::BadField,
        ),
    ];
    for (msg, code) in cases {
        let a = send(&mut h, A, msg);
        assert!(!a.ok, "accepted {msg}");
        assert_eq!(a.code, Some(*code), "{msg}: {}", a.to_json());
        assert!(a.reason.as_deref().is_some_and(|r| !r.is_empty()));
        assert_eq!(h.overrides(), before.as_slice(), "{msg} changed the state");
    }
    assert_eq!(h.objects().1.len(), 0);
    let big = format!(
        r#"{{"op":"claim","client":"{}","token":"tok"}}"#,
        "x".repeat(MAX_MESSAGE_BYTES)
    );
    assert_eq!(send(&mut h, A, &big).code, Some(Code::TooLarge));
}

#[test]
fn a_second_client_is_refused_naming_the_holder_until_release() {
    let mut h = haptics();
    claim(&mut h, A);
    let a = send(
        &mut h,
        B,
        r#"{"op":"claim","client":"intruder","token":"tok"}"#,
    );
    assert_eq!(a.code, Some(Code::Held));
    assert!(
        a.holder.as_deref().unwrap().contains("test"),
        "{}",
        a.to_json()
    );
    assert!(a.reason.unwrap().contains(A));
    let a = send(
        &mut h,
        B,
        r#"{"op":"force","joint":"index.pip","force_n":1,"token":"tok"}"#,
    );
    assert_eq!(a.code, Some(Code::Held));
    assert!(h.overrides()[1].is_empty());
    // A release by the other client does nothing to the holder.
    assert!(send(&mut h, B, r#"{"op":"release","token":"tok"}"#).ok);
    assert!(h.holder().is_some());
    assert!(
        send(
            &mut h,
            A,
            r#"{"op":"force","joint":"index.pip","force_n":1,"token":"tok"}"#
        )
        .ok
    );
    assert!(send(&mut h, A, r#"{"op":"release","token":"tok"}"#).ok);
    assert!(h.holder().is_none());
    assert!(h.overrides()[1].is_empty(), "release clears every joint");
    assert!(send(&mut h, B, r#"{"op":"claim","client":"next","token":"tok"}"#).ok);
}

#[test]
fn commands_need_a_claim_and_the_claim_lapses_with_its_leases() {
    let mut h = haptics();
    let a = send(
        &mut h,
        A,
        r#"{"op":"force","joint":"index.pip","force_n":1,"token":"tok"}"#,
    );
    assert_eq!(a.code, Some(Code::NotHolder));
    assert!(
        send(
            &mut h,
            A,
            r#"{"op":"claim","client":"c","token":"tok","ttl_ms":20}"#
        )
        .ok
    );
    assert!(
        send(
            &mut h,
            A,
            r#"{"op":"force","joint":"index.pip","force_n":1,"token":"tok","ttl_ms":200}"#
        )
        .ok
    );
    h.set_time(10_000 + 199_000);
    assert!(h.holder().is_some(), "the force's lease extends the claim");
    h.set_time(10_000 + 200_000);
    assert!(h.holder().is_none());
    assert!(send(&mut h, B, r#"{"op":"claim","client":"b","token":"tok"}"#).ok);
}

#[test]
fn a_disconnect_or_a_new_device_clock_ends_everything() {
    let mut h = haptics();
    claim(&mut h, A);
    assert!(
        send(
            &mut h,
            A,
            r#"{"op":"force","joint":"index.pip","force_n":1,"token":"tok","ttl_ms":1000}"#
        )
        .ok
    );
    h.disconnect(B);
    assert!(h.holder().is_some());
    h.disconnect(A);
    assert!(h.holder().is_none() && h.overrides()[1].is_empty());
    claim(&mut h, A);
    assert!(
        send(
            &mut h,
            A,
            r#"{"op":"force","joint":"index.pip","force_n":1,"token":"tok","ttl_ms":1000}"#
        )
        .ok
    );
    h.set_time(5);
    assert!(h.holder().is_none() && h.overrides()[1].is_empty());
}

#[test]
fn inhibit_drops_leases_and_refuses_with_the_reason() {
    let mut h = haptics();
    claim(&mut h, A);
    assert!(
        send(
            &mut h,
            A,
            r#"{"op":"force","joint":"index.pip","force_n":1,"token":"tok","ttl_ms":1000}"#
        )
        .ok
    );
    h.inhibit(Some("a Stop is latched"));
    assert!(h.overrides()[1].is_empty());
    let a = send(
        &mut h,
        A,
        r#"{"op":"force","joint":"index.pip","force_n":1,"token":"tok"}"#,
    );
    assert_eq!(a.code, Some(Code::Inhibited));
    assert_eq!(a.reason.as_deref(), Some("a Stop is latched"));
    h.inhibit(None);
    assert!(
        send(
            &mut h,
            A,
            r#"{"op":"force","joint":"index.pip","force_n":1,"token":"tok"}"#
        )
        .ok
    );
}

#[test]
fn a_flood_is_rate_limited_in_device_time() {
    let mut h = haptics();
    claim(&mut h, A);
    let msg = br#"{"op":"force","joint":"index.pip","force_n":1,"token":"tok"}"#;
    let ok = (0..1000).filter(|_| h.handle(A, msg).ok).count();
    assert!(ok <= 201, "{ok} accepted with no device time passing");
    h.set_time(20_000);
    assert!(h.handle(A, msg).ok, "refills with device time");
}

#[test]
fn curl_limits_per_finger_and_scene_objects() {
    let mut h = haptics();
    claim(&mut h, A);
    assert!(
        send(
            &mut h,
            A,
            r#"{"op":"curl_limit","finger":"index","max_theta_deg":30,"token":"tok"}"#
        )
        .ok
    );
    assert!(h.overrides()[0].curl_limit.is_some() && h.overrides()[1].curl_limit.is_some());
    assert!(h.overrides()[2].curl_limit.is_none());
    let add = r#"{"op":"scene_add","object":{"name":"wall","shape":"box","center_mm":[60,-20,0],"half_extents_mm":[40,5,40],"stiffness_n_per_mm":2.0},"token":"tok"}"#;
    assert!(send(&mut h, A, add).ok);
    let (v1, objs) = h.objects();
    assert_eq!(objs.len(), 1);
    assert!(
        send(
            &mut h,
            A,
            r#"{"op":"scene_move","name":"wall","center_mm":[60,-25,0],"token":"tok"}"#
        )
        .ok
    );
    let (v2, objs) = h.objects();
    assert!(v2 > v1);
    assert_eq!(objs[0].shape.center_mm(), [60.0, -25.0, 0.0]);
    assert!(
        send(
            &mut h,
            A,
            r#"{"op":"scene_remove","name":"wall","token":"tok"}"#
        )
        .ok
    );
    assert!(h.objects().1.is_empty());
    assert!(send(&mut h, A, add).ok);
    h.set_time(10_000 + 100_000);
    assert!(h.objects().1.is_empty(), "objects are leased too");
}
