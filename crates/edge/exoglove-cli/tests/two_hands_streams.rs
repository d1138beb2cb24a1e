//! Two simulated gloves in one `exoglove run --hands FILE`, both hands'
//! datagram streams on one target each: every message names its hand, the
//! same way on UDP JSON and on OSC.

use exoglove_publish::{HandedMessage, Message};
use std::collections::{BTreeMap, BTreeSet};
use std::net::UdpSocket;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// What one hand's UDP JSON stream showed.
#[derive(Default, Debug)]
struct Seen {
    hellos: usize,
    statuses: usize,
    samples: usize,
    /// The names of the latest hello's joints, in its order.
    hello_joints: Vec<String>,
    /// Every sample's joint names.
    sample_joints: BTreeSet<String>,
    /// Every sample's `force.joints`, as a list.
    force_joints: BTreeSet<Vec<String>>,
    handedness: BTreeSet<String>,
}

/// The addresses of the OSC messages in a packet (a message, or a bundle
/// of them, nested or not). OSC strings end in a NUL and are padded to
/// 4 bytes; a bundle is `#bundle`, a time tag, then sized elements.
fn osc_addresses(p: &[u8], out: &mut Vec<String>) {
    if let Some(rest) = p.strip_prefix(b"#bundle\0") {
        let mut i = 8; // the time tag
        while i + 4 <= rest.len() {
            let n = u32::from_be_bytes(rest[i..i + 4].try_into().unwrap()) as usize;
            let end = (i + 4 + n).min(rest.len());
            osc_addresses(&rest[i + 4..end], out);
            i = end;
        }
    } else if let Some(nul) = p.iter().position(|&b| b == 0) {
        out.push(String::from_utf8_lossy(&p[..nul]).into_owned());
    }
}

#[test]
fn every_message_of_a_two_glove_run_names_its_hand_on_udp_json_and_osc() {
    let dir = tempfile::tempdir().unwrap();
    let hands = dir.path().join("hands.toml");
    std::fs::write(
        &hands,
        "[[hand]]\nhand = \"left\"\ndevice = \"sim\"\n\n[[hand]]\nhand = \"right\"\ndevice = \"sim\"\n",
    )
    .unwrap();
    let udp = UdpSocket::bind("127.0.0.1:0").unwrap();
    let osc = UdpSocket::bind("127.0.0.1:0").unwrap();
    for s in [&udp, &osc] {
        s.set_read_timeout(Some(Duration::from_millis(50))).unwrap();
    }
    let mut child = Command::new(env!("CARGO_BIN_EXE_exoglove"))
        .args(["run", "--no-web", "-q", "--force-feedback"])
        .args(["--duration", "6", "--hands"])
        .arg(&hands)
        .args(["--udp-out", &udp.local_addr().unwrap().to_string()])
        .args(["--osc", &osc.local_addr().unwrap().to_string()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut buf = vec![0u8; 65_536];
    let mut seen: BTreeMap<String, Seen> = BTreeMap::new();
    let mut unhanded = Vec::new();
    let mut osc_addrs = BTreeSet::new();
    let t = Instant::now();
    // Generous: both gloves calibrate first, on a loaded machine.
    while t.elapsed() < Duration::from_secs(120) && child.try_wait().unwrap().is_none() {
        if let Ok(n) = udp.recv(&mut buf) {
            let line = std::str::from_utf8(&buf[..n]).unwrap().trim_end();
            let m = HandedMessage::from_json(line).unwrap_or_else(|e| panic!("{e}: {line}"));
            let Some(hand) = m.hand else {
                unhanded.push(line.to_owned());
                continue;
            };
            assert!(
                line.starts_with(&format!(r#"{{"hand":"{hand}","type":"#)),
                "the hand comes first: {line}"
            );
            let s = seen.entry(hand.as_str().to_owned()).or_default();
            match m.message {
                Message::Hello(h) => {
                    s.hellos += 1;
                    s.hello_joints = h.joints.iter().map(|j| j.name.clone()).collect();
                    s.handedness
                        .insert(h.handedness.map_or("-", |x| x.as_str()).to_owned());
                }
                Message::Status(_) => s.statuses += 1,
                Message::Sample(x) => {
                    s.samples += 1;
                    s.sample_joints.extend(x.joints.keys().cloned());
                    if let Some(f) = x.force {
                        s.force_joints.insert(f.joints);
                    }
                }
            }
        }
        if let Ok(n) = osc.recv(&mut buf) {
            let mut addrs = Vec::new();
            osc_addresses(&buf[..n], &mut addrs);
            osc_addrs.extend(addrs);
        }
    }
    let _ = child.kill();
    let _ = child.wait();
    assert!(unhanded.is_empty(), "messages without a hand: {unhanded:?}");
    assert_eq!(
        seen.keys().map(String::as_str).collect::<Vec<_>>(),
        ["left", "right"],
        "{seen:?}"
    );
    for (hand, s) in &seen {
        assert!(
            s.hellos > 0 && s.statuses > 0 && s.samples > 0,
            "{hand}: {s:?}"
        );
        assert_eq!(s.handedness, BTreeSet::from([hand.clone()]), "{hand}");
        // The hello's joints are the samples' joints, named with the hand.
        assert!(
            s.hello_joints
                .iter()
                .all(|j| j.starts_with(&format!("{hand}."))),
            "{hand}: {:?}",
            s.hello_joints
        );
        let named: BTreeSet<String> = s.hello_joints.iter().cloned().collect();
        assert_eq!(named, s.sample_joints, "{hand}");
        // The force state names the same joints, in the hello's order.
        assert_eq!(
            s.force_joints,
            BTreeSet::from([s.hello_joints.clone()]),
            "{hand}"
        );
    }
    // OSC: every address names the hand, both hands send frames, joints,
    // forces, hello and status.
    assert!(
        osc_addrs
            .iter()
            .all(|a| a.starts_with("/exoglove/left/") || a.starts_with("/exoglove/right/")),
        "{osc_addrs:?}"
    );
    for hand in ["left", "right"] {
        for a in [
            "frame",
            "hello",
            "status",
            "index/pip",
            "index/pip/ok",
            "force/0",
        ] {
            let want = format!("/exoglove/{hand}/{a}");
            assert!(osc_addrs.contains(&want), "no {want} in {osc_addrs:?}");
        }
    }
}
