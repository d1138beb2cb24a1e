//! The simulated glove builds each joint's muscle from the glove
//! description (with its manufacturing error), so a glove builder edits one
//! file for the host and the simulator alike.

use exoglove_core::Angle;
use exoglove_force::Pam;
use exoglove_glove::GloveDescription;
use exoglove_glove::description::DEFAULT_GLOVE_TOML;
use exoglove_sim::{GloveForce, NoiseModel, Script, SimDevice, SimForceParams, VirtualHand};

fn hand(desc: &GloveDescription) -> VirtualHand {
    let script = Script::Hold {
        theta: Angle::from_deg(30.0),
    };
    VirtualHand::new(desc, |_| None, script, NoiseModel::default(), 1).unwrap()
}

fn device(desc: &GloveDescription) -> SimDevice {
    SimDevice::new(hand(desc), desc, 0x5EED)
}

#[test]
#[allow(clippy::float_cmp, reason = "golden: exactly today's constant")]
fn the_default_glove_builds_todays_simulated_muscle_exactly() {
    // Before the muscles moved into the description, the simulator's true
    // muscle was the constant Pam::new(_, 120.0, 26 deg, 6.2) at 5 % contraction.
    let desc = GloveDescription::default_glove();
    let dev = device(&desc);
    let today = Pam::new("x", 120.0, Angle::from_deg(26.0), 6.2).unwrap();
    for (i, j) in desc.joints.iter().enumerate() {
        let (m, eps) = dev.force().muscle(i).unwrap();
        assert_eq!(
            m.resting_length_mm(),
            today.resting_length_mm(),
            "{}",
            j.name
        );
        assert_eq!(m.diameter_mm(), today.diameter_mm(), "{}", j.name);
        assert_eq!(m.braid_angle(), today.braid_angle(), "{}", j.name);
        assert_eq!(eps, 0.05, "{}", j.name);
        assert_eq!(
            m.force_n(100.0, 0.05).unwrap(),
            today.force_n(100.0, 0.05).unwrap()
        );
    }
}

#[test]
fn a_muscle_changed_in_the_description_changes_the_simulated_pull() {
    let base = GloveDescription::default_glove();
    let desc = GloveDescription::from_toml_str(&format!(
        "{DEFAULT_GLOVE_TOML}\n[[muscle]]\njoint = \"index.pip\"\ndiameter_mm = 9.0\n\
         resting_length_mm = 150.0\n"
    ))
    .unwrap();
    let pip = desc
        .joints
        .iter()
        .position(|j| j.name.to_string() == "index.pip")
        .unwrap();
    let (a, b) = (device(&base), device(&desc));
    let (m, _) = b.force().muscle(pip).unwrap();
    assert!((m.diameter_mm() - 9.2).abs() < 1e-12, "{}", m.diameter_mm());
    assert!((m.resting_length_mm() - 150.0).abs() < 1e-12);
    for i in 0..desc.joints.len() {
        let (fa, fb) = (
            a.force().muscle_force_n(i, 50.0),
            b.force().muscle_force_n(i, 50.0),
        );
        if i == pip {
            // (9.2 / 6.2)^2 = 2.2 times the area; the same tendon stretch is
            // less contraction of a longer muscle, so a little more still.
            assert!(fb > 2.0 * fa && fb < 2.5 * fa, "{fa} -> {fb}");
        } else {
            assert!((fa - fb).abs() < 1e-12, "joint {i}: {fa} -> {fb}");
        }
    }
}

#[test]
fn an_error_no_muscle_survives_is_refused_or_falls_back_to_the_description() {
    let desc = GloveDescription::from_toml_str(&format!(
        "{DEFAULT_GLOVE_TOML}\n[[muscle]]\njoint = \"index.pip\"\nbraid_angle_deg = 54.0\n\
         operating_contraction_ratio = 0.01\n"
    ))
    .unwrap();
    let pip = desc
        .joints
        .iter()
        .position(|j| j.name.to_string() == "index.pip")
        .unwrap();
    // The default +1 deg would take index.pip's 54 deg braid past 54.74: it
    // keeps the described braid, every other joint gets 26 deg.
    let mut dev = device(&desc);
    let (m, _) = dev.force().muscle(pip).unwrap();
    assert!((m.braid_angle().deg() - 54.0).abs() < 1e-12);
    let (m, _) = dev.force().muscle(0).unwrap();
    assert!((m.braid_angle().deg() - 26.0).abs() < 1e-12);
    assert!(dev.force().muscle_force_n(pip, 100.0) > 0.0);
    // Asked for explicitly, the same error is refused and nothing changes.
    let before = dev.force().params().clone();
    let e = dev
        .force_mut()
        .set_params(SimForceParams {
            diameter_error_mm: 0.5,
            ..SimForceParams::default()
        })
        .unwrap_err();
    assert!(e.to_string().contains("index.pip"), "{e}");
    assert!(e.to_string().contains("braid_angle_deg"), "{e}");
    assert_eq!(dev.force().params(), &before);
    // Exact parameters (no error) build every described muscle.
    let exact = SimForceParams {
        diameter_error_mm: 0.0,
        braid_angle_error: Angle::ZERO,
        ..SimForceParams::default()
    };
    dev.force_mut().set_params(exact.clone()).unwrap();
    let (m, _) = dev.force().muscle(0).unwrap();
    assert!((m.diameter_mm() - 6.0).abs() < 1e-15);
    let g = GloveForce::new(&desc, &hand(&desc), exact, 3);
    assert!((g.muscle(pip).unwrap().0.braid_angle().deg() - 54.0).abs() < 1e-12);
}
