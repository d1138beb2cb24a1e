//! The generic ADC channel and the 24-bit SPI converter against mocks.

use embedded_hal_mock::eh1::spi::{Mock, Transaction};
use exoglove_firmware::adc::{AdcChannel, AdcConfig, AdcError, RDATA, RawAdc, SpiAdc24};
use exoglove_firmware::{Fault, ForceSensor};

/// A converter that returns the given codes in turn, then errors.
struct Codes(Vec<u32>);

impl RawAdc for Codes {
    type Error = &'static str;
    fn read_code(&mut self) -> Result<u32, &'static str> {
        if self.0.is_empty() {
            Err("no conversion")
        } else {
            Ok(self.0.remove(0))
        }
    }
}

fn unipolar12(offset: i32, invert: bool) -> AdcConfig {
    AdcConfig {
        bits: 12,
        bipolar: false,
        offset,
        invert,
        rails_are_faults: true,
    }
}

#[test]
fn codes_become_signed_counts_through_offset_and_sign() {
    let mut ch = AdcChannel::new(Codes(vec![2048, 3000, 1000]), unipolar12(2048, false));
    assert_eq!(ch.read(), Ok(0));
    assert_eq!(ch.read(), Ok(952));
    assert_eq!(ch.read(), Ok(-1048));
    let mut inv = AdcChannel::new(Codes(vec![3000]), unipolar12(2048, true));
    assert_eq!(inv.read(), Ok(-952));
}

#[test]
fn rails_codes_out_of_range_and_converter_errors_are_faults() {
    let mut ch = AdcChannel::new(Codes(vec![0, 4095, 4096]), unipolar12(0, false));
    assert_eq!(ch.read(), Err(AdcError::AtRail { code: 0 }));
    assert_eq!(ch.read(), Err(AdcError::AtRail { code: 4095 }));
    assert_eq!(ch.read(), Err(AdcError::CodeOutOfRange { code: 4096 }));
    assert_eq!(ch.read(), Err(AdcError::Converter("no conversion")));
    assert_eq!(ch.read_counts(), Err(Fault));
}

#[test]
fn a_bipolar_24_bit_code_is_sign_extended() {
    let cfg = AdcConfig {
        bits: 24,
        bipolar: true,
        offset: 100,
        invert: false,
        rails_are_faults: true,
    };
    let mut ch = AdcChannel::new(Codes(vec![0xFF_FFFF, 0x00_0400, 0x80_0000]), cfg);
    assert_eq!(ch.read(), Ok(-101));
    assert_eq!(ch.read(), Ok(1024 - 100));
    assert_eq!(ch.read(), Err(AdcError::AtRail { code: 0x80_0000 }));
}

#[test]
fn the_spi_converter_sends_rdata_and_reads_three_bytes_msb_first() {
    let expectations = [
        Transaction::transaction_start(),
        Transaction::write(RDATA),
        Transaction::read_vec(vec![0x12, 0x34, 0x56]),
        Transaction::transaction_end(),
        Transaction::transaction_start(),
        Transaction::write(RDATA),
        Transaction::read_vec(vec![0xFF, 0xFF, 0xFE]),
        Transaction::transaction_end(),
    ];
    let mut spi = Mock::new(&expectations);
    let cfg = AdcConfig {
        bits: 24,
        bipolar: true,
        offset: 0,
        invert: false,
        rails_are_faults: true,
    };
    let mut ch = AdcChannel::new(SpiAdc24::new(spi.clone()), cfg);
    assert_eq!(ch.read_counts(), Ok(0x12_3456));
    assert_eq!(ch.read_counts(), Ok(-2));
    spi.done();
}
