//! A recording's hellos at their rows, as `exoglove run` records them: the
//! recorder the first, the live state every later one (a device that
//! connects after rows were recorded) at the row the recording reached.

use exoglove_glove::GloveDescription;
use exoglove_live::{DeviceIdentity, LiveState};
use exoglove_publish::message::sample_json;
use exoglove_publish::{CsvRecorder, JointValue, Publisher, SampleMsg, read_recording};
use std::collections::BTreeMap;

fn sample(desc: &GloveDescription, seq: u32) -> SampleMsg {
    SampleMsg {
        session: 1,
        seq,
        device_time_us: 1_000 * u64::from(seq),
        capture_ns: 1_765_000_000_000_000_000 + 1_000_000 * u64::from(seq),
        publish_ns: 1_765_000_000_000_000_000 + 1_000_000 * u64::from(seq) + 9,
        joints: desc
            .joints
            .iter()
            .map(|j| {
                (
                    j.name.to_string(),
                    JointValue {
                        theta_rad: 0.25,
                        alpha_rad: 1.0,
                        ok: true,
                    },
                )
            })
            .collect::<BTreeMap<_, _>>(),
        forces_n: vec![],
        force: None,
    }
}

#[test]
fn a_hello_announced_mid_recording_is_kept_at_the_row_reached() {
    let desc = GloveDescription::default_glove();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.csv");
    let state = LiveState::new(desc.clone()).unwrap();
    let mut rec = CsvRecorder::create(&path).unwrap();
    // As `exoglove run` starts a recording.
    rec.record_hello(&state.hello()).unwrap();
    state.set_recording(Some(path.clone()));
    state.set_recording_rows(rec.row_counter());
    let first = state.hello();
    // Announcing the same hello again records nothing new.
    state.announce().unwrap();
    for seq in 0..7 {
        let s = sample(&desc, seq);
        rec.publish(&s, &sample_json(&s)).unwrap();
    }
    state.set_device(DeviceIdentity {
        id: Some(0xe5),
        firmware: Some("1.0.0".into()),
    });
    state.announce().unwrap();
    let second = state.hello();
    assert_ne!(first, second);
    for seq in 7..10 {
        let s = sample(&desc, seq);
        rec.publish(&s, &sample_json(&s)).unwrap();
    }
    rec.flush().unwrap();
    drop(rec);
    let r = read_recording(&path).unwrap();
    assert_eq!(r.samples.len(), 10);
    assert_eq!(r.hello.as_ref(), Some(&second), "the sidecar: the latest");
    let at: Vec<(u64, bool)> = r
        .hellos
        .iter()
        .map(|h| (h.first_row, h.hello == second))
        .collect();
    assert_eq!(at, [(0, false), (7, true)]);
    assert_eq!(r.hellos[0].hello, first);
}
