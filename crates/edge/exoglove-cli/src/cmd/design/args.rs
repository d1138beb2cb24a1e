//! The arguments of `exoglove design sweep` and `design optimize` as parsed
//! (plain values, degrees and mm), and their validation into the
//! analysis' inputs: the family of linkages to sweep, the search.

use anyhow::{Context, Result, bail};
use clap::Args;
use exoglove_core::{Angle, Geometry};
use exoglove_design::family::{self, Family};
use exoglove_design::optimize::SearchSpec;
use exoglove_design::report::FlexionAsGiven;
use exoglove_design::{ParamRange, Preset, ThetaGrid};
use serde::Deserialize;
use std::path::{Path, PathBuf};

use crate::cmd::common;

/// `--theta-from-deg` and `--theta-to-deg`: the flexion range of both
/// subcommands.
#[derive(Debug, Args)]
pub struct FlexionArgs {
    /// Start of the flexion range, deg.
    #[arg(
        long = "theta-from-deg",
        alias = "theta-from",
        value_name = "DEG",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub theta_from_deg: f64,
    /// End of the flexion range, deg.
    #[arg(
        long = "theta-to-deg",
        alias = "theta-to",
        value_name = "DEG",
        default_value_t = 90.0,
        allow_negative_numbers = true
    )]
    pub theta_to_deg: f64,
}

impl FlexionArgs {
    /// The range as a grid of `step_deg` steps.
    pub fn grid(&self, step_deg: f64) -> Result<ThetaGrid> {
        Ok(ThetaGrid::new(
            Angle::from_deg(self.theta_from_deg),
            Angle::from_deg(self.theta_to_deg),
            Angle::from_deg(step_deg),
        )?)
    }

    /// The range with `step_deg`, as given (for the report).
    pub fn as_given(&self, step_deg: f64) -> FlexionAsGiven {
        FlexionAsGiven {
            from_deg: self.theta_from_deg,
            to_deg: self.theta_to_deg,
            step_deg,
        }
    }
}

/// Arguments of `exoglove design sweep`.
#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("family").required(true).args(["preset", "l1_mm", "file"])))]
pub struct SweepArgs {
    /// One of the paper's figures: fig4 (l1 = 25, 30, 35), fig5 (h1 = h3 = 12, 15, 20),
    /// fig6 (h2 = h4 = 8, 10, 12).
    #[arg(long, value_parser = ["fig4", "fig5", "fig6"], conflicts_with_all = ["l1_mm", "h_sets", "file"])]
    pub preset: Option<String>,
    /// Link lengths l1 in mm, comma-separated (one curve per l1 and --h-mm).
    #[arg(
        long = "l1-mm",
        alias = "l1",
        value_name = "MM,...",
        value_delimiter = ',',
        allow_negative_numbers = true,
        requires = "h_sets"
    )]
    pub l1_mm: Vec<f64>,
    /// h1,h2,h3,h4 in mm; repeat for more curves.
    #[arg(
        long = "h-mm",
        alias = "h",
        value_name = "H1,H2,H3,H4",
        allow_negative_numbers = true,
        requires = "l1_mm"
    )]
    pub h_sets: Vec<String>,
    /// TOML file: optional `title`, then `[[curve]]` tables with `l1_mm`,
    /// `h_mm = [h1, h2, h3, h4]` and optional `label`.
    #[arg(long, value_name = "PATH", conflicts_with_all = ["l1_mm", "h_sets"])]
    pub file: Option<PathBuf>,
    /// The flexion range.
    #[command(flatten)]
    pub flexion: FlexionArgs,
    /// Flexion step, deg.
    #[arg(
        long = "step-deg",
        alias = "step",
        value_name = "DEG",
        default_value_t = 0.5
    )]
    pub step_deg: f64,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// File name stem (default: the preset's id, or `sweep`).
    #[arg(long, value_name = "STEM")]
    pub name: Option<String>,
    /// Figure title.
    #[arg(long)]
    pub title: Option<String>,
    /// Machine-readable summary on stdout (unit-suffixed keys).
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `exoglove design optimize`. Ranges are `LO..HI` in mm, or one
/// value to fix a parameter. Defaults: the paper's ruler bounds for the index
/// PIP joint (Eq 12) and l1 in 20..40 mm.
#[derive(Debug, Args)]
pub struct OptimizeArgs {
    /// Range of the link length l1, mm.
    #[arg(
        long = "l1-mm",
        alias = "l1",
        value_name = "RANGE",
        default_value = "20..40"
    )]
    pub l1_mm: String,
    /// Range of h1, mm.
    #[arg(
        long = "h1-mm",
        alias = "h1",
        value_name = "RANGE",
        default_value = "20..30"
    )]
    pub h1_mm: String,
    /// Range of h2, mm.
    #[arg(
        long = "h2-mm",
        alias = "h2",
        value_name = "RANGE",
        default_value = "5..12"
    )]
    pub h2_mm: String,
    /// Range of h3, mm.
    #[arg(
        long = "h3-mm",
        alias = "h3",
        value_name = "RANGE",
        default_value = "20..30"
    )]
    pub h3_mm: String,
    /// Range of h4, mm.
    #[arg(
        long = "h4-mm",
        alias = "h4",
        value_name = "RANGE",
        default_value = "7..15"
    )]
    pub h4_mm: String,
    /// The flexion range.
    #[command(flatten)]
    pub flexion: FlexionArgs,
    /// Flexion step for evaluating the objectives, deg.
    #[arg(
        long = "step-deg",
        alias = "step",
        value_name = "DEG",
        default_value_t = 1.0
    )]
    pub step_deg: f64,
    /// Safety margin, mm: 2 l1 - |AC| and the distance from O1 to line AC must
    /// stay at least this large over the whole range (> 0).
    #[arg(
        long = "margin-mm",
        alias = "margin",
        value_name = "MM",
        default_value_t = 1.0,
        allow_negative_numbers = true
    )]
    pub margin_mm: f64,
    /// Grid points per free h axis.
    #[arg(long, value_name = "N", default_value_t = 10)]
    pub grid: usize,
    /// Seeded refinement rounds after the grid.
    #[arg(long, value_name = "N", default_value_t = 6)]
    pub rounds: usize,
    /// Perturbations per front design per round.
    #[arg(long, value_name = "N", default_value_t = 6)]
    pub samples: usize,
    /// Keep at most this many designs on the front.
    #[arg(long = "max-front", value_name = "N", default_value_t = 300)]
    pub max_front: usize,
    /// Seed of the refinement's ChaCha8 generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Designs shown in the table and JSON, spread over the front (0: all).
    #[arg(long, value_name = "N", default_value_t = 15)]
    pub points: usize,
    /// Output directory (created if missing): front.csv, front.svg, front.png.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Machine-readable output on stdout (unit-suffixed keys).
    #[arg(long)]
    pub json: bool,
    /// No progress bar (it is drawn only on a terminal anyway).
    #[arg(long, short)]
    pub quiet: bool,
}

/// Most curves one sweep may draw (beyond this the legend is unreadable).
const MAX_CURVES: usize = 12;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    title: Option<String>,
    curve: Vec<FileCurve>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileCurve {
    label: Option<String>,
    l1_mm: f64,
    h_mm: [f64; 4],
}

/// Shortest round-trip form of a length: 25 rather than 25.0, 22.4364 as given.
pub fn fmt_mm(v: f64) -> String {
    format!("{v}")
}

impl SweepArgs {
    /// The family to sweep, checked: one to [`MAX_CURVES`] curves and a
    /// usable file stem.
    pub fn family(&self) -> Result<Family> {
        let mut fam = if let Some(id) = &self.preset {
            let p = Preset::from_id(id).with_context(|| format!("unknown preset {id:?}"))?;
            Family::preset(p)
        } else if let Some(path) = &self.file {
            file_family(path)?
        } else {
            let hs: Vec<[f64; 4]> = self
                .h_sets
                .iter()
                .map(|s| parse_h(s))
                .collect::<Result<_>>()?;
            Family::from(family::cross(&self.l1_mm, &hs))
        };
        if let Some(name) = &self.name {
            fam.name.clone_from(name);
        }
        if let Some(title) = &self.title {
            fam.title.clone_from(title);
        }
        if fam.members.is_empty() {
            bail!("the sweep has no curves");
        }
        if fam.members.len() > MAX_CURVES {
            bail!(
                "{} curves is too many for one plot (at most {MAX_CURVES}); split the sweep",
                fam.members.len()
            );
        }
        check_stem(&fam.name)?;
        Ok(fam)
    }
}

/// The curves of a sweep file, titled by the file unless it has a title.
fn file_family(path: &Path) -> Result<Family> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read sweep file {}", path.display()))?;
    let f: SweepFile = toml::from_str(&text)
        .with_context(|| format!("sweep file {} is not valid", path.display()))?;
    let title = f
        .title
        .unwrap_or_else(|| format!("Sweep from {}", path.display()));
    Ok(Family::listed(
        title,
        f.curve.iter().enumerate().map(file_member).collect(),
    ))
}

fn file_member((i, c): (usize, &FileCurve)) -> (String, Geometry) {
    let label = c.label.clone().unwrap_or_else(|| {
        format!(
            "#{}: l1 {} h {}",
            i + 1,
            fmt_mm(c.l1_mm),
            c.h_mm.map(fmt_mm).join("/")
        )
    });
    (label, Geometry::new(c.l1_mm, c.h_mm))
}

fn parse_h(s: &str) -> Result<[f64; 4]> {
    common::list(
        s,
        |p| common::number(p, || format!("--h-mm {s:?}: {p:?} is not a number")),
        |_| format!("--h-mm {s:?} needs exactly four values h1,h2,h3,h4"),
    )
}

fn check_stem(stem: &str) -> Result<()> {
    let ok = !stem.is_empty()
        && stem
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
        && !stem.starts_with('.');
    if !ok {
        bail!("--name {stem:?}: use letters, digits, '-', '_' and '.' only");
    }
    Ok(())
}

/// The range of parameter `name` (its flag is `--NAME-mm`).
fn parse_range(name: &'static str, s: &str) -> Result<ParamRange> {
    let (lo, hi) = common::lo_hi(s, |p| {
        common::number(p, || {
            format!("--{name}-mm {s:?}: {p:?} is not a number (use LO..HI or one value)")
        })
    })?;
    Ok(ParamRange::new(name, lo, hi)?)
}

impl OptimizeArgs {
    /// The search, checked.
    pub fn search(&self) -> Result<SearchSpec> {
        Ok(SearchSpec {
            l1_mm: parse_range("l1", &self.l1_mm)?,
            h_mm: [
                parse_range("h1", &self.h1_mm)?,
                parse_range("h2", &self.h2_mm)?,
                parse_range("h3", &self.h3_mm)?,
                parse_range("h4", &self.h4_mm)?,
            ],
            flexion: self.flexion.grid(self.step_deg)?,
            margin_mm: self.margin_mm,
            grid_points: self.grid,
            rounds: self.rounds,
            samples: self.samples,
            max_front: self.max_front,
        })
    }
}
