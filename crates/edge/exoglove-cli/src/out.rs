//! Writing to stdout without panicking when the reader goes away
//! (`exoglove model --table | head`).

use std::io::Write;

/// Writes `text` and a newline to stdout. A closed pipe is not an error:
/// the reader has what it wanted.
pub fn line(text: &str) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

/// Pretty JSON of `value` on stdout.
pub fn json<T: serde::Serialize>(value: &T) -> anyhow::Result<()> {
    line(&serde_json::to_string_pretty(value)?)
}
