//! # exoglove-publish
//!
//! The [`Publisher`] trait the pipeline fans samples out through, and the
//! publishers. Edge crate: publishers do I/O. The schema of the live stream
//! is the pure crate `exoglove-schema`, re-exported here as [`message`]
//! (and its types at the crate root), so that `exoglove_publish::message::X`
//! and `exoglove_publish::X` name the schema's `X`.
//!
//! Publishers here (the WebSocket one lives in `exoglove-server`):
//!
//! | publisher | constructor | what goes out |
//! |---|---|---|
//! | [`OscPublisher`] | [`OscPublisher::new`]`(target)` | one OSC bundle per sample over UDP (address space below) |
//! | [`UdpJsonPublisher`] | [`UdpJsonPublisher::new`]`(target)` | one JSON line per datagram (`sample`, and `hello`/`status` when the pipeline passes them on) |
//! | [`CsvRecorder`] | [`CsvRecorder::create`]`(path)` | a CSV recording, whole rows only (a hard kill loses at most the last 63, within 50 ms of device time; [`csv`] says how), and its `hello` in a [`sidecar`] `FILE.hello.json`; [`replay`] reads both back |
//!
//! ## OSC address space
//!
//! Every sample becomes **one bundle** (one UDP datagram) whose time tag is
//! the sample's capture time (`capture_ns`, as an NTP time tag), holding:
//!
//! | address | type tags | value |
//! |---|---|---|
//! | `/exoglove/frame` | `hhhh` | `seq`, `device_time_us`, `capture_ns`, `session` (int64; `session` counts the device connections, so `(session, seq)` is unique) |
//! | `/exoglove/<finger>/<joint>` | `f` | flexion theta, **radians** (float32); only when the reading is valid |
//! | `/exoglove/<finger>/<joint>/alpha` | `f` | link angle alpha from the sensor, radians |
//! | `/exoglove/<finger>/<joint>/ok` | `T` or `F` | whether theta is valid this sample |
//! | `/exoglove/force/<channel>` | `f` | force-sensor reading, newtons |
//! | `/exoglove/skeleton/<xr_joint>` | `ffffffffT`/`F` | with `--skeleton openxr`, each of the 26 OpenXR joints (`index_tip`): position x, y, z (metres), orientation qx, qy, qz, qw, radius (metres), measured; two gloves in one run: `/exoglove/<hand>/skeleton/<xr_joint>` |
//!
//! Besides the samples, these go out as single messages (not bundled):
//!
//! | address | type tags | value |
//! |---|---|---|
//! | `/exoglove/hello` | `issss` | schema version, software version, device id (hex, `""` before the first connection), firmware (`""` likewise), handedness (`left`/`right`, `""` if unknown); at start, on every connection and recalibration, and about once a second |
//! | `/exoglove/status` | `TffhhhhT` | connected (`T`/`F`), rate (Hz), latency p99 (us), drops, corrupt frames, reconnects, watchdog trips, stop latched (`T`/`F`); about once a second |
//!
//! The full `hello` (the joints, their calibration, the phalanx lengths) is
//! JSON only (the WebSocket, `--udp-out`).
//!
//! `<finger>/<joint>` is the joint name with the dot turned into a slash
//! (`index.pip` -> `/exoglove/index/pip`). A joint whose reading is invalid
//! sends no theta that sample (so a client mapping the address to a value keeps
//! its last good one) and `ok F`.
//!
//! ## Two gloves in one run
//!
//! In a two-glove run (`exoglove run --hands FILE`, `exoglove demo --hands
//! 2`) both gloves may share a target, and every message of every transport
//! names its hand (`left` or `right`; the one definition is
//! `exoglove_schema::hand`):
//!
//! * JSON (`--udp-out`, the WebSocket): `"hand":"left"` is the first member of
//!   every `sample`, `hello` and `status`; a sample's `joints` keys and its
//!   `force.joints` are `left.index.pip`, and so are the names of `hello`'s
//!   `joints` (its `handedness` is the glove's, as in a one-glove run):
//!
//!   ```text
//!   {"hand":"left","type":"hello","schema_version":1,...,"joints":[{"name":"left.thumb.pip",...},...],...,"handedness":"left"}
//!   {"hand":"left","type":"sample","seq":812,"session":1,...,"joints":{"left.index.dip":{...},...},...}
//!   {"hand":"left","type":"status","connected":true,"rate_hz":1000.0,...}
//!   ```
//!
//! * OSC: every address has the hand after `/exoglove`: `/exoglove/left/frame`,
//!   `/exoglove/left/index/pip` (and `/alpha`, `/ok`),
//!   `/exoglove/left/force/<channel>`, `/exoglove/left/skeleton/<xr_joint>`,
//!   `/exoglove/left/hello`, `/exoglove/left/status`; the arguments are as
//!   above.
//!
//! A one-glove run's messages carry no hand, as in the tables above.
//! Publishers learn the hand from [`Publisher::start`].

pub mod csv;
pub mod osc;
mod recording;
pub mod replay;
pub mod sidecar;
pub mod skeleton;
pub mod udp_json;

pub use crate::csv::{CsvRecorder, RecordingError, read_recording};
/// The stream's message schema (`exoglove-schema`), under its old name.
pub use exoglove_schema as message;
pub use exoglove_schema::{
    ForceMsg, Hand, HandedMessage, HelloMsg, JointInfo, JointValue, Message, PhalanxMmJson,
    SampleMsg, StatusMsg, StillnessMsg, phalanx_mm_json,
};
pub use osc::OscPublisher;
pub use replay::{Recording, ReplayClock, ReplayError};
pub use sidecar::SidecarError;
pub use skeleton::{SkeletonJointMsg, SkeletonMsg};
pub use udp_json::UdpJsonPublisher;

/// A sink for published samples. The pipeline thread calls every publisher
/// in turn for every sample, so `publish` must not block for long (a UDP
/// send, a buffered write, a channel send).
pub trait Publisher: Send {
    /// Short name for status lines (`osc`, `udp-json`, `csv`, `websocket`).
    fn name(&self) -> &str;
    /// Publishes one sample. `json` is `sample` already serialised as the
    /// tagged [`Message::Sample`] (`{"type":"sample",...}`, one line, no
    /// trailing newline; [`message::sample_json`] makes it), so JSON sinks
    /// need not serialise again.
    fn publish(&mut self, sample: &SampleMsg, json: &str) -> Result<(), PublishError>;
    /// Publishes one sample with its OpenXR skeleton (`--skeleton openxr`).
    /// `json` is the tagged `sample` with the `skeleton` member already in
    /// it ([`skeleton::with_skeleton_json`]). By default the sample goes out
    /// as [`Publisher::publish`] would send it, with that `json`: JSON sinks
    /// need nothing more; OSC and CSV add the skeleton's addresses and columns.
    fn publish_skeleton(
        &mut self,
        sample: &SampleMsg,
        skeleton: &SkeletonMsg,
        json: &str,
    ) -> Result<(), PublishError> {
        let _ = skeleton;
        self.publish(sample, json)
    }
    /// Called once when the pipeline starts, before its first sample, with
    /// the stages arranged: `hand` is the glove's hand when it is one of two
    /// in the run (the stage that qualifies the names of a two-glove run,
    /// `exoglove_live::streams::PrefixStage`, passes it on to the
    /// publishers behind it), `None` otherwise. From then on a publisher
    /// of a two-glove run names the hand in every message it sends (the
    /// OSC addresses `/exoglove/<hand>/...`); stages pass it on. Nothing by
    /// default.
    fn start(&mut self, hand: Option<Hand>) {
        let _ = hand;
    }
    /// Flushes buffered output (called on shutdown and about once a second).
    fn flush(&mut self) -> Result<(), PublishError> {
        Ok(())
    }
    /// Passes on a `hello` (at start and when the calibration changes).
    /// `json` is the whole tagged [`Message::Hello`] as one line. Most
    /// publishers ignore it (the default).
    fn hello(&mut self, hello: &HelloMsg, json: &str) -> Result<(), PublishError> {
        let _ = (hello, json);
        Ok(())
    }
    /// Passes on a `status` (about once a second). `json` is the whole
    /// tagged [`Message::Status`] as one line. Ignored by default.
    fn status(&mut self, status: &StatusMsg, json: &str) -> Result<(), PublishError> {
        let _ = (status, json);
        Ok(())
    }
}

impl PublishError {
    /// Whether this error must end the run: a recording that cannot be
    /// written ([`PublishError::RecordingStopped`]) stops the run rather
    /// than lose data without a word. Other publishers' errors are counted
    /// and the run goes on.
    pub fn ends_run(&self) -> bool {
        matches!(self, PublishError::RecordingStopped { .. })
    }

    /// Keeps the error that matters in `slot` (a stage fanning out to
    /// several publishers returns one): the first, unless a later one
    /// [ends the run](PublishError::ends_run) and the first does not.
    pub fn keep(slot: &mut Option<PublishError>, e: PublishError) {
        if slot.as_ref().is_none_or(|k| e.ends_run() && !k.ends_run()) {
            *slot = Some(e);
        }
    }

    /// An I/O error of `publisher`.
    pub fn io(publisher: &str, source: std::io::Error) -> PublishError {
        PublishError::Io {
            publisher: publisher.to_owned(),
            source,
        }
    }
}

/// A publisher's failure.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PublishError {
    /// I/O on the publisher's socket or file.
    #[error("{publisher}: {source}")]
    Io {
        /// Which publisher.
        publisher: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A recording could not be written and has stopped.
    #[error(
        "{}: cannot write the recording ({source}); it stopped with {rows_kept} whole rows in the file{}, {rows_lost} rows not written",
        path.display(),
        if *cut_back { "" } else { " (the last may be cut short)" }
    )]
    RecordingStopped {
        /// The recording.
        path: std::path::PathBuf,
        /// Whole rows in the file.
        rows_kept: u64,
        /// Rows accepted but not written.
        rows_lost: u64,
        /// Whether the file was cut back to its last whole row.
        cut_back: bool,
        /// The write's error.
        #[source]
        source: std::io::Error,
    },
    /// Anything else, described.
    #[error("{publisher}: {message}")]
    Other {
        /// Which publisher.
        publisher: String,
        /// What went wrong.
        message: String,
    },
}
