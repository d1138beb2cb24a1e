//! The force loop takes each joint's muscle from the glove description:
//! today's muscle by default, and a changed description changes the output.

use exoglove_core::Angle;
use exoglove_force::{ForceLoop, ForceSettings, MuscleLimits, Pam, SPHERE_SCENE_TOML, Scene};
use exoglove_glove::description::DEFAULT_GLOVE_TOML;
use exoglove_glove::{GloveDescription, HandModel, JointReading, MuscleSpec, ReadingStatus};

/// The default glove with `extra` appended (a `[[muscle]]` table).
fn glove_with(extra: &str) -> GloveDescription {
    GloveDescription::from_toml_str(&format!("{DEFAULT_GLOVE_TOML}\n{extra}")).unwrap()
}

/// Every joint at 40 deg: the index and middle fingers press into the ball.
fn readings(hand: &HandModel) -> Vec<JointReading> {
    hand.joints()
        .map(|(_, m)| {
            let theta = Angle::from_deg(40.0);
            JointReading {
                alpha: m.alpha(theta).unwrap(),
                theta,
                status: ReadingStatus::Ok,
            }
        })
        .collect()
}

/// The loop's last set-points after `steps` 1 ms steps with the sensors
/// reading zero: per joint (muscle channel, setpoint N, command N, pressure kPa).
fn run(
    desc: &GloveDescription,
    settings: &ForceSettings,
    steps: u64,
) -> Vec<(usize, f64, f64, f64)> {
    let hand = HandModel::nominal(desc).unwrap();
    let scene = Scene::from_toml_str(SPHERE_SCENE_TOML).unwrap();
    let mut lp = ForceLoop::new(&hand, &scene, settings).unwrap();
    lp.set_enabled(true);
    let r = readings(&hand);
    let forces = vec![0.0; hand.len()];
    let mut last = None;
    for k in 1..=steps {
        let t = k * 1000;
        if let Some(sp) = lp.step(t, t, &r, &forces).unwrap() {
            last = Some(sp);
        }
    }
    let sp = last.unwrap();
    hand.joints()
        .zip(&sp.joints)
        .map(|((spec, _), j)| {
            assert!((sp.pressures_kpa[spec.muscle_channel] - j.output.pressure_kpa).abs() < 1e-12);
            (
                spec.muscle_channel,
                j.output.setpoint_n,
                j.output.command_n,
                j.output.pressure_kpa,
            )
        })
        .collect()
}

#[test]
fn the_default_muscle_gives_todays_pressure_for_a_force() {
    // Today's constants (120 mm, 25 deg, 6 mm at 5 % contraction), closed form:
    // F / P = (pi D^2 / 4) [3 (1 - eps)^2 / tan^2 th0 - 1 / sin^2 th0] x 1e-3 N/kPa.
    let th = 25f64.to_radians();
    let gain = core::f64::consts::PI * 36.0 / 4.0
        * (3.0 * 0.95 * 0.95 / th.tan().powi(2) - 1.0 / th.sin().powi(2))
        * 1e-3;
    assert!((gain - 0.193_753_795).abs() < 1e-9, "{gain}");
    let desc = GloveDescription::default_glove();
    for j in &desc.joints {
        let pam = Pam::from_spec(j.name.to_string(), &j.muscle).unwrap();
        let p = pam
            .pressure_kpa_for_force(5.0, j.muscle.operating_contraction)
            .unwrap();
        assert!((p - 5.0 / gain).abs() < 1e-9, "{}: {p}", j.name);
        assert!((p - 25.805_946).abs() < 1e-6, "{}: {p}", j.name);
    }
}

#[test]
fn a_wider_muscle_in_the_description_needs_less_pressure_for_the_same_force() {
    let settings = ForceSettings::default();
    let base = run(&GloveDescription::default_glove(), &settings, 40);
    let desc = glove_with("[[muscle]]\njoint = \"index.mp\"\ndiameter_mm = 8.0\n");
    let wide = run(&desc, &settings, 40);
    let mp = desc
        .joints
        .iter()
        .position(|j| j.name.to_string() == "index.mp")
        .unwrap();
    assert!(
        base[mp].3 > 1.0,
        "index.mp presses the ball: {:?}",
        base[mp]
    );
    for (i, (b, w)) in base.iter().zip(&wide).enumerate() {
        // Same torques, same force commands: the controller works in newtons.
        assert_eq!(b.0, w.0);
        assert!(
            (b.1 - w.1).abs() < 1e-12 && (b.2 - w.2).abs() < 1e-12,
            "{i}"
        );
        if i == mp {
            // Same braid angle: the pressure scales with 1 / D^2.
            let ratio = w.3 / b.3;
            assert!((ratio - 36.0 / 64.0).abs() < 1e-12, "{ratio}");
        } else {
            assert!((b.3 - w.3).abs() < 1e-12, "joint {i} changed: {b:?} {w:?}");
        }
    }
}

#[test]
fn the_descriptions_force_limit_caps_the_set_point_and_settings_only_lower_it() {
    let desc = glove_with("[[muscle]]\njoint = \"index.mp\"\nmax_force_n = 0.5\n");
    let mp = desc
        .joints
        .iter()
        .position(|j| j.name.to_string() == "index.mp")
        .unwrap();
    let free = run(
        &GloveDescription::default_glove(),
        &ForceSettings::default(),
        300,
    );
    assert!(
        free[mp].1 > 0.5,
        "the ball asks more than 0.5 N: {:?}",
        free[mp]
    );
    let capped = run(&desc, &ForceSettings::default(), 300);
    assert!((capped[mp].1 - 0.5).abs() < 1e-12, "{:?}", capped[mp]);
    // A session limit above the glove's does not raise it; one below lowers it.
    let mut settings = ForceSettings::default();
    settings.joints.insert(
        "index.mp".into(),
        MuscleLimits {
            max_force_n: Some(10.0),
            max_pressure_kpa: None,
        },
    );
    assert!((run(&desc, &settings, 300)[mp].1 - 0.5).abs() < 1e-12);
    settings.muscle.max_force_n = Some(0.2);
    let lower = run(&GloveDescription::default_glove(), &settings, 300);
    assert!(
        (lower[mp].1 - 10f64.min(free[mp].1)).abs() < 1e-12,
        "{:?}",
        lower[mp]
    );
    assert!(
        lower
            .iter()
            .enumerate()
            .all(|(i, j)| i == mp || j.1 <= 0.2 + 1e-12)
    );
}

#[test]
fn a_muscle_the_model_refuses_is_refused_by_the_description_first() {
    // The description's checks cover the model's: whatever it accepts builds.
    for braid in [1.0, 30.0, 54.7] {
        let desc = glove_with(&format!(
            "[[muscle]]\njoint = \"index.pip\"\nbraid_angle_deg = {braid:?}\noperating_contraction_ratio = 0.0\n"
        ));
        let m = desc.joint("index.pip").unwrap().muscle;
        assert!(Pam::from_spec("index.pip", &m).is_ok(), "{braid}");
    }
    let e = GloveDescription::from_toml_str(&format!(
        "{DEFAULT_GLOVE_TOML}\n[[muscle]]\njoint = \"index.pip\"\nbraid_angle_deg = 54.8\n"
    ))
    .unwrap_err();
    assert!(e.to_string().contains("braid_angle_deg"), "{e}");
    assert!(
        Pam::from_spec(
            "x",
            &MuscleSpec {
                braid_angle: Angle::from_deg(54.8),
                ..MuscleSpec::default()
            }
        )
        .is_err()
    );
}
