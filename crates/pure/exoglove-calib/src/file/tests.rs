//! Tests of the calibration file format and its decoders.

use super::*;
use exoglove_core::JointKind;

const PIP: &str = r#"
[[joint]]
name = "index.pip"
l1_mm = 30.0
relations = ["h1 < h3", "h2 < h4"]
bounds_mm = { h1 = [20.0, 30.0], h2 = [5.0, 12.0], h3 = [20.0, 30.0], h4 = [7.0, 15.0] }
posture = [ { theta_deg = 0.0, alpha_deg = [34.43] }, { theta_deg = 30.0, alpha_deg = [58.34] },
        { theta_deg = 60.0, alpha_deg = [81.04] }, { theta_deg = 90.0, alpha_deg = [100.01] } ]
"#;

#[test]
fn the_papers_pip_example_parses() {
    let p = parse_calibration_file(PIP).unwrap();
    assert_eq!(p.joints.len(), 1);
    assert_eq!(p.phalanx, PhalanxRule::PAPER);
    let j = &p.joints[0];
    assert_eq!(j.hand, Some(JointName::new(Finger::Index, JointKind::Pip)));
    assert_eq!(j.problem.postures.len(), 4);
    assert!((j.problem.postures[1].alpha_samples[0].deg() - 58.34).abs() < 1e-12);
    assert_eq!(j.problem.bounds, Bounds::PAPER_INDEX_PIP);
}

#[test]
fn unknown_keys_name_the_joint() {
    let e = parse_calibration_file(&PIP.replace("l1_mm", "l1_mm = 30.0\nfoo")).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("index.pip") && msg.contains("foo"), "{msg}");
    assert!(
        matches!(&e, CalibError::BadJointTable { index: 0, name: Some(n), .. } if n == "index.pip"),
        "{e:?}"
    );
}

#[test]
fn the_one_pass_decoding_equals_the_joint_by_joint_one() {
    let text = format!(
        "[phalanx]\nbase_mm = 1.5\n\n{}",
        crate::testing::calibration_file_text(&crate::testing::random_joints(3, 40))
    );
    let one: TypedFileDto = toml::from_str(&text).unwrap();
    let (phalanx, joints) = decode_joint_by_joint(&text).unwrap();
    assert_eq!(format!("{:?}", one.phalanx), format!("{phalanx:?}"));
    assert_eq!(one.joint.len(), 40);
    assert_eq!(format!("{:?}", one.joint), format!("{joints:?}"));
    let (phalanx, joints) = decode_table_by_table(&text).unwrap();
    assert_eq!(format!("{:?}", one.phalanx), format!("{phalanx:?}"));
    assert_eq!(format!("{:?}", one.joint), format!("{joints:?}"));
    // On 1 to 64 threads (with the `parallel` feature: runs of 100 joints
    // and more), in file order; an error in joint 400 is still named.
    let big = crate::testing::calibration_file_text(&crate::testing::random_joints(3, 450));
    let whole: TypedFileDto = toml::from_str(&big).unwrap();
    let want = format!("{:?}", whole.joint);
    let bad = big.replace("name = \"j400.pip\"", "name = \"j400.pip\"\nfoo = 1");
    let check = |threads: usize| {
        let (_, joints) = decode_table_by_table(&big).unwrap();
        assert_eq!(joints.len(), 450);
        assert_eq!(format!("{joints:?}"), want, "{threads} threads");
        assert!(decode_table_by_table(&bad).is_none());
        assert!(matches!(
            parse_calibration_file(&bad),
            Err(CalibError::BadJointTable { index: 400, .. })
        ));
    };
    #[cfg(feature = "parallel")]
    for threads in [1, 2, 3, 4, 64] {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| check(threads));
    }
    #[cfg(not(feature = "parallel"))]
    check(1);
    // [phalanx] after the joints belongs to the file, as in one piece.
    let (head, tail) = text.split_at(text.find("[[joint]]").unwrap());
    let moved = format!("{tail}\n{head}");
    let (phalanx, _) = decode_table_by_table(&moved).unwrap();
    assert_eq!(format!("{:?}", one.phalanx), format!("{phalanx:?}"));
    // A file the one pass refuses is reported joint by joint.
    let bad = text.replace("name = \"j7.pip\"", "name = \"j7.pip\"\nfoo = 1");
    assert!(toml::from_str::<TypedFileDto>(&bad).is_err());
    assert!(matches!(
        parse_calibration_file(&bad),
        Err(CalibError::BadJointTable { index: 7, name: Some(n), .. }) if n == "j7.pip"
    ));
}

/// Lines that can change how a file splits into `[[joint]]` pieces.
const AWKWARD: &[&str] = &[
    "[[joint]]",
    "[[joint]]  ",
    "  [[joint]]",
    "[phalanx]",
    "base_mm = 1.5",
    "dip_to_pip_ratio = 0.9",
    "joint = []",
    "name = \"\"\"",
    "\"\"\"",
    "'''",
    "x = '''",
    "[joint.extra]",
    "[[joint.chain]]",
    "# [[joint]]",
    "",
];

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 256, ..Default::default() })]
    /// Whatever lines are inserted into a valid file, the pieces decode
    /// only where the whole text does, and to the same joints.
    #[test]
    fn pieces_decode_as_the_whole_text_does(
        inserts in proptest::collection::vec((0usize..200, 0usize..AWKWARD.len()), 0..6)
    ) {
        let base = crate::testing::calibration_file_text(&crate::testing::random_joints(5, 4));
        let mut lines: Vec<&str> = base.lines().collect();
        for (at, k) in inserts {
            let at = at % (lines.len() + 1);
            lines.insert(at, AWKWARD[k]);
        }
        let text = lines.join("\n");
        if let Some((phalanx, joints)) = decode_table_by_table(&text) {
            let whole = toml::from_str::<TypedFileDto>(&text);
            proptest::prop_assert!(whole.is_ok(), "the pieces decode, the whole does not:\n{}", text);
            let whole = whole.unwrap();
            proptest::prop_assert_eq!(format!("{:?}", whole.phalanx), format!("{phalanx:?}"));
            proptest::prop_assert_eq!(format!("{:?}", whole.joint), format!("{joints:?}"));
        }
    }
}

#[test]
fn files_the_pieces_would_misread_are_decoded_in_one_piece() {
    // A `[[joint]]` line inside a multi-line string is text, not a table.
    let text = PIP.replace(
        "l1_mm = 30.0",
        "l1_mm = 30.0\nnote = \"\"\"\n[[joint]]\n\"\"\"",
    );
    assert!(decode_table_by_table(&text).is_none());
    let e = parse_calibration_file(&text).unwrap_err();
    assert!(
        matches!(&e, CalibError::BadJointTable { index: 0, .. }),
        "{e:?}"
    );
    // `[phalanx]` twice, in different pieces, is a duplicate.
    let twice = format!("[phalanx]\nbase_mm = 1.0\n{PIP}\n[phalanx]\nbase_mm = 2.0\n{PIP}");
    assert!(decode_table_by_table(&twice).is_none());
    assert!(matches!(
        parse_calibration_file(&twice),
        Err(CalibError::FileSyntax { .. })
    ));
    // A `joint` array before the tables makes the file invalid.
    let array = format!("joint = []\n{PIP}");
    assert!(decode_table_by_table(&array).is_none());
    assert!(matches!(
        parse_calibration_file(&array),
        Err(CalibError::FileSyntax { .. })
    ));
    // Line ends and trailing spaces do not matter; indented headers stay in
    // the piece before, which then holds two joints.
    let crlf = format!(
        "{PIP}\n  [[joint]]  \n{}",
        &PIP.replace("index.pip", "middle.pip")[11..]
    )
    .replace('\n', "\r\n");
    let f = parse_calibration_file(&crlf).unwrap();
    assert_eq!(f.joints.len(), 2);
    assert_eq!(decode_table_by_table(&crlf).unwrap().1.len(), 2);
}

#[test]
fn a_relation_naming_no_parameter_is_an_error() {
    let e = parse_calibration_file(&PIP.replace("h2 < h4", "h2 < x4")).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("index.pip") && msg.contains("relations[1]"),
        "{msg}"
    );
    assert!(
        matches!(e, CalibError::BadRelation { index: 1, .. }),
        "{e:?}"
    );
}

#[test]
fn syntax_errors_give_the_line() {
    let e = parse_calibration_file(&PIP.replace("l1_mm = 30.0", "l1_mm = = 30.0")).unwrap_err();
    assert!(
        matches!(e, CalibError::FileSyntax { line: Some(4), .. }),
        "{e:?}"
    );
    assert!(e.to_string().starts_with("line 4: "), "{e}");
    // A multi-byte character before the error does not upset the count.
    let e = parse_calibration_file("# é\nx = é\n").unwrap_err();
    assert!(e.to_string().starts_with("line 2: "), "{e}");
}

#[test]
fn names_starting_with_a_finger_must_be_hand_joints() {
    for bad in [
        "Index.PIP",
        "index.mcp",
        "index",
        "index.pip.x",
        "THUMB.dip",
        "ring.",
    ] {
        let e = parse_calibration_file(&PIP.replace("index.pip", bad)).unwrap_err();
        assert_eq!(
            e,
            CalibError::BadJointName {
                index: 0,
                name: bad.to_owned()
            }
        );
        let msg = e.to_string();
        assert!(
            msg.starts_with(&format!("joint[0] ({bad}): name {bad:?}"))
                && msg.contains("lower case"),
            "{msg}"
        );
    }
    // Other names are labels: calibrated, in no finger.
    for label in ["j17.pip", "rig-a", "x", "fingerless.mp"] {
        let p = parse_calibration_file(&PIP.replace("index.pip", label)).unwrap();
        assert_eq!(p.joints[0].hand, None, "{label}");
        assert_eq!(p.joints[0].problem.name, label);
    }
}

#[test]
fn names_are_unique_and_chains_name_an_earlier_joint() {
    let two = format!("{PIP}{PIP}");
    let e = parse_calibration_file(&two).unwrap_err();
    assert_eq!(
        e.to_string(),
        "joint[1] (index.pip): name \"index.pip\" is used by an earlier joint"
    );
    let chained = format!(
        "{PIP}{}",
        PIP.replace("index.pip", "index.mp").replace(
            "posture =",
            "chain = [ { from = \"index.pip\", param = \"h3\", to = \"h1\", margin_mm = 0.5 } ]\nposture ="
        )
    );
    let p = parse_calibration_file(&chained).unwrap();
    assert_eq!(
        p.joints[1].chain,
        [Chain {
            from_index: 0,
            param: HParam::H3,
            to: HParam::H1,
            margin_mm: 0.5
        }]
    );
    let e = parse_calibration_file(&chained.replace("from = \"index.pip\"", "from = \"index.mp\""))
        .unwrap_err();
    assert!(matches!(e, CalibError::BadChain { index: 0, .. }), "{e:?}");
    let e =
        parse_calibration_file(&chained.replace("param = \"h3\"", "param = \"h9\"")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "index.mp: chain[0].param = \"h9\" names no parameter (h1, h2, h3 or h4)"
    );
    // A chain applies to the calibrations before the joint; none given, it says so.
    let e = p.joints[1].chained_problem(&[]).unwrap_err();
    assert!(matches!(e, CalibError::BadChain { index: 0, .. }), "{e:?}");
    assert_eq!(
        p.joints[0].chained_problem(&[]).unwrap(),
        p.joints[0].problem
    );
}

#[test]
fn the_phalanx_table_is_a_phalanx_rule() {
    let with = |t: &str| format!("[phalanx]\n{t}\n{PIP}");
    let p = parse_calibration_file(&with("base_mm = 9.5\ndip_to_pip_ratio = 0.7")).unwrap();
    assert_eq!(
        p.phalanx,
        PhalanxRule {
            base_mm: 9.5,
            dip_to_pip_ratio: 0.7
        }
    );
    let p = parse_calibration_file(&with("base_mm = 0.0")).unwrap();
    assert_eq!(
        p.phalanx.dip_to_pip_ratio.to_bits(),
        PhalanxRule::PAPER.dip_to_pip_ratio.to_bits()
    );
    let e = parse_calibration_file(&with("base_mm = -1.0")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "phalanx.base_mm = -1 must be finite and >= 0"
    );
    let e = parse_calibration_file(&with("dip_to_pip_ratio = nan")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "phalanx.dip_to_pip_ratio = NaN must be finite and > 0"
    );
    let e = parse_calibration_file("[phalanx]\nbase_mm = 10.0\n").unwrap_err();
    assert_eq!(e, CalibError::NoJoints);
}

#[test]
fn postures_give_exactly_one_block_angle() {
    let e = parse_calibration_file(&PIP.replace("theta_deg = 30.0,", "")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "index.pip: posture[1] needs exactly one of theta_deg or pip_theta_deg"
    );
    let e = parse_calibration_file(&PIP.replace(
        "theta_deg = 30.0,",
        "theta_deg = 30.0, pip_theta_deg = 30.0,",
    ))
    .unwrap_err();
    assert!(
        matches!(e, CalibError::PostureAngle { posture: 1, .. }),
        "{e:?}"
    );
    let dip = PIP
        .replace("index.pip", "index.dip")
        .replace("theta_deg = 30.0", "pip_theta_deg = 90.0");
    let p = parse_calibration_file(&dip).unwrap();
    // Eq 16 in radians: 53.13 deg at a PIP block of 90 deg.
    assert!((p.joints[0].problem.postures[1].theta.deg() - 53.13).abs() < 0.005);
    let e = parse_calibration_file(&dip.replace("pip_theta_deg = 90.0", "pip_theta_deg = inf"))
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "index.dip: posture[1].pip_theta_deg = inf is not a finite angle"
    );
}

/// The `InvalidValue` of `text`'s parse: (joint, field, value).
fn refused(text: &str) -> (String, String, f64) {
    match parse_calibration_file(text) {
        Err(CalibError::InvalidValue {
            joint,
            field,
            value,
            ..
        }) => (joint, field, value),
        other => panic!("not refused as an invalid value: {other:?}\n{text}"),
    }
}

/// Every number of a joint is checked on load against the range a finger
/// linkage can have: beyond it the file is refused, naming the joint and the
/// key; at the edge of the range it loads.
#[test]
fn implausible_numbers_are_refused_naming_the_joint_and_the_key() {
    let ruler = PIP.replace(
        "relations = [",
        "nominal_mm = [25.0, 8.0, 25.0, 11.0]\nrelations = [",
    );
    let dip = PIP
        .replace("index.pip", "index.dip")
        .replace("theta_deg = 30.0", "pip_theta_deg = 30.0");
    for (base, from, bad, edge, field) in [
        (
            PIP,
            "l1_mm = 30.0",
            "l1_mm = 1e300",
            "l1_mm = 500.0",
            "l1_mm",
        ),
        (
            PIP,
            "l1_mm = 30.0",
            "l1_mm = 500.5",
            "l1_mm = 0.001",
            "l1_mm",
        ),
        (
            PIP,
            "h2 = [5.0, 12.0]",
            "h2 = [5.0, 1e300]",
            "h2 = [5.0, 500.0]",
            "bounds_mm.h2[1]",
        ),
        (
            PIP,
            "h3 = [20.0, 30.0]",
            "h3 = [-1.0, 30.0]",
            "h3 = [0.0, 30.0]",
            "bounds_mm.h3[0]",
        ),
        (
            &ruler,
            "[25.0, 8.0, 25.0, 11.0]",
            "[25.0, 8.0, 1e300, 11.0]",
            "[25.0, 8.0, 500.0, 11.0]",
            "nominal_mm[2]",
        ),
        (
            &ruler,
            "[25.0, 8.0,",
            "[0.0, 8.0,",
            "[0.01, 8.0,",
            "nominal_mm[0]",
        ),
        (
            PIP,
            "theta_deg = 90.0",
            "theta_deg = 1e300",
            "theta_deg = 150.0",
            "posture[3].theta_deg",
        ),
        (
            PIP,
            "theta_deg = 0.0",
            "theta_deg = -90.5",
            "theta_deg = -90.0",
            "posture[0].theta_deg",
        ),
        (
            &dip,
            "pip_theta_deg = 30.0",
            "pip_theta_deg = 151.0",
            "pip_theta_deg = 150.0",
            "posture[1].pip_theta_deg",
        ),
    ] {
        assert!(base.contains(from), "{from}");
        let (joint, got, _) = refused(&base.replace(from, bad));
        let name = if base.contains("index.dip") {
            "index.dip"
        } else {
            "index.pip"
        };
        assert_eq!((joint.as_str(), got.as_str()), (name, field), "{bad}");
        parse_calibration_file(&base.replace(from, edge)).unwrap_or_else(|e| panic!("{edge}: {e}"));
    }
    let e = parse_calibration_file(&PIP.replace("h2 = [5.0, 12.0]", "h2 = [5.0, 1e6]"))
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "index.pip: bounds_mm.h2[1] = 1000000 is invalid: must be 0 to 500 mm (a length a finger linkage can have)"
    );
    // A chain's margin, in the second joint of a file.
    let chained = format!(
        "{PIP}{}",
        PIP.replace("\"index.pip\"", "\"index.dip\"").replace(
            "posture =",
            "chain = [ { from = \"index.pip\", param = \"h3\", to = \"h1\", margin_mm = 0.5 } ]\nposture ="
        )
    );
    parse_calibration_file(&chained).unwrap();
    let (joint, field, value) = refused(&chained.replace("margin_mm = 0.5", "margin_mm = 1e300"));
    assert_eq!(
        (joint.as_str(), field.as_str(), value),
        ("index.dip", "chain[0].margin_mm", 1e300)
    );
    // The phalanx rule's base is a length too.
    let e = parse_calibration_file(&format!("[phalanx]\nbase_mm = 1e300\n{PIP}")).unwrap_err();
    assert!(
        matches!(
            e,
            CalibError::InvalidPhalanxRule {
                field: "base_mm",
                ..
            }
        ),
        "{e:?}"
    );
    parse_calibration_file(&format!("[phalanx]\nbase_mm = 500.0\n{PIP}")).unwrap();
}

/// A value that is not a number at all keeps the error that says so.
#[test]
fn non_finite_numbers_keep_their_own_errors() {
    let p = parse_calibration_file(&PIP.replace("l1_mm = 30.0", "l1_mm = nan")).unwrap();
    assert!(p.joints[0].problem.l1_mm.is_nan());
    let e = crate::calibrate_joint(
        &p.joints[0].problem,
        &crate::Method::Optimal,
        &crate::Options::default(),
    )
    .unwrap_err();
    assert!(
        matches!(e, CalibError::InvalidValue { ref field, .. } if field == "l1_mm"),
        "{e:?}"
    );
}

/// The shipped calibration files load.
#[test]
fn the_shipped_examples_load() {
    for (name, text) in [
        (
            "index_finger",
            include_str!("../../../../../examples/calibration/index_finger.toml"),
        ),
        (
            "index_mp",
            include_str!("../../../../../examples/calibration/index_mp.toml"),
        ),
        (
            "index_pip",
            include_str!("../../../../../examples/calibration/index_pip.toml"),
        ),
        (
            "index_pip_ruler",
            include_str!("../../../../../examples/calibration/index_pip_ruler.toml"),
        ),
    ] {
        let f = parse_calibration_file(text).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!f.joints.is_empty(), "{name}");
    }
}
