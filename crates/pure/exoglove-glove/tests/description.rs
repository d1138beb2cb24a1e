//! The shipped glove description and the hand model.

use exoglove_core::{Angle, Geometry};
use exoglove_glove::{GloveDescription, GloveError, HandModel, ReadingStatus};
use proptest::prelude::*;

#[test]
fn the_default_description_has_the_papers_joints_and_link_lengths() {
    let d = GloveDescription::default_glove();
    let want = [
        ("thumb.pip", 35.0),
        ("thumb.dip", 25.0),
        ("index.mp", 35.0),
        ("index.pip", 30.0),
        ("index.dip", 25.0),
        ("middle.mp", 35.0),
        ("middle.pip", 30.0),
        ("middle.dip", 25.0),
    ];
    assert_eq!(d.joints.len(), want.len());
    for (name, l1) in want {
        let j = d.joint(name).unwrap_or_else(|| panic!("{name} missing"));
        assert!((j.nominal.l1_mm - l1).abs() < 1e-12, "{name}");
        assert!(
            j.nominal.constraints().all_hold(),
            "{name} violates Eqs 7-10"
        );
    }
    assert_eq!(d.angle_channels(), 8);
}

#[test]
fn unknown_keys_and_bad_names_are_errors_naming_the_field() {
    let base = exoglove_glove::description::DEFAULT_GLOVE_TOML;
    let e =
        GloveDescription::from_toml_str(&base.replace("channel = 3", "channel = 3\ncolour = 1"))
            .unwrap_err();
    assert!(matches!(e, GloveError::Parse { .. }), "{e}");
    assert!(e.to_string().contains("colour"), "{e}");
    let e = GloveDescription::from_toml_str(&base.replace("\"index.pip\"", "\"Index.PIP\""))
        .unwrap_err();
    assert!(e.to_string().contains("Index.PIP"), "{e}");
    let e =
        GloveDescription::from_toml_str(&base.replace("channel = 3", "channel = 2")).unwrap_err();
    assert!(matches!(e, GloveError::Duplicate { .. }), "{e}");
    let e = GloveDescription::from_toml_str(&base.replace(
        "gain_deg_per_count = 0.087890625",
        "gain_deg_per_count = -1.0",
    ))
    .unwrap_err();
    assert!(e.to_string().contains("gain_deg_per_count"), "{e}");
}

#[test]
fn hand_model_turns_counts_into_theta_and_flags_bad_channels() {
    let d = GloveDescription::default_glove();
    let truth = Geometry::PAPER_INDEX_PIP;
    let hand = HandModel::with_geometry(&d, |n| (n == "index.pip").then_some(truth)).unwrap();
    let pip = d.joint("index.pip").unwrap();
    let mut counts = vec![0u32; 8];
    for j in &d.joints {
        counts[j.sensor.channel] = j.sensor.counts(Angle::from_deg(60.0)).unwrap();
    }
    counts[pip.sensor.channel] = pip.sensor.counts(Angle::from_deg(58.34)).unwrap();
    counts[0] = 5000; // above 12 bits
    counts[1] = 1; // alpha 0.09 deg: out of the linkage's reach
    let mut out = Vec::new();
    hand.evaluate(&counts, &mut out).unwrap();
    assert_eq!(out[0].status, ReadingStatus::CountsOutOfRange);
    assert_eq!(out[1].status, ReadingStatus::OutOfReach);
    let r = out[3];
    assert_eq!(r.status, ReadingStatus::Ok);
    // Quantisation: 12 bits over 360 deg is 0.088 deg per count.
    assert!((r.theta.deg() - 29.87).abs() < 0.15, "{}", r.theta.deg());
    let e = hand.evaluate(&counts[..4], &mut out).unwrap_err();
    assert!(matches!(e, GloveError::MissingChannels { got: 4, need: 8 }));
}

proptest! {
    #[test]
    fn counts_alpha_counts_round_trip(c in 0u32..4096) {
        let d = GloveDescription::default_glove();
        let s = d.joints[0].sensor;
        let a = s.alpha("x", c).unwrap();
        prop_assert_eq!(s.counts(a).unwrap(), c);
    }
}

static NOMINAL: std::sync::LazyLock<HandModel> =
    std::sync::LazyLock::new(|| HandModel::nominal(&GloveDescription::default_glove()).unwrap());

proptest! {
    /// The lookup table is exact: every count gives what the model gives.
    #[test]
    fn lookup_table_equals_the_model(c in 0u32..4096, ch in 0usize..8) {
        let hand = &*NOMINAL;
        let mut counts = vec![2000u32; 8];
        counts[ch] = c;
        let mut out = Vec::new();
        hand.evaluate(&counts, &mut out).unwrap();
        let (spec, model) = hand.joints().find(|(s, _)| s.sensor.channel == ch).unwrap();
        let i = hand.joints().position(|(s, _)| s.sensor.channel == ch).unwrap();
        let alpha = spec.sensor.alpha("x", c).unwrap();
        match model.theta(alpha) {
            Ok(t) => {
                prop_assert_eq!(out[i].status, ReadingStatus::Ok);
                prop_assert!((out[i].theta - t).rad().abs() < 1e-15);
            }
            Err(_) => prop_assert_eq!(out[i].status, ReadingStatus::OutOfReach),
        }
    }
}

#[test]
fn a_nominal_geometry_breaking_eqs_7_to_10_is_refused_naming_the_joint_and_keys() {
    let base = exoglove_glove::description::DEFAULT_GLOVE_TOML;
    // Eq 7: 2 l1 = 60 < h2 + h4 = 190.
    let text = base.replace(
        "nominal_h_mm = [22.0, 7.0, 25.0, 10.5]",
        "nominal_h_mm = [22.0, 80.0, 25.0, 110.0]",
    );
    assert_ne!(text, base, "the fixture names index.pip's nominal geometry");
    let e = GloveDescription::from_toml_str(&text).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, GloveError::Constraint { .. }), "{msg}");
    for want in ["index.pip", "l1_mm", "nominal_h_mm", "Eq 7"] {
        assert!(msg.contains(want), "{want} in {msg}");
    }
    assert_eq!(msg.lines().count(), 1, "{msg}");
    // Eq 10 (h1 > h2 or h3 > h4) alone: h1 < h2 and h3 < h4, Eqs 7-9 hold.
    let text = base.replace(
        "nominal_h_mm = [22.0, 7.0, 25.0, 10.5]",
        "nominal_h_mm = [5.0, 7.0, 5.0, 10.5]",
    );
    let e = GloveDescription::from_toml_str(&text).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("index.pip") && msg.contains("nominal_h_mm") && msg.contains("Eq 10"),
        "{msg}"
    );
}

#[test]
fn duplicate_joints_and_an_empty_joint_list_are_refused() {
    let base = exoglove_glove::description::DEFAULT_GLOVE_TOML;
    let text = base.replace("name = \"index.dip\"", "name = \"index.pip\"");
    assert_ne!(text, base);
    let e = GloveDescription::from_toml_str(&text).unwrap_err();
    assert!(
        matches!(e, GloveError::Duplicate { .. }) && e.to_string().contains("index.pip"),
        "{e}"
    );
    let e = GloveDescription::from_toml_str("name = \"g\"\nhandedness = \"right\"\njoint = []\n")
        .unwrap_err();
    assert!(e.to_string().contains("at least one [[joint]]"), "{e}");
    let e = GloveDescription::from_toml_str("name = \"g\"\nhandedness = \"right\"\n").unwrap_err();
    assert!(e.to_string().contains("joint"), "{e}");
}
