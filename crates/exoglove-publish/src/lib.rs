//! # exoglove-publish
//!
//! The schema of the live stream ([`message`]) and the [`Publisher`] trait
//! the pipeline fans samples out through. Edge crate: publishers do I/O.

pub mod message;

pub use message::{HelloMsg, JointInfo, JointValue, SampleMsg, StatusMsg};

/// A sink for published samples. The pipeline thread calls every publisher
/// in turn for every sample, so `publish` must not block for long (a UDP
/// send, a buffered write, a channel send).
pub trait Publisher: Send {
    /// Short name for status lines (`osc`, `udp-json`, `csv`, `websocket`).
    fn name(&self) -> &str;
    /// Publishes one sample. `json` is `sample` already serialised (one line,
    /// no trailing newline), so JSON sinks need not serialise again.
    fn publish(&mut self, sample: &SampleMsg, json: &str) -> Result<(), PublishError>;
    /// Flushes buffered output (called on shutdown and about once a second).
    fn flush(&mut self) -> Result<(), PublishError> {
        Ok(())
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
    /// Anything else, described.
    #[error("{publisher}: {message}")]
    Other {
        /// Which publisher.
        publisher: String,
        /// What went wrong.
        message: String,
    },
}
