//! A message of one glove of two (`exoglove run --hands FILE`, `exoglove
//! demo --hands 2`): every message of every transport names its hand the
//! same way.
//!
//! * JSON (the WebSocket, `--udp-out`): `"hand":"left"` is the object's
//!   first member (`{"hand":"left","type":"sample",...}`), on `sample`,
//!   `hello` and `status` alike ([`tag`]);
//! * every name of a joint is qualified by the hand
//!   ([`HandJoint::qualify`]: `left.index.pip`): the keys of a sample's
//!   `joints`, its `force.joints`, the `name` of each of `hello`'s `joints`
//!   ([`SampleMsg::for_hand`], [`HelloMsg::for_hand`]).
//!
//! A one-glove run's messages carry no `hand` and plain names
//! (`index.pip`). [`HandedMessage`] reads either.
//!
//! ```
//! use exoglove_schema::{Hand, HandedMessage, Message, StatusMsg, hand};
//!
//! let status: StatusMsg = serde_json::from_str(
//!     r#"{"connected":true,"rate_hz":1000.0,"drops":0,"corrupt_frames":0,
//!         "latency_p50_us":40.0,"latency_p99_us":90.0,"latency_max_us":120.0,
//!         "reconnects":0,"note":null}"#,
//! )?;
//! let line = hand::status_json(&status, Hand::Left);
//! assert!(line.starts_with(r#"{"hand":"left","type":"status","#));
//! let back = HandedMessage::from_json(&line)?;
//! assert_eq!(back.hand, Some(Hand::Left));
//! assert_eq!(back.message, Message::Status(status));
//! # Ok::<(), serde_json::Error>(())
//! ```

use crate::{HelloMsg, Message, SampleMsg, StatusMsg};
use exoglove_core::{Hand, HandJoint};
use serde::{Deserialize, Serialize};

/// `json`, one message object as this crate serialises it
/// (`{"type":...}`), with `"hand":"<hand>"` as its first member. A `json`
/// that starts with a hand already is returned as it is, and anything that
/// is not an object is too.
pub fn tag(json: &str, hand: Hand) -> String {
    if json.starts_with("{\"hand\":") {
        return json.to_owned();
    }
    match json.strip_prefix('{') {
        Some(rest) => {
            let sep = if rest.trim_start().starts_with('}') {
                ""
            } else {
                ","
            };
            format!("{{\"hand\":\"{}\"{sep}{rest}", hand.as_str())
        }
        None => json.to_owned(),
    }
}

/// `name` qualified by `hand` (`index.pip` -> `left.index.pip`); a name
/// that starts with `hand.` already is kept as it is.
fn qualified(hand: Hand, name: &str) -> String {
    match HandJoint::split_hand(name) {
        Some((h, _)) if h == hand => name.to_owned(),
        _ => HandJoint::qualify(hand, name),
    }
}

impl SampleMsg {
    /// This sample as a glove of two sends it: the keys of `joints` and the
    /// names of `force.joints` qualified by `hand` (`left.index.pip`;
    /// names qualified already are kept).
    pub fn for_hand(&self, hand: Hand) -> SampleMsg {
        let mut s = self.clone();
        s.joints = self
            .joints
            .iter()
            .map(|(k, v)| (qualified(hand, k), *v))
            .collect();
        if let Some(f) = &mut s.force {
            for j in &mut f.joints {
                *j = qualified(hand, j);
            }
        }
        s
    }
}

impl HelloMsg {
    /// This `hello` as a glove of two sends it: each joint's `name`
    /// qualified by `hand` (`left.index.pip`; names qualified already are
    /// kept). The `handedness` stays the glove description's.
    pub fn for_hand(&self, hand: Hand) -> HelloMsg {
        let mut h = self.clone();
        for j in &mut h.joints {
            j.name = qualified(hand, &j.name);
        }
        h
    }
}

/// A sample of one glove of two as one line of tagged JSON
/// (`{"hand":"left","type":"sample",...}`), its names qualified
/// ([`SampleMsg::for_hand`]).
pub fn sample_json(sample: &SampleMsg, hand: Hand) -> String {
    tag(&crate::sample_json(&sample.for_hand(hand)), hand)
}

/// A `hello` of one glove of two as one line of tagged JSON
/// (`{"hand":"left","type":"hello",...}`), its joints' names qualified
/// ([`HelloMsg::for_hand`]).
pub fn hello_json(hello: &HelloMsg, hand: Hand) -> String {
    tag(&crate::hello_json(&hello.for_hand(hand)), hand)
}

/// A `status` of one glove of two as one line of tagged JSON
/// (`{"hand":"left","type":"status",...}`).
pub fn status_json(status: &StatusMsg, hand: Hand) -> String {
    tag(&crate::status_json(status), hand)
}

/// Any message with the hand it names, if any: what a reader of a stream
/// that may carry two gloves parses each line into.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HandedMessage {
    /// The hand of a two-glove run's message; `None` in a one-glove run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hand: Option<Hand>,
    /// The message.
    #[serde(flatten)]
    pub message: Message,
}

impl HandedMessage {
    /// Parses one line of the stream (with or without `"hand"`).
    pub fn from_json(line: &str) -> Result<HandedMessage, serde_json::Error> {
        serde_json::from_str(line)
    }

    /// One line of JSON: the message as [`Message::to_json`] writes it,
    /// with `"hand"` first when there is one (the same bytes as [`tag`]).
    pub fn to_json(&self) -> String {
        // Serialising these plain structs cannot fail (no maps with non-string keys).
        serde_json::to_string(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ForceMsg, JointInfo, JointValue};
    use std::collections::BTreeMap;

    fn sample() -> SampleMsg {
        SampleMsg {
            seq: 7,
            session: 1,
            device_time_us: 7000,
            capture_ns: 1_700_000_000_000_000_123,
            publish_ns: 1_700_000_000_000_000_456,
            joints: BTreeMap::from([(
                "index.pip".to_owned(),
                JointValue {
                    theta_rad: 0.1 + 0.2,
                    alpha_rad: 1.0,
                    ok: true,
                },
            )]),
            forces_n: vec![0.25],
            force: Some(ForceMsg {
                mode: "active".into(),
                joints: vec!["index.pip".into()],
                setpoint_n: vec![1.0],
                measured_n: vec![0.5],
                pressure_kpa: vec![20.0],
                braked: vec![false],
                contacts: vec![],
                joint_mode: vec!["scene".into()],
                holder: None,
            }),
        }
    }

    #[test]
    fn a_hands_sample_names_its_hand_first_and_qualifies_every_joint_name() {
        let line = sample_json(&sample(), Hand::Right);
        assert!(
            line.starts_with(r#"{"hand":"right","type":"sample","seq":7,"#),
            "{line}"
        );
        let v: serde_json::Value = serde_json::from_str(&line).unwrap();
        assert!(v["joints"]["right.index.pip"].is_object(), "{line}");
        assert_eq!(v["force"]["joints"][0], "right.index.pip");
        // Qualifying twice changes nothing; tagging twice neither.
        let twice = sample().for_hand(Hand::Right).for_hand(Hand::Right);
        assert_eq!(twice, sample().for_hand(Hand::Right));
        assert_eq!(tag(&line, Hand::Right), line);
        // The typed reader gets the hand and the sample back, bit for bit,
        // and writes the same bytes.
        let back = HandedMessage::from_json(&line).unwrap();
        assert_eq!(back.hand, Some(Hand::Right));
        assert_eq!(
            back.message,
            Message::Sample(sample().for_hand(Hand::Right))
        );
        assert_eq!(back.to_json(), line);
    }

    #[test]
    fn a_one_glove_message_reads_without_a_hand_and_writes_as_before() {
        let line = crate::sample_json(&sample());
        let back = HandedMessage::from_json(&line).unwrap();
        assert_eq!(back.hand, None);
        assert_eq!(back.to_json(), line);
    }

    #[test]
    fn a_hands_hello_qualifies_its_joints_and_keeps_its_handedness() {
        let hello = HelloMsg::new(
            "0.1.0".into(),
            None,
            None,
            vec![JointInfo {
                name: "index.pip".into(),
                l1_mm: 30.0,
                h_mm: [22.0, 7.0, 25.0, 10.5],
                calibrated: false,
                e_max_deg: None,
            }],
        )
        .with_handedness(Hand::Left);
        let line = hello_json(&hello, Hand::Left);
        assert!(
            line.starts_with(r#"{"hand":"left","type":"hello","#),
            "{line}"
        );
        let v: serde_json::Value = serde_json::from_str(&line).unwrap();
        assert_eq!(v["joints"][0]["name"], "left.index.pip");
        assert_eq!(v["handedness"], "left");
        assert_eq!(tag("{}", Hand::Left), r#"{"hand":"left"}"#);
    }
}
