//! The muscles of the glove description: `[muscle_defaults]` and `[[muscle]]`.

use exoglove_core::Angle;
use exoglove_glove::description::DEFAULT_GLOVE_TOML;
use exoglove_glove::{GloveDescription, GloveError, MuscleSpec};
use proptest::prelude::*;

/// A small valid description: two joints, muscle tables appended by the tests.
const TWO_JOINTS: &str = r#"
name = "test glove"
handedness = "left"

[[joint]]
name = "index.mp"
l1_mm = 35.0
nominal_h_mm = [25.0, 22.0, 28.0, 12.0]
channel = 0

[[joint]]
name = "index.pip"
l1_mm = 30.0
nominal_h_mm = [22.0, 7.0, 25.0, 10.5]
channel = 1
"#;

fn parse(extra: &str) -> Result<GloveDescription, GloveError> {
    GloveDescription::from_toml_str(&format!("{TWO_JOINTS}\n{extra}"))
}

fn muscle(d: &GloveDescription, joint: &str) -> MuscleSpec {
    d.joint(joint).unwrap().muscle
}

/// `(location, field)` of an `Invalid` error, else a panic with the error.
fn invalid_at(e: &GloveError) -> (&str, &'static str) {
    match e {
        GloveError::Invalid {
            location, field, ..
        } => (location.as_str(), *field),
        other => panic!("not an Invalid error: {other}"),
    }
}

#[test]
#[allow(clippy::float_cmp, reason = "golden values: exactly today's constants")]
fn the_default_description_has_todays_muscle_exactly() {
    // The constants the force chain used before the muscles moved into the
    // description (`MuscleSettings::default` of exoglove-force and the glove's
    // 400 kPa limit).
    let d = GloveDescription::default_glove();
    assert_eq!(d.joints.len(), 8);
    for j in &d.joints {
        let m = j.muscle;
        assert_eq!(m.resting_length_mm, 120.0, "{}", j.name);
        assert_eq!(m.diameter_mm, 6.0, "{}", j.name);
        assert_eq!(m.braid_angle, Angle::from_deg(25.0), "{}", j.name);
        assert_eq!(m.operating_contraction, 0.05, "{}", j.name);
        assert_eq!(m.max_force_n, 15.0, "{}", j.name);
        assert_eq!(m.max_pressure_kpa, 400.0, "{}", j.name);
        assert_eq!(m, MuscleSpec::default(), "{}", j.name);
        assert_eq!(j.muscle_channel, j.sensor.channel, "{}", j.name);
    }
    // A file without any muscle table has the same muscles.
    assert!(
        parse("")
            .unwrap()
            .joints
            .iter()
            .all(|j| j.muscle == MuscleSpec::default())
    );
    // 1 - 1/(sqrt 3 cos 25 deg): the force vanishes at 36.3 % contraction.
    assert!((MuscleSpec::default().max_contraction() - 0.362_964_461).abs() < 1e-9);
}

#[test]
fn the_commented_values_in_glove_toml_are_the_defaults() {
    // Uncommenting every example key (and the example [[muscle]]) changes nothing.
    let mut n = 0;
    let text: String = DEFAULT_GLOVE_TOML
        .lines()
        .map(|line| {
            if let Some(rest) = line.strip_prefix("# ") {
                let key = rest.split(" = ").next().unwrap_or("");
                let is_key = rest.contains(" = ")
                    && !key.is_empty()
                    && key.chars().all(|c| c.is_ascii_lowercase() || c == '_');
                if is_key || rest == "[[muscle]]" {
                    n += 1;
                    return rest.to_owned();
                }
            }
            line.to_owned()
        })
        .collect::<Vec<_>>()
        .join("\n");
    assert_eq!(n, 5 + 8, "example lines found:\n{text}");
    assert!(text.contains("\n[[muscle]]\njoint = \"index.mp\""));
    let uncommented = GloveDescription::from_toml_str(&text).unwrap();
    assert_eq!(uncommented, GloveDescription::default_glove());
}

#[test]
#[allow(
    clippy::float_cmp,
    reason = "parsed values are exactly what the file says"
)]
fn a_custom_muscle_overrides_the_defaults_for_its_joint_only() {
    let d = parse(
        r#"
[muscle_defaults]
resting_length_mm = 100.0
max_pressure_kpa = 350.0

[[muscle]]
joint = "index.pip"
diameter_mm = 8.0
braid_angle_deg = 20.0
operating_contraction_ratio = 0.08
max_force_n = 20.0
"#,
    )
    .unwrap();
    let mp = muscle(&d, "index.mp");
    assert_eq!(
        mp,
        MuscleSpec {
            resting_length_mm: 100.0,
            max_pressure_kpa: 350.0,
            ..MuscleSpec::default()
        }
    );
    let pip = muscle(&d, "index.pip");
    assert_eq!(
        pip,
        MuscleSpec {
            resting_length_mm: 100.0,
            diameter_mm: 8.0,
            braid_angle: Angle::from_deg(20.0),
            operating_contraction: 0.08,
            max_force_n: 20.0,
            max_pressure_kpa: 350.0,
        }
    );
    assert!((pip.braid_angle.deg() - 20.0).abs() < 1e-12);
    // The joint's own `max_pressure_kpa` (the older place) still works, under its [[muscle]].
    let d = GloveDescription::from_toml_str(
        &TWO_JOINTS.replace("channel = 1\n", "channel = 1\nmax_pressure_kpa = 250.0\n"),
    )
    .unwrap();
    assert_eq!(muscle(&d, "index.pip").max_pressure_kpa, 250.0);
    assert_eq!(muscle(&d, "index.mp").max_pressure_kpa, 400.0);
    // A [[muscle]] may come before the joints it names.
    let early = format!(
        "{}\n[[muscle]]\njoint = \"index.mp\"\ndiameter_mm = 7.0\n{}",
        "name = \"g\"\nhandedness = \"right\"",
        TWO_JOINTS.replace("name = \"test glove\"\nhandedness = \"left\"", "")
    );
    let d = GloveDescription::from_toml_str(&early).unwrap();
    assert_eq!(muscle(&d, "index.mp").diameter_mm, 7.0);
}

#[test]
fn invalid_muscles_are_errors_naming_the_muscle_and_the_field() {
    for (extra, location, field) in [
        (
            "[[muscle]]\njoint = \"index.pip\"\nresting_length_mm = -120.0",
            "muscle index.pip",
            "resting_length_mm",
        ),
        (
            "[[muscle]]\njoint = \"index.pip\"\nmax_pressure_kpa = 0.0",
            "muscle index.pip",
            "max_pressure_kpa",
        ),
        (
            "[[muscle]]\njoint = \"index.mp\"\ndiameter_mm = 0.0",
            "muscle index.mp",
            "diameter_mm",
        ),
        (
            "[[muscle]]\njoint = \"index.mp\"\nbraid_angle_deg = 60.0",
            "muscle index.mp",
            "braid_angle_deg",
        ),
        (
            "[[muscle]]\njoint = \"index.mp\"\nbraid_angle_deg = 0.0",
            "muscle index.mp",
            "braid_angle_deg",
        ),
        // At 25 deg the force vanishes at 36.3 % contraction.
        (
            "[[muscle]]\njoint = \"index.mp\"\noperating_contraction_ratio = 0.4",
            "muscle index.mp",
            "operating_contraction_ratio",
        ),
        (
            "[[muscle]]\njoint = \"index.mp\"\noperating_contraction_ratio = -0.01",
            "muscle index.mp",
            "operating_contraction_ratio",
        ),
        (
            "[[muscle]]\njoint = \"index.mp\"\nmax_force_n = -1.0",
            "muscle index.mp",
            "max_force_n",
        ),
        (
            "[[muscle]]\njoint = \"index.mp\"\nmax_force_n = nan",
            "muscle index.mp",
            "max_force_n",
        ),
        // A joint this glove does not have, and one no glove has.
        (
            "[[muscle]]\njoint = \"ring.pip\"\nmax_force_n = 5.0",
            "muscle ring.pip",
            "joint",
        ),
        (
            "[[muscle]]\njoint = \"index.knuckle\"",
            "muscle index.knuckle",
            "joint",
        ),
        // The defaults table must itself be a muscle.
        (
            "[muscle_defaults]\nmax_pressure_kpa = 0.0",
            "muscle_defaults",
            "max_pressure_kpa",
        ),
        (
            "[muscle_defaults]\nresting_length_mm = -1.0",
            "muscle_defaults",
            "resting_length_mm",
        ),
    ] {
        let e = parse(extra).unwrap_err();
        assert_eq!(invalid_at(&e), (location, field), "{extra}: {e}");
        let msg = e.to_string();
        assert!(msg.contains(location) && msg.contains(field), "{msg}");
    }
}

#[test]
fn a_second_muscle_for_a_joint_is_an_error() {
    let e = parse(
        "[[muscle]]\njoint = \"index.pip\"\ndiameter_mm = 8.0\n\
         [[muscle]]\njoint = \"index.mp\"\n\
         [[muscle]]\njoint = \"index.pip\"\nmax_force_n = 5.0",
    )
    .unwrap_err();
    assert_eq!(
        e,
        GloveError::Duplicate {
            what: "[[muscle]] joint",
            value: "index.pip".into(),
        }
    );
    assert!(e.to_string().contains("index.pip"), "{e}");
}

#[test]
fn a_pressure_limit_in_both_places_and_unknown_keys_are_errors() {
    let text = format!(
        "{}\n[[muscle]]\njoint = \"index.pip\"\nmax_pressure_kpa = 300.0",
        TWO_JOINTS.replace("channel = 1\n", "channel = 1\nmax_pressure_kpa = 250.0\n")
    );
    let e = GloveDescription::from_toml_str(&text).unwrap_err();
    assert_eq!(
        invalid_at(&e),
        ("muscle index.pip", "max_pressure_kpa"),
        "{e}"
    );
    for extra in [
        // Unit-less or misspelt keys are refused, not ignored.
        "[[muscle]]\njoint = \"index.pip\"\ndiameter = 8.0",
        "[[muscle]]\njoint = \"index.pip\"\noperating_contraction = 0.05",
        "[muscle_defaults]\nbraid_angle = 25.0",
        "[[muscles]]\njoint = \"index.pip\"",
        // A muscle names its joint.
        "[[muscle]]\ndiameter_mm = 8.0",
    ] {
        let e = parse(extra).unwrap_err();
        assert!(matches!(e, GloveError::Parse { .. }), "{extra}: {e}");
    }
}

proptest! {
    /// Any valid muscle written into the file reads back exactly.
    #[test]
    fn a_muscle_written_to_toml_reads_back_exactly(
        resting_length_mm in 10.0..400.0f64,
        diameter_mm in 1.0..40.0f64,
        braid_angle_deg in 5.0..50.0f64,
        contraction_share in 0.0..0.99f64,
        max_force_n in 0.1..200.0f64,
        max_pressure_kpa in 10.0..1000.0f64,
    ) {
        let braid_angle = Angle::from_deg(braid_angle_deg);
        let probe = MuscleSpec { braid_angle, ..MuscleSpec::default() };
        let operating_contraction = contraction_share * probe.max_contraction();
        let want = MuscleSpec {
            resting_length_mm,
            diameter_mm,
            braid_angle,
            operating_contraction,
            max_force_n,
            max_pressure_kpa,
        };
        // `{}` of an f64 is the shortest text that parses back to the same value.
        let table = format!(
            "[[muscle]]\njoint = \"index.pip\"\nresting_length_mm = {resting_length_mm:?}\n\
             diameter_mm = {diameter_mm:?}\nbraid_angle_deg = {braid_angle_deg:?}\n\
             operating_contraction_ratio = {operating_contraction:?}\n\
             max_force_n = {max_force_n:?}\nmax_pressure_kpa = {max_pressure_kpa:?}\n"
        );
        let d = parse(&table).unwrap();
        prop_assert_eq!(muscle(&d, "index.pip"), want);
        prop_assert_eq!(muscle(&d, "index.mp"), MuscleSpec::default());
    }
}
