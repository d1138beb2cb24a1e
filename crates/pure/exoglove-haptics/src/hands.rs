//! The commands of a two-glove run, routed to a hand.
//!
//! A two-glove run takes commands for both hands on one channel. Every
//! name that belongs to a hand starts with the hand, as on the streams:
//! joints `left.index.pip`, fingers `left.index` (a curl limit), objects
//! `left.wall` (a scene object lives in one hand's frame). [`route`] says
//! which hand a message is for and gives that hand the message with its
//! names as in a one-glove run (`index.pip`); the hand's own [`Haptics`]
//! then checks it (the token, the claim, the limits, the leases) exactly as
//! in a one-glove run. A name without a hand, a `hand` field on anything
//! but a claim or a release, or a hand the address and the message disagree
//! on is refused, naming the name and the hands: nothing reaches either
//! hand.
//!
//! `claim` and `release` are for both hands unless they name one
//! (`"hand":"left"`, or the hand of the OSC address); [`dispatch`] makes a
//! claim of both all or nothing: when one hand refuses (another client
//! holds it), a hand it was just given is released again. Each hand keeps
//! its own holder and its own leases in its own device time.
//!
//! OSC names the hand in the address, `/exoglove/left/haptics/force/index/pip`
//! ([`osc_hand`] splits it off; the decoding of OSC is the edge's), or
//! sends `/exoglove/haptics/json` with the names prefixed in the JSON.
//!
//! **Pure:** messages in, a [`Route`] or a [`Refusal`] out; [`dispatch`]
//! applies a route to whatever holds the two hands' states ([`HandStates`]:
//! [`PerHand`]`<`[`Haptics`]`>` here, the live hubs on the edge).
//!
//! ```
//! use exoglove_core::{Hand, JointName};
//! use exoglove_haptics::hands::{Route, route};
//! use exoglove_haptics::Command;
//!
//! let r = route(br#"{"op":"force","joint":"left.index.pip","force_n":3,"token":"T"}"#).unwrap();
//! let Route::One(Hand::Left, Ok(m)) = r else { panic!("not the left hand") };
//! assert_eq!(m.command, Command::Force { joint: JointName::parse("index.pip").unwrap(), force_n: 3.0 });
//! assert!(route(br#"{"op":"force","joint":"index.pip","force_n":3,"token":"T"}"#).is_err());
//! ```

use crate::command::{Command, MAX_MESSAGE_BYTES, Message, clip, decode, decode_object};
use crate::refusal::{Ack, Code, Refusal};
use crate::state::Haptics;
use exoglove_core::{Hand, HandJoint};
use serde_json::{Map, Value};

/// One value for each hand.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PerHand<T> {
    /// The left hand's.
    pub left: T,
    /// The right hand's.
    pub right: T,
}

impl<T> PerHand<T> {
    /// `left` and `right`.
    pub const fn new(left: T, right: T) -> PerHand<T> {
        PerHand { left, right }
    }

    /// One value per hand, `f` of the hand.
    pub fn from_fn(mut f: impl FnMut(Hand) -> T) -> PerHand<T> {
        PerHand {
            left: f(Hand::Left),
            right: f(Hand::Right),
        }
    }

    /// The value of `hand`.
    pub fn get(&self, hand: Hand) -> &T {
        match hand {
            Hand::Left => &self.left,
            Hand::Right => &self.right,
        }
    }

    /// The value of `hand`, to change.
    pub fn get_mut(&mut self, hand: Hand) -> &mut T {
        match hand {
            Hand::Left => &mut self.left,
            Hand::Right => &mut self.right,
        }
    }

    /// Each hand with its value, left first.
    pub fn iter(&self) -> impl Iterator<Item = (Hand, &T)> {
        Hand::ALL.into_iter().map(|h| (h, self.get(h)))
    }
}

impl<T> std::ops::Index<Hand> for PerHand<T> {
    type Output = T;
    fn index(&self, hand: Hand) -> &T {
        self.get(hand)
    }
}

impl<T> std::ops::IndexMut<Hand> for PerHand<T> {
    fn index_mut(&mut self, hand: Hand) -> &mut T {
        self.get_mut(hand)
    }
}

/// Where one message goes.
#[derive(Debug, Clone, PartialEq)]
pub enum Route {
    /// A command for one hand, its names without the hand (`index.pip`).
    /// A message that names a hand but then does not decode is still that
    /// hand's to refuse (its state counts the refusal).
    One(Hand, Result<Message, Refusal>),
    /// A claim or a release for each of these hands, left first: both,
    /// unless the message (or its OSC address) named one. A claim of both
    /// is all or nothing ([`dispatch`]).
    Each(Vec<Hand>, Message),
}

/// `left, right`: the hands of a two-glove run, for refusals.
const HANDS: &str = "left, right";

/// `left.NAME or right.NAME`.
fn examples(name: &str) -> String {
    Hand::ALL
        .iter()
        .map(|h| HandJoint::qualify(*h, name))
        .collect::<Vec<_>>()
        .join(" or ")
}

/// Routes one JSON message of a two-glove run (see the module docs); the
/// refusals of [`decode`] for bytes that are not a JSON object.
pub fn route(bytes: &[u8]) -> Result<Route, Refusal> {
    route_object(parse_object(bytes)?, None)
}

/// `bytes` as a JSON object, with the refusals of [`decode`] (too large,
/// not JSON, not an object).
pub fn parse_object(bytes: &[u8]) -> Result<Map<String, Value>, Refusal> {
    if bytes.len() > MAX_MESSAGE_BYTES {
        return Err(Refusal::new(
            Code::TooLarge,
            format!(
                "message of {} bytes; at most {MAX_MESSAGE_BYTES}",
                bytes.len()
            ),
        ));
    }
    match crate::command::parse(bytes) {
        Ok(Value::Object(obj)) => Ok(obj),
        Ok(_) | Err(_) => Err(decode(bytes)
            .err()
            .unwrap_or_else(|| Refusal::new(Code::BadJson, "not a JSON object"))),
    }
}

/// Routes one message object. `hand`: the hand an OSC address named; the
/// message's names are then plain (`index.pip`), as in a one-glove run.
pub fn route_object(mut obj: Map<String, Value>, hand: Option<Hand>) -> Result<Route, Refusal> {
    let id = obj.get("id").and_then(Value::as_u64);
    let refuse = |code: Code, reason: String| Refusal::new(code, reason).with_id(id);
    let named = obj.remove("hand");
    let op = obj.get("op").and_then(Value::as_str).unwrap_or_default();
    if matches!(op, "claim" | "release") {
        let targets: Vec<Hand> = match (named, hand) {
            (None, Some(h)) => vec![h],
            (None, None) => Hand::ALL.to_vec(),
            (Some(Value::String(h)), _) => match Hand::parse(&h) {
                Some(n) if hand.is_none_or(|a| a == n) => vec![n],
                _ => {
                    return Err(refuse(
                        Code::BadField,
                        format!("`hand` {} is not a hand of this run ({HANDS})", clip(&h)),
                    ));
                }
            },
            (Some(_), _) => {
                return Err(refuse(
                    Code::BadField,
                    "`hand` must be a string: left or right".to_owned(),
                ));
            }
        };
        return Ok(Route::Each(targets, decode_object(&obj)?));
    }
    if named.is_some() {
        return Err(refuse(
            Code::BadField,
            format!(
                "`hand` is for claim and release only; name the joint with its hand ({})",
                examples("index.pip")
            ),
        ));
    }
    let hand = match hand {
        Some(h) => h,
        None => hand_of(&mut obj).map_err(|r| r.with_id(id))?,
    };
    Ok(Route::One(hand, decode_object(&obj)))
}

/// The hand a message's name starts with; the name left without it.
fn hand_of(obj: &mut Map<String, Value>) -> Result<Hand, Refusal> {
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
        // The message's own refusal: an unknown op, a name missing or of
        // the wrong type.
        return Err(decode_object(obj).err().unwrap_or_else(|| {
            Refusal::new(
                Code::BadField,
                "the message names no joint, finger or object",
            )
        }));
    };
    match HandJoint::split_hand(name) {
        Some((hand, rest)) => {
            *name = rest.to_owned();
            Ok(hand)
        }
        None => Err(Refusal::new(
            code,
            format!(
                "{what} {} names no hand: this run has two gloves ({HANDS}); name it {}",
                clip(name),
                examples(&clip(name))
            ),
        )),
    }
}

/// The hand an OSC address names, `/exoglove/HAND/haptics/...`, and the
/// address without it (`/exoglove/haptics/...`, as in a one-glove run);
/// `None` for an address that names no hand (`/exoglove/haptics/json`,
/// `/exoglove/haptics/claim`). An address with something else where the
/// hand goes is refused, naming it.
pub fn osc_hand(addr: &str) -> Result<Option<(Hand, String)>, Refusal> {
    let Some(rest) = addr.strip_prefix("/exoglove/") else {
        return Ok(None);
    };
    let Some((h, tail)) = rest.split_once('/') else {
        return Ok(None);
    };
    if !tail.starts_with("haptics/") {
        return Ok(None);
    }
    match Hand::parse(h) {
        Some(hand) => Ok(Some((hand, format!("/exoglove/{tail}")))),
        None => Err(Refusal::new(
            Code::UnknownOp,
            format!(
                "address {}: no hand {} in this run ({HANDS})",
                clip(addr),
                clip(h)
            ),
        )),
    }
}

/// The haptics states of the two hands, as [`dispatch`] applies routes to
/// them.
pub trait HandStates {
    /// Applies one routed (or refused) message of client `key` to `hand`'s
    /// state; its answer.
    fn apply(&mut self, hand: Hand, key: &str, m: Result<Message, Refusal>) -> Ack;

    /// Whether client `key` holds `hand`.
    fn holds(&self, hand: Hand, key: &str) -> bool;
}

impl HandStates for PerHand<Haptics> {
    fn apply(&mut self, hand: Hand, key: &str, m: Result<Message, Refusal>) -> Ack {
        let h = &mut self[hand];
        match m {
            Ok(m) => h.apply(key, m),
            Err(r) => {
                h.refused += 1;
                Ack::refused(r, None)
            }
        }
    }

    fn holds(&self, hand: Hand, key: &str) -> bool {
        self[hand].holder().is_some_and(|h| h.key == key)
    }
}

/// Applies a route of client `key`'s message to `states` and answers it:
/// a refused route changes nothing; a command goes to its hand; a claim or
/// release to each of its hands, a claim of both all or nothing (when one
/// hand refuses, a hand this claim just gave is released again, and the
/// refusal is the answer).
pub fn dispatch<S: HandStates + ?Sized>(
    states: &mut S,
    key: &str,
    route: Result<Route, Refusal>,
) -> Ack {
    match route {
        Err(r) => Ack::refused(r, None),
        Ok(Route::One(hand, m)) => states.apply(hand, key, m),
        Ok(Route::Each(targets, m)) => {
            let claim = matches!(m.command, Command::Claim { .. });
            let mut given: Vec<Hand> = Vec::new();
            let mut first: Option<Ack> = None;
            for &hand in &targets {
                let held_before = states.holds(hand, key);
                let ack = states.apply(hand, key, Ok(m.clone()));
                if !ack.ok {
                    if claim {
                        // All or nothing: the hands given by this claim go back.
                        let mut release = m.clone();
                        release.command = Command::Release;
                        for &g in &given {
                            let _ = states.apply(g, key, Ok(release.clone()));
                        }
                    }
                    return ack;
                }
                if claim && !held_before {
                    given.push(hand);
                }
                first.get_or_insert(ack);
            }
            first.unwrap_or_else(|| Ack::refused(Refusal::new(Code::BadField, "no hand"), None))
        }
    }
}

/// Routes and applies one JSON message of client `key` to both hands'
/// states ([`route`], then [`dispatch`]).
pub fn handle<S: HandStates + ?Sized>(states: &mut S, key: &str, bytes: &[u8]) -> Ack {
    dispatch(states, key, route(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;
    use exoglove_core::JointName;

    fn joint(s: &str) -> JointName {
        JointName::parse(s).unwrap()
    }

    fn one(bytes: &str) -> (Hand, Message) {
        match route(bytes.as_bytes()) {
            Ok(Route::One(h, Ok(m))) => (h, m),
            other => panic!("{bytes}: {other:?}"),
        }
    }

    #[test]
    fn a_prefixed_joint_goes_to_its_hand_without_the_prefix() {
        let (h, m) =
            one(r#"{"op":"force","joint":"right.index.mp","force_n":2,"token":"T","id":3}"#);
        assert_eq!(h, Hand::Right);
        assert_eq!(m.id, Some(3));
        assert_eq!(m.token.as_deref(), Some("T"));
        assert_eq!(
            m.command,
            Command::Force {
                joint: joint("index.mp"),
                force_n: 2.0
            }
        );
        let (h, m) = one(r#"{"op":"curl_limit","finger":"left.index","max_theta_deg":30}"#);
        assert_eq!(h, Hand::Left);
        assert!(matches!(m.command, Command::CurlLimit { .. }), "{m:?}");
        let (h, m) = one(r#"{"op":"scene_remove","name":"left.wall"}"#);
        assert_eq!(h, Hand::Left);
        assert_eq!(
            m.command,
            Command::SceneRemove {
                name: "wall".into()
            }
        );
    }

    #[test]
    fn an_unprefixed_name_is_refused_naming_it_and_both_spellings() {
        let r = route(br#"{"op":"force","joint":"index.pip","force_n":3,"id":9}"#).unwrap_err();
        assert_eq!(r.code, Code::UnknownJoint);
        assert_eq!(r.id, Some(9));
        assert_eq!(
            r.reason,
            "joint index.pip names no hand: this run has two gloves (left, right); name it left.index.pip or right.index.pip"
        );
        let r = route(br#"{"op":"scene_move","name":"wall","center_mm":[0,0,0]}"#).unwrap_err();
        assert_eq!(r.code, Code::UnknownObject);
        let r = route(br#"{"op":"force","joint":"left.index.pip","force_n":3,"hand":"left"}"#)
            .unwrap_err();
        assert_eq!(r.code, Code::BadField);
        assert_eq!(
            r.reason,
            "`hand` is for claim and release only; name the joint with its hand (left.index.pip or right.index.pip)"
        );
    }

    #[test]
    fn claims_are_for_both_hands_unless_one_is_named() {
        match route(br#"{"op":"claim","client":"a"}"#) {
            Ok(Route::Each(t, m)) => {
                assert_eq!(t, Hand::ALL);
                assert_eq!(m.command, Command::Claim { client: "a".into() });
            }
            other => panic!("{other:?}"),
        }
        match route(br#"{"op":"release","hand":"right"}"#) {
            Ok(Route::Each(t, _)) => assert_eq!(t, [Hand::Right]),
            other => panic!("{other:?}"),
        }
        let obj = parse_object(br#"{"op":"claim","client":"a","hand":"left"}"#).unwrap();
        let r = route_object(obj, Some(Hand::Right)).unwrap_err();
        assert_eq!(
            r.reason,
            "`hand` left is not a hand of this run (left, right)"
        );
        let r = route(br#"{"op":"claim","client":"a","hand":1}"#).unwrap_err();
        assert_eq!(r.reason, "`hand` must be a string: left or right");
    }

    #[test]
    fn an_osc_address_names_its_hand() {
        assert_eq!(
            osc_hand("/exoglove/left/haptics/force/index/pip").unwrap(),
            Some((Hand::Left, "/exoglove/haptics/force/index/pip".into()))
        );
        assert_eq!(osc_hand("/exoglove/haptics/json").unwrap(), None);
        let r = osc_hand("/exoglove/up/haptics/force/index/pip").unwrap_err();
        assert_eq!(r.code, Code::UnknownOp);
        assert_eq!(
            r.reason,
            "address /exoglove/up/haptics/force/index/pip: no hand up in this run (left, right)"
        );
    }

    #[test]
    fn bytes_that_are_no_object_get_the_decoders_refusal() {
        for b in [&b"[1]"[..], b"\xff", b"null"] {
            assert_eq!(route(b).unwrap_err(), decode(b).unwrap_err(), "{b:?}");
        }
        let big = vec![b' '; MAX_MESSAGE_BYTES + 1];
        assert_eq!(route(&big).unwrap_err().code, Code::TooLarge);
    }
}
