//! `exoglove profiles`: the users and wearings of a profile store, as a user
//! would see them, from profiles written by the library's own `ProfileStore`.

mod support;

use exoglove_calib::{Bounds, JointProblem, Method, Options, Posture, calibrate_joint};
use exoglove_core::Angle;
use exoglove_live::profile::{JointProfile, PROFILE_VERSION, Profile, ProfileStore};
use serde_json::Value;
use std::collections::BTreeMap;
use support::exoglove;

/// The paper's index PIP postures, with `shift_deg` added to every alpha.
fn joint(shift_deg: f64) -> JointProfile {
    let posture = |t: f64, a: f64| Posture {
        theta: Angle::from_deg(t),
        alpha_samples: vec![Angle::from_deg(a + shift_deg)],
    };
    let p = JointProblem {
        name: "index.pip".into(),
        l1_mm: 30.0,
        postures: vec![
            posture(0.0, 34.43),
            posture(30.0, 58.34),
            posture(60.0, 81.04),
            posture(90.0, 100.01),
        ],
        bounds: Bounds::PAPER_INDEX_PIP,
        relations: Vec::new(),
        nominal_mm: None,
    };
    JointProfile::from_calibration(
        &calibrate_joint(&p, &Method::Optimal, &Options::default()).unwrap(),
    )
}

fn profile(user: &str, created: &str, j: JointProfile) -> Profile {
    Profile {
        profile_version: PROFILE_VERSION,
        user: user.into(),
        device_id: "00000000000000aa".into(),
        firmware: "1.0.0".into(),
        software_version: "test".into(),
        created: created.into(),
        glove: "test glove".into(),
        joints: vec![j],
        phalanx_mm: BTreeMap::new(),
    }
}

#[test]
fn profiles_lists_users_and_shows_a_users_wearings_oldest_first() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().to_str().unwrap();
    // Empty store: says so, status 0, points at how to make one.
    let o = exoglove(&["profiles", "--profile-dir", root]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("no profiles in"));

    let store = ProfileStore::new(Some(dir.path().to_owned()));
    let (first, second) = (joint(0.0), joint(0.3));
    store
        .save(&profile("ann", "2026-12-01T10:00:00Z", first.clone()))
        .unwrap();
    store
        .save(&profile("ann", "2026-12-02T10:00:00Z", second.clone()))
        .unwrap();
    store
        .save(&profile("bo", "2026-12-03T10:00:00Z", first.clone()))
        .unwrap();
    // A directory no user could be named after, and a stray file: ignored.
    std::fs::create_dir_all(dir.path().join("profiles/bad:name")).unwrap();
    std::fs::write(dir.path().join("profiles/notes.txt"), "x").unwrap();

    let o = exoglove(&["profiles", "--profile-dir", root, "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let users: Vec<&str> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|u| u["user"].as_str().unwrap())
        .collect();
    assert_eq!(users, ["ann", "bo"]);
    assert_eq!(v[0]["wearings"], 2);
    assert_eq!(v[0]["latest"]["created"], "2026-12-02T10:00:00Z");
    assert!((v[0]["latest"]["worst_e_max_deg"].as_f64().unwrap() - second.e_max_deg).abs() < 1e-12);

    let o = exoglove(&["profiles", "--profile-dir", root, "--user", "ann", "--json"]);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let created: Vec<&str> = v["wearings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["created"].as_str().unwrap())
        .collect();
    assert_eq!(created, ["2026-12-01T10:00:00Z", "2026-12-02T10:00:00Z"]);
    assert_eq!(
        v["latest"]["joints"][0]["h_mm"],
        serde_json::to_value(second.h_mm).unwrap()
    );

    // In words: the table of the latest, and the history.
    let o = exoglove(&["profiles", "--profile-dir", root, "--user", "ann"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.starts_with("ann: 2 wearing(s); latest 2026-12-02T10:00:00Z"),
        "{text}"
    );
    assert!(
        text.contains("index.pip") && text.contains("wearings (oldest first):"),
        "{text}"
    );

    // A corrupt latest profile is reported in the list, not fatal.
    std::fs::write(dir.path().join("profiles/bo/latest.json"), "{").unwrap();
    let o = exoglove(&["profiles", "--profile-dir", root]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("bo") && text.contains("unreadable"), "{text}");

    // An unknown user: one line, status 2.
    let o = exoglove(&["profiles", "--profile-dir", root, "--user", "nobody"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("nobody") && err.trim().lines().count() == 1,
        "{err}"
    );
}
