//! [`Recording`], a CSV recording read back: what the reader
//! ([`crate::csv`]) returns and the replay ([`crate::replay`]) plays. Its
//! own module so that the reader and the replay each depend on it and the
//! replay on the reader, never the reader on the replay.

use crate::{HelloMsg, SampleMsg};

/// A recording read back: whole rows only.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Joint names, in column order.
    pub joints: Vec<String>,
    /// Number of force channels.
    pub force_channels: usize,
    /// The samples, in file order.
    pub samples: Vec<SampleMsg>,
    /// Bytes of a trailing partial line that were skipped (0 for a file
    /// closed normally).
    pub skipped_partial_bytes: usize,
    /// The recorded `hello` (calibration, device, phalanx lengths) from the
    /// recording's sidecar `FILE.hello.json` ([`crate::sidecar`]); `None`
    /// for a recording without one.
    pub hello: Option<HelloMsg>,
    /// Every `hello` of the recording with the first row it applies to,
    /// from its history `FILE.hellos.jsonl` ([`crate::sidecar`]), in row
    /// order; empty for a recording without one.
    pub hellos: Vec<crate::sidecar::RecordedHello>,
}
