//! # exoglove-sim
//!
//! The simulated glove. No hardware is at hand, so the simulator *is* the
//! glove: a virtual hand with hidden true geometry per joint (index finger:
//! the paper's Table 1), motion scripts, a simulated user who places the
//! fingers on the standard block with a placement error, sensor noise and
//! quantisation.
//!
//! **Pure: time is an argument, randomness a caller-seeded ChaCha8.** The
//! runner that puts it on a pseudo-terminal or a UDP port is an edge crate.

pub mod device;
pub mod force;
pub mod hand;

pub use device::{SimDevice, WatchdogTrip};
pub use force::{GloveForce, SimForceParams};
pub use hand::{NoiseModel, Script, VirtualHand, default_truth};
