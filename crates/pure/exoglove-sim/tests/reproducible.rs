//! The same seed gives the same stream whatever the host's timing: sensor
//! noise is drawn from (seed, the hand's clock, channel) and placement errors
//! from (seed, placement number, joint), never from the order of draws; the
//! hand's clock starts with the stream.

use exoglove_core::Angle;
use exoglove_glove::GloveDescription;
use exoglove_protocol::{Actuate, ArrayVec, ChannelMask, Command, CommandBody, Frame, Pressure};
use exoglove_sim::{NoiseModel, Script, SimDevice, VirtualHand};

/// What a sample carries: seq, device time, angle, force and pressure counts.
type Row = (u32, u64, Vec<u16>, Vec<i32>, Vec<u16>);

fn device(seed: u64) -> SimDevice {
    let d = GloveDescription::default_glove();
    let hand = VirtualHand::new(
        &d,
        |_| None,
        Script::OpenClose {
            lo: Angle::ZERO,
            hi: Angle::from_deg(70.0),
            period_us: 1_500_000,
        },
        NoiseModel::default(),
        seed,
    )
    .unwrap();
    SimDevice::new(hand, &d, seed)
}

fn cmd(seq: u32, body: CommandBody) -> Frame {
    Frame::Command(Command { seq, body })
}

#[test]
fn the_same_seed_gives_the_same_stream_whatever_the_hosts_read_chunking() {
    // Commands every 10 ms of device time in every run; the host reads
    // every millisecond, or every 7 ms (samples in bursts, drawn after the
    // placements and commands that follow them in device time).
    let a = session_chunked(42, 1);
    let b = session_chunked(42, 7);
    assert_eq!(a.len(), b.len());
    assert!(
        a == b,
        "the streams differ first at sample {:?}",
        a.iter().zip(&b).position(|(x, y)| x != y)
    );
    assert!(a.len() > 1900, "{}", a.len());
    let other = session_chunked(43, 1);
    assert_ne!(a, other, "another seed, another stream");
}

/// Like [`session`], with the host reading every `k` ms; commands still
/// arrive every 10 ms of device time and placements at fixed times.
fn session_chunked(seed: u64, k: u64) -> Vec<Row> {
    let mut dev = device(seed);
    let mut out = Vec::new();
    dev.handle(&cmd(1, CommandBody::StartStreaming), 0, &mut out);
    out.clear();
    let mut pressures = ArrayVec::new();
    for _ in 0..8 {
        pressures.push(Pressure::from_kpa(120.0).unwrap());
    }
    let act = CommandBody::Actuate(Actuate {
        brakes: ChannelMask::from_bits(0b11),
        pressures,
    });
    let mut seq = 2;
    let mut placed = [false; 2];
    for ms in 0..=2000u64 {
        let t = ms * 1000;
        if ms >= 800 && ms % 10 == 0 {
            // What a runner does with each batch of received commands.
            dev.catch_up(t, &mut out);
            dev.handle(&cmd(seq, act.clone()), t, &mut out);
            seq += 1;
        }
        // The user places the fingers at fixed device times; the host reads
        // late, so in a chunked run fewer samples were drawn before it.
        for (i, at) in [500u64, 1200].into_iter().enumerate() {
            if !placed[i] && ms >= at {
                dev.hand_mut()
                    .place(Angle::from_deg(30.0 * (i + 1) as f64), at * 1000);
                placed[i] = true;
            }
        }
        if ms % k == 0 {
            dev.poll(t, &mut out, 1000);
        }
    }
    dev.poll(2_000_000, &mut out, 1000);
    out.iter()
        .filter_map(|f| match f {
            Frame::Sample(s) => Some((
                s.seq,
                s.device_time_us,
                s.angle_counts.to_vec(),
                s.force_counts.to_vec(),
                s.pressures.iter().map(|p| p.deci_kpa()).collect(),
            )),
            _ => None,
        })
        .collect()
}

/// A stream started at device time `start_us`, the fingers placed on the
/// 30 deg block 400 ms into it and the muscles pressed at 700 ms; every
/// sample's counts (angles, forces, pressures), by sample number.
fn stream_started_at(seed: u64, start_us: u64) -> Vec<(Vec<u16>, Vec<i32>, Vec<u16>)> {
    let mut dev = device(seed);
    let mut out = Vec::new();
    dev.handle(&cmd(1, CommandBody::Identify), start_us / 2, &mut out);
    dev.handle(&cmd(2, CommandBody::StartStreaming), start_us, &mut out);
    let mut pressures = ArrayVec::new();
    for _ in 0..8 {
        pressures.push(Pressure::from_kpa(120.0).unwrap());
    }
    let act = CommandBody::Actuate(Actuate {
        brakes: ChannelMask::from_bits(0b11),
        pressures,
    });
    let mut seq = 3;
    for ms in 0..=1500u64 {
        let t = start_us + ms * 1000;
        if ms == 400 {
            dev.hand_mut().place(Angle::from_deg(30.0), t);
        }
        if ms >= 700 && ms % 10 == 0 {
            dev.catch_up(t, &mut out);
            dev.handle(&cmd(seq, act.clone()), t, &mut out);
            seq += 1;
        }
        dev.poll(t, &mut out, 1000);
    }
    out.iter()
        .filter_map(|f| match f {
            Frame::Sample(s) => Some((
                s.angle_counts.to_vec(),
                s.force_counts.to_vec(),
                s.pressures.iter().map(|p| p.deci_kpa()).collect(),
            )),
            _ => None,
        })
        .collect()
}

/// The host starts the stream when its handshake is done, at a device time
/// that depends on its timing: the hand's clock starts with the stream, so
/// the same seed gives the same samples, by sample number, whenever that is.
#[test]
fn a_stream_started_later_is_the_same_stream() {
    let a = stream_started_at(7, 0);
    let b = stream_started_at(7, 12_345);
    let c = stream_started_at(7, 3_000_017);
    assert!(a.len() > 1500, "{}", a.len());
    assert_eq!(a, b);
    assert_eq!(a, c);
    assert_ne!(
        a,
        stream_started_at(8, 12_345),
        "another seed, another stream"
    );
}
