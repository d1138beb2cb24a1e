//! The same seed gives the same stream whatever the host's timing: sensor
//! noise is drawn from (seed, device time, channel) and placement errors from
//! (seed, placement number, joint), never from the order of draws.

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
