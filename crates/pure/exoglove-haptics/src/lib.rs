//! # exoglove-haptics
//!
//! Haptics for applications: the commands a VR engine, a physics simulator
//! or a teleoperation rig sends to make the glove's fingers feel something,
//! and the rules that keep them safe.
//!
//! * [`command`]: the messages (claim, release, force, torque, brake, curl
//!   limit, scene add / move / remove) and their JSON decoding (OSC, on the
//!   edge, builds the same JSON objects: `exoglove_live::haptics_osc`).
//! * [`Haptics`] ([`state`]): the run's token, single-owner arbitration
//!   (claim / release, naming the holder), leases (`ttl_ms`, default 100,
//!   at most 1000) evaluated against a time the caller passes in, per-joint
//!   limits, a rate limit; its output is one
//!   [`exoglove_force::JointOverride`] per joint for
//!   [`exoglove_force::ForceLoop::step_with`], which applies the same
//!   limits, slew and headroom as to the scene.
//! * [`hands`]: the commands of a two-glove run, each routed to the hand
//!   its names start with (`left.index.pip`), by [`Hand`](exoglove_core::Hand);
//!   a name without a hand is refused.
//! * [`json`]: the JSON parser of the messages, which refuses a key
//!   repeated in any object (`{"force_n":3,"force_n":14}`) naming it.
//! * Every message gets an [`Ack`]: accepted, or refused with a [`Code`]
//!   and a reason; a refused message changes nothing.
//!
//! **Pure: no I/O, no clock.** Bytes in, answers and overrides out.
//!
//! ```
//! use exoglove_core::JointName;
//! use exoglove_haptics::{Haptics, JointInfo};
//!
//! let joints = vec![JointInfo {
//!     name: JointName::parse("index.pip").unwrap(),
//!     max_force_n: 12.0,
//!     max_torque_nmm: 200.0,
//! }];
//! let mut h = Haptics::new(joints, Some("T".into()));
//! h.set_time(1_000);
//! let ack = h.handle("udp 127.0.0.1:5000", br#"{"op":"claim","client":"demo","token":"T"}"#);
//! assert!(ack.ok);
//! let ack = h.handle("udp 127.0.0.1:5000", br#"{"op":"force","joint":"index.pip","force_n":3,"token":"T"}"#);
//! assert!(ack.ok, "{}", ack.to_json());
//! assert!(h.overrides()[0].force.is_some());
//! h.set_time(1_000 + 100_000); // the default lease (100 ms) is over
//! assert!(h.overrides()[0].force.is_none());
//! let ack = h.handle("udp 127.0.0.1:5000", br#"{"op":"force","joint":"index.pip","force_n":1e9,"token":"T"}"#);
//! assert!(!ack.ok);
//! ```

pub mod command;
pub mod hands;
pub mod json;
pub mod refusal;
pub mod state;

pub use command::{
    Command, DEFAULT_TTL_MS, MAX_MESSAGE_BYTES, MAX_TTL_MS, Message, Target, decode,
};
pub use refusal::{Ack, Code, Refusal};
pub use state::{Counters, Haptics, Holder, JointInfo, MAX_CLIENT_OBJECTS};
