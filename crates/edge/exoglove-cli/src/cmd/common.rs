//! Helpers shared by the subcommands: the parsers behind option values that
//! clap takes as text (numbers, `LO..HI` ranges, fixed-length comma lists)
//! the writing of output files, and the worker pool.
//!
//! The parsers leave the wording of their errors to the caller (each option
//! names itself and what it wanted), so a user sees the same one-line
//! message whichever command shares the code.

use anyhow::{Context, Result};
use std::path::Path;

use crate::exit::RuntimeFailure;

/// One number, spaces around it allowed; `what` words the error (the
/// parser's own reason follows it).
pub fn number(text: &str, what: impl FnOnce() -> String) -> Result<f64> {
    text.trim().parse::<f64>().with_context(what)
}

/// `LO..HI`, or one value `V` for `V..V`, each end read by `end` (which
/// words its own error). Neither order nor finiteness is checked here.
pub fn lo_hi(text: &str, end: impl Fn(&str) -> Result<f64>) -> Result<(f64, f64)> {
    match text.split_once("..") {
        Some((lo, hi)) => Ok((end(lo)?, end(hi)?)),
        None => {
            let v = end(text)?;
            Ok((v, v))
        }
    }
}

/// Exactly `N` comma-separated items, each read by `item`. The first item
/// that fails is the error; a list of another length fails with
/// `wrong_count(length)`.
pub fn list<T, const N: usize>(
    text: &str,
    item: impl Fn(&str) -> Result<T>,
    wrong_count: impl FnOnce(usize) -> String,
) -> Result<[T; N]> {
    let v: Vec<T> = text.split(',').map(item).collect::<Result<_>>()?;
    let n = v.len();
    v.try_into().map_err(|_| anyhow::Error::msg(wrong_count(n)))
}

/// An output directory that exists: files written into it report their
/// path as the user should see it. Failing to create or write is a
/// runtime failure (exit status 1), not bad input.
pub struct OutDir<'a>(&'a Path);

impl<'a> OutDir<'a> {
    /// Creates `dir` and its parents if missing.
    pub fn create(dir: &'a Path) -> Result<Self> {
        std::fs::create_dir_all(dir)
            .map_err(|e| RuntimeFailure(format!("cannot create {}: {e}", dir.display())))?;
        Ok(OutDir(dir))
    }

    /// Writes `bytes` to the file `name` in the directory; returns its path.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<String> {
        let path = self.0.join(name);
        std::fs::write(&path, bytes)
            .map_err(|e| RuntimeFailure(format!("cannot write {}: {e}", path.display())))?;
        Ok(path.display().to_string())
    }
}

/// The worker pool: `threads` workers, or one per core.
pub fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        if n == 0 {
            anyhow::bail!("--threads 0: need at least one thread");
        }
        b = b.num_threads(n);
    }
    b.build()
        .map_err(|e| RuntimeFailure(format!("cannot start worker threads: {e}")).into())
}

/// The table `header` + `rows` as CSV (a library's table, written).
pub fn csv_bytes<const N: usize>(header: [&str; N], rows: Vec<[String; N]>) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header)?;
    for row in rows {
        w.write_record(row)?;
    }
    w.into_inner().context("CSV buffer")
}

/// A progress bar of `len` steps on stderr, drawn only on a terminal and
/// unless `quiet`: long work says how far it is.
pub fn progress(len: u64, what: &str, quiet: bool) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    let target = if std::io::stderr().is_terminal() && !quiet {
        indicatif::ProgressDrawTarget::stderr()
    } else {
        indicatif::ProgressDrawTarget::hidden()
    };
    let bar = indicatif::ProgressBar::with_draw_target(Some(len), target);
    let template = format!("{{spinner}} {what} [{{elapsed_precise}}] {{wide_bar}} {{pos}}/{{len}}");
    if let Ok(style) = indicatif::ProgressStyle::with_template(&template) {
        bar.set_style(style);
    }
    bar
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quiet_bar_is_hidden() {
        assert!(progress(10, "x", true).is_hidden());
    }

    fn end(p: &str) -> Result<f64> {
        number(p, || format!("{p:?} is not a number"))
    }

    #[test]
    fn ranges_and_single_values() {
        assert_eq!(lo_hi(" 2 .. 5", end).unwrap(), (2.0, 5.0));
        assert_eq!(lo_hi("-3", end).unwrap(), (-3.0, -3.0));
        let e = lo_hi("1..x", end).unwrap_err();
        assert_eq!(
            format!("{e:#}"),
            "\"x\" is not a number: invalid float literal"
        );
        // Only the first `..` splits: the rest is one (bad) end.
        let e = lo_hi("1..2..3", end).unwrap_err();
        assert!(format!("{e}").starts_with("\"2..3\""), "{e}");
    }

    #[test]
    fn lists_of_exactly_n() {
        let count = |n: usize| format!("got {n}");
        let int = |p: &str| Ok(p.trim().parse::<i32>()?);
        assert_eq!(list::<_, 3>("1, 2,3", int, count).unwrap(), [1, 2, 3]);
        let e = list::<_, 3>("1,2", end, count).unwrap_err();
        assert_eq!(e.to_string(), "got 2");
        // A bad item is reported before a wrong length.
        let e = list::<_, 3>("1,y", end, count).unwrap_err();
        assert_eq!(e.to_string(), "\"y\" is not a number");
    }
}
