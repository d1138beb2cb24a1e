//! The command messages and their JSON decoding.
//!
//! One message is one JSON object with an `op` (what to do), the run's
//! `token`, an optional `id` (echoed in the answer) and an optional `ttl_ms`
//! (the lease: default [`DEFAULT_TTL_MS`], at most [`MAX_TTL_MS`]):
//!
//! ```json
//! {"op":"claim","client":"wall-demo","token":"T","id":1}
//! {"op":"force","joint":"index.pip","force_n":3.0,"ttl_ms":100,"token":"T","id":2}
//! {"op":"torque","joint":"index.pip","torque_nmm":40.0,"token":"T"}
//! {"op":"brake","joint":"index.mp","lock":true,"token":"T"}
//! {"op":"curl_limit","finger":"index","max_theta_deg":35.0,"token":"T"}
//! {"op":"scene_add","object":{"name":"wall","shape":"box","center_mm":[60,-20,0],"half_extents_mm":[40,5,40],"stiffness_n_per_mm":2.0},"token":"T"}
//! {"op":"scene_move","name":"wall","center_mm":[60,-25,0],"token":"T"}
//! {"op":"scene_remove","name":"wall","token":"T"}
//! {"op":"release","token":"T"}
//! ```
//!
//! Decoding checks the shape and the plain ranges (finite, non-negative, a
//! `finger.joint` name, a lease in range, a message of at most
//! [`MAX_MESSAGE_BYTES`], no key twice in any object); whether the joint exists and the force is within
//! its limit is checked against the glove when the command is applied
//! ([`crate::Haptics::apply`]). Every failure is a [`Refusal`] naming what
//! and where; decoding never panics on any input.

use crate::json::JsonError;
use crate::refusal::{Code, Refusal};
use exoglove_core::{Angle, Finger, JointName};
use exoglove_force::{ObjectSpec, SceneObject};
use serde_json::{Map, Value};

/// Default lease of a command, milliseconds.
pub const DEFAULT_TTL_MS: u64 = 100;
/// Longest lease a command may ask for, milliseconds.
pub const MAX_TTL_MS: u64 = 1000;
/// Largest message, bytes (a scene object fits many times over).
pub const MAX_MESSAGE_BYTES: usize = 4096;
/// Longest client name, characters.
pub const MAX_CLIENT_NAME: usize = 64;
/// Largest force or torque number a message may carry at all; the joint's
/// own limit (far lower) is checked when the command is applied.
const MAX_MAGNITUDE: f64 = 1e6;

/// Which joints a curl limit applies to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// One joint.
    Joint(JointName),
    /// Every joint of a finger.
    Finger(Finger),
}

/// What a message asks.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Become the controlling client, named `client` (for the dashboard and
    /// other clients' refusals).
    Claim {
        /// Display name.
        client: String,
    },
    /// Stop controlling: every joint and object of this client returns to
    /// idle now.
    Release,
    /// Tendon force set-point on a joint, N.
    Force {
        /// The joint.
        joint: JointName,
        /// Force, N (>= 0).
        force_n: f64,
    },
    /// Joint torque resisting flexion, N mm, through Eq 5.
    Torque {
        /// The joint.
        joint: JointName,
        /// Torque, N mm (>= 0).
        torque_nmm: f64,
    },
    /// Brake lock (`true`) or release.
    Brake {
        /// The joint.
        joint: JointName,
        /// Lock.
        lock: bool,
    },
    /// The joint (or every joint of the finger) may not flex past this.
    CurlLimit {
        /// Joint or finger.
        target: Target,
        /// Largest flexion.
        max_theta: Angle,
    },
    /// Add an object to the scene (replaces this client's object of the same name).
    SceneAdd {
        /// The object, checked like a scene file's.
        object: SceneObject,
    },
    /// Move an object this client added.
    SceneMove {
        /// Its name.
        name: String,
        /// New centre in the hand frame, mm.
        center_mm: [f64; 3],
    },
    /// Remove an object this client added.
    SceneRemove {
        /// Its name.
        name: String,
    },
}

impl Command {
    /// The `op` of this command.
    pub fn op(&self) -> &'static str {
        match self {
            Command::Claim { .. } => "claim",
            Command::Release => "release",
            Command::Force { .. } => "force",
            Command::Torque { .. } => "torque",
            Command::Brake { .. } => "brake",
            Command::CurlLimit { .. } => "curl_limit",
            Command::SceneAdd { .. } => "scene_add",
            Command::SceneMove { .. } => "scene_move",
            Command::SceneRemove { .. } => "scene_remove",
        }
    }
}

/// One decoded message.
#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    /// The sender's id for this message (echoed in the answer).
    pub id: Option<u64>,
    /// The run's token as the sender gave it.
    pub token: Option<String>,
    /// The lease, microseconds.
    pub ttl_us: u64,
    /// What to do.
    pub command: Command,
}

fn field<'a>(obj: &'a Map<String, Value>, name: &'static str) -> Result<&'a Value, Refusal> {
    obj.get(name)
        .ok_or_else(|| Refusal::new(Code::BadField, format!("missing field `{name}`")))
}

fn number(obj: &Map<String, Value>, name: &'static str) -> Result<f64, Refusal> {
    let v = field(obj, name)?;
    let x = v.as_f64().ok_or_else(|| {
        Refusal::new(
            Code::BadField,
            format!("`{name}` must be a number, got {}", kind(v)),
        )
    })?;
    // serde_json never yields NaN or infinity, but a huge literal is finite.
    if !x.is_finite() {
        return Err(Refusal::new(
            Code::OutOfRange,
            format!("`{name}` must be finite"),
        ));
    }
    Ok(x)
}

fn magnitude(obj: &Map<String, Value>, name: &'static str) -> Result<f64, Refusal> {
    let x = number(obj, name)?;
    if !(0.0..=MAX_MAGNITUDE).contains(&x) {
        return Err(Refusal::new(
            Code::OutOfRange,
            format!("`{name}` = {x} must be >= 0 (and within the joint's limit)"),
        ));
    }
    Ok(x)
}

fn string<'a>(obj: &'a Map<String, Value>, name: &'static str) -> Result<&'a str, Refusal> {
    let v = field(obj, name)?;
    v.as_str().ok_or_else(|| {
        Refusal::new(
            Code::BadField,
            format!("`{name}` must be a string, got {}", kind(v)),
        )
    })
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn joint(obj: &Map<String, Value>) -> Result<JointName, Refusal> {
    let s = string(obj, "joint")?;
    JointName::parse(s).ok_or_else(|| {
        Refusal::new(
            Code::UnknownJoint,
            format!(
                "unknown joint `{}`: a joint is finger.joint (e.g. index.pip)",
                clip(s)
            ),
        )
    })
}

fn name(obj: &Map<String, Value>) -> Result<String, Refusal> {
    let s = string(obj, "name")?;
    if s.is_empty() || s.chars().count() > MAX_CLIENT_NAME {
        return Err(Refusal::new(
            Code::BadField,
            format!("`name` must be 1 to {MAX_CLIENT_NAME} characters"),
        ));
    }
    Ok(s.to_owned())
}

/// At most 40 characters of a string from a client (control characters
/// replaced), for answers.
pub fn clip(s: &str) -> String {
    let mut out: String = s
        .chars()
        .take(40)
        .map(|c| if c.is_control() { '?' } else { c })
        .collect();
    if s.chars().count() > 40 {
        out.push_str("...");
    }
    out
}

fn center(v: &Value) -> Result<[f64; 3], Refusal> {
    let bad = || {
        Refusal::new(
            Code::BadField,
            "`center_mm` must be an array of 3 finite numbers",
        )
    };
    let a = v.as_array().ok_or_else(bad)?;
    if a.len() != 3 {
        return Err(bad());
    }
    let mut c = [0.0; 3];
    for (o, x) in c.iter_mut().zip(a) {
        *o = x.as_f64().filter(|x| x.is_finite()).ok_or_else(bad)?;
    }
    Ok(c)
}

const KNOWN: &[(&str, &[&str])] = &[
    ("claim", &["client"]),
    ("release", &[]),
    ("force", &["joint", "force_n"]),
    ("torque", &["joint", "torque_nmm"]),
    ("brake", &["joint", "lock"]),
    ("curl_limit", &["joint", "finger", "max_theta_deg"]),
    ("scene_add", &["object"]),
    ("scene_move", &["name", "center_mm"]),
    ("scene_remove", &["name"]),
];

/// Decodes one message (see the module docs).
pub fn decode(bytes: &[u8]) -> Result<Message, Refusal> {
    if bytes.len() > MAX_MESSAGE_BYTES {
        return Err(Refusal::new(
            Code::TooLarge,
            format!(
                "message of {} bytes; at most {MAX_MESSAGE_BYTES}",
                bytes.len()
            ),
        ));
    }
    let v = parse(bytes)?;
    let Value::Object(obj) = v else {
        return Err(Refusal::new(
            Code::BadJson,
            format!("a message is a JSON object, got {}", kind(&v)),
        ));
    };
    decode_object(&obj)
}

/// `bytes` as one JSON value, with a key repeated in any object refused
/// (`bad_json` naming the key): the refusals of [`decode`] for bytes that
/// are not JSON.
pub fn parse(bytes: &[u8]) -> Result<Value, Refusal> {
    crate::json::parse_unique(bytes).map_err(|e| match e {
        JsonError::Syntax(e) => Refusal::new(Code::BadJson, format!("not a JSON object: {e}")),
        e => Refusal::new(Code::BadJson, format!("not a valid message: {e}")),
    })
}

/// Decodes one message already parsed as a JSON object.
pub fn decode_object(obj: &Map<String, Value>) -> Result<Message, Refusal> {
    // The id first, so that every later refusal answers it.
    let id =
        match obj.get("id") {
            None => None,
            Some(v) => Some(v.as_u64().ok_or_else(|| {
                Refusal::new(Code::BadField, "`id` must be a non-negative integer")
            })?),
        };
    decode_fields(obj, id).map_err(|r| r.with_id(id))
}

fn decode_fields(obj: &Map<String, Value>, id: Option<u64>) -> Result<Message, Refusal> {
    let op = string(obj, "op")?;
    let Some((_, fields)) = KNOWN.iter().find(|(o, _)| *o == op) else {
        return Err(Refusal::new(
            Code::UnknownOp,
            format!(
                "unknown op `{}`: one of claim, release, force, torque, brake, curl_limit, scene_add, scene_move, scene_remove",
                clip(op)
            ),
        ));
    };
    for k in obj.keys() {
        let common = matches!(k.as_str(), "op" | "token" | "id" | "ttl_ms");
        if !common && !fields.contains(&k.as_str()) {
            return Err(Refusal::new(
                Code::BadField,
                format!("unknown field `{}` for op {op}", clip(k)),
            ));
        }
    }
    let token = match obj.get("token") {
        None => None,
        Some(Value::String(s)) => Some(s.clone()),
        Some(v) => {
            return Err(Refusal::new(
                Code::BadField,
                format!("`token` must be a string, got {}", kind(v)),
            ));
        }
    };
    let ttl_ms = match obj.get("ttl_ms") {
        None => DEFAULT_TTL_MS,
        Some(v) => match v.as_u64() {
            Some(t) if (1..=MAX_TTL_MS).contains(&t) => t,
            _ => {
                return Err(Refusal::new(
                    Code::OutOfRange,
                    format!("`ttl_ms` must be an integer from 1 to {MAX_TTL_MS}"),
                ));
            }
        },
    };
    Ok(Message {
        id,
        token,
        ttl_us: ttl_ms * 1000,
        command: command(op, obj)?,
    })
}

fn command(op: &str, obj: &Map<String, Value>) -> Result<Command, Refusal> {
    Ok(match op {
        "claim" => {
            let client = string(obj, "client")?;
            if client.is_empty() || client.chars().count() > MAX_CLIENT_NAME {
                return Err(Refusal::new(
                    Code::BadField,
                    format!("`client` must be 1 to {MAX_CLIENT_NAME} characters"),
                ));
            }
            Command::Claim {
                client: client
                    .chars()
                    .map(|c| if c.is_control() { '?' } else { c })
                    .collect(),
            }
        }
        "release" => Command::Release,
        "force" => Command::Force {
            joint: joint(obj)?,
            force_n: magnitude(obj, "force_n")?,
        },
        "torque" => Command::Torque {
            joint: joint(obj)?,
            torque_nmm: magnitude(obj, "torque_nmm")?,
        },
        "brake" => Command::Brake {
            joint: joint(obj)?,
            lock: field(obj, "lock")?
                .as_bool()
                .ok_or_else(|| Refusal::new(Code::BadField, "`lock` must be true or false"))?,
        },
        "curl_limit" => {
            let target = match (obj.contains_key("joint"), obj.get("finger")) {
                (true, None) => Target::Joint(joint(obj)?),
                (false, Some(f)) => {
                    let s = f.as_str().unwrap_or("");
                    Target::Finger(Finger::parse(s).ok_or_else(|| {
                        Refusal::new(
                            Code::UnknownJoint,
                            format!(
                                "unknown finger `{}`: thumb, index, middle, ring or little",
                                clip(s)
                            ),
                        )
                    })?)
                }
                _ => {
                    return Err(Refusal::new(
                        Code::BadField,
                        "curl_limit needs exactly one of `joint` and `finger`",
                    ));
                }
            };
            let deg = number(obj, "max_theta_deg")?;
            if !(-90.0..=180.0).contains(&deg) {
                return Err(Refusal::new(
                    Code::OutOfRange,
                    format!("`max_theta_deg` = {deg} must be in [-90, 180]"),
                ));
            }
            Command::CurlLimit {
                target,
                max_theta: Angle::from_deg(deg),
            }
        }
        "scene_add" => {
            let spec: ObjectSpec = serde_json::from_value(field(obj, "object")?.clone())
                .map_err(|e| Refusal::new(Code::BadField, format!("`object`: {e}")))?;
            if spec.name.is_none() {
                return Err(Refusal::new(
                    Code::BadField,
                    "`object` needs a `name` (to move or remove it later)",
                ));
            }
            let object = SceneObject::from_spec(spec, 1)
                .map_err(|e| Refusal::new(Code::OutOfRange, format!("`object`: {e}")))?;
            if object.name.is_empty() || object.name.chars().count() > MAX_CLIENT_NAME {
                return Err(Refusal::new(
                    Code::BadField,
                    format!("`object.name` must be 1 to {MAX_CLIENT_NAME} characters"),
                ));
            }
            Command::SceneAdd { object }
        }
        "scene_move" => Command::SceneMove {
            name: name(obj)?,
            center_mm: center(field(obj, "center_mm")?)?,
        },
        "scene_remove" => Command::SceneRemove { name: name(obj)? },
        other => {
            return Err(Refusal::new(
                Code::UnknownOp,
                format!("unknown op `{}`", clip(other)),
            ));
        }
    })
}
