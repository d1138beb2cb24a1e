//! Hostile input: no sequence of received bytes (garbage, valid frames with
//! any field values, corrupted frames, any chunking, any timing) makes the
//! firmware command a pressure above its limit, engage a brake it does not
//! have, or panic.

mod common;

use std::cell::Cell;
use std::num::{NonZeroU16, NonZeroU32};
use std::rc::Rc;

use common::{Board, Line, Out, TestClock, cmd, config};
use exoglove_firmware::Device;
use exoglove_protocol::{Actuate, ArrayVec, ChannelMask, CommandBody, Decoder, Pressure, encode};
use proptest::prelude::*;

fn body() -> impl Strategy<Value = CommandBody> {
    let actuate = (
        any::<u32>(),
        prop::collection::vec(
            prop_oneof![any::<u16>(), 0u16..=3000, Just(3000u16), Just(3001u16)],
            0..=16,
        ),
        any::<bool>(),
    )
        .prop_map(|(brakes, p, in_range)| {
            let mut pressures = ArrayVec::new();
            for d in p {
                pressures.push(Pressure::from_deci_kpa(d));
            }
            let brakes = if in_range { brakes & 0b1111 } else { brakes };
            CommandBody::Actuate(Actuate {
                brakes: ChannelMask::from_bits(brakes),
                pressures,
            })
        });
    prop_oneof![
        4 => actuate,
        1 => Just(CommandBody::Identify),
        1 => Just(CommandBody::Heartbeat),
        1 => Just(CommandBody::Stop),
        1 => Just(CommandBody::Rearm),
        1 => Just(CommandBody::StartStreaming),
        1 => Just(CommandBody::StopStreaming),
        1 => (1u16..).prop_map(|t| CommandBody::SetWatchdog { timeout_ms: NonZeroU16::new(t).unwrap() }),
        1 => (1u32..).prop_map(|r| CommandBody::SetSampleRate { rate_hz: NonZeroU32::new(r).unwrap() }),
    ]
}

/// One piece of the line: a frame (maybe corrupted) or raw garbage.
#[derive(Debug, Clone)]
enum Piece {
    Frame {
        seq: u32,
        body: CommandBody,
        flip: Option<(usize, u8)>,
    },
    Garbage(Vec<u8>),
}

fn piece() -> impl Strategy<Value = Piece> {
    prop_oneof![
        4 => (any::<u32>(), body(), prop::option::of((any::<usize>(), 1u8..)))
            .prop_map(|(seq, body, flip)| Piece::Frame { seq, body, flip }),
        1 => prop::collection::vec(any::<u8>(), 0..300).prop_map(Piece::Garbage),
    ]
}

fn bytes_of(p: &Piece) -> Vec<u8> {
    match p {
        Piece::Garbage(g) => g.clone(),
        Piece::Frame { seq, body, flip } => {
            let mut v = Vec::new();
            encode(&cmd(*seq, body.clone()), &mut v);
            if let Some((at, x)) = flip {
                let n = v.len();
                v[at % n] ^= x;
            }
            v
        }
    }
}

/// Feeds the pieces through the byte line, ticking at the given device-time
/// steps, and checks every output the board received.
fn run(pieces: &[Piece], chunk: usize, steps_us: &[u64]) -> Vec<Out> {
    let cfg = config();
    let max = cfg.max_pressure;
    let brakes = cfg.channels.brake();
    let now = Rc::new(Cell::new(0));
    let line = Line {
        chunk,
        ..Line::default()
    };
    let mut dev = Device::new(cfg, Board::new(now.clone()), TestClock(now.clone()), line);
    let mut dec = Decoder::new();
    for (i, p) in pieces.iter().enumerate() {
        dev.line_mut().rx.extend(bytes_of(p));
        let step = steps_us
            .get(i % steps_us.len().max(1))
            .copied()
            .unwrap_or(1000);
        now.set(now.get() + step);
        dev.tick();
        // The glove's own frames always decode.
        let before = dec.stats().frames_corrupt + dec.stats().frames_rejected;
        let _ = dev.line_mut().take(&mut dec);
        assert_eq!(
            dec.stats().frames_corrupt + dec.stats().frames_rejected,
            before
        );
    }
    for o in &dev.hardware().log {
        match o {
            Out::Valve { ch, p, .. } => {
                assert!(*p <= max, "valve {ch} commanded {} kPa", p.kpa());
                assert!(*ch < 4, "valve {ch}");
            }
            Out::Brakes { mask, .. } => {
                assert!(mask.bits() >> brakes == 0, "brakes {:#x}", mask.bits());
            }
        }
    }
    let fw = dev.firmware();
    assert!(fw.setpoints().iter().all(|p| *p <= max));
    dev.hardware().log.clone()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn no_frame_sequence_commands_a_pressure_above_the_limit(
        pieces in prop::collection::vec(piece(), 0..60),
        chunk in 1usize..80,
        steps in prop::collection::vec(0u64..5000, 1..8),
    ) {
        let _ = run(&pieces, chunk, &steps);
    }

    #[test]
    fn no_byte_sequence_panics_or_commands_a_pressure_above_the_limit(
        bytes in prop::collection::vec(any::<u8>(), 0..4000),
        chunk in 1usize..200,
    ) {
        let _ = run(&[Piece::Garbage(bytes)], chunk, &[700]);
    }
}

/// The attack the limit exists for: a well-formed Actuate asking for the
/// wire's maximum on every muscle, over and over, never reaches a valve.
#[test]
fn a_flood_of_maximal_actuates_never_reaches_a_valve() {
    let mut pressures = ArrayVec::new();
    for _ in 0..4 {
        pressures.push(Pressure::MAX);
    }
    let body = CommandBody::Actuate(Actuate {
        brakes: ChannelMask::from_bits(0b1111),
        pressures,
    });
    let pieces: Vec<Piece> = (1..=500)
        .map(|seq| Piece::Frame {
            seq,
            body: body.clone(),
            flip: None,
        })
        .collect();
    let log = run(&pieces, 64, &[1000]);
    assert!(
        log.iter().all(
            |o| matches!(o, Out::Valve { p, .. } if *p == Pressure::ZERO)
                || matches!(o, Out::Brakes { mask, .. } if mask.is_empty())
        ),
        "only the boot vent reached the outputs: {log:?}"
    );
}
