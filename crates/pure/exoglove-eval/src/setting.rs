//! What is simulated: the true hand, the noise of the protocol, the bounds
//! the calibration is given, and the flexion range the result is scored on.

use crate::error::EvalError;
use exoglove_calib::{Bounds, HParam, Relation};
use exoglove_core::{Angle, Geometry, JointModel};

/// The noise of one calibration session.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseModel {
    /// The finger rests off the block angle by N(0, sd), once per posture.
    pub placement_sd: Angle,
    /// Every alpha sample carries N(0, sd) sensor noise.
    pub sensor_sd: Angle,
    /// Alpha samples read per posture (combined by the calibration engine).
    pub samples: usize,
    /// Each ruler value of h1..h4 is off by N(0, sd), mm.
    pub ruler_sd_mm: f64,
}

impl NoiseModel {
    /// The reference setting: sensor noise
    /// 0.1 deg, 10 samples, ruler sd 1 mm, with the given placement sd.
    pub fn reference(placement_sd: Angle) -> Self {
        NoiseModel {
            placement_sd,
            sensor_sd: Angle::from_deg(0.1),
            samples: 10,
            ruler_sd_mm: 1.0,
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), EvalError> {
        let angle = |quantity, a: Angle| {
            if a.is_finite() && a.rad() >= 0.0 && a.deg() <= 45.0 {
                Ok(())
            } else {
                Err(EvalError::InvalidValue {
                    quantity,
                    value: a.deg(),
                    unit: "deg",
                    requirement: "finite, >= 0 and <= 45",
                })
            }
        };
        angle("placement sd", self.placement_sd)?;
        angle("sensor noise sd", self.sensor_sd)?;
        if !(1..=10_000).contains(&self.samples) {
            return Err(EvalError::InvalidValue {
                quantity: "samples per posture",
                value: self.samples as f64,
                unit: "",
                requirement: "1..=10000",
            });
        }
        if !(self.ruler_sd_mm.is_finite() && (0.0..=20.0).contains(&self.ruler_sd_mm)) {
            return Err(EvalError::InvalidValue {
                quantity: "ruler sd",
                value: self.ruler_sd_mm,
                unit: "mm",
                requirement: "finite, >= 0 and <= 20",
            });
        }
        Ok(())
    }
}

/// The true geometry of the simulated hands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Truth {
    /// One geometry for every trial.
    Fixed(Geometry),
    /// A geometry drawn uniformly from these closed ranges for every trial
    /// (redrawn until it passes [`Setting::check_truth`]).
    Ranges {
        /// l1 range, mm.
        l1_mm: (f64, f64),
        /// h1..h4 ranges, mm.
        h_mm: [(f64, f64); 4],
    },
}

/// The bounds the calibration is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BoundsRule {
    /// The same bounds every trial (the paper's Eq 12 or 14).
    Fixed(Bounds),
    /// `ruler value +- half_width_mm` for each h (lower ends clipped at 0),
    /// as the paper derives its bounds "according to the measuring values".
    AroundRuler {
        /// Half width, mm.
        half_width_mm: f64,
    },
}

impl BoundsRule {
    /// The bounds for one trial's ruler values.
    pub fn bounds(&self, ruler_mm: &[f64; 4]) -> Bounds {
        match self {
            BoundsRule::Fixed(b) => *b,
            BoundsRule::AroundRuler { half_width_mm: w } => Bounds {
                h_mm: ruler_mm.map(|n| ((n - w).max(0.0), n + w)),
            },
        }
    }
}

/// Everything about the simulated protocol except the methods.
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    /// Short name (`pip`, `mp`, `custom`, `ranges`): shown in reports.
    pub name: String,
    /// The true hands.
    pub truth: Truth,
    /// The bounds the calibration gets.
    pub bounds: BoundsRule,
    /// Relations the calibration gets (Eqs 13, 15).
    pub relations: Vec<Relation>,
    /// Noise.
    pub noise: NoiseModel,
    /// Start of the flexion range the result is scored on.
    pub score_from: Angle,
    /// End of the scored range.
    pub score_to: Angle,
    /// Step of the scoring grid.
    pub score_step: Angle,
}

/// Joint name used for the simulated joint in messages.
pub(crate) const JOINT: &str = "simulated";

impl Setting {
    /// The reference setting: Table 1 index PIP as the truth,
    /// the paper's Eq 12 bounds and Eq 13 relations, scored over 0..90 deg
    /// in 0.5 deg steps.
    pub fn paper_pip(noise: NoiseModel) -> Self {
        Setting {
            name: "pip".into(),
            truth: Truth::Fixed(Geometry::PAPER_INDEX_PIP),
            bounds: BoundsRule::Fixed(Bounds::PAPER_INDEX_PIP),
            relations: vec![
                Relation {
                    lhs: HParam::H1,
                    rhs: HParam::H3,
                },
                Relation {
                    lhs: HParam::H2,
                    rhs: HParam::H4,
                },
            ],
            noise,
            score_from: Angle::ZERO,
            score_to: Angle::RIGHT,
            score_step: Angle::from_deg(0.5),
        }
    }

    /// Table 1 index MP with the paper's Eq 14 bounds and Eq 15 relations.
    pub fn paper_mp(noise: NoiseModel) -> Self {
        Setting {
            name: "mp".into(),
            truth: Truth::Fixed(Geometry::PAPER_INDEX_MP),
            bounds: BoundsRule::Fixed(Bounds::PAPER_INDEX_MP),
            relations: vec![
                Relation {
                    lhs: HParam::H1,
                    rhs: HParam::H3,
                },
                Relation {
                    lhs: HParam::H4,
                    rhs: HParam::H2,
                },
            ],
            ..Setting::paper_pip(noise)
        }
    }

    /// The scoring grid: `score_from, score_from + step, ..., score_to`.
    pub fn score_grid(&self) -> Vec<Angle> {
        let (a, b, s) = (
            self.score_from.rad(),
            self.score_to.rad(),
            self.score_step.rad(),
        );
        // Validated: s > 0 and the count is bounded.
        #[allow(clippy::cast_possible_truncation)]
        let n = ((b - a) / s + 1e-9).floor() as usize;
        let mut g: Vec<Angle> = (0..=n).map(|i| Angle::from_rad(a + s * i as f64)).collect();
        if g.last().is_some_and(|l| b - l.rad() > 1e-9) {
            g.push(self.score_to);
        }
        g
    }

    /// Checks the numbers of the setting (not yet the truth).
    pub fn validate(&self) -> Result<(), EvalError> {
        self.noise.validate()?;
        let (a, b) = (self.score_from.deg(), self.score_to.deg());
        if !(a.is_finite() && b.is_finite() && a < b && a >= -90.0 && b <= 180.0) {
            return Err(EvalError::InvalidValue {
                quantity: "scored range end",
                value: b,
                unit: "deg",
                requirement: "finite, above the start, within -90..180",
            });
        }
        let s = self.score_step.deg();
        if !(s.is_finite() && s > 0.0 && (b - a) / s <= 100_000.0) {
            return Err(EvalError::InvalidValue {
                quantity: "scoring step",
                value: s,
                unit: "deg",
                requirement: "> 0 and at most 100000 steps over the range",
            });
        }
        if let BoundsRule::AroundRuler { half_width_mm: w } = self.bounds
            && !(w.is_finite() && w > 0.0)
        {
            return Err(EvalError::InvalidValue {
                quantity: "bounds half width around the ruler values",
                value: w,
                unit: "mm",
                requirement: "finite and > 0",
            });
        }
        if let Truth::Ranges { l1_mm, h_mm } = &self.truth {
            for (q, (lo, hi)) in [("l1 range", l1_mm)].into_iter().chain(
                ["h1 range", "h2 range", "h3 range", "h4 range"]
                    .into_iter()
                    .zip(h_mm),
            ) {
                if !(lo.is_finite() && hi.is_finite() && *lo >= 0.0 && lo <= hi) {
                    return Err(EvalError::InvalidValue {
                        quantity: q,
                        value: *lo,
                        unit: "mm",
                        requirement: "finite with 0 <= lo <= hi",
                    });
                }
            }
        }
        Ok(())
    }

    /// Whether `g` can serve as a true hand: a valid linkage satisfying the
    /// relations and Eqs 7-10 that reaches every angle of the scored range
    /// and of `blocks` widened by four placement sds. Returns its model.
    pub fn check_truth(&self, g: &Geometry, blocks: &[Angle]) -> Result<JointModel, EvalError> {
        let bad = |reason: String| EvalError::BadTruth {
            l1_mm: g.l1_mm,
            h_mm: g.h_mm,
            reason,
        };
        let model = JointModel::new(JOINT, g).map_err(|e| bad(e.to_string()))?;
        if let Some((c, m)) = g.constraints().violations().next() {
            return Err(bad(format!("{c} fails (margin {m:.4} mm)")));
        }
        for r in &self.relations {
            if r.margin_mm(&g.h_mm) <= 0.0 {
                return Err(bad(format!("relation {r} fails")));
            }
        }
        let (tmin, tmax) = model.theta_range();
        let widen = self.noise.placement_sd * 4.0;
        let lo = blocks
            .iter()
            .map(|b| *b - widen)
            .fold(self.score_from, Angle::min);
        let hi = blocks
            .iter()
            .map(|b| *b + widen)
            .fold(self.score_to, Angle::max);
        if lo < tmin || hi > tmax {
            return Err(bad(format!(
                "reaches theta {:.2}..{:.2} deg only, the protocol needs {:.2}..{:.2} deg",
                tmin.deg(),
                tmax.deg(),
                lo.deg(),
                hi.deg()
            )));
        }
        Ok(model)
    }
}
