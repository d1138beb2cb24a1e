//! Property tests of the force chain: virtual work, Eq 5, the muscle model,
//! and the limits of the controller and the loop under any input.

use exoglove_core::{Angle, Geometry, JointModel};
use exoglove_force::{
    ControllerSettings, FingerChain, FingerLayout, ForceChannel, ForceLoop, ForceSettings, Pam,
    SPHERE_SCENE_TOML, Scene, SceneObject, Shape,
};
use exoglove_glove::{GloveDescription, HandModel, JointReading, ReadingStatus};
use proptest::prelude::*;

fn layout() -> impl Strategy<Value = FingerLayout> {
    (
        prop::array::uniform3(-30.0..30.0f64),
        prop::array::uniform3(-1.0..1.0f64),
        prop::array::uniform3(-1.0..1.0f64),
        prop::array::uniform3(10.0..50.0f64),
        4.0..10.0f64,
    )
        .prop_filter_map("degenerate plane", |(base, d, p, len, r)| {
            let f = FingerLayout {
                base_mm: base,
                direction: d,
                palmar: p,
                phalanx_mm: len,
                radius_mm: r,
            };
            let ok = f.validated("f").ok()?;
            // Keep planes well conditioned for finite differences.
            let n = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            (n(d) > 0.2 && n(p) > 0.2).then_some(ok)
        })
}

fn thetas(n: usize) -> impl Strategy<Value = Vec<Angle>> {
    prop::collection::vec((-0.3..1.6f64).prop_map(Angle::from_rad), n)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// J^T F equals the finite-difference derivative of the virtual work
    /// F . p(theta) of a fixed force at a fixed point of the chain.
    #[test]
    fn jacobian_transpose_is_the_derivative_of_virtual_work(
        l in layout(), th in thetas(3), seg in 0usize..3, s in 0.0..1.0f64,
        force in prop::array::uniform3(-5.0..5.0f64),
    ) {
        let f = FingerChain::new("f", &l, l.phalanx_mm.to_vec()).unwrap();
        let pose = f.pose(&th);
        let p = f.point_on(&pose, seg, s);
        let mut tau = [0.0; 3];
        f.add_joint_torques_nmm(&pose, seg, p, force, &mut tau);
        let work = |t: &[Angle]| {
            let q = f.pose(t);
            let x = f.point_on(&q, seg, s);
            force[0] * x[0] + force[1] * x[1] + force[2] * x[2]
        };
        let h = 1e-6;
        for j in 0..3 {
            let mut up = th.clone();
            let mut dn = th.clone();
            up[j] += Angle::from_rad(h);
            dn[j] -= Angle::from_rad(h);
            let fd = (work(&up) - work(&dn)) / (2.0 * h);
            prop_assert!((fd - tau[j]).abs() <= 1e-5 * (1.0 + fd.abs()), "joint {j}: fd {fd} vs J^T F {}", tau[j]);
            if j > seg {
                prop_assert!(tau[j].abs() < 1e-12);
            }
        }
    }

    /// The undamped penalty contact torques are minus the gradient of the
    /// penalty energy, for every shape: the whole contact-to-torque path.
    #[test]
    fn contact_torques_are_minus_the_gradient_of_penalty_energy(
        th in thetas(3), kind in 0usize..3,
        c in prop::array::uniform3(-20.0..20.0f64), size in 8.0..30.0f64, k in 0.5..5.0f64,
    ) {
        let l = exoglove_force::HandLayout::default().finger("index").unwrap().clone();
        let f = FingerChain::new("index", &l, l.phalanx_mm.to_vec()).unwrap();
        let pose = f.pose(&th);
        // Put the object near the middle phalanx so that it touches.
        let mid = f.point_on(&pose, 1, 0.5);
        let center = [mid[0] + c[0], mid[1] + c[1], mid[2] + c[2]];
        let shape = match kind {
            0 => Shape::Sphere { center_mm: center, radius_mm: size },
            1 => Shape::Box { center_mm: center, half_extents_mm: [size, 0.7 * size, 1.3 * size] },
            _ => Shape::Cylinder { center_mm: center, axis: [0.0, 0.0, 1.0], radius_mm: size, half_length_mm: 40.0 },
        };
        let scene = Scene::new(vec![SceneObject {
            name: "o".into(), shape, stiffness_n_per_mm: k, damping_n_s_per_mm: 0.0,
        }]).unwrap();
        // Inside a box or a cylinder the signed distance has ridges (points
        // equally far from two faces), and the deepest point of a bone line
        // crossing one sits on such a ridge: the energy's derivative is then a
        // mix of two faces' normals, not one. That regime (the bone itself
        // inside the object, depth beyond the finger's radius) is excluded
        // here; the contact model still gives a bounded force there.
        if kind != 0 {
            for seg in 0..3 {
                let (_, d) = scene.objects[0].shape.nearest_on_segment(pose.points_mm[seg], pose.points_mm[seg + 1]);
                prop_assume!(d > 1e-3);
            }
        }
        let tau = f.contact_torques_nmm(&pose, &scene);
        let energy = |t: &[Angle]| f.penalty_energy_nmm(&f.pose(t), &scene);
        let e0 = energy(&th);
        prop_assume!(e0 > 1e-6, "no contact (or one so shallow that a 1e-6 rad step makes or breaks it)");
        let h = 1e-6;
        let mut compared = 0;
        for j in 0..3 {
            let mut up = th.clone();
            let mut dn = th.clone();
            up[j] += Angle::from_rad(h);
            dn[j] -= Angle::from_rad(h);
            let (eu, ed) = (energy(&up), energy(&dn));
            let (right, left) = ((eu - e0) / h, (e0 - ed) / h);
            // Where E has a kink (a phalanx parallel to a box face, so its nearest
            // point is not unique, or two faces tie inside a box) it has no
            // derivative to compare with: the one-sided slopes differ there.
            if (right - left).abs() > 1e-3 * (1.0 + right.abs()) {
                continue;
            }
            compared += 1;
            let fd = -(eu - ed) / (2.0 * h);
            prop_assert!((fd - tau[j]).abs() <= 1e-4 + 1e-5 * fd.abs(), "joint {j}: -dE/dtheta {fd} vs torque {}", tau[j]);
        }
        prop_assume!(compared > 0);
    }

    /// Eq 5 both ways: torque of the force for a torque is that torque, and back.
    #[test]
    fn eq5_round_trips(which in 0usize..3, u in 0.0..1.0f64, torque in 0.0..2000.0f64) {
        let g = [Geometry::PAPER_INDEX_MP, Geometry::PAPER_INDEX_PIP, Geometry::PAPER_INDEX_DIP][which];
        let m = JointModel::new("j", &g).unwrap();
        let (lo, hi) = m.alpha_range();
        // Stay off the ends, where the moment arm vanishes.
        let alpha = lo + (hi - lo) * (0.02 + 0.96 * u);
        let f = m.force_for_torque_n(alpha, torque).unwrap();
        let back = m.torque_nmm(alpha, f).unwrap();
        prop_assert!((back - torque).abs() <= 1e-9 * (1.0 + torque));
        let f2 = m.force_for_torque_n(alpha, m.torque_nmm(alpha, 3.0).unwrap()).unwrap();
        prop_assert!((f2 - 3.0).abs() < 1e-12);
    }

    /// The Chou-Hannaford force grows with pressure, falls with contraction,
    /// and the inverse gives the pressure back.
    #[test]
    fn pam_is_monotone_and_inverts(
        deg in 10.0..50.0f64, d in 3.0..20.0f64, p in 0.0..600.0f64, dp in 0.1..100.0f64,
        u in 0.0..0.95f64, du in 0.001..0.05f64,
    ) {
        let m = Pam::new("m", 100.0, Angle::from_deg(deg), d).unwrap();
        let eps = u * m.max_contraction();
        let eps2 = (eps + du * m.max_contraction()).min(m.max_contraction());
        let f = m.force_n(p, eps).unwrap();
        prop_assert!(f >= 0.0);
        prop_assert!(m.force_n(p + dp, eps).unwrap() > f);
        if p > 0.0 && eps2 > eps {
            prop_assert!(m.force_n(p, eps2).unwrap() < f);
        }
        let back = m.pressure_kpa_for_force(f, eps).unwrap();
        prop_assert!((back - p).abs() <= 1e-9 * (1.0 + p));
    }

    /// Under any sequence of inputs, garbage included, a channel either
    /// errors or returns a finite set-point and pressure within its limits,
    /// and the set-point moves at most slew * dt.
    #[test]
    fn a_channel_never_leaves_its_limits(
        inputs in prop::collection::vec((any::<f64>(), any::<f64>(), prop_oneof![Just(1e-3), any::<f64>()]), 1..200),
        sane in prop::collection::vec((0.0..100.0f64, -5.0..40.0f64), 1..200),
    ) {
        let s = ControllerSettings::default();
        let pam = Pam::new("m", 120.0, Angle::from_deg(25.0), 6.0).unwrap();
        let mut ch = ForceChannel::new(pam, 0.05, 10.0, 80.0, &s).unwrap();
        let mut last = 0.0;
        let all = inputs.into_iter().chain(sane.into_iter().map(|(t, m)| (t, m, 1e-3)));
        for (target, measured, dt) in all {
            match ch.step(target, measured, dt) {
                Ok(out) => {
                    prop_assert!(out.setpoint_n.is_finite() && out.pressure_kpa.is_finite() && out.command_n.is_finite());
                    prop_assert!((0.0..=10.0).contains(&out.setpoint_n));
                    prop_assert!((0.0..=80.0).contains(&out.pressure_kpa));
                    prop_assert!(out.command_n <= ch.max_command_n());
                    prop_assert!((out.setpoint_n - last).abs() <= s.slew_n_per_s * dt + 1e-9);
                    last = out.setpoint_n;
                }
                Err(_) => prop_assert!((ch.setpoint_n() - last).abs() < 1e-15, "an error changes nothing"),
            }
        }
    }

    /// The whole loop under arbitrary joint angles and forces: every output
    /// is finite and within every channel's limits; invalid input is a fault
    /// carrying vented set-points.
    #[test]
    fn the_loop_never_leaves_its_limits(
        steps in prop::collection::vec(
            (prop::collection::vec(prop_oneof![4 => -0.5..2.0f64, 1 => any::<f64>()], 8),
             prop::collection::vec(prop_oneof![4 => -5.0..30.0f64, 1 => any::<f64>()], 8)),
            1..60),
    ) {
        let desc = GloveDescription::default_glove();
        let hand = HandModel::nominal(&desc).unwrap();
        let scene = Scene::from_toml_str(SPHERE_SCENE_TOML).unwrap();
        let settings = ForceSettings::default();
        let mut lp = ForceLoop::new(&hand, &scene, &settings).unwrap();
        lp.set_enabled(true);
        let models: Vec<_> = hand.joints().map(|(s, m)| (s.clone(), m.clone())).collect();
        for (k, (th, forces)) in steps.into_iter().enumerate() {
            let readings: Vec<JointReading> = models.iter().zip(&th).map(|((_, m), t)| {
                let theta = Angle::from_rad(*t);
                match m.alpha(theta) {
                    Ok(alpha) => JointReading { alpha, theta, status: ReadingStatus::Ok },
                    Err(_) => JointReading { alpha: Angle::from_rad(*t), theta, status: ReadingStatus::OutOfReach },
                }
            }).collect();
            let t = (k as u64 + 1) * 1000;
            match lp.step(t, t, &readings, &forces) {
                Ok(Some(sp)) => {
                    for ((spec, _), j) in models.iter().zip(&sp.joints) {
                        let p = sp.pressures_kpa[spec.muscle_channel];
                        prop_assert!(p.is_finite() && p >= 0.0 && p <= spec.muscle.max_pressure_kpa);
                        prop_assert!(j.output.setpoint_n <= spec.muscle.max_force_n);
                        prop_assert!(j.output.setpoint_n.is_finite() && j.target_n.is_finite());
                    }
                    prop_assert!(sp.to_actuate().is_ok());
                }
                Ok(None) => {}
                Err(fault) => {
                    prop_assert!(fault.safe.is_vented());
                    prop_assert!(fault.safe.to_actuate().is_ok());
                }
            }
        }
    }
}

#[test]
fn a_step_far_above_the_limit_is_cut_and_slewed() {
    let s = ControllerSettings::default();
    let pam = Pam::new("m", 120.0, Angle::from_deg(25.0), 6.0).unwrap();
    let mut ch = ForceChannel::new(pam, 0.05, 10.0, 400.0, &s).unwrap();
    let mut prev = 0.0;
    for k in 0..200 {
        let out = ch.step(1000.0, 0.0, 1e-3).unwrap();
        assert!(out.force_limited);
        assert!(out.setpoint_n <= 10.0);
        assert!(
            out.setpoint_n - prev <= s.slew_n_per_s * 1e-3 + 1e-12,
            "step {k}"
        );
        prev = out.setpoint_n;
    }
    assert!((prev - 10.0).abs() < 1e-12);
    // A dead sensor (0 N) with the set-point at the limit: the command stops at the headroom.
    let out = ch.step(10.0, 0.0, 1e-3).unwrap();
    assert!(out.saturated);
    assert!((out.command_n - 15.0).abs() < 1e-9, "{out:?}");
    // Set-point back to zero: vented at once after the slew (the integral
    // fades, see the flicker test below).
    for _ in 0..100 {
        ch.step(0.0, 0.0, 1e-3).unwrap();
    }
    let out = ch.step(0.0, 3.0, 1e-3).unwrap();
    assert!(out.pressure_kpa.abs() < 1e-15 && out.setpoint_n.abs() < 1e-15);
}

#[test]
fn stale_stream_then_recovery() {
    let desc = GloveDescription::default_glove();
    let hand = HandModel::nominal(&desc).unwrap();
    let scene = Scene::from_toml_str(SPHERE_SCENE_TOML).unwrap();
    let mut lp = ForceLoop::new(&hand, &scene, &ForceSettings::default()).unwrap();
    lp.set_enabled(true);
    let readings: Vec<JointReading> = hand
        .joints()
        .map(|(_, m)| {
            let theta = Angle::from_deg(40.0);
            JointReading {
                alpha: m.alpha(theta).unwrap(),
                theta,
                status: ReadingStatus::Ok,
            }
        })
        .collect();
    let forces = vec![0.0; hand.len()];
    let mut t = 0;
    for _ in 0..50 {
        t += 1000;
        let _ = lp.step(t, t, &readings, &forces).unwrap();
    }
    assert!(lp.tick(t + 20_000).is_none(), "20 ms is not yet stale");
    let sp = lp.tick(t + 20_001).expect("stale");
    assert!(sp.is_vented());
    assert!(
        lp.tick(t + 25_000).is_none(),
        "sent once, then every stale_after_us"
    );
    assert!(lp.tick(t + 40_001).is_some());
    // Samples return: the loop ramps up again from zero (slew-limited).
    let sp = lp
        .step(t + 50_000, t + 50_000, &readings, &forces)
        .unwrap()
        .unwrap();
    assert!(sp.joints.iter().all(|j| j.output.setpoint_n <= 1e-9));
    let sp = lp
        .step(t + 51_000, t + 51_000, &readings, &forces)
        .unwrap()
        .unwrap();
    assert!(sp.joints.iter().all(|j| j.output.setpoint_n <= 0.15 + 1e-9));
    assert!(sp.joints.iter().any(|j| j.output.setpoint_n > 0.0));
    // Switching off vents.
    let off = lp.set_enabled(false).expect("was active");
    assert!(off.is_vented());
    assert!(
        lp.step(t + 52_000, t + 52_000, &readings, &forces)
            .unwrap()
            .is_none()
    );
}

/// Regression (the thumb in the simulator's grasp): a set-point that
/// flickers through zero on a light contact used to clear the integral every
/// time, so a muscle weaker than its model never got its bias corrected
/// (0.29 N set, 0.24 N measured). The integral now fades with
/// `INTEGRAL_HOLD_S` instead: a short dip keeps it, a released contact
/// loses it.
#[test]
fn a_set_point_flickering_through_zero_keeps_the_integral() {
    let s = ControllerSettings::default();
    let pam = Pam::new("m", 120.0, Angle::from_deg(25.0), 6.0).unwrap();
    // A muscle that gives 80% of its model's force, through the pressure lag
    // the controller models; `on` ms at 0.3 N, then
    // `off` ms at zero, over and over. Returns the mean measured force over
    // the last 10 ms of each contact in the last second.
    let cycle = |on: usize, off: usize| {
        let mut ch = ForceChannel::new(pam.clone(), 0.05, 10.0, 400.0, &s).unwrap();
        let (target, mut measured) = (0.3, 0.0);
        let lag = 1.0 - (-1e-3 / (s.plant_tau_us as f64 * 1e-6)).exp();
        let (mut sum, mut n) = (0.0, 0usize);
        for ms in 0..3000 {
            let t = if ms % (on + off) < on { target } else { 0.0 };
            let out = ch.step(t, measured, 1e-3).unwrap();
            measured += (0.8 * out.command_n - measured) * lag;
            let phase = ms % (on + off);
            if ms >= 2000 && phase + 10 >= on && phase < on {
                sum += measured;
                n += 1;
            }
        }
        sum / n as f64
    };
    let steady = cycle(3000, 0);
    assert!((steady - 0.3).abs() < 0.003, "steady {steady}");
    // Dips of 3 ms every 50 ms: the correction survives them.
    let flicker = cycle(47, 3);
    assert!((flicker - 0.3).abs() < 0.01, "flicker {flicker}");
    // Released for 1 s between contacts: each contact starts afresh (at its
    // 100th ms the integral has not yet rebuilt).
    let released = cycle(100, 1000);
    assert!(released < 0.3 - 0.02, "released {released}");
}
