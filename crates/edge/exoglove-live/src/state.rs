//! The live session's state: what the pipeline measures with and what every
//! client is told about it.
//!
//! A [`LiveState`] holds the glove description, the hand model the pipeline
//! measures with (swapped when a calibration or a profile is installed), the
//! calibrations in use, the connected device, and the CSV recording in
//! progress. Its [`hello`](LiveState::hello) is what the dashboard and the
//! recording's sidecar both announce; [`announce`](LiveState::announce)
//! sends it to both after every change.

use crate::profile::{JointProfile, PROFILE_VERSION, Profile, device_id_hex, now_rfc3339};
use exoglove_calib::JointCalibration;
use exoglove_core::HandPhalanges;
use exoglove_core::PhalanxRule;
use exoglove_glove::{GloveDescription, GloveError, HandModel};
use exoglove_publish::message::hand_phalanges;
use exoglove_publish::sidecar::{HelloHistory, write_hello_sidecar};
use exoglove_publish::{HelloMsg, JointInfo, SidecarError, phalanx_mm_json};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError, RwLock};

/// What the session's `hello` is sent to besides the recording's sidecar
/// (the dashboard's hub).
pub type HelloSink = Box<dyn Fn(HelloMsg) + Send + Sync>;

/// What went wrong changing the live state.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StateError {
    /// The calibrations do not build a hand model for the glove (nothing
    /// was installed).
    #[error(transparent)]
    Model(#[from] GloveError),
    /// The new `hello` could not be written to the recording's sidecar (the
    /// calibrations are installed and the `hello` was sent to the sink; only
    /// the sidecar is stale).
    #[error(transparent)]
    Sidecar(#[from] SidecarError),
}

/// The connected device, once the handshake told us.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct DeviceIdentity {
    /// Device id.
    pub id: Option<u64>,
    /// Firmware `major.minor.patch`.
    pub firmware: Option<String>,
}

/// The live session's state, shared by the pipeline, the dashboard's
/// wizard and the command that runs them.
pub struct LiveState {
    desc: GloveDescription,
    hand: Arc<RwLock<HandModel>>,
    /// Calibrations in use, by joint name (from a calibration just made, or
    /// from a profile).
    calibrations: Mutex<BTreeMap<String, JointProfile>>,
    device: Mutex<DeviceIdentity>,
    /// The CSV recording in progress, whose sidecar follows every change.
    recording: Mutex<Option<PathBuf>>,
    /// The recording's row count (its next row), and the last `hello` in
    /// its history: every new one is appended with its first row.
    recording_rows: Mutex<Option<(Arc<AtomicU64>, HelloHistory)>>,
    sink: Option<HelloSink>,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl LiveState {
    /// The state of a session on `desc` before anything is known: the
    /// nominal geometry, no calibration, no device, no recording, no sink.
    pub fn new(desc: GloveDescription) -> Result<LiveState, StateError> {
        let hand = HandModel::nominal(&desc)?;
        Ok(LiveState {
            desc,
            hand: Arc::new(RwLock::new(hand)),
            calibrations: Mutex::new(BTreeMap::new()),
            device: Mutex::new(DeviceIdentity::default()),
            recording: Mutex::new(None),
            recording_rows: Mutex::new(None),
            sink: None,
        })
    }

    /// Sends every `hello` of [`announce`](Self::announce) to `sink` too.
    #[must_use]
    pub fn with_hello_sink(mut self, sink: HelloSink) -> LiveState {
        self.sink = Some(sink);
        self
    }

    /// The glove description.
    pub fn desc(&self) -> &GloveDescription {
        &self.desc
    }

    /// The hand model the pipeline measures with (replaced by
    /// [`install`](Self::install) and [`install_profile`](Self::install_profile)).
    pub fn hand(&self) -> &Arc<RwLock<HandModel>> {
        &self.hand
    }

    /// The connected device.
    pub fn device(&self) -> DeviceIdentity {
        lock(&self.device).clone()
    }

    /// Records the connected device (it shows in the next `hello`; call
    /// [`announce`](Self::announce) to send it).
    pub fn set_device(&self, device: DeviceIdentity) {
        *lock(&self.device) = device;
    }

    /// The recording whose sidecar follows the `hello` (`None`: not recording).
    pub fn set_recording(&self, recording: Option<PathBuf>) {
        // The order of `announce`: the recording, then its rows.
        let mut r = lock(&self.recording);
        if recording.is_none() {
            *lock(&self.recording_rows) = None;
        }
        *r = recording;
    }

    /// The recording's row count ([`exoglove_publish::CsvRecorder::row_counter`]),
    /// whose recorder recorded the current `hello`: once it changes, every
    /// `hello` goes to the recording's history
    /// ([`exoglove_publish::sidecar::HelloHistory`]) with the row the
    /// recording has reached, so a replay re-sends each at its place.
    pub fn set_recording_rows(&self, rows: Arc<AtomicU64>) {
        let hello = self.hello();
        let _recording = lock(&self.recording);
        let at = rows.load(Ordering::Relaxed);
        *lock(&self.recording_rows) = Some((rows, HelloHistory::starting(at, hello)));
    }

    /// The joints as `hello` describes them: the calibrated h1..h4 where a
    /// joint is calibrated, the description's nominal ones elsewhere.
    fn joint_infos(&self, cals: &BTreeMap<String, JointProfile>) -> Vec<JointInfo> {
        self.desc
            .joints
            .iter()
            .map(|j| {
                let name = j.name.to_string();
                let cal = cals.get(&name);
                JointInfo {
                    name,
                    l1_mm: j.nominal.l1_mm,
                    h_mm: cal.map_or(j.nominal.h_mm, |c| c.h_mm),
                    calibrated: cal.is_some(),
                    e_max_deg: cal.map(|c| c.e_max_deg),
                }
            })
            .collect()
    }

    /// Phalanx lengths by finger from the calibrations (or the nominal
    /// geometry where a joint is not calibrated), by the paper's rule
    /// ([`PhalanxRule::PAPER`]). A finger whose lengths come out invalid (not
    /// finite and positive) is left out: the page then draws its default
    /// lengths.
    pub fn phalanges(&self) -> HandPhalanges {
        let cals = lock(&self.calibrations);
        hand_phalanges(&self.joint_infos(&cals), &PhalanxRule::PAPER)
    }

    /// The `hello` message for the current state.
    pub fn hello(&self) -> HelloMsg {
        let joints = self.joint_infos(&lock(&self.calibrations));
        let dev = self.device();
        HelloMsg::new(
            env!("CARGO_PKG_VERSION").to_owned(),
            dev.id.map(device_id_hex),
            dev.firmware,
            joints,
        )
        .with_handedness(self.desc.handedness)
    }

    /// Installs calibrations: the pipeline measures with them from its next
    /// batch, and the `hello` is announced.
    pub fn install(&self, new: Vec<JointCalibration>) -> Result<(), StateError> {
        self.install_profile(new.iter().map(JointProfile::from_calibration).collect())
    }

    /// Installs the joints of a profile: the pipeline measures with them,
    /// `hello` shows them as calibrated, and it is announced. A set that
    /// builds no hand model installs nothing.
    pub fn install_profile(&self, new: Vec<JointProfile>) -> Result<(), StateError> {
        {
            let mut cals = lock(&self.calibrations);
            let mut next = cals.clone();
            for c in new {
                next.insert(c.name.clone(), c);
            }
            let model =
                HandModel::with_geometry(&self.desc, |n| next.get(n).map(JointProfile::geometry))?;
            *cals = next;
            *self.hand.write().unwrap_or_else(PoisonError::into_inner) = model;
        }
        Ok(self.announce()?)
    }

    /// Sends the current `hello` to the sink and, when recording, to the
    /// recording's sidecar (`FILE.hello.json`, replaced atomically). The sink
    /// gets it even when the sidecar cannot be written.
    pub fn announce(&self) -> Result<(), SidecarError> {
        let hello = self.hello();
        let written = match lock(&self.recording).as_ref() {
            Some(path) => write_hello_sidecar(path, &hello).map(drop).and_then(|()| {
                match lock(&self.recording_rows).as_mut() {
                    Some((rows, history)) => {
                        history.record(path, rows.load(Ordering::Relaxed), &hello)
                    }
                    None => Ok(()),
                }
            }),
            None => Ok(()),
        };
        if let Some(sink) = &self.sink {
            sink(hello);
        }
        written
    }

    /// The current calibrations as a profile of `user`.
    pub fn profile(&self, user: &str) -> Profile {
        let phalanx_mm = phalanx_mm_json(&self.phalanges());
        let cals = lock(&self.calibrations);
        let dev = self.device();
        Profile {
            profile_version: PROFILE_VERSION,
            user: user.to_owned(),
            device_id: dev.id.map(device_id_hex).unwrap_or_default(),
            firmware: dev.firmware.unwrap_or_default(),
            software_version: env!("CARGO_PKG_VERSION").to_owned(),
            created: now_rfc3339(),
            glove: self.desc.name.clone(),
            joints: self
                .desc
                .joints
                .iter()
                .filter_map(|j| cals.get(&j.name.to_string()).cloned())
                .collect(),
            phalanx_mm,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use exoglove_calib::Objective;
    use exoglove_calib::finger::phalanges;
    use exoglove_core::{Angle, ConstraintReport, Finger, Geometry, PhalanxLengths};

    fn cal(name: &str, g: Geometry) -> JointCalibration {
        JointCalibration {
            name: name.to_owned(),
            method: "test",
            objective: Objective::Minimax,
            geometry: g,
            identifiable: g.identifiable(),
            postures: Vec::new(),
            residuals: Vec::new(),
            e_max: Angle::ZERO,
            e_rms: Angle::ZERO,
            h_range_mm: g.h_mm.map(|h| (h, h)),
            constraints: ConstraintReport::of(&g),
            certificate: None,
            two_posture: None,
            ga: None,
        }
    }

    fn state() -> LiveState {
        LiveState::new(GloveDescription::default_glove()).unwrap()
    }

    /// Regression: the live state, `exoglove_calib::finger::phalanges` and
    /// `exoglove_force::phalanx_lengths_mm` give the same phalanx lengths, bit
    /// for bit (all three are the core's `PhalanxRule`), on Table 1's index
    /// finger and on the thumb (no MP joint); `hello` carries them.
    #[test]
    fn the_three_phalanx_rules_agree() {
        let st = state();
        let (mp, pip, dip) = (
            Geometry::PAPER_INDEX_MP,
            Geometry::PAPER_INDEX_PIP,
            Geometry::PAPER_INDEX_DIP,
        );
        let (tpip, tdip) = (
            Geometry::new(35.0, [22.25, 8.125, 25.0, 11.0]),
            Geometry::new(25.0, [20.0, 7.0, 22.0, 7.25]),
        );
        let cals = [
            cal("index.mp", mp),
            cal("index.pip", pip),
            cal("index.dip", dip),
            cal("thumb.pip", tpip),
            cal("thumb.dip", tdip),
        ];
        st.install(cals.to_vec()).unwrap();
        let hand = st.phalanges();
        assert_eq!(phalanx_mm_json(&hand), st.hello().phalanx_mm);
        let bits = |v: Option<f64>| v.map(f64::to_bits);

        let index: PhalanxLengths = hand[&Finger::Index];
        let force = exoglove_force::phalanx_lengths_mm(&mp, &pip, &dip);
        let calib = phalanges(
            Some(&cals[0]),
            &cals[1],
            &cals[2],
            &exoglove_core::PhalanxRule::PAPER,
        );
        for (k, s, f, c) in [
            ("mp", index.mp_mm, force[0], calib.mp.unwrap().value_mm),
            ("pip", Some(index.pip_mm), force[1], calib.pip.value_mm),
            ("dip", Some(index.dip_mm), force[2], calib.dip.value_mm),
        ] {
            assert_eq!(bits(s), Some(f.to_bits()), "{k}: live state vs force");
            assert_eq!(f.to_bits(), c.to_bits(), "{k}: force vs calib");
        }
        // Table 1: 42.956 mm (paper 42.96), 24.1834 mm (paper 24.2).
        assert!((index.mp_mm.unwrap() - 42.956).abs() < 1e-12, "{index:?}");
        assert!((index.pip_mm - 24.1834).abs() < 1e-12, "{index:?}");

        let thumb = hand[&Finger::Thumb];
        let calib = phalanges(None, &cals[3], &cals[4], &exoglove_core::PhalanxRule::PAPER);
        assert_eq!(bits(thumb.mp_mm), None);
        assert_eq!(thumb.pip_mm.to_bits(), calib.pip.value_mm.to_bits());
        assert_eq!(thumb.dip_mm.to_bits(), calib.dip.value_mm.to_bits());
        // 7.25 + 8.125 + 10.
        assert_eq!(calib.pip.value_mm.to_bits(), 25.375f64.to_bits());
    }

    /// Every change is announced to the sink, and `hello` shows the device
    /// and which joints are calibrated.
    #[test]
    fn installs_are_announced_with_the_device() {
        let sent = Arc::new(Mutex::new(Vec::<HelloMsg>::new()));
        let to = Arc::clone(&sent);
        let st = state().with_hello_sink(Box::new(move |h| lock(&to).push(h)));
        st.set_device(DeviceIdentity {
            id: Some(0xc0ffee),
            firmware: Some("1.2.3".into()),
        });
        st.announce().unwrap();
        st.install(vec![cal("index.pip", Geometry::PAPER_INDEX_PIP)])
            .unwrap();
        let sent = lock(&sent);
        assert_eq!(sent.len(), 2);
        let last = &sent[1];
        assert_eq!(last.device_id.as_deref(), Some("0000000000c0ffee"));
        assert_eq!(last.firmware.as_deref(), Some("1.2.3"));
        let calibrated: Vec<&str> = last
            .joints
            .iter()
            .filter(|j| j.calibrated)
            .map(|j| j.name.as_str())
            .collect();
        assert_eq!(calibrated, ["index.pip"]);
        assert_eq!(st.profile("someone").joints.len(), 1);
    }
}
