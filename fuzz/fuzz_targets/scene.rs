//! Any text fed to the scene loader gives a scene or an error, never a
//! panic; every scene it accepts validates, and its objects answer distance
//! queries with numbers (never NaN).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(scene) = exoglove_force::Scene::from_toml_str(text)
    {
        scene.validate().expect("an accepted scene validates");
        for name in scene.hand.finger_names() {
            let f = scene.hand.finger(name).expect("a listed finger");
            f.validated(name).expect("an accepted finger layout validates");
        }
        for o in &scene.objects {
            let c = o.shape.center_mm();
            for p in [c, [c[0] + 1.0, c[1] - 2.0, c[2] + 3.0], [0.0, 0.0, 0.0]] {
                let d = o.shape.signed_distance_mm(p);
                assert!(!d.is_nan(), "{}: distance {d}", o.name);
            }
            assert!(!o.shape.bounding_radius_mm().is_nan());
        }
    }
});
