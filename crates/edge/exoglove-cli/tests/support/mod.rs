//! Running the `exoglove` binary as a user would, for the CLI integration
//! tests (`mod support;` in each test file).

use serde_json::Value;
use std::process::{Command, Output};

/// Runs `exoglove ARGS` to the end.
pub fn exoglove(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_exoglove"))
        .args(args)
        .output()
        .expect("run exoglove")
}

/// Runs `exoglove ARGS`, asserts it succeeded and returns its stdout.
pub fn ok(args: &[&str]) -> String {
    let o = exoglove(args);
    assert!(
        o.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

/// [`ok`], with stdout parsed as JSON.
pub fn json(args: &[&str]) -> Value {
    serde_json::from_str(&ok(args)).unwrap()
}

/// Runs `exoglove ARGS`, asserts it failed as bad input (status 2) with one
/// line on stderr, and returns that line.
pub fn bad_input(args: &[&str]) -> String {
    let o = exoglove(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {o:?}");
    let err = String::from_utf8(o.stderr).unwrap();
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    err
}
