//! The paper's design constraints, Eqs 7-10, each with its margin.

use crate::error::ModelError;
use crate::geometry::Geometry;
use core::fmt;

/// One of the paper's design constraints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Constraint {
    /// Eq 7, at theta = 0: `2 l1 > h2 + h4`.
    Eq7,
    /// Eq 8, at theta = 90 deg: `2 l1 > sqrt((h1 + h4)^2 + (h2 + h3)^2)`.
    Eq8,
    /// Eq 9, at theta = 90 deg: `r1 + r2 > sqrt((h1 + h4)^2 + (h2 + h3)^2)`
    /// (O1 keeps a positive distance from line AC).
    ///
    /// By the triangle inequality the left side is never smaller, so Eq 9
    /// fails exactly when `phi = beta2 + beta3 = 90 deg` (A, O1, C collinear).
    Eq9,
    /// Eq 10: `h1 > h2 or h3 > h4`.
    Eq10,
}

impl Constraint {
    /// All four, in the paper's order.
    pub const ALL: [Constraint; 4] = [
        Constraint::Eq7,
        Constraint::Eq8,
        Constraint::Eq9,
        Constraint::Eq10,
    ];

    /// Short identifier, e.g. `eq7`.
    pub fn id(self) -> &'static str {
        match self {
            Constraint::Eq7 => "eq7",
            Constraint::Eq8 => "eq8",
            Constraint::Eq9 => "eq9",
            Constraint::Eq10 => "eq10",
        }
    }

    /// The inequality as printed in the paper.
    pub fn formula(self) -> &'static str {
        match self {
            Constraint::Eq7 => "2 l1 > h2 + h4 (at 0 deg)",
            Constraint::Eq8 => "2 l1 > sqrt((h1+h4)^2 + (h2+h3)^2) (at 90 deg)",
            Constraint::Eq9 => "r1 + r2 > sqrt((h1+h4)^2 + (h2+h3)^2) (at 90 deg)",
            Constraint::Eq10 => "h1 > h2 or h3 > h4",
        }
    }
}

impl fmt::Display for Constraint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = match self {
            Constraint::Eq7 => 7,
            Constraint::Eq8 => 8,
            Constraint::Eq9 => 9,
            Constraint::Eq10 => 10,
        };
        write!(f, "Eq {n} ({})", self.formula())
    }
}

/// Below this margin (mm) a constraint counts as violated. Eq 9 holds with
/// equality on a whole surface (phi = 90 deg); rounding must not let it pass.
pub const MARGIN_TOLERANCE_MM: f64 = 1e-9;

/// Margins of Eqs 7-10 for one geometry: positive means satisfied, and the
/// value says by how much (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstraintReport {
    /// Eq 7 margin: `2 l1 - (h2 + h4)`, mm.
    pub eq7_margin_mm: f64,
    /// Eq 8 margin: `2 l1 - |AC| at 90 deg`, mm.
    pub eq8_margin_mm: f64,
    /// Eq 9 margin: `r1 + r2 - |AC| at 90 deg`, mm.
    pub eq9_margin_mm: f64,
    /// Eq 10 margin: `max(h1 - h2, h3 - h4)`, mm.
    pub eq10_margin_mm: f64,
}

impl ConstraintReport {
    /// Evaluates Eqs 7-10 for `g`.
    pub fn of(g: &Geometry) -> Self {
        let [h1, h2, h3, h4] = g.h_mm;
        let ac90 = (h1 + h4).hypot(h2 + h3);
        let r1 = h1.hypot(h2);
        let r2 = h3.hypot(h4);
        ConstraintReport {
            eq7_margin_mm: 2.0 * g.l1_mm - (h2 + h4),
            eq8_margin_mm: 2.0 * g.l1_mm - ac90,
            eq9_margin_mm: r1 + r2 - ac90,
            eq10_margin_mm: (h1 - h2).max(h3 - h4),
        }
    }

    /// The margin of one constraint, mm.
    pub fn margin_mm(&self, c: Constraint) -> f64 {
        match c {
            Constraint::Eq7 => self.eq7_margin_mm,
            Constraint::Eq8 => self.eq8_margin_mm,
            Constraint::Eq9 => self.eq9_margin_mm,
            Constraint::Eq10 => self.eq10_margin_mm,
        }
    }

    /// Whether one constraint holds (margin above [`MARGIN_TOLERANCE_MM`]).
    pub fn holds(&self, c: Constraint) -> bool {
        self.margin_mm(c) > MARGIN_TOLERANCE_MM
    }

    /// Whether all four hold.
    pub fn all_hold(&self) -> bool {
        Constraint::ALL.iter().all(|&c| self.holds(c))
    }

    /// The violated constraints with their margins.
    pub fn violations(&self) -> impl Iterator<Item = (Constraint, f64)> + '_ {
        Constraint::ALL
            .into_iter()
            .filter(|&c| !self.holds(c))
            .map(|c| (c, self.margin_mm(c)))
    }

    /// `Ok` when all hold, else the first violation as an error naming `joint`.
    pub fn require(&self, joint: &str) -> Result<(), ModelError> {
        match self.violations().next() {
            None => Ok(()),
            Some((constraint, margin_mm)) => Err(ModelError::ConstraintViolated {
                joint: joint.to_owned(),
                constraint,
                margin_mm,
            }),
        }
    }
}
