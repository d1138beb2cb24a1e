//! The muscles of the glove description through the real CLI: a bad muscle
//! is refused on load (exit 2, one line naming the muscle and the key), a
//! muscle key left in `--force-settings` points to the glove description, and
//! a glove with its own muscle runs force feedback against the simulator.

mod support;

use std::path::PathBuf;
use support::{command, stderr};

/// A scratch file `name` with `text`, unique to this test process.
fn scratch(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("exoglove-glove-muscles-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The shipped glove with `extra` appended.
fn glove_with(name: &str, extra: &str) -> PathBuf {
    let base = exoglove_glove::description::DEFAULT_GLOVE_TOML;
    scratch(name, &format!("{base}\n{extra}"))
}

#[test]
fn a_bad_muscle_in_the_glove_description_is_refused_naming_muscle_and_key() {
    for (extra, needles) in [
        (
            "[[muscle]]\njoint = \"index.pip\"\nresting_length_mm = -120.0\n",
            ["muscle index.pip", "resting_length_mm"],
        ),
        (
            "[[muscle]]\njoint = \"ring.pip\"\nmax_force_n = 5.0\n",
            ["muscle ring.pip", "joint"],
        ),
        (
            "[[muscle]]\njoint = \"index.mp\"\n[[muscle]]\njoint = \"index.mp\"\n",
            ["[[muscle]] joint", "index.mp"],
        ),
    ] {
        let glove = glove_with("bad.toml", extra);
        let o = command()
            .args([
                "run",
                "--device",
                "sim",
                "--no-web",
                "--duration",
                "1",
                "--glove",
            ])
            .arg(&glove)
            .output()
            .unwrap();
        let _ = std::fs::remove_file(&glove);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{extra}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        for n in needles {
            assert!(err.contains(n), "{n}: {err}");
        }
    }
}

#[test]
fn a_muscle_key_in_force_settings_points_to_the_glove_description() {
    let settings = scratch("force.toml", "[muscle]\ndiameter_mm = 8.0\n");
    let o = command()
        .args([
            "run",
            "--device",
            "sim",
            "--no-web",
            "--quiet",
            "--duration",
            "1",
            "--force-feedback",
            "--force-settings",
        ])
        .arg(&settings)
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&settings);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("diameter_mm") && err.contains("glove description"),
        "{err}"
    );
}

#[test]
fn a_glove_with_its_own_muscle_runs_force_feedback() {
    let glove = glove_with(
        "custom.toml",
        "[[muscle]]\njoint = \"index.mp\"\ndiameter_mm = 8.0\nbraid_angle_deg = 22.0\nmax_force_n = 10.0\n",
    );
    let o = command()
        .args([
            "run",
            "--device",
            "sim",
            "--no-web",
            "--quiet",
            "--duration",
            "1",
            "--script",
            "grasp",
            "--force-feedback",
            "--glove",
        ])
        .arg(&glove)
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&glove);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}\n{out}", stderr(&o));
    assert!(out.contains("published"), "{out}");
}
