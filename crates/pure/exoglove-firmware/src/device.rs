//! The whole glove on a byte line: the [`Firmware`] core, a [`Decoder`],
//! the board's [`Hardware`], [`Clock`] and [`Transport`]. A board's main
//! loop calls [`Device::tick`] at 1 kHz or faster.

use exoglove_protocol::{Decoder, DecoderStats, Frame, MAX_ENCODED_LEN, encode_to_slice};

use crate::hal::{Clock, Hardware, Transport};
use crate::state::{Config, Firmware};

/// Most received bytes handled in one tick (the rest wait in the
/// transport's buffer): bounds a tick's work whatever the line does.
pub const MAX_RX_PER_TICK: usize = 1024;

/// Most samples sent in one tick when the loop wakes late.
pub const MAX_BURST: usize = 16;

/// A glove: firmware core plus board.
#[derive(Debug)]
pub struct Device<H, C, T> {
    firmware: Firmware,
    decoder: Decoder,
    hw: H,
    clock: C,
    line: T,
    tx_dropped: u32,
}

/// Encodes `frame` into a fixed buffer and writes it; counts short writes.
fn send(line: &mut impl Transport, frame: &Frame, dropped: &mut u32) {
    let mut buf = [0u8; MAX_ENCODED_LEN];
    // A MAX_ENCODED_LEN buffer always holds a frame.
    let Ok(n) = encode_to_slice(frame, &mut buf) else {
        return;
    };
    if line.write(&buf[..n]) < n {
        *dropped = dropped.saturating_add(1);
    }
}

impl<H: Hardware, C: Clock, T: Transport> Device<H, C, T> {
    /// Boots the glove `config` on `hw` (every output vented at once).
    pub fn new(config: Config, mut hw: H, clock: C, line: T) -> Device<H, C, T> {
        let firmware = Firmware::boot(config, &mut hw);
        Device {
            firmware,
            decoder: Decoder::new(),
            hw,
            clock,
            line,
            tx_dropped: 0,
        }
    }

    /// One pass of the main loop: handles the bytes received (at most
    /// [`MAX_RX_PER_TICK`]), then runs the watchdog and sends the samples due.
    pub fn tick(&mut self) {
        let now = self.clock.now_us();
        let Device {
            firmware,
            decoder,
            hw,
            line,
            tx_dropped,
            ..
        } = self;
        let mut buf = [0u8; 64];
        let mut taken = 0;
        while taken < MAX_RX_PER_TICK {
            let n = line.read(&mut buf).min(buf.len());
            if n == 0 {
                break;
            }
            taken += n;
            for frame in decoder.push(&buf[..n]).flatten() {
                firmware.handle(&frame, now, hw, &mut |f| send(line, &f, tx_dropped));
            }
        }
        firmware.poll(now, hw, &mut |f| send(line, &f, tx_dropped), MAX_BURST);
    }

    /// The firmware core.
    pub fn firmware(&self) -> &Firmware {
        &self.firmware
    }

    /// The board's parts.
    pub fn hardware(&self) -> &H {
        &self.hw
    }

    /// The board's parts, mutable.
    pub fn hardware_mut(&mut self) -> &mut H {
        &mut self.hw
    }

    /// The clock, mutable (a test's clock is advanced through it).
    pub fn clock_mut(&mut self) -> &mut C {
        &mut self.clock
    }

    /// The line, mutable (a test feeds and drains it).
    pub fn line_mut(&mut self) -> &mut T {
        &mut self.line
    }

    /// The receive decoder's counters (bytes, frames, corrupt, rejected).
    pub fn rx_stats(&self) -> &DecoderStats {
        self.decoder.stats()
    }

    /// Frames the line could not take whole.
    pub fn tx_dropped(&self) -> u32 {
        self.tx_dropped
    }
}
