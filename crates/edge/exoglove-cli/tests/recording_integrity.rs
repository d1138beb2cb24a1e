//! Nothing lost without a word: a recording that cannot be written ends the
//! run with an error naming the file and the rows kept, and the file holds
//! whole rows only. The full disk is a file-size limit (`ulimit -f`, with
//! SIGXFSZ ignored so that writes fail with EFBIG, cut short as on a full
//! disk) on the real `exoglove run --device sim --record`.

use exoglove_publish::read_recording;
use std::process::Command;

#[test]
fn a_recording_that_hits_a_full_disk_stops_the_run_and_keeps_whole_rows() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("full.csv");
    // 96 KiB: the header and the sidecar fit, a second or so of rows does
    // not; the run would go on for 60 s if the failure were not noticed.
    let script = format!(
        "trap '' XFSZ; ulimit -f 96; exec \"$0\" run --device sim --no-web --script hold --duration 60 -q --record {}",
        csv.display()
    );
    let out = Command::new("bash")
        .args(["-c", &script, env!("CARGO_BIN_EXE_exoglove")])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "stderr: {stderr}");
    assert!(
        stderr.contains("cannot write the recording") && stderr.contains("full.csv"),
        "{stderr}"
    );
    assert!(stderr.contains("the run stopped"), "{stderr}");
    let bytes = std::fs::read(&csv).unwrap();
    assert!(
        bytes.len() > 1000 && bytes.len() <= 96 * 1024,
        "{}",
        bytes.len()
    );
    assert_eq!(bytes.last(), Some(&b'\n'), "the file ends mid-row");
    let rec = read_recording(&csv).unwrap();
    assert_eq!(rec.skipped_partial_bytes, 0);
    assert!(!rec.samples.is_empty());
    // The error says how many whole rows the file keeps: exactly those.
    let kept = format!("stopped with {} whole rows", rec.samples.len());
    assert!(stderr.contains(&kept), "{kept:?} not in {stderr}");
    assert!(rec.samples.iter().all(|s| s.session == 1));
}
