//! The [`Angle`] type: stores radians, converts to degrees only on request.
//!
//! The classic bug of this domain is a degree/radian mix (the paper's Eq 16 is
//! only sensible in radians; Eqs 1-6 are printed in degrees). Every public
//! function of the core takes and returns [`Angle`], never a bare `f64`.

use core::fmt;
use core::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// A plane angle. Stored in radians; degrees exist only at the edges
/// (CLI, files, wire), through [`Angle::from_deg`] and [`Angle::deg`].
#[derive(Clone, Copy, Default, PartialEq, PartialOrd)]
pub struct Angle {
    rad: f64,
}

impl Angle {
    /// Zero.
    pub const ZERO: Angle = Angle { rad: 0.0 };
    /// A right angle, 90 degrees.
    pub const RIGHT: Angle = Angle {
        rad: core::f64::consts::FRAC_PI_2,
    };
    /// A straight angle, 180 degrees.
    pub const STRAIGHT: Angle = Angle {
        rad: core::f64::consts::PI,
    };

    /// An angle of `rad` radians.
    #[inline]
    pub const fn from_rad(rad: f64) -> Self {
        Angle { rad }
    }

    /// An angle of `deg` degrees.
    #[inline]
    pub fn from_deg(deg: f64) -> Self {
        Angle {
            rad: deg.to_radians(),
        }
    }

    /// The angle in radians.
    #[inline]
    pub const fn rad(self) -> f64 {
        self.rad
    }

    /// The angle in degrees (for display and files only).
    #[inline]
    pub fn deg(self) -> f64 {
        self.rad.to_degrees()
    }

    /// Sine.
    #[inline]
    pub fn sin(self) -> f64 {
        self.rad.sin()
    }

    /// Cosine.
    #[inline]
    pub fn cos(self) -> f64 {
        self.rad.cos()
    }

    /// Absolute value.
    #[inline]
    pub fn abs(self) -> Self {
        Angle {
            rad: self.rad.abs(),
        }
    }

    /// True when the stored value is a finite number.
    #[inline]
    pub fn is_finite(self) -> bool {
        self.rad.is_finite()
    }

    /// The arc sine of `x`, or `None` outside `[-1, 1]` or for NaN.
    #[inline]
    pub fn asin(x: f64) -> Option<Self> {
        (-1.0..=1.0).contains(&x).then(|| Angle::from_rad(x.asin()))
    }

    /// The arc cosine of `x`, or `None` outside `[-1, 1]` or for NaN.
    #[inline]
    pub fn acos(x: f64) -> Option<Self> {
        (-1.0..=1.0).contains(&x).then(|| Angle::from_rad(x.acos()))
    }

    /// `atan2(y, x)`.
    #[inline]
    pub fn atan2(y: f64, x: f64) -> Self {
        Angle::from_rad(y.atan2(x))
    }

    /// The smaller of two angles.
    #[inline]
    pub fn min(self, other: Self) -> Self {
        Angle::from_rad(self.rad.min(other.rad))
    }

    /// The larger of two angles.
    #[inline]
    pub fn max(self, other: Self) -> Self {
        Angle::from_rad(self.rad.max(other.rad))
    }
}

impl fmt::Debug for Angle {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Angle({} rad = {} deg)", self.rad, self.deg())
    }
}

/// Displays in degrees with a `deg` suffix; precision is passed through,
/// so `format!("{:.3}", a)` gives `58.340 deg`.
impl fmt::Display for Angle {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match f.precision() {
            Some(p) => write!(f, "{:.*} deg", p, self.deg()),
            None => write!(f, "{} deg", self.deg()),
        }
    }
}

impl Add for Angle {
    type Output = Angle;
    #[inline]
    fn add(self, o: Angle) -> Angle {
        Angle::from_rad(self.rad + o.rad)
    }
}
impl Sub for Angle {
    type Output = Angle;
    #[inline]
    fn sub(self, o: Angle) -> Angle {
        Angle::from_rad(self.rad - o.rad)
    }
}
impl AddAssign for Angle {
    #[inline]
    fn add_assign(&mut self, o: Angle) {
        self.rad += o.rad;
    }
}
impl SubAssign for Angle {
    #[inline]
    fn sub_assign(&mut self, o: Angle) {
        self.rad -= o.rad;
    }
}
impl Neg for Angle {
    type Output = Angle;
    #[inline]
    fn neg(self) -> Angle {
        Angle::from_rad(-self.rad)
    }
}
impl Mul<f64> for Angle {
    type Output = Angle;
    #[inline]
    fn mul(self, k: f64) -> Angle {
        Angle::from_rad(self.rad * k)
    }
}
impl Div<f64> for Angle {
    type Output = Angle;
    #[inline]
    fn div(self, k: f64) -> Angle {
        Angle::from_rad(self.rad / k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degrees_round_trip_through_radians() {
        let a = Angle::from_deg(58.34);
        assert!((a.rad() - 58.34_f64.to_radians()).abs() < 1e-15);
        assert!((a.deg() - 58.34).abs() < 1e-12);
    }

    #[test]
    fn display_is_in_degrees() {
        assert_eq!(format!("{:.2}", Angle::RIGHT), "90.00 deg");
    }

    #[test]
    fn inverse_trig_rejects_out_of_domain() {
        assert!(Angle::acos(1.0 + 1e-9).is_none());
        assert!(Angle::asin(f64::NAN).is_none());
        assert!(Angle::acos(-1.0).is_some());
    }
}
