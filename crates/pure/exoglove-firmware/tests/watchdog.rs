//! The firmware vents within its watchdog timeout (+1 ms, the tick) when
//! the host goes silent, measured in device time, through the byte line.

mod common;

use std::cell::Cell;
use std::num::NonZeroU16;
use std::rc::Rc;

use common::{Board, Line, Out, TestClock, cmd, config};
use exoglove_firmware::Device;
use exoglove_protocol::{
    Actuate, ArrayVec, ChannelMask, CommandBody, Decoder, Frame, Pressure, StatusFlags,
};

fn actuate(kpa: f64, brakes: u32) -> CommandBody {
    let mut pressures = ArrayVec::new();
    for _ in 0..4 {
        pressures.push(Pressure::from_kpa(kpa).unwrap());
    }
    CommandBody::Actuate(Actuate {
        brakes: ChannelMask::from_bits(brakes),
        pressures,
    })
}

fn vent_time_after_silence(timeout_ms: u16, tick_us: u64) -> (u64, u64) {
    let now = Rc::new(Cell::new(0));
    let line = Line {
        chunk: 64,
        ..Line::default()
    };
    let mut dev = Device::new(
        config(),
        Board::new(now.clone()),
        TestClock(now.clone()),
        line,
    );
    let mut seq = 0;
    let mut send = |dev: &mut Device<Board, TestClock, Line>, body| {
        seq += 1;
        dev.line_mut().send(&cmd(seq, body));
    };
    send(
        &mut dev,
        CommandBody::SetWatchdog {
            timeout_ms: NonZeroU16::new(timeout_ms).unwrap(),
        },
    );
    send(&mut dev, CommandBody::StartStreaming);
    send(&mut dev, actuate(200.0, 0b0101));
    // The host commands at 1 kHz for 300 ms, then its last frame, then silence.
    let mut last_sent = 0;
    let every_ms = u64::from(timeout_ms / 2).clamp(1, 10);
    for k in 0..=300u64 {
        let t = k * 1000;
        now.set(t);
        if k % every_ms == 0 {
            send(&mut dev, CommandBody::Heartbeat);
            last_sent = t;
        }
        dev.tick();
        assert!(!dev.hardware().vented(), "vented while fed, at {t} us");
    }
    dev.hardware_mut().log.clear();
    let mut t = 300_000;
    while !dev.hardware().vented() {
        t += tick_us;
        now.set(t);
        dev.tick();
        assert!(t < 2_000_000, "never vented");
    }
    // Every valve and the brakes were commanded off in that same tick.
    let log = &dev.hardware().log;
    assert!(log.iter().all(|o| match o {
        Out::Valve { t_us, p, .. } => *t_us == t && *p == Pressure::ZERO,
        Out::Brakes { t_us, mask } => *t_us == t && mask.is_empty(),
    }));
    assert_eq!(log.len(), 5, "{log:?}");
    // The samples say so (the next one is due within a millisecond).
    let vented_at = t;
    for k in 1..=10 {
        now.set(vented_at + k * 100);
        dev.tick();
    }
    let t = vented_at;
    let mut dec = Decoder::new();
    let frames = dev.line_mut().take(&mut dec);
    let Some(Frame::Sample(s)) = frames.last() else {
        panic!("no sample: {frames:?}")
    };
    assert!(
        s.status
            .contains(StatusFlags::WATCHDOG_TRIPPED | StatusFlags::VENTED)
    );
    let trip = dev.firmware().last_trip().unwrap();
    assert_eq!(trip.last_host_frame_us, last_sent);
    (last_sent, t)
}

#[test]
fn the_firmware_vents_within_its_watchdog_timeout_plus_one_ms_of_device_time() {
    for timeout_ms in [1u16, 20, 50, 250] {
        let (last, vented) = vent_time_after_silence(timeout_ms, 1000);
        let after_us = vented - last;
        let timeout_us = u64::from(timeout_ms) * 1000;
        assert!(
            after_us > timeout_us && after_us <= timeout_us + 1000,
            "timeout {timeout_ms} ms: vented {after_us} us after the last host frame"
        );
    }
}

#[test]
fn a_faster_tick_vents_closer_to_the_timeout() {
    let (last, vented) = vent_time_after_silence(50, 100);
    let after_us = vented - last;
    assert!(after_us > 50_000 && after_us <= 50_100, "{after_us} us");
}
