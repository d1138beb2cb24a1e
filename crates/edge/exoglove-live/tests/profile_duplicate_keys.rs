//! A profile with a key twice in one object is refused, naming the file
//! and the key, instead of taking the last value silently.

use exoglove_live::ProfileError;
use exoglove_live::profile::{PROFILE_VERSION, Profile};
use std::path::Path;

fn text(joint_extra: &str, top_extra: &str) -> String {
    format!(
        r#"{{
  "profile_version": {PROFILE_VERSION},
  "user": "frank",{top_extra}
  "device_id": "00000000c0ffee00",
  "firmware": "1.2.3",
  "software_version": "0.1.0",
  "created": "2025-11-20T10:00:00Z",
  "glove": "g",
  "joints": [
    {{
      "name": "index.pip",
      "method": "optimal",
      "l1_mm": 30.0,{joint_extra}
      "h_mm": [22.4364, 7.0564, 24.9915, 10.5156],
      "r1_mm": 1.0, "r2_mm": 1.0, "phi_deg": 1.0,
      "e_max_deg": 0.1, "e_rms_deg": 0.05,
      "residuals_deg": [], "postures_theta_deg": [], "postures_alpha_deg": [],
      "h_range_mm": [[1,2],[1,2],[1,2],[1,2]]
    }}
  ]
}}"#
    )
}

fn load(text: &str) -> Result<Profile, ProfileError> {
    Profile::from_json_str(text, Path::new("/profiles/frank.json"))
}

#[test]
fn a_duplicate_key_is_refused_naming_the_file_and_the_key() {
    let e = load(&text("", "\n  \"user\": \"mallory\",")).unwrap_err();
    let ProfileError::DuplicateKey { key, at, .. } = &e else {
        panic!("{e:?}")
    };
    assert_eq!(key, "user");
    assert_eq!(at, "the top-level object");
    let msg = e.to_string();
    assert!(
        msg.contains("/profiles/frank.json") && msg.contains("`user`"),
        "{msg}"
    );

    let e = load(&text("\n      \"l1_mm\": 31.0,", "")).unwrap_err();
    let ProfileError::DuplicateKey { key, at, line, .. } = &e else {
        panic!("{e:?}")
    };
    assert_eq!(key, "l1_mm");
    assert_eq!(at, "`joints[0]`");
    assert_eq!(*line, 14, "the line of the second l1_mm");
    assert!(e.to_string().contains("/profiles/frank.json"), "{e}");
}

#[test]
fn without_the_repeat_the_same_text_gets_past_the_key_check() {
    // (The made-up geometry is then refused for what it is, not for a key.)
    let e = load(&text("", "")).unwrap_err();
    assert!(!matches!(e, ProfileError::DuplicateKey { .. }), "{e}");
}
