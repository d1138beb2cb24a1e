//! Random four-posture joints for benchmarks and checks, drawn from a seed
//! the caller gives (ChaCha8, so the same seed gives the same joints on
//! every machine).
//!
//! The distribution ([`random_joints`]) is the hard case of the certified
//! solver: noisy joints whose bounds sit 2..6 mm around the true `h` and
//! whose relations are the true order, so the optimum often lies where a
//! bound and a relation meet.
//!
//! ```
//! use exoglove_calib::testing::{calibration_file_text, random_joints};
//! use exoglove_calib::parse_calibration_file;
//!
//! let joints = random_joints(7, 3);
//! assert_eq!(joints, random_joints(7, 3)); // the seed decides everything
//! let file = parse_calibration_file(&calibration_file_text(&joints))?;
//! let (read, drawn) = (&file.joints[2].problem, &joints[2]);
//! assert_eq!((read.l1_mm, read.bounds, &read.relations), (drawn.l1_mm, drawn.bounds, &drawn.relations));
//! let a = |p: &exoglove_calib::JointProblem| p.postures[3].alpha_samples[0].rad();
//! assert!((a(read) - a(drawn)).abs() < 1e-15); // degrees in the text, to the last bit or two
//! # Ok::<(), exoglove_calib::CalibError>(())
//! ```

use crate::problem::{Bounds, HParam, JointProblem, Posture, Relation};
use core::fmt::Write as _;
use exoglove_core::{Angle, Geometry, JointModel};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The block angles of the postures, deg.
pub const BLOCKS_DEG: [f64; 4] = [0.0, 30.0, 60.0, 90.0];

/// `n` random joints from `seed`, each drawn independently as follows:
///
/// * `l1` uniform in {25, 30, 35} mm;
/// * true `h1`, `h3` uniform in 15..30 mm, `h2` in 5..24 mm, `h4` in
///   5..18 mm, redrawn until the linkage is valid and Eqs 7-10 hold;
/// * bounds on each `h`: the true value minus a distance uniform in 2..6 mm
///   (not below 0) to the true value plus another such distance;
/// * relations: the true order of `h1`/`h3` and of `h2`/`h4`;
/// * block placement error: an sd uniform in 0.3..1.0 deg per joint, and at
///   each of the blocks 0, 30, 60, 90 deg the finger sits at the block angle
///   plus a normal error of that sd; sensor noise: normal, sd 0.1 deg, added
///   to the alpha of that true angle; one alpha per posture (the joint is
///   redrawn if a true angle is out of the linkage's reach).
///
/// Names are `j0.pip`, `j1.pip`, ... (labels, not joints of a hand).
pub fn random_joints(seed: u64, n: usize) -> Vec<JointProblem> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|k| random_joint(&mut rng, k)).collect()
}

/// One joint of [`random_joints`], named `j{k}.pip`.
fn random_joint(rng: &mut ChaCha8Rng, k: usize) -> JointProblem {
    loop {
        let l1 = [25.0, 30.0, 35.0][rng.random_range(0..3)];
        let h = [
            rng.random_range(15.0..30.0),
            rng.random_range(5.0..24.0),
            rng.random_range(15.0..30.0),
            rng.random_range(5.0..18.0),
        ];
        let g = Geometry::new(l1, h);
        let Ok(model) = JointModel::new("j", &g) else {
            continue;
        };
        if !g.constraints().all_hold() {
            continue;
        }
        let bounds = Bounds {
            h_mm: core::array::from_fn(|i| {
                let below = rng.random_range(2.0..6.0);
                let above = rng.random_range(2.0..6.0);
                ((h[i] - below).max(0.0), h[i] + above)
            }),
        };
        let order = |a: HParam, b: HParam| {
            if h[a.index()] < h[b.index()] {
                Relation { lhs: a, rhs: b }
            } else {
                Relation { lhs: b, rhs: a }
            }
        };
        let relations = vec![order(HParam::H1, HParam::H3), order(HParam::H2, HParam::H4)];
        let sd_place = rng.random_range(0.3..1.0);
        let mut postures = Vec::with_capacity(BLOCKS_DEG.len());
        for t in BLOCKS_DEG {
            let truth = t + sd_place * normal(rng);
            let noise = 0.1 * normal(rng);
            let Ok(a) = model.alpha(Angle::from_deg(truth)) else {
                break;
            };
            postures.push(Posture {
                theta: Angle::from_deg(t),
                alpha_samples: vec![Angle::from_deg(a.deg() + noise)],
            });
        }
        if postures.len() < BLOCKS_DEG.len() {
            continue;
        }
        return JointProblem {
            name: format!("j{k}.pip"),
            l1_mm: l1,
            postures,
            bounds,
            relations,
            nominal_mm: None,
        };
    }
}

/// A standard normal deviate (Box-Muller on two uniforms).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u: f64 = 1.0 - rng.random_range(0.0..1.0); // in (0, 1]
    let v: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u.ln()).sqrt() * (core::f64::consts::TAU * v).cos()
}

/// The calibration file (TOML) holding `joints`, lengths written so that
/// they read back to the same `f64`, angles in degrees to the shortest
/// decimal of their degree value (so back to within an ulp or two).
pub fn calibration_file_text(joints: &[JointProblem]) -> String {
    let mut out = String::new();
    for j in joints {
        let rel: Vec<String> = j.relations.iter().map(|r| format!("\"{r}\"")).collect();
        let b = &j.bounds.h_mm;
        let _ = writeln!(
            out,
            "[[joint]]\nname = \"{}\"\nl1_mm = {:?}",
            j.name, j.l1_mm
        );
        let _ = writeln!(out, "relations = [{}]", rel.join(", "));
        let _ = writeln!(
            out,
            "bounds_mm = {{ h1 = [{:?}, {:?}], h2 = [{:?}, {:?}], h3 = [{:?}, {:?}], h4 = [{:?}, {:?}] }}",
            b[0].0, b[0].1, b[1].0, b[1].1, b[2].0, b[2].1, b[3].0, b[3].1
        );
        let ps: Vec<String> = j
            .postures
            .iter()
            .map(|p| {
                let a: Vec<String> = p
                    .alpha_samples
                    .iter()
                    .map(|a| format!("{:?}", a.deg()))
                    .collect();
                format!(
                    "{{ theta_deg = {:?}, alpha_deg = [{}] }}",
                    p.theta.deg(),
                    a.join(", ")
                )
            })
            .collect();
        let _ = writeln!(out, "posture = [ {} ]\n", ps.join(", "));
    }
    out
}
