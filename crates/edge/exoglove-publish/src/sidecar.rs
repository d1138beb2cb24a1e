//! The `hello` sidecar of a CSV recording: `FILE.hello.json` next to
//! `FILE` (`session.csv` -> `session.csv.hello.json`).
//!
//! A recording's rows hold what was measured (theta, alpha, ok, forces),
//! not what it was measured *with*. The sidecar holds that: the stream's
//! [`HelloMsg`] at the time of the recording (device id and firmware, per
//! joint l1 and the h1..h4 in use, whether they come from a calibration and
//! its E_max, the phalanx lengths), so that `exoglove replay` gives the
//! dashboard the recorded calibration instead of the glove description's
//! nominal geometry.
//!
//! ## Why a sidecar
//!
//! The CSV stays byte-identical to a recording without one, so spreadsheet
//! tools, pandas and older exoglove readers see the same columns and rows
//! (a `#` comment line or extra columns would break them). The sidecar is
//! the stream's own message, so any client that reads `hello` from the
//! WebSocket or the UDP JSON lines reads the sidecar:
//!
//! ```json
//! {
//!   "type": "hello",
//!   "schema_version": 1,
//!   "software_version": "0.1.0",
//!   "device_id": "00c0ffee",
//!   "firmware": "1.2.3",
//!   "joints": [{"name": "index.pip", "l1_mm": 30.0, "h_mm": [20.5, 7.0, 24.1, 10.2],
//!               "calibrated": true, "e_max_deg": 0.21}],
//!   "phalanx_mm": {"index": {"dip": 15.3, "pip": 27.2}}
//! }
//! ```
//!
//! (pretty-printed, one trailing newline; numbers in the shortest form that
//! reads back bit for bit).
//!
//! ## Kill safety
//!
//! The sidecar is written whole to a temporary file in the same directory
//! (`.FILE.hello.json.XXXXXX.tmp`), synced, and renamed over the old one, so
//! a reader (or a process killed at any moment) sees the previous sidecar or
//! the new one, never part of one. A kill can leave the temporary file
//! behind; it is never read. [`CsvRecorder::create`](crate::CsvRecorder::create)
//! removes the sidecar of the recording it truncates, so a new recording is
//! never paired with an old calibration.
//!
//! A mid-recording `hello` (a reconnection, a recalibration) replaces the
//! sidecar: it holds the **latest** `hello` of the recording. Rows recorded
//! before a recalibration were measured with the earlier one.
//!
//! ## Every hello, at its row
//!
//! Once the `hello` changes during a recording, `FILE.hellos.jsonl` beside
//! it keeps **every** `hello` of the recording with the first row it
//! applies to (0-based, the rows that follow the header), one JSON line
//! each, in the order they came ([`HelloHistory`]; a recording whose `hello`
//! never changed has none, and its files are what they always were):
//!
//! ```json
//! {"first_row":0,"hello":{"type":"hello","schema_version":1,...}}
//! {"first_row":5210,"hello":{"type":"hello","schema_version":1,...}}
//! ```
//!
//! so that a replay re-sends each at its place ([`read_hello_history`],
//! `Recording::hellos`). "The first row it applies to" is the first row
//! recorded after the `hello` was announced: the pipeline measures on
//! while a calibration is installed, so the row of the change is exact to
//! a sample or two. Each line is appended with one write and synced; a
//! kill can cut short only the last line, which a reader skips (as it
//! skips a row cut short). The recorder removes it, as the sidecar, when
//! it truncates a recording. A recording without one (made before it
//! existed) replays with its one sidecar `hello`.
//!
//! ## Reading
//!
//! [`parse_hello_sidecar`] accepts only a `hello` of this
//! [`SCHEMA_VERSION`] whose joints build a measurement model
//! ([`exoglove_core::JointModel::new`]) and whose E_max and phalanx lengths
//! are valid; [`read_recording`](crate::read_recording) also requires its
//! joints to be the recording's columns. Anything else is a
//! [`SidecarError`] naming the file and what is wrong.

use crate::message::{HelloMsg, Message, SCHEMA_VERSION};
use exoglove_core::{Geometry, JointModel, ModelError};
use std::collections::BTreeSet;
use std::ffi::OsString;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// What is appended to the recording's file name.
pub const SIDECAR_SUFFIX: &str = ".hello.json";

/// The sidecar of the recording at `recording`: its path with
/// [`SIDECAR_SUFFIX`] appended (`s.csv` -> `s.csv.hello.json`).
pub fn sidecar_path(recording: &Path) -> PathBuf {
    let mut name = OsString::from(recording.as_os_str());
    name.push(SIDECAR_SUFFIX);
    PathBuf::from(name)
}

/// What is appended to the recording's file name for its `hello` history.
pub const HISTORY_SUFFIX: &str = ".hellos.jsonl";

/// The `hello` history of the recording at `recording` (`s.csv` ->
/// `s.csv.hellos.jsonl`).
pub fn history_path(recording: &Path) -> PathBuf {
    let mut name = OsString::from(recording.as_os_str());
    name.push(HISTORY_SUFFIX);
    PathBuf::from(name)
}

/// One `hello` of a recording and the first row it applies to.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedHello {
    /// The first row (0-based, after the header) measured with it.
    pub first_row: u64,
    /// The `hello`.
    pub hello: HelloMsg,
}

/// A sidecar that cannot be written, read or trusted. Every variant names
/// the sidecar file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SidecarError {
    /// Reading, writing, renaming or removing the file failed.
    #[error("hello sidecar {path}: {source}")]
    Io {
        /// The sidecar.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not JSON of a stream message.
    #[error("hello sidecar {path}: {message}")]
    Json {
        /// The sidecar.
        path: PathBuf,
        /// Line, from 1 (0 when the text ended early).
        line: usize,
        /// Column, from 1.
        column: usize,
        /// What the JSON parser said (with the line and column).
        message: String,
    },
    /// The file holds a stream message other than `hello`.
    #[error("hello sidecar {path}: holds a {found:?} message, expected \"hello\"")]
    NotHello {
        /// The sidecar.
        path: PathBuf,
        /// The message's `type`.
        found: &'static str,
    },
    /// The `hello` is of another schema version.
    #[error(
        "hello sidecar {path}: schema_version {found}, this exoglove reads schema_version {supported}"
    )]
    SchemaVersion {
        /// The sidecar.
        path: PathBuf,
        /// The version in the file.
        found: u32,
        /// [`SCHEMA_VERSION`].
        supported: u32,
    },
    /// A joint's name is empty or repeated.
    #[error("hello sidecar {path}: joint name {joint:?} is {problem}")]
    JointName {
        /// The sidecar.
        path: PathBuf,
        /// The name as written.
        joint: String,
        /// `empty` or `repeated`.
        problem: &'static str,
    },
    /// A joint's l1, h1..h4 do not make a linkage.
    #[error("hello sidecar {path}: {source}")]
    Geometry {
        /// The sidecar.
        path: PathBuf,
        /// The model's complaint, naming the joint and the quantity.
        #[source]
        source: ModelError,
    },
    /// Another number is out of its range (E_max, a phalanx length).
    #[error("hello sidecar {path}: {quantity} = {value} is invalid (must be {requirement})")]
    Invalid {
        /// The sidecar.
        path: PathBuf,
        /// What it is (`index.pip e_max_deg`, `phalanx_mm index.dip`).
        quantity: String,
        /// Its value.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// The sidecar's joints are not the recording's columns (the sidecar of
    /// another recording, or of another glove).
    #[error(
        "hello sidecar {path}: its joints {sidecar:?} are not the recording's joint columns {recording:?}"
    )]
    Joints {
        /// The sidecar.
        path: PathBuf,
        /// The sidecar's joints, sorted.
        sidecar: Vec<String>,
        /// The recording's joints, sorted.
        recording: Vec<String>,
    },
}

/// The sidecar's text for `hello`: the tagged [`Message::Hello`],
/// pretty-printed, with a trailing newline.
pub fn sidecar_text(hello: &HelloMsg) -> String {
    let mut text = crate::message::hello_json_pretty(hello);
    text.push('\n');
    text
}

/// Writes `hello` as the sidecar of the recording at `recording`,
/// atomically (temporary file in the same directory, sync, rename; see the
/// [module docs](self)). The sidecar takes the recording's permissions when
/// the recording exists. A `hello` that [`parse_hello_sidecar`] would refuse
/// (a geometry that is no linkage, a NaN that JSON would turn into `null`)
/// is an error and nothing is written. Returns the sidecar's path.
pub fn write_hello_sidecar(recording: &Path, hello: &HelloMsg) -> Result<PathBuf, SidecarError> {
    let path = sidecar_path(recording);
    let io = |source| SidecarError::Io {
        path: path.clone(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut prefix = OsString::from(".");
    prefix.push(path.file_name().unwrap_or_default());
    prefix.push(".");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp");
    // The temporary file is private (0600) by default; a recording's sidecar
    // should be as readable as the recording.
    if let Ok(meta) = std::fs::metadata(recording) {
        builder.permissions(meta.permissions());
    }
    let text = sidecar_text(hello);
    // Never write what the reader refuses: a replay would stop on it.
    parse_hello_sidecar(text.as_bytes(), &path)?;
    let mut tmp = builder.tempfile_in(dir).map_err(io)?;
    tmp.write_all(text.as_bytes()).map_err(io)?;
    tmp.as_file().sync_all().map_err(io)?;
    tmp.persist(&path).map_err(|e| io(e.error))?;
    Ok(path)
}

/// Removes the sidecar of the recording at `recording`, if there is one.
pub fn remove_hello_sidecar(recording: &Path) -> Result<(), SidecarError> {
    let path = sidecar_path(recording);
    match std::fs::remove_file(&path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(source) => Err(SidecarError::Io { path, source }),
    }
}

/// Where a recording's `hello` history stands, for whoever records its
/// hellos: the last `hello` and its first row, and whether the history
/// file was begun (it is, with the first `hello` and the new one, at the
/// first change).
#[derive(Debug, Clone, Default)]
pub struct HelloHistory {
    last: Option<(u64, HelloMsg)>,
    begun: bool,
}

impl HelloHistory {
    /// A history whose recording has `hello` from row `first_row` on, not
    /// yet written.
    pub fn starting(first_row: u64, hello: HelloMsg) -> HelloHistory {
        HelloHistory {
            last: Some((first_row, hello)),
            begun: false,
        }
    }

    /// The recording at `recording` has `hello` from row `row` on: nothing
    /// when it is the last one; at the first change, the last one and this
    /// one are appended to the history file, at later changes this one. A
    /// `hello` that no row was measured with is replaced, not kept (before
    /// the file is begun; after, the reader keeps the last of a row's).
    pub fn record(
        &mut self,
        recording: &Path,
        row: u64,
        hello: &HelloMsg,
    ) -> Result<(), SidecarError> {
        match &self.last {
            Some((_, last)) if last == hello => return Ok(()),
            // No row was measured with the last one (the device connected
            // before the first sample): it never applied; this one replaces it.
            Some((first_row, _)) if !self.begun && *first_row == row => {}
            Some((first_row, last)) if !self.begun => {
                append_hello_history(recording, *first_row, last)?;
                self.begun = true;
                append_hello_history(recording, row, hello)?;
            }
            Some(_) => append_hello_history(recording, row, hello)?,
            None => {}
        }
        self.last = Some((row, hello.clone()));
        Ok(())
    }
}

/// Appends `hello`, applying from row `first_row` on, to the `hello`
/// history of the recording at `recording` (one line, one write, synced;
/// see the [module docs](self#every-hello-at-its-row)). A `hello` the
/// reader would refuse is an error and nothing is written.
pub fn append_hello_history(
    recording: &Path,
    first_row: u64,
    hello: &HelloMsg,
) -> Result<(), SidecarError> {
    let path = history_path(recording);
    let compact = crate::message::hello_json(hello);
    parse_hello_sidecar(compact.as_bytes(), &path)?;
    let line = format!("{{\"first_row\":{first_row},\"hello\":{compact}}}\n");
    let io = |source| SidecarError::Io {
        path: path.clone(),
        source,
    };
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .map_err(io)?;
    f.write_all(line.as_bytes()).map_err(io)?;
    f.sync_data().map_err(io)?;
    Ok(())
}

/// Removes the `hello` history of the recording at `recording`, if any.
pub fn remove_hello_history(recording: &Path) -> Result<(), SidecarError> {
    let path = history_path(recording);
    match std::fs::remove_file(&path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(source) => Err(SidecarError::Io { path, source }),
    }
}

/// Reads the `hello` history of the recording at `recording`: empty when
/// there is none; every whole line checked as a sidecar is
/// ([`parse_hello_sidecar`]), its rows in order (of lines with the same
/// row, the last: the others applied to no row); a last line cut short is
/// skipped. Anything else is an error naming the file and the line.
pub fn read_hello_history(recording: &Path) -> Result<Vec<RecordedHello>, SidecarError> {
    let path = history_path(recording);
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(source) => return Err(SidecarError::Io { path, source }),
    };
    parse_hello_history(&bytes, &path)
}

/// Parses a `hello` history's bytes (see [`read_hello_history`]); `path`
/// names it in errors.
pub fn parse_hello_history(bytes: &[u8], path: &Path) -> Result<Vec<RecordedHello>, SidecarError> {
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Line {
        first_row: u64,
        hello: serde_json::Value,
    }
    let whole = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let mut out: Vec<RecordedHello> = Vec::new();
    for (i, line) in bytes[..whole].split(|&b| b == b'\n').enumerate() {
        if line.iter().all(u8::is_ascii_whitespace) {
            continue;
        }
        let at = |e: serde_json::Error| SidecarError::Json {
            path: path.to_owned(),
            line: i + 1,
            column: e.column(),
            message: format!("line {}: {e}", i + 1),
        };
        let l: Line = serde_json::from_slice(line).map_err(at)?;
        let hello = parse_hello_sidecar(l.hello.to_string().as_bytes(), path)?;
        if let Some(prev) = out.last_mut()
            && l.first_row == prev.first_row
        {
            // The earlier one applied to no row.
            prev.hello = hello;
            continue;
        }
        if let Some(prev) = out.last()
            && l.first_row < prev.first_row
        {
            return Err(SidecarError::Invalid {
                path: path.to_owned(),
                quantity: format!("line {} first_row", i + 1),
                value: l.first_row as f64,
                requirement: "at least the row of the line before",
            });
        }
        out.push(RecordedHello {
            first_row: l.first_row,
            hello,
        });
    }
    Ok(out)
}

/// Reads the sidecar of the recording at `recording`: `Ok(None)` when there
/// is none (a recording made before sidecars, or one that was never sent a
/// `hello`), the checked `hello` when it is valid ([`parse_hello_sidecar`]).
pub fn read_hello_sidecar(recording: &Path) -> Result<Option<HelloMsg>, SidecarError> {
    let path = sidecar_path(recording);
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(source) => return Err(SidecarError::Io { path, source }),
    };
    parse_hello_sidecar(&bytes, &path).map(Some)
}

/// Parses and checks a sidecar's bytes; `path` names it in errors. Accepts
/// exactly what the [module docs](self#reading) say.
pub fn parse_hello_sidecar(bytes: &[u8], path: &Path) -> Result<HelloMsg, SidecarError> {
    let message: Message = serde_json::from_slice(bytes).map_err(|e| SidecarError::Json {
        path: path.to_owned(),
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    })?;
    let hello = match message {
        Message::Hello(h) => h,
        Message::Sample(_) => {
            return Err(SidecarError::NotHello {
                path: path.to_owned(),
                found: "sample",
            });
        }
        Message::Status(_) => {
            return Err(SidecarError::NotHello {
                path: path.to_owned(),
                found: "status",
            });
        }
    };
    if hello.schema_version != SCHEMA_VERSION {
        return Err(SidecarError::SchemaVersion {
            path: path.to_owned(),
            found: hello.schema_version,
            supported: SCHEMA_VERSION,
        });
    }
    let mut names = BTreeSet::new();
    for j in &hello.joints {
        let problem = if j.name.is_empty() {
            Some("empty")
        } else if !names.insert(j.name.as_str()) {
            Some("repeated")
        } else {
            None
        };
        if let Some(problem) = problem {
            return Err(SidecarError::JointName {
                path: path.to_owned(),
                joint: j.name.clone(),
                problem,
            });
        }
        JointModel::new(j.name.as_str(), &Geometry::new(j.l1_mm, j.h_mm)).map_err(|source| {
            SidecarError::Geometry {
                path: path.to_owned(),
                source,
            }
        })?;
        // JSON holds no NaN or infinity; the sign is what can be wrong.
        if let Some(e) = j.e_max_deg
            && !(e.is_finite() && e >= 0.0)
        {
            return Err(SidecarError::Invalid {
                path: path.to_owned(),
                quantity: format!("{} e_max_deg", j.name),
                value: e,
                requirement: "finite and >= 0",
            });
        }
    }
    for (finger, phalanges) in &hello.phalanx_mm {
        for (phalanx, &mm) in phalanges {
            if !(mm.is_finite() && mm > 0.0) {
                return Err(SidecarError::Invalid {
                    path: path.to_owned(),
                    quantity: format!("phalanx_mm {finger}.{phalanx}"),
                    value: mm,
                    requirement: "finite and > 0",
                });
            }
        }
    }
    Ok(hello)
}

/// Checks that the sidecar's joints are the recording's joint columns (as
/// sets: the sidecar lists them in description order, the columns are in
/// name order).
pub fn check_joints(
    hello: &HelloMsg,
    path: &Path,
    recording_joints: &[String],
) -> Result<(), SidecarError> {
    let sidecar: BTreeSet<&str> = hello.joints.iter().map(|j| j.name.as_str()).collect();
    let recording: BTreeSet<&str> = recording_joints.iter().map(String::as_str).collect();
    if sidecar == recording {
        return Ok(());
    }
    Err(SidecarError::Joints {
        path: path.to_owned(),
        sidecar: sidecar.into_iter().map(str::to_owned).collect(),
        recording: recording.into_iter().map(str::to_owned).collect(),
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::message::JointInfo;
    use std::collections::BTreeMap;

    pub(crate) fn hello(h1_mm: f64) -> HelloMsg {
        HelloMsg {
            schema_version: SCHEMA_VERSION,
            software_version: "0.1.0".into(),
            device_id: Some("00c0ffee".into()),
            firmware: Some("1.2.3".into()),
            joints: vec![
                JointInfo {
                    name: "index.pip".into(),
                    l1_mm: 30.0,
                    h_mm: [h1_mm, 7.0 + 1.0 / 3.0, 25.0, 10.5],
                    calibrated: true,
                    e_max_deg: Some(0.1 + 0.2),
                },
                JointInfo {
                    name: "thumb.dip".into(),
                    l1_mm: 25.0,
                    h_mm: [18.0, 6.0, 20.0, 9.0],
                    calibrated: false,
                    e_max_deg: None,
                },
            ],
            phalanx_mm: BTreeMap::from([(
                "index".to_owned(),
                BTreeMap::from([("pip".to_owned(), 27.2), ("dip".to_owned(), 2.0_f64.sqrt())]),
            )]),
            handedness: Some(crate::message::Hand::Right),
        }
    }

    fn parse(text: &str) -> Result<HelloMsg, SidecarError> {
        parse_hello_sidecar(text.as_bytes(), Path::new("r.csv.hello.json"))
    }

    #[test]
    fn the_path_appends_the_suffix() {
        assert_eq!(
            sidecar_path(Path::new("/data/s.csv")),
            Path::new("/data/s.csv.hello.json")
        );
        assert_eq!(sidecar_path(Path::new("s")), Path::new("s.hello.json"));
    }

    #[test]
    fn text_round_trips_bit_for_bit_and_is_the_tagged_message() {
        let h = hello(22.0 + 1e-9);
        let text = sidecar_text(&h);
        assert!(text.ends_with("}\n") && text.lines().count() > 10, "{text}");
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["type"], "hello");
        assert_eq!(parse(&text).unwrap(), h);
        // The compact wire line parses too.
        assert_eq!(parse(&crate::message::hello_json(&h)).unwrap(), h);
    }

    #[test]
    fn what_is_wrong_is_named() {
        let good = sidecar_text(&hello(22.0));
        let cases: [(String, &str); 8] = [
            ("{\"type\":\"hello\",".into(), "at line 1 column 16"),
            (good.replace("\"hello\"", "\"status\""), "missing field"),
            (
                crate::message::sample_json(&crate::SampleMsg {
                    session: 1,
                    seq: 1,
                    device_time_us: 0,
                    capture_ns: 0,
                    publish_ns: 0,
                    joints: BTreeMap::new(),
                    forces_n: vec![],
                    force: None,
                }),
                "holds a \"sample\" message",
            ),
            (
                good.replace("\"schema_version\": 1", "\"schema_version\": 7"),
                "schema_version 7, this exoglove reads schema_version 1",
            ),
            (
                good.replace("thumb.dip", "index.pip"),
                "\"index.pip\" is repeated",
            ),
            (
                good.replace("\"l1_mm\": 25.0", "\"l1_mm\": -25.0"),
                "thumb.dip: l1 = -25 mm",
            ),
            (
                good.replace("0.30000000000000004", "-0.3"),
                "index.pip e_max_deg = -0.3",
            ),
            (good.replace("27.2", "0.0"), "phalanx_mm index.pip = 0"),
        ];
        for (text, want) in cases {
            let e = parse(&text).unwrap_err().to_string();
            assert!(
                e.starts_with("hello sidecar r.csv.hello.json: ") && e.contains(want),
                "{e} (want {want:?})"
            );
        }
    }

    #[test]
    fn joints_must_be_the_recordings_columns() {
        let h = hello(22.0);
        let p = Path::new("r.csv.hello.json");
        check_joints(&h, p, &["thumb.dip".into(), "index.pip".into()]).unwrap();
        let e = check_joints(&h, p, &["index.pip".into()]).unwrap_err();
        assert!(
            matches!(&e, SidecarError::Joints { sidecar, recording, .. }
                if sidecar.len() == 2 && recording.len() == 1),
            "{e}"
        );
    }
}
