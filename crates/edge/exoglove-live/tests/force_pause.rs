//! The dashboard's pause lease switches force feedback off at once (every
//! muscle vented, every brake released) and back on when it expires.

use exoglove_core::Angle;
use exoglove_glove::{GloveDescription, HandModel};
use exoglove_live::Actuator;
use exoglove_live::force::{ForceFeedback, PauseLease};
use exoglove_protocol::{ArrayVec, CommandBody, Sample};
use std::time::{Duration, Instant};

#[test]
fn a_pause_lease_vents_at_once_and_expires_by_itself() {
    let d = GloveDescription::default_glove();
    let hand = HandModel::nominal(&d).unwrap();
    let scene = exoglove_force::Scene::from_toml_str(exoglove_force::SPHERE_SCENE_TOML).unwrap();
    let lease = PauseLease::default();
    let mut ff = ForceFeedback::new(&hand, scene, &exoglove_force::ForceSettings::default())
        .unwrap()
        .with_pause(lease.clone());
    // A grasping hand (60 deg everywhere) reading zero force.
    let mut counts = vec![0u32; 8];
    for j in &d.joints {
        let (_, m) = hand.joints().find(|(s, _)| s.name == j.name).unwrap();
        counts[j.sensor.channel] = j
            .sensor
            .counts(m.alpha(Angle::from_deg(60.0)).unwrap())
            .unwrap();
    }
    let mut readings = Vec::new();
    hand.evaluate(&counts, &mut readings).unwrap();
    let mut sample = Sample::default();
    for c in &counts {
        sample.angle_counts.push(u16::try_from(*c).unwrap());
    }
    sample.force_counts = ArrayVec::from_iter([0; 8]);
    let forces = vec![0.0; 8];
    let mut out = Vec::new();
    let mut t = 0u64;
    let mut step = |ff: &mut ForceFeedback, out: &mut Vec<CommandBody>| {
        t += 1000;
        sample.device_time_us = t;
        ff.on_sample(t, &hand, &sample, &readings, &forces, out);
    };
    for _ in 0..200 {
        step(&mut ff, &mut out);
    }
    let active_braked = out
        .iter()
        .any(|c| matches!(c, CommandBody::Actuate(a) if !a.brakes.is_empty()));
    assert!(active_braked, "the grasp into the ball never braked");
    // Pause for a second: the next sample vents.
    *lease.lock().unwrap() = Some(Instant::now() + Duration::from_millis(300));
    out.clear();
    step(&mut ff, &mut out);
    let Some(CommandBody::Actuate(a)) = out.last() else {
        panic!("no vent sent: {out:?}")
    };
    assert!(
        a.brakes.is_empty() && a.pressures.iter().all(|p| p.kpa() == 0.0),
        "{a:?}"
    );
    out.clear();
    for _ in 0..50 {
        step(&mut ff, &mut out);
    }
    assert!(out.is_empty(), "commands while paused: {out:?}");
    // The lease runs out: force feedback comes back by itself.
    std::thread::sleep(Duration::from_millis(350));
    for _ in 0..200 {
        step(&mut ff, &mut out);
    }
    assert!(
        out.iter()
            .any(|c| matches!(c, CommandBody::Actuate(a) if !a.brakes.is_empty())),
        "did not resume"
    );
}
