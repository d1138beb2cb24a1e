//! Answers to the sender: accepted, or refused with a code and a reason.

use serde::Serialize;

/// Why a command was refused (the `code` of the answer).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Code {
    /// Not JSON, not an object, or a key twice in one object.
    BadJson,
    /// Not a well-formed OSC packet (a bundle element's size, an empty
    /// bundle, bundles nested too deep, bytes past the end).
    BadOsc,
    /// Larger than the message limit.
    TooLarge,
    /// An `op` that does not exist.
    UnknownOp,
    /// A field missing, unknown or of the wrong type.
    BadField,
    /// A number out of its range (negative, above the joint's limit, a lease too long).
    OutOfRange,
    /// A joint or finger the glove does not have.
    UnknownJoint,
    /// An object this client did not add.
    UnknownObject,
    /// No token, or not the run's.
    BadToken,
    /// Another client holds the glove.
    Held,
    /// This client has not claimed the glove.
    NotHolder,
    /// Force feedback is off, paused, stopped or the stream is stale.
    Inhibited,
    /// More commands per second than allowed.
    RateLimited,
    /// Too many objects from this client.
    TooMany,
}

/// A refused command: what and why, in words a user can act on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{reason}")]
pub struct Refusal {
    /// The machine-readable reason.
    pub code: Code,
    /// The human-readable reason.
    pub reason: String,
    /// The message's `id`, when it got that far.
    pub id: Option<u64>,
}

impl Refusal {
    /// A refusal with `code` and `reason`.
    pub fn new(code: Code, reason: impl Into<String>) -> Refusal {
        Refusal {
            code,
            reason: reason.into(),
            id: None,
        }
    }

    /// The same, answering message `id`.
    pub fn with_id(mut self, id: Option<u64>) -> Refusal {
        self.id = id;
        self
    }
}

/// The answer to one message.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ack {
    /// The message's `id` (null without one).
    pub ack: Option<u64>,
    /// Accepted.
    pub ok: bool,
    /// The op answered (absent when the message did not decode that far).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub op: Option<&'static str>,
    /// Why refused.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub code: Option<Code>,
    /// Why refused, in words.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Who holds the glove now (after a claim or a refusal for `held`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub holder: Option<String>,
    /// When the lease of an accepted command ends, device time, microseconds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub expires_us: Option<u64>,
}

impl Ack {
    /// Accepted `op` of message `id`.
    pub fn accepted(id: Option<u64>, op: &'static str) -> Ack {
        Ack {
            ack: id,
            ok: true,
            op: Some(op),
            code: None,
            reason: None,
            holder: None,
            expires_us: None,
        }
    }

    /// Refused.
    pub fn refused(r: Refusal, op: Option<&'static str>) -> Ack {
        Ack {
            ack: r.id,
            ok: false,
            op,
            code: Some(r.code),
            reason: Some(r.reason),
            holder: None,
            expires_us: None,
        }
    }

    /// One JSON line (without the newline).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_else(|_| {
            r#"{"ack":null,"ok":false,"code":"bad_json","reason":"answer not encodable"}"#.into()
        })
    }
}
