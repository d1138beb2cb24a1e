//! The CSV recording (`--record FILE`) and its reader.
//!
//! ## Format
//!
//! One header line, then one row per sample. Columns, all unit-suffixed:
//!
//! ```text
//! seq,device_time_us,capture_ns,publish_ns,session,<joint>.theta_rad,<joint>.alpha_rad,<joint>.ok,...,force0_n,force1_n,...
//! ```
//!
//! `session` counts the run's connections to the glove (1, then one more on
//! every reconnect): the device restarts `seq` when it restarts, so a row is
//! named by `(session, seq)`. Files written before the column existed have no
//! `session`; the reader gives their rows session 0.
//!
//! With `--skeleton openxr` the 26 OpenXR joints follow, nine columns each
//! (`xr.<joint>.x_m,y_m,z_m` position in metres, `qx,qy,qz,qw` the unit
//! quaternion, `radius_m`, `measured` 1 or 0; see [`crate::skeleton`]).
//!
//! The joints come in name order (as in [`SampleMsg::joints`]), three columns
//! each; `ok` is `1` or `0`; forces come last, by channel. The joint set and
//! the number of force channels are fixed by the first sample: a later sample
//! with other joints is an error, not a silently different file. Numbers are
//! written in Rust's shortest round-trip form, so a replay reproduces the
//! recorded values bit for bit.
//!
//! Every number is finite: the reader refuses a value that is not (`NaN`,
//! `inf`, `1e999`, which parses to infinity) in a joint's `theta_rad` or
//! `alpha_rad` or a `force<i>_n` column, with
//! [`RecordingError::Row`] naming the line, the column and the value, so a
//! replay never publishes a `null` angle (JSON has no NaN) beside
//! `"ok":true`. The recorder likewise refuses to write such a sample (an
//! error naming it; the row is not recorded and the file stays readable);
//! the live stream never makes one.
//!
//! ## Kill safety
//!
//! Rows are formatted whole into a batch buffer and the batch goes to the
//! file in **one write of complete lines**, as soon as it holds
//! [`FLUSH_ROWS`] (64) rows, or a row comes [`FLUSH_DEVICE_US`] (50 ms) of
//! device time or more after the batch's first (or from another session, or
//! earlier on the device clock), or the batch passes 64 KiB, and at every
//! [`Publisher::flush`] (the pipeline calls it about once a second, which
//! writes what a stream that went quiet left in the batch). A process killed
//! at any moment, even by `kill -9`, therefore leaves a file of whole rows,
//! and loses at most the batch not yet written: **at most the last 63 rows
//! accepted, all of one session and within 50 ms of device time of each
//! other** (at 1 kHz, about the last 50 rows). The write is the only I/O,
//! to the operating system's page cache, never waited for on the disk (no
//! `fsync`): what the file was given survives the death of the process, but
//! a power loss may lose more, as the system decides.
//!
//! ## A write that fails
//!
//! A recording never keeps a half row nor goes on silently. When a write
//! fails (disk full, `ENOSPC`; file-size limit, `EFBIG`; an I/O error), the
//! recorder keeps what fitted: the write goes as far as the file takes it,
//! and the file is cut back to the last whole row in it (with the header, if
//! that fitted). It then stops recording, and returns an error naming the
//! file, the rows kept and the cause ([`PublishError::RecordingStopped`], which
//! [ends the run](PublishError::ends_run): the pipeline stops with it
//! instead of counting it, vents the glove and sends Stop). A file-size
//! limit is met as a failed write only if SIGXFSZ does not kill the process
//! first; `exoglove run` handles that signal. Should
//! a write be cut short and the process die before the cut (power loss, a
//! kill landing inside the `write(2)` itself), the reader drops the trailing
//! partial line: [`read_recording`] returns only whole rows and says how many
//! bytes it skipped.
//!
//! ## The `hello` sidecar
//!
//! The rows say what was measured, not what with: the calibration, device
//! and phalanx lengths of the stream's `hello` go to a sidecar
//! `FILE.hello.json`, written atomically whenever the recorder is passed a
//! `hello` ([`Publisher::hello`], [`CsvRecorder::record_hello`]) and read
//! back by [`read_recording`] into [`Recording::hello`](crate::Recording::hello). The CSV itself is
//! the same with or without it. Format, kill safety and checks: [`crate::sidecar`].

mod read;

pub use read::{RecordingError, parse_recording, read_recording};

use crate::sidecar::{self, SidecarError};
use crate::skeleton::{self, SkeletonMsg};
use crate::{HelloMsg, PublishError, Publisher, SampleMsg};
use read::{FIXED, NOT_FINITE, SESSION, is_column_name};
use std::fmt::Write as _;
use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

const NAME: &str = "csv";
/// A batch is written once it holds this many bytes (a few rows of a
/// glove with many joints and the skeleton's columns), whatever its rows.
const BATCH_BYTES: usize = 64 * 1024;
/// A batch is written once it holds this many rows: a hard kill loses fewer
/// (see the [module docs](self)).
pub const FLUSH_ROWS: u64 = 64;
/// A batch is written once a row comes this much device time after the
/// batch's first row (or from another session, or earlier): the rows a hard
/// kill loses span less than this (see the [module docs](self)).
pub const FLUSH_DEVICE_US: u64 = 50_000;

/// Writes a CSV recording, whole rows only (see the [module docs](self)).
#[derive(Debug)]
pub struct CsvRecorder {
    file: File,
    path: PathBuf,
    /// Joint names and force channel count, fixed by the first sample.
    layout: Option<(Vec<String>, usize)>,
    batch: String,
    rows: u64,
    /// Rows in `batch`, not yet written.
    batch_rows: u64,
    /// The session and device time of the first row in `batch`.
    batch_start: Option<(u32, u64)>,
    /// Whether `batch` starts with the header (not yet written).
    header_pending: bool,
    /// Bytes and rows in the file: whole lines only.
    written_bytes: u64,
    written_rows: u64,
    /// Set once a write failed: the recording has stopped.
    stopped: bool,
    /// The `hello` in the sidecar, once one was written.
    hello: Option<HelloMsg>,
    /// Whether the header has the skeleton's columns (fixed by the first sample).
    with_skeleton: bool,
    /// `rows`, for whoever records a `hello` from another thread
    /// ([`CsvRecorder::row_counter`]).
    shared_rows: Arc<AtomicU64>,
    /// The hellos recorded here, for the history of a changed `hello`.
    history: sidecar::HelloHistory,
}

impl CsvRecorder {
    /// Creates (or truncates) the recording at `path`. The header is written
    /// with the first batch, from the first sample's joints. The sidecar of
    /// the recording being truncated, if any, is removed: it described
    /// another recording.
    pub fn create(path: impl AsRef<Path>) -> Result<CsvRecorder, PublishError> {
        let path = path.as_ref().to_path_buf();
        let file = File::create(&path).map_err(|source| PublishError::Io {
            publisher: format!("{NAME} {}", path.display()),
            source,
        })?;
        let rec = CsvRecorder {
            file,
            path,
            layout: None,
            batch: String::with_capacity(BATCH_BYTES + 4096),
            rows: 0,
            batch_rows: 0,
            batch_start: None,
            header_pending: false,
            written_bytes: 0,
            written_rows: 0,
            stopped: false,
            hello: None,
            with_skeleton: false,
            shared_rows: Arc::new(AtomicU64::new(0)),
            history: sidecar::HelloHistory::default(),
        };
        sidecar::remove_hello_sidecar(&rec.path).map_err(|e| rec.sidecar_error(&e))?;
        sidecar::remove_hello_history(&rec.path).map_err(|e| rec.sidecar_error(&e))?;
        Ok(rec)
    }

    /// Writes `hello` to the recording's sidecar (`FILE.hello.json`),
    /// atomically, replacing the previous one; a `hello` equal to the one
    /// already written is not written again. Call it when the recording
    /// starts and whenever the calibration or the device changes (the
    /// [`Publisher::hello`] of this recorder does).
    // `exoglove run` calls it when the recording starts; later hellos (the
    // device on connect, a recalibration) go to the same file through the
    // CLI's live state, which the pipeline's publishers do not see.
    pub fn record_hello(&mut self, hello: &HelloMsg) -> Result<(), PublishError> {
        if self.hello.as_ref() == Some(hello) {
            return Ok(());
        }
        sidecar::write_hello_sidecar(&self.path, hello).map_err(|e| self.sidecar_error(&e))?;
        let mut history = std::mem::take(&mut self.history);
        let kept = history.record(&self.path, self.rows, hello);
        self.history = history;
        kept.map_err(|e| self.sidecar_error(&e))?;
        self.hello = Some(hello.clone());
        Ok(())
    }

    /// The count of rows accepted so far, shared: the index of the next row,
    /// for a `hello` recorded from elsewhere
    /// ([`sidecar::HelloHistory`], which `exoglove run`'s live state keeps
    /// for a recalibration).
    pub fn row_counter(&self) -> Arc<AtomicU64> {
        Arc::clone(&self.shared_rows)
    }

    /// The recording's sidecar file (written once a `hello` is recorded).
    pub fn sidecar_path(&self) -> PathBuf {
        sidecar::sidecar_path(&self.path)
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Rows accepted so far (written or still in the batch).
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Rows in the file so far (whole lines, written).
    pub fn rows_written(&self) -> u64 {
        self.written_rows
    }

    /// Whether a write failed and the recording stopped.
    pub fn stopped(&self) -> bool {
        self.stopped
    }

    fn sidecar_error(&self, e: &SidecarError) -> PublishError {
        self.other(e.to_string())
    }

    fn other(&self, message: String) -> PublishError {
        PublishError::Other {
            publisher: format!("{NAME} {}", self.path.display()),
            message,
        }
    }

    fn start(&mut self, sample: &SampleMsg, with_skeleton: bool) -> Result<(), PublishError> {
        let mut header = FIXED.join(",");
        header.push(',');
        header.push_str(SESSION);
        for name in sample.joints.keys() {
            if !is_column_name(name) {
                return Err(self.other(format!(
                    "joint name {name:?} cannot be a CSV column (empty, or holds a comma, quote or line break)"
                )));
            }
            for suffix in ["theta_rad", "alpha_rad", "ok"] {
                let _ = write!(header, ",{name}.{suffix}");
            }
        }
        for i in 0..sample.forces_n.len() {
            let _ = write!(header, ",force{i}_n");
        }
        if with_skeleton {
            for c in skeleton::csv_columns() {
                let _ = write!(header, ",{c}");
            }
        }
        self.with_skeleton = with_skeleton;
        header.push('\n');
        self.batch.push_str(&header);
        self.header_pending = true;
        self.layout = Some((
            sample.joints.keys().cloned().collect(),
            sample.forces_n.len(),
        ));
        Ok(())
    }

    fn write_batch(&mut self) -> Result<(), PublishError> {
        if self.stopped {
            return Err(PublishError::RecordingStopped {
                path: self.path.clone(),
                rows_kept: self.written_rows,
                rows_lost: self.rows - self.written_rows,
                cut_back: true,
                source: std::io::Error::other("an earlier write failed"),
            });
        }
        if self.batch.is_empty() {
            return Ok(());
        }
        // One write of complete lines: the kill-safety of the format. Only
        // a failing file (full, at its size limit) takes less: then the
        // rest is tried until the write fails, so that what fits is kept.
        let Err(Cut {
            keep_bytes,
            rows_kept,
            source,
        }) = write_rows(&mut self.file, self.batch.as_bytes(), self.header_pending)
        else {
            self.written_bytes += self.batch.len() as u64;
            self.written_rows += self.batch_rows;
            self.clear_batch();
            return Ok(());
        };
        // The file may end mid-row: cut it back to the last whole line that
        // fitted, keep those rows, then stop recording.
        self.stopped = true;
        let cut = self.file.set_len(self.written_bytes + keep_bytes as u64);
        self.written_bytes += keep_bytes as u64;
        self.written_rows += rows_kept;
        self.clear_batch();
        Err(PublishError::RecordingStopped {
            path: self.path.clone(),
            rows_kept: self.written_rows,
            rows_lost: self.rows - self.written_rows,
            cut_back: cut.is_ok(),
            source,
        })
    }

    fn clear_batch(&mut self) {
        self.batch.clear();
        self.batch_rows = 0;
        self.batch_start = None;
        self.header_pending = false;
    }

    /// Whether the batch, with its newest row at (`session`,
    /// `device_time_us`), is due to be written: it holds [`FLUSH_ROWS`]
    /// rows, or [`BATCH_BYTES`], or the newest row is [`FLUSH_DEVICE_US`]
    /// or more after the first (or of another session, or earlier: the
    /// device restarted its clock).
    fn batch_due(&mut self, session: u32, device_time_us: u64) -> bool {
        let (first_session, first_us) = *self.batch_start.get_or_insert((session, device_time_us));
        self.batch_rows >= FLUSH_ROWS
            || self.batch.len() >= BATCH_BYTES
            || first_session != session
            || device_time_us
                .checked_sub(first_us)
                .is_none_or(|d| d >= FLUSH_DEVICE_US)
    }
}

impl CsvRecorder {
    fn row(
        &mut self,
        sample: &SampleMsg,
        skeleton: Option<&SkeletonMsg>,
    ) -> Result<(), PublishError> {
        if self.stopped {
            return self.write_batch();
        }
        match &self.layout {
            None => self.start(sample, skeleton.is_some())?,
            Some((joints, forces)) => {
                if *forces != sample.forces_n.len()
                    || joints.len() != sample.joints.len()
                    || !joints.iter().zip(sample.joints.keys()).all(|(a, b)| a == b)
                {
                    return Err(self.other(format!(
                        "sample {} has joints {:?} and {} force channels; the recording's header has {:?} and {}",
                        sample.seq,
                        sample.joints.keys().collect::<Vec<_>>(),
                        sample.forces_n.len(),
                        joints,
                        forces
                    )));
                }
                if self.with_skeleton != skeleton.is_some() {
                    return Err(self.other(format!(
                        "sample {} {} a skeleton; the recording's header {}",
                        sample.seq,
                        if skeleton.is_some() { "has" } else { "has no" },
                        if self.with_skeleton {
                            "has skeleton columns"
                        } else {
                            "has none"
                        }
                    )));
                }
            }
        }
        // What the reader would refuse is not written: one such row would
        // make the whole file unreadable.
        if let Some((column, value)) = non_finite(sample) {
            return Err(self.other(format!(
                "sample {} has {column} = {value}, {NOT_FINITE}: the row is not recorded",
                sample.seq
            )));
        }
        let b = &mut self.batch;
        let _ = write!(
            b,
            "{},{},{},{},{}",
            sample.seq, sample.device_time_us, sample.capture_ns, sample.publish_ns, sample.session
        );
        for v in sample.joints.values() {
            let _ = write!(
                b,
                ",{},{},{}",
                v.theta_rad,
                v.alpha_rad,
                if v.ok { 1 } else { 0 }
            );
        }
        for f in &sample.forces_n {
            let _ = write!(b, ",{f}");
        }
        if let Some(sk) = skeleton {
            for j in &sk.joints {
                for v in j.position_m.iter().chain(&j.orientation_xyzw) {
                    let _ = write!(b, ",{v}");
                }
                let _ = write!(b, ",{},{}", j.radius_m, if j.measured { 1 } else { 0 });
            }
        }
        b.push('\n');
        self.rows += 1;
        self.shared_rows.store(self.rows, Ordering::Relaxed);
        self.batch_rows += 1;
        if self.batch_due(sample.session, sample.device_time_us) {
            self.write_batch()?;
        }
        Ok(())
    }
}

impl Publisher for CsvRecorder {
    fn name(&self) -> &str {
        NAME
    }

    fn publish(&mut self, sample: &SampleMsg, _json: &str) -> Result<(), PublishError> {
        self.row(sample, None)
    }

    fn publish_skeleton(
        &mut self,
        sample: &SampleMsg,
        skeleton: &SkeletonMsg,
        _json: &str,
    ) -> Result<(), PublishError> {
        self.row(sample, Some(skeleton))
    }

    fn hello(&mut self, hello: &HelloMsg, _json: &str) -> Result<(), PublishError> {
        self.record_hello(hello)
    }

    fn flush(&mut self) -> Result<(), PublishError> {
        self.write_batch()?;
        self.file.flush().map_err(|source| PublishError::Io {
            publisher: format!("{NAME} {}", self.path.display()),
            source,
        })
    }
}

impl Drop for CsvRecorder {
    fn drop(&mut self) {
        // Best effort on a normal exit; nothing to report to at this point
        // (a failed write has already cut the file back to whole rows).
        if !self.stopped {
            let _ = self.write_batch();
        }
    }
}

/// The first column of `sample` that the reader would refuse as not finite,
/// and its value.
fn non_finite(sample: &SampleMsg) -> Option<(String, f64)> {
    for (name, v) in &sample.joints {
        for (suffix, x) in [("theta_rad", v.theta_rad), ("alpha_rad", v.alpha_rad)] {
            if !x.is_finite() {
                return Some((format!("{name}.{suffix}"), x));
            }
        }
    }
    let (i, f) = sample
        .forces_n
        .iter()
        .enumerate()
        .find(|(_, f)| !f.is_finite())?;
    Some((format!("force{i}_n"), *f))
}

/// What a batch that could not be written whole left in the file.
#[derive(Debug)]
struct Cut {
    /// The batch's bytes up to its last whole line that was written: the
    /// file is to end there.
    keep_bytes: usize,
    /// The rows among them (the header is not one).
    rows_kept: u64,
    /// The failed write's error.
    source: std::io::Error,
}

/// Writes `batch` (whole lines, the header first if `header_pending`) to
/// `file` until all of it is written or a write fails (one that takes
/// nothing fails too). A regular file takes the batch in one write unless it
/// is full or at its size limit; then it takes what fits, and the [`Cut`]
/// says where its last whole line ends.
fn write_rows(
    file: &mut impl std::io::Write,
    batch: &[u8],
    header_pending: bool,
) -> Result<(), Cut> {
    let mut done = 0;
    let source = loop {
        if done == batch.len() {
            return Ok(());
        }
        match file.write(&batch[done..]) {
            Ok(0) => break std::io::ErrorKind::WriteZero.into(),
            Ok(n) => done += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => break e,
        }
    };
    let written = &batch[..done];
    let keep_bytes = written
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    let lines = written[..keep_bytes]
        .iter()
        .filter(|&&b| b == b'\n')
        .count() as u64;
    Err(Cut {
        keep_bytes,
        rows_kept: lines - u64::from(header_pending && lines > 0),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::JointValue;

    /// A file that takes `room` bytes more, then fails as a file at its
    /// size limit does (a write that crosses the limit is cut short, the
    /// next one fails).
    struct FillsUp {
        taken: Vec<u8>,
        room: usize,
    }

    impl std::io::Write for FillsUp {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            let n = buf.len().min(self.room - self.taken.len());
            if n == 0 && !buf.is_empty() {
                return Err(std::io::Error::other("file too large"));
            }
            self.taken.extend_from_slice(&buf[..n]);
            Ok(n)
        }

        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    fn sample(seq: u32, session: u32, device_time_us: u64) -> SampleMsg {
        let v = |x: f64| JointValue {
            theta_rad: 0.25 + x,
            alpha_rad: 1.0 - x,
            ok: true,
        };
        SampleMsg {
            seq,
            session,
            device_time_us,
            capture_ns: 1_765_000_000_000_000_000 + 1_000 * u64::from(seq),
            publish_ns: 1_765_000_000_000_000_000 + 1_000 * u64::from(seq) + 50,
            joints: [("index.mp", 0.0), ("index.pip", 0.5)]
                .into_iter()
                .map(|(n, x)| (n.to_owned(), v(x + 1e-3 * f64::from(seq))))
                .collect(),
            forces_n: vec![0.5, -0.25],
            force: None,
        }
    }

    #[test]
    fn a_write_that_fills_the_file_keeps_every_whole_line_that_fitted() {
        let batch = b"seq,x\n1,a\n22,bb\n333,ccc\n";
        for header_pending in [true, false] {
            for room in 0..=batch.len() {
                let mut file = FillsUp {
                    taken: Vec::new(),
                    room,
                };
                let r = write_rows(&mut file, batch, header_pending);
                assert_eq!(file.taken, batch[..room], "it wrote what fits");
                if room == batch.len() {
                    assert!(r.is_ok(), "{room}");
                    continue;
                }
                let cut = r.unwrap_err();
                let lines = batch[..room].iter().filter(|&&b| b == b'\n').count();
                let whole = batch[..room]
                    .iter()
                    .rposition(|&b| b == b'\n')
                    .map_or(0, |i| i + 1);
                assert_eq!(cut.keep_bytes, whole, "room {room}");
                let header = usize::from(header_pending && lines > 0);
                assert_eq!(cut.rows_kept, (lines - header) as u64, "room {room}");
            }
        }
    }

    /// The rows a hard kill would lose (accepted, not in the file) after
    /// each of `samples`, checked against the bound; returns the most.
    fn most_unwritten(samples: &[SampleMsg]) -> u64 {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("rec.csv");
        let mut rec = CsvRecorder::create(&path).unwrap();
        let mut most = 0;
        for (i, s) in samples.iter().enumerate() {
            rec.publish(s, "").unwrap();
            let in_file = parse_recording(&std::fs::read(&path).unwrap()).unwrap();
            assert_eq!(in_file.skipped_partial_bytes, 0);
            assert_eq!(in_file.samples.len() as u64, rec.rows_written());
            assert_eq!(in_file.samples[..], samples[..in_file.samples.len()]);
            let unwritten = &samples[in_file.samples.len()..=i];
            assert!((unwritten.len() as u64) < FLUSH_ROWS, "{}", unwritten.len());
            if let (Some(first), Some(last)) = (unwritten.first(), unwritten.last()) {
                assert!(unwritten.iter().all(|u| u.session == first.session));
                assert!(last.device_time_us - first.device_time_us < FLUSH_DEVICE_US);
            }
            most = most.max(unwritten.len() as u64);
        }
        most
    }

    #[test]
    fn a_hard_kill_loses_at_most_64_rows_and_50_ms_of_device_time() {
        // 1 kHz: 50 ms of device time comes first (the 51st row writes).
        let khz: Vec<_> = (0..400)
            .map(|i| sample(i, 1, 7 + 1_000 * u64::from(i)))
            .collect();
        assert_eq!(most_unwritten(&khz), 50);
        // 10 kHz: 64 rows come first.
        let fast: Vec<_> = (0..400).map(|i| sample(i, 1, 100 * u64::from(i))).collect();
        assert_eq!(most_unwritten(&fast), FLUSH_ROWS - 1);
        // 10 Hz: every row after the first is 100 ms on, and writes.
        let slow: Vec<_> = (0..20)
            .map(|i| sample(i, 1, 100_000 * u64::from(i)))
            .collect();
        assert_eq!(most_unwritten(&slow), 1);
        // A reconnect (a new session, the device clock from 0) writes the batch.
        let mut two: Vec<_> = (0..30)
            .map(|i| sample(i, 1, 500_000 + 1_000 * u64::from(i)))
            .collect();
        two.extend((0..30).map(|i| sample(i, 2, 1_000 * u64::from(i))));
        assert!(most_unwritten(&two) <= 30);
    }

    #[test]
    fn a_value_that_is_not_finite_is_refused_naming_its_line_and_column() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("rec.csv");
        {
            let mut rec = CsvRecorder::create(&path).unwrap();
            for i in 0..3 {
                rec.publish(&sample(i, 1, 1_000 * u64::from(i)), "")
                    .unwrap();
            }
            rec.flush().unwrap();
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        for column in ["index.pip.theta_rad", "index.mp.alpha_rad", "force1_n"] {
            let c = header.iter().position(|h| *h == column).unwrap();
            for bad in ["NaN", "nan", "inf", "-inf", "infinity", "1e999", "-1e999"] {
                // Line 3 of the file: the second row.
                let damaged: String = text
                    .lines()
                    .enumerate()
                    .map(|(i, l)| {
                        let mut f: Vec<&str> = l.split(',').collect();
                        if i == 2 {
                            f[c] = bad;
                        }
                        f.join(",") + "\n"
                    })
                    .collect();
                match parse_recording(damaged.as_bytes()) {
                    Err(RecordingError::Row {
                        line,
                        column: col,
                        value,
                        reason,
                    }) => {
                        assert_eq!((line, col.as_str(), value.as_str()), (3, column, bad));
                        assert_eq!(reason, NOT_FINITE);
                    }
                    other => panic!("{column} = {bad}: {other:?}"),
                }
            }
        }
        // The message names the row and the column.
        let e =
            parse_recording(text.replacen("0.5,-0.25\n", "0.5,NaN\n", 1).as_bytes()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "recording line 2: column \"force1_n\" = \"NaN\": not a finite number"
        );
    }

    #[test]
    fn the_recorder_refuses_a_sample_that_is_not_finite_and_the_file_stays_readable() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("rec.csv");
        let mut rec = CsvRecorder::create(&path).unwrap();
        rec.publish(&sample(0, 1, 0), "").unwrap();
        let mut bad = sample(1, 1, 1_000);
        bad.joints.get_mut("index.pip").unwrap().theta_rad = f64::NAN;
        let e = rec.publish(&bad, "").unwrap_err();
        assert!(!e.ends_run());
        assert!(
            e.to_string()
                .contains("sample 1 has index.pip.theta_rad = NaN"),
            "{e}"
        );
        let mut inf = sample(2, 1, 2_000);
        inf.forces_n[0] = f64::INFINITY;
        assert!(
            rec.publish(&inf, "")
                .unwrap_err()
                .to_string()
                .contains("force0_n = inf")
        );
        rec.publish(&sample(3, 1, 3_000), "").unwrap();
        rec.flush().unwrap();
        let back = read_recording(&path).unwrap();
        let seqs: Vec<u32> = back.samples.iter().map(|s| s.seq).collect();
        assert_eq!(seqs, [0, 3]);
    }
}
