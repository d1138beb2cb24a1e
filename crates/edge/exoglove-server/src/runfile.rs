//! The run file: where local programs (a Unity app, a Python script,
//! `exoglove stop`) find a running server's address and token, as Jupyter
//! does.
//!
//! - Directory ([`default_dir`]): `$EXOGLOVE_RUNTIME_DIR` if set, else
//!   `$XDG_RUNTIME_DIR/exoglove`, else `<temp dir>/exoglove-<uid>`; created
//!   with mode 0700, and refused when it belongs to another user or others
//!   may write to it.
//! - File: `run-<port>.json`, mode 0600, written whole to a temporary file
//!   and renamed into place (a reader never sees half of it):
//!
//!   ```json
//!   {"schema_version":1,"url":"http://127.0.0.1:8080","token":"<32 hex digits>","device":"serial:/dev/pts/3","pid":1234}
//!   ```
//!
//! - Removed when the server shuts down ([`RunFile`] is a guard).

use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The run file's schema version.
pub const RUN_FILE_SCHEMA_VERSION: u32 = 1;

/// The run file's contents.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunInfo {
    /// [`RUN_FILE_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Where a local client reaches the server, without a trailing slash
    /// (`http://127.0.0.1:8080`; loopback when bound to every interface).
    pub url: String,
    /// The run's token, for [`crate::security::TOKEN_HEADER`].
    pub token: String,
    /// The device the pipeline reads (`serial:/dev/pts/3`, `sim`, a file).
    pub device: String,
    /// The server's process id.
    pub pid: u32,
}

/// The run file could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunFileError {
    /// The directory or the file could not be created or written.
    #[error(
        "cannot write the run file in {dir}: {source} (set EXOGLOVE_RUNTIME_DIR to a private directory)"
    )]
    Io {
        /// The run-file directory.
        dir: PathBuf,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// The directory is not private to this user.
    #[error(
        "the run-file directory {dir} {problem}; set EXOGLOVE_RUNTIME_DIR to a private directory"
    )]
    NotPrivate {
        /// The run-file directory.
        dir: PathBuf,
        /// What is wrong with it.
        problem: &'static str,
    },
}

/// The run-file directory from the environment (see the module docs).
pub fn default_dir() -> PathBuf {
    dir_from(
        std::env::var_os("EXOGLOVE_RUNTIME_DIR"),
        std::env::var_os("XDG_RUNTIME_DIR"),
    )
}

fn dir_from(exoglove: Option<std::ffi::OsString>, xdg: Option<std::ffi::OsString>) -> PathBuf {
    if let Some(d) = exoglove.filter(|d| !d.is_empty()) {
        return PathBuf::from(d);
    }
    if let Some(d) = xdg.filter(|d| !d.is_empty()) {
        return PathBuf::from(d).join("exoglove");
    }
    std::env::temp_dir().join(format!("exoglove-{}", uid()))
}

#[cfg(unix)]
fn uid() -> u32 {
    rustix::process::getuid().as_raw()
}

#[cfg(not(unix))]
fn uid() -> u32 {
    0
}

/// The file name of the run file of the server on `port`.
pub fn file_name(port: u16) -> String {
    format!("run-{port}.json")
}

/// A written run file; dropping it removes the file.
#[derive(Debug)]
pub struct RunFile {
    path: PathBuf,
}

impl RunFile {
    /// Writes `info` as `dir/run-<port>.json` (see the module docs).
    pub fn create(dir: &Path, port: u16, info: &RunInfo) -> Result<RunFile, RunFileError> {
        let io = |source| RunFileError::Io {
            dir: dir.to_owned(),
            source,
        };
        private_dir(dir)?;
        let path = dir.join(file_name(port));
        let tmp = dir.join(format!(".{}.{}.tmp", file_name(port), std::process::id()));
        let mut text = serde_json::to_string(info).map_err(|e| io(e.into()))?;
        text.push('\n');
        let _ = std::fs::remove_file(&tmp);
        let written = (|| {
            let mut f = private_file(&tmp)?;
            f.write_all(text.as_bytes())?;
            f.sync_all()?;
            std::fs::rename(&tmp, &path)
        })();
        if let Err(e) = written {
            let _ = std::fs::remove_file(&tmp);
            return Err(io(e));
        }
        Ok(RunFile { path })
    }

    /// Where the file is.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for RunFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(unix)]
fn private_file(path: &Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(0o600)
        .open(path)
}

#[cfg(not(unix))]
fn private_file(path: &Path) -> std::io::Result<std::fs::File> {
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
}

/// Creates `dir` (0700) or checks that it is this user's and private.
#[cfg(unix)]
fn private_dir(dir: &Path) -> Result<(), RunFileError> {
    use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
    let io = |source| RunFileError::Io {
        dir: dir.to_owned(),
        source,
    };
    std::fs::DirBuilder::new()
        .recursive(true)
        .mode(0o700)
        .create(dir)
        .map_err(io)?;
    let meta = std::fs::metadata(dir).map_err(io)?;
    let refuse = |problem| {
        Err(RunFileError::NotPrivate {
            dir: dir.to_owned(),
            problem,
        })
    };
    if !meta.is_dir() {
        return refuse("is not a directory");
    }
    if meta.uid() != uid() {
        return refuse("belongs to another user");
    }
    if meta.mode() & 0o077 != 0 {
        // Ours but open to others (made by hand): make it private.
        std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o700)).map_err(io)?;
    }
    Ok(())
}

#[cfg(not(unix))]
fn private_dir(dir: &Path) -> Result<(), RunFileError> {
    std::fs::create_dir_all(dir).map_err(|source| RunFileError::Io {
        dir: dir.to_owned(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_directory_follows_the_environment_in_order() {
        assert_eq!(
            dir_from(Some("/a".into()), Some("/run/user/1".into())),
            PathBuf::from("/a")
        );
        assert_eq!(
            dir_from(Some("".into()), Some("/run/user/1".into())),
            PathBuf::from("/run/user/1/exoglove")
        );
        let tmp = dir_from(None, None);
        assert!(tmp.starts_with(std::env::temp_dir()));
        assert_eq!(
            tmp.file_name().unwrap().to_string_lossy(),
            format!("exoglove-{}", uid())
        );
    }
}
