//! The tables of a sweep ([`SWEEP_HEADER`], [`sweep_rows`]: one row per
//! curve and grid angle) and of a Pareto front ([`FRONT_HEADER`],
//! [`front_rows`]: one row per design), as text cells. Writing them (as
//! CSV, into files) is the caller's job.
//!
//! Angles are degrees; a value the model does not define at an angle (the
//! linkage does not reach it, or k is singular) is an empty cell.

use super::DesignReport;
use crate::optimize::Front;
use crate::sweep::{Curve, SweepPoint};

/// The columns of [`sweep_rows`].
pub const SWEEP_HEADER: [&str; 15] = [
    "curve",
    "label",
    "l1_mm",
    "h1_mm",
    "h2_mm",
    "h3_mm",
    "h4_mm",
    "theta_deg",
    "alpha_deg",
    "k",
    "torque_per_newton_nmm",
    "closure_margin_mm",
    "arm_margin_mm",
    "ok",
    "fails",
];

/// The columns of [`front_rows`].
pub const FRONT_HEADER: [&str; 13] = [
    "rank",
    "l1_mm",
    "h1_mm",
    "h2_mm",
    "h3_mm",
    "h4_mm",
    "min_k",
    "theta_at_min_k_deg",
    "min_torque_per_newton_nmm",
    "theta_at_min_torque_deg",
    "size_mm",
    "alpha_from_deg",
    "alpha_to_deg",
];

/// One row per curve (numbered from 1) and grid angle: the geometry (its
/// lengths as given), alpha, k, the torque per newton, the along-theta
/// margins, and the checks failing at that angle (`eq7;eq10`).
pub fn sweep_rows(curves: &[Curve]) -> Vec<[String; 15]> {
    curves
        .iter()
        .enumerate()
        .flat_map(|(i, c)| c.points.iter().map(move |p| sweep_row(i + 1, c, p)))
        .collect()
}

fn sweep_row(n: usize, c: &Curve, p: &SweepPoint) -> [String; 15] {
    let opt = |v: Option<f64>| v.map(|v| format!("{v:.9}")).unwrap_or_default();
    let g = &c.geometry;
    let t = p.theta.rad();
    // The checks failing at this angle (their flexion ranges hold it).
    let fails: Vec<&str> = c
        .violations
        .iter()
        .filter(|v| t >= v.from.rad() - 1e-12 && t <= v.to.rad() + 1e-12)
        .map(|v| v.check.id())
        .collect();
    // Lengths in their shortest round-trip form: 25, 22.4364 as given.
    let [h1, h2, h3, h4] = g.h_mm.map(|v| v.to_string());
    [
        n.to_string(),
        c.label.clone(),
        g.l1_mm.to_string(),
        h1,
        h2,
        h3,
        h4,
        format!("{:.6}", p.theta.deg()),
        opt(p.alpha.map(|a| a.deg())),
        opt(p.k),
        opt(p.torque_per_newton_nmm),
        format!("{:.9}", p.margins.closure_margin_mm),
        format!("{:.9}", p.margins.arm_margin_mm),
        p.ok.to_string(),
        fails.join(";"),
    ]
}

/// One row per design of `front`, ranked from 1 in the front's order (by
/// increasing size): its lengths, objectives and alpha range.
pub fn front_rows(front: &Front) -> Vec<[String; 13]> {
    front
        .designs
        .iter()
        .enumerate()
        .map(|(i, d)| front_row(&DesignReport::new(i + 1, d)))
        .collect()
}

fn front_row(r: &DesignReport) -> [String; 13] {
    [
        r.rank.to_string(),
        format!("{:.6}", r.l1_mm),
        format!("{:.6}", r.h_mm[0]),
        format!("{:.6}", r.h_mm[1]),
        format!("{:.6}", r.h_mm[2]),
        format!("{:.6}", r.h_mm[3]),
        format!("{:.9}", r.min_k),
        format!("{:.3}", r.theta_at_min_k.deg()),
        format!("{:.9}", r.min_torque_per_newton_nmm),
        format!("{:.3}", r.theta_at_min_torque.deg()),
        format!("{:.6}", r.size_mm),
        format!("{:.4}", r.alpha_from.deg()),
        format!("{:.4}", r.alpha_to.deg()),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::{self, SearchSpec};
    use crate::{ThetaGrid, sweep};
    use exoglove_core::{Angle, Geometry};

    fn grid() -> ThetaGrid {
        ThetaGrid::new(Angle::ZERO, Angle::RIGHT, Angle::from_deg(30.0)).unwrap()
    }

    #[test]
    fn a_row_per_curve_and_angle_empty_where_undefined() {
        let good = Geometry {
            l1_mm: 25.0,
            h_mm: [15.0, 10.0, 15.0, 10.0],
        };
        let bad = Geometry {
            l1_mm: 10.0,
            h_mm: [5.0, 40.0, 5.0, 40.0],
        };
        let curves = [
            sweep("l1 = 25 mm", &good, &grid()).unwrap(),
            sweep("unreachable", &bad, &grid()).unwrap(),
        ];
        let rows = sweep_rows(&curves);
        assert_eq!(rows.len(), 2 * 4);
        for row in &rows {
            assert_eq!(row.len(), SWEEP_HEADER.len());
        }
        // Lengths as given, theta to 1e-6 deg, the torque and the margins
        // to 1e-9 (the figures of the golden fig4.csv at 0 deg).
        assert_eq!(
            rows[0][..8],
            ["1", "l1 = 25 mm", "25", "15", "10", "15", "10", "0.000000"]
        );
        assert_eq!(
            rows[0][10..],
            ["15.000000000", "30.000000000", "15.000000000", "true", ""]
        );
        assert_eq!(rows[1][7], "30.000000");
        // A linkage that never closes: no alpha, k or torque, and the
        // checks that fail at the angle.
        assert_eq!(rows[4][..3], ["2", "unreachable", "10"]);
        assert_eq!(rows[4][8..11], ["", "", ""]);
        assert_eq!(rows[4][13..], ["false", "eq7;eq10;eq7-8_along"]);
    }

    #[test]
    fn a_row_per_design_ranked_in_the_front_order() {
        let spec = SearchSpec::paper_pip();
        let design = |h_mm| optimize::evaluate(h_mm, &spec).unwrap();
        let front = Front {
            designs: vec![
                design([20.0, 5.0, 20.0, 7.0]),
                design([22.5, 6.0, 24.0, 9.0]),
            ],
            evaluated: 2,
            feasible: 2,
        };
        let rows = front_rows(&front);
        assert_eq!(rows.len(), 2);
        for row in &rows {
            assert_eq!(row.len(), FRONT_HEADER.len());
        }
        assert_eq!((rows[0][0].as_str(), rows[1][0].as_str()), ("1", "2"));
        assert_eq!(
            rows[1][2..6],
            ["22.500000", "6.000000", "24.000000", "9.000000"]
        );
        let d = &front.designs[1];
        assert_eq!(rows[1][1], format!("{:.6}", d.geometry.l1_mm));
        assert_eq!(rows[1][6], format!("{:.9}", d.objectives.min_k));
        assert_eq!(
            rows[1][7],
            format!("{:.3}", d.objectives.theta_at_min_k.deg())
        );
        assert_eq!(rows[1][12], format!("{:.4}", d.alpha_to.deg()));
    }
}
