//! # exoglove-device
//!
//! The edge between bytes on a line and the sans-I/O codec: transports to a
//! glove ([`SerialLink`] over a serial port or pseudo-terminal, [`UdpLink`])
//! and the host's [`GloveSession`] on top of them. The simulated glove's
//! real-time runner is the `exoglove-sim-runner` crate: nothing here knows
//! whether the other end is a simulator.

pub mod link;
pub mod session;
pub mod stop;

pub use link::{DeviceSpec, Link, LinkError, SerialLink, UdpLink};
pub use session::{Captured, GloveSession, SessionConfig, SessionError, SessionStats, unix_ns};
pub use stop::{StopConfirmation, StopOutcome, send_stop};
