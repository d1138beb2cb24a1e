//! A scene is bounded: at most `MAX_SCENE_OBJECTS` objects, refused at once
//! beyond (before the cap, 100 000 objects took two minutes to load because
//! the duplicate-name check compared every pair).

use exoglove_force::{ForceError, MAX_SCENE_OBJECTS, Scene, SceneObject, Shape};
use std::fmt::Write;
use std::time::{Duration, Instant};

fn scene_toml(n: usize) -> String {
    let mut s = String::new();
    for i in 0..n {
        write!(
            s,
            "[[object]]\nname = \"ball {i}\"\nshape = \"sphere\"\ncenter_mm = [{x}.0, 500.0, 0.0]\nradius_mm = 1.0\nstiffness_n_per_mm = 1.0\n\n",
            x = i % 1000
        )
        .unwrap();
    }
    s
}

fn ball(name: String) -> SceneObject {
    SceneObject {
        name,
        shape: Shape::Sphere {
            center_mm: [0.0, 500.0, 0.0],
            radius_mm: 1.0,
        },
        stiffness_n_per_mm: 1.0,
        damping_n_s_per_mm: 0.0,
    }
}

#[test]
fn a_scene_at_the_cap_loads_and_one_more_is_refused_naming_the_cap() {
    let s = Scene::from_toml_str(&scene_toml(MAX_SCENE_OBJECTS)).unwrap();
    assert_eq!(s.objects.len(), MAX_SCENE_OBJECTS);
    let err = Scene::from_toml_str(&scene_toml(MAX_SCENE_OBJECTS + 1)).unwrap_err();
    assert_eq!(
        err,
        ForceError::TooMany {
            what: "scene objects",
            count: MAX_SCENE_OBJECTS + 1,
            max: MAX_SCENE_OBJECTS
        }
    );
    assert!(
        err.to_string().contains(&MAX_SCENE_OBJECTS.to_string()),
        "{err}"
    );
}

#[test]
fn the_cap_counts_inline_objects_too() {
    // `object = [{...}, ...]` has no `[[object]]` header: the count after
    // parsing catches it.
    let one = r#"{ name = "b", shape = "sphere", center_mm = [0.0, 500.0, 0.0], radius_mm = 1.0, stiffness_n_per_mm = 1.0 }"#;
    let many: Vec<String> = (0..=MAX_SCENE_OBJECTS)
        .map(|i| one.replace("\"b\"", &format!("\"b{i}\"")))
        .collect();
    let text = format!("object = [{}]\n", many.join(", "));
    let err = Scene::from_toml_str(&text).unwrap_err();
    assert!(matches!(err, ForceError::TooMany { count, .. } if count == MAX_SCENE_OBJECTS + 1));
}

#[test]
fn a_hundred_thousand_objects_are_refused_at_once() {
    let text = scene_toml(100_000);
    let t = Instant::now();
    let err = Scene::from_toml_str(&text).unwrap_err();
    assert!(
        matches!(err, ForceError::TooMany { count: 100_000, .. }),
        "{err}"
    );
    // Generous: it took 121 s before the cap; a linear scan is milliseconds.
    assert!(t.elapsed() < Duration::from_secs(20), "{:?}", t.elapsed());
    // The same through the constructor.
    let objects: Vec<SceneObject> = (0..100_000).map(|i| ball(format!("b{i}"))).collect();
    assert!(matches!(
        Scene::new(objects),
        Err(ForceError::TooMany { count: 100_000, .. })
    ));
}

#[test]
fn a_duplicate_name_is_found_anywhere_in_a_full_scene() {
    let mut objects: Vec<SceneObject> = (0..MAX_SCENE_OBJECTS - 1)
        .map(|i| ball(format!("b{i}")))
        .collect();
    objects.push(ball("b0".into()));
    assert_eq!(
        Scene::new(objects).unwrap_err(),
        ForceError::Duplicate {
            what: "object name",
            value: "b0".into()
        }
    );
}
