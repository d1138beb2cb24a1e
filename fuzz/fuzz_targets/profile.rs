//! Any text fed to the profile loader gives a profile or an error, never a
//! panic; every profile it accepts has joints that build a measurement model.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(p) = exoglove_live::profile::Profile::from_json_str(text, std::path::Path::new("fuzz"))
    {
        for j in &p.joints {
            exoglove_core::JointModel::new(j.name.clone(), &j.geometry()).expect("checked on load");
            assert!(exoglove_core::ConstraintReport::of(&j.geometry()).all_hold(), "checked on load");
        }
    }
});
