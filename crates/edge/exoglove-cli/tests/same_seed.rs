//! The same `--seed` gives the same simulated session: the startup
//! calibration's table and a recording's values do not depend on the
//! host's timing (how late it polls, when its handshake ends, a loaded
//! machine), only on the seed and device time.

mod support;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use support::command;

/// `exoglove run --device sim --seed 7 --no-web --duration 1` with `extra`
/// arguments; its stdout's calibration table: the table's lines and the
/// phalanx lengths (the run's own counters and latencies follow them).
fn calibration_table(extra: &[&std::ffi::OsStr]) -> String {
    let out = command()
        .args([
            "run",
            "--device",
            "sim",
            "--seed",
            "7",
            "--no-web",
            "--duration",
            "1",
        ])
        .args(extra)
        .output()
        .expect("run exoglove");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "exoglove run failed: {stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let table: Vec<&str> = stdout
        .lines()
        .skip_while(|l| !l.starts_with("joint "))
        .take_while(|l| !l.starts_with("published "))
        .collect();
    assert!(
        table.len() > 8 && table.iter().any(|l| l.starts_with("index.pip ")),
        "no calibration table in: {stdout}"
    );
    table.join("\n") + "\n"
}

/// Busy loops on every core, killed (and waited for) when dropped, also
/// when the test panics.
struct Hogs(Vec<Child>);

impl Hogs {
    fn start(n: usize) -> Hogs {
        Hogs(
            (0..n)
                .map(|_| {
                    Command::new("sh")
                        .args(["-c", "while :; do :; done"])
                        .stdin(Stdio::null())
                        .stdout(Stdio::null())
                        .stderr(Stdio::null())
                        .spawn()
                        .expect("start a busy loop")
                })
                .collect(),
        )
    }
}

impl Drop for Hogs {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_calibration_table_also_on_a_busy_machine() {
    let first = calibration_table(&[]);
    let second = calibration_table(&[]);
    assert_eq!(first, second, "two runs with --seed 7");
    let busy = {
        let _hogs = Hogs::start(2);
        calibration_table(&[])
    };
    assert_eq!(first, busy, "a run beside two busy loops");
}

/// The first `n` rows of a recording, by device time: every joint's theta
/// and alpha, as recorded.
fn recorded_angles(csv: &Path, n: usize) -> Vec<Vec<(String, f64, f64)>> {
    let mut rec = exoglove_publish::read_recording(csv).unwrap();
    rec.samples.sort_by_key(|s| s.device_time_us);
    assert!(rec.samples.len() >= n, "{} rows", rec.samples.len());
    rec.samples
        .iter()
        .take(n)
        .map(|s| {
            s.joints
                .iter()
                .map(|(name, j)| (name.clone(), j.theta_rad, j.alpha_rad))
                .collect()
        })
        .collect()
}

#[test]
fn the_same_seed_records_the_same_angles() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
    let table_a = calibration_table(&["--record".as_ref(), a.as_os_str()]);
    let table_b = calibration_table(&["--record".as_ref(), b.as_os_str()]);
    assert_eq!(table_a, table_b);
    // A second of wall time holds about 1000 rows at 1 kHz; how many
    // exactly depends on the machine's load, so compare the first 300.
    let (rows_a, rows_b) = (recorded_angles(&a, 300), recorded_angles(&b, 300));
    assert_eq!(rows_a[0].len(), 8, "{:?}", rows_a[0]);
    if let Some(i) = rows_a.iter().zip(&rows_b).position(|(x, y)| x != y) {
        panic!(
            "the recordings differ first at row {i}: {:?} vs {:?}",
            rows_a[i], rows_b[i]
        );
    }
}
