//! The duplicate-key check of outside JSON: any text gives Ok or Err, never
//! a panic (however deep or long); a document serde_json writes (one
//! member per key) always passes, and a refusal names its object by a JSON
//! Pointer.
#![no_main]
use exoglove_schema::json::reject_duplicate_keys;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Err(dup) = reject_duplicate_keys(text) {
        assert!(dup.path.is_empty() || dup.path.starts_with('/'), "{dup:?}");
        assert!(dup.to_string().contains("duplicate key"));
    }
    // What serde_json read of it, written back, repeats no key.
    if let Ok(v) = serde_json::from_str::<serde_json::Value>(text) {
        let again = serde_json::to_string(&v).unwrap();
        assert_eq!(reject_duplicate_keys(&again), Ok(()), "{again}");
    }
});
