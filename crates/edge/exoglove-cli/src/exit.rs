//! Exit statuses: 0 success, 2 bad input (the default for errors: a user
//! can fix them), 1 for runtime failures wrapped in [`RuntimeFailure`].
//!
//! A command's error is one line (`error: ` and the context chain). An
//! error of the command line itself is clap's, printed whole: the argument
//! it names, the usage line and the pointer to `--help` (status 2); plain
//! `exoglove` prints the help (status 2, it did nothing).

use std::fmt;
use std::process::ExitCode;

/// Marks an error as a runtime failure (exit status 1) rather than bad input.
#[derive(Debug)]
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
            eprintln!("error: {}", one_line(&e));
            if e.chain().any(|c| {
                c.is::<RuntimeFailure>()
                    || c.downcast_ref::<exoglove_runtime::RuntimeError>()
                        .is_some_and(exoglove_runtime::RuntimeError::is_failure)
            }) {
                ExitCode::from(1)
            } else {
                ExitCode::from(2)
            }
        }
    }
}

/// The context chain joined with `: ` (as `{:#}` does), except that a
/// cause whose text its parent already ends with is not repeated (an error
/// that names its file and shows its OS error, and also returns that OS
/// error as its source, would otherwise print it twice).
fn one_line(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if out.ends_with(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

/// Prints a command-line error as clap renders it and picks the status:
/// 0 for `--help` and `--version`, 2 for everything else (bad input, and
/// the help printed for a bare `exoglove`).
pub fn clap_error(e: &clap::Error) -> ExitCode {
    let _ = e.print();
    if e.use_stderr() {
        ExitCode::from(2)
    } else {
        ExitCode::SUCCESS
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_os_error_its_parent_already_shows_is_printed_once() {
        let os = std::io::Error::new(std::io::ErrorKind::PermissionDenied, "Permission denied");
        #[derive(Debug)]
        struct Named {
            source: std::io::Error,
        }
        impl fmt::Display for Named {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "profile p.json: {}", self.source)
            }
        }
        impl std::error::Error for Named {
            fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
                Some(&self.source)
            }
        }
        let e = anyhow::Error::new(Named { source: os }).context("cannot save the profile");
        assert_eq!(
            one_line(&e),
            "cannot save the profile: profile p.json: Permission denied"
        );
        let plain = anyhow::anyhow!("inner").context("outer");
        assert_eq!(one_line(&plain), "outer: inner");
    }
}
