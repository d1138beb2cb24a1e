//! The arguments of `exoglove evaluate` as parsed (plain values, degrees),
//! and their validation into the evaluation's inputs: a [`Setting`], the
//! methods, and the advice's search.

use anyhow::{Result, bail};
use clap::{Args, ValueEnum};
use exoglove_core::{Angle, Geometry};
use exoglove_eval::advise::{AdviceEstimator, AdviceSpec};
use exoglove_eval::report::AdviceAsGiven;
use exoglove_eval::{BoundsRule, MethodSpec, NoiseModel, Setting, Truth};
use std::path::PathBuf;

use crate::cmd::common;

/// Estimator optimised by `--advise-postures`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AdviseEstimatorArg {
    /// Least squares on the postures (like optimal-lsq).
    Lsq,
    /// Least squares with the ruler values as a prior (like ruler-map).
    Map,
}

/// Arguments of `exoglove evaluate`.
#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// True hand: `pip` or `mp` (Table 1 of the paper, with the paper's bounds
    /// and relations), or `L1,H1,H2,H3,H4` in mm.
    #[arg(
        long,
        value_name = "pip|mp|L1,H1,H2,H3,H4",
        default_value = "pip",
        conflicts_with = "truth_ranges"
    )]
    pub truth: String,
    /// Draw a true hand per trial from ranges: `L1,H1,H2,H3,H4`, each a value
    /// or `LO..HI` in mm (redrawn until it satisfies Eqs 7-10 and reaches the
    /// blocks and the scored range).
    #[arg(long = "truth-ranges", value_name = "L1,H1,H2,H3,H4")]
    pub truth_ranges: Option<String>,
    /// Bounds given to the calibration: `paper` (Eq 12 / Eq 14, only with
    /// --truth pip|mp) or `ruler:MM` (each ruler value +- MM). Default: paper
    /// for pip and mp, ruler:5 otherwise.
    #[arg(long, value_name = "paper|ruler:MM")]
    pub bounds: Option<String>,
    /// Finger placement error per posture: N(0, sd), deg.
    #[arg(
        long = "placement-sd-deg",
        alias = "placement-deg",
        value_name = "DEG",
        default_value_t = 0.5,
        allow_negative_numbers = true
    )]
    pub placement_sd_deg: f64,
    /// Sensor noise per alpha sample: N(0, sd), deg.
    #[arg(
        long = "sensor-sd-deg",
        alias = "sensor-noise-deg",
        value_name = "DEG",
        default_value_t = 0.1,
        allow_negative_numbers = true
    )]
    pub sensor_sd_deg: f64,
    /// Alpha samples per posture.
    #[arg(long, value_name = "N", default_value_t = 10)]
    pub samples: usize,
    /// Ruler error of each h1..h4: N(0, sd), mm.
    #[arg(
        long = "ruler-sd-mm",
        value_name = "MM",
        default_value_t = 1.0,
        allow_negative_numbers = true
    )]
    pub ruler_sd_mm: f64,
    /// Monte Carlo trials (simulated calibration sessions per method).
    #[arg(long, value_name = "N", default_value_t = 300)]
    pub trials: usize,
    /// Methods, comma-separated: optimal, optimal-lsq, ga, three-posture,
    /// two-posture, seven-posture, N-posture, ruler-map, or ESTIMATOR@A/B/...
    /// (minimax, lsq, ga, map, two-posture; blocks in deg). Default: all named ones.
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub methods: Vec<String>,
    /// Master seed of every random stream.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Step of the grid over 0..90 deg on which the error is scored, deg.
    #[arg(
        long = "score-step-deg",
        value_name = "DEG",
        default_value_t = 0.5,
        allow_negative_numbers = true
    )]
    pub score_step_deg: f64,
    /// Machine-readable output on stdout (unit-suffixed keys).
    #[arg(long)]
    pub json: bool,
    /// No progress bar (it is drawn only on a terminal anyway).
    #[arg(long, short)]
    pub quiet: bool,
    /// Directory for CSV, SVG and PNG (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Instead of comparing methods: search the block angles that minimise
    /// the expected full-range RMS.
    #[arg(long = "advise-postures")]
    pub advise_postures: bool,
    /// Numbers of blocks to advise on.
    #[arg(long, value_name = "LIST", value_delimiter = ',', default_values_t = [3usize, 4, 5])]
    pub sizes: Vec<usize>,
    /// Allowed block angles `LO..HI`, deg (e.g. 0..75 for a finger that cannot reach 90).
    #[arg(
        long = "block-range-deg",
        alias = "block-range",
        value_name = "LO..HI",
        default_value = "0..90",
        allow_hyphen_values = true
    )]
    pub block_range_deg: String,
    /// Smallest gap between two blocks, deg.
    #[arg(
        long = "min-gap-deg",
        value_name = "DEG",
        default_value_t = 5.0,
        allow_negative_numbers = true
    )]
    pub min_gap_deg: f64,
    /// Estimator the advice optimises for.
    #[arg(long = "advise-estimator", value_enum, default_value_t = AdviseEstimatorArg::Lsq)]
    pub advise_estimator: AdviseEstimatorArg,
    /// Best block sets reported per size.
    #[arg(long, value_name = "N", default_value_t = 3)]
    pub keep: usize,
}

fn num(what: &str, s: &str) -> Result<f64> {
    common::number(s, || format!("{what}: {s:?} is not a number"))
}

fn range(what: &str, s: &str) -> Result<(f64, f64)> {
    common::lo_hi(s, |p| num(what, p))
}

fn five<T>(what: &str, s: &str, f: impl Fn(&str) -> Result<T>) -> Result<[T; 5]> {
    common::list(s, f, |n| {
        format!("{what} {s:?}: expected L1,H1,H2,H3,H4 (five values), got {n}")
    })
}

impl EvaluateArgs {
    /// The noise of the simulated sessions.
    fn noise(&self) -> NoiseModel {
        NoiseModel {
            placement_sd: Angle::from_deg(self.placement_sd_deg),
            sensor_sd: Angle::from_deg(self.sensor_sd_deg),
            samples: self.samples,
            ruler_sd_mm: self.ruler_sd_mm,
        }
    }

    /// The setting: truth, bounds, noise and scored grid, validated.
    pub fn setting(&self) -> Result<Setting> {
        let mut s = match &self.truth_ranges {
            Some(r) => ranges_setting(r, self.noise())?,
            None => truth_setting(&self.truth, self.noise())?,
        };
        if let Some(b) = &self.bounds {
            s.bounds = bounds(b, s.bounds)?;
        }
        s.score_step = Angle::from_deg(self.score_step_deg);
        s.validate()?;
        Ok(s)
    }

    /// The methods to compare (all named ones when none is given); a method
    /// listed twice is an error.
    pub fn methods(&self) -> Result<Vec<MethodSpec>> {
        if self.methods.is_empty() {
            return Ok(MethodSpec::standard());
        }
        let mut out: Vec<MethodSpec> = Vec::new();
        for m in &self.methods {
            let spec = MethodSpec::parse(m)?;
            if out.iter().any(|o| o.id == spec.id) {
                bail!("--methods: {} is listed twice", spec.id);
            }
            out.push(spec);
        }
        Ok(out)
    }

    /// The search of `--advise-postures`, and its block range and gap as
    /// given.
    pub fn advice(&self) -> Result<(AdviceSpec, AdviceAsGiven)> {
        let (from, to) = range("--block-range-deg", &self.block_range_deg)?;
        let spec = AdviceSpec {
            sizes: self.sizes.clone(),
            block_from: Angle::from_deg(from),
            block_to: Angle::from_deg(to),
            min_gap: Angle::from_deg(self.min_gap_deg),
            estimator: match self.advise_estimator {
                AdviseEstimatorArg::Lsq => AdviceEstimator::LeastSquares,
                AdviseEstimatorArg::Map => AdviceEstimator::RulerMap,
            },
            keep: self.keep,
            ..AdviceSpec::new(self.trials)
        };
        let given = AdviceAsGiven {
            block_from_deg: from,
            block_to_deg: to,
            min_gap_deg: self.min_gap_deg,
        };
        Ok((spec, given))
    }
}

/// A setting drawing a true hand per trial from `--truth-ranges`.
fn ranges_setting(text: &str, noise: NoiseModel) -> Result<Setting> {
    let [l1, h1, h2, h3, h4] = five("--truth-ranges", text, |p| range("--truth-ranges", p))?;
    Ok(Setting {
        name: "ranges".into(),
        truth: Truth::Ranges {
            l1_mm: l1,
            h_mm: [h1, h2, h3, h4],
        },
        bounds: BoundsRule::AroundRuler { half_width_mm: 5.0 },
        relations: Vec::new(),
        ..Setting::paper_pip(noise)
    })
}

/// The setting of `--truth`: the paper's PIP or MP joint, or a custom hand.
fn truth_setting(text: &str, noise: NoiseModel) -> Result<Setting> {
    Ok(match text.trim().to_ascii_lowercase().as_str() {
        "pip" => Setting::paper_pip(noise),
        "mp" => Setting::paper_mp(noise),
        other => {
            let [l1, h1, h2, h3, h4] = five("--truth", other, |p| num("--truth", p))?;
            Setting {
                name: "custom".into(),
                truth: Truth::Fixed(Geometry::new(l1, [h1, h2, h3, h4])),
                bounds: BoundsRule::AroundRuler { half_width_mm: 5.0 },
                relations: Vec::new(),
                ..Setting::paper_pip(noise)
            }
        }
    })
}

/// The bounds of `--bounds`, given the truth's default ones.
fn bounds(text: &str, default: BoundsRule) -> Result<BoundsRule> {
    let b = text.trim().to_ascii_lowercase();
    if b == "paper" {
        if !matches!(default, BoundsRule::Fixed(_)) {
            bail!("--bounds paper: the paper's bounds exist only for --truth pip or mp");
        }
        Ok(default)
    } else if let Some(w) = b.strip_prefix("ruler:") {
        Ok(BoundsRule::AroundRuler {
            half_width_mm: num("--bounds ruler:MM", w)?,
        })
    } else {
        bail!("--bounds {b:?}: use paper or ruler:MM");
    }
}
