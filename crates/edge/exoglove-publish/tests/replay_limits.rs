//! Replay's limits: a speed it cannot honour is refused (never a panic),
//! and a capture clock that jumps by more than `MAX_CLOCK_STEP` is not
//! waited for, and reported.

use exoglove_publish::replay::{MAX_CLOCK_STEP, check_speed};
use exoglove_publish::{Recording, SampleMsg};
use std::collections::BTreeMap;
use std::time::Duration;

fn recording(capture_ns: &[u64]) -> Recording {
    let samples = capture_ns
        .iter()
        .enumerate()
        .map(|(i, &c)| SampleMsg {
            session: 1,
            seq: u32::try_from(i).unwrap(),
            device_time_us: 0,
            capture_ns: c,
            publish_ns: c,
            joints: BTreeMap::new(),
            forces_n: Vec::new(),
            force: None,
        })
        .collect();
    Recording {
        joints: Vec::new(),
        force_channels: 0,
        samples,
        skipped_partial_bytes: 0,
        hello: None,
        hellos: Vec::new(),
    }
}

#[test]
fn absurd_speeds_are_refused_and_never_panic() {
    let rec = recording(&[0, 1_000_000_000, 2_000_000_000]);
    for bad in [
        1e-300,
        0.001,
        1e300,
        101.0,
        0.0,
        -1.0,
        f64::NAN,
        f64::NEG_INFINITY,
    ] {
        assert!(check_speed(bad).is_err(), "speed {bad}");
        let e = rec.schedule(bad).unwrap_err().to_string();
        assert!(e.contains("0.01") && e.contains("100"), "{e}");
        assert!(rec.play(bad).is_err(), "speed {bad}");
    }
    for good in [0.01, 0.5, 1.0, 100.0, f64::INFINITY] {
        assert!(rec.schedule(good).is_ok(), "speed {good}");
    }
    assert_eq!(
        rec.schedule(0.01).unwrap()[2],
        Duration::from_secs(200),
        "the slowest speed: 100 times the recorded time"
    );
}

#[test]
fn a_capture_clock_jump_is_not_waited_for_and_is_reported() {
    let s = 1_000_000_000u64;
    // Row 3 jumps forward by 1e18 ns (31 years), row 5 back by an hour.
    let c = [
        10 * s,
        11 * s,
        11 * s + 1_000_000_000_000_000_000,
        12 * s + 1_000_000_000_000_000_000,
        12 * s + 1_000_000_000_000_000_000 - 3_600 * s,
        13 * s + 1_000_000_000_000_000_000 - 3_600 * s,
    ];
    let rec = recording(&c);
    let offsets = rec.offsets();
    let want = [0, 1, 1, 2, 2, 3].map(Duration::from_secs);
    assert_eq!(offsets, want);
    assert_eq!(rec.duration(), Duration::from_secs(3));
    let jumps = rec.clock_jumps();
    assert_eq!(jumps.len(), 2, "{jumps:?}");
    assert_eq!(jumps[0].row, 3);
    assert!(
        (jumps[0].step_s() - 1e9).abs() < 1.0,
        "{}",
        jumps[0].step_s()
    );
    assert_eq!(jumps[1].row, 5);
    assert!((jumps[1].step_s() + 3_600.0).abs() < 1e-6);
    // A step of exactly the limit is waited for.
    let limit = u64::try_from(MAX_CLOCK_STEP.as_nanos()).unwrap();
    let rec = recording(&[0, limit]);
    assert!(rec.clock_jumps().is_empty());
    assert_eq!(rec.duration(), MAX_CLOCK_STEP);
}
