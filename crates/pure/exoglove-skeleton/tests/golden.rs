//! One whole 26-joint pose, pinned against an independent computation: the
//! documented conventions written out with nalgebra's rotations, composed
//! joint by joint, from the numbers of the default layout and rest rule.

use exoglove_core::{Angle, HandPhalanges, JointName};
use exoglove_force::HandLayout;
use exoglove_glove::Hand;
use exoglove_skeleton::{RestPose, SkeletonModel, XrJoint};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use std::collections::BTreeMap;

#[derive(Clone)]
struct Expected {
    position_mm: Vector3<f64>,
    rotation: Rotation3<f64>,
    measured: bool,
}

/// The reference glove's joints at a grasp-like pose, degrees.
const ANGLES_DEG: [(&str, f64); 8] = [
    ("thumb.pip", 25.0),
    ("thumb.dip", 35.0),
    ("index.mp", 40.0),
    ("index.pip", 55.0),
    ("index.dip", 20.0),
    ("middle.mp", 15.0),
    ("middle.pip", 70.0),
    ("middle.dip", -5.0),
];

/// name, base (mm), direction, palmar, bone lengths (mm).
type FingerRow = (
    &'static str,
    Vector3<f64>,
    Vector3<f64>,
    Vector3<f64>,
    Vec<f64>,
);

fn independent() -> Vec<Expected> {
    // The layout frame (x distal, y palmar, z radial) in hand space.
    let t = Rotation3::from_matrix_unchecked(Matrix3::new(
        0.0, 0.0, -1.0, //
        0.0, -1.0, 0.0, //
        -1.0, 0.0, 0.0,
    ));
    let wrist = Vector3::new(-68.0, 0.0, -20.0);
    let deg = |n: &str| {
        ANGLES_DEG
            .iter()
            .find(|(m, _)| *m == n)
            .map(|(_, d)| d.to_radians())
    };
    // (name, base, direction, palmar, bones, metacarpal rule) of HandLayout::default.
    let x = Vector3::x();
    let y = Vector3::y();
    let fingers: [FingerRow; 5] = [
        (
            "thumb",
            Vector3::new(-10.0, 40.0, 45.0),
            x,
            -Vector3::z(),
            vec![32.0, 25.0],
        ),
        ("index", Vector3::zeros(), x, y, vec![42.96, 24.2, 16.72]),
        (
            "middle",
            Vector3::new(2.0, 0.0, -20.0),
            x,
            y,
            vec![46.4, 27.6, 18.0],
        ),
        (
            "ring",
            Vector3::new(-2.0, 0.0, -39.0),
            x,
            y,
            vec![43.0, 26.0, 17.5],
        ),
        (
            "little",
            Vector3::new(-10.0, 0.0, -56.0),
            x,
            y,
            vec![34.0, 19.5, 16.0],
        ),
    ];
    let mut out = vec![
        Expected {
            position_mm: Vector3::zeros(),
            rotation: Rotation3::identity(),
            measured: false
        };
        26
    ];
    for (fi, (name, base, dir, palmar, bones)) in fingers.iter().enumerate() {
        let base_h = t * (base - wrist);
        let z0 = -(t * dir);
        let y0 = -(t * palmar);
        let x0 = y0.cross(&z0);
        let r0 = Rotation3::from_basis_unchecked(&[x0, y0, z0]);
        let cmc = if *name == "thumb" {
            base_h - 45.0 * (t * dir)
        } else {
            0.25 * base_h
        };
        let first = if fi == 0 { 2 } else { 1 + 5 * fi };
        out[first] = Expected {
            position_mm: cmc,
            rotation: Rotation3::face_towards(&(cmc - base_h), &y0),
            measured: false,
        };
        let kinds: &[&str] = if fi == 0 {
            &["pip", "dip"]
        } else {
            &["mp", "pip", "dip"]
        };
        let mut p = base_h;
        let mut r = r0;
        let mut measured = true;
        for (k, kind) in kinds.iter().enumerate() {
            let own = deg(&format!("{name}.{kind}"));
            let (theta, m) = match own {
                Some(a) => (a, true),
                None => {
                    let mid = deg(&format!("middle.{kind}"));
                    (mid.expect("the middle finger has every joint here"), false)
                }
            };
            measured &= m;
            r *= Rotation3::from_axis_angle(&Vector3::x_axis(), -theta);
            out[first + 1 + k] = Expected {
                position_mm: p,
                rotation: r,
                measured,
            };
            p += r * Vector3::new(0.0, 0.0, -bones[k]);
        }
        out[first + 1 + kinds.len()] = Expected {
            position_mm: p,
            rotation: r,
            measured,
        };
        if *name == "middle" {
            out[0] = Expected {
                position_mm: (cmc + base_h) / 2.0,
                rotation: Rotation3::identity(),
                measured: false,
            };
        }
    }
    out
}

fn xyzw(r: &Rotation3<f64>) -> [f64; 4] {
    let q = UnitQuaternion::from_rotation_matrix(r);
    let c = q.coords; // [i, j, k, w]
    let s = if c[3] < 0.0 { -1.0 } else { 1.0 };
    [s * c[0], s * c[1], s * c[2], s * c[3]]
}

#[test]
fn a_whole_pose_matches_nalgebra_composed_joint_by_joint() {
    let model = SkeletonModel::new(
        &HandLayout::default(),
        &HandPhalanges::new(),
        &RestPose::default(),
    )
    .unwrap();
    let angles: BTreeMap<JointName, Angle> = ANGLES_DEG
        .iter()
        .map(|(n, d)| (JointName::parse(n).unwrap(), Angle::from_deg(*d)))
        .collect();
    let pose = model.pose(Hand::Right, &angles).unwrap();
    let want = independent();
    for (j, w) in XrJoint::ALL.into_iter().zip(&want) {
        let got = pose.joint(j);
        let p = w.position_mm * 1e-3;
        for i in 0..3 {
            assert!(
                (got.position_m[i] - p[i]).abs() < 1e-12,
                "{j}: {:?} vs {p:?}",
                got.position_m
            );
        }
        let q = xyzw(&w.rotation);
        for i in 0..4 {
            assert!(
                (got.orientation_xyzw[i] - q[i]).abs() < 1e-12,
                "{j}: {:?} vs {q:?}",
                got.orientation_xyzw
            );
        }
        assert_eq!(got.measured, w.measured, "{j}");
    }
    // And a few figures, pinned (metres): the wrist is the origin, the palm
    // halfway along the middle metacarpal, the index tip of this grasp.
    let tip = pose.joint(XrJoint::IndexTip).position_m;
    let palm = pose.joint(XrJoint::Palm).position_m;
    assert!(
        (palm[0] - 0.0).abs() < 1e-12 && (palm[2] + 0.04375).abs() < 1e-12,
        "{palm:?}"
    );
    let pinned = PINNED_INDEX_TIP_M;
    for i in 0..3 {
        assert!((tip[i] - pinned[i]).abs() < 1e-9, "{tip:?} vs {pinned:?}");
    }
    // The left hand of the same pose.
    let left = model.pose(Hand::Left, &angles).unwrap();
    let lt = left.joint(XrJoint::IndexTip).position_m;
    assert!((lt[0] - (-pinned[0])).abs() < 1e-9 && (lt[1] - pinned[1]).abs() < 1e-9);
}

/// By hand: the index MP joint is at (-20, 0, -68) mm from the wrist; the
/// bones 42.96, 24.2, 16.72 mm point at 40, 95 and 115 deg of cumulative
/// flexion from forward (-Z) towards the palm (-Y): y = -(42.96 sin 40 +
/// 24.2 sin 95 + 16.72 sin 115) = -66.876 mm, z = -68 - (42.96 cos 40 +
/// 24.2 cos 95 + 16.72 cos 115) = -91.734 mm.
const PINNED_INDEX_TIP_M: [f64; 3] = [-0.02, -0.066_875_533_605, -0.091_733_922_966];
