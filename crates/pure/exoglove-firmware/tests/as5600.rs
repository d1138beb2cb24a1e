//! The AS5600-class driver against a mocked I2C bus: the registers it
//! reads, in order, and every error path.

use embedded_hal::i2c::ErrorKind;
use embedded_hal_mock::eh1::i2c::{Mock, Transaction};
use exoglove_firmware::as5600::{
    As5600, As5600Error, DEFAULT_ADDRESS, REG_ANGLE, REG_RAW_ANGLE, REG_STATUS,
};
use exoglove_firmware::{AngleSensor, AngleSensors, Fault};

const A: u8 = DEFAULT_ADDRESS;
/// Magnet detected, neither too weak nor too strong.
const MD: u8 = 0x20;

fn status(s: u8) -> Transaction {
    Transaction::write_read(A, vec![REG_STATUS], vec![s])
}

fn raw(hi: u8, lo: u8) -> Transaction {
    Transaction::write_read(A, vec![REG_RAW_ANGLE], vec![hi, lo])
}

#[test]
fn reads_the_twelve_bit_raw_angle_high_byte_first() {
    let mut bus = Mock::new(&[raw(0x08, 0x00), raw(0x0F, 0xFF), raw(0x00, 0x01)]);
    let mut s = As5600::new(bus.clone());
    assert_eq!(s.raw_angle(), Ok(2048));
    assert_eq!(s.raw_angle(), Ok(4095));
    assert_eq!(s.raw_angle(), Ok(1));
    bus.done();
}

#[test]
fn reads_the_scaled_angle_register_too() {
    let mut bus = Mock::new(&[Transaction::write_read(
        A,
        vec![REG_ANGLE],
        vec![0x03, 0x21],
    )]);
    let mut s = As5600::new(bus.clone());
    assert_eq!(s.angle(), Ok(0x321));
    bus.done();
}

#[test]
fn a_sample_checks_the_magnet_then_reads_the_angle() {
    let mut bus = Mock::new(&[status(MD), raw(0x05, 0xDC)]);
    let mut s = As5600::new(bus.clone());
    assert_eq!(s.read_counts(), Ok(1500));
    bus.done();
}

#[test]
fn no_magnet_is_an_error_and_the_angle_is_not_read() {
    let mut bus = Mock::new(&[status(0x00)]);
    let mut s = As5600::new(bus.clone());
    assert_eq!(
        s.checked_raw_angle(),
        Err(As5600Error::NoMagnet { status: 0 })
    );
    bus.done();
}

#[test]
fn a_magnet_too_weak_or_too_strong_is_an_error() {
    let mut bus = Mock::new(&[status(MD | 0x10), status(MD | 0x08)]);
    let mut s = As5600::new(bus.clone());
    assert_eq!(
        s.check_magnet(),
        Err(As5600Error::MagnetOutOfRange { status: 0x30 })
    );
    let e = s.check_magnet().unwrap_err();
    assert_eq!(e, As5600Error::MagnetOutOfRange { status: 0x28 });
    assert!(e.to_string().contains("too strong"), "{e}");
    bus.done();
}

#[test]
fn a_bus_error_is_reported_as_such() {
    let mut bus = Mock::new(&[
        Transaction::write_read(A, vec![REG_STATUS], vec![0]).with_error(ErrorKind::Other),
        status(MD),
        Transaction::write_read(A, vec![REG_RAW_ANGLE], vec![0, 0]).with_error(ErrorKind::Other),
    ]);
    let mut s = As5600::new(bus.clone());
    assert_eq!(s.status(), Err(As5600Error::Bus(ErrorKind::Other)));
    // Through the firmware's trait: a fault, not a count.
    assert_eq!(s.read_counts(), Err(Fault));
    bus.done();
}

#[test]
fn bits_above_the_twelve_are_refused() {
    let mut bus = Mock::new(&[raw(0x10, 0x00), raw(0xFF, 0xFF)]);
    let mut s = As5600::new(bus.clone());
    assert_eq!(
        s.raw_angle(),
        Err(As5600Error::NotTwelveBits { raw: 0x1000 })
    );
    assert_eq!(
        s.raw_angle(),
        Err(As5600Error::NotTwelveBits { raw: 0xFFFF })
    );
    bus.done();
}

#[test]
fn another_address_is_used_when_given() {
    let mut bus = Mock::new(&[Transaction::write_read(
        0x40,
        vec![REG_RAW_ANGLE],
        vec![0, 7],
    )]);
    let mut s = As5600::with_address(bus.clone(), 0x40);
    assert_eq!(s.raw_angle(), Ok(7));
    bus.done();
}

#[test]
fn an_array_of_sensors_is_a_bank_by_channel() {
    let mut b0 = Mock::new(&[status(MD), raw(0x01, 0x00)]);
    let mut b1 = Mock::new(&[status(0x00)]);
    let mut bank = [As5600::new(b0.clone()), As5600::new(b1.clone())];
    assert_eq!(bank.read_angle(0), Ok(256));
    assert_eq!(bank.read_angle(1), Err(Fault));
    assert_eq!(bank.read_angle(2), Err(Fault), "no such channel");
    b0.done();
    b1.done();
}
