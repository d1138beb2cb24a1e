//! Any bytes fed to the recording's hello-sidecar reader give a hello or an
//! error, never a panic; every hello it accepts has joints that build a
//! measurement model, and writes back to text that reads back the same.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz.csv.hello.json");
    if let Ok(hello) = exoglove_publish::sidecar::parse_hello_sidecar(data, path) {
        for j in &hello.joints {
            exoglove_core::JointModel::new(
                j.name.clone(),
                &exoglove_core::Geometry::new(j.l1_mm, j.h_mm),
            )
            .expect("checked on load");
        }
        let text = exoglove_publish::sidecar::sidecar_text(&hello);
        let again = exoglove_publish::sidecar::parse_hello_sidecar(text.as_bytes(), path)
            .expect("a written sidecar reads back");
        assert_eq!(again, hello);
    }
});
