//! The host's force loop, one call per glove sample: joint readings and
//! force-sensor values in, brake and pressure set-points out.
//!
//! Per step: forward kinematics of every finger from the joint angles;
//! penalty contacts with the scene; Jacobian-transpose joint torques; a
//! brake engages on each joint proximal to a touching phalanx (and releases
//! once that part of the finger is clear by `brake_release_gap_mm`); the
//! torque that resists flexion becomes a muscle force through Eq 5 of the
//! calibrated joint ([`JointModel::force_for_torque_n`]); each channel's
//! [`ForceChannel`] turns it into a pressure.
//!
//! **Safe by construction**:
//! * off until [`ForceLoop::set_enabled`]`(true)`; switching off returns the
//!   vent set-points to send;
//! * every set-point is within the channel's force and pressure limits, and a
//!   force set-point moves at most `slew_n_per_s`;
//! * any invalid input (NaN, an unusable reading, a wrong length, an
//!   implausible force) is a [`StepFault`] that carries the vent set-points,
//!   never a NaN out; the loop resets itself and ramps up again from zero;
//! * [`ForceLoop::tick`] commands zero force and releases every brake once no
//!   sample came for `stale_after_us` (host time), well before the glove's own
//!   watchdog would.

use crate::client::{CURL_HYSTERESIS_RAD, ClientForce, JointOverride};
use crate::controller::{ChannelOutput, ForceChannel};
use crate::error::{ForceError, finite};
use crate::kinematics::{Contact, FingerChain, Pose};
use crate::layout::FingerLayout;
use crate::pam::Pam;
use crate::scene::Scene;
use crate::settings::{ControllerSettings, ForceSettings};
use exoglove_core::JointKind;
use exoglove_core::{Angle, JointModel};
use exoglove_glove::{HandModel, JointReading, ReadingStatus};
use exoglove_protocol::{Actuate, ArrayVec, ChannelMask, MAX_MUSCLE_CHANNELS, Pressure};

/// Why a set of set-points was produced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoopMode {
    /// Rendering the scene.
    Active,
    /// Force feedback was switched off: everything vented.
    Disabled,
    /// No sample for `stale_after_us`: zero force, brakes released.
    Stale,
    /// An input was invalid, or the caller asked to vent: everything vented.
    Vented,
}

/// What the loop asks of one joint.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointForce {
    /// Torque the scene asks this joint to resist (against flexion), N mm.
    pub torque_nmm: f64,
    /// Muscle force for that torque (Eq 5), before limits, N.
    pub target_n: f64,
    /// The controller's output for this channel.
    pub output: ChannelOutput,
    /// The measured force this step, N.
    pub measured_n: f64,
    /// Whether this joint's brake is engaged.
    pub braked: bool,
    /// Whether the application commanded this joint's force or brake this
    /// step (the scene's contribution was ignored, [`crate::client`]).
    pub client: bool,
}

/// Brake and pressure set-points for the glove, with what led to them.
#[derive(Debug, Clone, PartialEq)]
pub struct SetPoints {
    /// Pressure per muscle channel, kPa (channels without a joint stay 0).
    pub pressures_kpa: ArrayVec<f64, MAX_MUSCLE_CHANNELS>,
    /// Brake chambers to engage (bit = muscle channel).
    pub brakes: ChannelMask,
    /// Per joint, in the hand model's order.
    pub joints: Vec<JointForce>,
    /// Why.
    pub mode: LoopMode,
}

impl SetPoints {
    fn vented(channels: usize, joints: usize, mode: LoopMode) -> SetPoints {
        let mut pressures_kpa = ArrayVec::new();
        for _ in 0..channels.min(MAX_MUSCLE_CHANNELS) {
            pressures_kpa.push(0.0);
        }
        SetPoints {
            pressures_kpa,
            brakes: ChannelMask::EMPTY,
            joints: vec![JointForce::default(); joints],
            mode,
        }
    }

    /// Whether every pressure is zero and every brake released.
    pub fn is_vented(&self) -> bool {
        self.brakes.is_empty() && self.pressures_kpa.iter().all(|p| *p <= 0.0)
    }

    /// The protocol's `Actuate` command body for these set-points.
    pub fn to_actuate(&self) -> Result<Actuate, ForceError> {
        let mut pressures = ArrayVec::new();
        for p in &self.pressures_kpa {
            pressures.push(Pressure::from_kpa(*p)?);
        }
        Ok(Actuate {
            brakes: self.brakes,
            pressures,
        })
    }
}

/// An invalid input: what was wrong, and the set-points to send instead
/// (everything vented).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("force loop vented: {error}")]
pub struct StepFault {
    /// What was wrong.
    #[source]
    pub error: ForceError,
    /// Send these (all pressures zero, brakes released).
    pub safe: Box<SetPoints>,
}

#[derive(Debug, Clone)]
struct LoopJoint {
    name: String,
    model: JointModel,
    channel: ForceChannel,
    muscle_channel: usize,
    finger: usize,
    segment: usize,
    theta_prev: Option<f64>,
    rate_rad_s: f64,
    braked: bool,
    curl_braked: bool,
    /// The application commanded this joint last step.
    client: bool,
}

#[derive(Debug, Clone)]
struct LoopFinger {
    finger: FingerChain,
    /// The joint (index into `joints`) of each segment; `None`: rigid at 0.
    joint_of_segment: Vec<Option<usize>>,
    pose: Pose,
    thetas: Vec<Angle>,
    rates: Vec<f64>,
    gaps_mm: Vec<f64>,
    torques_nmm: Vec<f64>,
}

/// The force loop. See the module docs.
#[derive(Debug, Clone)]
pub struct ForceLoop {
    joints: Vec<LoopJoint>,
    fingers: Vec<LoopFinger>,
    scene: Scene,
    controller: ControllerSettings,
    muscle_channels: usize,
    enabled: bool,
    active: bool,
    last_now_us: Option<u64>,
    last_sample_us: Option<u64>,
    last_emit_us: Option<u64>,
    last_brakes: ChannelMask,
    stale_sent_us: Option<u64>,
    contacts: Vec<Contact>,
}

const KINDS: [JointKind; 3] = JointKind::ALL;

impl ForceLoop {
    /// A loop for the joints of `hand` (the calibrated models; the order of
    /// its joints is the order of `step`'s inputs), rendering `scene`, tuned
    /// by `settings`. Each joint's muscle (model and limits) is the one its
    /// [`exoglove_glove::JointSpec::muscle`] describes; `settings` may only
    /// lower its limits. Starts disabled.
    pub fn new(
        hand: &HandModel,
        scene: &Scene,
        settings: &ForceSettings,
    ) -> Result<ForceLoop, ForceError> {
        settings.validate()?;
        scene.validate()?;
        let mut joints = Vec::with_capacity(hand.len());
        let mut fingers: Vec<LoopFinger> = Vec::new();
        let mut finger_names: Vec<String> = Vec::new();
        let mut muscle_channels = 0;
        for (spec, model) in hand.joints() {
            let name = spec.name.to_string();
            if joints
                .iter()
                .any(|j: &LoopJoint| j.muscle_channel == spec.muscle_channel)
            {
                return Err(ForceError::Duplicate {
                    what: "muscle channel",
                    value: spec.muscle_channel.to_string(),
                });
            }
            if spec.muscle_channel >= MAX_MUSCLE_CHANNELS {
                return Err(ForceError::Length {
                    what: "muscle channels",
                    got: spec.muscle_channel + 1,
                    need: MAX_MUSCLE_CHANNELS,
                });
            }
            muscle_channels = muscle_channels.max(spec.muscle_channel + 1);
            // The muscle as the glove description has it; the settings may
            // only lower its limits.
            let m = &spec.muscle;
            let limits = settings.limits_for(&name);
            let channel = ForceChannel::new(
                Pam::from_spec(&name, m)?,
                m.operating_contraction,
                limits.max_force_n(m),
                limits.max_pressure_kpa(m),
                &settings.controller,
            )?;
            let finger = spec.name.finger.as_str();
            let fi = match finger_names.iter().position(|f| f == finger) {
                Some(i) => i,
                None => {
                    finger_names.push(finger.to_owned());
                    fingers.push(LoopFinger {
                        // Placeholder until every joint of the finger is known.
                        finger: FingerChain::new(
                            finger,
                            scene
                                .hand
                                .finger(finger)
                                .ok_or_else(|| ForceError::Unknown {
                                    what: "finger",
                                    name: finger.to_owned(),
                                })?,
                            vec![1.0],
                        )?,
                        joint_of_segment: Vec::new(),
                        pose: Pose::default(),
                        thetas: Vec::new(),
                        rates: Vec::new(),
                        gaps_mm: Vec::new(),
                        torques_nmm: Vec::new(),
                    });
                    fingers.len() - 1
                }
            };
            joints.push(LoopJoint {
                name,
                model: model.clone(),
                channel,
                muscle_channel: spec.muscle_channel,
                finger: fi,
                segment: 0,
                theta_prev: None,
                rate_rad_s: 0.0,
                braked: false,
                curl_braked: false,
                client: false,
            });
        }
        // Build each finger's chain: from its most proximal measured joint to the tip.
        for (fi, lf) in fingers.iter_mut().enumerate() {
            let name = &finger_names[fi];
            let layout: &FingerLayout =
                scene.hand.finger(name).ok_or_else(|| ForceError::Unknown {
                    what: "finger",
                    name: name.clone(),
                })?;
            let of_kind = |kind: JointKind| {
                hand.joints()
                    .position(|(s, _)| s.name.finger.as_str() == name && s.name.kind == kind)
            };
            let first = KINDS
                .iter()
                .position(|k| of_kind(*k).is_some())
                .unwrap_or(0);
            let mut lengths = Vec::new();
            for (seg, kind) in KINDS[first..].iter().enumerate() {
                lengths.push(layout.phalanx_mm[first + seg]);
                let j = of_kind(*kind);
                if let Some(j) = j {
                    joints[j].segment = seg;
                }
                lf.joint_of_segment.push(j);
            }
            let n = lengths.len();
            lf.finger = FingerChain::new(name.clone(), layout, lengths)?;
            lf.thetas = vec![Angle::ZERO; n];
            lf.rates = vec![0.0; n];
            lf.gaps_mm = vec![f64::INFINITY; n];
            lf.torques_nmm = vec![0.0; n];
        }
        Ok(ForceLoop {
            joints,
            fingers,
            scene: scene.clone(),
            controller: settings.controller.clone(),
            muscle_channels,
            enabled: false,
            active: false,
            last_now_us: None,
            last_sample_us: None,
            last_emit_us: None,
            last_brakes: ChannelMask::EMPTY,
            stale_sent_us: None,
            contacts: Vec::new(),
        })
    }

    /// Number of joints (the length `step` expects).
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// True when the hand has no joints.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Number of muscle channels in the set-points.
    pub fn muscle_channels(&self) -> usize {
        self.muscle_channels
    }

    /// Joint names in input order.
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.joints.iter().map(|j| j.name.as_str())
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Replaces the scene's objects (an application moved, added or removed
    /// one); the hand layout stays. Checked like a scene file.
    pub fn set_objects(&mut self, objects: Vec<crate::SceneObject>) -> Result<(), ForceError> {
        let scene = Scene {
            objects,
            hand: self.scene.hand.clone(),
        };
        scene.validate()?;
        self.scene = scene;
        Ok(())
    }

    /// The force limit of each joint (input order), N: the largest set-point
    /// any source can reach.
    pub fn max_force_n(&self) -> impl Iterator<Item = f64> + '_ {
        self.joints.iter().map(|j| j.channel.max_force_n())
    }

    /// The fingers as placed (for drawing the virtual hand).
    pub fn fingers(&self) -> impl Iterator<Item = (&FingerChain, &Pose)> {
        self.fingers.iter().map(|f| (&f.finger, &f.pose))
    }

    /// The contacts of the last step (`finger` indexes [`ForceLoop::fingers`]).
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// Whether force feedback is on.
    pub fn enabled(&self) -> bool {
        self.enabled
    }

    /// Switches force feedback on or off. Switching off (or on, from a state
    /// with outputs) returns the vent set-points, to be sent at once.
    pub fn set_enabled(&mut self, on: bool) -> Option<SetPoints> {
        let was_active = self.active;
        self.enabled = on;
        self.reset();
        was_active.then(|| {
            self.vented(if on {
                LoopMode::Vented
            } else {
                LoopMode::Disabled
            })
        })
    }

    /// Replaces the joint models (after a recalibration). Joints are matched
    /// by name; every joint of the loop must be present.
    pub fn update_models(&mut self, hand: &HandModel) -> Result<(), ForceError> {
        let mut models = Vec::with_capacity(self.joints.len());
        for j in &self.joints {
            let m = hand
                .joints()
                .find(|(_, m)| m.name() == j.name)
                .map(|(_, m)| m.clone())
                .ok_or_else(|| ForceError::Unknown {
                    what: "joint",
                    name: j.name.clone(),
                })?;
            models.push(m);
        }
        for (j, m) in self.joints.iter_mut().zip(models) {
            j.model = m;
        }
        Ok(())
    }

    fn reset(&mut self) {
        for j in &mut self.joints {
            j.channel.reset();
            j.braked = false;
            j.curl_braked = false;
            j.client = false;
            j.theta_prev = None;
            j.rate_rad_s = 0.0;
        }
        self.active = false;
        self.last_sample_us = None;
        self.last_emit_us = None;
        self.last_brakes = ChannelMask::EMPTY;
        self.contacts.clear();
    }

    fn vented(&self, mode: LoopMode) -> SetPoints {
        SetPoints::vented(self.muscle_channels, self.joints.len(), mode)
    }

    /// Vents everything now (a stop, an exit, a `FORCE_SENSOR_FAULT` or
    /// `WATCHDOG_TRIPPED` in a sample): resets the loop and returns the
    /// set-points to send. The loop stays enabled and ramps up from zero on
    /// the next valid step.
    pub fn vent(&mut self) -> SetPoints {
        self.reset();
        self.vented(LoopMode::Vented)
    }

    fn fault(&mut self, error: ForceError) -> StepFault {
        self.reset();
        StepFault {
            error,
            safe: Box::new(self.vented(LoopMode::Vented)),
        }
    }

    /// Call regularly (every loop iteration, with or without a sample) with
    /// the host's monotonic time: once no sample came for `stale_after_us`, it
    /// returns zero-force set-points (and again every `stale_after_us` while
    /// the stream stays stale).
    pub fn tick(&mut self, now_us: u64) -> Option<SetPoints> {
        if !self.enabled {
            return None;
        }
        let last = self.last_now_us?;
        let stale = now_us.saturating_sub(last) > self.controller.stale_after_us;
        if !stale {
            self.stale_sent_us = None;
            return None;
        }
        let due = self.active
            || self
                .stale_sent_us
                .is_none_or(|s| now_us.saturating_sub(s) >= self.controller.stale_after_us);
        if !due {
            return None;
        }
        self.reset();
        self.stale_sent_us = Some(now_us);
        Some(self.vented(LoopMode::Stale))
    }

    /// One step for one glove sample.
    ///
    /// * `now_us`: the host's monotonic clock (staleness, see [`ForceLoop::tick`]);
    /// * `sample_us`: the sample's device time (the dynamics: rates, PI, slew);
    /// * `readings`: one per joint, in the hand model's order (alpha for Eq 5,
    ///   theta for the kinematics);
    /// * `forces_n`: the force sensor of each joint, N, same order.
    ///
    /// Returns `Ok(None)` when disabled or when the command period has not
    /// passed yet, `Ok(Some(set-points))` to send, or a [`StepFault`] whose
    /// `safe` set-points must be sent instead.
    pub fn step(
        &mut self,
        now_us: u64,
        sample_us: u64,
        readings: &[JointReading],
        forces_n: &[f64],
    ) -> Result<Option<SetPoints>, StepFault> {
        self.step_with(now_us, sample_us, readings, forces_n, &[])
    }

    /// [`ForceLoop::step`] with the application's commands: `overrides` is
    /// empty (the scene alone) or one per joint, in input order (see
    /// [`crate::client`] for which source wins). A wrong length or an
    /// invalid target (NaN, negative) is a [`StepFault`] like any invalid
    /// input.
    pub fn step_with(
        &mut self,
        now_us: u64,
        sample_us: u64,
        readings: &[JointReading],
        forces_n: &[f64],
        overrides: &[JointOverride],
    ) -> Result<Option<SetPoints>, StepFault> {
        match self.step_inner(now_us, sample_us, readings, forces_n, overrides) {
            Ok(r) => Ok(r),
            Err(e) => Err(self.fault(e)),
        }
    }

    fn check(&self, readings: &[JointReading], forces_n: &[f64]) -> Result<(), ForceError> {
        let need = self.joints.len();
        if readings.len() != need {
            return Err(ForceError::Length {
                what: "joint readings",
                got: readings.len(),
                need,
            });
        }
        if forces_n.len() != need {
            return Err(ForceError::Length {
                what: "forces",
                got: forces_n.len(),
                need,
            });
        }
        for ((j, r), f) in self.joints.iter().zip(readings).zip(forces_n) {
            match r.status {
                ReadingStatus::Ok => {}
                ReadingStatus::CountsOutOfRange => {
                    return Err(ForceError::BadReading {
                        joint: j.name.clone(),
                        status: "counts out of range",
                    });
                }
                ReadingStatus::OutOfReach => {
                    return Err(ForceError::BadReading {
                        joint: j.name.clone(),
                        status: "out of the linkage's reach",
                    });
                }
            }
            finite(&j.name, "theta", r.theta.rad())?;
            finite(&j.name, "alpha", r.alpha.rad())?;
            finite(&j.name, "force", *f)?;
            if f.abs() > self.controller.sensor_range_n {
                return Err(ForceError::OutOfRange {
                    location: j.name.clone(),
                    quantity: "force",
                    value: *f,
                    min: -self.controller.sensor_range_n,
                    max: self.controller.sensor_range_n,
                });
            }
        }
        Ok(())
    }

    fn step_inner(
        &mut self,
        now_us: u64,
        sample_us: u64,
        readings: &[JointReading],
        forces_n: &[f64],
        overrides: &[JointOverride],
    ) -> Result<Option<SetPoints>, ForceError> {
        self.check(readings, forces_n)?;
        if !overrides.is_empty() && overrides.len() != self.joints.len() {
            return Err(ForceError::Length {
                what: "joint overrides",
                got: overrides.len(),
                need: self.joints.len(),
            });
        }
        // A stale gap or a device clock that went back (a reconnect): start afresh.
        let dt_us = match self.last_sample_us {
            Some(t) if sample_us >= t && sample_us - t <= self.controller.stale_after_us => {
                sample_us - t
            }
            Some(_) => {
                self.reset();
                0
            }
            None => 0,
        };
        self.last_sample_us = Some(sample_us);
        self.last_now_us = Some(now_us);
        self.stale_sent_us = None;
        if !self.enabled {
            return Ok(None);
        }
        let dt_s = dt_us as f64 * 1e-6;
        // Joint rates, low-passed.
        let k = 1.0 - (-core::f64::consts::TAU * self.controller.velocity_cutoff_hz * dt_s).exp();
        for (j, r) in self.joints.iter_mut().zip(readings) {
            let th = r.theta.rad();
            if let Some(prev) = j.theta_prev
                && dt_s > 0.0
            {
                j.rate_rad_s += ((th - prev) / dt_s - j.rate_rad_s) * k;
            }
            j.theta_prev = Some(th);
        }
        // Kinematics, contacts, torques, brakes per finger.
        self.contacts.clear();
        let gap_release = self.controller.brake_release_gap_mm;
        for (fi, lf) in self.fingers.iter_mut().enumerate() {
            for (seg, j) in lf.joint_of_segment.iter().enumerate() {
                let (th, w) = match j {
                    Some(j) => (readings[*j].theta, self.joints[*j].rate_rad_s),
                    None => (Angle::ZERO, 0.0),
                };
                lf.thetas[seg] = th;
                lf.rates[seg] = w;
            }
            lf.finger.pose_into(&lf.thetas, &mut lf.pose);
            let first = self.contacts.len();
            lf.finger.contacts(
                fi,
                &lf.pose,
                &lf.rates,
                &self.scene,
                &mut self.contacts,
                &mut lf.gaps_mm,
            );
            lf.torques_nmm.iter_mut().for_each(|t| *t = 0.0);
            for c in &self.contacts[first..] {
                lf.finger.add_joint_torques_nmm(
                    &lf.pose,
                    c.segment,
                    c.point_mm,
                    c.force_n,
                    &mut lf.torques_nmm,
                );
            }
            for (seg, j) in lf.joint_of_segment.iter().enumerate() {
                let Some(j) = j else { continue };
                let gap = lf.gaps_mm[seg..]
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min);
                let joint = &mut self.joints[*j];
                if !joint.braked && gap < 0.0 {
                    joint.braked = true;
                } else if joint.braked && gap > gap_release {
                    joint.braked = false;
                }
            }
        }
        // Muscle forces (Eq 5) and the controllers.
        let mut sp = self.vented(LoopMode::Active);
        let mut brakes = ChannelMask::EMPTY;
        for (i, j) in self.joints.iter_mut().enumerate() {
            let tau = self.fingers[j.finger].torques_nmm[j.segment];
            // The object pushes the finger open (tau < 0); the muscle resists flexion.
            let scene_nmm = (-tau).max(0.0);
            let ov = overrides.get(i).copied().unwrap_or_default();
            if j.client && !ov.owns_joint() {
                // The application's command ended (its lease, a release):
                // that joint goes to zero force at once, like a vent.
                j.channel.reset();
            }
            j.client = ov.owns_joint();
            let (mut braked, target, resist_nmm) = if ov.owns_joint() {
                let (target, nmm) = match ov.force {
                    None => (0.0, 0.0),
                    Some(ClientForce::Newtons(f)) => (client_value(&j.name, "force", f)?, 0.0),
                    Some(ClientForce::TorqueNmm(t)) => {
                        let t = client_value(&j.name, "torque", t)?;
                        (j.model.force_for_torque_n(readings[i].alpha, t)?, t)
                    }
                };
                let braked = ov.brake.unwrap_or(target > 0.0);
                if !braked {
                    // A released brake passes no force to the finger: no
                    // pressure either (nothing to ramp down).
                    j.channel.reset();
                }
                (braked, if braked { target } else { 0.0 }, nmm)
            } else {
                let target = if j.braked && scene_nmm > 0.0 {
                    j.model.force_for_torque_n(readings[i].alpha, scene_nmm)?
                } else {
                    0.0
                };
                (j.braked, target, scene_nmm)
            };
            match ov.curl_limit {
                Some(limit) => {
                    let th = readings[i].theta.rad();
                    if th >= limit.rad() {
                        j.curl_braked = true;
                    } else if th < limit.rad() - CURL_HYSTERESIS_RAD {
                        j.curl_braked = false;
                    }
                }
                None => j.curl_braked = false,
            }
            braked |= j.curl_braked;
            let out = j.channel.step(target, forces_n[i], dt_s)?;
            if braked {
                brakes = brakes.with(j.muscle_channel)?;
            }
            sp.pressures_kpa[j.muscle_channel] = out.pressure_kpa;
            sp.joints[i] = JointForce {
                torque_nmm: resist_nmm,
                target_n: target,
                output: out,
                measured_n: forces_n[i],
                braked,
                client: ov.owns_joint(),
            };
        }
        sp.brakes = brakes;
        let due = self.last_emit_us.is_none_or(|t| {
            // Half a period of slack absorbs sample-time jitter.
            sample_us.saturating_sub(t) + self.controller.period_us / 2 >= self.controller.period_us
        });
        if !(due || brakes != self.last_brakes) {
            return Ok(None);
        }
        self.last_emit_us = Some(sample_us);
        self.last_brakes = brakes;
        self.active = !sp.is_vented();
        Ok(Some(sp))
    }
}

/// A client's force or torque target must be finite and >= 0.
fn client_value(joint: &str, quantity: &'static str, v: f64) -> Result<f64, ForceError> {
    let v = finite(joint, quantity, v)?;
    if v < 0.0 {
        return Err(ForceError::OutOfRange {
            location: joint.to_owned(),
            quantity,
            value: v,
            min: 0.0,
            max: f64::INFINITY,
        });
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use exoglove_glove::GloveDescription;

    #[test]
    fn disabled_by_default_and_nothing_to_send() {
        let desc = GloveDescription::default_glove();
        let hand = HandModel::nominal(&desc).unwrap();
        let mut lp = ForceLoop::new(&hand, &Scene::default(), &ForceSettings::default()).unwrap();
        assert!(!lp.enabled());
        let readings: Vec<JointReading> = hand
            .joints()
            .map(|(_, m)| {
                let theta = Angle::from_deg(10.0);
                JointReading {
                    alpha: m.alpha(theta).unwrap(),
                    theta,
                    status: ReadingStatus::Ok,
                }
            })
            .collect();
        let forces = vec![0.0; hand.len()];
        assert_eq!(lp.step(0, 0, &readings, &forces).unwrap(), None);
        assert_eq!(lp.tick(1_000_000), None);
        assert!(lp.set_enabled(true).is_none());
        let sp = lp.step(1000, 1000, &readings, &forces).unwrap().unwrap();
        assert!(sp.is_vented(), "empty scene: nothing to render");
        assert_eq!(sp.pressures_kpa.len(), 8);
    }
}
