//! The run file: how `exoglove stop` finds a running `exoglove run` that
//! owns a device, and asks it (through its dashboard's control endpoint) to
//! stop the glove on its own link.
//!
//! Directory: `$EXOGLOVE_RUNTIME_DIR` if set, else `$XDG_RUNTIME_DIR/exoglove`,
//! else `<temp dir>/exoglove-<uid>`. One file per run, `run-<port>.json`,
//! mode 0600: `{"schema_version":1,"url":"http://127.0.0.1:8080",
//! "token":"<hex>","device":"serial:/dev/pts/3","pid":1234}`, removed when
//! the run ends. Requests carry `X-Exoglove-Token: <token>`.

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// The run file's format version.
pub const RUN_FILE_SCHEMA: u32 = 1;

/// One run file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunFile {
    /// [`RUN_FILE_SCHEMA`].
    pub schema_version: u32,
    /// The dashboard's base URL, `http://127.0.0.1:8080`.
    pub url: String,
    /// The token every state-changing request carries.
    pub token: String,
    /// The `--device` the run owns.
    pub device: String,
    /// The run's process id.
    pub pid: u32,
}

/// Where run files live.
pub fn runtime_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("EXOGLOVE_RUNTIME_DIR").filter(|d| !d.is_empty()) {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_RUNTIME_DIR").filter(|d| !d.is_empty()) {
        return PathBuf::from(d).join("exoglove");
    }
    std::env::temp_dir().join(format!("exoglove-{}", uid()))
}

/// This process's user id (the owner of `/proc/self`), 0 if unknown.
fn uid() -> u32 {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata("/proc/self").map_or(0, |m| m.uid())
}

/// A random 128-bit token in hex, from the operating system's generator.
pub fn new_token() -> Result<String> {
    let mut bytes = [0u8; 16];
    std::fs::File::open("/dev/urandom")
        .and_then(|mut f| f.read_exact(&mut bytes))
        .context("cannot read /dev/urandom for the control token")?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// Removes the run file when the run ends.
#[derive(Debug)]
pub struct RunFileGuard {
    path: PathBuf,
}

impl Drop for RunFileGuard {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Writes the run file of this process's run (mode 0600, atomically).
// todo: replaced by exoglove_server's run file at merge
pub fn write_run_file(url: &str, token: &str, device: &str) -> Result<RunFileGuard> {
    use std::os::unix::fs::{DirBuilderExt, OpenOptionsExt};
    let dir = runtime_dir();
    std::fs::DirBuilder::new()
        .recursive(true)
        .mode(0o700)
        .create(&dir)
        .with_context(|| format!("cannot create {}", dir.display()))?;
    let port = url.rsplit(':').next().unwrap_or("0");
    let path = dir.join(format!("run-{port}.json"));
    let tmp = dir.join(format!(".run-{port}.json.{}", std::process::id()));
    let body = serde_json::to_string(&RunFile {
        schema_version: RUN_FILE_SCHEMA,
        url: url.to_owned(),
        token: token.to_owned(),
        device: device.to_owned(),
        pid: std::process::id(),
    })?;
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .mode(0o600)
        .open(&tmp)
        .with_context(|| format!("cannot write {}", tmp.display()))?;
    f.write_all(body.as_bytes())?;
    drop(f);
    std::fs::rename(&tmp, &path).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(RunFileGuard { path })
}

/// Whether process `pid` is alive.
fn alive(pid: u32) -> bool {
    pid != 0 && Path::new("/proc").join(pid.to_string()).exists()
}

/// The same device, whatever the spelling: serial paths compared after
/// resolving symlinks (a `sim --link` path names the pty it points to).
fn same_device(a: &str, b: &str) -> bool {
    fn norm(d: &str) -> String {
        match d.strip_prefix("serial:") {
            Some(p) => std::fs::canonicalize(p)
                .map_or_else(|_| d.to_owned(), |c| format!("serial:{}", c.display())),
            None => d.to_owned(),
        }
    }
    a == b || norm(a) == norm(b)
}

/// The run file of a live run that owns `device`, if there is one. Files
/// that do not parse, of another schema, or of a dead process are skipped.
pub fn find_live_run(device: &str) -> Option<RunFile> {
    let entries = std::fs::read_dir(runtime_dir()).ok()?;
    entries
        .flatten()
        .filter(|e| {
            let n = e.file_name();
            let n = n.to_string_lossy();
            n.starts_with("run-") && n.ends_with(".json")
        })
        .filter_map(|e| std::fs::read_to_string(e.path()).ok())
        .filter_map(|t| serde_json::from_str::<RunFile>(&t).ok())
        .find(|r| {
            r.schema_version == RUN_FILE_SCHEMA && alive(r.pid) && same_device(&r.device, device)
        })
}
