//! # exoglove-firmware
//!
//! The glove's firmware core: the device side of the exoglove wire
//! protocol (`docs/protocol.md`), `no_std`, without an allocator, with the
//! hardware behind traits built on `embedded-hal` 1.0. The same code runs
//! on a glove's microcontroller and inside the simulator (`exoglove-sim`),
//! so every host test against the simulator tests this logic. The porting
//! guide is `docs/firmware.md`.
//!
//! * [`Firmware`]: the state machine (identify, configure, start and stop
//!   streaming, heartbeat, `Actuate`, the latching `Stop` and `Rearm`, the
//!   watchdog, the sample rate), frames in and frames out, device time an
//!   argument. Frames are those of `exoglove-protocol` (built without its
//!   `std` feature): one definition of the wire format.
//! * [`Device`]: the core on a byte line, with a [`Clock`] and a
//!   [`Transport`]; a board's main loop calls [`Device::tick`].
//! * [`hal`]: the traits a board implements ([`AngleSensors`],
//!   [`ForceSensors`], [`PressureSensors`], [`Valves`], [`Brakes`]);
//!   [`outputs`] drives valves by PWM duty (`SetDutyCycle`) and brakes by
//!   pins (`OutputPin`); [`as5600`] reads an AS5600-class I2C angle sensor;
//!   [`adc`] turns any converter's codes into force counts.
//!
//! ## Safety rules, enforced here whatever the host sends
//! * No valve is ever commanded above [`Config::max_pressure`]: an
//!   `Actuate` with any pressure above it is refused whole (Ack
//!   `OutOfRange`, `OVERPRESSURE` set, outputs unchanged), never clamped.
//! * An `Actuate` whose muscle count differs from the glove's, or with a
//!   brake bit beyond its brakes, is refused (Ack `ChannelCount`).
//! * Power-up vents every muscle and releases every brake; they stay so
//!   until the first accepted `Actuate`.
//! * The watchdog (50 ms after power-up, never off) vents and releases
//!   when no valid host frame came for its timeout while an output was on.
//! * `Stop` vents, releases and latches: `Actuate` is refused until `Rearm`.
//! * An output that fails (valve or brake driver error), or a measured
//!   pressure above the limit plus [`Config::overpressure_margin`], is an
//!   internal fault: everything vents and the glove latches as after a Stop.
//!
//! ```
//! use exoglove_firmware::{Config, Fault, Firmware, Valves, Brakes};
//! use exoglove_protocol::*;
//! struct Board { p: [u16; 2], brakes: u32 }
//! impl Valves for Board {
//!     fn set_pressure(&mut self, ch: usize, p: Pressure) -> Result<(), Fault> {
//!         self.p[ch] = p.deci_kpa();
//!         Ok(())
//!     }
//! }
//! impl Brakes for Board {
//!     fn set_brakes(&mut self, m: ChannelMask) -> Result<(), Fault> {
//!         self.brakes = m.bits();
//!         Ok(())
//!     }
//! }
//! let config = Config {
//!     device_id: 7,
//!     firmware: FirmwareVersion { major: 1, minor: 0, patch: 0 },
//!     model: ArrayString::from("my-glove").unwrap(),
//!     channels: ChannelCounts::new(2, 2, 2, 0, 0).unwrap(),
//!     max_sample_rate_hz: 1000,
//!     max_pressure: Pressure::from_kpa(300.0).unwrap(),
//!     overpressure_margin: Pressure::from_kpa(30.0).unwrap(),
//! };
//! let mut board = Board { p: [1, 1], brakes: 3 };
//! let mut fw = Firmware::boot(config, &mut board);
//! assert_eq!((board.p, board.brakes), ([0, 0], 0)); // vented at boot
//! let mut pressures = ArrayVec::new();
//! pressures.extend([Pressure::from_kpa(500.0).unwrap(), Pressure::ZERO]);
//! let too_much = Frame::Command(Command { seq: 1, body: CommandBody::Actuate(Actuate {
//!     brakes: ChannelMask::from_bits(1), pressures }) });
//! let mut replies = Vec::new();
//! fw.handle(&too_much, 0, &mut board, &mut |f| replies.push(f));
//! assert_eq!(board.p, [0, 0]); // refused whole
//! assert!(matches!(&replies[..], [Frame::Ack(a)] if a.result == AckResult::OutOfRange));
//! ```

#![no_std]

pub mod adc;
pub mod as5600;
mod device;
pub mod hal;
pub mod outputs;
mod state;

pub use crate::state::{
    Config, DEFAULT_SAMPLE_RATE_HZ, DEFAULT_WATCHDOG_MS, Firmware, WatchdogTrip,
};
pub use device::{Device, MAX_BURST, MAX_RX_PER_TICK};
pub use hal::{
    AngleSensor, AngleSensors, Brakes, Clock, Fault, ForceSensor, ForceSensors, Hardware,
    NoSensors, Parts, PressureSensors, Transport, Valves,
};
