//! The device state machine of `docs/protocol.md`: frames in, frames out,
//! outputs driven through the [`Hardware`] traits, time an argument.

use core::num::NonZeroU16;

use exoglove_protocol::{
    Ack, AckResult, Actuate, ArrayString, ArrayVec, ChannelCounts, ChannelMask, Command,
    CommandBody, CommandKind, DeviceInfo, FirmwareVersion, Frame, MAX_MODEL_LEN,
    MAX_MUSCLE_CHANNELS, PROTOCOL_VERSION, Pressure, Sample, StatusFlags,
};

use crate::hal::{Brakes, Fault, Hardware, Valves};

/// Watchdog timeout after power-up, milliseconds (`docs/protocol.md` section 6).
pub const DEFAULT_WATCHDOG_MS: u16 = 50;
/// Sample rate after power-up, Hz.
pub const DEFAULT_SAMPLE_RATE_HZ: u32 = 1000;

/// What a glove is: announced in its `DeviceInfo` and enforced on every command.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Config {
    /// Unique id (serial number); calibration profiles are bound to it.
    pub device_id: u64,
    /// Firmware version announced.
    pub firmware: FirmwareVersion,
    /// Model name announced.
    pub model: ArrayString<MAX_MODEL_LEN>,
    /// Channel counts of every kind.
    pub channels: ChannelCounts,
    /// The fastest sample rate accepted, Hz (at least 1).
    pub max_sample_rate_hz: u32,
    /// The highest pressure set-point accepted: no frame makes a valve aim higher.
    pub max_pressure: Pressure,
    /// How far a *measured* pressure may exceed `max_pressure` before the
    /// glove treats it as a fault (a stuck valve) and vents everything.
    pub overpressure_margin: Pressure,
}

/// A record of a watchdog trip.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WatchdogTrip {
    /// Device time of the last valid host frame.
    pub last_host_frame_us: u64,
    /// Device time the outputs were vented.
    pub vented_at_us: u64,
}

/// The firmware core's state. See the crate docs for the safety rules.
#[derive(Debug, Clone)]
pub struct Firmware {
    config: Config,
    rate_hz: u32,
    streaming: bool,
    seq: u32,
    next_sample_us: u64,
    last_host_frame_us: u64,
    watchdog_ms: NonZeroU16,
    status: StatusFlags,
    brakes: ChannelMask,
    setpoints: [Pressure; MAX_MUSCLE_CHANNELS],
    last_ack_seq: u32,
    trips: u32,
    last_trip: Option<WatchdogTrip>,
    output_faults: u32,
}

impl Firmware {
    /// Powers up: drives every valve to vent and every brake to release
    /// (so nothing is left as the reset state of the pins had it), and
    /// stays vented until the host's first accepted `Actuate`. An output
    /// that fails already here latches the glove off (see [`Firmware::output_faults`]).
    pub fn boot(config: Config, hw: &mut (impl Valves + Brakes)) -> Firmware {
        let rate_hz = DEFAULT_SAMPLE_RATE_HZ.min(config.max_sample_rate_hz.max(1));
        let mut fw = Firmware {
            config,
            rate_hz,
            streaming: false,
            seq: 0,
            next_sample_us: 0,
            last_host_frame_us: 0,
            watchdog_ms: NonZeroU16::new(DEFAULT_WATCHDOG_MS).unwrap_or(NonZeroU16::MIN),
            status: StatusFlags::VENTED,
            brakes: ChannelMask::EMPTY,
            setpoints: [Pressure::ZERO; MAX_MUSCLE_CHANNELS],
            last_ack_seq: 0,
            trips: 0,
            last_trip: None,
            output_faults: 0,
        };
        fw.vent(hw);
        fw
    }

    /// What the glove is.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The configured sample rate, Hz.
    pub fn rate_hz(&self) -> u32 {
        self.rate_hz
    }

    /// Whether the glove is streaming.
    pub fn streaming(&self) -> bool {
        self.streaming
    }

    /// Device time of the next sample due.
    pub fn next_sample_us(&self) -> u64 {
        self.next_sample_us
    }

    /// The watchdog timeout now configured.
    pub fn watchdog_timeout_ms(&self) -> NonZeroU16 {
        self.watchdog_ms
    }

    /// Current status flags.
    pub fn status(&self) -> StatusFlags {
        self.status
    }

    /// Brake chambers engaged now.
    pub fn brakes(&self) -> ChannelMask {
        self.brakes
    }

    /// The valves' set-points now, one per muscle channel.
    pub fn setpoints(&self) -> &[Pressure] {
        &self.setpoints[..self.muscles()]
    }

    /// Watchdog trips since power-up.
    pub fn watchdog_trips(&self) -> u32 {
        self.trips
    }

    /// The latest watchdog trip.
    pub fn last_trip(&self) -> Option<WatchdogTrip> {
        self.last_trip
    }

    /// Output failures since power-up (each vented and latched the glove).
    pub fn output_faults(&self) -> u32 {
        self.output_faults
    }

    fn muscles(&self) -> usize {
        self.config.channels.muscle().min(MAX_MUSCLE_CHANNELS)
    }

    fn info(&self, ack_seq: u32) -> DeviceInfo {
        DeviceInfo {
            ack_seq,
            device_id: self.config.device_id,
            firmware: self.config.firmware,
            protocol_version: PROTOCOL_VERSION,
            channels: self.config.channels,
            max_sample_rate_hz: self.config.max_sample_rate_hz,
            sample_rate_hz: self.rate_hz,
            watchdog_timeout_ms: self.watchdog_ms,
            max_pressure: self.config.max_pressure,
            model: self.config.model,
        }
    }

    /// Vents every muscle and releases every brake, trying every output even
    /// when one fails; a failure latches the glove off.
    fn vent(&mut self, hw: &mut (impl Valves + Brakes)) {
        self.setpoints = [Pressure::ZERO; MAX_MUSCLE_CHANNELS];
        self.brakes = ChannelMask::EMPTY;
        self.status |= StatusFlags::VENTED;
        let mut ok = true;
        for ch in 0..self.muscles() {
            ok &= hw.set_pressure(ch, Pressure::ZERO).is_ok();
        }
        ok &= hw.set_brakes(ChannelMask::EMPTY).is_ok();
        if !ok {
            self.output_faults = self.output_faults.saturating_add(1);
            self.status |= StatusFlags::STOP_LATCHED;
        }
    }

    /// An internal fault: vent, release and latch as a Stop does.
    fn fault(&mut self, hw: &mut (impl Valves + Brakes)) {
        self.output_faults = self.output_faults.saturating_add(1);
        self.vent(hw);
        self.status |= StatusFlags::STOP_LATCHED;
    }

    /// Checks an `Actuate` against this glove: latch, channel counts, limit.
    fn check_actuate(&mut self, a: &Actuate) -> AckResult {
        let brake_count = self.config.channels.brake();
        let brakes_ok = brake_count >= 32 || a.brakes.bits() >> brake_count == 0;
        if self.status.contains(StatusFlags::STOP_LATCHED) {
            AckResult::Refused
        } else if a.pressures.len() != self.muscles() || !brakes_ok {
            AckResult::ChannelCount
        } else if a.pressures.iter().any(|p| *p > self.config.max_pressure) {
            self.status |= StatusFlags::OVERPRESSURE;
            AckResult::OutOfRange
        } else {
            AckResult::Accepted
        }
    }

    /// Drives the outputs to an accepted `Actuate`: pressures that fall
    /// first, then the brakes, then pressures that rise, so no moment has
    /// more force on than before and after.
    fn apply(&mut self, a: &Actuate, hw: &mut (impl Valves + Brakes)) -> Result<(), Fault> {
        for (ch, p) in a.pressures.iter().enumerate() {
            if *p < self.setpoints[ch] {
                hw.set_pressure(ch, *p)?;
                self.setpoints[ch] = *p;
            }
        }
        hw.set_brakes(a.brakes)?;
        self.brakes = a.brakes;
        for (ch, p) in a.pressures.iter().enumerate() {
            if *p > self.setpoints[ch] {
                hw.set_pressure(ch, *p)?;
                self.setpoints[ch] = *p;
            }
        }
        Ok(())
    }

    /// Handles one frame from the host received at device time `now_us`;
    /// replies (`DeviceInfo`, `Ack`) go to `emit`. Frames of the glove's
    /// own kinds are ignored.
    pub fn handle(
        &mut self,
        frame: &Frame,
        now_us: u64,
        hw: &mut (impl Valves + Brakes),
        emit: &mut impl FnMut(Frame),
    ) {
        let Frame::Command(Command { seq, body }) = frame else {
            return;
        };
        let seq = *seq;
        // Every valid host frame feeds the watchdog, also a rejected one.
        self.last_host_frame_us = now_us;
        let result = match body {
            CommandBody::Identify => {
                emit(Frame::DeviceInfo(self.info(seq)));
                AckResult::Accepted
            }
            CommandBody::Heartbeat => AckResult::Accepted,
            CommandBody::Stop => {
                self.vent(hw);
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
                if rate_hz.get() > self.config.max_sample_rate_hz {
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
            CommandBody::Actuate(a) => match self.check_actuate(a) {
                AckResult::Accepted => {
                    if self.apply(a, hw).is_ok() {
                        self.status -= StatusFlags::VENTED
                            | StatusFlags::WATCHDOG_TRIPPED
                            | StatusFlags::OVERPRESSURE;
                        AckResult::Accepted
                    } else {
                        self.fault(hw);
                        AckResult::Refused
                    }
                }
                other => other,
            },
        };
        if result == AckResult::Accepted {
            self.status -= StatusFlags::COMMAND_REJECTED;
            self.last_ack_seq = seq;
        } else {
            self.status |= StatusFlags::COMMAND_REJECTED;
        }
        // Accepted Actuate and Heartbeat are acknowledged only through the
        // samples' ack_seq, Identify through its DeviceInfo.
        let quiet = matches!(
            body,
            CommandBody::Actuate(_) | CommandBody::Heartbeat | CommandBody::Identify
        );
        if result != AckResult::Accepted || !quiet {
            emit(Frame::Ack(Ack {
                seq,
                command: CommandKind::from(body),
                result,
            }));
        }
    }

    fn outputs_active(&self) -> bool {
        !self.brakes.is_empty() || self.setpoints().iter().any(|p| *p > Pressure::ZERO)
    }

    /// Advances the device to `now_us`: [`Firmware::watchdog`], then
    /// [`Firmware::stream`]. Call it at least once per millisecond (the
    /// watchdog's resolution).
    pub fn poll(
        &mut self,
        now_us: u64,
        hw: &mut impl Hardware,
        emit: &mut impl FnMut(Frame),
        max_burst: usize,
    ) {
        self.watchdog(now_us, hw);
        self.stream(now_us, hw, emit, max_burst);
    }

    /// Runs the watchdog at `now_us`: when no valid host frame came for
    /// longer than the timeout while an output is on, vents every muscle,
    /// releases every brake and sets `WATCHDOG_TRIPPED | VENTED`. Returns
    /// whether it tripped now.
    pub fn watchdog(&mut self, now_us: u64, hw: &mut (impl Valves + Brakes)) -> bool {
        let timeout_us = u64::from(self.watchdog_ms.get()) * 1000;
        if self.outputs_active() && now_us.saturating_sub(self.last_host_frame_us) > timeout_us {
            self.vent(hw);
            self.status |= StatusFlags::WATCHDOG_TRIPPED;
            self.trips = self.trips.saturating_add(1);
            self.last_trip = Some(WatchdogTrip {
                last_host_frame_us: self.last_host_frame_us,
                vented_at_us: now_us,
            });
            return true;
        }
        false
    }

    /// Reads and emits every sample due up to `now_us` while streaming, at
    /// most `max_burst`; later ones are skipped and flagged `OVERRUN` (a gap
    /// in the sample numbers, as on a line that cannot keep up).
    pub fn stream(
        &mut self,
        now_us: u64,
        hw: &mut impl Hardware,
        emit: &mut impl FnMut(Frame),
        max_burst: usize,
    ) {
        if !self.streaming {
            return;
        }
        let period_us = (1_000_000 / u64::from(self.rate_hz.max(1))).max(1);
        let mut emitted = 0;
        while self.next_sample_us <= now_us {
            if emitted == max_burst {
                let behind = (now_us - self.next_sample_us) / period_us + 1;
                self.seq = self
                    .seq
                    .wrapping_add(u32::try_from(behind).unwrap_or(u32::MAX));
                self.next_sample_us += behind * period_us;
                self.status |= StatusFlags::OVERRUN;
                break;
            }
            let t = self.next_sample_us;
            let sample = self.read_sample(t, hw);
            emit(Frame::Sample(sample));
            self.seq = self.seq.wrapping_add(1);
            self.next_sample_us += period_us;
            emitted += 1;
        }
    }

    fn read_sample(&mut self, t_us: u64, hw: &mut impl Hardware) -> Sample {
        let ch = self.config.channels;
        hw.begin_sample(t_us);
        let mut angle_faults = ChannelMask::EMPTY;
        let mut angle_counts = ArrayVec::new();
        for i in 0..ch.angle() {
            let c = hw.read_angle(i).unwrap_or_else(|Fault| {
                angle_faults = angle_faults.with(i).unwrap_or(angle_faults);
                0
            });
            let _ = angle_counts.try_push(c);
        }
        let mut force_fault = false;
        let mut force_counts = ArrayVec::new();
        for i in 0..ch.force() {
            let c = hw.read_force(i).unwrap_or_else(|Fault| {
                force_fault = true;
                0
            });
            let _ = force_counts.try_push(c);
        }
        let mut pressure_fault = false;
        let mut over = false;
        let ceiling = self
            .config
            .max_pressure
            .deci_kpa()
            .saturating_add(self.config.overpressure_margin.deci_kpa());
        let mut pressures = ArrayVec::new();
        for i in 0..ch.pressure() {
            let p = hw.read_pressure(i).unwrap_or_else(|Fault| {
                pressure_fault = true;
                Pressure::ZERO
            });
            over |= p.deci_kpa() > ceiling;
            let _ = pressures.try_push(p);
        }
        if over {
            // A muscle above the limit with every set-point within it: a
            // stuck valve. Vent everything and latch.
            self.status |= StatusFlags::OVERPRESSURE;
            self.fault(hw);
        }
        self.status
            .set(StatusFlags::ANGLE_SENSOR_FAULT, !angle_faults.is_empty());
        self.status
            .set(StatusFlags::FORCE_SENSOR_FAULT, force_fault);
        self.status
            .set(StatusFlags::PRESSURE_SENSOR_FAULT, pressure_fault);
        let mut status = self.status;
        status.set(StatusFlags::STREAMING, self.streaming);
        Sample {
            seq: self.seq,
            device_time_us: t_us,
            ack_seq: self.last_ack_seq,
            status,
            brakes: self.brakes,
            angle_faults,
            angle_counts,
            force_counts,
            pressures,
        }
    }
}
