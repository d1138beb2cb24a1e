//! The calibration methods compared: an estimator and the block angles it
//! uses.
//!
//! Named methods (the paper's, and the protocols of the reference figures):
//!
//! | id | estimator | blocks, deg |
//! |---|---|---|
//! | `optimal` | exact minimax, bounds + relations + Eqs 7-10 (the engine's default) | 0/30/60/90 |
//! | `optimal-lsq` | exact least squares, same constraints | 0/30/60/90 |
//! | `ga` | the paper's genetic algorithm (minimax) | 0/30/60/90 |
//! | `three-posture` | exact fit (least squares) | 0/30/60 |
//! | `two-posture` | h1, h3 by ruler, h2, h4 from two postures | 0/90 |
//! | `seven-posture` | least squares | 0/15/.../90 |
//! | `N-posture` | least squares | N evenly spaced over 0..90 |
//! | `ruler-map` | least squares with the ruler values as a prior ([`crate::map`]) | 0/30/60/90 |
//!
//! and any estimator on any blocks as `ESTIMATOR@A/B/C/...` with the
//! estimator one of `minimax`, `lsq`, `ga`, `map`, `two-posture`, e.g.
//! `map@0/25/60/90`.

use crate::error::EvalError;
use exoglove_core::Angle;

/// How the postures are turned into a calibration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Estimator {
    /// `exoglove_calib` `Method::Optimal`, minimax objective.
    Minimax,
    /// `exoglove_calib` `Method::Optimal`, least-squares objective.
    LeastSquares,
    /// `exoglove_calib` `Method::Ga` (minimax), seeded per trial.
    Ga,
    /// `exoglove_calib` `Method::TwoPosture` (h1, h3 from the ruler).
    TwoPosture,
    /// Maximum a posteriori: least squares on the postures plus the ruler
    /// values of h1..h4 as a Gaussian prior ([`crate::map`]).
    RulerMap,
}

impl Estimator {
    /// The id used in `ESTIMATOR@BLOCKS`.
    pub fn id(self) -> &'static str {
        match self {
            Estimator::Minimax => "minimax",
            Estimator::LeastSquares => "lsq",
            Estimator::Ga => "ga",
            Estimator::TwoPosture => "two-posture",
            Estimator::RulerMap => "map",
        }
    }

    /// Parses an id of [`Estimator::id`].
    pub fn parse(s: &str) -> Option<Estimator> {
        Some(match s.trim().to_ascii_lowercase().as_str() {
            "minimax" | "optimal" => Estimator::Minimax,
            "lsq" | "optimal-lsq" => Estimator::LeastSquares,
            "ga" => Estimator::Ga,
            "two-posture" => Estimator::TwoPosture,
            "map" | "ruler-map" => Estimator::RulerMap,
            _ => return None,
        })
    }

    /// Whether the estimator uses the ruler values.
    pub fn uses_ruler(self) -> bool {
        matches!(self, Estimator::TwoPosture | Estimator::RulerMap)
    }
}

/// One method: an estimator on a set of block angles.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodSpec {
    /// Id shown in reports (`optimal`, `lsq@0/20/55/90`, ...).
    pub id: String,
    /// The estimator.
    pub estimator: Estimator,
    /// The block angles, increasing.
    pub blocks: Vec<Angle>,
}

/// Most block angles one method may use.
pub const MAX_BLOCKS: usize = 64;

/// `n` angles evenly spaced over `[from, to]` (both ends included).
pub fn evenly_spaced(n: usize, from: Angle, to: Angle) -> Vec<Angle> {
    if n <= 1 {
        return vec![from];
    }
    let step = (to - from) / (n - 1) as f64;
    (0..n).map(|i| from + step * i as f64).collect()
}

fn degs(d: &[f64]) -> Vec<Angle> {
    d.iter().map(|v| Angle::from_deg(*v)).collect()
}

/// `0/30/60/90` style text of a block set (shortest decimals).
pub fn blocks_text(blocks: &[Angle]) -> String {
    blocks
        .iter()
        .map(|b| {
            let d = b.deg();
            let r = (d * 1e6).round() / 1e6;
            format!("{r}")
        })
        .collect::<Vec<_>>()
        .join("/")
}

impl MethodSpec {
    /// A method from its parts; the id is `ESTIMATOR@BLOCKS`.
    pub fn new(estimator: Estimator, blocks: Vec<Angle>) -> Result<MethodSpec, EvalError> {
        let id = format!("{}@{}", estimator.id(), blocks_text(&blocks));
        MethodSpec {
            id,
            estimator,
            blocks,
        }
        .checked()
    }

    /// The paper's four blocks.
    pub fn paper_blocks() -> Vec<Angle> {
        degs(&[0.0, 30.0, 60.0, 90.0])
    }

    /// The default comparison: `optimal`, `optimal-lsq`, `ga`,
    /// `three-posture`, `two-posture`, `seven-posture`, `ruler-map`.
    pub fn standard() -> Vec<MethodSpec> {
        [
            "optimal",
            "optimal-lsq",
            "ga",
            "three-posture",
            "two-posture",
            "seven-posture",
            "ruler-map",
        ]
        .iter()
        .filter_map(|s| MethodSpec::parse(s).ok())
        .collect()
    }

    /// Parses a named method or `ESTIMATOR@A/B/...` (degrees).
    pub fn parse(text: &str) -> Result<MethodSpec, EvalError> {
        let s = text.trim().to_ascii_lowercase();
        let bad = |reason: String| EvalError::InvalidMethod {
            spec: text.to_owned(),
            reason,
        };
        let named = |id: &str, estimator, blocks: Vec<Angle>| {
            MethodSpec {
                id: id.to_owned(),
                estimator,
                blocks,
            }
            .checked()
        };
        let paper = MethodSpec::paper_blocks();
        match s.as_str() {
            "optimal" => return named("optimal", Estimator::Minimax, paper),
            "optimal-lsq" => return named("optimal-lsq", Estimator::LeastSquares, paper),
            "ga" => return named("ga", Estimator::Ga, paper),
            "three-posture" => {
                return named(
                    "three-posture",
                    Estimator::LeastSquares,
                    degs(&[0.0, 30.0, 60.0]),
                );
            }
            "two-posture" => {
                return named("two-posture", Estimator::TwoPosture, degs(&[0.0, 90.0]));
            }
            "seven-posture" => {
                return named(
                    "seven-posture",
                    Estimator::LeastSquares,
                    evenly_spaced(7, Angle::ZERO, Angle::RIGHT),
                );
            }
            "ruler-map" => return named("ruler-map", Estimator::RulerMap, paper),
            _ => {}
        }
        if let Some(n) = s.strip_suffix("-posture") {
            let n: usize = n.parse().map_err(|_| {
                bad("expected a name, N-posture, or ESTIMATOR@A/B/... (degrees)".into())
            })?;
            if n < 3 {
                return Err(bad(
                    "N-posture needs N >= 3 (two-posture is the ruler method)".into(),
                ));
            }
            return named(
                &format!("{n}-posture"),
                Estimator::LeastSquares,
                evenly_spaced(n, Angle::ZERO, Angle::RIGHT),
            );
        }
        let Some((est, list)) = s.split_once('@') else {
            return Err(bad(
                "unknown method; use optimal, optimal-lsq, ga, three-posture, two-posture, seven-posture, N-posture, ruler-map, or ESTIMATOR@A/B/... (minimax, lsq, ga, map, two-posture)".into(),
            ));
        };
        let estimator = Estimator::parse(est).ok_or_else(|| {
            bad(format!(
                "unknown estimator {est:?} (minimax, lsq, ga, map, two-posture)"
            ))
        })?;
        let blocks = list
            .split('/')
            .map(|p| {
                p.trim()
                    .parse::<f64>()
                    .map(Angle::from_deg)
                    .map_err(|_| bad(format!("{p:?} is not a block angle in degrees")))
            })
            .collect::<Result<Vec<_>, _>>()?;
        MethodSpec::new(estimator, blocks).map(|mut m| {
            m.id = s.clone();
            m
        })
    }

    fn checked(mut self) -> Result<MethodSpec, EvalError> {
        let bad = |reason: String| EvalError::InvalidMethod {
            spec: self.id.clone(),
            reason,
        };
        if self
            .blocks
            .iter()
            .any(|b| !b.is_finite() || b.deg().abs() > 180.0)
        {
            return Err(bad(
                "block angles must be finite, within -180..180 deg".into()
            ));
        }
        self.blocks.sort_by(|a, b| a.rad().total_cmp(&b.rad()));
        if self
            .blocks
            .windows(2)
            .any(|w| w[1].deg() - w[0].deg() < 1e-6)
        {
            return Err(bad("two blocks have the same angle".into()));
        }
        let need = if self.estimator == Estimator::TwoPosture {
            2
        } else {
            3
        };
        if self.blocks.len() < need || self.blocks.len() > MAX_BLOCKS {
            return Err(bad(format!(
                "{} needs {need} to {MAX_BLOCKS} block angles, got {}",
                self.estimator.id(),
                self.blocks.len()
            )));
        }
        if self.estimator == Estimator::TwoPosture {
            let has = |d: f64| self.blocks.iter().any(|b| (b.deg() - d).abs() < 1e-9);
            if !(has(0.0) && has(90.0)) {
                return Err(bad("two-posture needs the blocks 0 and 90 deg".into()));
            }
        }
        Ok(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_general_forms_parse() {
        let m = MethodSpec::parse("seven-posture").unwrap();
        assert_eq!(blocks_text(&m.blocks), "0/15/30/45/60/75/90");
        let m = MethodSpec::parse("MAP@90/0/25/60").unwrap();
        assert_eq!(m.estimator, Estimator::RulerMap);
        assert_eq!(blocks_text(&m.blocks), "0/25/60/90");
        assert_eq!(MethodSpec::parse("5-posture").unwrap().blocks.len(), 5);
        assert!(MethodSpec::parse("2-posture").is_err());
        assert!(MethodSpec::parse("lsq@0/30").is_err());
        assert!(MethodSpec::parse("lsq@0/30/30/90").is_err());
        assert!(MethodSpec::parse("two-posture@0/45").is_err());
        assert!(MethodSpec::parse("best").is_err());
        assert_eq!(MethodSpec::standard().len(), 7);
    }
}
