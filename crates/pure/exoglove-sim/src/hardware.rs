//! The simulated glove's hardware: what the firmware core
//! (`exoglove-firmware`) reads and drives, implemented with the virtual hand
//! and the force physics. Valves set the muscles' pressure set-points (the
//! pressure follows with a first-order lag), brakes lock the carriages, the
//! angle and force sensors read the hand at the sample's device time.

use crate::force::GloveForce;
use crate::virtual_hand::VirtualHand;
use exoglove_firmware::{AngleSensors, Brakes, Fault, ForceSensors, PressureSensors, Valves};
use exoglove_protocol::{ArrayVec, ChannelMask, MAX_FORCE_CHANNELS, Pressure};

/// Time constant of the muscles' pressure response, microseconds.
pub const PRESSURE_TAU_US: f64 = 30_000.0;

/// The simulated parts behind the firmware's hardware traits.
#[derive(Debug, Clone)]
pub struct SimHardware {
    pub(crate) hand: VirtualHand,
    pub(crate) force: GloveForce,
    force_channels: usize,
    brakes: ChannelMask,
    setpoints_kpa: Vec<f64>,
    pressures_kpa: Vec<f64>,
    last_step_us: u64,
    counts: Vec<u32>,
    force_counts: ArrayVec<i32, MAX_FORCE_CHANNELS>,
}

impl SimHardware {
    /// Parts for `muscles` muscles (and brakes, and pressure sensors) and
    /// `force_channels` force sensors around `hand`.
    pub(crate) fn new(
        hand: VirtualHand,
        force: GloveForce,
        muscles: usize,
        force_channels: usize,
    ) -> SimHardware {
        SimHardware {
            hand,
            force,
            force_channels,
            brakes: ChannelMask::EMPTY,
            setpoints_kpa: vec![0.0; muscles],
            pressures_kpa: vec![0.0; muscles],
            last_step_us: 0,
            counts: Vec::new(),
            force_counts: ArrayVec::new(),
        }
    }

    /// Moves the muscles' pressures towards their set-points up to `now_us`
    /// (never backwards: an earlier time changes nothing).
    pub(crate) fn step_pressures(&mut self, now_us: u64) {
        if now_us <= self.last_step_us {
            return;
        }
        let dt = now_us.saturating_sub(self.last_step_us) as f64;
        let k = 1.0 - (-dt / PRESSURE_TAU_US).exp();
        for (p, s) in self.pressures_kpa.iter_mut().zip(&self.setpoints_kpa) {
            *p += (s - *p) * k;
        }
        self.last_step_us = now_us;
    }

    /// Current muscle pressures, kPa.
    pub fn pressures_kpa(&self) -> &[f64] {
        &self.pressures_kpa
    }

    /// The valves' set-points, kPa.
    pub fn setpoints_kpa(&self) -> &[f64] {
        &self.setpoints_kpa
    }

    /// Brake chambers engaged.
    pub fn brakes(&self) -> ChannelMask {
        self.brakes
    }
}

impl Valves for SimHardware {
    fn set_pressure(&mut self, channel: usize, pressure: Pressure) -> Result<(), Fault> {
        *self.setpoints_kpa.get_mut(channel).ok_or(Fault)? = pressure.kpa();
        Ok(())
    }
}

impl Brakes for SimHardware {
    fn set_brakes(&mut self, engaged: ChannelMask) -> Result<(), Fault> {
        self.brakes = engaged;
        Ok(())
    }
}

impl AngleSensors for SimHardware {
    fn begin_sample(&mut self, t_us: u64) {
        // The physics at the sample's time, also when it is read late.
        self.step_pressures(t_us);
        self.hand.sample_counts(t_us, &mut self.counts);
        self.force.sync_brakes(self.brakes, &self.hand, t_us);
        self.force.apply_stops(&self.hand, t_us, &mut self.counts);
        self.force.force_counts(
            self.hand.clock_us(t_us),
            &self.pressures_kpa,
            self.brakes,
            self.force_channels,
            &mut self.force_counts,
        );
    }

    fn read_angle(&mut self, channel: usize) -> Result<u16, Fault> {
        let c = *self.counts.get(channel).ok_or(Fault)?;
        Ok(u16::try_from(c).unwrap_or(u16::MAX))
    }
}

impl ForceSensors for SimHardware {
    fn read_force(&mut self, channel: usize) -> Result<i32, Fault> {
        self.force_counts.get(channel).copied().ok_or(Fault)
    }
}

impl PressureSensors for SimHardware {
    fn read_pressure(&mut self, channel: usize) -> Result<Pressure, Fault> {
        let p = *self.pressures_kpa.get(channel).ok_or(Fault)?;
        Pressure::from_kpa(p).map_err(|_| Fault)
    }
}
