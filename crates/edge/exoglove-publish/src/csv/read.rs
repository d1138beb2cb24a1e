//! The reader of a CSV recording ([`super`] says the format): the header,
//! then every whole row, each value checked.

use crate::recording::Recording;
use crate::sidecar::{self, SidecarError};
use crate::skeleton;
use crate::{JointValue, SampleMsg};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The fixed leading columns.
pub(super) const FIXED: [&str; 4] = ["seq", "device_time_us", "capture_ns", "publish_ns"];
/// Why a value that is not finite is refused, by the reader and the recorder.
pub(super) const NOT_FINITE: &str = "not a finite number";
/// The column after [`FIXED`] (absent in older recordings).
pub(super) const SESSION: &str = "session";

/// A recording that cannot be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordingError {
    /// The file cannot be read.
    #[error("recording {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The header is not an exoglove recording's.
    #[error("recording header: column {column} is {found:?}, expected {expected}")]
    Header {
        /// Column number, from 1.
        column: usize,
        /// What the header says.
        found: String,
        /// What it should say.
        expected: String,
    },
    /// A row does not parse.
    #[error("recording line {line}: column {column:?} = {value:?}: {reason}")]
    Row {
        /// Line number in the file, from 1.
        line: u64,
        /// Column name.
        column: String,
        /// The field as written.
        value: String,
        /// Why it is invalid.
        reason: String,
    },
    /// The CSV structure is broken (e.g. a row with the wrong number of fields).
    #[error("recording line {line}: {message}")]
    Csv {
        /// Line number in the file, from 1 (0 if unknown).
        line: u64,
        /// What the CSV parser said.
        message: String,
    },
    /// The recording's `hello` sidecar is unreadable or does not fit it.
    #[error(transparent)]
    Sidecar(#[from] SidecarError),
}

/// Reads the recording at `path` (see [`parse_recording`]) and its `hello`
/// sidecar, if there is one, into [`Recording::hello`]. A sidecar that is
/// unreadable, invalid, or lists other joints than the recording's columns
/// is an error ([`RecordingError::Sidecar`]), not ignored: a replay would
/// otherwise show a calibration that was not the recorded one.
pub fn read_recording(path: impl AsRef<Path>) -> Result<Recording, RecordingError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| RecordingError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut rec = parse_recording(&bytes)?;
    if let Some(hello) = sidecar::read_hello_sidecar(path)? {
        // A recording killed before its first batch has no header to check against.
        if !rec.joints.is_empty() {
            sidecar::check_joints(&hello, &sidecar::sidecar_path(path), &rec.joints)?;
        }
        rec.hello = Some(hello);
    }
    let history = sidecar::read_hello_history(path)?;
    if !rec.joints.is_empty() {
        for h in &history {
            sidecar::check_joints(&h.hello, &sidecar::history_path(path), &rec.joints)?;
        }
    }
    rec.hellos = history;
    Ok(rec)
}

/// Parses a recording: the header, then every **whole** row. A trailing line
/// without its `\n` (a write cut short) is skipped and counted in
/// [`Recording::skipped_partial_bytes`]; anything malformed before it is an
/// error naming the line and column. The bytes are the CSV alone:
/// [`Recording::hello`] is `None` ([`read_recording`] reads the sidecar).
pub fn parse_recording(bytes: &[u8]) -> Result<Recording, RecordingError> {
    let whole = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let skipped_partial_bytes = bytes.len() - whole;
    let mut reader = ::csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(&bytes[..whole]);
    let headers = reader.headers().map_err(csv_error)?.clone();
    if headers.is_empty() || whole == 0 {
        return Ok(Recording {
            joints: Vec::new(),
            force_channels: 0,
            samples: Vec::new(),
            skipped_partial_bytes,
            hello: None,
            hellos: Vec::new(),
        });
    }
    let (joints, force_channels, has_session) = parse_header(&headers)?;
    let first_joint = FIXED.len() + usize::from(has_session);
    let mut samples = Vec::new();
    for record in reader.records() {
        let record = record.map_err(csv_error)?;
        let line = record.position().map_or(0, |p| p.line());
        let field = |i: usize| (headers.get(i).unwrap_or(""), record.get(i).unwrap_or(""));
        let int = |i: usize| -> Result<u64, RecordingError> {
            let (column, value) = field(i);
            value.parse::<u64>().map_err(|e| RecordingError::Row {
                line,
                column: column.to_owned(),
                value: value.to_owned(),
                reason: e.to_string(),
            })
        };
        // A value that is not finite (NaN, inf, 1e999) is no reading: the
        // recorder never writes one, and published it would be `null`.
        let float = |i: usize| -> Result<f64, RecordingError> {
            let (column, value) = field(i);
            let row = |reason: String| RecordingError::Row {
                line,
                column: column.to_owned(),
                value: value.to_owned(),
                reason,
            };
            match value.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(row(NOT_FINITE.into())),
                Err(e) => Err(row(e.to_string())),
            }
        };
        let seq = u32::try_from(int(0)?).map_err(|e| RecordingError::Row {
            line,
            column: "seq".into(),
            value: record.get(0).unwrap_or("").to_owned(),
            reason: e.to_string(),
        })?;
        let mut joint_values = BTreeMap::new();
        for (j, name) in joints.iter().enumerate() {
            let base = first_joint + 3 * j;
            let (column, value) = field(base + 2);
            let ok = match value {
                "1" | "true" => true,
                "0" | "false" => false,
                _ => {
                    return Err(RecordingError::Row {
                        line,
                        column: column.to_owned(),
                        value: value.to_owned(),
                        reason: "expected 1 or 0".into(),
                    });
                }
            };
            joint_values.insert(
                name.clone(),
                JointValue {
                    theta_rad: float(base)?,
                    alpha_rad: float(base + 1)?,
                    ok,
                },
            );
        }
        let first_force = first_joint + 3 * joints.len();
        let session = if has_session {
            let v = int(FIXED.len())?;
            u32::try_from(v).map_err(|e| RecordingError::Row {
                line,
                column: SESSION.into(),
                value: v.to_string(),
                reason: e.to_string(),
            })?
        } else {
            0
        };
        let forces_n = (0..force_channels)
            .map(|i| float(first_force + i))
            .collect::<Result<Vec<_>, _>>()?;
        samples.push(SampleMsg {
            seq,
            session,
            device_time_us: int(1)?,
            capture_ns: int(2)?,
            publish_ns: int(3)?,
            joints: joint_values,
            forces_n,
            force: None,
        });
    }
    Ok(Recording {
        joints,
        force_channels,
        samples,
        skipped_partial_bytes,
        hello: None,
        hellos: Vec::new(),
    })
}

fn csv_error(e: ::csv::Error) -> RecordingError {
    RecordingError::Csv {
        line: e.position().map_or(0, |p| p.line()),
        message: e.to_string(),
    }
}

/// Whether a joint name can head CSV columns as the recorder writes them
/// (unquoted): not empty, no comma, quote or line break.
pub(super) fn is_column_name(name: &str) -> bool {
    !name.is_empty() && !name.contains([',', '"', '\n', '\r'])
}

/// The header's joints, force channels, and whether it has the `session` column.
fn parse_header(
    headers: &::csv::StringRecord,
) -> Result<(Vec<String>, usize, bool), RecordingError> {
    let bad = |column: usize, expected: String| RecordingError::Header {
        column: column + 1,
        found: headers.get(column).unwrap_or("").to_owned(),
        expected,
    };
    for (i, want) in FIXED.iter().enumerate() {
        if headers.get(i) != Some(want) {
            return Err(bad(i, (*want).to_owned()));
        }
    }
    let has_session = headers.get(FIXED.len()) == Some(SESSION);
    let mut joints = Vec::new();
    let mut i = FIXED.len() + usize::from(has_session);
    while let Some(name) = headers.get(i).and_then(|h| h.strip_suffix(".theta_rad")) {
        // What the recorder cannot write is no recording's: refused the same.
        if !is_column_name(name) {
            return Err(bad(
                i,
                "<joint>.theta_rad with a joint name that is not empty and holds no comma, quote or line break".into(),
            ));
        }
        // A repeated joint would keep only its last columns' values.
        if joints.iter().any(|j| j == name) {
            return Err(bad(
                i,
                format!("a joint not already in the header ({name} is repeated)"),
            ));
        }
        for (k, suffix) in [(1, "alpha_rad"), (2, "ok")] {
            let want = format!("{name}.{suffix}");
            if headers.get(i + k) != Some(want.as_str()) {
                return Err(bad(i + k, want));
            }
        }
        joints.push(name.to_owned());
        i += 3;
    }
    let mut forces = 0;
    while i < headers.len() && !headers.get(i).is_some_and(|h| h.starts_with("xr.")) {
        let want = format!("force{forces}_n");
        if headers.get(i) != Some(want.as_str()) {
            return Err(bad(i, format!("<joint>.theta_rad or {want}")));
        }
        forces += 1;
        i += 1;
    }
    // The skeleton's columns (`--skeleton openxr`), all or none: a replay
    // reads the joints and recomputes nothing from them.
    if i < headers.len() {
        let want = skeleton::csv_columns();
        for (k, w) in want.iter().enumerate() {
            if headers.get(i + k) != Some(w.as_str()) {
                return Err(bad(i + k, w.clone()));
            }
        }
        if headers.len() != i + want.len() {
            return Err(bad(i + want.len(), "the end of the header".into()));
        }
    }
    Ok((joints, forces, has_session))
}
