//! Two simulated gloves in one `exoglove run --hands FILE`, received over
//! one UDP stream.

use std::collections::BTreeSet;
use std::net::UdpSocket;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn two_simulated_gloves_stream_both_hands_with_their_handedness() {
    let dir = tempfile::tempdir().unwrap();
    let hands = dir.path().join("hands.toml");
    std::fs::write(
        &hands,
        "[[hand]]\nhand = \"left\"\ndevice = \"sim\"\n\n[[hand]]\nhand = \"right\"\ndevice = \"sim\"\n",
    )
    .unwrap();
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    rx.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let addr = rx.local_addr().unwrap().to_string();
    let csv = dir.path().join("s.csv");
    let mut child = Command::new(env!("CARGO_BIN_EXE_exoglove"))
        .args([
            "run",
            "--no-web",
            "-q",
            "--duration",
            "5",
            "--skeleton",
            "openxr",
        ])
        .arg("--hands")
        .arg(&hands)
        .args(["--udp-out", &addr, "--record"])
        .arg(&csv)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut buf = vec![0u8; 65_536];
    let mut hellos = BTreeSet::new();
    let mut prefixes = BTreeSet::new();
    let mut skeleton_hands = BTreeSet::new();
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(90) && child.try_wait().unwrap().is_none() {
        let Ok(n) = rx.recv(&mut buf) else { continue };
        let v: serde_json::Value = serde_json::from_slice(&buf[..n]).unwrap();
        match v["type"].as_str() {
            Some("hello") => {
                hellos.insert(v["handedness"].as_str().unwrap().to_owned());
            }
            Some("sample") => {
                let joints = v["joints"].as_object().unwrap();
                for k in joints.keys() {
                    prefixes.insert(k.split('.').next().unwrap().to_owned());
                }
                assert!(
                    joints.keys().all(|k| k.split('.').count() == 3),
                    "{joints:?}"
                );
                skeleton_hands.insert(v["skeleton"]["handedness"].as_str().unwrap().to_owned());
            }
            _ => {}
        }
    }
    let _ = child.kill();
    let status = child.wait().unwrap();
    let both: BTreeSet<String> = ["left".to_owned(), "right".to_owned()].into();
    assert_eq!(hellos, both);
    assert_eq!(prefixes, both);
    assert_eq!(skeleton_hands, both);
    assert!(status.success(), "{status:?}");
    // One recording per hand, its sidecar naming the hand.
    for hand in ["left", "right"] {
        let rec =
            exoglove_publish::read_recording(dir.path().join(format!("s.{hand}.csv"))).unwrap();
        assert!(!rec.samples.is_empty(), "{hand}");
        let h = rec.hello.expect("sidecar");
        assert_eq!(
            serde_json::to_value(h.handedness).unwrap(),
            serde_json::json!(hand)
        );
    }
}

#[test]
fn a_hands_file_needs_one_left_and_one_right_glove() {
    let dir = tempfile::tempdir().unwrap();
    let hands = dir.path().join("hands.toml");
    std::fs::write(&hands, "[[hand]]\nhand = \"left\"\ndevice = \"sim\"\n").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_exoglove"))
        .args(["run", "--no-web", "--hands"])
        .arg(&hands)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("--hands") && e.contains("left") && e.contains("right"),
        "{e}"
    );
    let o = Command::new(env!("CARGO_BIN_EXE_exoglove"))
        .args(["run", "--no-web"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--device"));
}

#[test]
fn both_profiles_of_one_user_are_saved_by_hand_and_each_hand_loads_its_own() {
    use exoglove_live::{Profile, ProfileStore};
    let dir = tempfile::tempdir().unwrap();
    let store_dir = dir.path().join("store");
    // Two wearings of one user (two simulated calibrations, other seeds).
    let mut saved = Vec::new();
    for (hand, seed) in [("left", "3"), ("right", "4")] {
        let o = Command::new(env!("CARGO_BIN_EXE_exoglove"))
            .args([
                "calibrate",
                "--device",
                "sim",
                "--user",
                "ada",
                "--seed",
                seed,
                "--profile-dir",
            ])
            .arg(&store_dir)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let (_, p) = ProfileStore::new(Some(store_dir.clone()))
            .latest("ada")
            .unwrap();
        let path = ProfileStore::new(Some(store_dir.clone()))
            .with_hand(hand)
            .unwrap()
            .save(&p)
            .unwrap();
        saved.push((hand, p, path));
    }
    // Saving the right hand's did not touch the left hand's.
    let left_store = ProfileStore::new(Some(store_dir.clone()))
        .with_hand("left")
        .unwrap();
    let (_, back): (_, Profile) = left_store.latest("ada").unwrap();
    assert_eq!(back.joints, saved[0].1.joints);
    assert_ne!(saved[0].1.joints, saved[1].1.joints, "two wearings differ");

    let hands = dir.path().join("hands.toml");
    std::fs::write(
        &hands,
        "[[hand]]\nhand = \"left\"\ndevice = \"sim\"\n\n[[hand]]\nhand = \"right\"\ndevice = \"sim\"\n",
    )
    .unwrap();
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    rx.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let addr = rx.local_addr().unwrap().to_string();
    let mut child = Command::new(env!("CARGO_BIN_EXE_exoglove"))
        .args([
            "run",
            "--no-web",
            "--duration",
            "4",
            "--user",
            "ada",
            "--profile-dir",
        ])
        .arg(&store_dir)
        .arg("--hands")
        .arg(&hands)
        .args(["--udp-out", &addr])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut buf = vec![0u8; 65_536];
    let mut hellos = std::collections::BTreeMap::new();
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(60) && hellos.len() < 2 {
        let Ok(n) = rx.recv(&mut buf) else { continue };
        let v: serde_json::Value = serde_json::from_slice(&buf[..n]).unwrap();
        if v["type"] == "hello" {
            hellos.insert(v["handedness"].as_str().unwrap().to_owned(), v);
        }
    }
    let _ = child.kill();
    let _ = child.wait();
    for (hand, profile, _) in &saved {
        let hello = hellos
            .get(*hand)
            .unwrap_or_else(|| panic!("no {hand} hello"));
        for j in &profile.joints {
            let info = hello["joints"]
                .as_array()
                .unwrap()
                .iter()
                .find(|i| i["name"] == j.name.as_str())
                .unwrap();
            assert_eq!(info["calibrated"], true, "{hand} {}", j.name);
            let h: Vec<f64> = info["h_mm"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            assert_eq!(
                h,
                j.h_mm.to_vec(),
                "{hand} {}: the hand's own profile",
                j.name
            );
        }
    }
}

#[test]
fn haptics_commands_with_two_gloves_are_refused_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let hands = dir.path().join("hands.toml");
    std::fs::write(
        &hands,
        "[[hand]]\nhand = \"left\"\ndevice = \"sim\"\n\n[[hand]]\nhand = \"right\"\ndevice = \"sim\"\n",
    )
    .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_exoglove"))
        .args([
            "run",
            "--no-web",
            "--force-feedback",
            "--haptics-in",
            "127.0.0.1:0",
            "--hands",
        ])
        .arg(&hands)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--haptics-in") && err.contains("--hands"),
        "{err}"
    );
}
