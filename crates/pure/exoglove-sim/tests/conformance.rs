//! The simulated glove (the firmware core on simulated hardware) against
//! `docs/protocol.md`, one test per rule, named after it.

use core::num::{NonZeroU16, NonZeroU32};
use exoglove_core::Angle;
use exoglove_glove::GloveDescription;
use exoglove_protocol::{
    Ack, AckResult, Actuate, ArrayVec, ChannelMask, Command, CommandBody, Frame, FrameKind,
    Pressure, Sample, StatusFlags,
};
use exoglove_sim::{NoiseModel, Script, SimDevice, VirtualHand};

const MUSCLES: usize = 8;

fn device() -> SimDevice {
    let d = GloveDescription::default_glove();
    let hand = VirtualHand::new(
        &d,
        |_| None,
        Script::Hold {
            theta: Angle::from_deg(20.0),
        },
        NoiseModel::default(),
        1,
    )
    .unwrap();
    SimDevice::new(hand, &d, 0xC0F0)
}

fn cmd(seq: u32, body: CommandBody) -> Frame {
    Frame::Command(Command { seq, body })
}

fn actuate_n(n: usize, kpa: f64, brakes: u32) -> CommandBody {
    let mut pressures = ArrayVec::new();
    for _ in 0..n {
        pressures.push(Pressure::from_kpa(kpa).unwrap());
    }
    CommandBody::Actuate(Actuate {
        brakes: ChannelMask::from_bits(brakes),
        pressures,
    })
}

fn actuate(kpa: f64, brakes: u32) -> CommandBody {
    actuate_n(MUSCLES, kpa, brakes)
}

fn acks(out: &[Frame]) -> Vec<Ack> {
    out.iter()
        .filter_map(|f| match f {
            Frame::Ack(a) => Some(*a),
            _ => None,
        })
        .collect()
}

fn samples(out: &[Frame]) -> Vec<Sample> {
    out.iter()
        .filter_map(|f| match f {
            Frame::Sample(s) => Some(s.clone()),
            _ => None,
        })
        .collect()
}

/// "Accepted Actuate and Heartbeat commands (the 1 kHz traffic) are
/// acknowledged only through the samples' `ack_seq`."
#[test]
fn accepted_actuate_and_heartbeat_get_no_ack_only_ack_seq() {
    let mut dev = device();
    let mut out = Vec::new();
    dev.handle(&cmd(1, CommandBody::StartStreaming), 0, &mut out);
    out.clear();
    for k in 0..1000u32 {
        let t = u64::from(k) * 1000;
        let body = if k % 2 == 0 {
            actuate(50.0, 0b1)
        } else {
            CommandBody::Heartbeat
        };
        dev.handle(&cmd(2 + k, body), t, &mut out);
        dev.poll(t, &mut out, 16);
    }
    assert!(acks(&out).is_empty(), "{:?}", &acks(&out)[..3]);
    let s = samples(&out);
    assert_eq!(s.len(), 1000);
    assert_eq!(s.last().unwrap().ack_seq, 1001);
}

/// "Identify through DeviceInfo": a DeviceInfo answering its seq, no Ack.
#[test]
fn identify_is_answered_by_device_info_and_no_ack() {
    let mut dev = device();
    let mut out = Vec::new();
    dev.handle(&cmd(9, CommandBody::Identify), 0, &mut out);
    let [Frame::DeviceInfo(info)] = out.as_slice() else {
        panic!("{out:?}")
    };
    assert_eq!(info.ack_seq, 9);
    assert_eq!(info.watchdog_timeout_ms.get(), 50, "50 ms after power-up");
    assert_eq!(info.channels.muscle(), MUSCLES);
}

/// "Sent for every Stop, Rearm, SetWatchdog, SetSampleRate, StartStreaming
/// and StopStreaming": one Ack each, Accepted, naming the command.
#[test]
fn every_configuration_command_is_acked() {
    let mut dev = device();
    let bodies = [
        CommandBody::Stop,
        CommandBody::Rearm,
        CommandBody::SetWatchdog {
            timeout_ms: NonZeroU16::new(30).unwrap(),
        },
        CommandBody::SetSampleRate {
            rate_hz: NonZeroU32::new(500).unwrap(),
        },
        CommandBody::StartStreaming,
        CommandBody::StopStreaming,
    ];
    for (i, body) in bodies.into_iter().enumerate() {
        let mut out = Vec::new();
        let seq = u32::try_from(i).unwrap() + 1;
        let kind = body.kind();
        dev.handle(&cmd(seq, body), 0, &mut out);
        let a = acks(&out);
        assert_eq!(a.len(), 1, "{kind}: {out:?}");
        assert_eq!((a[0].seq, a[0].result), (seq, AckResult::Accepted));
        assert_eq!(a[0].command.kind(), kind);
    }
}

/// "`m` must equal the glove's muscle count ... else the glove rejects the
/// frame (Ack `ChannelCount`) and keeps its outputs": fewer and more.
#[test]
fn an_actuate_with_another_muscle_count_is_rejected_and_outputs_are_kept() {
    let mut dev = device();
    let mut out = Vec::new();
    dev.handle(&cmd(1, actuate(100.0, 0b11)), 0, &mut out);
    assert!(acks(&out).is_empty());
    for (i, n) in [0, 1, MUSCLES - 1, MUSCLES + 1, 16].into_iter().enumerate() {
        out.clear();
        let seq = 2 + u32::try_from(i).unwrap();
        dev.handle(&cmd(seq, actuate_n(n, 10.0, 0)), 1000, &mut out);
        let a = acks(&out);
        assert_eq!(a.len(), 1, "{n} muscles");
        assert_eq!(a[0].result, AckResult::ChannelCount, "{n} muscles");
        assert!(
            dev.setpoints_kpa()
                .iter()
                .all(|p| (*p - 100.0).abs() < 1e-9)
        );
        assert_eq!(dev.brakes().bits(), 0b11);
    }
}

/// "... and brake bits must lie within its brake count": bit 8 and bit 31
/// on an 8-brake glove.
#[test]
fn brake_bits_beyond_the_gloves_brakes_are_rejected() {
    let mut dev = device();
    let mut out = Vec::new();
    for (seq, bits) in [(1, 1u32 << 8), (2, 1 << 31), (3, 0xFFFF_FFFF)] {
        out.clear();
        dev.handle(&cmd(seq, actuate(10.0, bits)), 0, &mut out);
        assert_eq!(acks(&out)[0].result, AckResult::ChannelCount, "{bits:#x}");
        assert!(dev.brakes().is_empty());
        assert!(dev.setpoints_kpa().iter().all(|p| *p == 0.0));
    }
    out.clear();
    dev.handle(&cmd(4, actuate(10.0, 0xFF)), 0, &mut out);
    assert!(acks(&out).is_empty(), "all 8 brakes are fine");
    assert_eq!(dev.brakes().bits(), 0xFF);
}

/// `max_pressure`: "highest pressure set-point accepted"; above it, Ack
/// `OutOfRange`, `OVERPRESSURE` set, outputs unchanged.
#[test]
fn a_pressure_above_max_pressure_is_refused_whole() {
    let mut dev = device();
    let mut out = Vec::new();
    dev.handle(&cmd(1, CommandBody::Identify), 0, &mut out);
    let Some(Frame::DeviceInfo(info)) = out.first().cloned() else {
        panic!()
    };
    let over = info.max_pressure.kpa() + 0.1;
    out.clear();
    dev.handle(&cmd(2, actuate(over, 0)), 0, &mut out);
    assert_eq!(acks(&out)[0].result, AckResult::OutOfRange);
    assert!(dev.status().contains(StatusFlags::OVERPRESSURE));
    assert!(dev.setpoints_kpa().iter().all(|p| *p == 0.0));
    // Cleared by the next accepted Actuate.
    dev.handle(&cmd(3, actuate(info.max_pressure.kpa(), 0)), 0, &mut out);
    assert!(!dev.status().contains(StatusFlags::OVERPRESSURE));
}

/// "for every rejected command of any kind" an Ack, and
/// `COMMAND_REJECTED` until the next accepted command.
#[test]
fn every_rejected_command_is_acked_and_flagged_until_the_next_accepted_one() {
    let mut dev = device();
    let mut out = Vec::new();
    dev.handle(
        &cmd(
            1,
            CommandBody::SetSampleRate {
                rate_hz: NonZeroU32::new(1_000_000).unwrap(),
            },
        ),
        0,
        &mut out,
    );
    assert_eq!(acks(&out)[0].result, AckResult::OutOfRange);
    assert!(dev.status().contains(StatusFlags::COMMAND_REJECTED));
    out.clear();
    dev.handle(&cmd(2, CommandBody::Heartbeat), 0, &mut out);
    assert!(out.is_empty());
    assert!(!dev.status().contains(StatusFlags::COMMAND_REJECTED));
}

/// "`ack_seq`: `seq` of the last host command accepted": a rejected
/// command does not move it.
#[test]
fn ack_seq_is_the_last_accepted_command() {
    let mut dev = device();
    let mut out = Vec::new();
    dev.handle(&cmd(1, CommandBody::StartStreaming), 0, &mut out);
    dev.handle(&cmd(2, actuate_n(1, 10.0, 0)), 0, &mut out);
    out.clear();
    dev.poll(0, &mut out, 4);
    assert_eq!(samples(&out)[0].ack_seq, 1);
}

/// Stop: vents, releases, latches; every Actuate refused until Rearm;
/// "Rearm clears STOP_LATCHED (also when nothing was latched). Outputs
/// stay vented until the next Actuate."
#[test]
fn stop_latches_and_only_rearm_lifts_it() {
    let mut dev = device();
    let mut out = Vec::new();
    dev.handle(&cmd(1, CommandBody::Rearm), 0, &mut out);
    assert_eq!(acks(&out)[0].result, AckResult::Accepted);
    dev.handle(&cmd(2, actuate(80.0, 0b101)), 0, &mut out);
    dev.handle(&cmd(3, CommandBody::Stop), 1000, &mut out);
    assert!(
        dev.status()
            .contains(StatusFlags::VENTED | StatusFlags::STOP_LATCHED)
    );
    assert!(dev.brakes().is_empty() && dev.setpoints_kpa().iter().all(|p| *p == 0.0));
    out.clear();
    dev.handle(&cmd(4, actuate(80.0, 0b101)), 2000, &mut out);
    assert_eq!(acks(&out)[0].result, AckResult::Refused);
    dev.handle(&cmd(5, CommandBody::Rearm), 3000, &mut out);
    assert!(!dev.status().contains(StatusFlags::STOP_LATCHED));
    assert!(dev.status().contains(StatusFlags::VENTED));
    dev.handle(&cmd(6, actuate(80.0, 0b101)), 4000, &mut out);
    assert!(!dev.status().contains(StatusFlags::VENTED));
}

/// Section 6: the watchdog fires only "while any output is active", sets
/// `WATCHDOG_TRIPPED | VENTED`, samples keep streaming, and the next
/// Actuate clears both flags.
#[test]
fn the_watchdog_trips_only_with_outputs_on_and_the_next_actuate_clears_it() {
    let mut dev = device();
    let mut out = Vec::new();
    dev.handle(&cmd(1, CommandBody::StartStreaming), 0, &mut out);
    dev.poll(500_000, &mut out, 1000);
    assert!(dev.watchdog_trips().is_empty(), "nothing was on");
    dev.handle(&cmd(2, actuate(60.0, 0)), 500_000, &mut out);
    out.clear();
    for t in (501_000..700_000).step_by(1000) {
        dev.poll(t, &mut out, 16);
    }
    assert_eq!(dev.watchdog_trips().len(), 1);
    let s = samples(&out);
    assert_eq!(s.len(), 199, "streaming went on through the trip");
    assert!(
        s.last()
            .unwrap()
            .status
            .contains(StatusFlags::WATCHDOG_TRIPPED | StatusFlags::VENTED)
    );
    dev.handle(&cmd(3, actuate(60.0, 0)), 700_000, &mut out);
    assert!(
        !dev.status()
            .intersects(StatusFlags::WATCHDOG_TRIPPED | StatusFlags::VENTED)
    );
}

/// "Kinds with the high bit set go glove -> host": a glove ignores them
/// (no reply, no state change, the watchdog not fed).
#[test]
fn glove_to_host_frames_are_ignored() {
    let mut dev = device();
    let mut out = Vec::new();
    dev.handle(&Frame::Sample(Sample::default()), 0, &mut out);
    assert!(out.is_empty());
    assert_eq!(FrameKind::Sample.code() & 0x80, 0x80);
}
