//! The OSC decoder never panics, whatever the bytes or messages (the fuzz
//! target `haptics_osc` searches further; this runs on every test run).

use exoglove_live::haptics_osc::decode_osc;
use proptest::prelude::*;

proptest! {
    #[test]
    fn osc_decoding_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let out = decode_osc(&bytes);
        prop_assert!(out.len() <= exoglove_live::haptics_osc::MAX_BUNDLE_MESSAGES + 1);
    }

    #[test]
    fn osc_messages_never_panic(addr in "/exoglove/haptics/[a-z_]{0,12}(/[a-z.]{0,8}){0,3}", f in any::<f32>(), i in any::<i32>(), s in ".{0,20}") {
        use rosc::{OscMessage, OscPacket, OscType};
        for args in [vec![], vec![OscType::String(s.clone())], vec![OscType::String("tok".into()), OscType::Float(f), OscType::Int(i)], vec![OscType::String("tok".into()), OscType::String(s.clone()), OscType::Int(i), OscType::Float(f)]] {
            let p = OscPacket::Message(OscMessage { addr: addr.clone(), args });
            if let Ok(b) = rosc::encoder::encode(&p) {
                let _ = decode_osc(&b);
            }
        }
    }
}
