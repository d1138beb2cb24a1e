//! Haptics commands of a two-glove run: one router for the process, in
//! front of each hand's [`HapticsHub`].
//!
//! Every name that belongs to a hand starts with the hand, as on the
//! streams: joints `left.index.pip`, fingers `left.index` (a curl limit),
//! objects `left.wall` (a scene object lives in one hand's frame). The
//! router strips the hand and hands the message to that hand's hub, which
//! checks it (the token, the claim, the limits, the leases) exactly as in a
//! one-glove run. A name without a known hand is refused, naming the name
//! and the hands; nothing reaches either hand.
//!
//! `claim` and `release` act on both hands unless they name one
//! (`"hand":"left"`); a claim of both is all or nothing: when one hand
//! refuses (another client holds it), a hand it was just given is released
//! again. Each hand keeps its own holder and its own leases in its own
//! device time.
//!
//! OSC names the hand in the address: `/exoglove/left/haptics/force/index/pip`
//! (the address of a one-glove run with the hand after `/exoglove/`), or
//! `/exoglove/haptics/json` with the names prefixed in the JSON;
//! `/exoglove/haptics/claim` and `/exoglove/haptics/release` act on both.

use crate::haptics::HapticsHub;
use crate::haptics_osc::{self, OscCommand};
use exoglove_haptics::command::{Command, MAX_MESSAGE_BYTES, clip, decode_object};
use exoglove_haptics::{Ack, Code, Refusal};
use serde_json::{Map, Value};

/// The router of a two-glove run: each hand's name (`left`, `right`) and hub.
#[derive(Clone)]
pub struct HandsRouter {
    hands: Vec<(String, HapticsHub)>,
}

impl HandsRouter {
    /// A router over `hands` (name and hub of each).
    pub fn new(hands: Vec<(String, HapticsHub)>) -> HandsRouter {
        HandsRouter { hands }
    }

    /// The hands' names.
    pub fn names(&self) -> Vec<&str> {
        self.hands.iter().map(|(n, _)| n.as_str()).collect()
    }

    /// The hub of hand `name`.
    pub fn hub(&self, name: &str) -> Option<&HapticsHub> {
        self.index(name).map(|i| &self.hands[i].1)
    }

    fn index(&self, name: &str) -> Option<usize> {
        self.hands.iter().position(|(n, _)| n == name)
    }

    /// One JSON message from client `key`: routed, and its answer.
    pub fn handle(&self, key: &str, bytes: &[u8]) -> Ack {
        match parse_object(bytes) {
            Ok(obj) => self.route(key, obj, None),
            Err(r) => Ack::refused(r, None),
        }
    }

    /// One OSC packet from client `key`: every message routed, and its answer.
    pub fn handle_osc(&self, key: &str, bytes: &[u8]) -> Vec<Ack> {
        haptics_osc::each_message(
            bytes,
            |m| {
                // `/exoglove/HAND/haptics/...`: the hand in the address.
                let mut hand = None;
                let mut routed;
                let mut msg = m;
                if let Some(rest) = m.addr.strip_prefix("/exoglove/")
                    && let Some((h, tail)) = rest.split_once('/')
                    && tail.starts_with("haptics/")
                {
                    let Some(i) = self.index(h) else {
                        return Ack::refused(
                            Refusal::new(
                                Code::UnknownOp,
                                format!(
                                    "address {}: no hand {} in this run ({})",
                                    clip(&m.addr),
                                    clip(h),
                                    self.names().join(", ")
                                ),
                            ),
                            None,
                        );
                    };
                    hand = Some(i);
                    routed = m.clone();
                    routed.addr = format!("/exoglove/{tail}");
                    msg = &routed;
                }
                match haptics_osc::command(msg) {
                    Ok(OscCommand::Object(obj)) => self.route(key, obj, hand),
                    Ok(OscCommand::Json(s)) => match (hand, parse_object(s.as_bytes())) {
                        (_, Err(r)) => Ack::refused(r, None),
                        (Some(i), Ok(obj)) => self.route(key, obj, Some(i)),
                        (None, Ok(obj)) => self.route(key, obj, None),
                    },
                    Err(r) => Ack::refused(r, None),
                }
            },
            |r| Ack::refused(r, None),
        )
    }

    /// Client `key` is gone: its claim ends on both hands.
    pub fn disconnect(&self, key: &str) {
        for (_, hub) in &self.hands {
            hub.disconnect(key);
        }
    }

    /// Routes one message object (`hand`: named by an OSC address, its
    /// names then plain `finger.joint`).
    fn route(&self, key: &str, mut obj: Map<String, Value>, hand: Option<usize>) -> Ack {
        let id = obj.get("id").and_then(Value::as_u64);
        let refuse =
            |code: Code, reason: String| Ack::refused(Refusal::new(code, reason).with_id(id), None);
        let named = obj.remove("hand");
        let op = obj.get("op").and_then(Value::as_str).unwrap_or_default();
        if matches!(op, "claim" | "release") {
            let targets: Vec<usize> = match (named, hand) {
                (None, Some(i)) => vec![i],
                (None, None) => (0..self.hands.len()).collect(),
                (Some(Value::String(h)), _) => match self.index(&h) {
                    Some(i) if hand.is_none_or(|j| j == i) => vec![i],
                    _ => {
                        return refuse(
                            Code::BadField,
                            format!(
                                "`hand` {} is not a hand of this run ({})",
                                clip(&h),
                                self.names().join(", ")
                            ),
                        );
                    }
                },
                (Some(_), _) => {
                    return refuse(
                        Code::BadField,
                        format!("`hand` must be a string: {}", self.names().join(" or ")),
                    );
                }
            };
            return self.claim_or_release(key, &obj, &targets);
        }
        if named.is_some() {
            return refuse(
                Code::BadField,
                format!(
                    "`hand` is for claim and release only; name the joint with its hand ({})",
                    self.examples("index.pip")
                ),
            );
        }
        let i = match hand {
            Some(i) => i,
            None => match self.hand_of(&mut obj) {
                Ok(i) => i,
                Err(r) => return Ack::refused(r.with_id(id), None),
            },
        };
        self.hands[i].1.apply(key, decode_object(&obj))
    }

    /// `left.index.pip or right.index.pip`.
    fn examples(&self, name: &str) -> String {
        self.hands
            .iter()
            .map(|(h, _)| format!("{h}.{name}"))
            .collect::<Vec<_>>()
            .join(" or ")
    }

    /// The hand a message's name starts with; the name left without it.
    fn hand_of(&self, obj: &mut Map<String, Value>) -> Result<usize, Refusal> {
        let op = obj
            .get("op")
            .and_then(Value::as_str)
            .unwrap_or_default()
            .to_owned();
        let has = |k: &str| obj.contains_key(k);
        let (what, code, field) = match op.as_str() {
            "force" | "torque" | "brake" | "curl_limit" if has("joint") => {
                ("joint", Code::UnknownJoint, "joint")
            }
            "curl_limit" if has("finger") => ("finger", Code::UnknownJoint, "finger"),
            "scene_move" | "scene_remove" => ("object", Code::UnknownObject, "name"),
            "scene_add" => ("object", Code::UnknownObject, "object.name"),
            _ => ("", Code::BadField, ""),
        };
        let slot = match field {
            "" => None,
            "object.name" => obj
                .get_mut("object")
                .and_then(Value::as_object_mut)
                .and_then(|o| o.get_mut("name")),
            f => obj.get_mut(f),
        };
        let Some(Value::String(name)) = slot else {
            // The message's own refusal: an unknown op, a name missing or
            // of the wrong type.
            return Err(decode_object(obj).err().unwrap_or_else(|| {
                Refusal::new(
                    Code::BadField,
                    "the message names no joint, finger or object",
                )
            }));
        };
        let hand = name
            .split_once('.')
            .and_then(|(h, rest)| self.index(h).map(|i| (i, rest.to_owned())));
        match hand {
            Some((i, rest)) => {
                *name = rest;
                Ok(i)
            }
            None => Err(Refusal::new(
                code,
                format!(
                    "{what} {} names no hand: this run has two gloves ({}); name it {}",
                    clip(name),
                    self.names().join(", "),
                    self.examples(&clip(name))
                ),
            )),
        }
    }

    /// A claim or release on `targets`; a claim of several is all or nothing.
    fn claim_or_release(&self, key: &str, obj: &Map<String, Value>, targets: &[usize]) -> Ack {
        let m = match decode_object(obj) {
            Ok(m) => m,
            Err(r) => return Ack::refused(r, None),
        };
        let claim = matches!(m.command, Command::Claim { .. });
        let mine = format!("({key})");
        let mut given: Vec<usize> = Vec::new();
        let mut first: Option<Ack> = None;
        for &i in targets {
            let hub = &self.hands[i].1;
            let held_before = hub.holder().is_some_and(|h| h.ends_with(&mine));
            let ack = hub.apply(key, Ok::<_, Refusal>(m.clone()));
            if !ack.ok {
                if claim {
                    // All or nothing: the hands given by this claim go back.
                    let mut release = m.clone();
                    release.command = Command::Release;
                    for &j in &given {
                        let _ = self.hands[j]
                            .1
                            .apply(key, Ok::<_, Refusal>(release.clone()));
                    }
                }
                return ack;
            }
            if claim && !held_before {
                given.push(i);
            }
            first.get_or_insert(ack);
        }
        first.unwrap_or_else(|| Ack::refused(Refusal::new(Code::BadField, "no hand"), None))
    }
}

/// `bytes` as a JSON object, with the refusals of
/// [`exoglove_haptics::decode`] (too large, not JSON, not an object).
fn parse_object(bytes: &[u8]) -> Result<Map<String, Value>, Refusal> {
    if bytes.len() > MAX_MESSAGE_BYTES {
        return Err(Refusal::new(
            Code::TooLarge,
            format!(
                "message of {} bytes; at most {MAX_MESSAGE_BYTES}",
                bytes.len()
            ),
        ));
    }
    match serde_json::from_slice::<Value>(bytes) {
        Ok(Value::Object(obj)) => Ok(obj),
        Ok(_) | Err(_) => Err(exoglove_haptics::decode(bytes)
            .err()
            .unwrap_or_else(|| Refusal::new(Code::BadJson, "not a JSON object"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use exoglove_core::JointName;
    use exoglove_haptics::{Haptics, JointInfo};
    use proptest::prelude::*;

    const T: &str = "T";

    fn router() -> HandsRouter {
        let hands = ["left", "right"]
            .into_iter()
            .map(|h| {
                let hub = HapticsHub::default();
                let joints = ["index.mp", "index.pip"]
                    .into_iter()
                    .map(|j| JointInfo {
                        name: JointName::parse(j).unwrap(),
                        max_force_n: 12.0,
                        max_torque_nmm: 200.0,
                    })
                    .collect();
                hub.install(Haptics::new(joints, Some(T.into())));
                hub.set_time(1_000);
                (h.to_owned(), hub)
            })
            .collect();
        HandsRouter::new(hands)
    }

    /// The force set-points of `hand`'s joints (None: no client force).
    fn forces(r: &HandsRouter, hand: &str) -> Vec<Option<f64>> {
        r.hub(hand)
            .unwrap()
            .with(|h| {
                h.overrides()
                    .iter()
                    .map(|o| match o.force {
                        Some(exoglove_force::ClientForce::Newtons(n)) => Some(n),
                        Some(exoglove_force::ClientForce::TorqueNmm(t)) => Some(-t),
                        None => None,
                    })
                    .collect()
            })
            .unwrap()
    }

    fn send(r: &HandsRouter, key: &str, msg: &str) -> Ack {
        r.handle(key, msg.as_bytes())
    }

    const CLAIM: &str = r#"{"op":"claim","client":"app","token":"T"}"#;

    #[test]
    fn a_command_to_a_left_joint_changes_only_the_left_hand() {
        let r = router();
        assert!(send(&r, "udp a", CLAIM).ok);
        let a = send(
            &r,
            "udp a",
            r#"{"op":"force","joint":"left.index.pip","force_n":3,"token":"T","id":4}"#,
        );
        assert!(a.ok, "{}", a.to_json());
        assert_eq!(a.ack, Some(4));
        assert_eq!(forces(&r, "left"), [None, Some(3.0)]);
        assert_eq!(forces(&r, "right"), [None, None]);
        let a = send(
            &r,
            "udp a",
            r#"{"op":"force","joint":"right.index.mp","force_n":2,"token":"T"}"#,
        );
        assert!(a.ok, "{}", a.to_json());
        assert_eq!(forces(&r, "right"), [Some(2.0), None]);
        assert_eq!(forces(&r, "left"), [None, Some(3.0)]);
        // The leases run out in each hand's own device time.
        r.hub("left").unwrap().set_time(1_000 + 100_000);
        assert_eq!(forces(&r, "left"), [None, None]);
        assert_eq!(forces(&r, "right"), [Some(2.0), None]);
        // A release of both ends the rest at once.
        assert!(send(&r, "udp a", r#"{"op":"release","token":"T"}"#).ok);
        assert_eq!(forces(&r, "right"), [None, None]);
    }

    #[test]
    fn an_unprefixed_name_is_refused_naming_it_and_the_hands() {
        let r = router();
        assert!(send(&r, "udp a", CLAIM).ok);
        let a = send(
            &r,
            "udp a",
            r#"{"op":"force","joint":"index.pip","force_n":3,"token":"T","id":9}"#,
        );
        assert!(!a.ok);
        assert_eq!(a.ack, Some(9));
        assert_eq!(a.code, Some(Code::UnknownJoint));
        let why = a.reason.unwrap();
        assert!(
            why.contains("index.pip")
                && why.contains("left.index.pip")
                && why.contains("right.index.pip"),
            "{why}"
        );
        for m in [
            r#"{"op":"curl_limit","finger":"index","max_theta_deg":30,"token":"T"}"#,
            r#"{"op":"brake","joint":"middle.index.pip","lock":true,"token":"T"}"#,
            r#"{"op":"scene_remove","name":"wall","token":"T"}"#,
            r#"{"op":"force","joint":"left.index.pip","force_n":3,"token":"T","hand":"left"}"#,
        ] {
            let a = send(&r, "udp a", m);
            assert!(!a.ok, "{m}: {}", a.to_json());
        }
        assert_eq!(forces(&r, "left"), [None, None]);
        assert_eq!(forces(&r, "right"), [None, None]);
    }

    #[test]
    fn a_claim_of_both_is_all_or_nothing_and_may_name_one_hand() {
        let r = router();
        // Another client holds the right hand only.
        let a = send(
            &r,
            "udp b",
            r#"{"op":"claim","client":"other","token":"T","hand":"right"}"#,
        );
        assert!(a.ok, "{}", a.to_json());
        let a = send(&r, "udp a", CLAIM);
        assert!(!a.ok);
        assert_eq!(a.code, Some(Code::Held));
        // ... so the left hand was not kept either.
        assert_eq!(r.hub("left").unwrap().holder(), None);
        let a = send(
            &r,
            "udp a",
            r#"{"op":"force","joint":"left.index.pip","force_n":3,"token":"T"}"#,
        );
        assert_eq!(a.code, Some(Code::NotHolder), "{}", a.to_json());
        // One hand each.
        let a = send(
            &r,
            "udp a",
            r#"{"op":"claim","client":"app","token":"T","hand":"left"}"#,
        );
        assert!(a.ok, "{}", a.to_json());
        let a = send(
            &r,
            "udp a",
            r#"{"op":"force","joint":"right.index.pip","force_n":3,"token":"T"}"#,
        );
        assert_eq!(a.code, Some(Code::Held), "{}", a.to_json());
        assert_eq!(forces(&r, "right"), [None, None]);
        // Closing a client ends its claims on both hands.
        r.disconnect("udp b");
        assert_eq!(r.hub("right").unwrap().holder(), None);
    }

    #[test]
    fn osc_names_the_hand_in_the_address() {
        use rosc::{OscMessage, OscPacket, OscType, encoder};
        let r = router();
        let pkt = |addr: &str, args: Vec<OscType>| {
            encoder::encode(&OscPacket::Message(OscMessage {
                addr: addr.into(),
                args,
            }))
            .unwrap()
        };
        let t = || OscType::String(T.into());
        let a = r.handle_osc(
            "udp a",
            &pkt(
                "/exoglove/haptics/claim",
                vec![t(), OscType::String("app".into())],
            ),
        );
        assert!(a[0].ok, "{}", a[0].to_json());
        let a = r.handle_osc(
            "udp a",
            &pkt(
                "/exoglove/right/haptics/force/index/pip",
                vec![t(), OscType::Float(2.5)],
            ),
        );
        assert!(a[0].ok, "{}", a[0].to_json());
        assert_eq!(forces(&r, "right"), [None, Some(2.5)]);
        assert_eq!(forces(&r, "left"), [None, None]);
        for addr in [
            "/exoglove/haptics/force/index/pip",
            "/exoglove/up/haptics/force/index/pip",
        ] {
            let a = r.handle_osc("udp a", &pkt(addr, vec![t(), OscType::Float(2.5)]));
            assert!(!a[0].ok, "{addr}: {}", a[0].to_json());
        }
        let json = r#"{"op":"force","joint":"left.index.mp","force_n":1,"token":"T"}"#;
        let a = r.handle_osc(
            "udp a",
            &pkt("/exoglove/haptics/json", vec![OscType::String(json.into())]),
        );
        assert!(a[0].ok, "{}", a[0].to_json());
        assert_eq!(forces(&r, "left"), [Some(1.0), None]);
    }

    proptest! {
        /// Hostile input: no bytes, and no message without the token,
        /// change either hand.
        #[test]
        fn hostile_input_changes_nothing(
            bytes in proptest::collection::vec(any::<u8>(), 0..600),
            joint in "(left|right|up)?\\.?(index|middle)\\.(pip|mp)",
            force in -1e3f64..1e3,
        ) {
            let r = router();
            // A client holds both hands, with the token; the others have none.
            prop_assert!(send(&r, "udp a", CLAIM).ok);
            let _ = r.handle("udp x", &bytes);
            let _ = r.handle_osc("udp x", &bytes);
            let m = format!(r#"{{"op":"force","joint":"{joint}","force_n":{force},"token":"U"}}"#);
            prop_assert!(!send(&r, "udp a", &m).ok);
            let m = format!(r#"{{"op":"force","joint":"{joint}","force_n":{force}}}"#);
            prop_assert!(!send(&r, "udp a", &m).ok);
            prop_assert_eq!(forces(&r, "left"), vec![None, None]);
            prop_assert_eq!(forces(&r, "right"), vec![None, None]);
            prop_assert!(r.hub("left").unwrap().holder().unwrap().ends_with("(udp a)"));
        }
    }
}
