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
