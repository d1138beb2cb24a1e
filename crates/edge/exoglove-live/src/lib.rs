//! # exoglove-live
//!
//! The live glove on the host:
//!
//! * [`pipeline`]: decode -> counts to alpha -> theta for every joint ->
//!   publish, at the glove's rate (1 kHz by default, 10 kHz sustained), with
//!   reconnection and back-off when the device goes away, and status
//!   (rate, drops, corrupt frames, capture-to-publish latency percentiles).
//! * [`profile`]: versioned JSON calibration profiles per user and wearing,
//!   stored atomically in the platform data directory.
//! * [`guided`]: guided calibration on a live device: the block postures,
//!   stillness detection (the one definition of "held still",
//!   [`guided::Stillness`], which the dashboard's wizard applies too),
//!   capture, the calibration engine, the profile.
//! * [`state`]: the live session's state (calibrations in use, device,
//!   recording) and the `hello` the dashboard and the recording's sidecar
//!   announce.
//! * [`streams`]: `hello` and `status` on the datagram streams, and the
//!   OpenXR skeleton stage (`--skeleton openxr`).
//! * [`haptics`]: force feedback commanded by applications at runtime
//!   (UDP JSON lines, OSC, the dashboard's WebSocket), leased, owned by one
//!   client at a time, through the same limits as the scene;
//!   [`haptics_hands`]: the one router of a two-glove run (`left.index.pip`),
//!   the hubs and listeners around the pure [`exoglove_haptics::hands`].
//! * [`safety`]: the host's side of the glove's Stop latch: a Stop it did
//!   not send stops it commanding; only a user's Rearm lifts it.
//!
//! Edge crate: it does I/O and reads the clock. The math is in the pure
//! crates it calls (`exoglove-core`, `exoglove-calib`, `exoglove-glove`).

pub mod force;
pub mod guided;
pub mod haptics;
pub mod haptics_hands;
pub mod haptics_osc;
pub mod pipeline;
pub mod profile;
pub mod safety;
pub mod state;
pub mod streams;

pub use pipeline::{Actuator, Connector, Pipeline, PipelineConfig, PipelineReport, Smoothing};
pub use profile::{Profile, ProfileError, ProfileStore};
pub use state::{DeviceIdentity, LiveState, StateError};
