//! Force feedback on the live stream: the pure [`ForceLoop`] of
//! `exoglove-force` driven by the pipeline, its set-points sent to the glove
//! as `Actuate` commands on the same session.
//!
//! Safety, host side: the loop is off unless asked for; a force-sensor fault
//! or a watchdog trip in a sample vents everything; a stale stream commands
//! zero force ([`ForceLoop::tick`]); a missing force channel is a fault;
//! stopping or losing the link sends a vent. The glove's own watchdog (50 ms)
//! vents if the host goes silent. A Stop latched on the glove
//! ([`crate::safety`]) vents the set-points and commands nothing until a
//! user re-arms.

use crate::pipeline::Actuator;
use exoglove_force::{ForceLoop, LoopMode, Scene, SetPoints};
use exoglove_glove::{HandModel, JointReading};
use exoglove_protocol::{CommandBody, Sample, StatusFlags};
use exoglove_publish::message::ForceMsg;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Shared pause lease: force feedback is off until this instant (the
/// dashboard's wizard holds it while a finger rests on the block).
pub type PauseLease = Arc<Mutex<Option<Instant>>>;

/// Force feedback as a pipeline [`Actuator`].
pub struct ForceFeedback {
    lp: ForceLoop,
    scene: Scene,
    joints: Vec<String>,
    force_channels: Vec<usize>,
    /// Identifiable form of each joint the loop was built with (to notice a recalibration).
    models: Vec<exoglove_core::Identifiable>,
    last: Option<SetPoints>,
    pause: PauseLease,
    paused: bool,
    /// A Stop is latched: no commands until a Rearm.
    latched: bool,
    /// Faults seen (counted; each one vented).
    pub faults: u64,
}

fn identities(hand: &HandModel) -> Vec<exoglove_core::Identifiable> {
    hand.joints().map(|(_, m)| m.identifiable()).collect()
}

impl ForceFeedback {
    /// Force feedback on `hand` rendering `scene`, enabled.
    pub fn new(
        hand: &HandModel,
        scene: Scene,
        settings: &exoglove_force::ForceSettings,
    ) -> Result<ForceFeedback, exoglove_force::ForceError> {
        let mut lp = ForceLoop::new(hand, &scene, settings)?;
        lp.set_enabled(true);
        Ok(ForceFeedback {
            lp,
            scene,
            joints: hand.joint_names().map(str::to_owned).collect(),
            force_channels: hand.joints().map(|(s, _)| s.force.channel).collect(),
            models: identities(hand),
            last: None,
            pause: PauseLease::default(),
            paused: false,
            latched: false,
            faults: 0,
        })
    }

    /// Shares `lease` with whoever may pause force feedback (the dashboard).
    pub fn with_pause(mut self, lease: PauseLease) -> ForceFeedback {
        self.pause = lease;
        self
    }

    /// Applies the pause lease: switching off vents at once; an expired lease
    /// switches back on (the loop ramps up from zero).
    fn apply_pause(&mut self, out: &mut Vec<CommandBody>) {
        let until = *self
            .pause
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let paused = until.is_some_and(|t| Instant::now() < t);
        if paused != self.paused {
            self.paused = paused;
            if let Some(sp) = self.lp.set_enabled(!paused) {
                self.push(sp, out);
            } else if paused {
                let sp = self.lp.vent();
                self.push(sp, out);
            }
        }
    }

    fn push(&mut self, sp: SetPoints, out: &mut Vec<CommandBody>) {
        match sp.to_actuate() {
            Ok(a) => out.push(CommandBody::Actuate(a)),
            // Set-points the wire cannot carry: stop everything instead.
            Err(_) => out.push(CommandBody::Stop),
        }
        self.last = Some(sp);
    }

    fn vent(&mut self, out: &mut Vec<CommandBody>) {
        self.faults += 1;
        let sp = self.lp.vent();
        self.push(sp, out);
    }
}

impl Actuator for ForceFeedback {
    fn on_sample(
        &mut self,
        now_us: u64,
        hand: &HandModel,
        sample: &Sample,
        readings: &[JointReading],
        forces_n: &[f64],
        out: &mut Vec<CommandBody>,
    ) {
        if self.latched {
            return;
        }
        self.apply_pause(out);
        if self.paused {
            return;
        }
        if self.models.len() != hand.len() || identities(hand) != self.models {
            // A recalibration: Eq 5 uses the new geometry from now on.
            if self.lp.update_models(hand).is_err() {
                self.vent(out);
                return;
            }
            self.models = identities(hand);
        }
        let missing_force = self
            .force_channels
            .iter()
            .any(|&c| c >= sample.force_counts.len());
        if missing_force
            || sample
                .status
                .intersects(StatusFlags::FORCE_SENSOR_FAULT | StatusFlags::WATCHDOG_TRIPPED)
        {
            self.vent(out);
            return;
        }
        match self
            .lp
            .step(now_us, sample.device_time_us, readings, forces_n)
        {
            Ok(Some(sp)) => self.push(sp, out),
            Ok(None) => {}
            Err(fault) => {
                self.faults += 1;
                self.push(*fault.safe, out);
            }
        }
    }

    fn on_tick(&mut self, now_us: u64, out: &mut Vec<CommandBody>) {
        if self.latched {
            return;
        }
        if let Some(sp) = self.lp.tick(now_us) {
            self.push(sp, out);
        }
    }

    fn on_stop(&mut self, out: &mut Vec<CommandBody>) {
        let sp = self.lp.vent();
        self.push(sp, out);
        out.push(CommandBody::Stop);
    }

    fn on_latch(&mut self, latched: bool) {
        self.latched = latched;
        if latched {
            // The glove already vented; the stream shows the loop vented too.
            self.last = Some(self.lp.vent());
        }
    }

    fn state(&self) -> Option<ForceMsg> {
        let sp = self.last.as_ref()?;
        let mode = match sp.mode {
            LoopMode::Active => "active",
            LoopMode::Disabled => "disabled",
            LoopMode::Stale => "stale",
            LoopMode::Vented => "vented",
        };
        let mut contacts: Vec<String> = self
            .lp
            .contacts()
            .iter()
            .filter_map(|c| self.scene.objects.get(c.object).map(|o| o.name.clone()))
            .collect();
        contacts.sort();
        contacts.dedup();
        Some(ForceMsg {
            mode: mode.to_owned(),
            joints: self.joints.clone(),
            setpoint_n: sp.joints.iter().map(|j| j.output.setpoint_n).collect(),
            measured_n: sp.joints.iter().map(|j| j.measured_n).collect(),
            pressure_kpa: sp.joints.iter().map(|j| j.output.pressure_kpa).collect(),
            braked: sp.joints.iter().map(|j| j.braked).collect(),
            contacts,
        })
    }
}
