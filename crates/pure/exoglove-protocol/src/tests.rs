//! Unit tests of the layout bounds and the CRC.

use super::*;
use crate::wire::serialize;

fn largest_sample() -> Sample {
    let mut s = Sample {
        seq: u32::MAX,
        device_time_us: u64::MAX,
        ..Sample::default()
    };
    s.angle_counts
        .extend(core::iter::repeat_n(u16::MAX, MAX_ANGLE_CHANNELS));
    s.force_counts
        .extend(core::iter::repeat_n(-1, MAX_FORCE_CHANNELS));
    s.pressures
        .extend(core::iter::repeat_n(Pressure::MAX, MAX_PRESSURE_CHANNELS));
    s
}

#[test]
fn largest_frames_fit() {
    let sample = Frame::Sample(largest_sample());
    assert_eq!(serialize(&sample).as_bytes().len(), MAX_FRAME_LEN);
    assert!(encoded_len(&sample) <= MAX_ENCODED_LEN);
    let mut a = Actuate::default();
    a.pressures
        .extend(core::iter::repeat_n(Pressure::MAX, MAX_MUSCLE_CHANNELS));
    let act = Frame::Command(Command {
        seq: 1,
        body: CommandBody::Actuate(a),
    });
    assert!(serialize(&act).as_bytes().len() <= MAX_FRAME_LEN);
}

#[test]
fn crc_is_crc32c() {
    // The catalogue check value of CRC-32C.
    assert_eq!(crc32c(b"123456789"), 0xE306_9283);
}

#[test]
fn command_sequencer_skips_zero() {
    let mut s = CommandSequencer::new();
    for _ in 0..3 {
        s.command(CommandBody::Heartbeat);
    }
    assert_eq!(s.last(), 3);
    let mut s = CommandSequencer { last: u32::MAX - 1 };
    let seqs: Vec<u32> = (0..3)
        .map(|_| match s.command(CommandBody::Heartbeat) {
            Frame::Command(c) => c.seq,
            _ => unreachable!(),
        })
        .collect();
    assert_eq!(seqs, vec![u32::MAX, 1, 2]);
}
