//! Any text fed to the calibration-file parser gives a file or an error,
//! never a panic; every file it accepts keeps the parser's invariants (at
//! least one joint, unique names, a hand joint's name is its `JointName`,
//! chains name earlier joints, relations compare two parameters, a valid
//! phalanx rule), and the engine takes every joint it accepts (a result or
//! an error, no panic). The always-run counterpart is
//! `crates/pure/exoglove-calib/tests/calibration_file.rs`.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(file) = exoglove_calib::parse_calibration_file(text) else {
        return;
    };
    assert!(!file.joints.is_empty());
    let r = file.phalanx;
    assert!(r.base_mm.is_finite() && r.base_mm >= 0.0);
    assert!(r.dip_to_pip_ratio.is_finite() && r.dip_to_pip_ratio > 0.0);
    for (i, j) in file.joints.iter().enumerate() {
        let name = j.problem.name.as_str();
        assert_eq!(j.hand, exoglove_core::JointName::parse(name));
        assert!(file.joints[..i].iter().all(|e| e.problem.name != name), "{name} repeats");
        assert!(j.chain.iter().all(|c| c.from_index < i));
        assert!(j.problem.relations.iter().all(|r| r.lhs != r.rhs));
        let _ = exoglove_calib::calibrate_joint(
            &j.problem,
            &exoglove_calib::Method::TwoPosture,
            &exoglove_calib::Options::default(),
        );
    }
});
