//! The files of `exoglove design`: a CSV, the figure as SVG and PNG.

use anyhow::Result;
use exoglove_design::report::WrittenFiles;
use std::path::Path;

use crate::cmd::common::OutDir;

/// Writes the table `header` + `rows` (the library's) as `stem.csv`, and
/// `stem.svg`, `stem.png` into `dir`.
pub fn write_outputs<const N: usize>(
    dir: &Path,
    stem: &str,
    (header, rows): ([&str; N], Vec<[String; N]>),
    figure: &exoglove_plot::Figure,
) -> Result<WrittenFiles> {
    let csv = crate::cmd::common::csv_bytes(header, rows)?;
    let svg = exoglove_plot::render_svg(figure)?;
    let png = exoglove_plot::render_png(figure)?;
    let dir = OutDir::create(dir)?;
    let write = |ext: &str, bytes: &[u8]| dir.write(&format!("{stem}.{ext}"), bytes);
    Ok(WrittenFiles {
        csv: write("csv", &csv)?,
        svg: write("svg", svg.as_bytes())?,
        png: write("png", &png)?,
    })
}

/// `wrote CSV` and the figures, one per line.
pub fn wrote(f: &WrittenFiles) -> String {
    format!("\nwrote {}\n      {}\n      {}", f.csv, f.svg, f.png)
}
