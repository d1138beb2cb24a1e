//! Closed intervals `[lo, hi]` of `f64` and the few operations the bounds
//! need.
//!
//! The operations give the exact range of the operation over the operands up
//! to the rounding of the ends (one rounded operation per end). Where that
//! rounding matters for rigour, the callers widen the result explicitly
//! ([`Interval::outward`], [`down`], [`up`], or a relative allowance).

use core::ops::{Add, Mul, Neg, Sub};

/// `x` rounded down by a few ulps (the exact result of one rounded operation
/// that gave `x` lies above).
pub(super) fn down(x: f64) -> f64 {
    x - x.abs() * 4.0 * f64::EPSILON
}

/// `x` rounded up by a few ulps (the exact result of one rounded operation
/// that gave `x` lies below).
pub(super) fn up(x: f64) -> f64 {
    x + x.abs() * 4.0 * f64::EPSILON
}

/// The closed interval `[lo, hi]`; empty when `lo > hi`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Interval {
    pub lo: f64,
    pub hi: f64,
}

impl Interval {
    /// The whole real line.
    pub const ENTIRE: Interval = Interval::new(f64::NEG_INFINITY, f64::INFINITY);

    pub const fn new(lo: f64, hi: f64) -> Self {
        Interval { lo, hi }
    }

    /// The smallest interval holding every value (`[inf, -inf]` for none).
    pub fn hull_of(values: &[f64]) -> Self {
        Interval::new(
            values.iter().fold(f64::INFINITY, |m, x| m.min(*x)),
            values.iter().fold(f64::NEG_INFINITY, |m, x| m.max(*x)),
        )
    }

    /// `lo <= hi` (false when an end is NaN).
    pub fn is_nonempty(self) -> bool {
        self.lo <= self.hi
    }

    /// `lo > hi` (false when an end is NaN).
    pub fn is_empty(self) -> bool {
        self.lo > self.hi
    }

    pub fn contains(self, x: f64) -> bool {
        x >= self.lo && x <= self.hi
    }

    pub fn width(self) -> f64 {
        self.hi - self.lo
    }

    /// Half the width (the radius).
    pub fn half_width(self) -> f64 {
        0.5 * (self.hi - self.lo)
    }

    pub fn mid(self) -> f64 {
        0.5 * (self.lo + self.hi)
    }

    /// The two halves either side of the midpoint.
    pub fn halves(self) -> [Interval; 2] {
        let m = self.mid();
        [Interval::new(self.lo, m), Interval::new(m, self.hi)]
    }

    /// The smallest interval holding this one and `x`.
    pub fn hull_with(self, x: f64) -> Interval {
        Interval::new(self.lo.min(x), self.hi.max(x))
    }

    /// The common part (possibly empty).
    pub fn intersect(self, o: Interval) -> Interval {
        Interval::new(self.lo.max(o.lo), self.hi.min(o.hi))
    }

    /// Both ends moved outwards by a few ulps ([`down`], [`up`]).
    pub fn outward(self) -> Interval {
        Interval::new(down(self.lo), up(self.hi))
    }

    /// The range of `|x|`.
    pub fn abs(self) -> Interval {
        let lo = if self.lo <= 0.0 && self.hi >= 0.0 {
            0.0
        } else {
            self.lo.abs().min(self.hi.abs())
        };
        Interval::new(lo, self.lo.abs().max(self.hi.abs()))
    }

    /// The largest `|x|`.
    pub fn mag(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    /// The range of `x^2`.
    pub fn sqr(self) -> Interval {
        let (x, y) = (self.lo * self.lo, self.hi * self.hi);
        if self.lo <= 0.0 && self.hi >= 0.0 {
            Interval::new(0.0, x.max(y))
        } else {
            Interval::new(x.min(y), x.max(y))
        }
    }

    /// `k x` for a factor `k >= 0`.
    pub fn scale(self, k: f64) -> Interval {
        Interval::new(k * self.lo, k * self.hi)
    }
}

impl Neg for Interval {
    type Output = Interval;
    fn neg(self) -> Interval {
        Interval::new(-self.hi, -self.lo)
    }
}

impl Add for Interval {
    type Output = Interval;
    fn add(self, o: Interval) -> Interval {
        Interval::new(self.lo + o.lo, self.hi + o.hi)
    }
}

impl Sub for Interval {
    type Output = Interval;
    fn sub(self, o: Interval) -> Interval {
        Interval::new(self.lo - o.hi, self.hi - o.lo)
    }
}

impl Mul for Interval {
    type Output = Interval;
    fn mul(self, o: Interval) -> Interval {
        Interval::hull_of(&[
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::Interval;

    #[test]
    fn operations_enclose_their_ranges() {
        let a = Interval::new(-2.0, 3.0);
        let b = Interval::new(0.5, 4.0);
        assert_eq!(a * b, Interval::new(-8.0, 12.0));
        assert_eq!(a.sqr(), Interval::new(0.0, 9.0));
        assert_eq!(b.sqr(), Interval::new(0.25, 16.0));
        assert_eq!(a.abs(), Interval::new(0.0, 3.0));
        assert_eq!((-b).abs(), Interval::new(0.5, 4.0));
        assert_eq!(-a, Interval::new(-3.0, 2.0));
        assert_eq!(a + b, Interval::new(-1.5, 7.0));
        assert_eq!(a - b, Interval::new(-6.0, 2.5));
        assert_eq!(a.intersect(b), Interval::new(0.5, 3.0));
        assert_eq!(a.hull_with(5.0), Interval::new(-2.0, 5.0));
        assert_eq!(
            a.halves(),
            [Interval::new(-2.0, 0.5), Interval::new(0.5, 3.0)]
        );
        assert!(a.contains(3.0) && !a.contains(3.5));
        assert!(Interval::new(1.0, 0.0).is_empty() && a.is_nonempty());
        let o = b.outward();
        assert!(o.lo < b.lo && o.hi > b.hi);
    }
}
