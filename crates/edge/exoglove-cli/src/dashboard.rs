//! The glue between the live pipeline and the dashboard server: the
//! `hello` message (geometry for drawing the hand and the linkage) and the
//! wizard's [`Control`] (calibrate from captured postures, save a profile,
//! place the simulated fingers).

use exoglove_calib::{JointCalibration, Posture, calibrate_joint};
use exoglove_core::Angle;
use exoglove_glove::{GloveDescription, HandModel, JointKind};
use exoglove_live::guided::{GuidedConfig, joint_problem};
use exoglove_live::profile::{JointProfile, Profile, ProfileStore, device_id_hex, now_rfc3339};
use exoglove_publish::{HelloMsg, JointInfo};
use exoglove_server::Hub;
use exoglove_server::api::{CalibrateRequest, CalibrateResponse, Control, JointFit};
use exoglove_sim_runner::SimHandle;
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, RwLock};

/// Bounds of a dashboard calibration: nominal h plus and minus this, mm.
const WIZARD_BOUNDS_MARGIN_MM: f64 = 5.0;

/// Device identity once connected.
#[derive(Debug, Clone, Default)]
pub struct DeviceIdentity {
    /// Device id.
    pub id: Option<u64>,
    /// Firmware.
    pub firmware: Option<String>,
}

/// Shared live state: what the pipeline measures with and what the dashboard shows.
pub struct LiveState {
    /// The glove description.
    pub desc: GloveDescription,
    /// The model the pipeline uses (swapped on recalibration).
    pub hand: Arc<RwLock<HandModel>>,
    /// Calibrations in use, by joint name (from a calibration just made,
    /// or from a profile).
    pub calibrations: Mutex<BTreeMap<String, JointProfile>>,
    /// Who is connected.
    pub device: Mutex<DeviceIdentity>,
    /// The dashboard hub, when serving.
    pub hub: Option<Hub>,
    /// The in-process simulator, when `--device sim`.
    pub sim: Option<Arc<SimHandle>>,
    /// Where profiles go.
    pub store: ProfileStore,
    /// Force feedback's pause lease, when force feedback runs.
    pub force_pause: Option<exoglove_live::force::PauseLease>,
    /// The CSV recording in progress, whose `hello` sidecar follows every
    /// change of calibration or device.
    pub recording: Mutex<Option<std::path::PathBuf>>,
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl LiveState {
    /// Phalanx lengths by finger from the calibrations (or the nominal
    /// geometry where a joint is not calibrated), by the paper's rule
    /// (the core's `PhalanxRule::PAPER`).
    pub fn phalanx_mm(&self) -> BTreeMap<String, BTreeMap<String, f64>> {
        let cals = lock(&self.calibrations);
        let rule = exoglove_core::PhalanxRule::PAPER;
        let h = |finger: &str, kind: JointKind| -> Option<[f64; 4]> {
            let spec = self
                .desc
                .joints
                .iter()
                .find(|j| j.name.finger.as_str() == finger && j.name.kind == kind)?;
            Some(
                cals.get(&spec.name.to_string())
                    .map_or(spec.nominal.h_mm, |c| c.h_mm),
            )
        };
        let mut out = BTreeMap::new();
        for spec in &self.desc.joints {
            let f = spec.name.finger.as_str();
            if out.contains_key(f) {
                continue;
            }
            let (Some(pip), Some(dip)) = (h(f, JointKind::Pip), h(f, JointKind::Dip)) else {
                continue;
            };
            // A finger whose lengths come out invalid (not finite and
            // positive) is left out: the page then draws its default lengths,
            // as it did for the NaN or non-positive values sent before.
            let mp = h(f, JointKind::Mp);
            let Ok(l) = rule.lengths_mm(mp.as_ref(), &pip, &dip) else {
                continue;
            };
            let mut m = BTreeMap::new();
            if let Some(mp_mm) = l.mp_mm {
                m.insert("mp".to_owned(), mp_mm);
            }
            m.insert("pip".to_owned(), l.pip_mm);
            m.insert("dip".to_owned(), l.dip_mm);
            out.insert(f.to_owned(), m);
        }
        out
    }

    /// The `hello` message for the current state.
    pub fn hello(&self) -> HelloMsg {
        let phalanx_mm = self.phalanx_mm();
        let cals = lock(&self.calibrations);
        let dev = lock(&self.device).clone();
        HelloMsg {
            schema_version: exoglove_publish::message::SCHEMA_VERSION,
            software_version: env!("CARGO_PKG_VERSION").to_owned(),
            device_id: dev.id.map(device_id_hex),
            firmware: dev.firmware,
            joints: self
                .desc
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
                .collect(),
            phalanx_mm,
        }
    }

    /// Installs calibrations: the pipeline measures with them from its next batch.
    pub fn install(&self, new: Vec<JointCalibration>) -> Result<(), String> {
        self.install_profile(new.iter().map(JointProfile::from_calibration).collect())
    }

    /// Installs the joints of a profile: the pipeline measures with them
    /// and the dashboard's `hello` shows them as calibrated.
    pub fn install_profile(&self, new: Vec<JointProfile>) -> Result<(), String> {
        {
            let mut cals = lock(&self.calibrations);
            for c in new {
                cals.insert(c.name.clone(), c);
            }
            let model = HandModel::with_geometry(&self.desc, |n| cals.get(n).map(|c| c.geometry()))
                .map_err(|e| e.to_string())?;
            *self
                .hand
                .write()
                .unwrap_or_else(std::sync::PoisonError::into_inner) = model;
        }
        self.announce();
        Ok(())
    }

    /// Sends the current `hello` to the dashboard and, when recording, to
    /// the recording's sidecar (`FILE.hello.json`, replaced atomically; a
    /// failure to write it is reported and the run goes on).
    pub fn announce(&self) {
        let hello = self.hello();
        if let Some(path) = lock(&self.recording).as_ref()
            && let Err(e) = exoglove_publish::sidecar::write_hello_sidecar(path, &hello)
        {
            eprintln!("warning: {e}");
        }
        if let Some(hub) = &self.hub {
            hub.set_hello(hello);
        }
    }

    /// The current calibrations as a profile of `user`.
    pub fn profile(&self, user: &str) -> Profile {
        let phalanx_mm = self.phalanx_mm();
        let cals = lock(&self.calibrations);
        let dev = lock(&self.device).clone();
        Profile {
            profile_version: exoglove_live::profile::PROFILE_VERSION,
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

/// The wizard's control, over the shared live state.
pub struct LiveControl(pub Arc<LiveState>);

impl Control for LiveControl {
    fn calibrate(&self, request: CalibrateRequest) -> Result<CalibrateResponse, String> {
        let st = &self.0;
        let mut results = Vec::new();
        let mut joints = BTreeMap::new();
        for (name, postures) in &request.joints {
            let spec = st
                .desc
                .joint(name)
                .ok_or_else(|| format!("no joint named {name:?} in the glove description"))?;
            let mut problem = joint_problem(spec, &[], WIZARD_BOUNDS_MARGIN_MM);
            problem.postures = postures
                .iter()
                .map(|p| Posture {
                    theta: Angle::from_deg(p.theta_deg),
                    alpha_samples: p.alpha_deg.iter().map(|a| Angle::from_deg(*a)).collect(),
                })
                .collect();
            // The same method and objective as the guided calibration.
            let g = GuidedConfig::default();
            let c = calibrate_joint(&problem, &g.method, &g.options).map_err(|e| e.to_string())?;
            // How accurate it is over the whole range, at the reference noise
            // (a steady 0.5 deg placement): 100 simulated sessions.
            let expected = exoglove_eval::expected_error(
                &c,
                &problem,
                &g.method,
                g.options.objective,
                &exoglove_calib::MapOptions::REFERENCE,
                exoglove_eval::expected::LIVE_TRIALS,
                1,
            )
            .map_err(|e| format!("{}: --expected-error: {e}", c.name))?;
            joints.insert(
                name.clone(),
                JointFit {
                    e_max_deg: c.e_max.deg(),
                    residuals_deg: c.residuals.iter().map(|r| r.deg()).collect(),
                    h_mm: c.geometry.h_mm,
                    r1_mm: c.identifiable.r1_mm,
                    r2_mm: c.identifiable.r2_mm,
                    phi_deg: c.identifiable.phi.deg(),
                    expected_rms_deg: expected.rms_median.map(Angle::deg),
                    expected_rms_p90_deg: expected.rms_p90.map(Angle::deg),
                },
            );
            results.push(c);
        }
        st.install(results)?;
        Ok(CalibrateResponse { joints })
    }

    fn save_profile(&self, user: &str) -> Result<String, String> {
        let p = self.0.profile(user);
        if p.joints.is_empty() {
            return Err("nothing calibrated yet".into());
        }
        self.0
            .store
            .save(&p)
            .map(|path| path.display().to_string())
            .map_err(|e| e.to_string())
    }

    fn sim_place(&self, block_deg: f64) -> Result<(), String> {
        let sim = self.0.sim.as_ref().ok_or("not a simulated device")?;
        let now = sim.now_us();
        sim.device()
            .hand_mut()
            .place(Angle::from_deg(block_deg), now);
        Ok(())
    }

    fn sim_release(&self) -> Result<(), String> {
        let sim = self.0.sim.as_ref().ok_or("not a simulated device")?;
        sim.device().hand_mut().release();
        Ok(())
    }

    fn simulated(&self) -> bool {
        self.0.sim.is_some()
    }

    fn pause_force_feedback(&self, for_s: f64) -> Result<(), String> {
        let Some(lease) = &self.0.force_pause else {
            return Ok(()); // force feedback is not running
        };
        if !(for_s.is_finite() && (0.0..=60.0).contains(&for_s)) {
            return Err(format!("pause of {for_s} s: must be 0..=60 s"));
        }
        let until = (for_s > 0.0)
            .then(|| std::time::Instant::now() + std::time::Duration::from_secs_f64(for_s));
        *lease
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner) = until;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use exoglove_calib::Objective;
    use exoglove_calib::finger::phalanges;
    use exoglove_core::{ConstraintReport, Geometry};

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
            ga: None,
        }
    }

    fn state() -> LiveState {
        let desc = GloveDescription::default_glove();
        LiveState {
            hand: Arc::new(RwLock::new(HandModel::nominal(&desc).unwrap())),
            desc,
            calibrations: Mutex::new(BTreeMap::new()),
            device: Mutex::new(DeviceIdentity::default()),
            hub: None,
            sim: None,
            // Never written: the test saves no profile.
            store: ProfileStore::new(Some(std::env::temp_dir().join("exoglove-dashboard-test"))),
            force_pause: None,
            recording: Mutex::new(None),
        }
    }

    /// Regression: the dashboard, `exoglove_calib::finger::phalanges` and
    /// `exoglove_force::phalanx_lengths_mm` give the same phalanx lengths, bit
    /// for bit (all three are the core's `PhalanxRule`), on Table 1's index
    /// finger and on the thumb (no MP joint).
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
        let dash = st.phalanx_mm();
        let bits = |m: &BTreeMap<String, f64>, k: &str| m.get(k).map(|v| v.to_bits());

        let index = &dash["index"];
        let force = exoglove_force::phalanx_lengths_mm(&mp, &pip, &dip);
        let calib = phalanges(
            Some(&cals[0]),
            &cals[1],
            &cals[2],
            &exoglove_core::PhalanxRule::PAPER,
        );
        for (k, f, c) in [
            ("mp", force[0], calib.mp.unwrap().value_mm),
            ("pip", force[1], calib.pip.value_mm),
            ("dip", force[2], calib.dip.value_mm),
        ] {
            assert_eq!(bits(index, k), Some(f.to_bits()), "{k}: dashboard vs force");
            assert_eq!(f.to_bits(), c.to_bits(), "{k}: force vs calib");
        }
        // Table 1: 42.956 mm (paper 42.96), 24.1834 mm (paper 24.2).
        assert!((index["mp"] - 42.956).abs() < 1e-12, "{index:?}");
        assert!((index["pip"] - 24.1834).abs() < 1e-12, "{index:?}");

        let thumb = &dash["thumb"];
        let calib = phalanges(None, &cals[3], &cals[4], &exoglove_core::PhalanxRule::PAPER);
        assert_eq!(bits(thumb, "mp"), None);
        assert_eq!(bits(thumb, "pip"), Some(calib.pip.value_mm.to_bits()));
        assert_eq!(bits(thumb, "dip"), Some(calib.dip.value_mm.to_bits()));
        // 7.25 + 8.125 + 10.
        assert_eq!(calib.pip.value_mm.to_bits(), 25.375f64.to_bits());
    }
}
