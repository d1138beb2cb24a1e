//! The input of a joint calibration: postures, bounds, relations, options.

use crate::error::CalibError;
use crate::samples::{self, CombinedPosture};
use exoglove_core::Angle;

/// One of the four calibrating parameters of Eq 11.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum HParam {
    /// `h1`.
    H1,
    /// `h2`.
    H2,
    /// `h3`.
    H3,
    /// `h4`.
    H4,
}

impl HParam {
    /// All four, in order.
    pub const ALL: [HParam; 4] = [HParam::H1, HParam::H2, HParam::H3, HParam::H4];

    /// Index into `[h1, h2, h3, h4]`.
    pub fn index(self) -> usize {
        match self {
            HParam::H1 => 0,
            HParam::H2 => 1,
            HParam::H3 => 2,
            HParam::H4 => 3,
        }
    }

    /// `h1`, `h2`, `h3` or `h4`.
    pub fn name(self) -> &'static str {
        ["h1", "h2", "h3", "h4"][self.index()]
    }

    /// Parses `h1`..`h4` (case-insensitive, surrounding blanks ignored).
    pub fn parse(s: &str) -> Option<HParam> {
        match s.trim().to_ascii_lowercase().as_str() {
            "h1" => Some(HParam::H1),
            "h2" => Some(HParam::H2),
            "h3" => Some(HParam::H3),
            "h4" => Some(HParam::H4),
            _ => None,
        }
    }
}

/// A strict relation `lhs < rhs` between two parameters (the paper's Eqs 13, 15).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Relation {
    /// The smaller one.
    pub lhs: HParam,
    /// The larger one.
    pub rhs: HParam,
}

impl Relation {
    /// Parses `"h1 < h3"` or `"h3 > h1"`. The reason is returned on failure.
    pub fn parse(text: &str) -> Result<Relation, &'static str> {
        let (a, b, flip) = if let Some((a, b)) = text.split_once('<') {
            (a, b, false)
        } else if let Some((a, b)) = text.split_once('>') {
            (a, b, true)
        } else {
            return Err("expected the form \"hA < hB\" (or \"hA > hB\")");
        };
        let b = b.strip_prefix('=').map_or(b, |_| "");
        let (Some(a), Some(b)) = (HParam::parse(a), HParam::parse(b)) else {
            return Err("each side must name one of h1, h2, h3, h4 (strict < or > only)");
        };
        if a == b {
            return Err("a parameter cannot be compared with itself");
        }
        Ok(if flip {
            Relation { lhs: b, rhs: a }
        } else {
            Relation { lhs: a, rhs: b }
        })
    }

    /// Margin `rhs - lhs` for `h`, mm (positive: satisfied).
    pub fn margin_mm(&self, h_mm: &[f64; 4]) -> f64 {
        h_mm[self.rhs.index()] - h_mm[self.lhs.index()]
    }
}

impl core::fmt::Display for Relation {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{} < {}", self.lhs.name(), self.rhs.name())
    }
}

/// Closed bounds `[lo, hi]` on each of `h1..h4`, mm (Eqs 12, 14).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// `[(lo, hi); 4]` for h1..h4, mm.
    pub h_mm: [(f64, f64); 4],
}

impl Bounds {
    /// The paper's Eq 12 (index PIP).
    pub const PAPER_INDEX_PIP: Bounds = Bounds {
        h_mm: [(20.0, 30.0), (5.0, 12.0), (20.0, 30.0), (7.0, 15.0)],
    };
    /// The paper's Eq 14 (index MP).
    pub const PAPER_INDEX_MP: Bounds = Bounds {
        h_mm: [(24.99, 26.0), (20.0, 25.0), (25.0, 30.0), (10.0, 16.0)],
    };

    /// Whether `h` lies inside the (closed) bounds.
    pub fn contains(&self, h_mm: &[f64; 4]) -> bool {
        h_mm.iter()
            .zip(&self.h_mm)
            .all(|(h, (lo, hi))| *lo <= *h && *h <= *hi)
    }
}

/// One block posture: the block's known flexion angle and the link angles
/// read while the finger rests on it.
#[derive(Debug, Clone, PartialEq)]
pub struct Posture {
    /// The block angle (the true flexion), e.g. 0, 30, 60, 90 deg.
    pub theta: Angle,
    /// The alpha samples read on it (one or more); combined robustly.
    pub alpha_samples: Vec<Angle>,
}

/// Everything known about one joint before calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct JointProblem {
    /// Joint name, e.g. `index.pip`.
    pub name: String,
    /// Link length l1 = |AB| = |BC|, mm.
    pub l1_mm: f64,
    /// The block postures (at least 3 for `optimal` and `ga`).
    pub postures: Vec<Posture>,
    /// Bounds on h1..h4.
    pub bounds: Bounds,
    /// Strict relations between parameters (Eqs 13, 15).
    pub relations: Vec<Relation>,
    /// Optional ruler values of h1..h4, mm: the returned h is the equally
    /// good member nearest to them.
    pub nominal_mm: Option<[f64; 4]>,
}

/// What is minimised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Objective {
    /// The paper's `E_max`: the largest |theta error| over the postures.
    #[default]
    Minimax,
    /// The sum of squared theta errors.
    LeastSquares,
}

impl Objective {
    /// `minimax` or `lsq`.
    pub fn name(self) -> &'static str {
        match self {
            Objective::Minimax => "minimax",
            Objective::LeastSquares => "lsq",
        }
    }
}

/// Options of the paper's genetic algorithm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaOptions {
    /// Seed of the ChaCha8 generator (the CLI prints it).
    pub seed: u64,
    /// Population size.
    pub population: usize,
    /// Number of generations.
    pub generations: usize,
    /// SBX crossover probability.
    pub crossover_probability: f64,
    /// SBX distribution index.
    pub eta_crossover: f64,
    /// Polynomial mutation distribution index.
    pub eta_mutation: f64,
    /// Number of best individuals copied unchanged into the next generation.
    pub elites: usize,
    /// Early stop: end the run once the best individual (feasible before
    /// infeasible, then by objective, or by violation) has not improved for
    /// this many generations in a row (at least 1). `None` (the default, as
    /// in the paper) always runs `generations`. The result reports the
    /// generations actually run.
    pub stall_generations: Option<usize>,
}

impl GaOptions {
    /// The default seed.
    pub const DEFAULT_SEED: u64 = 2008;
}

impl Default for GaOptions {
    fn default() -> Self {
        GaOptions {
            seed: GaOptions::DEFAULT_SEED,
            population: 80,
            generations: 250,
            crossover_probability: 0.9,
            eta_crossover: 15.0,
            eta_mutation: 20.0,
            elites: 2,
            stall_generations: None,
        }
    }
}

/// The calibration method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Exact global optimum with a certificate (default).
    Optimal,
    /// The paper's real-coded genetic algorithm.
    Ga(GaOptions),
    /// The earlier two-posture method: h1, h3 from `nominal_mm`; h2, h4 from
    /// the postures at 0 and 90 deg.
    TwoPosture,
    /// Ruler values as a prior: maximum a posteriori over h1..h4 with the
    /// postures' theta errors and `nominal_mm` weighted by the stated noise
    /// ([`crate::map`]). Needs `nominal_mm` and 3 postures or more.
    Map(MapOptions),
}

/// The noise model [`Method::Map`] weighs the data with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapOptions {
    /// How far the finger sits off a block, one standard deviation.
    pub placement_sd: Angle,
    /// Sensor noise of one alpha sample, one standard deviation (divided by
    /// the square root of the samples kept per posture).
    pub sensor_sd: Angle,
    /// Error of one ruler value of `nominal_mm`, one standard deviation, mm.
    pub ruler_sd_mm: f64,
}

impl MapOptions {
    /// The reference protocol: 0.5 deg placement, 0.1 deg sensor noise,
    /// 1 mm ruler. The one statement of it: the defaults of the CLI's noise
    /// options and the noise of the live expected-error estimates.
    pub const REFERENCE: MapOptions = MapOptions {
        placement_sd: Angle::from_rad(0.5 * core::f64::consts::PI / 180.0),
        sensor_sd: Angle::from_rad(0.1 * core::f64::consts::PI / 180.0),
        ruler_sd_mm: 1.0,
    };
}

impl Method {
    /// `optimal`, `ga`, `two-posture` or `map`.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Optimal => "optimal",
            Method::Ga(_) => "ga",
            Method::TwoPosture => "two-posture",
            Method::Map(_) => "map",
        }
    }
}

/// Options shared by all methods.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// What to minimise (`optimal` and `ga`).
    pub objective: Objective,
    /// A posture whose samples (after outlier rejection) spread more than this
    /// is rejected: the finger moved.
    pub max_spread: Angle,
    /// Samples further than this many scaled MADs from the median are outliers.
    pub outlier_mads: f64,
    /// The branch and bound stops when the certified gap is below this.
    pub gap_tol: Angle,
    /// Budget of boxes for the branch and bound; when exhausted, the gap
    /// reached is reported honestly.
    pub max_boxes: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            objective: Objective::Minimax,
            max_spread: Angle::from_deg(1.0),
            outlier_mads: 3.0,
            // 1e-5 deg is far below any sensor's resolution; a tighter gap only
            // costs time where a relation is active (the bound converges at
            // first order there).
            gap_tol: Angle::from_deg(1e-5),
            max_boxes: 50_000,
        }
    }
}

/// Constraints hold with at least this margin (mm) in every result, so
/// that the strict relations and Eqs 7-10 hold strictly (the core demands
/// 1e-9 mm); it moves E_max by about 1e-6 deg at most.
pub const STRICT_MARGIN_MM: f64 = 1e-7;

/// A validated problem with its postures combined: the solvers' input.
#[derive(Debug, Clone)]
pub(crate) struct Prepared {
    pub name: String,
    pub l1_mm: f64,
    pub bounds: Bounds,
    pub relations: Vec<Relation>,
    pub nominal_mm: Option<[f64; 4]>,
    pub postures: Vec<CombinedPosture>,
    /// Block angles, rad.
    pub t: Vec<f64>,
    /// `AC^2 = (2 l1 sin(alpha/2))^2`, mm^2.
    pub d: Vec<f64>,
}

fn finite_len(joint: &str, field: String, v: f64, positive: bool) -> Result<(), CalibError> {
    let ok = v.is_finite() && if positive { v > 0.0 } else { v >= 0.0 };
    if ok {
        Ok(())
    } else {
        Err(CalibError::InvalidValue {
            joint: joint.to_owned(),
            field,
            value: v,
            requirement: if positive {
                "must be finite and > 0 mm".into()
            } else {
                "must be finite and >= 0 mm".into()
            },
        })
    }
}

impl JointProblem {
    /// Validates the problem and combines the samples of each posture.
    pub(crate) fn prepare(&self, opts: &Options) -> Result<Prepared, CalibError> {
        let j = self.name.as_str();
        finite_len(j, "l1_mm".into(), self.l1_mm, true)?;
        for (k, (lo, hi)) in self.bounds.h_mm.iter().enumerate() {
            let p = HParam::ALL[k].name();
            finite_len(j, format!("bounds_mm.{p}[0]"), *lo, false)?;
            finite_len(j, format!("bounds_mm.{p}[1]"), *hi, true)?;
            if hi - lo <= 2.0 * STRICT_MARGIN_MM {
                return Err(CalibError::Infeasible {
                    joint: j.to_owned(),
                    field: "bounds_mm",
                    detail: format!("{p}: lower bound {lo} mm is not below upper bound {hi} mm"),
                });
            }
        }
        if let Some(n) = &self.nominal_mm {
            for (k, v) in n.iter().enumerate() {
                finite_len(j, format!("nominal_mm[{k}]"), *v, false)?;
            }
        }
        if !(opts.max_spread.is_finite() && opts.max_spread.rad() > 0.0) {
            return Err(CalibError::InvalidValue {
                joint: j.to_owned(),
                field: "max_spread".into(),
                value: opts.max_spread.deg(),
                requirement: "must be finite and > 0 deg".into(),
            });
        }
        if !(opts.outlier_mads.is_finite() && opts.outlier_mads > 0.0) {
            return Err(CalibError::InvalidValue {
                joint: j.to_owned(),
                field: "outlier_mads".into(),
                value: opts.outlier_mads,
                requirement: "must be finite and > 0".into(),
            });
        }
        let mut postures = Vec::with_capacity(self.postures.len());
        for (i, p) in self.postures.iter().enumerate() {
            if !p.theta.is_finite() {
                return Err(CalibError::InvalidValue {
                    joint: j.to_owned(),
                    field: format!("posture[{i}].theta_deg"),
                    value: p.theta.deg(),
                    requirement: "must be a finite angle".into(),
                });
            }
            if p.theta.rad().abs() > core::f64::consts::PI {
                return Err(CalibError::InvalidValue {
                    joint: j.to_owned(),
                    field: format!("posture[{i}].theta_deg"),
                    value: p.theta.deg(),
                    requirement: "must lie in [-180, 180] deg".into(),
                });
            }
            postures.push(samples::combine(j, i, p, opts)?);
        }
        for i in 0..postures.len() {
            for k in i + 1..postures.len() {
                if (postures[i].theta.rad() - postures[k].theta.rad()).abs() < 1e-9 {
                    return Err(CalibError::DuplicateBlockAngle {
                        joint: j.to_owned(),
                        first: i,
                        second: k,
                        theta_deg: postures[i].theta.deg(),
                    });
                }
            }
        }
        let t: Vec<f64> = postures.iter().map(|p| p.theta.rad()).collect();
        let d: Vec<f64> = postures
            .iter()
            .map(|p| {
                let ac = 2.0 * self.l1_mm * (p.alpha.rad() * 0.5).sin();
                ac * ac
            })
            .collect();
        // Reach: every linkage inside the bounds has |r1 - r2| <= |AC| <= r1 + r2.
        let b = &self.bounds.h_mm;
        let (r1lo, r1hi) = (b[0].0.hypot(b[1].0), b[0].1.hypot(b[1].1));
        let (r2lo, r2hi) = (b[2].0.hypot(b[3].0), b[2].1.hypot(b[3].1));
        let ac_max = (r1hi + r2hi).min(2.0 * self.l1_mm);
        let ac_min = (r1lo - r2hi).max(r2lo - r1hi).max(0.0);
        for (i, p) in postures.iter().enumerate() {
            let ac = d[i].sqrt();
            if ac > ac_max || ac < ac_min {
                return Err(CalibError::AlphaOutOfReach {
                    joint: j.to_owned(),
                    posture: i,
                    alpha_deg: p.alpha.deg(),
                    ac_mm: ac,
                    min_mm: ac_min,
                    max_mm: ac_max,
                });
            }
        }
        Ok(Prepared {
            name: self.name.clone(),
            l1_mm: self.l1_mm,
            bounds: self.bounds,
            relations: self.relations.clone(),
            nominal_mm: self.nominal_mm,
            postures,
            t,
            d,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relations_parse_both_ways() {
        let r = Relation::parse("h1 < h3").unwrap();
        assert_eq!((r.lhs, r.rhs), (HParam::H1, HParam::H3));
        let r = Relation::parse(" H4>h2 ").unwrap();
        assert_eq!((r.lhs, r.rhs), (HParam::H2, HParam::H4));
        assert!(Relation::parse("h1 < h1").is_err());
        assert!(Relation::parse("h1 < x3").is_err());
        assert!(Relation::parse("h1 <= h3").is_err());
        assert!(Relation::parse("h1 = h3").is_err());
    }
}
