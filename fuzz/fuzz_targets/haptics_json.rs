//! Any bytes as a haptics command (the JSON of the UDP lines and of the
//! dashboard's WebSocket: one decoder) give an answer, never a panic; an
//! accepted command never asks a force past the joint's limit.
#![no_main]
use exoglove_core::JointName;
use exoglove_force::ClientForce;
use exoglove_haptics::{Haptics, JointInfo};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let joints = ["index.mp", "index.pip", "middle.pip"]
        .iter()
        .filter_map(|n| JointName::parse(n))
        .map(|name| JointInfo {
            name,
            max_force_n: 12.0,
            max_torque_nmm: 300.0,
        })
        .collect();
    let mut h = Haptics::new(joints, Some("tok".into()));
    h.set_time(1000);
    let _ = h.handle("fuzz", br#"{"op":"claim","client":"f","token":"tok"}"#);
    let _ = exoglove_haptics::decode(data);
    for line in data.split(|&b| b == b'\n').take(8) {
        let ack = h.handle("fuzz", line);
        assert!(!ack.to_json().is_empty());
    }
    for o in h.overrides() {
        if let Some(ClientForce::Newtons(f)) = o.force {
            assert!(f.is_finite() && (0.0..=12.0).contains(&f), "{f}");
        }
        if let Some(ClientForce::TorqueNmm(t)) = o.force {
            assert!(t.is_finite() && (0.0..=300.0).contains(&t), "{t}");
        }
    }
});
