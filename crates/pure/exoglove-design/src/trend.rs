//! Trends across a family of curves: over which flexion angles k and the
//! torque grow, fall or stay put as the swept parameter grows. This is how
//! the paper's statements about Figs 4-6 are checked, angle by angle.

use crate::error::DesignError;
use crate::linkage::Linkage;
use crate::sweep::Curve;
use core::fmt;
use exoglove_core::Angle;

/// How a quantity changes from one curve to the next, at one angle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Direction {
    /// Grows with the parameter between every pair of neighbouring curves.
    Increasing,
    /// Falls with the parameter between every pair.
    Decreasing,
    /// The same on every curve (relative difference at most [`UNCHANGED_REL`]).
    Unchanged,
    /// Grows between some pairs and falls (or stays) between others.
    Mixed,
    /// Undefined on at least one curve (the linkage does not reach this angle).
    Undefined,
}

impl Direction {
    /// `increasing`, `decreasing`, ...
    pub fn id(self) -> &'static str {
        match self {
            Direction::Increasing => "increasing",
            Direction::Decreasing => "decreasing",
            Direction::Unchanged => "unchanged",
            Direction::Mixed => "mixed",
            Direction::Undefined => "undefined",
        }
    }
}

impl fmt::Display for Direction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.id())
    }
}

/// Differences at most this fraction of the value count as "unchanged".
pub const UNCHANGED_REL: f64 = 1e-9;

/// A maximal flexion span over which the direction is the same.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrendSpan {
    /// The direction.
    pub direction: Direction,
    /// Start of the span.
    pub from: Angle,
    /// End of the span.
    pub to: Angle,
}

/// Which quantity a trend is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// Sensitivity k (Eq 6).
    K,
    /// Torque per unit muscle force (Eq 5).
    Torque,
}

/// The trends of k and torque across a family of curves.
#[derive(Debug, Clone, PartialEq)]
pub struct Trend {
    /// Spans of k, in order of theta, covering the grid.
    pub k: Vec<TrendSpan>,
    /// Spans of the torque per newton, in order of theta.
    pub torque: Vec<TrendSpan>,
}

impl Trend {
    /// The spans of one quantity.
    pub fn spans(&self, q: Quantity) -> &[TrendSpan] {
        match q {
            Quantity::K => &self.k,
            Quantity::Torque => &self.torque,
        }
    }
}

fn value(l: &Linkage, q: Quantity, theta: Angle) -> Option<f64> {
    let arm = l.arm_mm(theta);
    if arm <= 0.0 || l.closure_margin_mm(theta) <= 0.0 {
        return None;
    }
    match q {
        Quantity::K => l.k(theta),
        Quantity::Torque => Some(arm),
    }
}

fn direction_at(links: &[Linkage], q: Quantity, theta: Angle) -> Direction {
    let mut vals = Vec::with_capacity(links.len());
    for l in links {
        match value(l, q, theta) {
            Some(v) => vals.push(v),
            None => return Direction::Undefined,
        }
    }
    let (mut up, mut down, mut same) = (0, 0, 0);
    for w in vals.windows(2) {
        let d = w[1] - w[0];
        let scale = w[0].abs().max(w[1].abs()).max(1e-300);
        if d.abs() <= UNCHANGED_REL * scale {
            same += 1;
        } else if d > 0.0 {
            up += 1;
        } else {
            down += 1;
        }
    }
    let pairs = vals.len().saturating_sub(1);
    if same == pairs {
        Direction::Unchanged
    } else if up == pairs {
        Direction::Increasing
    } else if down == pairs {
        Direction::Decreasing
    } else {
        Direction::Mixed
    }
}

/// The trends across `curves`, which must be in increasing order of the swept
/// parameter and sampled on the same grid (as [`crate::sweep::sweep_all`] makes them).
///
/// The direction is evaluated at each grid angle from the closed forms; where
/// it changes between two grid angles the boundary is bisected to 1e-9 deg.
pub fn trend(curves: &[Curve]) -> Result<Trend, DesignError> {
    let Some(first) = curves.first() else {
        return Err(DesignError::EmptySweep);
    };
    let thetas: Vec<Angle> = first.points.iter().map(|p| p.theta).collect();
    for (i, c) in curves.iter().enumerate().skip(1) {
        let same = c.points.len() == thetas.len()
            && c.points
                .iter()
                .zip(&thetas)
                .all(|(p, t)| (p.theta.rad() - t.rad()).abs() < 1e-12);
        if !same {
            return Err(DesignError::GridMismatch {
                index: i,
                label: c.label.clone(),
            });
        }
    }
    let links: Vec<Linkage> = curves.iter().map(|c| Linkage::new(&c.geometry)).collect();
    let spans = |q: Quantity| spans_of(&links, q, &thetas);
    Ok(Trend {
        k: spans(Quantity::K),
        torque: spans(Quantity::Torque),
    })
}

fn spans_of(links: &[Linkage], q: Quantity, thetas: &[Angle]) -> Vec<TrendSpan> {
    let dir = |t: Angle| direction_at(links, q, t);
    let mut out: Vec<TrendSpan> = Vec::new();
    let Some(&t0) = thetas.first() else {
        return out;
    };
    let mut current = TrendSpan {
        direction: dir(t0),
        from: t0,
        to: t0,
    };
    for w in thetas.windows(2) {
        let d = dir(w[1]);
        if d == current.direction {
            current.to = w[1];
            continue;
        }
        // Bisect for the last angle that still has the current direction.
        let (mut lo, mut hi) = (w[0].rad(), w[1].rad());
        let tol = 1e-9_f64.to_radians();
        while hi - lo > tol {
            let m = 0.5 * (lo + hi);
            if dir(Angle::from_rad(m)) == current.direction {
                lo = m;
            } else {
                hi = m;
            }
        }
        current.to = Angle::from_rad(lo);
        out.push(current);
        current = TrendSpan {
            direction: d,
            from: Angle::from_rad(hi),
            to: w[1],
        };
    }
    out.push(current);
    out
}

/// Where two geometries' values of `q` cross between `from` and `to`
/// (sign changes of the difference on a 0.1 deg scan, bisected to 1e-9 deg).
pub fn crossings(
    a: &exoglove_core::Geometry,
    b: &exoglove_core::Geometry,
    q: Quantity,
    from: Angle,
    to: Angle,
) -> Vec<Angle> {
    let (la, lb) = (Linkage::new(a), Linkage::new(b));
    let diff = |t: Angle| match (value(&la, q, t), value(&lb, q, t)) {
        (Some(x), Some(y)) => Some(x - y),
        _ => None,
    };
    let n = (((to.rad() - from.rad()) / 0.1_f64.to_radians()).ceil()).max(1.0);
    let step = (to.rad() - from.rad()) / n;
    let mut out = Vec::new();
    let mut prev: Option<(f64, f64)> = None;
    let mut i = 0.0;
    while i <= n {
        let t = from.rad() + i * step;
        if let Some(d) = diff(Angle::from_rad(t)) {
            if let Some((pt, pd)) = prev
                && (pd < 0.0) != (d < 0.0)
                && pd != 0.0
            {
                let (mut lo, mut hi) = (pt, t);
                while hi - lo > 1e-9_f64.to_radians() {
                    let m = 0.5 * (lo + hi);
                    match diff(Angle::from_rad(m)) {
                        Some(dm) if (dm < 0.0) == (pd < 0.0) => lo = m,
                        _ => hi = m,
                    }
                }
                out.push(Angle::from_rad(0.5 * (lo + hi)));
            }
            prev = Some((t, d));
        } else {
            prev = None;
        }
        i += 1.0;
    }
    out
}
