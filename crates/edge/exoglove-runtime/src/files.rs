//! The files a plan names, read and checked before any work starts: a
//! calibration that takes minutes of holding still must not end in
//! "cannot save".

use crate::error::{Result, RuntimeError};
use exoglove_glove::GloveDescription;
use exoglove_live::profile::ProfileStore;
use std::path::Path;

/// Loads a glove description, or the shipped one.
pub fn load_glove(path: Option<&Path>) -> Result<GloveDescription> {
    match path {
        None => Ok(GloveDescription::default_glove()),
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| RuntimeError::file("cannot read glove description", p, e))?;
            Ok(GloveDescription::from_toml_str(&text)?)
        }
    }
}

/// Reads a text file that the plan names (`what` says what it is for).
pub fn read_text(what: &'static str, path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| RuntimeError::file(what, path, e))
}

/// Errors unless profiles of `user` can be saved in `store` (the
/// directory is created and a file written and removed in it).
pub fn profile_dir_writable(store: &ProfileStore, user: &str) -> Result<()> {
    store.check_writable(user).map_err(|e| {
        RuntimeError::step(
            format!(
                "cannot save profiles of {user} in {} (check before starting; pick another with --profile-dir)",
                store.root().display()
            ),
            e,
        )
    })
}

/// Errors unless the recording at `path` can be created: the file is
/// opened for writing (created if absent, and then removed again; an
/// existing file is not changed here).
pub fn record_path_writable(path: &Path) -> Result<()> {
    let existed = path.exists();
    let what = || format!("--record {}", path.display());
    std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .map_err(|e| RuntimeError::step(format!("{}: cannot create the recording", what()), e))?;
    if !existed {
        std::fs::remove_file(path)
            .map_err(|e| RuntimeError::step(format!("{}: cannot remove the probe", what()), e))?;
    }
    Ok(())
}
