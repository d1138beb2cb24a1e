//! What a newcomer meets in the first hour, through the real binary: ports
//! checked before the startup calibration, a latch that says what it means,
//! a closed pipe that ends quietly, completions and a manual page, `--json`
//! summaries, and a per-hand profile named when a one-glove run cannot use
//! it.

mod support;

use serde_json::Value;
use std::path::Path;
use std::process::Stdio;
use support::{command, exoglove, start_sim, stderr, stdout};

#[test]
fn a_taken_haptics_port_is_refused_before_the_startup_calibration() {
    let taken = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap().to_string();
    let o = exoglove(&[
        "run",
        "--device",
        "sim",
        "--no-web",
        "--force-feedback",
        "--haptics-in",
        &addr,
        "--duration",
        "30",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("--haptics-in") && e.contains(&addr), "{e}");
    assert!(!e.contains("calibrating") && !e.contains("posture"), "{e}");
    // The same for --osc-in.
    let port = addr.rsplit(':').next().unwrap();
    let o = exoglove(&[
        "run",
        "--device",
        "sim",
        "--no-web",
        "--force-feedback",
        "--osc-in",
        port,
        "--duration",
        "30",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--osc-in") && !stderr(&o).contains("calibrating"));
}

#[test]
fn a_bad_scene_is_refused_before_the_startup_calibration() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("dup.toml");
    std::fs::write(
        &scene,
        "[[object]]\nname = \"ball\"\nshape = \"sphere\"\nradius_mm = 30.0\nradius_mm = 40.0\ncenter_mm = [0.0, 60.0, 0.0]\nstiffness_n_per_mm = 2.0\n",
    )
    .unwrap();
    let o = command()
        .args([
            "run",
            "--device",
            "sim",
            "--no-web",
            "--force-feedback",
            "--duration",
            "30",
            "--scene",
        ])
        .arg(&scene)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("dup.toml") && e.contains("duplicate key"), "{e}");
    assert!(!e.contains("calibrating") && !e.contains("sim: "), "{e}");
}

#[test]
fn a_plain_run_says_its_latch_is_its_own_and_its_summary_is_json() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("r.csv");
    let o = command()
        .args([
            "run",
            "--device",
            "sim",
            "--no-web",
            "--duration",
            "2",
            "--json",
            "--record",
        ])
        .arg(&rec)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    let status: Vec<&str> = e.lines().filter(|l| l.starts_with("status:")).collect();
    assert!(!status.is_empty(), "{e}");
    // Without force feedback the latch is the startup calibration's own.
    assert!(
        status.iter().all(|l| !l.contains("STOP LATCHED")),
        "{status:?}"
    );
    assert!(
        status
            .iter()
            .any(|l| l.contains("glove: latched (force feedback off)")),
        "{status:?}"
    );
    // stdout is one JSON document; the calibration table went to stderr.
    let summary: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let glove = &summary["gloves"][0];
    assert!(glove["published"].as_u64().unwrap() > 0, "{summary}");
    assert_eq!(glove["device"], "sim");
    assert!(glove["error"].is_null());
    assert!(e.contains("E_max_deg"), "{e}");
    // The recording replays with a JSON outcome.
    let o = command()
        .arg("replay")
        .arg(&rec)
        .args(["--speed", "inf", "--udp-out", "127.0.0.1:9", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let replayed: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(replayed["replayed"], glove["published"], "{replayed}");
}

#[test]
fn stop_answers_in_json_when_asked() {
    let (_sim, device) = start_sim(["--udp", "127.0.0.1:0", "--duration-s", "60"]);
    let o = exoglove(&["stop", "--device", &device, "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["device"], device.as_str());
    let v = &v["stopped"];
    assert!(
        v["confirmed"] == "acked" || v["confirmed"] == "latched_in_sample",
        "{v}"
    );
    // Straight to the simulator's UDP port: no run owns it.
    assert_eq!(v["link"].as_str(), Some(device.as_str()), "{v}");
    assert!(v["waited_ms"].as_f64().is_some(), "{v}");
}

#[test]
fn a_closed_stdout_or_stderr_ends_quietly() {
    // `exoglove ... 2>&1 | head`: the reader goes away at once.
    for args in [
        &["run", "--device", "sim", "--no-web", "--duration", "1"][..],
        &[
            "model",
            "--l1-mm",
            "30",
            "--h-mm",
            "24.9985,8.3405,22.2694,10.2989",
            "--table",
        ][..],
        &["completions", "bash"][..],
    ] {
        let mut child = command()
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        drop(child.stderr.take());
        let status = child.wait().unwrap();
        assert_ne!(status.code(), Some(101), "{args:?} panicked");
        assert!(status.success(), "{args:?}: {status:?}");
    }
}

#[test]
fn completions_and_the_manual_page_are_generated_and_the_page_is_checked_in() {
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let o = exoglove(&["completions", shell]);
        assert!(o.status.success(), "{shell}: {}", stderr(&o));
        let text = stdout(&o);
        assert!(
            text.contains("exoglove") && text.contains("calibrate"),
            "{shell}"
        );
    }
    assert_eq!(exoglove(&["completions", "tcsh"]).status.code(), Some(2));
    let page = stdout(&exoglove(&["man"]));
    assert!(page.contains(".TH exoglove 1") && page.contains("calibrate"));
    let checked_in = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../docs/man/exoglove.1");
    assert_eq!(
        std::fs::read_to_string(&checked_in).unwrap(),
        page,
        "docs/man/exoglove.1 is stale: regenerate it with `exoglove man > docs/man/exoglove.1`"
    );
}

#[test]
fn a_one_glove_run_names_the_per_hand_profiles_it_found() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let o = exoglove(&[
        "calibrate",
        "--device",
        "sim",
        "--user",
        "ada",
        "--hand",
        "left",
        "--profile-dir",
        d,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = exoglove(&[
        "run",
        "--device",
        "sim",
        "--no-web",
        "--user",
        "ada",
        "--profile-dir",
        d,
        "--duration",
        "5",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("left:") && e.contains("hands"), "{e}");
    assert!(e.contains("--profile") && e.contains("--hands"), "{e}");
    assert!(!e.contains("calibrating"), "{e}");
}
