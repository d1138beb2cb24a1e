//! A recording test board: valves and brakes that remember every command
//! with the device time, sensors with fixed readings, a settable clock and a
//! byte line the test feeds and drains.
#![allow(dead_code)]

use std::cell::Cell;
use std::collections::VecDeque;
use std::rc::Rc;

use exoglove_firmware::{
    AngleSensors, Brakes, Clock, Config, Fault, ForceSensors, PressureSensors, Transport, Valves,
};
use exoglove_protocol::{
    ArrayString, ChannelCounts, ChannelMask, Command, CommandBody, Decoder, FirmwareVersion, Frame,
    Pressure, encode,
};

/// The test glove: 3 angle, 4 muscles, 4 brakes, 2 force, 4 pressure channels, 300 kPa.
pub fn config() -> Config {
    Config {
        device_id: 0xF1_4A7E,
        firmware: FirmwareVersion {
            major: 0,
            minor: 1,
            patch: 0,
        },
        model: ArrayString::from("test-board").unwrap(),
        channels: ChannelCounts::new(3, 4, 4, 2, 4).unwrap(),
        max_sample_rate_hz: 2000,
        max_pressure: Pressure::from_kpa(300.0).unwrap(),
        overpressure_margin: Pressure::from_kpa(30.0).unwrap(),
    }
}

/// Device time shared between the test and the board.
pub type Now = Rc<Cell<u64>>;

/// One output command the board received.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Out {
    Valve { t_us: u64, ch: usize, p: Pressure },
    Brakes { t_us: u64, mask: ChannelMask },
}

#[derive(Debug)]
pub struct Board {
    pub now: Now,
    pub log: Vec<Out>,
    pub valves: [Pressure; 4],
    pub brakes: ChannelMask,
    /// Make every output fail from now on.
    pub outputs_fail: bool,
    /// What the pressure sensors read (None: follow the set-points).
    pub measured: Option<Pressure>,
    pub angle_fault: Option<usize>,
}

impl Board {
    pub fn new(now: Now) -> Board {
        Board {
            now,
            log: Vec::new(),
            valves: [Pressure::from_deci_kpa(777); 4],
            brakes: ChannelMask::from_bits(0b1111),
            outputs_fail: false,
            measured: None,
            angle_fault: None,
        }
    }

    pub fn vented(&self) -> bool {
        self.valves.iter().all(|p| *p == Pressure::ZERO) && self.brakes.is_empty()
    }
}

impl Valves for Board {
    fn set_pressure(&mut self, ch: usize, p: Pressure) -> Result<(), Fault> {
        self.log.push(Out::Valve {
            t_us: self.now.get(),
            ch,
            p,
        });
        if self.outputs_fail {
            return Err(Fault);
        }
        *self.valves.get_mut(ch).ok_or(Fault)? = p;
        Ok(())
    }
}

impl Brakes for Board {
    fn set_brakes(&mut self, mask: ChannelMask) -> Result<(), Fault> {
        self.log.push(Out::Brakes {
            t_us: self.now.get(),
            mask,
        });
        if self.outputs_fail {
            return Err(Fault);
        }
        self.brakes = mask;
        Ok(())
    }
}

impl AngleSensors for Board {
    fn read_angle(&mut self, ch: usize) -> Result<u16, Fault> {
        if self.angle_fault == Some(ch) {
            return Err(Fault);
        }
        Ok(1000 + u16::try_from(ch).unwrap())
    }
}

impl ForceSensors for Board {
    fn read_force(&mut self, ch: usize) -> Result<i32, Fault> {
        Ok(-5 - i32::try_from(ch).unwrap())
    }
}

impl PressureSensors for Board {
    fn read_pressure(&mut self, ch: usize) -> Result<Pressure, Fault> {
        Ok(self.measured.unwrap_or(self.valves[ch]))
    }
}

pub struct TestClock(pub Now);

impl Clock for TestClock {
    fn now_us(&mut self) -> u64 {
        self.0.get()
    }
}

/// A byte line: the test pushes host bytes into `rx`, reads the glove's from `tx`.
#[derive(Debug, Default)]
pub struct Line {
    pub rx: VecDeque<u8>,
    pub tx: Vec<u8>,
    /// Bytes handed to the firmware per read (chunking).
    pub chunk: usize,
}

impl Transport for Line {
    fn read(&mut self, buf: &mut [u8]) -> usize {
        let n = buf.len().min(self.rx.len()).min(self.chunk.max(1));
        for b in buf.iter_mut().take(n) {
            *b = self.rx.pop_front().unwrap();
        }
        n
    }
    fn write(&mut self, bytes: &[u8]) -> usize {
        self.tx.extend_from_slice(bytes);
        bytes.len()
    }
}

impl Line {
    pub fn send(&mut self, frame: &Frame) {
        let mut v = Vec::new();
        encode(frame, &mut v);
        self.rx.extend(v);
    }

    /// Decodes and drains what the glove sent.
    pub fn take(&mut self, dec: &mut Decoder) -> Vec<Frame> {
        let bytes = std::mem::take(&mut self.tx);
        dec.push(&bytes).flatten().collect()
    }
}

pub fn cmd(seq: u32, body: CommandBody) -> Frame {
    Frame::Command(Command { seq, body })
}
