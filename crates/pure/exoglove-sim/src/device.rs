//! The simulated glove: the real firmware core (`exoglove-firmware`) on
//! simulated hardware ([`SimHardware`]). It answers the handshake, obeys
//! commands, streams samples at its rate and runs the watchdog exactly as a
//! glove flashed with that core does. Pure: the caller passes device time
//! and carries the frames to and from the line.

use crate::force::{GloveForce, SimForceParams};
use crate::hardware::SimHardware;
use crate::virtual_hand::VirtualHand;
use exoglove_firmware::{Config, Firmware};
use exoglove_glove::GloveDescription;
use exoglove_protocol::{ArrayString, ChannelCounts, ChannelMask, FirmwareVersion, Frame};
use exoglove_protocol::{Pressure, StatusFlags};

pub use crate::hardware::PRESSURE_TAU_US;
pub use exoglove_firmware::{DEFAULT_WATCHDOG_MS, WatchdogTrip};

/// Firmware version the simulator reports.
pub const SIM_FIRMWARE: FirmwareVersion = FirmwareVersion {
    major: 1,
    minor: 0,
    patch: 0,
};

/// Highest sample rate the simulator accepts, Hz.
pub const SIM_MAX_RATE_HZ: u32 = 20_000;

/// Most samples [`SimDevice::catch_up`] emits before a command
/// (later ones are skipped and flagged `OVERRUN`, as in [`SimDevice::poll`]).
pub const MAX_CATCH_UP: usize = 256;

/// The simulated glove: firmware core plus simulated hardware.
#[derive(Debug, Clone)]
pub struct SimDevice {
    firmware: Firmware,
    hw: SimHardware,
    trips: Vec<WatchdogTrip>,
}

/// The firmware configuration of the simulated glove for `desc`.
pub fn sim_config(desc: &GloveDescription, device_id: u64) -> Config {
    let muscles = desc.muscle_channels();
    let channels = ChannelCounts::new(
        desc.angle_channels(),
        muscles,
        muscles,
        desc.force_channels(),
        muscles,
    )
    .unwrap_or_default();
    let max_kpa = desc
        .joints
        .iter()
        .map(|j| j.muscle.max_pressure_kpa)
        .fold(0.0, f64::max);
    let max_pressure = Pressure::from_kpa(max_kpa).unwrap_or(Pressure::ZERO);
    let mut model = ArrayString::new();
    let _ = model.try_push_str("exoglove-sim");
    Config {
        device_id,
        firmware: SIM_FIRMWARE,
        model,
        channels,
        max_sample_rate_hz: SIM_MAX_RATE_HZ,
        max_pressure,
        overpressure_margin: Pressure::from_deci_kpa(max_pressure.deci_kpa() / 10),
    }
}

impl SimDevice {
    /// A simulated glove for `desc` around `hand`, announcing `device_id`.
    pub fn new(hand: VirtualHand, desc: &GloveDescription, device_id: u64) -> SimDevice {
        let config = sim_config(desc, device_id);
        // Force-sensor noise seeded from the caller's device id.
        let force = GloveForce::new(
            desc,
            &hand,
            SimForceParams::default(),
            device_id ^ 0xF0_4CE5,
        );
        let channels = config.channels;
        let mut hw = SimHardware::new(hand, force, channels.muscle(), channels.force());
        let firmware = Firmware::boot(config, &mut hw);
        SimDevice {
            firmware,
            hw,
            trips: Vec::new(),
        }
    }

    /// The firmware core.
    pub fn firmware(&self) -> &Firmware {
        &self.firmware
    }

    /// The simulated hardware.
    pub fn hardware(&self) -> &SimHardware {
        &self.hw
    }

    /// The simulated hand (to place fingers, read the hidden truth).
    pub fn hand(&self) -> &VirtualHand {
        &self.hw.hand
    }

    /// The simulated hand, mutable.
    pub fn hand_mut(&mut self) -> &mut VirtualHand {
        &mut self.hw.hand
    }

    /// The glove's force path: brakes, muscles, force sensors.
    pub fn force(&self) -> &GloveForce {
        &self.hw.force
    }

    /// The glove's force path, mutable (to change its parameters).
    pub fn force_mut(&mut self) -> &mut GloveForce {
        &mut self.hw.force
    }

    /// The configured sample rate, Hz.
    pub fn rate_hz(&self) -> u32 {
        self.firmware.rate_hz()
    }

    /// Watchdog trips so far.
    pub fn watchdog_trips(&self) -> &[WatchdogTrip] {
        &self.trips
    }

    /// Current muscle pressures, kPa.
    pub fn pressures_kpa(&self) -> &[f64] {
        self.hw.pressures_kpa()
    }

    /// Current pressure set-points (what the valves aim at), kPa.
    pub fn setpoints_kpa(&self) -> &[f64] {
        self.hw.setpoints_kpa()
    }

    /// Brake chambers engaged now.
    pub fn brakes(&self) -> ChannelMask {
        self.firmware.brakes()
    }

    /// Current status flags.
    pub fn status(&self) -> StatusFlags {
        self.firmware.status()
    }

    /// Whether the glove is streaming.
    pub fn streaming(&self) -> bool {
        self.firmware.streaming()
    }

    /// Emits the samples due before `now_us` that have not been polled yet
    /// (at most [`MAX_CATCH_UP`]; later ones are skipped and flagged
    /// `OVERRUN`), read at their own device times. Call it before
    /// [`SimDevice::handle`] for commands received at `now_us`, so that a
    /// command never changes a sample of an earlier device time: the stream
    /// then depends on when commands arrive in device time, not on how late
    /// the caller polls. (The watchdog runs only in [`SimDevice::poll`].)
    pub fn catch_up(&mut self, now_us: u64, out: &mut Vec<Frame>) {
        if now_us == 0 {
            return;
        }
        self.firmware
            .stream(now_us - 1, &mut self.hw, &mut |f| out.push(f), MAX_CATCH_UP);
        self.hw.step_pressures(now_us - 1);
    }

    /// Handles one frame from the host at device time `now_us`; replies go to
    /// `out`. A frame that starts a stream starts the hand's clock at
    /// `now_us` ([`VirtualHand::start_clock`]): the stream's first sample reads
    /// the hand at its time 0, whenever the host started it.
    pub fn handle(&mut self, frame: &Frame, now_us: u64, out: &mut Vec<Frame>) {
        let streaming = self.firmware.streaming();
        self.firmware
            .handle(frame, now_us, &mut self.hw, &mut |f| out.push(f));
        if !streaming && self.firmware.streaming() {
            self.hw.hand.start_clock(now_us);
        }
    }

    /// Advances the device to `now_us`: runs the watchdog and the pressure
    /// dynamics, and emits every sample due since the last poll into `out`.
    /// At most `max_burst` samples are emitted; later ones are skipped and
    /// flagged `OVERRUN` (so a stalled caller shows up as a gap, as on a real glove).
    pub fn poll(&mut self, now_us: u64, out: &mut Vec<Frame>, max_burst: usize) {
        if self.firmware.watchdog(now_us, &mut self.hw)
            && let Some(trip) = self.firmware.last_trip()
        {
            self.trips.push(trip);
        }
        // Each sample steps the pressures to its own time; then on to now.
        self.firmware
            .stream(now_us, &mut self.hw, &mut |f| out.push(f), max_burst);
        self.hw.step_pressures(now_us);
    }

    /// Device time of the next sample due.
    pub fn next_sample_us(&self) -> u64 {
        self.firmware.next_sample_us()
    }
}
