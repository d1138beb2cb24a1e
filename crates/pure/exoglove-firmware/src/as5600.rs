//! An AS5600-class magnetic angle sensor over I2C: a 12-bit angle register
//! (0 ..= 4095 counts per turn) and a status register that says whether the
//! magnet is there and in range. Generic over any `embedded-hal` 1.0 [`I2c`].
//!
//! Registers used (AS5600 datasheet): `STATUS` `0x0B` (bit 5 MD magnet
//! detected, bit 4 ML too weak, bit 3 MH too strong), `RAW ANGLE`
//! `0x0C`/`0x0D` (high byte first, the top four bits zero) and `ANGLE`
//! `0x0E`/`0x0F` (the same, after the start/stop-position scaling).

use core::fmt;

use embedded_hal::i2c::I2c;

use crate::hal::{AngleSensor, Fault};

/// The AS5600's fixed 7-bit I2C address (several sensors need several
/// buses or a multiplexer).
pub const DEFAULT_ADDRESS: u8 = 0x36;
/// `STATUS` register.
pub const REG_STATUS: u8 = 0x0B;
/// `RAW ANGLE` register (high byte; the low byte follows).
pub const REG_RAW_ANGLE: u8 = 0x0C;
/// `ANGLE` register (high byte; the low byte follows).
pub const REG_ANGLE: u8 = 0x0E;
/// Counts per turn.
pub const COUNTS_PER_TURN: u16 = 4096;

const STATUS_MD: u8 = 1 << 5;
const STATUS_ML: u8 = 1 << 4;
const STATUS_MH: u8 = 1 << 3;

/// What went wrong reading the sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum As5600Error<E> {
    /// The bus transaction failed (no acknowledge, arbitration lost, ...).
    Bus(E),
    /// No magnet detected (`MD` clear): the linkage lost its magnet or the
    /// sensor is not the one addressed.
    NoMagnet {
        /// The status register read.
        status: u8,
    },
    /// The magnet is too far (`ML`) or too close (`MH`): angles are unreliable.
    MagnetOutOfRange {
        /// The status register read.
        status: u8,
    },
    /// An angle register with bits set above the 12 an AS5600 has: not an
    /// AS5600, or a corrupted transfer.
    NotTwelveBits {
        /// The two bytes read, high byte first.
        raw: u16,
    },
}

impl<E: fmt::Debug> fmt::Display for As5600Error<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            As5600Error::Bus(e) => write!(f, "AS5600 bus error: {e:?}"),
            As5600Error::NoMagnet { status } => {
                write!(f, "AS5600 detects no magnet (status 0x{status:02x})")
            }
            As5600Error::MagnetOutOfRange { status } => write!(
                f,
                "AS5600 magnet too {} (status 0x{status:02x})",
                if status & STATUS_MH != 0 {
                    "strong"
                } else {
                    "weak"
                }
            ),
            As5600Error::NotTwelveBits { raw } => {
                write!(f, "AS5600 angle register 0x{raw:04x} has more than 12 bits")
            }
        }
    }
}

impl<E: fmt::Debug> core::error::Error for As5600Error<E> {}

/// One AS5600-class sensor on a bus.
#[derive(Debug)]
pub struct As5600<I2C> {
    i2c: I2C,
    address: u8,
}

impl<I2C: I2c> As5600<I2C> {
    /// A sensor at [`DEFAULT_ADDRESS`] on `i2c`.
    pub fn new(i2c: I2C) -> As5600<I2C> {
        As5600::with_address(i2c, DEFAULT_ADDRESS)
    }

    /// A sensor at `address` (a variant with a programmable address, or
    /// behind an address translator).
    pub fn with_address(i2c: I2C, address: u8) -> As5600<I2C> {
        As5600 { i2c, address }
    }

    /// Gives the bus back.
    pub fn release(self) -> I2C {
        self.i2c
    }

    /// The `STATUS` register.
    ///
    /// # Errors
    /// [`As5600Error::Bus`].
    pub fn status(&mut self) -> Result<u8, As5600Error<I2C::Error>> {
        let mut b = [0u8; 1];
        self.i2c
            .write_read(self.address, &[REG_STATUS], &mut b)
            .map_err(As5600Error::Bus)?;
        Ok(b[0])
    }

    /// `Ok` when a magnet is detected and in range.
    ///
    /// # Errors
    /// [`As5600Error::Bus`], [`As5600Error::NoMagnet`], [`As5600Error::MagnetOutOfRange`].
    pub fn check_magnet(&mut self) -> Result<(), As5600Error<I2C::Error>> {
        let status = self.status()?;
        if status & STATUS_MD == 0 {
            Err(As5600Error::NoMagnet { status })
        } else if status & (STATUS_ML | STATUS_MH) != 0 {
            Err(As5600Error::MagnetOutOfRange { status })
        } else {
            Ok(())
        }
    }

    fn read12(&mut self, reg: u8) -> Result<u16, As5600Error<I2C::Error>> {
        let mut b = [0u8; 2];
        self.i2c
            .write_read(self.address, &[reg], &mut b)
            .map_err(As5600Error::Bus)?;
        let raw = u16::from_be_bytes(b);
        if raw >= COUNTS_PER_TURN {
            return Err(As5600Error::NotTwelveBits { raw });
        }
        Ok(raw)
    }

    /// The unscaled angle, 0 ..= 4095 counts per turn (`RAW ANGLE`).
    ///
    /// # Errors
    /// [`As5600Error::Bus`], [`As5600Error::NotTwelveBits`].
    pub fn raw_angle(&mut self) -> Result<u16, As5600Error<I2C::Error>> {
        self.read12(REG_RAW_ANGLE)
    }

    /// The scaled angle (`ANGLE`: `RAW ANGLE` through the sensor's
    /// programmed start and stop positions).
    ///
    /// # Errors
    /// [`As5600Error::Bus`], [`As5600Error::NotTwelveBits`].
    pub fn angle(&mut self) -> Result<u16, As5600Error<I2C::Error>> {
        self.read12(REG_ANGLE)
    }

    /// The raw angle after checking the magnet: what a sample carries.
    ///
    /// # Errors
    /// Any [`As5600Error`].
    pub fn checked_raw_angle(&mut self) -> Result<u16, As5600Error<I2C::Error>> {
        self.check_magnet()?;
        self.raw_angle()
    }
}

impl<I2C: I2c> AngleSensor for As5600<I2C> {
    /// [`As5600::checked_raw_angle`]: two bus transactions (status, angle).
    fn read_counts(&mut self) -> Result<u16, Fault> {
        self.checked_raw_angle().map_err(|_| Fault)
    }
}
