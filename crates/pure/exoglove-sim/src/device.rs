//! The simulated glove's firmware: answers the handshake, obeys commands,
//! streams samples at its rate, and runs the watchdog. Pure: the caller
//! passes device time and carries the frames to and from the line.

use crate::force::{GloveForce, SimForceParams};
use crate::hand::VirtualHand;
use core::num::NonZeroU16;
use exoglove_glove::GloveDescription;
use exoglove_protocol::{
    Ack, AckResult, ArrayString, ArrayVec, ChannelCounts, ChannelMask, Command, CommandBody,
    CommandKind, DeviceInfo, FirmwareVersion, Frame, Pressure, Sample, StatusFlags,
};

/// Firmware version the simulator reports.
pub const SIM_FIRMWARE: FirmwareVersion = FirmwareVersion {
    major: 1,
    minor: 0,
    patch: 0,
};

/// Highest sample rate the simulator accepts, Hz.
pub const SIM_MAX_RATE_HZ: u32 = 20_000;

/// Default watchdog timeout, milliseconds.
pub const DEFAULT_WATCHDOG_MS: u16 = 50;

/// Time constant of the muscles' pressure response, microseconds.
pub const PRESSURE_TAU_US: f64 = 30_000.0;

/// A record of a watchdog trip, for tests and the sim's log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WatchdogTrip {
    /// Device time of the last valid host frame.
    pub last_host_frame_us: u64,
    /// Device time the outputs were vented.
    pub vented_at_us: u64,
}

/// The simulated glove's firmware state.
#[derive(Debug, Clone)]
pub struct SimDevice {
    hand: VirtualHand,
    device_id: u64,
    channels: ChannelCounts,
    max_pressure: Pressure,
    rate_hz: u32,
    streaming: bool,
    seq: u32,
    next_sample_us: u64,
    last_host_frame_us: u64,
    watchdog_ms: NonZeroU16,
    status: StatusFlags,
    brakes: ChannelMask,
    setpoints_kpa: Vec<f64>,
    pressures_kpa: Vec<f64>,
    last_poll_us: u64,
    last_ack_seq: u32,
    trips: Vec<WatchdogTrip>,
    counts: Vec<u32>,
    force: GloveForce,
}

impl SimDevice {
    /// A simulated glove for `desc` around `hand`, announcing `device_id`.
    pub fn new(hand: VirtualHand, desc: &GloveDescription, device_id: u64) -> SimDevice {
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
        // Force-sensor noise seeded from the caller's device id.
        let force = GloveForce::new(
            desc,
            &hand,
            SimForceParams::default(),
            device_id ^ 0xF0_4CE5,
        );
        SimDevice {
            hand,
            device_id,
            channels,
            max_pressure: Pressure::from_kpa(max_kpa).unwrap_or(Pressure::ZERO),
            rate_hz: 1000,
            streaming: false,
            seq: 0,
            next_sample_us: 0,
            last_host_frame_us: 0,
            watchdog_ms: NonZeroU16::new(DEFAULT_WATCHDOG_MS).unwrap_or(NonZeroU16::MIN),
            status: StatusFlags::VENTED,
            brakes: ChannelMask::EMPTY,
            setpoints_kpa: vec![0.0; muscles],
            pressures_kpa: vec![0.0; muscles],
            last_poll_us: 0,
            last_ack_seq: 0,
            trips: Vec::new(),
            counts: Vec::new(),
            force,
        }
    }

    /// The simulated hand (to place fingers, read the hidden truth).
    pub fn hand(&self) -> &VirtualHand {
        &self.hand
    }

    /// The simulated hand, mutable.
    pub fn hand_mut(&mut self) -> &mut VirtualHand {
        &mut self.hand
    }

    /// The glove's force path: brakes, muscles, force sensors.
    pub fn force(&self) -> &GloveForce {
        &self.force
    }

    /// The glove's force path, mutable (to change its parameters).
    pub fn force_mut(&mut self) -> &mut GloveForce {
        &mut self.force
    }

    /// The configured sample rate, Hz.
    pub fn rate_hz(&self) -> u32 {
        self.rate_hz
    }

    /// Watchdog trips so far.
    pub fn watchdog_trips(&self) -> &[WatchdogTrip] {
        &self.trips
    }

    /// Current muscle pressures, kPa.
    pub fn pressures_kpa(&self) -> &[f64] {
        &self.pressures_kpa
    }

    /// Current pressure set-points (what the valves aim at), kPa.
    pub fn setpoints_kpa(&self) -> &[f64] {
        &self.setpoints_kpa
    }

    /// Brake chambers engaged now.
    pub fn brakes(&self) -> ChannelMask {
        self.brakes
    }

    /// Current status flags.
    pub fn status(&self) -> StatusFlags {
        self.status
    }

    /// Whether the glove is streaming.
    pub fn streaming(&self) -> bool {
        self.streaming
    }

    fn info(&self, ack_seq: u32) -> DeviceInfo {
        let mut model = ArrayString::new();
        let _ = model.try_push_str("exoglove-sim");
        DeviceInfo {
            ack_seq,
            device_id: self.device_id,
            firmware: SIM_FIRMWARE,
            protocol_version: exoglove_protocol::PROTOCOL_VERSION,
            channels: self.channels,
            max_sample_rate_hz: SIM_MAX_RATE_HZ,
            sample_rate_hz: self.rate_hz,
            watchdog_timeout_ms: self.watchdog_ms,
            max_pressure: self.max_pressure,
            model,
        }
    }

    fn ack(seq: u32, body: &CommandBody, result: AckResult) -> Frame {
        Frame::Ack(Ack {
            seq,
            command: CommandKind::from(body),
            result,
        })
    }

    fn vent(&mut self) {
        self.setpoints_kpa.iter_mut().for_each(|p| *p = 0.0);
        self.brakes = ChannelMask::EMPTY;
        self.status |= StatusFlags::VENTED;
    }

    /// Handles one frame from the host at device time `now_us`; replies go to `out`.
    pub fn handle(&mut self, frame: &Frame, now_us: u64, out: &mut Vec<Frame>) {
        let Frame::Command(Command { seq, body }) = frame else {
            // Glove-to-host frames arriving at the glove: ignore.
            return;
        };
        self.last_host_frame_us = now_us;
        self.last_ack_seq = *seq;
        let result = match body {
            CommandBody::Identify => {
                out.push(Frame::DeviceInfo(self.info(*seq)));
                return;
            }
            CommandBody::Heartbeat => AckResult::Accepted,
            CommandBody::Stop => {
                // Latches: no Actuate is obeyed until an explicit Rearm, so a
                // host that keeps commanding cannot undo a Stop it did not send.
                self.vent();
                self.status |= StatusFlags::STOP_LATCHED;
                AckResult::Accepted
            }
            CommandBody::Rearm => {
                // Outputs stay vented until the next Actuate.
                self.status -= StatusFlags::STOP_LATCHED;
                AckResult::Accepted
            }
            CommandBody::SetWatchdog { timeout_ms } => {
                self.watchdog_ms = *timeout_ms;
                AckResult::Accepted
            }
            CommandBody::SetSampleRate { rate_hz } => {
                if rate_hz.get() > SIM_MAX_RATE_HZ {
                    AckResult::OutOfRange
                } else {
                    self.rate_hz = rate_hz.get();
                    self.next_sample_us = now_us;
                    AckResult::Accepted
                }
            }
            CommandBody::StartStreaming => {
                if !self.streaming {
                    self.streaming = true;
                    self.next_sample_us = now_us;
                }
                AckResult::Accepted
            }
            CommandBody::StopStreaming => {
                self.streaming = false;
                AckResult::Accepted
            }
            CommandBody::Actuate(a) => {
                if self.status.contains(StatusFlags::STOP_LATCHED) {
                    AckResult::Refused
                } else if a.pressures.len() > self.setpoints_kpa.len() {
                    AckResult::ChannelCount
                } else if a.pressures.iter().any(|p| *p > self.max_pressure) {
                    self.status |= StatusFlags::OVERPRESSURE;
                    AckResult::OutOfRange
                } else {
                    for (s, p) in self.setpoints_kpa.iter_mut().zip(&a.pressures) {
                        *s = p.kpa();
                    }
                    self.brakes = a.brakes;
                    self.status -= StatusFlags::VENTED | StatusFlags::WATCHDOG_TRIPPED;
                    AckResult::Accepted
                }
            }
        };
        if result == AckResult::Accepted {
            self.status -= StatusFlags::COMMAND_REJECTED;
        } else {
            self.status |= StatusFlags::COMMAND_REJECTED;
        }
        out.push(Self::ack(*seq, body, result));
    }

    fn outputs_active(&self) -> bool {
        !self.brakes.is_empty() || self.setpoints_kpa.iter().any(|p| *p > 0.0)
    }

    /// Advances the device to `now_us`: runs the watchdog and the pressure
    /// dynamics, and emits every sample due since the last poll into `out`.
    /// At most `max_burst` samples are emitted; later ones are skipped and
    /// flagged `OVERRUN` (so a stalled caller shows up as a gap, as on a real glove).
    pub fn poll(&mut self, now_us: u64, out: &mut Vec<Frame>, max_burst: usize) {
        // Watchdog.
        let timeout_us = u64::from(self.watchdog_ms.get()) * 1000;
        if self.outputs_active() && now_us.saturating_sub(self.last_host_frame_us) > timeout_us {
            self.vent();
            self.status |= StatusFlags::WATCHDOG_TRIPPED;
            self.trips.push(WatchdogTrip {
                last_host_frame_us: self.last_host_frame_us,
                vented_at_us: now_us,
            });
        }
        // Pressure: first-order lag towards the set-point.
        let dt = now_us.saturating_sub(self.last_poll_us) as f64;
        let k = 1.0 - (-dt / PRESSURE_TAU_US).exp();
        for (p, s) in self.pressures_kpa.iter_mut().zip(&self.setpoints_kpa) {
            *p += (s - *p) * k;
        }
        self.last_poll_us = now_us;
        if !self.streaming || self.rate_hz == 0 {
            return;
        }
        let period_us = 1_000_000 / u64::from(self.rate_hz);
        let mut emitted = 0;
        while self.next_sample_us <= now_us {
            if emitted == max_burst {
                // Skip what cannot be sent; the gap shows in the sequence numbers.
                let behind = (now_us - self.next_sample_us) / period_us.max(1) + 1;
                self.seq = self
                    .seq
                    .wrapping_add(u32::try_from(behind).unwrap_or(u32::MAX));
                self.next_sample_us += behind * period_us.max(1);
                self.status |= StatusFlags::OVERRUN;
                break;
            }
            let t = self.next_sample_us;
            out.push(Frame::Sample(self.sample_at(t)));
            self.seq = self.seq.wrapping_add(1);
            self.next_sample_us += period_us.max(1);
            emitted += 1;
        }
    }

    /// Device time of the next sample due.
    pub fn next_sample_us(&self) -> u64 {
        self.next_sample_us
    }

    fn sample_at(&mut self, t_us: u64) -> Sample {
        self.hand.sample_counts(t_us, &mut self.counts);
        self.force.sync_brakes(self.brakes, &self.hand, t_us);
        self.force.apply_stops(&self.hand, t_us, &mut self.counts);
        let mut angle_counts = ArrayVec::new();
        for c in &self.counts {
            let _ = angle_counts.try_push(u16::try_from(*c).unwrap_or(u16::MAX));
        }
        let mut force_counts = ArrayVec::new();
        self.force.force_counts(
            &self.pressures_kpa,
            self.brakes,
            self.channels.force(),
            &mut force_counts,
        );
        let mut pressures = ArrayVec::new();
        for p in &self.pressures_kpa {
            let _ = pressures.try_push(Pressure::from_kpa(*p).unwrap_or(Pressure::ZERO));
        }
        let mut status = self.status;
        status.set(StatusFlags::STREAMING, self.streaming);
        Sample {
            seq: self.seq,
            device_time_us: t_us,
            ack_seq: self.last_ack_seq,
            status,
            brakes: self.brakes,
            angle_faults: ChannelMask::EMPTY,
            angle_counts,
            force_counts,
            pressures,
        }
    }
}
