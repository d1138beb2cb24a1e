//! # exoglove-runtime
//!
//! The live run as a library, under every face (the `exoglove` binary, and
//! any program that embeds a glove): a plain-data [`Plan`] (gloves,
//! profiles, publishers, force feedback, haptics listeners, dashboard) is
//! built into a [`Session`] ([`Session::build`]), which [`Session::run`]s
//! one or two gloves until its stop flag is set, telling its face what
//! happens through [`Reporter`] events.
//!
//! ```no_run
//! use exoglove_runtime::{Plan, Session, Silent, DeviceSpec};
//! use std::sync::Arc;
//!
//! let mut plan = Plan::one_glove(DeviceSpec::Sim, "sim");
//! plan.duration = Some(std::time::Duration::from_secs(2));
//! plan.streams.udp_out = Some("127.0.0.1:9001".into());
//! let session = Session::build(plan, Arc::new(Silent))?;
//! for glove in session.run() {
//!     let report = glove.into_result()?;
//!     println!("published {} samples", report.published);
//! }
//! # Ok::<(), exoglove_runtime::RuntimeError>(())
//! ```
//!
//! It owns what a live run needs beyond the pipeline: the in-process
//! simulated glove ([`simulator`]), the dashboard's control of a glove
//! ([`control`]), profile installation and the startup calibration on the
//! simulator, two gloves sharing one dashboard, token and command router,
//! the run file, and the guided calibration of a device ([`device_calibration`]),
//! stopping a glove ([`stop`]) and replaying a recording ([`replay`]).
//!
//! Edge crate: threads, files, sockets, the clock. Every computation is in
//! the crates below it.

pub mod calibration;
mod commands;
pub mod connect;
pub mod control;
pub mod dashboard;
pub mod device_calibration;
mod error;
mod events;
pub mod files;
mod glove_run;
pub mod plan;
pub mod profiles;
mod publishers;
pub mod replay;
mod run_file;
mod session;
pub mod signals;
pub mod simulator;
pub mod stop;

pub use error::{Result, RuntimeError};
pub use events::{Event, Reporter, Silent, Unattended};
pub use plan::{
    DashboardPlan, ForcePlan, GlovePlan, HapticsPlan, Plan, ProfileSource, SimPlan, StreamsPlan,
};
pub use session::{GloveOutcome, GloveSummary, RunSummary, Session};

// The vocabulary a face needs to fill a plan and render events, so that it
// depends on this crate alone.
pub use exoglove_core::{Angle, Hand};
pub use exoglove_device::DeviceSpec;
pub use exoglove_live::guided::{GuidedConfig, GuidedError, Participant, Phase};
pub use exoglove_live::profile::{self, Profile, ProfileStore, device_id_hex};
pub use exoglove_live::safety::SafetyEvent;
pub use exoglove_live::{PipelineReport, Smoothing};
pub use exoglove_protocol::StatusFlags;
pub use exoglove_publish::StatusMsg;
pub use exoglove_sim::{NoiseModel, Script};
