//! OSC commands under `/exoglove/haptics/...`, decoded into the same
//! [`Message`]s as JSON (and checked by the same code, the pure
//! `exoglove-haptics`; OSC's `rosc` stays on the edge).
//!
//! Every message's first argument is the run's token (a string); a last
//! integer argument, where shown, is the lease `ttl_ms`:
//!
//! | address | arguments |
//! |---|---|
//! | `/exoglove/haptics/claim` | token, client name, \[ttl_ms\] |
//! | `/exoglove/haptics/release` | token |
//! | `/exoglove/haptics/force/<finger>/<joint>` | token, force N (float), \[ttl_ms\] |
//! | `/exoglove/haptics/torque/<finger>/<joint>` | token, torque N mm (float), \[ttl_ms\] |
//! | `/exoglove/haptics/brake/<finger>/<joint>` | token, lock (int 0/1 or bool), \[ttl_ms\] |
//! | `/exoglove/haptics/curl_limit/<finger>` or `.../<finger>/<joint>` | token, max theta deg (float), \[ttl_ms\] |
//! | `/exoglove/haptics/scene_move/<name>` | token, x, y, z mm (floats), \[ttl_ms\] |
//! | `/exoglove/haptics/scene_remove/<name>` | token |
//! | `/exoglove/haptics/json` | one JSON message as a string (any op, e.g. `scene_add`) |
//!
//! A packet (at most [`exoglove_haptics::MAX_MESSAGE_BYTES`]) may be a bundle of at
//! most [`MAX_BUNDLE_MESSAGES`] messages; nested bundles (at most
//! [`MAX_BUNDLE_DEPTH`] deep) count their messages.
//!
//! **Every packet is answered.** The bundle structure is walked here, not
//! left to `rosc` (which stops at the first element it cannot read and
//! returns the bundle so far, so a broken bundle got no answer at all): a
//! packet is checked whole before any of its messages is applied, and one
//! that is not well-formed (an element's size zero, negative, not a multiple
//! of 4 or past the end; an empty bundle; bundles nested too deep; a
//! message that does not decode or has bytes after it) gets one refusal,
//! `bad_osc`, naming what and at which byte, and changes nothing.

use exoglove_haptics::command::{MAX_MESSAGE_BYTES, Message, clip, decode, decode_object};
use exoglove_haptics::{Code, Refusal};
use rosc::{OscMessage, OscPacket, OscType};
use serde_json::{Map, Value};

/// The address prefix.
pub const OSC_PREFIX: &str = "/exoglove/haptics/";
/// Most messages one packet may carry.
pub const MAX_BUNDLE_MESSAGES: usize = 64;
/// Deepest nesting of bundles (a bundle in a bundle is depth 2).
pub const MAX_BUNDLE_DEPTH: usize = 8;

/// The tag a bundle starts with.
const BUNDLE_TAG: &[u8] = b"#bundle\0";
/// A bundle's header: the tag and the time tag.
const BUNDLE_HEADER: usize = 16;

/// Decodes one OSC packet into its messages (each decoded or refused), at
/// most [`MAX_BUNDLE_MESSAGES`] answers. Never panics.
pub fn decode_osc(bytes: &[u8]) -> Vec<Result<Message, Refusal>> {
    each_message(bytes, message, Err)
}

/// What one OSC message says, before it is decoded: a message object as
/// JSON has it (`/exoglove/haptics/<op>/...`), or the JSON text of
/// `/exoglove/haptics/json`.
#[derive(Debug, Clone, PartialEq)]
pub enum OscCommand {
    /// The message as a JSON object (joint names `finger.joint`).
    Object(Map<String, Value>),
    /// The string argument of `/exoglove/haptics/json`.
    Json(String),
}

/// `f` of every message of one OSC packet (at most [`MAX_BUNDLE_MESSAGES`]
/// answers; `refuse` makes the answer of a packet that is too large or not
/// OSC). Never panics.
pub fn each_message<R>(
    bytes: &[u8],
    mut f: impl FnMut(&OscMessage) -> R,
    refuse: impl Fn(Refusal) -> R,
) -> Vec<R> {
    if bytes.len() > MAX_MESSAGE_BYTES {
        return vec![refuse(Refusal::new(
            Code::TooLarge,
            format!(
                "OSC packet of {} bytes; at most {MAX_MESSAGE_BYTES}",
                bytes.len()
            ),
        ))];
    }
    let messages = match messages(bytes) {
        Ok(m) => m,
        Err(r) => return vec![refuse(r)],
    };
    let mut out = Vec::with_capacity(messages.len().min(MAX_BUNDLE_MESSAGES + 1));
    for m in &messages {
        if out.len() >= MAX_BUNDLE_MESSAGES {
            out.push(refuse(Refusal::new(
                Code::TooLarge,
                format!("more than {MAX_BUNDLE_MESSAGES} messages in one packet"),
            )));
            break;
        }
        out.push(f(m));
    }
    out
}

fn bad_osc(what: String) -> Refusal {
    Refusal::new(Code::BadOsc, what)
}

/// Every message of a packet, in order, or the refusal of the packet when
/// any part of it is not well-formed. The work is one pass over at most
/// [`MAX_MESSAGE_BYTES`] bytes (every element has at least 4 bytes of
/// size), the nesting at most [`MAX_BUNDLE_DEPTH`].
fn messages(bytes: &[u8]) -> Result<Vec<OscMessage>, Refusal> {
    if !bytes.starts_with(BUNDLE_TAG) {
        return Ok(vec![one_message(bytes, 0, "not an OSC packet")?]);
    }
    let mut out = Vec::new();
    // The open bundles: the bytes of each not yet read, and where they start.
    let mut open: Vec<(&[u8], usize)> = vec![bundle_body(bytes, 0, 1)?];
    while let Some(&(rest, here)) = open.last() {
        if rest.is_empty() {
            open.pop();
            continue;
        }
        let Some((size, tail)) = rest.split_first_chunk::<4>() else {
            return Err(bad_osc(format!(
                "bundle element at byte {here}: {} bytes left, too few for its size (4 bytes)",
                rest.len()
            )));
        };
        let size = i32::from_be_bytes(*size);
        let Ok(len) = usize::try_from(size) else {
            return Err(bad_osc(format!(
                "bundle element at byte {here}: size {size} is negative"
            )));
        };
        if len > tail.len() {
            return Err(bad_osc(format!(
                "bundle element at byte {here}: size {size} runs past the end of the packet ({} bytes left)",
                tail.len()
            )));
        }
        if len == 0 || len % 4 != 0 {
            return Err(bad_osc(format!(
                "bundle element at byte {here}: size {size} is not a positive multiple of 4"
            )));
        }
        let (element, after) = tail.split_at(len);
        if let Some(top) = open.last_mut() {
            *top = (after, here + 4 + len);
        }
        let start = here + 4;
        if element.starts_with(BUNDLE_TAG) {
            let depth = open.len() + 1;
            open.push(bundle_body(element, start, depth)?);
        } else {
            out.push(one_message(element, start, "bundle element")?);
        }
    }
    Ok(out)
}

/// The elements of the bundle `b` (at byte `at`, nested `depth` deep).
fn bundle_body(b: &[u8], at: usize, depth: usize) -> Result<(&[u8], usize), Refusal> {
    if depth > MAX_BUNDLE_DEPTH {
        return Err(bad_osc(format!(
            "bundle at byte {at}: bundles nested deeper than {MAX_BUNDLE_DEPTH}"
        )));
    }
    if b.len() < BUNDLE_HEADER {
        return Err(bad_osc(format!(
            "bundle at byte {at}: {} bytes, shorter than its header ({BUNDLE_HEADER} bytes)",
            b.len()
        )));
    }
    if b.len() == BUNDLE_HEADER {
        return Err(bad_osc(format!(
            "bundle at byte {at}: empty (a bundle carries at least one message)"
        )));
    }
    Ok((&b[BUNDLE_HEADER..], at + BUNDLE_HEADER))
}

/// The OSC message that is exactly `b` (at byte `at`).
fn one_message(b: &[u8], at: usize, what: &str) -> Result<OscMessage, Refusal> {
    match rosc::decoder::decode_udp(b) {
        Ok(([], OscPacket::Message(m))) => Ok(m),
        Ok((rest, OscPacket::Message(_))) => Err(bad_osc(format!(
            "message at byte {at}: {} bytes after its end",
            rest.len()
        ))),
        Ok((_, OscPacket::Bundle(_))) => Err(bad_osc(format!(
            "{what} at byte {at}: a bundle where a message was expected"
        ))),
        Err(e) => Err(bad_osc(format!("{what} at byte {at}: {e}"))),
    }
}

fn arg_str(a: &OscType) -> Option<&str> {
    match a {
        OscType::String(s) => Some(s),
        _ => None,
    }
}

fn arg_num(a: &OscType) -> Option<f64> {
    match a {
        OscType::Float(x) => Some(f64::from(*x)),
        OscType::Double(x) => Some(*x),
        OscType::Int(x) => Some(f64::from(*x)),
        OscType::Long(x) => Some(*x as f64),
        _ => None,
    }
}

fn bad(addr: &str, what: &str) -> Refusal {
    Refusal::new(Code::BadField, format!("{}: {what}", clip(addr)))
}

/// One OSC message as a [`Message`].
pub fn message(m: &OscMessage) -> Result<Message, Refusal> {
    match command(m)? {
        OscCommand::Object(obj) => decode_object(&obj),
        OscCommand::Json(s) => decode(s.as_bytes()),
    }
}

/// One OSC message as the JSON object it stands for (or the JSON text of
/// `/exoglove/haptics/json`), not yet decoded.
pub fn command(m: &OscMessage) -> Result<OscCommand, Refusal> {
    let addr = m.addr.as_str();
    let Some(rest) = addr.strip_prefix(OSC_PREFIX) else {
        return Err(Refusal::new(
            Code::UnknownOp,
            format!("address {} is not under {OSC_PREFIX}", clip(addr)),
        ));
    };
    let parts: Vec<&str> = rest.split('/').collect();
    if parts[0] == "json" {
        let s = m
            .args
            .first()
            .and_then(arg_str)
            .ok_or_else(|| bad(addr, "needs one string argument, a JSON message"))?;
        return Ok(OscCommand::Json(s.to_owned()));
    }
    let mut args = m.args.iter();
    let token = args.next().and_then(arg_str).ok_or_else(|| {
        bad(
            addr,
            "the first argument must be the run's token (a string)",
        )
    })?;
    let mut obj = Map::new();
    obj.insert("op".into(), Value::String(parts[0].to_owned()));
    obj.insert("token".into(), Value::String(token.to_owned()));
    let joint = |obj: &mut Map<String, Value>| -> Result<(), Refusal> {
        match parts.as_slice() {
            [_, f, j] => {
                obj.insert("joint".into(), Value::String(format!("{f}.{j}")));
                Ok(())
            }
            _ => Err(bad(addr, "the address ends in /<finger>/<joint>")),
        }
    };
    let num = |a: Option<&OscType>, what: &str| -> Result<Value, Refusal> {
        a.and_then(arg_num)
            .and_then(serde_json::Number::from_f64)
            .map(Value::Number)
            .ok_or_else(|| bad(addr, &format!("needs {what} (a finite number)")))
    };
    let mut ttl_allowed = true;
    match parts[0] {
        "claim" => {
            let c = args
                .next()
                .and_then(arg_str)
                .ok_or_else(|| bad(addr, "needs the client name (a string)"))?;
            obj.insert("client".into(), Value::String(c.to_owned()));
        }
        "release" => ttl_allowed = false,
        "force" => {
            joint(&mut obj)?;
            obj.insert("force_n".into(), num(args.next(), "the force in N")?);
        }
        "torque" => {
            joint(&mut obj)?;
            obj.insert("torque_nmm".into(), num(args.next(), "the torque in N mm")?);
        }
        "brake" => {
            joint(&mut obj)?;
            let lock = match args.next() {
                Some(OscType::Bool(b)) => *b,
                Some(OscType::Int(0)) => false,
                Some(OscType::Int(1)) => true,
                _ => return Err(bad(addr, "needs lock: 0, 1, true or false")),
            };
            obj.insert("lock".into(), Value::Bool(lock));
        }
        "curl_limit" => {
            match parts.as_slice() {
                [_, f] => obj.insert("finger".into(), Value::String((*f).to_owned())),
                [_, f, j] => obj.insert("joint".into(), Value::String(format!("{f}.{j}"))),
                _ => {
                    return Err(bad(
                        addr,
                        "the address ends in /<finger> or /<finger>/<joint>",
                    ));
                }
            };
            obj.insert(
                "max_theta_deg".into(),
                num(args.next(), "the largest flexion in degrees")?,
            );
        }
        "scene_move" => {
            let [_, name] = parts.as_slice() else {
                return Err(bad(addr, "the address ends in /<object name>"));
            };
            obj.insert("name".into(), Value::String((*name).to_owned()));
            let c = [
                num(args.next(), "x in mm")?,
                num(args.next(), "y in mm")?,
                num(args.next(), "z in mm")?,
            ];
            obj.insert("center_mm".into(), Value::Array(c.to_vec()));
        }
        "scene_remove" => {
            let [_, name] = parts.as_slice() else {
                return Err(bad(addr, "the address ends in /<object name>"));
            };
            obj.insert("name".into(), Value::String((*name).to_owned()));
            ttl_allowed = false;
        }
        other => {
            return Err(Refusal::new(
                Code::UnknownOp,
                format!(
                    "unknown OSC command {}: claim, release, force, torque, brake, curl_limit, scene_move, scene_remove, json",
                    clip(other)
                ),
            ));
        }
    }
    if let Some(a) = args.next() {
        match a {
            OscType::Int(t) if ttl_allowed => {
                obj.insert("ttl_ms".into(), Value::from(*t));
            }
            _ => {
                return Err(bad(
                    addr,
                    "too many arguments (the last may be ttl_ms, an int)",
                ));
            }
        }
    }
    if args.next().is_some() {
        return Err(bad(addr, "too many arguments"));
    }
    Ok(OscCommand::Object(obj))
}
