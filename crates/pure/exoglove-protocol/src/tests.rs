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

/// `Pressure::from_kpa` rounds without `std` exactly as `f64::round` does.
#[test]
fn the_core_rounding_matches_f64_round() {
    let specials = [
        0.0,
        -0.0,
        0.5,
        -0.5,
        1.5,
        2.5,
        -2.5,
        0.499_999_999_999_999_94,
        4_503_599_627_370_495.5,
        4.5e15,
        1e300,
        -1e300,
        65_535.4,
        65_535.5,
    ];
    let mut x = 0.001_f64;
    let grid = std::iter::from_fn(|| {
        x *= 1.37;
        (x < 1e18).then_some(x)
    });
    for v in specials
        .into_iter()
        .chain(grid.flat_map(|v| [v, -v, v + 0.5, v - 0.5]))
    {
        let (got, want) = (crate::types::round_half_away(v), v.round());
        // Bit-exact, except that the sign of a zero does not matter.
        assert!(
            got.to_bits() == want.to_bits()
                || (got.abs() < f64::MIN_POSITIVE && want.abs() < f64::MIN_POSITIVE),
            "{v}: {got} vs {want}"
        );
    }
    assert!(crate::types::round_half_away(f64::NAN).is_nan());
}
