//! The One Euro filter (Casiez, Roussel, Vogel, CHI 2012), the adaptive
//! low-pass that VR input stacks use for jittery trackers. Written by hand:
//! it is twenty lines and the crates that offer it pull in float generics and
//! their own clocks; here time is an argument, so the filter stays pure.

use core::f64::consts::TAU;

/// One Euro filter on a scalar signal.
///
/// Added latency: for slow motion the filter is a first-order low-pass at
/// `min_cutoff_hz`, i.e. a lag of `1 / (2 pi min_cutoff_hz)` seconds
/// ([`OneEuro::slow_motion_lag_s`]); as speed rises the cutoff grows by
/// `beta * |speed|` and the lag falls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OneEuro {
    /// Cutoff at rest, Hz.
    pub min_cutoff_hz: f64,
    /// Speed coefficient (cutoff Hz per unit of signal per second).
    pub beta: f64,
    /// Cutoff of the derivative's low-pass, Hz.
    pub d_cutoff_hz: f64,
    state: Option<(f64, f64, f64)>, // (x_hat, dx_hat, t_s)
}

fn smoothing(cutoff_hz: f64, dt_s: f64) -> f64 {
    let r = TAU * cutoff_hz * dt_s;
    r / (r + 1.0)
}

impl OneEuro {
    /// A filter with the given parameters.
    pub fn new(min_cutoff_hz: f64, beta: f64, d_cutoff_hz: f64) -> Self {
        OneEuro {
            min_cutoff_hz,
            beta,
            d_cutoff_hz,
            state: None,
        }
    }

    /// The lag for slow motion, seconds.
    pub fn slow_motion_lag_s(&self) -> f64 {
        1.0 / (TAU * self.min_cutoff_hz)
    }

    /// Filters sample `x` taken at time `t_s` (seconds, any origin, increasing).
    /// A repeated or backwards time returns the previous output unchanged.
    pub fn filter(&mut self, x: f64, t_s: f64) -> f64 {
        let Some((x_prev, dx_prev, t_prev)) = self.state else {
            self.state = Some((x, 0.0, t_s));
            return x;
        };
        let dt = t_s - t_prev;
        if dt <= 0.0 || !dt.is_finite() {
            return x_prev;
        }
        let dx = (x - x_prev) / dt;
        let dx_hat = dx_prev + smoothing(self.d_cutoff_hz, dt) * (dx - dx_prev);
        let cutoff = self.min_cutoff_hz + self.beta * dx_hat.abs();
        let x_hat = x_prev + smoothing(cutoff, dt) * (x - x_prev);
        self.state = Some((x_hat, dx_hat, t_s));
        x_hat
    }

    /// Forgets the state (after a gap in the stream).
    pub fn reset(&mut self) {
        self.state = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constant_passes_unchanged() {
        let mut f = OneEuro::new(1.0, 0.01, 1.0);
        for i in 0..100 {
            let y = f.filter(0.7, f64::from(i) * 1e-3);
            assert!((y - 0.7).abs() < 1e-12);
        }
    }

    #[test]
    fn noise_is_reduced_and_a_ramp_is_followed_with_bounded_lag() {
        let mut f = OneEuro::new(1.0, 0.5, 1.0);
        // Alternating +-0.01 noise at 1 kHz: output jitter must be far smaller.
        let mut last = 0.0;
        let mut max_jump: f64 = 0.0;
        for i in 0..2000 {
            let noise = if i % 2 == 0 { 0.01 } else { -0.01 };
            let y = f.filter(noise, f64::from(i) * 1e-3);
            if i > 1000 {
                max_jump = max_jump.max((y - last).abs());
            }
            last = y;
        }
        assert!(max_jump < 0.002, "jitter {max_jump}");
        // A fast ramp (1 rad/s): beta opens the cutoff, lag stays small.
        let mut f = OneEuro::new(1.0, 0.5, 1.0);
        let mut y = 0.0;
        for i in 0..1000 {
            let t = f64::from(i) * 1e-3;
            y = f.filter(t, t);
        }
        assert!((0.999 - y).abs() < 0.1, "lag {}", 0.999 - y);
    }
}
