//! Hostile input to the request checks: any bytes, any Host, any Origin,
//! any token, any rate give an answer (never a panic), and what is accepted
//! is within the limits and on the allow-list.

use exoglove_server::request::{
    self, MAX_BODY_BYTES, MAX_POSTURES_PER_JOINT, MAX_RATE_HZ, MAX_SAMPLES_PER_POSTURE, MIN_RATE_HZ,
};
use exoglove_server::{HostPolicy, RequestError, Token};
use proptest::prelude::*;

/// The Host values a server on 127.0.0.1:8080 answers to, lowercased.
const ALLOWED: &[&str] = &["localhost:8080", "127.0.0.1:8080", "[::1]:8080"];

fn policy() -> HostPolicy {
    HostPolicy::for_bound("127.0.0.1:8080".parse().unwrap())
}

/// Strings near the allowed ones: an allowed host with noise around it.
fn near_host() -> impl Strategy<Value = String> {
    (
        prop::sample::select(ALLOWED.to_vec()),
        "[a-zA-Z0-9.:\\[\\]@/ -]{0,6}",
        "[a-zA-Z0-9.:\\[\\]@/ -]{0,6}",
    )
        .prop_map(|(h, a, b)| format!("{a}{h}{b}"))
}

proptest! {
    #[test]
    fn only_the_allowed_hosts_pass(host in prop_oneof![near_host(), ".{0,40}"]) {
        let ok = policy().allows_host(&host);
        prop_assert_eq!(ok, ALLOWED.contains(&host.to_ascii_lowercase().as_str()), "{}", host);
        // An origin is http:// and an allowed host, nothing else.
        let origin_ok = policy().allows_origin(&format!("http://{host}"));
        prop_assert_eq!(origin_ok, ok);
        prop_assert!(!policy().allows_origin(&host) || host.to_ascii_lowercase().starts_with("http://"));
    }

    #[test]
    fn a_token_matches_itself_only(a in any::<[u8; 16]>(), b in any::<[u8; 16]>(), junk in ".{0,40}") {
        let ta = Token::from_bytes(a);
        let tb = Token::from_bytes(b);
        prop_assert!(ta.matches(ta.as_hex().as_bytes()));
        prop_assert_eq!(ta.matches(tb.as_hex().as_bytes()), a == b);
        prop_assert_eq!(ta.matches(junk.as_bytes()), junk == ta.as_hex());
    }

    #[test]
    fn any_body_is_decoded_or_refused_within_the_caps(body in prop::collection::vec(any::<u8>(), 0..512)) {
        if let Ok(req) = request::decode_calibrate(&body) {
            prop_assert!(!req.joints.is_empty());
        }
        let _ = request::decode_save_profile(&body);
        let _ = request::decode_sim_place(&body);
        let _ = request::decode_force_pause(&body);
    }

    #[test]
    fn calibration_requests_are_refused_over_the_caps(
        postures in 1usize..24,
        samples in 1usize..2100,
        alpha in -1e3f64..1e3,
    ) {
        let posture = serde_json::json!({"theta_deg": 30.0, "alpha_deg": vec![alpha; samples]});
        let body = serde_json::to_vec(&serde_json::json!({"joints": {"index.pip": vec![posture; postures]}})).unwrap();
        match request::decode_calibrate(&body) {
            Ok(req) => {
                prop_assert!(body.len() <= MAX_BODY_BYTES);
                prop_assert!(postures <= MAX_POSTURES_PER_JOINT && samples <= MAX_SAMPLES_PER_POSTURE);
                prop_assert_eq!(req.joints["index.pip"].len(), postures);
            }
            Err(e @ RequestError::OverCap { .. }) => {
                prop_assert!(postures > MAX_POSTURES_PER_JOINT || samples > MAX_SAMPLES_PER_POSTURE);
                prop_assert_eq!(e.status_code(), 422);
                prop_assert!(e.to_string().contains("index.pip"));
            }
            Err(e @ RequestError::TooLarge { .. }) => {
                prop_assert!(body.len() > MAX_BODY_BYTES);
                prop_assert_eq!(e.status_code(), 413);
            }
            Err(e) => prop_assert!(false, "{}", e),
        }
    }

    #[test]
    fn any_rate_gives_an_interval_or_a_400(r in prop_oneof![any::<f64>(), 1e-320f64..1e-3, 1e-3f64..2e4]) {
        match request::rate_interval(Some(r)) {
            Ok(Some(d)) => {
                prop_assert!((MIN_RATE_HZ..=MAX_RATE_HZ).contains(&r));
                prop_assert!(d.as_secs_f64() > 0.0);
            }
            Ok(None) => prop_assert!(false, "a rate was given"),
            Err(e) => {
                prop_assert!(!(r.is_finite() && (MIN_RATE_HZ..=MAX_RATE_HZ).contains(&r)), "{}", r);
                prop_assert_eq!(e.status_code(), 400);
                prop_assert!(e.to_string().contains("max_rate_hz"));
            }
        }
    }
}

#[test]
fn a_body_that_repeats_a_key_at_any_depth_is_refused_as_bad_json_is() {
    type Decode = fn(&[u8]) -> Result<(), RequestError>;
    let cases: &[(&str, Decode, &str, &str)] = &[
        (
            "force/pause",
            |b| request::decode_force_pause(b).map(drop),
            r#"{"for_s":0,"for_s":30}"#,
            "for_s",
        ),
        (
            "profile",
            |b| request::decode_save_profile(b).map(drop),
            r#"{"user":"ada","user":"../x"}"#,
            "user",
        ),
        (
            "sim/place",
            |b| request::decode_sim_place(b).map(drop),
            r#"{"block_deg":30,"block_deg":30}"#,
            "block_deg",
        ),
        (
            "calibrate",
            |b| request::decode_calibrate(b).map(drop),
            r#"{"joints":{"index.pip":[{"theta_deg":0,"alpha_deg":[34.4]}],"index.pip":[{"theta_deg":9,"alpha_deg":[40]}]}}"#,
            "index.pip",
        ),
        (
            "calibrate",
            |b| request::decode_calibrate(b).map(drop),
            r#"{"joints":{"index.pip":[{"theta_deg":0,"alpha_deg":[34.4],"theta_deg":5}]}}"#,
            "theta_deg",
        ),
        ("rearm", request::decode_rearm, r#"{"a":{},"a":{}}"#, "a"),
    ];
    for (route, decode, body, key) in cases {
        let e = decode(body.as_bytes()).unwrap_err();
        assert!(
            matches!(e, RequestError::DuplicateKey { .. }),
            "{body}: {e:?}"
        );
        assert_eq!(e.status_code(), 400, "{body}");
        let text = e.to_string();
        assert!(
            text.starts_with(&format!("{route}: the body is not a valid request: "))
                && text.contains(&format!("duplicate key \"{key}\"")),
            "{text}"
        );
        // The same shape as bad JSON's.
        let bad = decode(b"{\"for_s\":").unwrap_err();
        assert!(matches!(bad, RequestError::Malformed { .. }), "{bad:?}");
        assert_eq!(bad.status_code(), 400);
    }
    // Without the repeat, each is accepted.
    request::decode_force_pause(br#"{"for_s":30}"#).unwrap();
    request::decode_rearm(b"{}").unwrap();
    request::decode_calibrate(
        br#"{"joints":{"index.pip":[{"theta_deg":0,"alpha_deg":[34.4]},{"theta_deg":0,"alpha_deg":[34.4]}]}}"#,
    )
    .unwrap();
}
