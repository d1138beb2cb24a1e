//! Checks made before a command starts any work: a calibration that takes
//! minutes of holding still must not end in "cannot save".

use anyhow::{Context, Result};
use exoglove_live::profile::ProfileStore;
use std::path::Path;

/// Errors unless profiles of `user` can be saved in `store` (the
/// directory is created and a file written and removed in it).
pub fn profile_dir_writable(store: &ProfileStore, user: &str) -> Result<()> {
    store.check_writable(user).with_context(|| {
        format!(
            "cannot save profiles of {user} in {} (check before starting; pick another with --profile-dir)",
            store.root().display()
        )
    })
}

/// Errors unless the recording at `path` can be created: the file is
/// opened for writing (created if absent, and then removed again; an
/// existing file is not changed here).
pub fn record_path_writable(path: &Path) -> Result<()> {
    let existed = path.exists();
    std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .with_context(|| format!("--record {}: cannot create the recording", path.display()))?;
    if !existed {
        std::fs::remove_file(path)
            .with_context(|| format!("--record {}: cannot remove the probe", path.display()))?;
    }
    Ok(())
}
