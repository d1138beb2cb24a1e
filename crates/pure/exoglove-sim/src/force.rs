//! The glove side of force feedback: brakes that stop the finger,
//! the pneumatic muscle's pull, the force reaching the joint, and the force
//! sensor with noise.
//!
//! The mechanism of the paper ("Force feedback dataglove", Fig 2): each
//! joint's tendon runs from the finger through a sheath to a carriage that
//! holds a pneumatic muscle and a brake chamber; a spring returns the carriage
//! when the finger extends. Modelled simply:
//!
//! * **Brake.** While a joint's brake bit is set, its carriage is locked at
//!   the flexion the joint had when the brake engaged (taken at the next
//!   sample after the command, so up to one sample period late). The tendon
//!   can then not pay out: the finger cannot flex past that angle, but it can
//!   still open (the tendon goes slack). Releasing the brake frees it. The
//!   simulated user keeps following the motion script, so a braked finger
//!   rests where it stopped for as long as the script would close it further.
//! * **Muscle.** With the brake released, an inflated muscle only moves its own
//!   carriage against the return spring: no force reaches the finger. With the
//!   brake engaged, the muscle pulls isometrically at the contraction it had
//!   at lock, plus the stretch of a compliant tendon: the Chou-Hannaford force
//!   `F = PAM(P, eps_lock + F / (k_tendon L0))` (solved by bisection; the
//!   force falls with contraction, so the solution is unique).
//! * **Transmission.** Tendon-sheath friction passes a fixed fraction
//!   (`sheath_efficiency`, a capstan factor `exp(-mu phi)`) to the joint.
//! * **Sensor.** The force sensor at the joint reports that force through the
//!   glove description's gain and offset, plus seeded Gaussian noise, rounded
//!   to counts.
//!
//! Each joint's muscle is the one the glove description gives it
//! ([`exoglove_glove::MuscleSpec`], the same the host's model uses), built
//! with an error: by default 0.2 mm wider and with a braid 1 deg steeper than
//! described (6.2 mm and 26 deg for the default 6 mm, 25 deg), and 88 %
//! transmission, so the host's feed-forward is off by about 10 % and the
//! closed loop must remove the difference.

use crate::noise;
use crate::virtual_hand::VirtualHand;
use exoglove_core::{Angle, JointModel};
use exoglove_force::{ForceError, Pam};
use exoglove_glove::{AngleSensor, ForceSensor, GloveDescription, MuscleSpec};
use exoglove_protocol::{ArrayVec, ChannelMask, MAX_FORCE_CHANNELS};

/// Parameters of the simulated force path: how the built glove differs
/// from its description, and its transmission and sensors.
#[derive(Debug, Clone, PartialEq)]
pub struct SimForceParams {
    /// Every built muscle's diameter minus the described one, mm.
    pub diameter_error_mm: f64,
    /// Every built muscle's braid angle minus the described one.
    pub braid_angle_error: Angle,
    /// The contraction ratio at which a brake locks the muscle minus the
    /// described operating contraction.
    pub contraction_error: f64,
    /// Tendon stiffness between carriage and finger, N/mm.
    pub tendon_stiffness_n_per_mm: f64,
    /// Fraction of the muscle force that reaches the joint (sheath friction).
    pub sheath_efficiency: f64,
    /// Standard deviation of the force sensor's noise, N.
    pub force_noise_sd_n: f64,
    /// Standard deviation of the angle sensor's noise on a braked joint.
    pub angle_noise_sd: Angle,
}

impl Default for SimForceParams {
    fn default() -> Self {
        SimForceParams {
            diameter_error_mm: 0.2,
            braid_angle_error: Angle::from_deg(1.0),
            contraction_error: 0.0,
            tendon_stiffness_n_per_mm: 20.0,
            sheath_efficiency: 0.88,
            force_noise_sd_n: 0.05,
            angle_noise_sd: Angle::from_deg(0.1),
        }
    }
}

impl SimForceParams {
    /// The muscle built for the description `spec` of joint `name`, with
    /// this error, and its contraction ratio when the brake locks. An error
    /// if the error leaves no muscle that can pull (diameter <= 0, braid at
    /// or above 54.74 deg).
    pub fn built_muscle(&self, name: &str, spec: &MuscleSpec) -> Result<(Pam, f64), ForceError> {
        let pam = Pam::new(
            name,
            spec.resting_length_mm,
            spec.braid_angle + self.braid_angle_error,
            spec.diameter_mm + self.diameter_error_mm,
        )?;
        Ok((pam, spec.operating_contraction + self.contraction_error))
    }
}

#[derive(Debug, Clone)]
struct ForceJoint {
    name: String,
    muscle_channel: usize,
    force: ForceSensor,
    sensor: AngleSensor,
    /// The muscle as described.
    described: MuscleSpec,
    /// The muscle as built, and its contraction ratio at lock (`None`: no
    /// muscle that can pull, the joint gets no force).
    muscle: Option<(Pam, f64)>,
    /// The joint's true linkage (the hand's hidden geometry).
    model: Option<JointModel>,
    lock: Option<Angle>,
}

/// The glove side of force feedback. See the module docs.
#[derive(Debug, Clone)]
pub struct GloveForce {
    joints: Vec<ForceJoint>,
    params: SimForceParams,
    seed: u64,
    thetas: Vec<Angle>,
}

impl GloveForce {
    /// The force path of the glove `desc` around `hand`, noise seeded by
    /// `seed`. A joint whose muscle `params` cannot build (an error that
    /// takes it past what a muscle can be) gets its muscle as described; see
    /// [`GloveForce::muscle`].
    pub fn new(
        desc: &GloveDescription,
        hand: &VirtualHand,
        params: SimForceParams,
        seed: u64,
    ) -> GloveForce {
        let joints = desc
            .joints
            .iter()
            .map(|spec| {
                let name = spec.name.to_string();
                let muscle = built_or_described(&params, &name, &spec.muscle);
                ForceJoint {
                    muscle_channel: spec.muscle_channel,
                    force: spec.force,
                    sensor: spec.sensor,
                    described: spec.muscle,
                    muscle,
                    model: hand
                        .truth(&name)
                        .and_then(|g| JointModel::new(name.clone(), &g).ok()),
                    name,
                    lock: None,
                }
            })
            .collect();
        GloveForce {
            joints,
            params,
            seed,
            thetas: Vec::new(),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &SimForceParams {
        &self.params
    }

    /// Replaces the parameters and rebuilds every muscle (locks are kept);
    /// an error, changing nothing, if some joint's muscle cannot be built.
    pub fn set_params(&mut self, params: SimForceParams) -> Result<(), ForceError> {
        let built = self
            .joints
            .iter()
            .map(|j| params.built_muscle(&j.name, &j.described))
            .collect::<Result<Vec<_>, _>>()?;
        for (j, muscle) in self.joints.iter_mut().zip(built) {
            j.muscle = Some(muscle);
        }
        self.params = params;
        Ok(())
    }

    /// The built muscle of joint `i` (description order) and its
    /// contraction ratio when the brake locks.
    pub fn muscle(&self, i: usize) -> Option<(&Pam, f64)> {
        self.joints
            .get(i)
            .and_then(|j| j.muscle.as_ref())
            .map(|(m, eps)| (m, *eps))
    }

    /// The flexion joint `i` (description order) is locked at, if its brake holds.
    pub fn locked(&self, i: usize) -> Option<Angle> {
        self.joints.get(i).and_then(|j| j.lock)
    }

    /// Engages and releases locks to match the brake mask at device time `t_us`.
    pub fn sync_brakes(&mut self, brakes: ChannelMask, hand: &VirtualHand, t_us: u64) {
        let mut thetas = core::mem::take(&mut self.thetas);
        self.actual_theta(hand, t_us, &mut thetas);
        for (j, th) in self.joints.iter_mut().zip(&thetas) {
            if !brakes.contains(j.muscle_channel) {
                j.lock = None;
            } else if j.lock.is_none() {
                j.lock = Some(*th);
            }
        }
        self.thetas = thetas;
    }

    /// The true flexion of every joint at `t_us` with the brakes' stops:
    /// the script's, but no further than a lock (description order).
    pub fn actual_theta(&self, hand: &VirtualHand, t_us: u64, out: &mut Vec<Angle>) {
        hand.true_theta(t_us, out);
        for (th, j) in out.iter_mut().zip(&self.joints) {
            if let Some(lock) = j.lock {
                *th = th.min(lock);
            }
        }
    }

    /// Overwrites the counts of every joint its brake stops at `t_us` with
    /// the counts of the locked flexion (true linkage, plus sensor noise).
    pub fn apply_stops(&mut self, hand: &VirtualHand, t_us: u64, counts: &mut [u32]) {
        let mut thetas = core::mem::take(&mut self.thetas);
        hand.true_theta(t_us, &mut thetas);
        let sd = self.params.angle_noise_sd.rad().max(0.0);
        for (j, th) in self.joints.iter().zip(&thetas) {
            let (Some(lock), Some(model)) = (j.lock, &j.model) else {
                continue;
            };
            if th.rad() <= lock.rad() {
                continue;
            }
            let Ok(alpha) = model.alpha(lock) else {
                continue;
            };
            let z = noise::normal(
                self.seed,
                noise::STOP_STREAM,
                hand.clock_us(t_us),
                j.sensor.channel as u64,
            );
            let noisy = alpha + Angle::from_rad(sd * z);
            if let (Ok(c), Some(slot)) = (j.sensor.counts(noisy), counts.get_mut(j.sensor.channel))
            {
                *slot = c;
            }
        }
        self.thetas = thetas;
    }

    /// The isometric pull of joint `i`'s muscle (description order) at gauge
    /// pressure `pressure_kpa` with its brake engaged, N (the tendon's
    /// stretch included); 0 for a joint the glove does not have or without a
    /// muscle that can pull.
    pub fn muscle_force_n(&self, i: usize, pressure_kpa: f64) -> f64 {
        let Some((m, eps_lock)) = self.muscle(i) else {
            return 0.0;
        };
        let k = self.params.tendon_stiffness_n_per_mm.max(1e-9);
        let force_at = |f: f64| {
            let eps = eps_lock + f / (k * m.resting_length_mm());
            if eps >= m.max_contraction() {
                0.0
            } else {
                m.force_n(pressure_kpa.max(0.0), eps).unwrap_or(0.0)
            }
        };
        // g(f) = force_at(f) - f falls from force_at(0) >= 0: bisect its root.
        let (mut lo, mut hi) = (0.0, force_at(0.0));
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if force_at(mid) > mid {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// The true force reaching joint `i`'s linkage, N: zero unless its brake
    /// holds; else the muscle's pull times the sheath efficiency.
    pub fn joint_force_n(&self, i: usize, pressures_kpa: &[f64], brakes: ChannelMask) -> f64 {
        let Some(j) = self.joints.get(i) else {
            return 0.0;
        };
        if !brakes.contains(j.muscle_channel) {
            return 0.0;
        }
        let p = pressures_kpa.get(j.muscle_channel).copied().unwrap_or(0.0);
        self.params.sheath_efficiency * self.muscle_force_n(i, p)
    }

    /// The force sensors' counts at `t_us` for `channels` force channels
    /// (sensor noise, a function of seed, `t_us` and joint, included);
    /// channels without a joint read their zero-force offset. The glove
    /// passes the time on the hand's clock ([`VirtualHand::clock_us`]), as
    /// for the angle sensors' noise.
    pub fn force_counts(
        &self,
        t_us: u64,
        pressures_kpa: &[f64],
        brakes: ChannelMask,
        channels: usize,
        out: &mut ArrayVec<i32, MAX_FORCE_CHANNELS>,
    ) {
        out.clear();
        for _ in 0..channels.min(MAX_FORCE_CHANNELS) {
            out.push(0);
        }
        let sd = self.params.force_noise_sd_n.max(0.0);
        for i in 0..self.joints.len() {
            let f = self.joint_force_n(i, pressures_kpa, brakes);
            let noise = sd * noise::normal(self.seed, noise::FORCE_STREAM, t_us, i as u64);
            let j = &self.joints[i];
            let Some(slot) = out.get_mut(j.force.channel) else {
                continue;
            };
            let c =
                ((f + noise) / j.force.gain_n_per_count).round() + f64::from(j.force.offset_counts);
            // Saturates like an ADC; in range by the clamp.
            #[allow(clippy::cast_possible_truncation)]
            let counts = c.clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32;
            *slot = counts;
        }
    }
}

/// The muscle `params` build for `spec`, or (if they cannot) `spec` itself
/// with its operating contraction; `None` only for a description that was not
/// validated (a hand-made [`MuscleSpec`] no muscle can have).
fn built_or_described(
    params: &SimForceParams,
    name: &str,
    spec: &MuscleSpec,
) -> Option<(Pam, f64)> {
    params.built_muscle(name, spec).ok().or_else(|| {
        Pam::from_spec(name, spec)
            .ok()
            .map(|pam| (pam, spec.operating_contraction))
    })
}
