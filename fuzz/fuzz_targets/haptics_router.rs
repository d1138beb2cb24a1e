//! Any bytes as commands of a two-glove run, to the pure two-hand router
//! (`exoglove_haptics::hands`): a route or a refusal, never a panic; routed
//! to both hands' states, an answer for every line and no accepted force
//! past either hand's limit. (The OSC decoding around it on the edge:
//! `haptics_hands`.)
#![no_main]
use exoglove_core::JointName;
use exoglove_force::ClientForce;
use exoglove_haptics::hands::{PerHand, dispatch, handle, osc_hand, route};
use exoglove_haptics::{Haptics, JointInfo};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut hands = PerHand::from_fn(|_| {
        let joints = ["index.mp", "index.pip"]
            .iter()
            .filter_map(|n| JointName::parse(n))
            .map(|name| JointInfo {
                name,
                max_force_n: 12.0,
                max_torque_nmm: 300.0,
            })
            .collect();
        let mut h = Haptics::new(joints, Some("tok".into()));
        h.set_time(1_000);
        h
    });
    let _ = handle(
        &mut hands,
        "fuzz",
        br#"{"op":"claim","client":"f","token":"tok"}"#,
    );
    for line in data.split(|&b| b == b'\n').take(8) {
        let ack = dispatch(&mut hands, "fuzz", route(line));
        assert!(!ack.to_json().is_empty());
    }
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = osc_hand(text);
    }
    for (_, h) in hands.iter() {
        for o in h.overrides() {
            if let Some(ClientForce::Newtons(f)) = o.force {
                assert!(f.is_finite() && (0.0..=12.0).contains(&f), "{f}");
            }
            if let Some(ClientForce::TorqueNmm(t)) = o.force {
                assert!(t.is_finite() && (0.0..=300.0).contains(&t), "{t}");
            }
        }
    }
});
