//! Internal faults: a failing output or a measured pressure past the limit
//! vents everything and latches; sensor faults are flagged per channel.

mod common;

use std::cell::Cell;
use std::rc::Rc;

use common::{Board, Line, TestClock, cmd, config};
use exoglove_firmware::Device;
use exoglove_protocol::{
    AckResult, Actuate, ArrayVec, ChannelMask, CommandBody, Decoder, Frame, Pressure, Sample,
    StatusFlags,
};

fn actuate(kpa: f64) -> CommandBody {
    let mut pressures = ArrayVec::new();
    for _ in 0..4 {
        pressures.push(Pressure::from_kpa(kpa).unwrap());
    }
    CommandBody::Actuate(Actuate {
        brakes: ChannelMask::from_bits(0b11),
        pressures,
    })
}

type Dev = Device<Board, TestClock, Line>;

fn device() -> (Dev, Rc<Cell<u64>>) {
    let now = Rc::new(Cell::new(0));
    let line = Line {
        chunk: 256,
        ..Line::default()
    };
    let dev = Device::new(
        config(),
        Board::new(now.clone()),
        TestClock(now.clone()),
        line,
    );
    (dev, now)
}

fn last_sample(frames: &[Frame]) -> Sample {
    frames
        .iter()
        .rev()
        .find_map(|f| match f {
            Frame::Sample(s) => Some(s.clone()),
            _ => None,
        })
        .expect("a sample")
}

#[test]
fn boot_drives_every_output_off_before_any_command() {
    let (dev, _) = device();
    assert!(dev.hardware().vented(), "{:?}", dev.hardware());
    assert!(dev.firmware().status().contains(StatusFlags::VENTED));
}

#[test]
fn a_measured_pressure_past_the_limit_vents_and_latches() {
    let (mut dev, now) = device();
    dev.line_mut().send(&cmd(1, CommandBody::StartStreaming));
    dev.line_mut().send(&cmd(2, actuate(200.0)));
    now.set(1000);
    dev.tick();
    assert!(!dev.hardware().vented());
    // A stuck valve: the sensors read 340 kPa (limit 300 + margin 30).
    dev.hardware_mut().measured = Some(Pressure::from_kpa(340.0).unwrap());
    now.set(2000);
    dev.tick();
    assert!(dev.hardware().vented());
    let st = dev.firmware().status();
    assert!(
        st.contains(StatusFlags::OVERPRESSURE | StatusFlags::STOP_LATCHED | StatusFlags::VENTED)
    );
    // Latched: Actuate refused until Rearm.
    dev.line_mut().send(&cmd(3, actuate(100.0)));
    now.set(3000);
    dev.tick();
    let mut dec = Decoder::new();
    let frames = dev.line_mut().take(&mut dec);
    assert!(
        frames
            .iter()
            .any(|f| matches!(f, Frame::Ack(a) if a.seq == 3 && a.result == AckResult::Refused))
    );
    assert!(dev.hardware().vented());
}

#[test]
fn a_failing_output_vents_and_latches_and_rearm_lets_a_working_glove_go_on() {
    let (mut dev, now) = device();
    dev.hardware_mut().outputs_fail = true;
    dev.line_mut().send(&cmd(1, actuate(100.0)));
    now.set(1000);
    dev.tick();
    let fw = dev.firmware();
    assert!(
        fw.status()
            .contains(StatusFlags::STOP_LATCHED | StatusFlags::VENTED)
    );
    assert!(fw.output_faults() >= 1);
    dev.hardware_mut().outputs_fail = false;
    dev.line_mut().send(&cmd(2, CommandBody::Rearm));
    dev.line_mut().send(&cmd(3, actuate(100.0)));
    now.set(2000);
    dev.tick();
    assert!(!dev.firmware().status().contains(StatusFlags::STOP_LATCHED));
    assert_eq!(dev.hardware().valves[0], Pressure::from_kpa(100.0).unwrap());
}

#[test]
fn a_faulty_angle_sensor_is_flagged_in_its_channel() {
    let (mut dev, now) = device();
    dev.hardware_mut().angle_fault = Some(2);
    dev.line_mut().send(&cmd(1, CommandBody::StartStreaming));
    now.set(0);
    dev.tick();
    let mut dec = Decoder::new();
    let s = last_sample(&dev.line_mut().take(&mut dec));
    assert_eq!(s.angle_faults.bits(), 0b100);
    assert!(s.status.contains(StatusFlags::ANGLE_SENSOR_FAULT));
    assert_eq!(&s.angle_counts[..2], &[1000, 1001]);
    assert_eq!(s.force_counts.as_slice(), &[-5, -6]);
    dev.hardware_mut().angle_fault = None;
    now.set(1000);
    dev.tick();
    let s = last_sample(&dev.line_mut().take(&mut dec));
    assert!(s.angle_faults.is_empty() && !s.status.contains(StatusFlags::ANGLE_SENSOR_FAULT));
}
