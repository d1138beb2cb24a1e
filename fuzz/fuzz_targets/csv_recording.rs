//! Any bytes fed to the recording reader give samples or an error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = exoglove_publish::csv::parse_recording(data);
});
