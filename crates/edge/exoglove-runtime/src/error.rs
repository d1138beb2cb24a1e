//! The runtime's errors: each names what failed (the file, the option, the
//! address, the hand) and keeps the typed cause as its source.

use std::net::SocketAddr;
use std::path::PathBuf;

/// A cause from a lower crate, kept whole.
pub type Cause = Box<dyn std::error::Error + Send + Sync + 'static>;

/// What can go wrong building or running a session.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RuntimeError {
    /// A value of the plan is out of its range or contradicts another: the
    /// user can fix it (`what` names the option and the value).
    #[error("{what}")]
    Plan {
        /// The option and what is wrong with it.
        what: String,
    },
    /// A file the plan names cannot be read, parsed or created.
    #[error("{what} {}", path.display())]
    File {
        /// What the file is for and what failed ("cannot read glove description").
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: Cause,
    },
    /// A step of building the session failed (`step` says which: "--osc",
    /// "cannot start the simulated glove", ...).
    #[error("{step}")]
    Step {
        /// The step, worded for the user.
        step: String,
        /// Why.
        #[source]
        source: Cause,
    },
    /// The dashboard cannot be served.
    #[error("cannot serve the dashboard on {addr} ({advice})")]
    Serve {
        /// The address asked for.
        addr: SocketAddr,
        /// What the user may do instead.
        advice: &'static str,
        /// Why.
        #[source]
        source: exoglove_server::ServerError,
    },
    /// A haptics command listener cannot bind.
    #[error("{option} {given}: cannot listen{}", on_note(.on.as_ref()))]
    Listen {
        /// `--haptics-in` or `--osc-in`.
        option: &'static str,
        /// The value given.
        given: String,
        /// The address it stands for, when the value is not one (a port).
        on: Option<SocketAddr>,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A profile names a joint the glove description does not have.
    #[error("profile {}: joint {joint} is not in the glove description", path.display())]
    ProfileJoint {
        /// The profile.
        path: PathBuf,
        /// The joint.
        joint: String,
    },
    /// The run itself failed (not the user's input): a thread panicked, a
    /// recording could not be written, no sample arrived.
    #[error("{what}")]
    Failed {
        /// What happened.
        what: String,
    },
    /// The hand of a two-glove run whose step failed.
    #[error("{hand} hand")]
    Hand {
        /// The hand.
        hand: exoglove_core::Hand,
        /// Its error.
        #[source]
        source: Box<RuntimeError>,
    },
    /// The device link or session.
    #[error(transparent)]
    Link(#[from] exoglove_device::LinkError),
    /// The glove's session (handshake, configuration).
    #[error(transparent)]
    Session(#[from] exoglove_device::SessionError),
    /// The glove description.
    #[error(transparent)]
    Glove(#[from] exoglove_glove::GloveError),
    /// The live state (calibrations in use, sidecar).
    #[error(transparent)]
    State(#[from] exoglove_live::StateError),
    /// A profile or the profile store.
    #[error(transparent)]
    Profile(#[from] exoglove_live::ProfileError),
    /// Guided calibration.
    #[error(transparent)]
    Guided(#[from] exoglove_live::guided::GuidedError),
    /// The force chain (scene, settings, muscles).
    #[error(transparent)]
    Force(#[from] exoglove_force::ForceError),
    /// A publisher (a recording, a stream).
    #[error(transparent)]
    Publish(#[from] exoglove_publish::PublishError),
    /// A recording to replay.
    #[error(transparent)]
    Recording(#[from] exoglove_publish::RecordingError),
    /// The run's token.
    #[error(transparent)]
    Token(#[from] exoglove_server::TokenError),
}

impl RuntimeError {
    /// Whether this is a failure of the run rather than of its input (the
    /// CLI exits 1 for these, 2 for the rest).
    pub fn is_failure(&self) -> bool {
        match self {
            RuntimeError::Failed { .. } => true,
            RuntimeError::Hand { source, .. } => source.is_failure(),
            _ => false,
        }
    }

    /// A plan error from its words.
    pub fn plan(what: impl Into<String>) -> RuntimeError {
        RuntimeError::Plan { what: what.into() }
    }

    /// A step's error with its cause.
    pub fn step(step: impl Into<String>, source: impl Into<Cause>) -> RuntimeError {
        RuntimeError::Step {
            step: step.into(),
            source: source.into(),
        }
    }

    /// A file's error with its cause.
    pub fn file(what: &'static str, path: impl Into<PathBuf>, source: impl Into<Cause>) -> Self {
        RuntimeError::File {
            what,
            path: path.into(),
            source: source.into(),
        }
    }
}

fn on_note(on: Option<&SocketAddr>) -> String {
    on.map(|a| format!(" on {a}")).unwrap_or_default()
}

/// The runtime's result.
pub type Result<T, E = RuntimeError> = std::result::Result<T, E>;
