//! The glove description of a live command: `--glove FILE` or the shipped one.

use anyhow::{Context, Result};
use exoglove_glove::GloveDescription;
use std::path::Path;

/// Loads `--glove FILE`, or the shipped description.
pub fn load_glove(path: Option<&Path>) -> Result<GloveDescription> {
    match path {
        None => Ok(GloveDescription::default_glove()),
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read glove description {}", p.display()))?;
            Ok(GloveDescription::from_toml_str(&text)?)
        }
    }
}
