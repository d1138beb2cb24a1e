//! Valve (PWM duty) and brake (pin) outputs driven by the firmware core,
//! against embedded-hal-mock: exactly these writes at boot, on an Actuate,
//! on Stop and on watchdog expiry, and a failing output vents and latches.

use std::num::NonZeroU16;

use embedded_hal_mock::eh1::MockError;
use embedded_hal_mock::eh1::digital::{Mock as PinMock, State, Transaction as Pin};
use embedded_hal_mock::eh1::pwm::{Mock as PwmMock, Transaction as Pwm};
use exoglove_firmware::outputs::{DutyValves, PinBrakes};
use exoglove_firmware::{Config, Firmware};
use exoglove_protocol::{
    AckResult, Actuate, ArrayString, ArrayVec, ChannelCounts, ChannelMask, Command, CommandBody,
    FirmwareVersion, Frame, Pressure, StatusFlags,
};

/// 2 muscles, 2 brakes, 400 kPa limit = full scale, PWM max duty 1000.
fn config() -> Config {
    Config {
        device_id: 1,
        firmware: FirmwareVersion::default(),
        model: ArrayString::from("mock").unwrap(),
        channels: ChannelCounts::new(0, 2, 2, 0, 0).unwrap(),
        max_sample_rate_hz: 1000,
        max_pressure: Pressure::from_kpa(400.0).unwrap(),
        overpressure_margin: Pressure::from_kpa(40.0).unwrap(),
    }
}

type Outputs = (DutyValves<PwmMock, 2>, PinBrakes<PinMock, 2>);

/// Lets the firmware drive a valve bank and a brake bank given separately.
struct Both<'a>(&'a mut Outputs);

impl exoglove_firmware::Valves for Both<'_> {
    fn set_pressure(&mut self, ch: usize, p: Pressure) -> Result<(), exoglove_firmware::Fault> {
        self.0.0.set_pressure(ch, p)
    }
}
impl exoglove_firmware::Brakes for Both<'_> {
    fn set_brakes(&mut self, m: ChannelMask) -> Result<(), exoglove_firmware::Fault> {
        self.0.1.set_brakes(m)
    }
}

fn duty(d: u16) -> [Pwm; 2] {
    [Pwm::max_duty_cycle(1000), Pwm::set_duty_cycle(d)]
}

fn vent_pwm() -> Vec<Pwm> {
    duty(0).to_vec()
}

fn outputs(v0: &[Pwm], v1: &[Pwm], b0: &[Pin], b1: &[Pin]) -> Outputs {
    let full = Pressure::from_kpa(400.0).unwrap();
    (
        DutyValves::new([PwmMock::new(v0), PwmMock::new(v1)], full),
        PinBrakes::new([PinMock::new(b0), PinMock::new(b1)]),
    )
}

fn done(o: Outputs) {
    for mut p in o.0.release() {
        p.done();
    }
    for mut p in o.1.release() {
        p.done();
    }
}

fn cmd(seq: u32, body: CommandBody) -> Frame {
    Frame::Command(Command { seq, body })
}

fn actuate_100_kpa_on_0_brake_0() -> CommandBody {
    let mut pressures = ArrayVec::new();
    pressures.extend([Pressure::from_kpa(100.0).unwrap(), Pressure::ZERO]);
    CommandBody::Actuate(Actuate {
        brakes: ChannelMask::from_bits(0b01),
        pressures,
    })
}

fn low() -> Pin {
    Pin::set(State::Low)
}

/// Boot vents (duty 0 on both, both brakes low); the Actuate releases brake
/// 1, engages brake 0, then raises valve 0 to 25 % duty; Stop vents both
/// valves and releases both brakes.
#[test]
fn boot_actuate_and_stop_write_exactly_these_duties_and_pin_levels() {
    let v0 = [vent_pwm(), duty(250).to_vec(), vent_pwm()].concat();
    let v1 = [vent_pwm(), vent_pwm()].concat();
    let b0 = [low(), Pin::set(State::High), low()];
    let b1 = [low(), low(), low()];
    let mut o = outputs(&v0, &v1, &b0, &b1);
    let mut fw = Firmware::boot(config(), &mut Both(&mut o));
    let mut replies = Vec::new();
    let mut emit = |f| replies.push(f);
    fw.handle(
        &cmd(1, actuate_100_kpa_on_0_brake_0()),
        0,
        &mut Both(&mut o),
        &mut emit,
    );
    assert!(!fw.status().contains(StatusFlags::VENTED));
    fw.handle(
        &cmd(2, CommandBody::Stop),
        5_000,
        &mut Both(&mut o),
        &mut emit,
    );
    assert!(
        fw.status()
            .contains(StatusFlags::VENTED | StatusFlags::STOP_LATCHED)
    );
    done(o);
}

/// Watchdog expiry writes the same vent as Stop, once, at the first poll
/// past the timeout; polls before it write nothing.
#[test]
fn watchdog_expiry_vents_both_valves_and_releases_both_brakes_once() {
    let v0 = [vent_pwm(), duty(250).to_vec(), vent_pwm()].concat();
    let v1 = [vent_pwm(), vent_pwm()].concat();
    let b0 = [low(), Pin::set(State::High), low()];
    let b1 = [low(), low(), low()];
    let mut o = outputs(&v0, &v1, &b0, &b1);
    let mut fw = Firmware::boot(config(), &mut Both(&mut o));
    let mut emit = |_f| {};
    let timeout = NonZeroU16::new(20).unwrap();
    fw.handle(
        &cmd(
            1,
            CommandBody::SetWatchdog {
                timeout_ms: timeout,
            },
        ),
        0,
        &mut Both(&mut o),
        &mut emit,
    );
    fw.handle(
        &cmd(2, actuate_100_kpa_on_0_brake_0()),
        1_000,
        &mut Both(&mut o),
        &mut emit,
    );
    for t in (2_000..=21_000).step_by(1000) {
        assert!(
            !fw.watchdog(t, &mut Both(&mut o)),
            "tripped early at {t} us"
        );
    }
    assert!(fw.watchdog(22_000, &mut Both(&mut o)));
    // Already vented: later polls write nothing more (the mocks would fail).
    for t in (23_000..100_000).step_by(1000) {
        assert!(!fw.watchdog(t, &mut Both(&mut o)));
    }
    assert!(
        fw.status()
            .contains(StatusFlags::VENTED | StatusFlags::WATCHDOG_TRIPPED)
    );
    done(o);
}

/// A PWM error while actuating is an internal fault: both valves vent, both
/// brakes release, the glove latches (STOP_LATCHED) and refuses the command.
#[test]
fn a_failing_valve_vents_everything_and_latches() {
    let err = MockError::Io(std::io::ErrorKind::NotConnected);
    let v0 = [
        vent_pwm(),
        vec![
            Pwm::max_duty_cycle(1000),
            Pwm::set_duty_cycle(250).with_error(err),
        ],
        vent_pwm(),
    ]
    .concat();
    let v1 = [vent_pwm(), vent_pwm()].concat();
    let b0 = [low(), Pin::set(State::High), low()];
    let b1 = [low(), low(), low()];
    let mut o = outputs(&v0, &v1, &b0, &b1);
    let mut fw = Firmware::boot(config(), &mut Both(&mut o));
    let mut replies = Vec::new();
    let mut emit = |f| replies.push(f);
    fw.handle(
        &cmd(1, actuate_100_kpa_on_0_brake_0()),
        0,
        &mut Both(&mut o),
        &mut emit,
    );
    assert!(matches!(&replies[..], [Frame::Ack(a)] if a.result == AckResult::Refused));
    assert!(
        fw.status()
            .contains(StatusFlags::VENTED | StatusFlags::STOP_LATCHED)
    );
    assert_eq!(fw.output_faults(), 1);
    done(o);
}

/// A set-point above the valve's full scale is a fault of the valve bank,
/// never a clamped duty.
#[test]
fn duty_valves_refuse_a_pressure_above_full_scale() {
    use exoglove_firmware::Valves;
    let mut o = outputs(&[], &[], &[], &[]);
    assert!(
        o.0.set_pressure(0, Pressure::from_kpa(400.1).unwrap())
            .is_err()
    );
    assert!(o.0.set_pressure(2, Pressure::ZERO).is_err(), "no channel 2");
    done(o);
}
