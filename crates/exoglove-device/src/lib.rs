//! # exoglove-device
//!
//! The edge between bytes on a line and the sans-I/O codec: transports to a
//! glove ([`SerialLink`] over a serial port or pseudo-terminal, [`UdpLink`])
//! and the real-time runner that exposes the simulated glove on a
//! pseudo-terminal or a UDP port ([`sim_runner`]).

pub mod link;
pub mod session;
pub mod sim_runner;

pub use link::{DeviceSpec, Link, LinkError, SerialLink, UdpLink};
pub use session::{Captured, GloveSession, SessionConfig, SessionError, SessionStats, unix_ns};
pub use sim_runner::{LineFaults, SimEndpoint, SimHandle, SimRunner};
