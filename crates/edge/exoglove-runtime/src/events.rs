//! What a running session tells its face: the [`Event`]s a [`Reporter`]
//! renders (the CLI prints them; another face logs or publishes them).
//!
//! Events carry values, not text: each face words them its own way. In a
//! two-glove run every event of a glove names its hand.

use crate::calibration::CalibrationTable;
use exoglove_core::Hand;
use exoglove_live::Smoothing;
use exoglove_live::guided::Participant;
use exoglove_live::safety::SafetyEvent;
use exoglove_publish::StatusMsg;
use std::path::Path;

/// Something the session did or saw.
#[derive(Debug)]
#[non_exhaustive]
pub enum Event<'a> {
    /// A simulated glove started on `address`.
    SimStarted {
        /// Its pseudo-terminal (or UDP address).
        address: &'a str,
        /// Its seed.
        seed: u64,
    },
    /// The dashboard is served.
    Dashboard {
        /// Its URL.
        url: &'a str,
        /// The token and exposure banner (always worth showing).
        banner: &'a str,
        /// How many gloves it shows.
        gloves: usize,
    },
    /// Applications may send haptics commands on `channels`.
    HapticsChannels {
        /// Each channel, described ("JSON lines on udp 127.0.0.1:9010").
        channels: &'a [String],
        /// The token every message carries, when there is no dashboard to
        /// read it from (`None`: the dashboard's, also in the run file).
        token: Option<&'a str>,
        /// The hands joint names start with (two gloves), else empty.
        hands: &'a [Hand],
    },
    /// Force feedback is on, with no channel for applications' commands.
    NoHapticsChannel,
    /// Force feedback is on with a scene of `objects` objects.
    ForceOn {
        /// Objects in the scene.
        objects: usize,
    },
    /// Theta is smoothed.
    Smoothing(&'a Smoothing),
    /// The simulated glove is calibrated first.
    CalibratingOnSim,
    /// A guided calibration ended with this table.
    Calibrated(&'a CalibrationTable),
    /// A profile is in use.
    ProfileInstalled {
        /// Its file.
        path: &'a Path,
        /// Whose.
        user: &'a str,
        /// When it was made.
        created: &'a str,
    },
    /// No profile: the glove description's nominal geometry.
    NominalGeometry {
        /// The device, as given.
        device: &'a str,
    },
    /// Something the user should know; the run goes on.
    Warning(&'a str),
    /// A line of information, worded already (a replay's notes).
    Note(&'a str),
    /// The pipeline's status (about once a second).
    Status(&'a StatusMsg),
    /// A safety event (always worth showing).
    Safety(&'a SafetyEvent),
    /// The glove connected.
    Connected {
        /// Its id.
        device_id: u64,
        /// Its firmware.
        firmware: &'a str,
        /// The link.
        link: &'a str,
    },
    /// A glove's session opened (a guided calibration).
    DeviceOpened {
        /// The link.
        link: &'a str,
        /// Its id.
        device_id: u64,
        /// Its firmware.
        firmware: &'a str,
    },
    /// A Stop went straight to the device after a fatal error.
    VentedAfterError {
        /// The link.
        link: &'a str,
    },
}

/// The face of a session: renders its events and provides the person (or
/// progress display) a guided calibration talks to.
pub trait Reporter: Send + Sync {
    /// `event` happened, on `hand`'s glove in a two-glove run (`None`: the
    /// run's, or the one glove's).
    fn event(&self, hand: Option<Hand>, event: Event<'_>);

    /// The participant of a guided calibration of `hand`'s glove:
    /// `simulated` when the simulated user places the fingers (the
    /// participant then only shows progress; the session moves the
    /// simulated hand).
    fn participant(&self, hand: Option<Hand>, simulated: bool) -> Box<dyn Participant + Send>;
}

/// A reporter that shows nothing and whose participant needs no one (for
/// tests and for faces without a terminal).
#[derive(Debug, Default, Clone, Copy)]
pub struct Silent;

impl Reporter for Silent {
    fn event(&self, _hand: Option<Hand>, _event: Event<'_>) {}
    fn participant(&self, _hand: Option<Hand>, _simulated: bool) -> Box<dyn Participant + Send> {
        Box::new(Unattended)
    }
}

/// A participant that is always ready (the simulated user moves the hand).
#[derive(Debug, Default, Clone, Copy)]
pub struct Unattended;

impl Participant for Unattended {
    fn place(
        &mut self,
        _block: exoglove_core::Angle,
        _k: usize,
        _n: usize,
    ) -> Result<(), exoglove_live::guided::GuidedError> {
        Ok(())
    }
    fn progress(
        &mut self,
        _phase: exoglove_live::guided::Phase,
        _fraction: f64,
        _stillness_sd: exoglove_core::Angle,
    ) {
    }
    fn captured(&mut self, _block: exoglove_core::Angle) {}
}
