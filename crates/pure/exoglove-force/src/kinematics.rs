//! Planar finger kinematics, penalty contact with the scene, and
//! Jacobian-transpose joint torques.
//!
//! A finger is a planar serial chain in its flexion plane (see
//! [`crate::layout`]): segment `k` starts at joint `k` and is `lengths_mm[k]`
//! long; its direction is `q_k = theta_0 + ... + theta_k` from the finger's
//! `direction` towards its `palmar` axis. Plane coordinates `(u, v)` are along
//! `direction` and `palmar`.
//!
//! For a force `F` applied at a point `p` of segment `k`, the generalised
//! force on joint `j <= k` is `tau_j = F . dp/dtheta_j` with
//! `dp/dtheta_j = (-(p - o_j)_v, (p - o_j)_u)` in the plane: the Jacobian
//! transpose, in N mm. Out-of-plane components do no virtual work.
//!
//! Contact: each phalanx is a capsule (its bone segment inflated by the
//! finger's radius). Its penetration into an object is `radius - d`, with `d`
//! the smallest signed distance from the bone segment to the object; the
//! penalty force `k depth + c depth_rate` (never pulling) acts along the
//! object's outward normal there. On the distal segment, a contact at its
//! end is the fingertip's.

use crate::error::ForceError;
use crate::layout::FingerLayout;
use crate::scene::Scene;
use crate::vec3::{Vec3, add, dot, lerp, scale, sub};
use exoglove_core::Angle;

/// One finger as a planar chain placed in the hand frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FingerChain {
    name: String,
    base_mm: Vec3,
    e1: Vec3,
    e2: Vec3,
    lengths_mm: Vec<f64>,
    radius_mm: f64,
}

/// The configuration of a finger: joint centres and fingertip in the plane
/// and in the hand frame, and the cumulative segment angles.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Pose {
    /// Joint centres and the fingertip, in the plane `(u, v)`, mm (`n + 1` points).
    pub plane_mm: Vec<[f64; 2]>,
    /// The same points in the hand frame, mm.
    pub points_mm: Vec<Vec3>,
    /// Cumulative angle of each segment, radians.
    pub q_rad: Vec<f64>,
}

/// A contact of one phalanx with one object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Index of the finger in the loop's (or caller's) list.
    pub finger: usize,
    /// Segment (phalanx) index within the finger, 0 = most proximal.
    pub segment: usize,
    /// Index of the object in the scene.
    pub object: usize,
    /// Point on the bone line where the force acts, hand frame, mm.
    pub point_mm: Vec3,
    /// Outward unit normal of the object there.
    pub normal: Vec3,
    /// Penetration of the capsule into the object, mm (> 0).
    pub depth_mm: f64,
    /// Rate of penetration, mm/s (positive: going deeper).
    pub depth_rate_mm_per_s: f64,
    /// Contact force on the finger, N (along `normal`).
    pub force_n: Vec3,
    /// Whether the contact is at the fingertip (the end of the distal segment).
    pub at_tip: bool,
}

impl FingerChain {
    /// A finger `name` with `layout`'s placement, radius, and these segment
    /// lengths (one per joint of the chain, proximal first).
    pub fn new(
        name: impl Into<String>,
        layout: &FingerLayout,
        lengths_mm: Vec<f64>,
    ) -> Result<FingerChain, ForceError> {
        let name = name.into();
        let layout = layout.validated(&name)?;
        if lengths_mm.is_empty() || lengths_mm.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
            return Err(crate::error::invalid(
                format!("finger {name}"),
                "lengths_mm",
                format!("{lengths_mm:?}"),
                "needs at least one segment, every length finite and > 0",
            ));
        }
        Ok(FingerChain {
            name,
            base_mm: layout.base_mm,
            e1: layout.direction,
            e2: layout.palmar,
            lengths_mm,
            radius_mm: layout.radius_mm,
        })
    }

    /// The finger's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of segments (joints).
    pub fn segments(&self) -> usize {
        self.lengths_mm.len()
    }

    /// Segment lengths, mm.
    pub fn lengths_mm(&self) -> &[f64] {
        &self.lengths_mm
    }

    /// Capsule radius, mm.
    pub fn radius_mm(&self) -> f64 {
        self.radius_mm
    }

    /// A plane point in the hand frame.
    #[inline]
    pub fn to_hand(&self, uv: [f64; 2]) -> Vec3 {
        add(
            self.base_mm,
            add(scale(self.e1, uv[0]), scale(self.e2, uv[1])),
        )
    }

    /// A hand-frame vector's components in the plane `(u, v)`.
    #[inline]
    pub fn to_plane(&self, v: Vec3) -> [f64; 2] {
        [dot(v, self.e1), dot(v, self.e2)]
    }

    /// Forward kinematics for one flexion per segment, into `pose`.
    /// The caller guarantees `thetas.len() == segments()` and finite values
    /// (the loop checks them first).
    pub fn pose_into(&self, thetas: &[Angle], pose: &mut Pose) {
        debug_assert_eq!(thetas.len(), self.lengths_mm.len());
        pose.plane_mm.clear();
        pose.points_mm.clear();
        pose.q_rad.clear();
        let mut p = [0.0, 0.0];
        let mut q = 0.0;
        pose.plane_mm.push(p);
        pose.points_mm.push(self.to_hand(p));
        for (l, th) in self.lengths_mm.iter().zip(thetas) {
            q += th.rad();
            p = [p[0] + l * q.cos(), p[1] + l * q.sin()];
            pose.q_rad.push(q);
            pose.plane_mm.push(p);
            pose.points_mm.push(self.to_hand(p));
        }
    }

    /// Forward kinematics (allocating).
    pub fn pose(&self, thetas: &[Angle]) -> Pose {
        let mut p = Pose::default();
        self.pose_into(thetas, &mut p);
        p
    }

    /// The hand-frame point at fraction `s` (0..=1) along segment `k`.
    pub fn point_on(&self, pose: &Pose, k: usize, s: f64) -> Vec3 {
        lerp(pose.points_mm[k], pose.points_mm[k + 1], s)
    }

    /// Adds the generalised forces `J^T F` of force `force_n` (hand frame, N)
    /// applied at hand-frame point `point_mm` of segment `segment` to `out`
    /// (one entry per joint, N mm; joints distal to the segment get nothing).
    pub fn add_joint_torques_nmm(
        &self,
        pose: &Pose,
        segment: usize,
        point_mm: Vec3,
        force_n: Vec3,
        out: &mut [f64],
    ) {
        let p = self.to_plane(sub(point_mm, self.base_mm));
        let f = self.to_plane(force_n);
        for (j, o) in pose.plane_mm.iter().take(segment + 1).enumerate() {
            let r = [p[0] - o[0], p[1] - o[1]];
            out[j] += r[0] * f[1] - r[1] * f[0];
        }
    }

    /// The hand-frame velocity (mm/s) of point `point_mm` of segment `segment`
    /// for joint rates `theta_dot_rad_s`.
    pub fn point_velocity_mm_s(
        &self,
        pose: &Pose,
        segment: usize,
        point_mm: Vec3,
        theta_dot_rad_s: &[f64],
    ) -> Vec3 {
        let p = self.to_plane(sub(point_mm, self.base_mm));
        let mut v = [0.0, 0.0];
        for (o, w) in pose.plane_mm.iter().take(segment + 1).zip(theta_dot_rad_s) {
            let r = [p[0] - o[0], p[1] - o[1]];
            v[0] -= w * r[1];
            v[1] += w * r[0];
        }
        add(scale(self.e1, v[0]), scale(self.e2, v[1]))
    }

    /// Every contact of this finger (index `finger` in the caller's list) with
    /// the scene, appended to `out`; `gaps_mm[k]` gets segment `k`'s smallest
    /// surface gap over all objects (negative: penetrating; `+inf` with no
    /// objects). `theta_dot_rad_s` feeds the damping term (zeros: none).
    pub fn contacts(
        &self,
        finger: usize,
        pose: &Pose,
        theta_dot_rad_s: &[f64],
        scene: &Scene,
        out: &mut Vec<Contact>,
        gaps_mm: &mut [f64],
    ) {
        let last = self.segments() - 1;
        for (k, gap) in gaps_mm.iter_mut().enumerate().take(self.segments()) {
            *gap = f64::INFINITY;
            let (p0, p1) = (pose.points_mm[k], pose.points_mm[k + 1]);
            for (oi, obj) in scene.objects.iter().enumerate() {
                // Cheap rejection against the object's bounding ball.
                let c = obj.shape.center_mm();
                let (_, dc) = crate::scene::Shape::Sphere {
                    center_mm: c,
                    radius_mm: 0.0,
                }
                .nearest_on_segment(p0, p1);
                let lower = dc - obj.shape.bounding_radius_mm() - self.radius_mm;
                if lower > 0.0 {
                    *gap = gap.min(lower);
                    continue;
                }
                let (t, d) = obj.shape.nearest_on_segment(p0, p1);
                let g = d - self.radius_mm;
                *gap = gap.min(g);
                if g >= 0.0 {
                    continue;
                }
                let point = lerp(p0, p1, t);
                let normal = obj.shape.normal(point);
                let v = self.point_velocity_mm_s(pose, k, point, theta_dot_rad_s);
                let depth = -g;
                let rate = -dot(normal, v);
                let mag = (obj.stiffness_n_per_mm * depth + obj.damping_n_s_per_mm * rate).max(0.0);
                out.push(Contact {
                    finger,
                    segment: k,
                    object: oi,
                    point_mm: point,
                    normal,
                    depth_mm: depth,
                    depth_rate_mm_per_s: rate,
                    force_n: scale(normal, mag),
                    at_tip: k == last && t > 1.0 - 1e-9,
                });
            }
        }
    }

    /// The penalty energy `sum k depth^2 / 2` of this finger in the scene,
    /// N mm: the potential whose negative gradient the undamped contact
    /// torques are (a property test checks it by finite differences).
    pub fn penalty_energy_nmm(&self, pose: &Pose, scene: &Scene) -> f64 {
        let mut e = 0.0;
        for k in 0..self.segments() {
            for obj in &scene.objects {
                let (_, d) = obj
                    .shape
                    .nearest_on_segment(pose.points_mm[k], pose.points_mm[k + 1]);
                let depth = self.radius_mm - d;
                if depth > 0.0 {
                    e += 0.5 * obj.stiffness_n_per_mm * depth * depth;
                }
            }
        }
        e
    }

    /// Joint torques (N mm) of all contacts of this finger with the scene,
    /// without damping: `-dE/dtheta` of [`FingerChain::penalty_energy_nmm`].
    pub fn contact_torques_nmm(&self, pose: &Pose, scene: &Scene) -> Vec<f64> {
        let mut contacts = Vec::new();
        let mut gaps = vec![0.0; self.segments()];
        let zeros = vec![0.0; self.segments()];
        self.contacts(0, pose, &zeros, scene, &mut contacts, &mut gaps);
        let mut tau = vec![0.0; self.segments()];
        for c in &contacts {
            self.add_joint_torques_nmm(pose, c.segment, c.point_mm, c.force_n, &mut tau);
        }
        tau
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::HandLayout;
    use crate::scene::{SceneObject, Shape};

    fn index() -> FingerChain {
        let h = HandLayout::default();
        FingerChain::new(
            "index",
            h.finger("index").unwrap(),
            vec![42.96, 24.2, 16.72],
        )
        .unwrap()
    }

    #[test]
    fn extended_and_right_angle_poses() {
        let f = index();
        let p = f.pose(&[Angle::ZERO; 3]);
        assert!((p.points_mm[3][0] - (42.96 + 24.2 + 16.72)).abs() < 1e-12);
        let p = f.pose(&[Angle::RIGHT, Angle::ZERO, Angle::ZERO]);
        // Flexion turns the finger palmar (+y).
        assert!((p.points_mm[3][1] - (42.96 + 24.2 + 16.72)).abs() < 1e-9);
        assert!(p.points_mm[3][0].abs() < 1e-9);
    }

    #[test]
    fn a_palmar_push_at_the_tip_extends_every_joint() {
        let f = index();
        let p = f.pose(&[Angle::ZERO; 3]);
        let mut tau = [0.0; 3];
        // 1 N pushing the extended fingertip dorsally (-y).
        f.add_joint_torques_nmm(&p, 2, p.points_mm[3], [0.0, -1.0, 0.0], &mut tau);
        assert!((tau[0] + 83.88).abs() < 1e-9, "{tau:?}");
        assert!((tau[1] + (24.2 + 16.72)).abs() < 1e-9);
        assert!((tau[2] + 16.72).abs() < 1e-9);
    }

    #[test]
    fn contact_with_a_ball_under_the_finger() {
        let f = index();
        let scene = Scene::new(vec![SceneObject {
            name: "ball".into(),
            shape: Shape::Sphere {
                center_mm: [30.0, 37.0, 0.0],
                radius_mm: 30.0,
            },
            stiffness_n_per_mm: 2.0,
            damping_n_s_per_mm: 0.0,
        }])
        .unwrap();
        let p = f.pose(&[Angle::ZERO; 3]);
        let mut cs = Vec::new();
        let mut gaps = [0.0; 3];
        f.contacts(0, &p, &[0.0; 3], &scene, &mut cs, &mut gaps);
        assert_eq!(cs.len(), 1);
        assert_eq!(cs[0].segment, 0);
        assert!((cs[0].depth_mm - 1.0).abs() < 1e-9);
        assert!((cs[0].force_n[1] + 2.0).abs() < 1e-9, "{:?}", cs[0].force_n);
        assert!((gaps[0] + 1.0).abs() < 1e-9);
        let tau = f.contact_torques_nmm(&p, &scene);
        assert!((tau[0] + 60.0).abs() < 1e-9, "{tau:?}");
        assert!(tau[1].abs() < 1e-12);
    }
}
