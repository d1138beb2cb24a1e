//! Profiles that cannot measure are refused on load, naming the file, the
//! joint and the key; a profile of another glove is refused against the
//! glove description; and saving never loses a wearing, even when several
//! calibrations save at once.

use exoglove_glove::GloveDescription;
use exoglove_live::ProfileError;
use exoglove_live::profile::{JointProfile, PROFILE_VERSION, Profile, ProfileStore};
use std::collections::BTreeMap;
use std::path::Path;

/// A profile of the default glove's index.pip and index.dip on their
/// nominal geometry.
fn profile() -> Profile {
    let desc = GloveDescription::default_glove();
    let joints = ["index.pip", "index.dip"]
        .iter()
        .map(|n| {
            let j = desc.joint(n).unwrap();
            let id = j.nominal.identifiable();
            JointProfile {
                name: (*n).to_owned(),
                method: "optimal".into(),
                l1_mm: j.nominal.l1_mm,
                h_mm: j.nominal.h_mm,
                r1_mm: id.r1_mm,
                r2_mm: id.r2_mm,
                phi_deg: id.phi.deg(),
                e_max_deg: 0.1,
                e_rms_deg: 0.05,
                residuals_deg: vec![0.1, -0.1],
                postures_theta_deg: vec![0.0, 45.0],
                postures_alpha_deg: vec![60.0, 95.0],
                h_range_mm: j.nominal.h_mm.map(|h| (h, h)),
                certified_gap_deg: None,
            }
        })
        .collect();
    Profile {
        profile_version: PROFILE_VERSION,
        user: "frank".into(),
        device_id: "00000000c0ffee00".into(),
        firmware: "1.2.3".into(),
        software_version: "0.1.0".into(),
        created: "2025-11-20T10:00:00Z".into(),
        glove: desc.name.clone(),
        joints,
        phalanx_mm: BTreeMap::new(),
    }
}

fn load(p: &Profile) -> Result<Profile, ProfileError> {
    Profile::from_json_str(
        &serde_json::to_string_pretty(p).unwrap(),
        Path::new("frank.json"),
    )
}

/// The error's message: one line naming the file and each of `want`.
fn assert_names(e: &ProfileError, want: &[&str]) {
    let msg = e.to_string();
    assert_eq!(msg.lines().count(), 1, "{msg}");
    assert!(msg.contains("frank.json"), "names the file: {msg}");
    for w in want {
        assert!(msg.contains(w), "{w} in {msg}");
    }
}

#[test]
fn the_fixture_loads_and_fits_the_glove() {
    let p = load(&profile()).unwrap();
    p.check_glove(Path::new("frank.json"), &GloveDescription::default_glove())
        .unwrap();
}

#[test]
fn a_geometry_breaking_eq_7_is_refused_on_load_naming_file_joint_and_key() {
    let mut p = profile();
    p.joints[0].h_mm = [22.0, 80.0, 25.0, 110.0];
    let e = load(&p).unwrap_err();
    assert!(matches!(e, ProfileError::Joint { .. }), "{e}");
    assert_names(&e, &["index.pip", "h_mm", "Eq 7"]);
}

#[test]
fn a_geometry_breaking_eq_10_is_refused_on_load() {
    let mut p = profile();
    p.joints[1].h_mm = [5.0, 7.0, 5.0, 10.5];
    let e = load(&p).unwrap_err();
    assert_names(&e, &["index.dip", "h_mm", "Eq 10"]);
}

#[test]
fn another_link_length_than_the_gloves_is_refused_naming_joint_and_l1() {
    let mut p = profile();
    p.joints[0].l1_mm = 25.0; // the glove's index.pip is 30 mm
    // Eqs 7-10 still hold at 25 mm: the file alone is a valid linkage.
    let p = load(&p).unwrap();
    let e = p
        .check_glove(Path::new("frank.json"), &GloveDescription::default_glove())
        .unwrap_err();
    assert_names(&e, &["index.pip", "l1_mm", "25", "30"]);
}

#[test]
fn a_joint_the_glove_does_not_have_is_refused() {
    let mut p = profile();
    p.joints[1].name = "ring.pip".into();
    let p = load(&p).unwrap();
    let e = p
        .check_glove(Path::new("frank.json"), &GloveDescription::default_glove())
        .unwrap_err();
    assert_names(&e, &["ring.pip", "name"]);
}

#[test]
fn duplicate_joints_and_an_empty_joint_list_are_refused_on_load() {
    let mut p = profile();
    p.joints[1] = p.joints[0].clone();
    let e = load(&p).unwrap_err();
    assert_names(&e, &["index.pip", "name", "twice"]);
    let mut p = profile();
    p.joints.clear();
    let e = load(&p).unwrap_err();
    assert!(matches!(e, ProfileError::NoJoints { .. }), "{e}");
    assert_names(&e, &["joints", "empty"]);
}

#[test]
fn a_nan_or_negative_length_is_refused_naming_its_key() {
    let mut p = profile();
    p.joints[0].l1_mm = -30.0;
    assert_names(&load(&p).unwrap_err(), &["index.pip", "l1_mm"]);
    let mut p = profile();
    p.joints[0].h_mm[2] = -1.0;
    assert_names(&load(&p).unwrap_err(), &["index.pip", "h_mm", "h3"]);
}

#[test]
fn concurrent_saves_of_one_user_keep_every_wearing() {
    let dir = tempfile::tempdir().unwrap();
    let store = ProfileStore::new(Some(dir.path().to_owned()));
    const N: usize = 8;
    let paths: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..N)
            .map(|i| {
                let store = store.clone();
                s.spawn(move || {
                    let mut p = profile();
                    // Same user, same created second: only the content differs.
                    p.firmware = format!("1.2.{i}");
                    store.save(&p).unwrap()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut unique = paths.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), N, "every save names its own file: {paths:?}");
    let history = store.history("frank").unwrap();
    assert_eq!(history.len(), N, "{history:?}");
    let mut firmwares: Vec<String> = history
        .iter()
        .map(|p| Profile::load(p).unwrap().firmware)
        .collect();
    firmwares.sort();
    let want: Vec<String> = (0..N).map(|i| format!("1.2.{i}")).collect();
    assert_eq!(firmwares, want, "every wearing kept, none replaced");
    // latest.json is one of them, whole.
    let (_, latest) = store.latest("frank").unwrap();
    assert!(want.contains(&latest.firmware));
}

#[test]
fn a_save_onto_a_taken_name_never_replaces_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("w.json");
    let mut a = profile();
    a.firmware = "1.0.0".into();
    assert!(a.save_new(&path).unwrap());
    let mut b = profile();
    b.firmware = "2.0.0".into();
    assert!(!b.save_new(&path).unwrap(), "the name is taken");
    assert_eq!(Profile::load(&path).unwrap().firmware, "1.0.0");
}

#[test]
fn an_unwritable_profile_directory_is_found_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    // A file where the store's directory should be: not writable, even as root.
    let blocker = dir.path().join("store");
    std::fs::write(&blocker, b"not a directory").unwrap();
    let store = ProfileStore::new(Some(blocker.clone()));
    let e = store.check_writable("frank").unwrap_err();
    assert!(e.to_string().contains("store"), "{e}");
    let ok = ProfileStore::new(Some(dir.path().join("fine")));
    ok.check_writable("frank").unwrap();
    assert!(
        ok.history("frank").unwrap().is_empty(),
        "the probe leaves nothing behind"
    );
    assert!(
        ProfileStore::new(Some(dir.path().to_owned()))
            .check_writable("../x")
            .is_err()
    );
}
