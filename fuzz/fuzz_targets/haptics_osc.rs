//! Any bytes as an OSC packet on `--osc-in` give decoded or refused
//! messages, at most the bundle limit, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let out = exoglove_live::haptics_osc::decode_osc(data);
    assert!(out.len() <= exoglove_live::haptics_osc::MAX_BUNDLE_MESSAGES + 1);
});
