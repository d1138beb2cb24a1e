//! The paper's design constraints, Eqs 7-10, evaluated two ways.
//!
//! The paper prints them at fixed angles: Eq 7 at theta = 0, Eqs 8 and 9 at
//! theta = 90 deg, and Eq 10 with no angle at all. Their *intent* is a
//! property of every flexion angle in the range:
//!
//! * **Eqs 7-8, closure** ([`Check::ClosureAlong`]): links AB and BC, each
//!   l1 long, must span the gap from A to C, i.e. `2 l1 > |AC(theta)|` at every
//!   theta. The paper checks it at 0 and 90 deg; Eq 7 also replaces `|AC(0)|` by
//!   `h2 + h4`, which is exact only when `h1 = h3`
//!   (`|AC(0)|^2 = (h2 + h4)^2 + (h1 - h3)^2`).
//! * **Eq 9, no dead point** ([`Check::ArmAlong`]): O1 must keep a positive
//!   distance from line AC *on the measuring side*, i.e.
//!   `0 < beta1 = theta - phi + 180 deg < 180 deg` at every theta. There the
//!   moment arm (Eq 5) is positive and alpha is strictly monotonic in theta,
//!   so Eq 1 measures theta unambiguously. At a dead point (A, O1, C collinear)
//!   k and the torque vanish and the measurement folds back. The paper checks
//!   `beta1 != 180 deg` at 90 deg only, so with `phi < 90 deg` it passes while
//!   the linkage goes through its dead point at `theta = phi` inside the range.
//! * **Eq 10** (`h1 > h2 or h3 > h4`, i.e. `beta2 > 45 deg or beta3 > 45 deg`)
//!   has no angle; it is evaluated as printed. It is *implied* by the along-theta
//!   Eq 9 over 0..90 deg (that needs `phi > 90 deg`, impossible with both betas
//!   at or below 45 deg), but not the other way round.
//!
//! Over 0..90 deg the along-theta checks are equivalent to "the paper's Eq 8
//! and `90 deg < phi < 180 deg`" and imply all four printed forms (a property
//! test pins this). Over other ranges (a DIP joint that bends to 70 deg,
//! hyperextension below 0) only the along-theta forms mean anything.

use crate::grid::ThetaGrid;
use crate::linkage::Linkage;
use core::fmt;
use exoglove_core::{Angle, Constraint, ConstraintReport, Geometry};

/// Below this margin (mm) a check counts as failed (as in the core).
pub const MARGIN_TOLERANCE_MM: f64 = exoglove_core::constraints::MARGIN_TOLERANCE_MM;

/// One design check: a paper form at its fixed angle, or an along-theta form.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Check {
    /// Eq 7 as printed, at theta = 0: `2 l1 > h2 + h4`.
    Eq7,
    /// Eq 8 as printed, at theta = 90 deg: `2 l1 > |AC(90 deg)|`.
    Eq8,
    /// Eq 9 as printed, at theta = 90 deg: `r1 + r2 > |AC(90 deg)|`.
    Eq9,
    /// Eq 10 as printed: `h1 > h2 or h3 > h4`.
    Eq10,
    /// Eqs 7-8 along theta: `2 l1 > |AC(theta)|`.
    ClosureAlong,
    /// Eq 9 along theta: O1 strictly on the measuring side of line AC.
    ArmAlong,
}

impl Check {
    /// All checks: the four printed forms, then the two along-theta forms.
    pub const ALL: [Check; 6] = [
        Check::Eq7,
        Check::Eq8,
        Check::Eq9,
        Check::Eq10,
        Check::ClosureAlong,
        Check::ArmAlong,
    ];

    /// Short identifier for files and JSON, e.g. `eq7`, `eq7-8_along`.
    pub fn id(self) -> &'static str {
        match self {
            Check::Eq7 => "eq7",
            Check::Eq8 => "eq8",
            Check::Eq9 => "eq9",
            Check::Eq10 => "eq10",
            Check::ClosureAlong => "eq7-8_along",
            Check::ArmAlong => "eq9_along",
        }
    }

    /// What the check demands, in words.
    pub fn formula(self) -> &'static str {
        match self {
            Check::Eq7 => "Eq 7 as printed: 2 l1 > h2 + h4 (at 0 deg)",
            Check::Eq8 => "Eq 8 as printed: 2 l1 > |AC| (at 90 deg)",
            Check::Eq9 => "Eq 9 as printed: r1 + r2 > |AC| (at 90 deg)",
            Check::Eq10 => "Eq 10: h1 > h2 or h3 > h4",
            Check::ClosureAlong => "Eqs 7-8 along theta: 2 l1 > |AC(theta)| (the links close)",
            Check::ArmAlong => {
                "Eq 9 along theta: O1 off line AC on the measuring side (no dead point)"
            }
        }
    }

    /// The core constraint this is the printed form of, if any.
    pub fn printed(self) -> Option<Constraint> {
        match self {
            Check::Eq7 => Some(Constraint::Eq7),
            Check::Eq8 => Some(Constraint::Eq8),
            Check::Eq9 => Some(Constraint::Eq9),
            Check::Eq10 => Some(Constraint::Eq10),
            Check::ClosureAlong | Check::ArmAlong => None,
        }
    }
}

impl fmt::Display for Check {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.formula())
    }
}

/// The along-theta margins at one flexion angle, mm (positive: satisfied).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThetaMargins {
    /// `2 l1 - |AC(theta)|`, mm.
    pub closure_margin_mm: f64,
    /// Signed distance from O1 to line AC, mm (= torque per newton).
    pub arm_margin_mm: f64,
}

impl ThetaMargins {
    /// The margins of `linkage` at `theta`.
    pub fn at(linkage: &Linkage, theta: Angle) -> Self {
        ThetaMargins {
            closure_margin_mm: linkage.closure_margin_mm(theta),
            arm_margin_mm: linkage.arm_mm(theta),
        }
    }

    /// Whether both exceed [`MARGIN_TOLERANCE_MM`].
    pub fn hold(&self) -> bool {
        self.closure_margin_mm > MARGIN_TOLERANCE_MM && self.arm_margin_mm > MARGIN_TOLERANCE_MM
    }
}

/// A check failing over the flexion angles `from..=to` (`from == to` for the
/// printed forms evaluated at one angle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Violation {
    /// Which check.
    pub check: Check,
    /// First failing angle.
    pub from: Angle,
    /// Last failing angle.
    pub to: Angle,
    /// The most negative margin over the span, mm.
    pub worst_margin_mm: f64,
}

/// Every violation of Eqs 7-10 for `geometry` over `grid`, in both forms.
///
/// Printed forms: Eq 7 is reported at 0 deg, Eqs 8-9 at 90 deg, Eq 10 over the
/// whole grid. Along-theta forms: each maximal run of failing grid angles,
/// with its ends refined by bisection to 1e-9 deg between the last passing
/// and the first failing grid angle.
pub fn violations(geometry: &Geometry, grid: &ThetaGrid) -> Vec<Violation> {
    let mut out = Vec::new();
    let report = ConstraintReport::of(geometry);
    for check in [Check::Eq7, Check::Eq8, Check::Eq9, Check::Eq10] {
        let Some(c) = check.printed() else { continue };
        if report.holds(c) {
            continue;
        }
        let (from, to) = match check {
            Check::Eq7 => (Angle::ZERO, Angle::ZERO),
            Check::Eq8 | Check::Eq9 => (Angle::RIGHT, Angle::RIGHT),
            _ => (grid.from(), grid.to()),
        };
        out.push(Violation {
            check,
            from,
            to,
            worst_margin_mm: report.margin_mm(c),
        });
    }
    let linkage = Linkage::new(geometry);
    let margin = |check: Check, theta: Angle| match check {
        Check::ClosureAlong => linkage.closure_margin_mm(theta),
        _ => linkage.arm_mm(theta),
    };
    let points = grid.points();
    for check in [Check::ClosureAlong, Check::ArmAlong] {
        let fails = |t: Angle| margin(check, t) <= MARGIN_TOLERANCE_MM;
        let mut i = 0;
        while i < points.len() {
            if !fails(points[i]) {
                i += 1;
                continue;
            }
            let start = i;
            let mut worst = margin(check, points[i]);
            while i + 1 < points.len() && fails(points[i + 1]) {
                i += 1;
                worst = worst.min(margin(check, points[i]));
            }
            let from = if start == 0 {
                points[0]
            } else {
                boundary(points[start - 1], points[start], &fails)
            };
            let to = if i + 1 == points.len() {
                points[i]
            } else {
                boundary(points[i + 1], points[i], &fails)
            };
            out.push(Violation {
                check,
                from,
                to,
                worst_margin_mm: worst,
            });
            i += 1;
        }
    }
    out
}

/// Bisects between a passing angle `good` and a failing angle `bad` for the
/// failing end of the boundary (to 1e-9 deg).
fn boundary(good: Angle, bad: Angle, fails: &impl Fn(Angle) -> bool) -> Angle {
    let (mut g, mut b) = (good.rad(), bad.rad());
    let tol = 1e-9_f64.to_radians();
    while (g - b).abs() > tol {
        let m = 0.5 * (g + b);
        if fails(Angle::from_rad(m)) {
            b = m;
        } else {
            g = m;
        }
    }
    Angle::from_rad(b)
}

/// Whether every along-theta check holds with `margin_mm` at every grid angle
/// and every printed form holds (the optimiser's feasibility test, spelled out
/// for callers that want to verify a design).
pub fn all_hold(geometry: &Geometry, grid: &ThetaGrid, margin_mm: f64) -> bool {
    if !ConstraintReport::of(geometry).all_hold() {
        return false;
    }
    let linkage = Linkage::new(geometry);
    let m = margin_mm.max(MARGIN_TOLERANCE_MM);
    grid.points()
        .into_iter()
        .all(|t| linkage.closure_margin_mm(t) >= m - 1e-9 && linkage.arm_mm(t) >= m - 1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_presets_geometry_passes_everything() {
        let g = Geometry::new(30.0, [15.0, 10.0, 15.0, 10.0]);
        assert!(violations(&g, &ThetaGrid::paper()).is_empty());
    }

    #[test]
    fn phi_below_90_passes_the_printed_forms_but_has_a_dead_point_inside_the_range() {
        // beta2 = atan(15/10) = 56.31 deg, beta3 = atan(5/10) = 26.57 deg: phi = 82.87 deg.
        let g = Geometry::new(30.0, [15.0, 10.0, 5.0, 10.0]);
        assert!(ConstraintReport::of(&g).all_hold(), "paper's forms pass");
        let v = violations(&g, &ThetaGrid::paper());
        assert_eq!(v.len(), 1, "{v:?}");
        assert_eq!(v[0].check, Check::ArmAlong);
        let phi = g.identifiable().phi.deg();
        assert!(
            (v[0].from.deg() - phi).abs() < 1e-6,
            "{} vs {phi}",
            v[0].from.deg()
        );
        assert!((v[0].to.deg() - 90.0).abs() < 1e-12);
    }

    #[test]
    fn too_short_links_fail_closure_from_where_ac_reaches_2_l1() {
        // |AC(90)| = sqrt(25^2 + 25^2) = 35.36 mm > 2 * 17 = 34 mm.
        let g = Geometry::new(17.0, [15.0, 10.0, 15.0, 10.0]);
        let v = violations(&g, &ThetaGrid::paper());
        let eq8 = v.iter().find(|v| v.check == Check::Eq8).unwrap();
        assert!((eq8.worst_margin_mm - (34.0 - 25.0_f64.hypot(25.0))).abs() < 1e-9);
        let c = v.iter().find(|v| v.check == Check::ClosureAlong).unwrap();
        // The boundary is where |AC(theta)| = 34 mm exactly.
        let l = Linkage::new(&g);
        assert!((l.ac_mm(c.from) - 34.0).abs() < 1e-6);
        assert!((c.to.deg() - 90.0).abs() < 1e-12);
    }
}
