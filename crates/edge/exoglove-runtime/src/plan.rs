//! The plan of a live run: plain data, made once from the command line (or
//! any other face), then built by [`crate::Session::build`].
//!
//! A run has one or two gloves. One glove is the two-glove run with one
//! hand: the same steps build it, and only the names on its streams differ
//! (a two-glove run's name every joint with its hand first,
//! `left.index.pip`, and carry `"hand"`).

use crate::error::{Result, RuntimeError};
use exoglove_core::Hand;
use exoglove_device::DeviceSpec;
use exoglove_live::Smoothing;
use exoglove_sim::Script;
use serde::Deserialize;
use std::net::{IpAddr, SocketAddr};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Everything a live run needs, as plain values.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The gloves: one, or two (one of each hand).
    pub gloves: Vec<GlovePlan>,
    /// Sample rate to ask of each glove, Hz (1..=20000).
    pub rate_hz: u32,
    /// The dashboard and its WebSocket; `None`: not served.
    pub dashboard: Option<DashboardPlan>,
    /// The datagram streams and the skeleton.
    pub streams: StreamsPlan,
    /// Record every sample to this CSV file (a two-glove run records
    /// `FILE.<hand>.csv` per hand, see [`per_hand_path`]).
    pub record: Option<PathBuf>,
    /// The One Euro filter on theta.
    pub smoothing: Option<Smoothing>,
    /// Stop after this long (`None`: until stopped).
    pub duration: Option<Duration>,
    /// Which calibration to measure with.
    pub profile: ProfileSource,
    /// Where profiles live (`None`: `$EXOGLOVE_DATA_DIR` or the platform
    /// data directory).
    pub profile_dir: Option<PathBuf>,
    /// Force feedback; `None`: off.
    pub force: Option<ForcePlan>,
    /// The simulated gloves' settings (for gloves whose device is `sim`).
    pub sim: SimPlan,
}

/// One glove of the run.
#[derive(Debug, Clone, PartialEq)]
pub struct GlovePlan {
    /// The glove's hand; `None` in a one-glove run takes the glove
    /// description's handedness. Every glove of a two-glove run names its
    /// hand, one of each.
    pub hand: Option<Hand>,
    /// `serial:PATH`, `udp:HOST:PORT` or `sim`.
    pub device: DeviceSpec,
    /// The device as the user wrote it (for messages and the run file).
    pub device_text: String,
    /// Its glove description (TOML); `None`: the shipped one.
    pub glove: Option<PathBuf>,
}

/// The dashboard.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DashboardPlan {
    /// The address it binds (and its port; 0: any free one).
    pub bind: SocketAddr,
}

/// The streams besides the dashboard.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct StreamsPlan {
    /// OSC to `HOST:PORT`.
    pub osc: Option<String>,
    /// UDP JSON lines to `HOST:PORT`.
    pub udp_out: Option<String>,
    /// Add the OpenXR skeleton to every sample on every stream.
    pub skeleton: bool,
}

/// Where the calibration comes from.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub enum ProfileSource {
    /// None given: a simulated glove calibrates itself first (the
    /// simulated user places the fingers); a real one measures with the
    /// nominal geometry, with a warning.
    #[default]
    None,
    /// This profile file (one glove only).
    File(PathBuf),
    /// The latest profile of this user (of each glove's hand, with two).
    User(String),
}

/// Force feedback.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ForcePlan {
    /// The virtual scene (TOML); `None`: a 60 mm ball.
    pub scene: Option<PathBuf>,
    /// Force-loop settings (TOML); `None`: built in.
    pub settings: Option<PathBuf>,
    /// Haptics commands from applications.
    pub haptics: HapticsPlan,
}

/// Where applications' haptics commands are taken (besides the dashboard's
/// WebSocket).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct HapticsPlan {
    /// JSON lines on this UDP address (loopback only).
    pub json_in: Option<SocketAddr>,
    /// OSC on this UDP port of 127.0.0.1.
    pub osc_in: Option<u16>,
}

/// The simulated gloves.
#[derive(Debug, Clone, PartialEq)]
pub struct SimPlan {
    /// Seed of the first glove (the second uses seed + 1).
    pub seed: u64,
    /// Motion after calibration.
    pub script: Script,
    /// Add the expected full-range error to the startup calibration's table.
    pub expected_error: bool,
}

impl Default for SimPlan {
    fn default() -> Self {
        SimPlan {
            seed: 1,
            script: Script::Hold {
                theta: exoglove_core::Angle::ZERO,
            },
            expected_error: false,
        }
    }
}

impl Plan {
    /// A plan for one glove on `device`, everything else at its default
    /// (no dashboard, no streams, 1 kHz).
    pub fn one_glove(device: DeviceSpec, device_text: impl Into<String>) -> Plan {
        Plan {
            gloves: vec![GlovePlan {
                hand: None,
                device,
                device_text: device_text.into(),
                glove: None,
            }],
            rate_hz: 1000,
            dashboard: None,
            streams: StreamsPlan::default(),
            record: None,
            smoothing: None,
            duration: None,
            profile: ProfileSource::None,
            profile_dir: None,
            force: None,
            sim: SimPlan::default(),
        }
    }

    /// Whether the streams name every joint with its hand (two gloves).
    pub fn names_hands(&self) -> bool {
        self.gloves.len() > 1
    }

    /// Checks what must hold of the plan as a whole.
    pub fn check(&self) -> Result<()> {
        if self.rate_hz == 0 || self.rate_hz > 20_000 {
            return Err(RuntimeError::plan(format!(
                "--rate must be 1..=20000 Hz, got {}",
                self.rate_hz
            )));
        }
        if self.gloves.len() == 1 {
            return Ok(());
        }
        check_two(&self.gloves)?;
        if matches!(self.profile, ProfileSource::File(_)) {
            return Err(RuntimeError::plan(
                "a profile file is for one glove: with two, name the user (--user)",
            ));
        }
        Ok(())
    }
}

/// `path` with the hand before its extension: `s.csv` -> `s.left.csv`.
pub fn per_hand_path(path: &Path, hand: Hand) -> PathBuf {
    let hand = hand.as_str();
    match (path.file_stem(), path.extension()) {
        (Some(stem), Some(ext)) => path.with_file_name(format!(
            "{}.{hand}.{}",
            stem.to_string_lossy(),
            ext.to_string_lossy()
        )),
        _ => PathBuf::from(format!("{}.{hand}", path.display())),
    }
}

/// One glove of a two-glove file (`--hands FILE`: one `[[hand]]` table per
/// glove).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandEntry {
    /// `left` or `right`.
    pub hand: Hand,
    /// The glove (as `--device`).
    pub device: String,
    /// Its description (as `--glove`); default: the shipped one.
    #[serde(default)]
    pub glove: Option<PathBuf>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HandsFile {
    hand: Vec<HandEntry>,
}

/// The gloves of a two-glove file's text (`source` names it in errors):
/// two, one of each hand, each device parsed.
pub fn gloves_from_toml(text: &str, source: &Path) -> Result<Vec<GlovePlan>> {
    let what = || format!("--hands {}", source.display());
    let file: HandsFile =
        toml::from_str(text).map_err(|e| RuntimeError::step(what(), Box::new(e)))?;
    let gloves = file
        .hand
        .iter()
        .map(|h| {
            Ok(GlovePlan {
                hand: Some(h.hand),
                device: h.device.parse()?,
                device_text: h.device.clone(),
                glove: h.glove.clone(),
            })
        })
        .collect::<Result<Vec<_>>>()
        .map_err(|e| RuntimeError::step(what(), Box::new(e)))?;
    check_two(&gloves).map_err(|e| RuntimeError::step(what(), Box::new(e)))?;
    Ok(gloves)
}

/// Two gloves, one of each hand.
fn check_two(gloves: &[GlovePlan]) -> Result<()> {
    match gloves {
        [a, b] if a.hand.is_some() && b.hand.is_some() && a.hand != b.hand => Ok(()),
        gloves => Err(RuntimeError::plan(format!(
            "needs two [[hand]] tables, one with hand = \"left\" and one with hand = \"right\" (got {})",
            gloves
                .iter()
                .map(|g| g.hand.map_or("none", Hand::as_str))
                .collect::<Vec<_>>()
                .join(", ")
        ))),
    }
}

/// The two simulated gloves of `demo --hands 2`: a right and a left one.
pub fn two_simulated_gloves() -> Vec<GlovePlan> {
    [Hand::Right, Hand::Left]
        .into_iter()
        .map(|hand| GlovePlan {
            hand: Some(hand),
            device: DeviceSpec::Sim,
            device_text: "sim".into(),
            glove: None,
        })
        .collect()
}

/// The dashboard on `bind:port`.
pub fn dashboard_on(bind: IpAddr, port: u16) -> DashboardPlan {
    DashboardPlan {
        bind: SocketAddr::new(bind, port),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hand_goes_before_the_extension() {
        assert_eq!(
            per_hand_path(Path::new("d/s.csv"), Hand::Left),
            PathBuf::from("d/s.left.csv")
        );
        assert_eq!(
            per_hand_path(Path::new("s"), Hand::Right),
            PathBuf::from("s.right")
        );
    }

    #[test]
    fn a_hands_file_needs_one_glove_of_each_hand() {
        let two = "[[hand]]\nhand = \"left\"\ndevice = \"sim\"\n[[hand]]\nhand = \"right\"\ndevice = \"udp:127.0.0.1:9\"\n";
        let g = gloves_from_toml(two, Path::new("h.toml")).unwrap();
        assert_eq!(g.len(), 2);
        assert_eq!(g[1].device, DeviceSpec::Udp("127.0.0.1:9".into()));
        let same = two.replace("\"right\"", "\"left\"");
        let e = gloves_from_toml(&same, Path::new("h.toml")).unwrap_err();
        let chain = format!("{e}: {}", std::error::Error::source(&e).unwrap());
        assert!(
            chain.contains("h.toml") && chain.contains("left, left"),
            "{chain}"
        );
        let bad = two.replace("\"sim\"", "\"usb\"");
        assert!(gloves_from_toml(&bad, Path::new("h.toml")).is_err());
        let one = "[[hand]]\nhand = \"left\"\ndevice = \"sim\"\n";
        let e = gloves_from_toml(one, Path::new("h.toml")).unwrap_err();
        let chain = format!("{e}: {}", std::error::Error::source(&e).unwrap());
        assert!(
            chain.contains("right") && chain.contains("(got left)"),
            "{chain}"
        );
        let unknown = format!("{two}[[hand]]\nhand = \"left\"\ndevice = \"sim\"\nx = 1\n");
        assert!(gloves_from_toml(&unknown, Path::new("h.toml")).is_err());
    }
}
