//! A generic ADC channel for the tendon force sensors (or the pressure
//! sensors): raw codes from any converter through a fixed resolution, an
//! offset and a sign, with rail detection. `embedded-hal` 1.0 has no ADC
//! trait, so a board adapts its HAL's converter to [`RawAdc`] (one method),
//! or uses [`SpiAdc24`], a 24-bit SPI converter over any
//! `embedded-hal` [`SpiDevice`].

use embedded_hal::spi::{Operation, SpiDevice};

use crate::hal::{Fault, ForceSensor};

/// A converter that returns raw codes.
pub trait RawAdc {
    /// The converter's error.
    type Error;

    /// One conversion result, as the converter's unsigned code
    /// (`0 .. 2^bits`; bipolar converters return two's complement codes).
    ///
    /// # Errors
    /// The converter's error.
    fn read_code(&mut self) -> Result<u32, Self::Error>;
}

/// How a channel turns codes into signed device counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AdcConfig {
    /// Converter resolution, bits (1 ..= 31).
    pub bits: u8,
    /// Codes are two's complement (bipolar converter) rather than unsigned.
    pub bipolar: bool,
    /// Subtracted from the signed code.
    pub offset: i32,
    /// Negate after the offset (a sensor mounted the other way round).
    pub invert: bool,
    /// A code at either end of the range is a fault (open or shorted
    /// bridge, amplifier saturated) rather than a reading.
    pub rails_are_faults: bool,
}

/// What went wrong reading a channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdcError<E> {
    /// The converter failed.
    Converter(E),
    /// A code outside `0 .. 2^bits` (or `bits` itself out of 1 ..= 31).
    CodeOutOfRange {
        /// The code read.
        code: u32,
    },
    /// The code sat at a rail ([`AdcConfig::rails_are_faults`]).
    AtRail {
        /// The code read.
        code: u32,
    },
}

/// One ADC channel.
#[derive(Debug)]
pub struct AdcChannel<R> {
    adc: R,
    config: AdcConfig,
}

impl<R: RawAdc> AdcChannel<R> {
    /// A channel reading `adc` as `config` says.
    pub fn new(adc: R, config: AdcConfig) -> AdcChannel<R> {
        AdcChannel { adc, config }
    }

    /// The converter (to inspect it in tests).
    pub fn adc(&self) -> &R {
        &self.adc
    }

    /// One reading in signed device counts: `(code - offset)`, negated if
    /// `invert` (saturating at the `i32` range).
    ///
    /// # Errors
    /// [`AdcError`].
    pub fn read(&mut self) -> Result<i32, AdcError<R::Error>> {
        let code = self.adc.read_code().map_err(AdcError::Converter)?;
        let bits = u32::from(self.config.bits);
        if !(1..=31).contains(&bits) || code >= 1u32 << bits {
            return Err(AdcError::CodeOutOfRange { code });
        }
        let top = (1u32 << bits) - 1;
        let at_rail = if self.config.bipolar {
            // Two's complement: the rails are 100..0 and 011..1.
            code == 1u32 << (bits - 1) || code == (1u32 << (bits - 1)) - 1
        } else {
            code == 0 || code == top
        };
        if self.config.rails_are_faults && at_rail {
            return Err(AdcError::AtRail { code });
        }
        // code < 2^31, so it fits an i64, and so does every step below.
        let mut v = i64::from(code);
        if self.config.bipolar && code >= 1u32 << (bits - 1) {
            v -= 1i64 << bits;
        }
        v -= i64::from(self.config.offset);
        if self.config.invert {
            v = -v;
        }
        Ok(i32::try_from(v).unwrap_or(if v < 0 { i32::MIN } else { i32::MAX }))
    }
}

impl<R: RawAdc> ForceSensor for AdcChannel<R> {
    fn read_counts(&mut self) -> Result<i32, Fault> {
        self.read().map_err(|_| Fault)
    }
}

/// `RDATA` command of ADS1220-class converters.
pub const RDATA: u8 = 0x10;

/// A 24-bit SPI converter read by an `RDATA` command and three data bytes,
/// most significant first (ADS1220-class, in continuous conversion mode).
/// Use it with an [`AdcConfig`] of 24 bits, bipolar.
#[derive(Debug)]
pub struct SpiAdc24<SPI> {
    spi: SPI,
}

impl<SPI: SpiDevice> SpiAdc24<SPI> {
    /// The converter on `spi` (already configured for continuous conversion).
    pub fn new(spi: SPI) -> SpiAdc24<SPI> {
        SpiAdc24 { spi }
    }

    /// Gives the device back.
    pub fn release(self) -> SPI {
        self.spi
    }
}

impl<SPI: SpiDevice> RawAdc for SpiAdc24<SPI> {
    type Error = SPI::Error;

    fn read_code(&mut self) -> Result<u32, SPI::Error> {
        let mut data = [0u8; 3];
        self.spi
            .transaction(&mut [Operation::Write(&[RDATA]), Operation::Read(&mut data)])?;
        Ok(u32::from_be_bytes([0, data[0], data[1], data[2]]))
    }
}
