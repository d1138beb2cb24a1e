//! `exoglove calibrate --device DEVICE --user NAME`: guided calibration on
//! a live glove. Walks through the standard block's postures (terminal
//! prompts; a progress bar while the fingers settle and samples are
//! captured), solves every joint, prints E_max per joint, and saves the
//! profile. With `--device sim` the simulated user places the fingers, so
//! it runs unattended and the table shows the error against the hidden truth.

use crate::console::Console;
use anyhow::Result;
use exoglove_runtime::device_calibration::{DevicePlan, calibrate_device};
use exoglove_runtime::{DeviceSpec, Hand};
use std::path::PathBuf;

/// What guided calibration needs from the command line.
#[derive(Debug, Clone)]
pub struct LiveCalibration {
    /// `serial:PATH`, `udp:HOST:PORT` or `sim`.
    pub device: String,
    /// Whose profile.
    pub user: String,
    /// Which of the user's two gloves (`left`, `right`), if one of two.
    pub hand: Option<String>,
    /// Where profiles live.
    pub profile_dir: Option<PathBuf>,
    /// Glove description.
    pub glove: Option<PathBuf>,
    /// Simulator seed.
    pub seed: u64,
    /// Samples per posture.
    pub samples: usize,
    /// With `--expected-error`: the stated noise and the sessions per joint.
    pub expected: Option<(exoglove_calib::MapOptions, usize)>,
}

/// Runs guided calibration and saves the profile.
pub fn run(c: &LiveCalibration) -> Result<()> {
    let device: DeviceSpec = c.device.parse()?;
    let hand = c.hand.as_deref().map(str::parse::<Hand>).transpose()?;
    let plan = DevicePlan {
        device,
        user: c.user.clone(),
        hand,
        profile_dir: c.profile_dir.clone(),
        glove: c.glove.clone(),
        seed: c.seed,
        samples: c.samples,
        expected: c.expected,
    };
    let path = calibrate_device(&plan, &Console::new(false, false))?;
    crate::out::line(&format!("profile saved: {}", path.display()))
}
