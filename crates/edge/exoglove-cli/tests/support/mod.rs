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

/// Runs `exoglove ARGS`, asserts it failed as bad input (status 2) and
/// returns the error. A command's error is one line on stderr, and that
/// line is returned. An error of the command line itself is clap's, printed
/// whole (it ends with clap's pointer to `--help`, and shows the usage line
/// for a missing or unexpected argument): then its first paragraph is
/// returned (`error: ...` naming the argument, and the lines that go with
/// it: the missing arguments, the possible values), so the caller's checks
/// apply to the error alone.
pub fn bad_input(args: &[&str]) -> String {
    let o = exoglove(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {o:?}");
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(err.starts_with("error: "), "{err}");
    if err
        .trim_end()
        .ends_with("For more information, try '--help'.")
    {
        let (error, _) = err.split_once("\n\n").expect("clap's paragraphs");
        return error.to_owned() + "\n";
    }
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    err
}
