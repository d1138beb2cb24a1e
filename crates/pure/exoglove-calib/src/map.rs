//! The ruler-prior estimator: maximum a posteriori over `h1..h4`.
//!
//! The postures determine `(r1, r2, phi)` only, and with four of them the
//! least-squares fit has one degree of freedom left to absorb placement
//! error. The ruler values `n` of h1..h4 (each off by N(0, sd_ruler)) are
//! independent information about the same linkage. With the noise model
//! known, the posterior of `h` is, up to a constant,
//!
//! ```text
//! J(h) = sum_i (theta(alpha_i; h) - theta_block_i)^2 / sd_i^2
//!      + sum_k (h_k - n_k)^2 / sd_ruler^2
//! sd_i^2 = sd_placement^2 + (sd_sensor^2 / samples) (d theta / d alpha)_i^2
//! ```
//!
//! (sensor noise on alpha is mapped to theta through the slope of the
//! model at the posture). [`fit()`] minimises `J` by Levenberg-Marquardt in
//! the four `h`, projected into the bounds, started from the member of the
//! unconstrained least-squares family nearest to the ruler values. The prior
//! makes the four-dimensional problem well posed even though the data fix only
//! three combinations. It uses the placement, sensor and ruler sds of the
//! setting: a user states them as the noise model of the protocol.
//!
//! Relations and Eqs 7-10 are not imposed by [`fit()`]; [`crate::Method::Map`]
//! (through [`crate::calibrate_joint`]) keeps the MAP `h` when it satisfies
//! them, and otherwise returns the member of its `(r1, r2, phi)` family
//! nearest to the ruler values that does.

use crate::Bounds;
use crate::fit::{self, levenberg_marquardt, theta_and_grad};
use exoglove_core::{Angle, Identifiable};

/// The noise model the estimator weighs with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapWeights {
    /// Placement sd, rad.
    pub placement_rad: f64,
    /// Sensor sd of the posture's combined alpha, rad (sd / sqrt(samples)).
    pub alpha_rad: f64,
    /// Ruler sd, mm.
    pub ruler_mm: f64,
}

/// Floors keep the weights finite when a noise is zero.
const SD_FLOOR_RAD: f64 = 1e-6;
const SD_FLOOR_MM: f64 = 1e-4;

/// `|d theta / d alpha|` of `(r1, r2, phi)` at `AC^2 = d`.
fn slope(id: &Identifiable, alpha: f64) -> Option<f64> {
    let (r1, r2, l1) = (id.r1_mm, id.r2_mm, id.l1_mm);
    let d = fit::ac2(l1, Angle::from_rad(alpha));
    let g = (r1 * r1 + r2 * r2 - d) / (2.0 * r1 * r2);
    (g.abs() < 1.0).then(|| (l1 * l1 * alpha.sin() / (r1 * r2 * (1.0 - g * g).sqrt())).abs())
}

/// The family member of `id` nearest to `n` (closed form: the distance is a
/// sinusoid in beta2).
fn nearest_member(id: &Identifiable, n: &[f64; 4]) -> [f64; 4] {
    let (r1, r2, phi) = (id.r1_mm, id.r2_mm, id.phi.rad());
    let (sp, cp) = phi.sin_cos();
    // h(b) . n = r1 (n1 sin b + n2 cos b) + r2 (n3 sin(phi - b) + n4 cos(phi - b))
    let u = r1 * n[1] + r2 * (n[2] * sp + n[3] * cp); // coefficient of cos b
    let v = r1 * n[0] + r2 * (-n[2] * cp + n[3] * sp); // coefficient of sin b
    let b = v.atan2(u);
    id.member(Angle::from_rad(b)).h_mm
}

/// MAP estimate of `h` from block angles `t` (rad), combined alphas
/// `alpha` (rad), ruler values `ruler_mm`, inside `bounds`. Returns `h` and
/// its `(r1, r2, phi)`, or `None` if no start point is in reach.
pub fn fit(
    l1_mm: f64,
    t: &[f64],
    alpha: &[f64],
    ruler_mm: &[f64; 4],
    bounds: &Bounds,
    w: &MapWeights,
) -> Option<([f64; 4], Identifiable)> {
    fit_from(l1_mm, t, alpha, ruler_mm, bounds, w, None)
}

/// [`fit()`] started from `start_mm` when given (e.g. the certified
/// least-squares optimum inside bounds and relations, which a projected
/// Levenberg-Marquardt started outside them can miss), else from the
/// unconstrained least-squares member nearest the ruler values.
pub fn fit_from(
    l1_mm: f64,
    t: &[f64],
    alpha: &[f64],
    ruler_mm: &[f64; 4],
    bounds: &Bounds,
    w: &MapWeights,
    start_mm: Option<[f64; 4]>,
) -> Option<([f64; 4], Identifiable)> {
    let d: Vec<f64> = alpha
        .iter()
        .map(|a| fit::ac2(l1_mm, Angle::from_rad(*a)))
        .collect();
    let project = |h: &mut [f64; 4]| {
        for (x, (lo, hi)) in h.iter_mut().zip(&bounds.h_mm) {
            *x = x.clamp(lo.max(1e-6), *hi);
        }
    };
    let start_id = match start_mm {
        Some(h) => Some(exoglove_core::Geometry::new(l1_mm, h).identifiable()),
        None => fit::lsq_identifiable(l1_mm, t, &d),
    };
    let x0 = match (start_mm, &start_id) {
        (Some(h), _) => h,
        (None, Some(id)) => nearest_member(id, ruler_mm),
        (None, None) => *ruler_mm,
    };
    // Weights from the start model's slope (or the placement sd alone).
    let sd: Vec<f64> = alpha
        .iter()
        .map(|a| {
            let k = start_id
                .as_ref()
                .and_then(|id| slope(id, *a))
                .unwrap_or(0.0);
            (w.placement_rad.powi(2) + (w.alpha_rad * k).powi(2))
                .sqrt()
                .max(SD_FLOOR_RAD)
        })
        .collect();
    let sr = w.ruler_mm.max(SD_FLOOR_MM);
    let eval = |h: &[f64; 4], r: &mut Vec<f64>, jac: &mut Vec<[f64; 4]>| {
        r.clear();
        jac.clear();
        let [h1, h2, h3, h4] = *h;
        let (r1, r2) = (h1.hypot(h2), h3.hypot(h4));
        if r1 <= 0.0 || r2 <= 0.0 {
            return false;
        }
        let phi = h1.atan2(h2) + h3.atan2(h4);
        // d(r1, r2, phi) / d h
        let dr1 = [h1 / r1, h2 / r1, 0.0, 0.0];
        let dr2 = [0.0, 0.0, h3 / r2, h4 / r2];
        let dphi = [
            h2 / (r1 * r1),
            -h1 / (r1 * r1),
            h4 / (r2 * r2),
            -h3 / (r2 * r2),
        ];
        for ((ti, di), si) in t.iter().zip(&d).zip(&sd) {
            let Some((th, g)) = theta_and_grad(r1, r2, phi, *di) else {
                return false;
            };
            r.push((th - ti) / si);
            let mut row = [0.0; 4];
            for (k, x) in row.iter_mut().enumerate() {
                *x = (g[0] * dr1[k] + g[1] * dr2[k] + g[2] * dphi[k]) / si;
            }
            jac.push(row);
        }
        for k in 0..4 {
            r.push((h[k] - ruler_mm[k]) / sr);
            let mut row = [0.0; 4];
            row[k] = 1.0 / sr;
            jac.push(row);
        }
        true
    };
    let h = levenberg_marquardt(x0, eval, project, 200)
        .or_else(|| levenberg_marquardt(*ruler_mm, eval, project, 200))?;
    let id = exoglove_core::Geometry::new(l1_mm, h).identifiable();
    Some((h, id))
}

#[cfg(test)]
mod tests {
    use super::*;
    use exoglove_core::{Geometry, JointModel};

    #[test]
    fn nearest_member_is_nearest() {
        let id = Geometry::PAPER_INDEX_PIP.identifiable();
        let n = [23.0, 6.0, 24.0, 12.0];
        let best = nearest_member(&id, &n);
        let dist = |h: [f64; 4]| h.iter().zip(&n).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
        for i in 0..=1000 {
            let b = Angle::from_rad(f64::from(i) * 1e-3 * core::f64::consts::PI - 0.5);
            assert!(dist(id.member(b).h_mm) >= dist(best) - 1e-9);
        }
    }

    #[test]
    fn exact_postures_and_exact_ruler_give_the_truth() {
        let g = Geometry::PAPER_INDEX_PIP;
        let m = JointModel::new("pip", &g).unwrap();
        let t: Vec<f64> = [0.0f64, 30.0, 60.0, 90.0]
            .iter()
            .map(|d| d.to_radians())
            .collect();
        let a: Vec<f64> = t
            .iter()
            .map(|x| m.alpha(Angle::from_rad(*x)).unwrap().rad())
            .collect();
        let w = MapWeights {
            placement_rad: 0.5f64.to_radians(),
            alpha_rad: 0.03f64.to_radians(),
            ruler_mm: 1.0,
        };
        let (h, _) = fit(30.0, &t, &a, &g.h_mm, &Bounds::PAPER_INDEX_PIP, &w).unwrap();
        for k in 0..4 {
            assert!((h[k] - g.h_mm[k]).abs() < 1e-6, "{h:?}");
        }
    }
}
