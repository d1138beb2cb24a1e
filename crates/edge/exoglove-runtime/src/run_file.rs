//! Finding a running `exoglove run` that owns a device, by the run file its
//! dashboard server writes (`exoglove_server::runfile`: directory, format
//! and token), so that `exoglove stop` can ask that run to stop the glove on
//! its own link.

use exoglove_server::runfile::{RUN_FILE_SCHEMA_VERSION, RunInfo};
use std::path::Path;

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
pub fn find_live_run(device: &str) -> Option<RunInfo> {
    let entries = std::fs::read_dir(exoglove_server::runfile::default_dir()).ok()?;
    entries
        .flatten()
        .filter(|e| {
            let n = e.file_name();
            let n = n.to_string_lossy();
            n.starts_with("run-") && n.ends_with(".json")
        })
        .filter_map(|e| std::fs::read_to_string(e.path()).ok())
        .filter_map(|t| serde_json::from_str::<RunInfo>(&t).ok())
        .find(|r| {
            r.schema_version == RUN_FILE_SCHEMA_VERSION
                && alive(r.pid)
                // A two-glove run names both devices, space-separated.
                && r.device.split_whitespace().any(|d| same_device(d, device))
        })
}
