//! # exoglove-sim
//!
//! The simulated glove. No hardware is at hand, so the simulator *is* the
//! glove: a virtual hand with hidden true geometry per joint (index finger:
//! the paper's Table 1), motion scripts, a simulated user who places the
//! fingers on the standard block with a placement error, sensor noise and
//! quantisation, and the glove's force path (brakes, muscles, force
//! sensors). [`SimDevice`] runs the real firmware core (`exoglove-firmware`)
//! on that simulated hardware ([`SimHardware`]).
//!
//! **Pure: time is an argument; noise is a function of the caller's seed,
//! the time on the simulated hand's clock (device time since the stream
//! started) and the channel**, so a seed gives the same stream whatever the
//! host's timing: the same device time after the same stream start gives the
//! same counts however the host polls, and a stream started later by the
//! host is the same stream, shifted. The runner that puts it on a
//! pseudo-terminal or a UDP port is an edge crate.

pub mod device;
pub mod force;
pub mod hardware;
mod noise;
pub mod virtual_hand;

pub use device::{SimDevice, WatchdogTrip, sim_config};
pub use force::{GloveForce, SimForceParams};
pub use hardware::SimHardware;
pub use virtual_hand::{NoiseModel, Script, VirtualHand, default_truth};
