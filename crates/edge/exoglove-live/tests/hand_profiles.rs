//! Two gloves of one user keep two profiles.

use exoglove_glove::GloveDescription;
use exoglove_live::ProfileStore;
use exoglove_live::profile::{JointProfile, PROFILE_VERSION, Profile};
use std::collections::BTreeMap;

/// A profile of the default glove's index.pip on its nominal geometry.
fn profile(user: &str, device_id: &str) -> Profile {
    let desc = GloveDescription::default_glove();
    let j = desc.joint("index.pip").unwrap();
    let id = j.nominal.identifiable();
    Profile {
        profile_version: PROFILE_VERSION,
        user: user.into(),
        device_id: device_id.into(),
        firmware: "1.2.3".into(),
        software_version: "0.1.0".into(),
        created: "2025-11-20T10:00:00Z".into(),
        glove: desc.name.clone(),
        joints: vec![JointProfile {
            name: "index.pip".into(),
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
        }],
        phalanx_mm: BTreeMap::new(),
    }
}

#[test]
fn two_gloves_of_one_user_never_overwrite_each_others_profile() {
    let dir = tempfile::tempdir().unwrap();
    let left = profile("ada", "00000000000000aa");
    let right = profile("ada", "00000000000000bb");
    let store = || ProfileStore::new(Some(dir.path().to_owned()));
    let l = store().with_hand("left").unwrap();
    let r = store().with_hand("right").unwrap();
    l.save(&left).unwrap();
    r.save(&right).unwrap();
    assert_eq!(l.latest("ada").unwrap().1.device_id, "00000000000000aa");
    assert_eq!(r.latest("ada").unwrap().1.device_id, "00000000000000bb");
    assert_eq!(l.history("ada").unwrap().len(), 1);
    // The one-glove store of the same user is untouched.
    assert!(store().latest("ada").is_err());
    assert!(store().with_hand("../x").is_err());
    // The user's hands are listed; a user with one-glove profiles only has none.
    assert_eq!(store().hands("ada").unwrap(), ["left", "right"]);
    assert_eq!(store().users().unwrap(), ["ada"]);
    store().save(&profile("bob", "00000000000000cc")).unwrap();
    assert!(store().hands("bob").unwrap().is_empty());
    assert!(store().hands("nobody").unwrap().is_empty());
    assert!(store().hands("../x").is_err());
}
