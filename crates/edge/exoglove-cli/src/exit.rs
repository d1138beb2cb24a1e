//! Exit statuses: 0 success, 2 bad input (the default for errors: a user
//! can fix them), 1 for runtime failures wrapped in [`RuntimeFailure`].

use std::fmt;
use std::process::ExitCode;

/// Marks an error as a runtime failure (exit status 1) rather than bad input.
#[derive(Debug)]
#[allow(dead_code, reason = "used by the live-glove commands as they land")]
pub struct RuntimeFailure(pub String);

impl fmt::Display for RuntimeFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for RuntimeFailure {}

/// Prints an error on one line to stderr and picks the exit status.
pub fn report(result: anyhow::Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // `{:#}` joins the context chain on one line.
            eprintln!("error: {e:#}");
            if e.chain().any(|c| c.is::<RuntimeFailure>()) {
                ExitCode::from(1)
            } else {
                ExitCode::from(2)
            }
        }
    }
}
