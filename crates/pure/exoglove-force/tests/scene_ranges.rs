//! A scene is physically plausible: stiffness, damping, sizes and positions
//! outside the ranges of `exoglove_force::scene` are refused on load, each
//! error naming the object and the key; the shipped scene loads.

use exoglove_force::{ForceError, SPHERE_SCENE_TOML, Scene};

/// A sphere with one key replaced.
fn ball_with(key: &str, value: &str) -> String {
    let mut fields = vec![
        ("name", "\"ball\"".to_owned()),
        ("shape", "\"sphere\"".to_owned()),
        ("center_mm", "[30.0, 65.0, -10.0]".to_owned()),
        ("radius_mm", "30.0".to_owned()),
        ("stiffness_n_per_mm", "1.5".to_owned()),
        ("damping_n_s_per_mm", "0.002".to_owned()),
    ];
    for f in &mut fields {
        if f.0 == key {
            f.1 = value.to_owned();
        }
    }
    let mut t = String::from("[[object]]\n");
    for (k, v) in fields {
        t += &format!("{k} = {v}\n");
    }
    t
}

fn refused(text: &str) -> (String, &'static str) {
    match Scene::from_toml_str(text) {
        Err(ForceError::Invalid {
            location, field, ..
        }) => (location, field),
        other => panic!("not refused as invalid: {other:?}\n{text}"),
    }
}

/// Every physical range is checked on load: a value beyond it is
/// refused naming the object and the key, the edge of the range loads.
#[test]
fn implausible_values_are_refused_naming_the_object_and_the_key() {
    for (key, bad, edge) in [
        ("stiffness_n_per_mm", "1e300", "1000.0"),
        ("stiffness_n_per_mm", "1000.001", "0.001"),
        ("damping_n_s_per_mm", "1e300", "1.0"),
        ("damping_n_s_per_mm", "1.5", "0.0"),
        ("radius_mm", "1e300", "1000.0"),
        ("radius_mm", "1000.5", "0.01"),
        ("center_mm", "[30.0, 1e300, 0.0]", "[1000.0, -1000.0, 0.0]"),
        ("center_mm", "[-1000.1, 0.0, 0.0]", "[0.0, 0.0, 1000.0]"),
    ] {
        let (location, field) = refused(&ball_with(key, bad));
        assert_eq!(
            (location.as_str(), field),
            ("object ball", key),
            "{key} = {bad}"
        );
        Scene::from_toml_str(&ball_with(key, edge))
            .unwrap_or_else(|e| panic!("{key} = {edge}: {e}"));
    }
    let e = Scene::from_toml_str(&ball_with("stiffness_n_per_mm", "1e300"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("object ball: stiffness_n_per_mm") && e.contains("1000 N/mm"),
        "{e}"
    );
    let block = "[[object]]\nname = \"block\"\nshape = \"box\"\ncenter_mm = [60.0, 60.0, 0.0]\nhalf_extents_mm = [20.0, 1e300, 30.0]\nstiffness_n_per_mm = 3.0\n";
    assert_eq!(
        refused(block),
        ("object block".to_owned(), "half_extents_mm")
    );
    let handle = "[[object]]\nname = \"handle\"\nshape = \"cylinder\"\ncenter_mm = [50.0, 35.0, -20.0]\naxis = [0.0, 0.0, 1.0]\nradius_mm = 15.0\nhalf_length_mm = 2000.0\nstiffness_n_per_mm = 2.0\n";
    assert_eq!(
        refused(handle),
        ("object handle".to_owned(), "half_length_mm")
    );
    // The same ranges hold for an object built in code (a client's scene_add).
    let mut o = Scene::from_toml_str(&ball_with("radius_mm", "30.0"))
        .unwrap()
        .objects
        .remove(0);
    o.stiffness_n_per_mm = 5e3;
    assert!(matches!(
        Scene::new(vec![o]),
        Err(ForceError::Invalid {
            field: "stiffness_n_per_mm",
            ..
        })
    ));
}

/// The shipped scene (`examples/scenes/sphere.toml`, the built-in default)
/// loads.
#[test]
fn the_shipped_scene_loads() {
    assert_eq!(
        Scene::from_toml_str(SPHERE_SCENE_TOML)
            .unwrap()
            .objects
            .len(),
        1
    );
}
