//! Identities of the skeleton, over random angles and phalanx lengths.

use exoglove_core::{Angle, Finger, HandPhalanges, JointKind, JointName, PhalanxLengths};
use exoglove_force::HandLayout;
use exoglove_glove::Hand;
use exoglove_skeleton::{RestPose, SkeletonModel, XrJoint, rotate};
use proptest::prelude::*;
use std::collections::BTreeMap;

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}
fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = norm(a);
    [a[0] / n, a[1] / n, a[2] / n]
}

/// Every glove joint of every finger (the thumb's PIP and DIP only).
fn all_joints() -> Vec<JointName> {
    let mut v = Vec::new();
    for f in Finger::ALL {
        for k in JointKind::ALL {
            if !(f == Finger::Thumb && k == JointKind::Mp) {
                v.push(JointName::new(f, k));
            }
        }
    }
    v
}

fn angles_strategy() -> impl Strategy<Value = BTreeMap<JointName, Angle>> {
    prop::collection::vec(-0.4..1.9f64, 14).prop_map(|v| {
        all_joints()
            .into_iter()
            .zip(v)
            .map(|(j, a)| (j, Angle::from_rad(a)))
            .collect()
    })
}

fn phalanges_strategy() -> impl Strategy<Value = HandPhalanges> {
    prop::collection::vec(8.0..60.0f64, 15).prop_map(|v| {
        Finger::ALL
            .into_iter()
            .zip(v.chunks(3))
            .map(|(f, c)| {
                let mp_mm = (f != Finger::Thumb).then_some(c[0]);
                (
                    f,
                    PhalanxLengths {
                        mp_mm,
                        pip_mm: c[1],
                        dip_mm: c[2],
                    },
                )
            })
            .collect()
    })
}

fn model(ph: &HandPhalanges) -> SkeletonModel {
    SkeletonModel::new(&HandLayout::default(), ph, &RestPose::default()).unwrap()
}

/// The flexing joints of a finger followed by its tip.
fn flexing(f: Finger) -> &'static [XrJoint] {
    &XrJoint::of_finger(f)[1..]
}

proptest! {
    #[test]
    fn every_bone_is_as_long_as_its_phalanx(angles in angles_strategy(), ph in phalanges_strategy(), left in any::<bool>()) {
        let m = model(&ph);
        let hand = if left { Hand::Left } else { Hand::Right };
        let pose = m.pose(hand, &angles).unwrap();
        for f in Finger::ALL {
            let js = flexing(f);
            let want = m.bone_lengths_mm(f);
            prop_assert_eq!(want.len(), js.len() - 1);
            let l = &ph[&f];
            let expected: Vec<f64> = if f == Finger::Thumb {
                vec![l.pip_mm, l.dip_mm]
            } else {
                vec![l.mp_mm.unwrap(), l.pip_mm, l.dip_mm]
            };
            for (k, w) in expected.iter().enumerate() {
                let got = norm(sub(pose.joint(js[k + 1]).position_m, pose.joint(js[k]).position_m));
                prop_assert!((got - w * 1e-3).abs() < 1e-12, "{f} bone {k}: {got} m vs {w} mm");
                prop_assert!((want[k] - w).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn the_index_tip_is_the_force_chains_planar_kinematics(angles in angles_strategy(), ph in phalanges_strategy()) {
        let m = model(&ph);
        let layout = HandLayout::default();
        for f in [Finger::Index, Finger::Middle, Finger::Thumb] {
            let lengths = m.bone_lengths_mm(f).to_vec();
            let chain = exoglove_force::FingerChain::new(f.as_str(), layout.finger(f.as_str()).unwrap(), lengths).unwrap();
            let kinds: &[JointKind] = if f == Finger::Thumb { &[JointKind::Pip, JointKind::Dip] } else { &JointKind::ALL };
            let thetas: Vec<Angle> = kinds.iter().map(|k| angles[&JointName::new(f, *k)]).collect();
            let fk = chain.pose(&thetas);
            let pose = m.pose(Hand::Right, &angles).unwrap();
            for (k, j) in flexing(f).iter().enumerate() {
                let want = m.layout_to_hand_m(Hand::Right, fk.points_mm[k]);
                let got = pose.joint(*j).position_m;
                prop_assert!(norm(sub(got, want)) < 1e-9, "{j}: {got:?} vs {want:?}");
            }
            // The left hand: the same point, mirrored by the layout map.
            let left = m.pose(Hand::Left, &angles).unwrap();
            let tip = *flexing(f).last().unwrap();
            let want = m.layout_to_hand_m(Hand::Left, *fk.points_mm.last().unwrap());
            prop_assert!(norm(sub(left.joint(tip).position_m, want)) < 1e-9);
        }
    }

    #[test]
    fn orientations_are_unit_and_follow_the_bones(angles in angles_strategy(), ph in phalanges_strategy(), left in any::<bool>()) {
        let m = model(&ph);
        let hand = if left { Hand::Left } else { Hand::Right };
        let pose = m.pose(hand, &angles).unwrap();
        for j in XrJoint::ALL {
            let q = pose.joint(j).orientation_xyzw;
            let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
            prop_assert!((n - 1.0).abs() < 1e-12, "{j}: |q| = {n}");
            prop_assert!(q[3] >= 0.0);
        }
        for f in Finger::ALL {
            let js = XrJoint::of_finger(f);
            for k in 0..js.len() {
                // -Z along the bone that starts at the joint (the tip: the distal bone).
                let (a, b) = if k + 1 < js.len() { (js[k], js[k + 1]) } else { (js[k - 1], js[k]) };
                let bone = unit(sub(pose.joint(b).position_m, pose.joint(a).position_m));
                let q = pose.joint(js[k]).orientation_xyzw;
                let fwd = rotate(q, [0.0, 0.0, -1.0]);
                prop_assert!(norm(sub(fwd, bone)) < 1e-9, "{}: -Z {fwd:?} vs bone {bone:?}", js[k]);
                // +Y out of the back: away from the palm side the finger flexes to.
                let up = rotate(q, [0.0, 1.0, 0.0]);
                prop_assert!(up.iter().zip(bone).map(|(u, b)| u * b).sum::<f64>().abs() < 1e-9);
            }
        }
    }

    #[test]
    fn left_is_the_right_hand_mirrored(angles in angles_strategy(), ph in phalanges_strategy()) {
        let m = model(&ph);
        let right = m.pose(Hand::Right, &angles).unwrap();
        let left = m.pose(Hand::Left, &angles).unwrap();
        prop_assert_eq!(&left, &right.mirrored());
        prop_assert_eq!(left.handedness, Hand::Left);
        prop_assert_eq!(&left.mirrored(), &right);
        for j in XrJoint::ALL {
            let (l, r) = (left.joint(j), right.joint(j));
            prop_assert_eq!(l.position_m[0].to_bits(), (-r.position_m[0]).to_bits());
            prop_assert_eq!(l.measured, r.measured);
            // Mirroring a frame: X keeps its sign, Y and Z reflect.
            let rx = rotate(r.orientation_xyzw, [1.0, 0.0, 0.0]);
            let lx = rotate(l.orientation_xyzw, [1.0, 0.0, 0.0]);
            let ry = rotate(r.orientation_xyzw, [0.0, 1.0, 0.0]);
            let ly = rotate(l.orientation_xyzw, [0.0, 1.0, 0.0]);
            prop_assert!(norm(sub(lx, [rx[0], -rx[1], -rx[2]])) < 1e-12, "{j}");
            prop_assert!(norm(sub(ly, [-ry[0], ry[1], ry[2]])) < 1e-12, "{j}");
        }
    }
}

#[test]
fn zero_flexion_gives_straight_fingers_along_the_spec_axes() {
    let m = model(&HandPhalanges::new());
    let zero: BTreeMap<JointName, Angle> =
        all_joints().into_iter().map(|j| (j, Angle::ZERO)).collect();
    for hand in [Hand::Right, Hand::Left] {
        let pose = m.pose(hand, &zero).unwrap();
        for f in Finger::ALL {
            let js = flexing(f);
            let q0 = pose.joint(js[0]).orientation_xyzw;
            let fwd = rotate(q0, [0.0, 0.0, -1.0]);
            for w in js.windows(2) {
                let d = unit(sub(
                    pose.joint(w[1]).position_m,
                    pose.joint(w[0]).position_m,
                ));
                assert!(norm(sub(d, fwd)) < 1e-12, "{hand:?} {f}: {d:?} vs {fwd:?}");
                let q = pose.joint(w[1]).orientation_xyzw;
                assert!(
                    q.iter().zip(q0).all(|(a, b)| (a - b).abs() < 1e-12),
                    "{f}: {q:?} vs {q0:?}"
                );
            }
            if f != Finger::Thumb {
                // The layout's fingers point forward, nails up: the identity.
                assert!(norm(sub(fwd, [0.0, 0.0, -1.0])) < 1e-12, "{f}: {fwd:?}");
                assert!(
                    q0.iter()
                        .zip([0.0, 0.0, 0.0, 1.0])
                        .all(|(a, b)| (a - b).abs() < 1e-12),
                    "{f}: {q0:?}"
                );
            }
        }
        // The thumb is on the thumb side: -X for the right hand, +X for the left.
        let thumb_x = pose.joint(XrJoint::ThumbTip).position_m[0];
        let little_x = pose.joint(XrJoint::LittleTip).position_m[0];
        match hand {
            Hand::Right => assert!(thumb_x < little_x),
            Hand::Left => assert!(thumb_x > little_x),
        }
        // Fingertips forward of the wrist, the palm between.
        assert!(
            pose.joint(XrJoint::MiddleTip).position_m[2] < pose.joint(XrJoint::Palm).position_m[2]
        );
        assert!(pose.joint(XrJoint::Palm).position_m[2] < 0.0);
        assert!(norm(pose.joint(XrJoint::Wrist).position_m) < 1e-15);
    }
}

#[test]
fn flexion_turns_the_finger_towards_the_palm() {
    let m = model(&HandPhalanges::new());
    let angles = BTreeMap::from([(JointName::parse("index.mp").unwrap(), Angle::RIGHT)]);
    let p = m.pose(Hand::Right, &angles).unwrap();
    let d = sub(
        p.joint(XrJoint::IndexIntermediate).position_m,
        p.joint(XrJoint::IndexProximal).position_m,
    );
    assert!(d[1] < -0.04 && d[2].abs() < 1e-12, "{d:?}");
}

#[test]
fn unmeasured_joints_follow_the_rule_and_say_so() {
    let m = model(&HandPhalanges::new());
    let j = |s: &str| JointName::parse(s).unwrap();
    // The reference glove's joints: thumb PIP/DIP, index and middle MP/PIP/DIP.
    let angles: BTreeMap<JointName, Angle> = [
        ("thumb.pip", 0.2),
        ("thumb.dip", 0.3),
        ("index.mp", 0.4),
        ("index.pip", 0.5),
        ("index.dip", 0.6),
        ("middle.mp", 0.7),
        ("middle.pip", 0.8),
        ("middle.dip", 0.9),
    ]
    .into_iter()
    .map(|(n, a)| (j(n), Angle::from_rad(a)))
    .collect();
    let p = m.pose(Hand::Right, &angles).unwrap();
    let measured: Vec<&str> = XrJoint::ALL
        .into_iter()
        .filter(|x| p.joint(*x).measured)
        .map(XrJoint::as_str)
        .collect();
    assert_eq!(
        measured,
        [
            "thumb_proximal",
            "thumb_distal",
            "thumb_tip",
            "index_proximal",
            "index_intermediate",
            "index_distal",
            "index_tip",
            "middle_proximal",
            "middle_intermediate",
            "middle_distal",
            "middle_tip",
        ]
    );
    // Ring and little copy the middle finger's angles: same joint orientations.
    for (r, mid) in [
        (XrJoint::RingDistal, XrJoint::MiddleDistal),
        (XrJoint::LittleIntermediate, XrJoint::MiddleIntermediate),
    ] {
        let (a, b) = (p.joint(r).orientation_xyzw, p.joint(mid).orientation_xyzw);
        assert!(
            a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12),
            "{r}: {a:?} vs {b:?}"
        );
    }
    // A missing DIP angle is Eq 16 of the PIP's.
    let only_pip = BTreeMap::from([
        (j("index.mp"), Angle::ZERO),
        (j("index.pip"), Angle::from_deg(90.0)),
    ]);
    let p = m.pose(Hand::Right, &only_pip).unwrap();
    let d = rotate(
        p.joint(XrJoint::IndexDistal).orientation_xyzw,
        [0.0, 0.0, -1.0],
    );
    let i = rotate(
        p.joint(XrJoint::IndexIntermediate).orientation_xyzw,
        [0.0, 0.0, -1.0],
    );
    let between = (d.iter().zip(i).map(|(a, b)| a * b).sum::<f64>())
        .acos()
        .to_degrees();
    assert!((between - 53.13).abs() < 0.01, "{between}");
    assert!(
        p.joint(XrJoint::IndexIntermediate).measured && !p.joint(XrJoint::IndexDistal).measured
    );
}

#[test]
fn invalid_input_is_an_error_naming_it() {
    let m = model(&HandPhalanges::new());
    let angles = BTreeMap::from([(
        JointName::parse("ring.pip").unwrap(),
        Angle::from_rad(f64::NAN),
    )]);
    let e = m.pose(Hand::Right, &angles).unwrap_err();
    assert!(e.to_string().contains("ring.pip"), "{e}");
    let mut ph = HandPhalanges::new();
    ph.insert(
        Finger::Index,
        PhalanxLengths {
            mp_mm: Some(40.0),
            pip_mm: -1.0,
            dip_mm: 10.0,
        },
    );
    let e = SkeletonModel::new(&HandLayout::default(), &ph, &RestPose::default()).unwrap_err();
    assert!(e.to_string().contains("index bone 1"), "{e}");
    let rest = RestPose {
        carpal_fraction: 1.5,
        ..RestPose::default()
    };
    let e = SkeletonModel::new(&HandLayout::default(), &HandPhalanges::new(), &rest).unwrap_err();
    assert!(e.to_string().contains("carpal_fraction"), "{e}");
    let layout = HandLayout::new([(
        "index".to_owned(),
        HandLayout::default().finger("index").unwrap().clone(),
    )])
    .unwrap();
    let e = SkeletonModel::new(&layout, &HandPhalanges::new(), &RestPose::default()).unwrap_err();
    assert!(e.to_string().contains("no finger thumb"), "{e}");
}
