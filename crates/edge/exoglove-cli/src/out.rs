//! Writing to stdout without panicking when the reader goes away
//! (`exoglove model --table | head`).

use std::io::Write;

/// Writes `text` and a newline to stdout. A closed pipe is not an error:
/// the reader has what it wanted.
pub fn line(text: &str) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    unless_closed(writeln!(out, "{text}").and_then(|()| out.flush()))
}

/// Writes `bytes` as they are to stdout. A closed pipe is not an error.
pub fn bytes(bytes: &[u8]) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    unless_closed(out.write_all(bytes).and_then(|()| out.flush()))
}

/// A write's result, where a closed pipe is success.
fn unless_closed(written: std::io::Result<()>) -> anyhow::Result<()> {
    match written {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

/// Pretty JSON of `value` and a newline on stdout, written as it is
/// serialised (a 1000-joint calibration is 2 MB; building it as one string
/// first took longer than writing it). A closed pipe is not an error.
pub fn json<T: serde::Serialize>(value: &T) -> anyhow::Result<()> {
    let mut out = std::io::BufWriter::with_capacity(1 << 16, std::io::stdout().lock());
    match serde_json::to_writer_pretty(&mut out, value) {
        Err(e) if e.io_error_kind() == Some(std::io::ErrorKind::BrokenPipe) => return Ok(()),
        Err(e) => return Err(e.into()),
        Ok(()) => {}
    }
    unless_closed(writeln!(out).and_then(|()| out.flush()))
}
