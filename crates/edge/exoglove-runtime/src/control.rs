//! The dashboard wizard's [`Control`] over the live session's state
//! ([`exoglove_live::LiveState`]): calibrate from captured postures, save a
//! profile, place the simulated fingers, pause force feedback, stop and
//! re-arm the glove through the pipeline's own link, and the stillness
//! thresholds the wizard applies.
//!
//! It lives in the runtime rather than the live library because it needs
//! the in-process simulator (`exoglove-sim-runner` is only a dev-dependency
//! of the live crate) and the expected-error Monte Carlo.

use exoglove_calib::{Posture, calibrate_joint};
use exoglove_core::Angle;
use exoglove_live::force::PauseLease;
use exoglove_live::guided::{GuidedConfig, joint_problem};
use exoglove_live::haptics::HapticsHub;
use exoglove_live::profile::ProfileStore;
use exoglove_live::safety::SafetyHandle;
use exoglove_live::{LiveState, StateError};
use exoglove_publish::StillnessMsg;
use exoglove_server::api::{
    CANCELLED, CalibrateRequest, CalibrateResponse, Cancel, Control, JointFit,
};
use exoglove_sim_runner::SimHandle;
use std::collections::BTreeMap;
use std::sync::Arc;

/// Bounds of a dashboard calibration: nominal h plus and minus this, mm.
const WIZARD_BOUNDS_MARGIN_MM: f64 = 5.0;

/// A change of the live state whose `hello` could not reach the recording's
/// sidecar is a warning for `warn` (the run goes on, as the dashboard got
/// it); any other failure stays an error.
pub fn warn_on_sidecar(r: Result<(), StateError>, warn: &dyn Fn(&str)) -> Result<(), StateError> {
    match r {
        Err(StateError::Sidecar(e)) => {
            warn(&e.to_string());
            Ok(())
        }
        other => other,
    }
}

/// The wizard's control: the shared live state and what only the command
/// knows (the simulator, where profiles go, force feedback's pause lease).
pub struct LiveControl {
    /// The live session's state.
    pub state: Arc<LiveState>,
    /// The in-process simulator, when `--device sim`.
    pub sim: Option<Arc<SimHandle>>,
    /// Where profiles go.
    pub store: ProfileStore,
    /// Force feedback's pause lease, when force feedback runs.
    pub force_pause: Option<PauseLease>,
    /// The pipeline's Stop and Rearm requests, when a pipeline owns a glove.
    pub safety: Option<SafetyHandle>,
    /// Haptics commands from WebSocket clients (refused unless a force loop installed itself).
    pub haptics: HapticsHub,
    /// Where warnings go (a `hello` the recording's sidecar missed).
    pub warn: Arc<dyn Fn(&str) + Send + Sync>,
}

impl Control for LiveControl {
    fn calibrate(&self, request: CalibrateRequest) -> Result<CalibrateResponse, String> {
        self.calibrate_cancellable(request, &Cancel::default())
    }

    /// Stops at the next joint once the client has gone, and then installs
    /// nothing: a calibration nobody waits for never replaces the geometry.
    fn calibrate_cancellable(
        &self,
        request: CalibrateRequest,
        cancel: &Cancel,
    ) -> Result<CalibrateResponse, String> {
        let st = &self.state;
        let mut results = Vec::new();
        let mut joints = BTreeMap::new();
        for (name, postures) in &request.joints {
            if cancel.is_cancelled() {
                return Err(CANCELLED.into());
            }
            let spec = st
                .desc()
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
        if cancel.is_cancelled() {
            return Err(CANCELLED.into());
        }
        warn_on_sidecar(st.install(results), &*self.warn).map_err(|e| e.to_string())?;
        Ok(CalibrateResponse { joints })
    }

    fn save_profile(&self, user: &str) -> Result<String, String> {
        let p = self.state.profile(user);
        if p.joints.is_empty() {
            return Err("nothing calibrated yet".into());
        }
        self.store
            .save(&p)
            .map(|path| path.display().to_string())
            .map_err(|e| e.to_string())
    }

    fn sim_place(&self, block_deg: f64) -> Result<(), String> {
        let sim = self.sim.as_ref().ok_or("not a simulated device")?;
        let now = sim.now_us();
        sim.device()
            .hand_mut()
            .place(Angle::from_deg(block_deg), now);
        Ok(())
    }

    fn sim_release(&self) -> Result<(), String> {
        let sim = self.sim.as_ref().ok_or("not a simulated device")?;
        sim.device().hand_mut().release();
        Ok(())
    }

    fn simulated(&self) -> bool {
        self.sim.is_some()
    }

    fn stillness(&self) -> StillnessMsg {
        // Guided calibration's definition of "held still".
        GuidedConfig::default().stillness.to_msg()
    }

    fn pause_force_feedback(&self, for_s: f64) -> Result<(), String> {
        let Some(lease) = &self.force_pause else {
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

    fn stop(&self) -> Result<String, String> {
        match &self.safety {
            Some(h) => h.stop(),
            None => Err("this pipeline has no glove to stop".into()),
        }
    }

    fn rearm(&self) -> Result<String, String> {
        match &self.safety {
            Some(h) => h.rearm(),
            None => Err("this pipeline has no glove to re-arm".into()),
        }
    }

    fn haptics(&self, client: &str, message: &str) -> String {
        self.haptics.handle(client, message.as_bytes()).to_json()
    }

    fn haptics_closed(&self, client: &str) {
        self.haptics.disconnect(client);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use exoglove_glove::GloveDescription;
    use exoglove_server::api::PostureSamples;

    fn control() -> LiveControl {
        LiveControl {
            state: Arc::new(LiveState::new(GloveDescription::default_glove()).unwrap()),
            sim: None,
            store: ProfileStore::new(None),
            force_pause: None,
            safety: None,
            haptics: Default::default(),
            warn: Arc::new(|_| {}),
        }
    }

    /// The paper's index PIP postures for the wizard's request.
    fn request() -> CalibrateRequest {
        let posture = |theta_deg: f64, alpha_deg: f64| PostureSamples {
            theta_deg,
            alpha_deg: vec![alpha_deg],
        };
        CalibrateRequest {
            joints: BTreeMap::from([(
                "index.pip".to_owned(),
                vec![
                    posture(0.0, 34.43),
                    posture(30.0, 58.34),
                    posture(60.0, 81.04),
                    posture(90.0, 100.01),
                ],
            )]),
        }
    }

    #[test]
    fn a_cancelled_calibration_installs_nothing() {
        let c = control();
        let before = c.state.hello();
        let cancel = Cancel::default();
        cancel.cancel();
        assert_eq!(
            c.calibrate_cancellable(request(), &cancel).unwrap_err(),
            CANCELLED
        );
        assert_eq!(c.state.hello(), before, "nothing installed");
        // Not cancelled: the same request calibrates and installs.
        let fit = c.calibrate(request()).unwrap();
        assert!(fit.joints["index.pip"].e_max_deg < 0.2, "{fit:?}");
        assert_ne!(c.state.hello(), before);
    }
}
