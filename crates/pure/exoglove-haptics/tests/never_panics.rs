//! The decoders never panic, whatever the bytes (the fuzz targets in fuzz/
//! search further; these run on every test run).

use exoglove_core::JointName;
use exoglove_haptics::{Haptics, JointInfo, decode};
use proptest::prelude::*;

fn haptics() -> Haptics {
    let joints = vec![JointInfo {
        name: JointName::parse("index.pip").unwrap(),
        max_force_n: 12.0,
        max_torque_nmm: 300.0,
    }];
    let mut h = Haptics::new(joints, Some("tok".into()));
    h.set_time(0);
    h
}

fn json_like() -> impl Strategy<Value = String> {
    let atom = prop_oneof![
        Just("\"op\"".to_owned()),
        Just("\"force\"".to_owned()),
        Just("\"claim\"".to_owned()),
        Just("\"joint\"".to_owned()),
        Just("\"index.pip\"".to_owned()),
        Just("\"force_n\"".to_owned()),
        Just("\"ttl_ms\"".to_owned()),
        Just("\"token\"".to_owned()),
        Just("\"tok\"".to_owned()),
        Just("\"object\"".to_owned()),
        Just("\"finger\"".to_owned()),
        Just("\"max_theta_deg\"".to_owned()),
        Just("\"scene_add\"".to_owned()),
        Just("\"curl_limit\"".to_owned()),
        any::<f64>().prop_map(|x| format!("{x:e}")),
        any::<i64>().prop_map(|x| x.to_string()),
        Just("{".to_owned()),
        Just("}".to_owned()),
        Just("[".to_owned()),
        Just("]".to_owned()),
        Just(":".to_owned()),
        Just(",".to_owned()),
        Just("null".to_owned()),
        Just("true".to_owned()),
    ];
    proptest::collection::vec(atom, 0..40).prop_map(|v| v.concat())
}

proptest! {
    #[test]
    fn json_decoding_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let _ = decode(&bytes);
        let mut h = haptics();
        let _ = h.handle("a", &bytes).to_json();
    }

    #[test]
    fn json_like_text_never_panics_and_never_exceeds_limits(text in json_like(), t in 0u64..10_000_000) {
        let mut h = haptics();
        h.set_time(t);
        let _ = h.handle("a", br#"{"op":"claim","client":"c","token":"tok"}"#);
        let ack = h.handle("a", text.as_bytes());
        let _ = ack.to_json();
        for o in h.overrides() {
            if let Some(exoglove_force::ClientForce::Newtons(f)) = o.force {
                prop_assert!(f.is_finite() && (0.0..=12.0).contains(&f));
            }
        }
    }

}
