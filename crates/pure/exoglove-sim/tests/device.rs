//! The simulated firmware: handshake, streaming, commands, watchdog.

use core::num::{NonZeroU16, NonZeroU32};
use exoglove_core::Angle;
use exoglove_glove::GloveDescription;
use exoglove_protocol::{
    AckResult, Actuate, ArrayVec, ChannelMask, Command, CommandBody, Frame, Pressure, StatusFlags,
};
use exoglove_sim::{NoiseModel, Script, SimDevice, VirtualHand};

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
    SimDevice::new(hand, &d, 0xE60)
}

fn cmd(seq: u32, body: CommandBody) -> Frame {
    Frame::Command(Command { seq, body })
}

#[test]
fn identify_answers_with_device_info() {
    let mut dev = device();
    let mut out = Vec::new();
    dev.handle(&cmd(1, CommandBody::Identify), 0, &mut out);
    let [Frame::DeviceInfo(info)] = out.as_slice() else {
        panic!("{out:?}")
    };
    assert_eq!(info.device_id, 0xE60);
    assert_eq!(info.channels.angle(), 8);
    assert_eq!(info.ack_seq, 1);
}

#[test]
fn streams_at_the_configured_rate_with_consecutive_sequence_numbers() {
    let mut dev = device();
    let mut out = Vec::new();
    dev.handle(
        &cmd(
            1,
            CommandBody::SetSampleRate {
                rate_hz: NonZeroU32::new(2000).unwrap(),
            },
        ),
        0,
        &mut out,
    );
    dev.handle(&cmd(2, CommandBody::StartStreaming), 0, &mut out);
    out.clear();
    for t in (0..=100_000).step_by(1000) {
        dev.poll(t, &mut out, 64);
    }
    let samples: Vec<_> = out
        .iter()
        .filter_map(|f| {
            if let Frame::Sample(s) = f {
                Some(s)
            } else {
                None
            }
        })
        .collect();
    assert_eq!(samples.len(), 201, "2 kHz over 100 ms inclusive");
    for w in samples.windows(2) {
        assert_eq!(w[1].seq, w[0].seq.wrapping_add(1));
        assert_eq!(w[1].device_time_us - w[0].device_time_us, 500);
    }
    assert!(samples[0].status.contains(StatusFlags::STREAMING));
    assert_eq!(samples[0].angle_counts.len(), 8);
}

#[test]
fn a_rate_above_the_maximum_is_refused() {
    let mut dev = device();
    let mut out = Vec::new();
    dev.handle(
        &cmd(
            5,
            CommandBody::SetSampleRate {
                rate_hz: NonZeroU32::new(50_000).unwrap(),
            },
        ),
        0,
        &mut out,
    );
    let [Frame::Ack(a)] = out.as_slice() else {
        panic!("{out:?}")
    };
    assert_eq!(a.result, AckResult::OutOfRange);
    assert_eq!(dev.rate_hz(), 1000);
}

#[test]
fn watchdog_vents_within_its_timeout_when_the_host_goes_silent() {
    let mut dev = device();
    let mut out = Vec::new();
    dev.handle(
        &cmd(
            1,
            CommandBody::SetWatchdog {
                timeout_ms: NonZeroU16::new(50).unwrap(),
            },
        ),
        0,
        &mut out,
    );
    let act = actuate(&[200.0], &[0]);
    dev.handle(&cmd(2, act), 10_000, &mut out);
    // Heartbeats keep it alive.
    for t in (10_000..200_000).step_by(20_000) {
        dev.handle(&cmd(3, CommandBody::Heartbeat), t, &mut out);
        dev.poll(t, &mut out, 16);
    }
    assert!(dev.watchdog_trips().is_empty());
    assert!(dev.pressures_kpa()[0] > 150.0);
    // Silence: polled every millisecond, it vents in (50, 51] ms.
    let last = 190_000;
    let mut t = last;
    while dev.watchdog_trips().is_empty() {
        t += 1000;
        dev.poll(t, &mut out, 16);
        assert!(t < last + 200_000, "never tripped");
    }
    let trip = dev.watchdog_trips()[0];
    let after_ms = (trip.vented_at_us - trip.last_host_frame_us) as f64 / 1000.0;
    assert!(
        after_ms > 50.0 && after_ms <= 51.0,
        "vented after {after_ms} ms"
    );
    assert!(
        dev.status()
            .contains(StatusFlags::VENTED | StatusFlags::WATCHDOG_TRIPPED)
    );
    // Pressure then decays towards zero.
    for k in 1..=300 {
        dev.poll(t + k * 1000, &mut out, 16);
    }
    assert!(dev.pressures_kpa()[0] < 1.0);
}

#[test]
fn a_stalled_caller_shows_up_as_a_sequence_gap_and_overrun() {
    let mut dev = device();
    let mut out = Vec::new();
    dev.handle(&cmd(2, CommandBody::StartStreaming), 0, &mut out);
    out.clear();
    dev.poll(0, &mut out, 8);
    dev.poll(100_000, &mut out, 8); // 100 samples due, 8 allowed
    dev.poll(101_000, &mut out, 8);
    let seqs: Vec<u32> = out
        .iter()
        .filter_map(|f| {
            if let Frame::Sample(s) = f {
                Some(s.seq)
            } else {
                None
            }
        })
        .collect();
    assert!(seqs.windows(2).any(|w| w[1] - w[0] > 1), "{seqs:?}");
    let Some(Frame::Sample(last)) = out.last() else {
        panic!()
    };
    assert!(last.status.contains(StatusFlags::OVERRUN));
}

#[test]
fn stop_vents_every_muscle_and_releases_every_brake_at_once() {
    let mut dev = device();
    let mut out = Vec::new();
    dev.handle(&cmd(1, actuate_150_kpa_brakes_0_1()), 0, &mut out);
    for t in (0..100_000).step_by(1000) {
        dev.handle(&cmd(2, CommandBody::Heartbeat), t, &mut out);
        dev.poll(t, &mut out, 8);
    }
    assert!(dev.pressures_kpa()[0] > 100.0);
    dev.handle(&cmd(3, CommandBody::Stop), 100_000, &mut out);
    assert!(dev.status().contains(StatusFlags::VENTED));
    dev.poll(100_000 + 400_000, &mut out, 8); // 13 pressure time constants
    assert!(
        dev.pressures_kpa().iter().all(|p| *p < 0.1),
        "{:?}",
        dev.pressures_kpa()
    );
    assert!(
        dev.watchdog_trips().is_empty(),
        "Stop is not a watchdog trip"
    );
}

/// An Actuate for the default glove's 8 muscles: `kpa` for the first
/// channels, the others vented; brakes `brakes` engaged.
fn actuate(kpa: &[f64], brakes: &[usize]) -> CommandBody {
    let mut pressures = ArrayVec::new();
    for c in 0..8 {
        let p = kpa.get(c).copied().unwrap_or(0.0);
        pressures.push(Pressure::from_kpa(p).unwrap());
    }
    CommandBody::Actuate(Actuate {
        brakes: ChannelMask::from_channels(brakes.iter().copied()).unwrap(),
        pressures,
    })
}

fn actuate_150_kpa_brakes_0_1() -> CommandBody {
    actuate(&[150.0, 90.0], &[0, 1])
}

fn last_ack(out: &[Frame]) -> AckResult {
    match out.last() {
        Some(Frame::Ack(a)) => a.result,
        other => panic!("no Ack: {other:?}"),
    }
}

/// A Stop latches: the next Actuates are refused (Ack Refused, outputs stay
/// vented, brakes released) until an explicit Rearm; after the Rearm the
/// outputs are still vented until the next Actuate, which is obeyed.
#[test]
fn stop_latches_until_rearm() {
    let mut dev = device();
    let mut out = Vec::new();
    dev.handle(&cmd(1, actuate_150_kpa_brakes_0_1()), 0, &mut out);
    assert!(!dev.status().contains(StatusFlags::VENTED));
    dev.handle(&cmd(2, CommandBody::Stop), 1000, &mut out);
    assert_eq!(last_ack(&out), AckResult::Accepted);
    assert!(
        dev.status()
            .contains(StatusFlags::VENTED | StatusFlags::STOP_LATCHED)
    );
    // The host's force loop keeps sending Actuate at 1 kHz: every one refused.
    for (i, t) in (2000..50_000).step_by(1000).enumerate() {
        out.clear();
        let seq = 3 + u32::try_from(i).unwrap();
        dev.handle(&cmd(seq, actuate_150_kpa_brakes_0_1()), t, &mut out);
        assert_eq!(last_ack(&out), AckResult::Refused, "at {t} us");
        dev.poll(t, &mut out, 8);
        assert!(
            dev.status().contains(
                StatusFlags::VENTED | StatusFlags::STOP_LATCHED | StatusFlags::COMMAND_REJECTED
            ),
            "{:?}",
            dev.status()
        );
    }
    dev.poll(500_000, &mut out, 8);
    assert!(dev.pressures_kpa().iter().all(|p| *p < 0.1));
    // Heartbeats are still accepted (and do not lift the latch).
    out.clear();
    dev.handle(&cmd(100, CommandBody::Heartbeat), 500_000, &mut out);
    assert!(dev.status().contains(StatusFlags::STOP_LATCHED));
    // Rearm lifts the latch; outputs stay vented until the next Actuate.
    out.clear();
    dev.handle(&cmd(101, CommandBody::Rearm), 501_000, &mut out);
    assert_eq!(last_ack(&out), AckResult::Accepted);
    assert!(!dev.status().contains(StatusFlags::STOP_LATCHED));
    assert!(dev.status().contains(StatusFlags::VENTED));
    out.clear();
    dev.handle(&cmd(102, actuate_150_kpa_brakes_0_1()), 502_000, &mut out);
    assert!(!dev.status().contains(StatusFlags::VENTED));
    for t in (503_000..900_000).step_by(1000) {
        dev.handle(&cmd(103, CommandBody::Heartbeat), t, &mut out);
        dev.poll(t, &mut out, 8);
    }
    assert!(dev.pressures_kpa()[0] > 100.0, "{:?}", dev.pressures_kpa());
}

/// A watchdog trip vents but does not latch: the host's next Actuate resumes.
#[test]
fn a_watchdog_trip_is_not_a_stop_latch() {
    let mut dev = device();
    let mut out = Vec::new();
    dev.handle(&cmd(1, actuate_150_kpa_brakes_0_1()), 0, &mut out);
    dev.poll(200_000, &mut out, 8);
    assert!(dev.status().contains(StatusFlags::WATCHDOG_TRIPPED));
    assert!(!dev.status().contains(StatusFlags::STOP_LATCHED));
    out.clear();
    dev.handle(&cmd(2, actuate_150_kpa_brakes_0_1()), 201_000, &mut out);
    assert!(!dev.status().contains(StatusFlags::VENTED));
}
