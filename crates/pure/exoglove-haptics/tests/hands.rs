//! The two-hand router: every name that starts with a hand reaches that
//! hand, without the hand, as the same message a one-glove run decodes;
//! a name without a hand, a hand the message and its address disagree on,
//! or a `hand` field on a command is refused and changes neither hand;
//! a claim of both hands is all or nothing.

use exoglove_core::{Finger, Hand, HandJoint, JointKind, JointName};
use exoglove_haptics::hands::{
    PerHand, Route, dispatch, handle, parse_object, route, route_object,
};
use exoglove_haptics::{Code, Haptics, JointInfo, decode};
use proptest::prelude::*;

const T: &str = "T";
/// A claim of both hands by client `a`.
const CLAIM: &[u8] = br#"{"op":"claim","client":"app","token":"T"}"#;

/// Both hands' states: index and middle, every joint, the run's token `T`.
fn hands() -> PerHand<Haptics> {
    PerHand::from_fn(|_| {
        let joints = [Finger::Index, Finger::Middle]
            .into_iter()
            .flat_map(|f| JointKind::ALL.map(|k| JointName::new(f, k)))
            .map(|name| JointInfo {
                name,
                max_force_n: 12.0,
                max_torque_nmm: 200.0,
            })
            .collect();
        let mut h = Haptics::new(joints, Some(T.into()));
        h.set_time(1_000);
        h
    })
}

/// What a client can see of a hand's state.
fn seen(h: &Haptics) -> String {
    format!(
        "{:?} {:?} {:?} {}",
        h.overrides(),
        h.holder(),
        h.objects(),
        h.accepted
    )
}

fn hand() -> impl Strategy<Value = Hand> {
    prop_oneof![Just(Hand::Left), Just(Hand::Right)]
}

fn joint() -> impl Strategy<Value = JointName> {
    (
        proptest::sample::select(Finger::ALL.to_vec()),
        proptest::sample::select(JointKind::ALL.to_vec()),
    )
        .prop_map(|(f, k)| JointName::new(f, k))
}

/// A message naming one joint, finger or object, `{}` where its name goes.
fn template() -> impl Strategy<Value = (String, String)> {
    prop_oneof![joint_template(), object_template()]
}

/// A message naming one joint or finger, `{}` where its name goes.
fn joint_template() -> impl Strategy<Value = (String, String)> {
    prop_oneof![
        (joint(), 0.0f64..20.0).prop_map(|(j, f)| (
            format!(r#"{{"op":"force","joint":"{{}}","force_n":{f},"token":"T","id":7}}"#),
            j.to_string()
        )),
        (joint(), 0.0f64..300.0).prop_map(|(j, t)| (
            format!(r#"{{"op":"torque","joint":"{{}}","torque_nmm":{t},"token":"T"}}"#),
            j.to_string()
        )),
        (joint(), any::<bool>()).prop_map(|(j, l)| (
            format!(r#"{{"op":"brake","joint":"{{}}","lock":{l},"token":"T","ttl_ms":500}}"#),
            j.to_string()
        )),
        (joint(), 0.0f64..90.0).prop_map(|(j, d)| (
            format!(r#"{{"op":"curl_limit","joint":"{{}}","max_theta_deg":{d},"token":"T"}}"#),
            j.to_string()
        )),
        proptest::sample::select(Finger::ALL.to_vec()).prop_map(|f| (
            r#"{"op":"curl_limit","finger":"{}","max_theta_deg":30,"token":"T"}"#.to_owned(),
            f.to_string()
        )),
    ]
}

/// A message naming one scene object, `{}` where its name goes.
fn object_template() -> impl Strategy<Value = (String, String)> {
    let object = "[a-z][a-z0-9_]{0,8}";
    prop_oneof![
        object.prop_map(|o| (
            r#"{"op":"scene_remove","name":"{}","token":"T"}"#.to_owned(),
            o
        )),
        object.prop_map(|o| (
            r#"{"op":"scene_move","name":"{}","center_mm":[60,-20,0],"token":"T"}"#.to_owned(),
            o
        )),
        object.prop_map(|o| (
            r#"{"op":"scene_add","object":{"name":"{}","shape":"sphere","center_mm":[60,-20,0],"radius_mm":10,"stiffness_n_per_mm":1},"token":"T"}"#.to_owned(),
            o
        )),
    ]
}

fn fill(template: &str, name: &str) -> String {
    template.replacen("{}", name, 1)
}

/// A prefix that is not a hand of the run (none, a misspelt or capitalised
/// hand, a hand without its dot).
fn no_hand() -> impl Strategy<Value = String> {
    prop_oneof![
        Just(String::new()),
        Just("Left.".to_owned()),
        Just("RIGHT.".to_owned()),
        Just("up.".to_owned()),
        Just("left".to_owned()),
        Just(".".to_owned()),
        Just("left_".to_owned()),
        "[a-z]{1,6}\\.",
    ]
    .prop_filter("a hand of the run", |p| p != "left." && p != "right.")
}

#[test]
fn a_claim_of_both_is_all_or_nothing() {
    let mut h = hands();
    let a = handle(
        &mut h,
        "b",
        br#"{"op":"claim","client":"other","token":"T","hand":"right"}"#,
    );
    assert!(a.ok, "{}", a.to_json());
    let a = handle(&mut h, "a", br#"{"op":"claim","client":"app","token":"T"}"#);
    assert_eq!(a.code, Some(Code::Held), "{}", a.to_json());
    assert!(h.left.holder().is_none(), "the left hand was given back");
    assert_eq!(h.right.holder().unwrap().key, "b");
    let a = handle(
        &mut h,
        "a",
        br#"{"op":"claim","client":"app","token":"T","hand":"left"}"#,
    );
    assert!(a.ok, "{}", a.to_json());
    let a = handle(
        &mut h,
        "a",
        br#"{"op":"force","joint":"left.index.pip","force_n":3,"token":"T"}"#,
    );
    assert!(a.ok, "{}", a.to_json());
    let a = handle(
        &mut h,
        "a",
        br#"{"op":"force","joint":"right.index.pip","force_n":3,"token":"T"}"#,
    );
    assert_eq!(a.code, Some(Code::Held), "{}", a.to_json());
    // A release of both: each hand releases what this client holds.
    let a = handle(&mut h, "a", br#"{"op":"release","token":"T"}"#);
    assert!(a.ok, "{}", a.to_json());
    assert!(h.left.holder().is_none());
}

proptest! {
    /// Every prefixed name goes to its hand with the prefix removed: the
    /// same message a one-glove run decodes from the unprefixed text.
    #[test]
    fn a_prefixed_name_goes_to_its_hand_without_the_prefix(
        (template, name) in template(),
        hand in hand(),
    ) {
        let prefixed = fill(&template, &HandJoint::qualify(hand, &name));
        let plain = fill(&template, &name);
        let want = decode(plain.as_bytes());
        prop_assert!(want.is_ok(), "{plain}: {want:?}");
        prop_assert_eq!(route(prefixed.as_bytes()), Ok(Route::One(hand, want.clone())));
        // The hand of an OSC address, with the names plain: the same.
        let obj = parse_object(plain.as_bytes()).unwrap();
        prop_assert_eq!(route_object(obj, Some(hand)), Ok(Route::One(hand, want)));
    }

    /// A name without a hand of the run is refused, naming it and its two
    /// spellings, and changes neither hand.
    #[test]
    fn an_unprefixed_name_is_refused_and_changes_nothing(
        (template, name) in template(),
        prefix in no_hand(),
    ) {
        let text = fill(&template, &format!("{prefix}{name}"));
        let r = route(text.as_bytes());
        let Err(refusal) = &r else {
            return Err(TestCaseError::fail(format!("{text}: routed {r:?}")));
        };
        prop_assert!(
            matches!(refusal.code, Code::UnknownJoint | Code::UnknownObject),
            "{text}: {refusal:?}"
        );
        prop_assert!(refusal.reason.contains("names no hand"), "{}", refusal.reason);
        prop_assert!(refusal.reason.contains("left.") && refusal.reason.contains("right."));
        let mut h = hands();
        prop_assert!(handle(&mut h, "a", CLAIM).ok, "claimed");
        let before = (seen(&h.left), seen(&h.right), h.left.refused, h.right.refused);
        let id = refusal.id;
        let a = dispatch(&mut h, "a", r);
        prop_assert!(!a.ok);
        prop_assert_eq!(a.ack, id);
        prop_assert_eq!(before, (seen(&h.left), seen(&h.right), h.left.refused, h.right.refused));
    }

    /// A mixed message (a `hand` field on a command, or a prefixed joint or
    /// finger under the address of a hand) is refused and changes neither
    /// hand. (An object's name is any text, dots included: under the
    /// address of a hand it is that hand's object's name.)
    #[test]
    fn a_mixed_message_is_refused_and_changes_nothing(
        (template, name) in joint_template(),
        named in hand(),
        address in hand(),
        object in object_template(),
    ) {
        let prefixed = fill(&template, &HandJoint::qualify(named, &name));
        let mut h = hands();
        prop_assert!(handle(&mut h, "a", CLAIM).ok, "claimed");
        let before = (seen(&h.left), seen(&h.right));
        // `hand` beside a scene command: for claim and release only.
        let (template, name) = object;
        let mut obj = parse_object(fill(&template, &HandJoint::qualify(named, &name)).as_bytes()).unwrap();
        obj.insert("hand".into(), serde_json::json!(address.as_str()));
        let r = route_object(obj, None);
        prop_assert!(r.as_ref().is_err_and(|e| e.code == Code::BadField), "{r:?}");
        prop_assert!(!dispatch(&mut h, "a", r).ok);
        prop_assert_eq!(&before, &(seen(&h.left), seen(&h.right)));
        // `hand` beside a command: for claim and release only.
        let mut obj = parse_object(prefixed.as_bytes()).unwrap();
        obj.insert("hand".into(), serde_json::json!(address.as_str()));
        let r = route_object(obj, None);
        prop_assert!(r.as_ref().is_err_and(|e| e.code == Code::BadField), "{r:?}");
        prop_assert!(!dispatch(&mut h, "a", r).ok);
        // A prefixed name where the address already named the hand.
        let obj = parse_object(prefixed.as_bytes()).unwrap();
        let r = route_object(obj, Some(address));
        prop_assert!(
            matches!(&r, Ok(Route::One(_, Err(_)))),
            "{prefixed} under {address}: {r:?}"
        );
        prop_assert!(!dispatch(&mut h, "a", r).ok);
        prop_assert_eq!(before, (seen(&h.left), seen(&h.right)));
    }

    /// Any bytes route to a hand, to the hands of a claim or release, or
    /// are refused; never a panic.
    #[test]
    fn any_bytes_route_or_are_refused(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        let mut h = hands();
        let _ = handle(&mut h, "a", &bytes).to_json();
    }
}
