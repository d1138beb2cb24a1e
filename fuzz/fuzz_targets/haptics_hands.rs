//! Any bytes as a haptics command to a two-glove run (JSON lines, and the
//! same bytes as an OSC packet) give answers, never a panic; an accepted
//! command never asks a force past either hand's limit.
#![no_main]
use exoglove_core::JointName;
use exoglove_force::ClientForce;
use exoglove_haptics::hands::PerHand;
use exoglove_haptics::{Haptics, JointInfo};
use exoglove_live::haptics::HapticsHub;
use exoglove_live::haptics_hands::HandsRouter;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let hubs = PerHand::from_fn(|_| {
        let hub = HapticsHub::default();
        let joints = ["index.mp", "index.pip"]
            .iter()
            .filter_map(|n| JointName::parse(n))
            .map(|name| JointInfo {
                name,
                max_force_n: 12.0,
                max_torque_nmm: 300.0,
            })
            .collect();
        hub.install(Haptics::new(joints, Some("tok".into())));
        hub.set_time(1_000);
        hub
    });
    let r = HandsRouter::with_hubs(hubs);
    let _ = r.handle("fuzz", br#"{"op":"claim","client":"f","token":"tok"}"#);
    for line in data.split(|&b| b == b'\n').take(8) {
        let _ = r.handle("fuzz", line);
    }
    let _ = r.handle_osc("fuzz", data);
    for (_, hub) in r.hubs().iter() {
        hub.with(|h| {
            for o in h.overrides() {
                if let Some(ClientForce::Newtons(f)) = o.force {
                    assert!(f.is_finite() && (0.0..=12.0).contains(&f), "{f}");
                }
            }
        });
    }
});
