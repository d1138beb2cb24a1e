//! The dashboard's request checks: every `/api/*` body decoder and the
//! Host and Origin allow-list must return Ok or Err, never panic, and what
//! they accept must be within the limits.
#![no_main]
use exoglove_server::HostPolicy;
use exoglove_server::request::{
    self, MAX_BODY_BYTES, MAX_POSTURES_PER_JOINT, MAX_SAMPLES_PER_POSTURE,
};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(req) = request::decode_calibrate(data) {
        assert!(data.len() <= MAX_BODY_BYTES);
        for postures in req.joints.values() {
            assert!(!postures.is_empty() && postures.len() <= MAX_POSTURES_PER_JOINT);
            assert!(postures.iter().all(|p| p.alpha_deg.len() <= MAX_SAMPLES_PER_POSTURE));
        }
    }
    let _ = request::decode_save_profile(data);
    let _ = request::decode_sim_place(data);
    let _ = request::decode_force_pause(data);
    let _ = request::decode_rearm(data);
    if let Ok(text) = std::str::from_utf8(data) {
        for bound in ["127.0.0.1:8080", "0.0.0.0:8080", "[::1]:8080"] {
            let policy = HostPolicy::for_bound(bound.parse().unwrap());
            let _ = policy.allows_host(text);
            let _ = policy.allows_origin(text);
        }
        let _ = request::rate_interval(text.parse::<f64>().ok());
    }
});
