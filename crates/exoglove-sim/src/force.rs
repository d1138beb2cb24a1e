//! The glove side of force feedback (issue 6): brakes that stop the finger,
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
//! The defaults make the "true" muscle differ from the host's nominal model
//! (a 6.2 mm, 26 deg muscle instead of 6 mm, 25 deg; 88 % transmission), so
//! the host's feed-forward is off by about 10 % and the closed loop must
//! remove the difference.

use crate::hand::VirtualHand;
use exoglove_core::{Angle, JointModel};
use exoglove_force::Pam;
use exoglove_glove::{AngleSensor, ForceSensor, GloveDescription};
use exoglove_protocol::{ArrayVec, ChannelMask, MAX_FORCE_CHANNELS};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Parameters of the simulated force path.
#[derive(Debug, Clone, PartialEq)]
pub struct SimForceParams {
    /// The true muscle (every joint's).
    pub muscle: Pam,
    /// The muscle's contraction ratio when its brake locks.
    pub contraction_at_lock: f64,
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
        #[allow(clippy::expect_used, reason = "constant, valid parameters")]
        let muscle = Pam::new("sim muscle", 120.0, Angle::from_deg(26.0), 6.2)
            .expect("valid muscle parameters");
        SimForceParams {
            muscle,
            contraction_at_lock: 0.05,
            tendon_stiffness_n_per_mm: 20.0,
            sheath_efficiency: 0.88,
            force_noise_sd_n: 0.05,
            angle_noise_sd: Angle::from_deg(0.1),
        }
    }
}

#[derive(Debug, Clone)]
struct ForceJoint {
    muscle_channel: usize,
    force: ForceSensor,
    sensor: AngleSensor,
    /// The joint's true linkage (the hand's hidden geometry).
    model: Option<JointModel>,
    lock: Option<Angle>,
}

/// The glove side of force feedback. See the module docs.
#[derive(Debug, Clone)]
pub struct GloveForce {
    joints: Vec<ForceJoint>,
    params: SimForceParams,
    rng: ChaCha8Rng,
    thetas: Vec<Angle>,
}

impl GloveForce {
    /// The force path of the glove `desc` around `hand`, noise seeded by `seed`.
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
                ForceJoint {
                    muscle_channel: spec.muscle_channel,
                    force: spec.force,
                    sensor: spec.sensor,
                    model: hand
                        .truth(&name)
                        .and_then(|g| JointModel::new(name, &g).ok()),
                    lock: None,
                }
            })
            .collect();
        GloveForce {
            joints,
            params,
            rng: ChaCha8Rng::seed_from_u64(seed),
            thetas: Vec::new(),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &SimForceParams {
        &self.params
    }

    /// Replaces the parameters (locks are kept).
    pub fn set_params(&mut self, params: SimForceParams) {
        self.params = params;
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
        let normal = Normal::new(0.0, self.params.angle_noise_sd.rad().max(0.0)).ok();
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
            let noisy = alpha + Angle::from_rad(normal.map_or(0.0, |n| n.sample(&mut self.rng)));
            if let (Ok(c), Some(slot)) = (j.sensor.counts(noisy), counts.get_mut(j.sensor.channel))
            {
                *slot = c;
            }
        }
        self.thetas = thetas;
    }

    /// The muscle's isometric pull at gauge pressure `pressure_kpa` with its
    /// brake engaged, N (the tendon's stretch included).
    pub fn muscle_force_n(&self, pressure_kpa: f64) -> f64 {
        let p = &self.params;
        let m = &p.muscle;
        let force_at = |f: f64| {
            let eps = p.contraction_at_lock
                + f / (p.tendon_stiffness_n_per_mm.max(1e-9) * m.resting_length_mm());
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
        self.params.sheath_efficiency * self.muscle_force_n(p)
    }

    /// The force sensors' counts for `channels` force channels (sensor noise
    /// included); channels without a joint read their zero-force offset.
    pub fn force_counts(
        &mut self,
        pressures_kpa: &[f64],
        brakes: ChannelMask,
        channels: usize,
        out: &mut ArrayVec<i32, MAX_FORCE_CHANNELS>,
    ) {
        out.clear();
        for _ in 0..channels.min(MAX_FORCE_CHANNELS) {
            out.push(0);
        }
        let normal = Normal::new(0.0, self.params.force_noise_sd_n.max(0.0)).ok();
        for i in 0..self.joints.len() {
            let f = self.joint_force_n(i, pressures_kpa, brakes);
            let noise = normal.map_or(0.0, |n| n.sample(&mut self.rng));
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
