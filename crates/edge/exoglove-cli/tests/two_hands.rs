//! Two simulated gloves in one `exoglove run --hands FILE`, received over
//! one UDP stream.

mod support;

use std::collections::BTreeSet;
use std::process::Stdio;
use std::time::{Duration, Instant};
use support::{HapticsClient as Client, Kill, command, haptics_endpoint};

/// A hands file naming a simulated left and right glove, in `dir`.
fn both_sim(dir: &std::path::Path) -> std::path::PathBuf {
    let hands = dir.join("hands.toml");
    std::fs::write(
        &hands,
        "[[hand]]\nhand = \"left\"\ndevice = \"sim\"\n\n[[hand]]\nhand = \"right\"\ndevice = \"sim\"\n",
    )
    .unwrap();
    hands
}

#[test]
fn two_simulated_gloves_stream_both_hands_with_their_handedness() {
    let dir = tempfile::tempdir().unwrap();
    let hands = both_sim(dir.path());
    let (rx, addr) = support::udp_receiver(Duration::from_millis(100));
    let csv = dir.path().join("s.csv");
    let mut child = command()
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
    let o = command()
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
    let o = command().args(["run", "--no-web"]).output().unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--device"));
}

#[test]
fn both_profiles_of_one_user_are_saved_by_hand_and_each_hand_loads_its_own() {
    use exoglove_live::{Profile, ProfileStore};
    let dir = tempfile::tempdir().unwrap();
    let store_dir = dir.path().join("store");
    // Two wearings of one user, one per glove (`calibrate --hand`; two
    // simulated gloves of other seeds).
    let mut saved = Vec::new();
    for (hand, seed) in [("left", "3"), ("right", "4")] {
        let o = command()
            .args([
                "calibrate",
                "--device",
                "sim",
                "--user",
                "ada",
                "--hand",
                hand,
                "--seed",
                seed,
                "--profile-dir",
            ])
            .arg(&store_dir)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(
            out.contains(&format!("hands/{hand}/")),
            "saved in the hand's place: {out}"
        );
        let (path, p) = ProfileStore::new(Some(store_dir.clone()))
            .with_hand(hand)
            .unwrap()
            .latest("ada")
            .unwrap();
        saved.push((hand, p, path));
    }
    // Saving the right hand's did not touch the left hand's, and no
    // one-glove profile was written.
    let left_store = ProfileStore::new(Some(store_dir.clone()))
        .with_hand("left")
        .unwrap();
    let (_, back): (_, Profile) = left_store.latest("ada").unwrap();
    assert_eq!(back.joints, saved[0].1.joints);
    assert_eq!(left_store.history("ada").unwrap().len(), 1);
    assert_ne!(saved[0].1.joints, saved[1].1.joints, "two wearings differ");
    assert!(
        ProfileStore::new(Some(store_dir.clone()))
            .latest("ada")
            .is_err()
    );
    // `exoglove profiles` lists both hands; `--hand` shows one.
    let o = command()
        .args(["profiles", "--json", "--profile-dir"])
        .arg(&store_dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let listed: Vec<(String, String, u64)> = rows
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["user"].as_str().unwrap().to_owned(),
                r["hand"].as_str().unwrap_or("-").to_owned(),
                r["wearings"].as_u64().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        listed,
        [
            ("ada".to_owned(), "left".to_owned(), 1),
            ("ada".to_owned(), "right".to_owned(), 1)
        ]
    );
    let o = command()
        .args(["profiles", "--profile-dir"])
        .arg(&store_dir)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("ada (left)") && text.contains("ada (right)"),
        "{text}"
    );
    let o = command()
        .args([
            "profiles",
            "--user",
            "ada",
            "--hand",
            "right",
            "--profile-dir",
        ])
        .arg(&store_dir)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.starts_with("ada (right): 1 wearing(s)")
            && text.contains(&saved[1].2.display().to_string()),
        "{text}"
    );

    let hands = both_sim(dir.path());
    let (rx, addr) = support::udp_receiver(Duration::from_millis(100));
    let mut child = command()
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
                // A two-glove hello names its joints with the hand first.
                .find(|i| i["name"] == format!("{hand}.{}", j.name).as_str())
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

/// Which joints of which hand a client commands, from the stream's force
/// state (`joint_mode`), and the device time of each hand's latest sample.
#[derive(Default)]
struct Seen {
    client_joints: BTreeSet<String>,
    samples: Vec<(String, u64)>,
}

#[test]
fn haptics_commands_reach_the_hand_their_joint_names_and_no_other() {
    use std::sync::{Arc, Mutex};
    let dir = tempfile::tempdir().unwrap();
    let hands = both_sim(dir.path());
    let (rx, stream) = support::udp_receiver(Duration::from_millis(100));
    let mut child = command()
        .args(["run", "--no-web", "-q", "--force-feedback"])
        .args(["--haptics-in", "127.0.0.1:0", "--duration", "300"])
        .args(["--udp-out", &stream, "--hands"])
        .arg(&hands)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let lines = support::stderr_lines(&mut child);
    let _child = Kill(child);
    // One listener for the run: its address and token from its line.
    let line = lines.wait_for(
        Duration::from_secs(90),
        Duration::from_millis(20),
        "no haptics line",
        |l| l.starts_with("haptics:"),
    );
    assert!(line.contains("left.index.pip"), "{line}");
    let (addr, token) = haptics_endpoint(&line);
    // The stream, read by a thread: which hand's joints a client commands.
    let seen = Arc::new(Mutex::new(Seen::default()));
    let into = Arc::clone(&seen);
    std::thread::spawn(move || {
        let mut buf = vec![0u8; 65_536];
        while Arc::strong_count(&into) > 1 {
            let Ok(n) = rx.recv(&mut buf) else { continue };
            let Ok(v) = serde_json::from_slice::<serde_json::Value>(&buf[..n]) else {
                continue;
            };
            if v["type"] != "sample" {
                continue;
            }
            let Some(hand) = v["joints"]
                .as_object()
                .and_then(|j| j.keys().next())
                .and_then(|k| k.split('.').next())
                .map(str::to_owned)
            else {
                continue;
            };
            let mut s = into.lock().unwrap();
            let modes = v["force"]["joint_mode"]
                .as_array()
                .cloned()
                .unwrap_or_default();
            let names = v["force"]["joints"].as_array().cloned().unwrap_or_default();
            // The force state names its joints with the hand first.
            for (m, j) in modes.iter().zip(&names) {
                if m == "client" {
                    s.client_joints
                        .insert(j.as_str().unwrap_or_default().to_owned());
                }
            }
            s.samples
                .push((hand, v["device_time_us"].as_u64().unwrap_or_default()));
        }
    });
    let mut app = Client::new(&addr).unnumbered_answers();
    let claim = serde_json::json!({"op": "claim", "client": "two-hands", "token": token});
    // The glove may be inhibited for a while (calibrating, a stale stream on
    // a loaded machine): retry within a generous deadline.
    let t = Instant::now();
    let mut accepted = None;
    while t.elapsed() < Duration::from_secs(180) {
        let a = app.send(claim.clone());
        if a["ok"] != true {
            std::thread::sleep(Duration::from_millis(100));
            continue;
        }
        let a = app.send(serde_json::json!({"op": "force", "joint": "left.index.pip",
            "force_n": 2.0, "ttl_ms": 1000, "token": token}));
        if a["ok"] == true {
            accepted = Some(a);
            break;
        }
        assert_eq!(a["code"], "inhibited", "{a}");
        std::thread::sleep(Duration::from_millis(100));
    }
    let accepted = accepted.expect("a force on left.index.pip accepted within 180 s");
    assert!(accepted["expires_us"].as_u64().is_some(), "{accepted}");
    // Renewed until the stream shows the left joint commanded by the client.
    let t = Instant::now();
    while !seen
        .lock()
        .unwrap()
        .client_joints
        .contains("left.index.pip")
    {
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "left.index.pip never commanded by the client in the stream"
        );
        let _ = app.send(serde_json::json!({"op": "force", "joint": "left.index.pip",
            "force_n": 2.0, "ttl_ms": 1000, "token": token}));
        std::thread::sleep(Duration::from_millis(50));
    }
    // An unprefixed joint is refused, naming it and the hands.
    let a = app.send(
        serde_json::json!({"op": "force", "joint": "index.pip", "force_n": 2.0, "token": token}),
    );
    assert_eq!(a["ok"], false, "{a}");
    assert_eq!(a["code"], "unknown_joint", "{a}");
    let why = a["reason"].as_str().unwrap();
    assert!(
        why.contains("index.pip")
            && why.contains("left.index.pip")
            && why.contains("right.index.pip"),
        "{why}"
    );
    // Hostile input changes nothing: a wrong token, no token, another
    // client while this one holds both hands, garbage, an oversized datagram.
    let right = |extra: serde_json::Value| {
        let mut m = serde_json::json!({"op": "force", "joint": "right.index.pip", "force_n": 5.0});
        for (k, v) in extra.as_object().unwrap() {
            m[k] = v.clone();
        }
        m
    };
    let a = app.send(right(serde_json::json!({"token": "00"})));
    assert_eq!(a["code"], "bad_token", "{a}");
    let a = app.send(right(serde_json::json!({})));
    assert_eq!(a["code"], "bad_token", "{a}");
    let mut other = Client::new(&addr).unnumbered_answers();
    let a = other.send(right(serde_json::json!({"token": token})));
    assert_eq!(a["code"], "held", "{a}");
    let a = other.send(serde_json::json!({"op": "claim", "client": "intruder", "token": token}));
    assert_eq!(a["code"], "held", "{a}");
    other.sock.send(b"\xff\xfe not json").unwrap();
    assert_eq!(other.answer(0)["code"], "bad_json");
    let big = right(serde_json::json!({"token": token, "pad": "x".repeat(5000), "id": 99}));
    other.sock.send(big.to_string().as_bytes()).unwrap();
    assert_eq!(other.answer(99)["code"], "too_large");
    // The right hand went on streaming (device time advanced) and no client
    // ever commanded one of its joints.
    let last_right = |s: &Seen| {
        s.samples
            .iter()
            .rev()
            .find(|(h, _)| h == "right")
            .map(|x| x.1)
    };
    let before = last_right(&seen.lock().unwrap()).expect("right samples");
    let t = Instant::now();
    while last_right(&seen.lock().unwrap()) <= Some(before + 200_000) {
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "the right hand stopped streaming"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let s = seen.lock().unwrap();
    assert!(
        s.client_joints.iter().all(|j| j.starts_with("left.")),
        "{:?}",
        s.client_joints
    );
    assert_eq!(
        app.send(serde_json::json!({"op": "release", "token": token}))["ok"],
        true
    );
}
