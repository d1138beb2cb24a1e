//! Arbitrary bytes into the glove firmware (`exoglove-firmware`'s `Device`
//! on a recording board): the control path that moves the muscles.
//!
//! The first byte picks the chunk size, the second the device-time step per
//! tick; the rest is the line, twice: as it is (garbage, split frames) and,
//! cut into pieces at every `0xFF`, each piece as an intact command frame
//! with the correct CRC-32C (so the fuzzer reaches the command handling).
//! Asserts: no panic, no valve ever commanded above the glove's limit, no
//! brake bit beyond its brakes, outputs all vented after a Stop, and every
//! byte the glove sends decodes.
#![no_main]

use exoglove_firmware::{
    AngleSensors, Brakes, Clock, Config, Device, Fault, ForceSensors, PressureSensors, Transport,
    Valves,
};
use exoglove_protocol::{
    ArrayString, ChannelCounts, ChannelMask, Decoder, FirmwareVersion, Pressure,
    PROTOCOL_VERSION, crc32c,
};
use libfuzzer_sys::fuzz_target;

const MUSCLES: usize = 4;
const BRAKES: usize = 3;

fn max() -> Pressure {
    Pressure::from_kpa(250.0).unwrap()
}

struct Board {
    valves: [Pressure; MUSCLES],
    brakes: ChannelMask,
}

impl Valves for Board {
    fn set_pressure(&mut self, ch: usize, p: Pressure) -> Result<(), Fault> {
        assert!(p <= max(), "valve {ch} commanded {} kPa", p.kpa());
        *self.valves.get_mut(ch).expect("no such valve") = p;
        Ok(())
    }
}

impl Brakes for Board {
    fn set_brakes(&mut self, m: ChannelMask) -> Result<(), Fault> {
        assert_eq!(m.bits() >> BRAKES, 0, "brake bits {:#x}", m.bits());
        self.brakes = m;
        Ok(())
    }
}

impl AngleSensors for Board {
    fn read_angle(&mut self, ch: usize) -> Result<u16, Fault> {
        if ch == 1 { Err(Fault) } else { Ok(2048) }
    }
}

impl ForceSensors for Board {
    fn read_force(&mut self, _ch: usize) -> Result<i32, Fault> {
        Ok(-1)
    }
}

impl PressureSensors for Board {
    fn read_pressure(&mut self, ch: usize) -> Result<Pressure, Fault> {
        Ok(self.valves[ch])
    }
}

struct Time(u64);

impl Clock for Time {
    fn now_us(&mut self) -> u64 {
        self.0
    }
}

#[derive(Default)]
struct Line {
    rx: Vec<u8>,
    at: usize,
    chunk: usize,
    tx: Vec<u8>,
}

impl Transport for Line {
    fn read(&mut self, buf: &mut [u8]) -> usize {
        let n = buf.len().min(self.chunk).min(self.rx.len() - self.at);
        buf[..n].copy_from_slice(&self.rx[self.at..self.at + n]);
        self.at += n;
        n
    }
    fn write(&mut self, bytes: &[u8]) -> usize {
        self.tx.extend_from_slice(bytes);
        bytes.len()
    }
}

fn config() -> Config {
    Config {
        device_id: 1,
        firmware: FirmwareVersion::default(),
        model: ArrayString::from("fuzz").unwrap(),
        channels: ChannelCounts::new(2, MUSCLES, BRAKES, 1, MUSCLES).unwrap(),
        max_sample_rate_hz: 5000,
        max_pressure: max(),
        overpressure_margin: Pressure::from_kpa(25.0).unwrap(),
    }
}

fn run(line: Vec<u8>, chunk: usize, step_us: u64) {
    let board = Board {
        valves: [Pressure::MAX; MUSCLES],
        brakes: ChannelMask::from_bits(u32::MAX),
    };
    let rx_len = line.len();
    let l = Line {
        rx: line,
        chunk,
        ..Line::default()
    };
    let mut dev = Device::new(config(), board, Time(0), l);
    let mut host = Decoder::new();
    let mut t = 0;
    // Enough ticks to drain the line and let the watchdog fire.
    let ticks = rx_len / chunk.max(1) + 200;
    for _ in 0..ticks {
        t += step_us;
        dev.clock_mut().0 = t;
        dev.tick();
        let sent = std::mem::take(&mut dev.line_mut().tx);
        for f in host.push(&sent) {
            assert!(f.is_ok(), "the glove sent a bad frame: {f:?}");
        }
        let fw = dev.firmware();
        if fw.status().contains(exoglove_protocol::StatusFlags::STOP_LATCHED) {
            let hw = dev.hardware();
            assert!(hw.valves.iter().all(|p| *p == Pressure::ZERO) && hw.brakes.is_empty());
        }
    }
    assert!(dev.firmware().setpoints().iter().all(|p| *p <= max()));
}

fuzz_target!(|data: &[u8]| {
    let [a, b, rest @ ..] = data else {
        return;
    };
    let chunk = usize::from(*a % 96) + 1;
    let step_us = u64::from(*b) * 40;
    // 1. The bytes as they arrive.
    run(rest.to_vec(), chunk, step_us);
    // 2. Pieces as intact command frames.
    let mut line = Vec::new();
    for piece in rest.split(|&x| x == 0xFF) {
        let mut raw = vec![PROTOCOL_VERSION];
        raw.extend_from_slice(piece);
        raw.extend(crc32c(&raw).to_le_bytes());
        let mut enc = vec![0u8; cobs::max_encoding_length(raw.len())];
        let n = cobs::encode(&raw, &mut enc);
        line.push(0);
        line.extend_from_slice(&enc[..n]);
        line.push(0);
    }
    run(line, chunk, step_us);
});
