//! The application's per-joint commands (`ForceLoop::step_with`): the one
//! precedence rule, and the same limits, slew and headroom as the scene.
#![allow(
    clippy::float_cmp,
    reason = "a vented or reset set-point is exactly 0.0"
)]

use exoglove_core::Angle;
use exoglove_force::{
    ClientForce, ForceLoop, ForceSettings, JointOverride, SPHERE_SCENE_TOML, Scene,
};
use exoglove_glove::{GloveDescription, HandModel, JointReading, ReadingStatus};
use proptest::prelude::*;

fn setup() -> (HandModel, ForceLoop, usize) {
    let desc = GloveDescription::default_glove();
    let hand = HandModel::nominal(&desc).unwrap();
    let scene = Scene::from_toml_str(SPHERE_SCENE_TOML).unwrap();
    let mut lp = ForceLoop::new(&hand, &scene, &ForceSettings::default()).unwrap();
    lp.set_enabled(true);
    let pip = hand.joint_names().position(|n| n == "index.pip").unwrap();
    (hand, lp, pip)
}

fn readings(hand: &HandModel, deg: f64) -> Vec<JointReading> {
    hand.joints()
        .map(|(_, m)| {
            let theta = Angle::from_deg(deg);
            JointReading {
                alpha: m.alpha(theta).unwrap(),
                theta,
                status: ReadingStatus::Ok,
            }
        })
        .collect()
}

fn with(n: usize, i: usize, ov: JointOverride) -> Vec<JointOverride> {
    let mut v = vec![JointOverride::default(); n];
    v[i] = ov;
    v
}

#[test]
fn a_client_force_brakes_the_joint_slews_and_ends_at_once() {
    let (hand, mut lp, pip) = setup();
    // Fingers open (10 deg): the ball touches nothing.
    let r = readings(&hand, 10.0);
    let f = vec![0.0; hand.len()];
    let ov = with(
        hand.len(),
        pip,
        JointOverride {
            force: Some(ClientForce::Newtons(3.0)),
            ..JointOverride::default()
        },
    );
    let mut last = None;
    for k in 1..=100u64 {
        if let Some(sp) = lp.step_with(k * 1000, k * 1000, &r, &f, &ov).unwrap() {
            last = Some(sp);
        }
    }
    let sp = last.unwrap();
    let j = &sp.joints[pip];
    assert!(j.braked && j.client);
    assert!((j.output.setpoint_n - 3.0).abs() < 1e-9, "{j:?}");
    // Slew: after 1 step the set-point is at most 150 N/s * 1 ms.
    let (hand2, mut lp2, _) = setup();
    lp2.step_with(1000, 1000, &r, &f, &ov).unwrap();
    let sp2 = lp2.step_with(2000, 2000, &r, &f, &ov).unwrap().unwrap();
    assert!(sp2.joints[pip].output.setpoint_n <= 0.150 + 1e-12);
    let _ = hand2;
    // The lease ends: zero at once, brake released.
    let sp = lp
        .step_with(101_000, 101_000, &r, &f, &[])
        .unwrap()
        .unwrap();
    assert_eq!(sp.joints[pip].output.setpoint_n, 0.0);
    assert!(!sp.joints[pip].braked);
    assert!(sp.is_vented());
}

#[test]
fn the_client_wins_on_its_joint_and_the_scene_keeps_the_others() {
    let (hand, mut lp, pip) = setup();
    // 40 deg: index and middle press into the ball.
    let r = readings(&hand, 40.0);
    let f = vec![0.0; hand.len()];
    let mut sp = None;
    for k in 1..=50u64 {
        sp = lp.step(k * 1000, k * 1000, &r, &f).unwrap().or(sp);
    }
    let scene_only = sp.unwrap();
    assert!(scene_only.joints[pip].braked, "the scene brakes index.pip");
    let mid = hand.joint_names().position(|n| n == "middle.pip").unwrap();
    // Brake release by the client: index.pip is released, middle.pip still the scene's.
    let ov = with(
        hand.len(),
        pip,
        JointOverride {
            brake: Some(false),
            ..JointOverride::default()
        },
    );
    let sp = lp.step_with(51_000, 51_000, &r, &f, &ov).unwrap().unwrap();
    assert!(!sp.joints[pip].braked && sp.joints[pip].client);
    assert_eq!(sp.joints[pip].output.setpoint_n, 0.0);
    assert!(sp.joints[mid].braked && !sp.joints[mid].client);
    assert_eq!(sp.joints[mid].braked, scene_only.joints[mid].braked);
}

#[test]
fn a_curl_limit_brakes_at_the_limit_only() {
    let (hand, mut lp, pip) = setup();
    let f = vec![0.0; hand.len()];
    let ov = with(
        hand.len(),
        pip,
        JointOverride {
            curl_limit: Some(Angle::from_deg(20.0)),
            ..JointOverride::default()
        },
    );
    let sp = lp
        .step_with(1000, 1000, &readings(&hand, 10.0), &f, &ov)
        .unwrap()
        .unwrap();
    assert!(!sp.joints[pip].braked);
    let sp = lp
        .step_with(2000, 2000, &readings(&hand, 20.5), &f, &ov)
        .unwrap()
        .unwrap();
    assert!(sp.joints[pip].braked);
    assert!(
        !sp.joints[pip].client,
        "a curl limit is a constraint, not a force"
    );
}

#[test]
fn bad_overrides_vent() {
    let (hand, mut lp, pip) = setup();
    let r = readings(&hand, 10.0);
    let f = vec![0.0; hand.len()];
    for bad in [f64::NAN, -1.0, f64::INFINITY] {
        let ov = with(
            hand.len(),
            pip,
            JointOverride {
                force: Some(ClientForce::Newtons(bad)),
                ..JointOverride::default()
            },
        );
        let e = lp.step_with(1000, 1000, &r, &f, &ov).unwrap_err();
        assert!(e.safe.is_vented());
    }
    let e = lp
        .step_with(1000, 1000, &r, &f, &[JointOverride::default()])
        .unwrap_err();
    assert!(e.safe.is_vented(), "wrong length");
}

proptest! {
    /// Whatever a client asks (any force, torque, brake, at any flexion),
    /// no set-point passes the channel's force limit, no pressure its
    /// pressure limit, and no set-point moves faster than the slew limit.
    #[test]
    fn no_client_command_passes_the_limits(
        forces in proptest::collection::vec(0.0f64..1e7, 1..40),
        torque in proptest::bool::ANY,
        deg in 0.0f64..80.0,
    ) {
        let (hand, mut lp, pip) = setup();
        let limits: Vec<f64> = lp.max_force_n().collect();
        let desc = GloveDescription::default_glove();
        let r = readings(&hand, deg);
        let f = vec![0.0; hand.len()];
        let mut prev = 0.0;
        for (k, x) in forces.iter().enumerate() {
            let force = if torque { ClientForce::TorqueNmm(*x) } else { ClientForce::Newtons(*x) };
            let ov = vec![JointOverride { force: Some(force), ..JointOverride::default() }; hand.len()];
            let t = (k as u64 + 1) * 1000;
            if let Ok(Some(sp)) = lp.step_with(t, t, &r, &f, &ov) {
                for ((spec, _), (j, lim)) in hand.joints().zip(sp.joints.iter().zip(&limits)) {
                    prop_assert!(j.output.setpoint_n <= *lim + 1e-9);
                    prop_assert!(sp.pressures_kpa[spec.muscle_channel] <= spec.muscle.max_pressure_kpa + 1e-9);
                }
                let s = sp.joints[pip].output.setpoint_n;
                prop_assert!((s - prev).abs() <= 0.150 + 1e-9);
                prev = s;
            }
        }
        let _ = desc;
    }
}
