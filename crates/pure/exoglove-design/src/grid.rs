//! [`ThetaGrid`]: the flexion angles a sweep or a search is evaluated at.

use crate::error::DesignError;
use exoglove_core::Angle;

/// Most points a grid may have (0.001 deg steps over 0..90 deg fit).
pub const MAX_GRID_POINTS: usize = 100_001;

/// Evenly spaced flexion angles from `from` to `to` inclusive, `step` apart
/// (the last step is shortened so that `to` is always a point).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThetaGrid {
    from: Angle,
    to: Angle,
    step: Angle,
}

impl ThetaGrid {
    /// A grid over `[from, to]` with spacing `step`.
    ///
    /// Errors unless all are finite, `from < to`, `step > 0` and the grid has
    /// at most [`MAX_GRID_POINTS`] points.
    pub fn new(from: Angle, to: Angle, step: Angle) -> Result<Self, DesignError> {
        if !(from.is_finite() && to.is_finite() && from.rad() < to.rad()) {
            return Err(DesignError::InvalidRange {
                quantity: "flexion range",
                from: from.deg(),
                to: to.deg(),
                unit: "deg",
                requirement: "<",
            });
        }
        if !(step.is_finite() && step.rad() > 0.0) {
            return Err(DesignError::InvalidValue {
                quantity: "theta step",
                value: step.deg(),
                unit: "deg",
                requirement: "finite and > 0",
            });
        }
        let n = ((to.rad() - from.rad()) / step.rad()).ceil();
        if n + 1.0 > MAX_GRID_POINTS as f64 {
            return Err(DesignError::InvalidValue {
                quantity: "theta step",
                value: step.deg(),
                unit: "deg",
                requirement: "large enough for at most 100001 grid points",
            });
        }
        Ok(ThetaGrid { from, to, step })
    }

    /// The paper's flexion range, 0..90 deg, in steps of 0.5 deg.
    pub fn paper() -> Self {
        ThetaGrid {
            from: Angle::ZERO,
            to: Angle::RIGHT,
            step: Angle::from_deg(0.5),
        }
    }

    /// Start of the range.
    pub fn from(&self) -> Angle {
        self.from
    }

    /// End of the range.
    pub fn to(&self) -> Angle {
        self.to
    }

    /// Spacing.
    pub fn step(&self) -> Angle {
        self.step
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        let n = ((self.to.rad() - self.from.rad()) / self.step.rad() - 1e-9).ceil();
        // `new` bounded n by MAX_GRID_POINTS, so the cast is exact.
        #[allow(clippy::cast_possible_truncation, reason = "bounded in new()")]
        let n = n.max(0.0) as usize;
        n + 1
    }

    /// Never true: a grid has at least its two end points.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The angles, `from` first and `to` last.
    pub fn points(&self) -> Vec<Angle> {
        let n = self.len();
        (0..n)
            .map(|i| {
                if i + 1 == n {
                    self.to
                } else {
                    self.from + self.step * i as f64
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_grid_has_181_points_ending_at_90() {
        let g = ThetaGrid::paper();
        let p = g.points();
        assert_eq!(p.len(), 181);
        assert!(p[0].rad().abs() < 1e-15);
        assert!((p[180].deg() - 90.0).abs() < 1e-12);
        assert!((p[1].deg() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn uneven_step_ends_exactly_at_to() {
        let g = ThetaGrid::new(Angle::ZERO, Angle::from_deg(10.0), Angle::from_deg(3.0)).unwrap();
        let d: Vec<f64> = g.points().iter().map(|a| a.deg()).collect();
        assert_eq!(d.len(), 5);
        assert!((d[3] - 9.0).abs() < 1e-12 && (d[4] - 10.0).abs() < 1e-12);
    }

    #[test]
    fn bad_grids_are_errors() {
        let z = Angle::ZERO;
        let r = Angle::RIGHT;
        assert!(ThetaGrid::new(r, z, Angle::from_deg(1.0)).is_err());
        assert!(ThetaGrid::new(z, r, Angle::ZERO).is_err());
        assert!(ThetaGrid::new(z, r, Angle::from_deg(f64::NAN)).is_err());
        assert!(ThetaGrid::new(z, r, Angle::from_deg(1e-6)).is_err());
    }
}
