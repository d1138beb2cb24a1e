//! Any bytes as an OSC packet on `--osc-in` give decoded or refused
//! messages, at least one answer and at most the bundle limit, never a
//! panic; a packet that does not decode whole gets exactly one refusal
//! (`bad_osc`, `too_large`) and applies nothing.
#![no_main]
use exoglove_haptics::Code;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let out = exoglove_live::haptics_osc::decode_osc(data);
    assert!(!out.is_empty(), "every packet is answered");
    assert!(out.len() <= exoglove_live::haptics_osc::MAX_BUNDLE_MESSAGES + 1);
    if let [Err(r)] = out.as_slice() {
        assert!(!r.reason.is_empty());
    }
    for r in out.iter().filter_map(|m| m.as_ref().err()) {
        if r.code == Code::BadOsc {
            assert_eq!(out.len(), 1, "a malformed packet is refused whole");
        }
    }
});
