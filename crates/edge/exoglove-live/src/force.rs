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

use crate::haptics::{ClientLink, HapticsHub, joint_infos};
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
    /// Commands from applications ([`crate::haptics`]), when taken.
    client: Option<ClientLink>,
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
            client: None,
        })
    }

    /// Shares `lease` with whoever may pause force feedback (the dashboard).
    pub fn with_pause(mut self, lease: PauseLease) -> ForceFeedback {
        self.pause = lease;
        self
    }

    /// Takes commands from applications through `hub` (every message must
    /// carry `token`, the run's; `None`: no token needed), on the joints of
    /// `hand` with this loop's limits.
    pub fn with_haptics(
        mut self,
        hub: &HapticsHub,
        hand: &HandModel,
        token: Option<String>,
    ) -> ForceFeedback {
        let names = self.scene.objects.iter().map(|o| o.name.clone()).collect();
        hub.install(
            exoglove_haptics::Haptics::new(joint_infos(hand, &self.lp), token)
                .with_scene_names(names),
        );
        self.client = Some(ClientLink::new(hub.clone(), &self.scene));
        self
    }

    fn veto(&mut self, why: Option<&'static str>) {
        if let Some(c) = &mut self.client {
            c.veto(why);
        }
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
            self.veto(Some("force feedback is paused by the dashboard"));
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
            self.veto(Some(
                "the glove reported a force-sensor fault or a watchdog trip: vented",
            ));
            self.vent(out);
            return;
        }
        self.veto(None);
        let empty: &[exoglove_force::JointOverride] = &[];
        let overrides = match &mut self.client {
            Some(c) => c.before_step(&mut self.lp, sample.device_time_us),
            None => empty,
        };
        match self
            .lp
            .step_with(now_us, sample.device_time_us, readings, forces_n, overrides)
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
            if sp.mode == LoopMode::Stale {
                self.veto(Some("the glove's stream is stale: zero force"));
            }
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
        self.veto(
            latched
                .then_some("a Stop is latched: re-arm from the dashboard or restart exoglove run"),
        );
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
        let scene = self.lp.scene();
        let mut contacts: Vec<String> = self
            .lp
            .contacts()
            .iter()
            .filter_map(|c| scene.objects.get(c.object).map(|o| o.name.clone()))
            .collect();
        let joint_mode = sp
            .joints
            .iter()
            .map(|j| {
                match sp.mode {
                    LoopMode::Stale => "stale",
                    LoopMode::Vented | LoopMode::Disabled => "vented",
                    _ if self.latched || self.paused => "vented",
                    LoopMode::Active if j.client => "client",
                    LoopMode::Active if j.braked || j.output.setpoint_n > 0.0 => "scene",
                    LoopMode::Active => "idle",
                }
                .to_owned()
            })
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
            joint_mode,
            holder: self.client.as_ref().and_then(|c| c.holder.clone()),
        })
    }
}
