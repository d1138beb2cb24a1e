//! `exoglove design`: the structure-parameter analysis of the paper.
//!
//! * `design sweep`: k(theta) and torque per unit force (theta) over a
//!   flexion range for a family of geometries (the Fig 4/5/6 presets, lists
//!   on the command line, or a TOML file), as CSV + SVG + PNG, with the
//!   ranges where Eqs 7-10 fail marked, and the trend with the parameter.
//! * `design optimize`: the Pareto front of (min k, min torque per newton,
//!   size) over ranges of l1, h1..h4, subject to Eqs 7-10 over the whole
//!   flexion range, as a table (or JSON), CSV, SVG and PNG.

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use exoglove_core::{Angle, Geometry};
use exoglove_design::optimize::{self, Progress, SearchSpec};
use exoglove_design::trend::{Trend, TrendSpan, trend};
use exoglove_design::{Curve, ParamRange, Preset, ThetaGrid, sweep_all};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::cmd::common::{self, OutDir};
use crate::out;

/// Arguments of `exoglove design`.
#[derive(Debug, Args)]
pub struct DesignArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: DesignCommand,
}

/// The `design` subcommands.
#[derive(Debug, Subcommand)]
pub enum DesignCommand {
    /// k(theta) and torque per unit force over the flexion range for a family
    /// of linkages (a paper figure, lists, or a file): CSV, SVG and PNG.
    Sweep(SweepArgs),
    /// Pareto front of (min k, min torque per newton, size) over ranges of
    /// l1, h1..h4, subject to Eqs 7-10 over the whole flexion range.
    Optimize(OptimizeArgs),
}

/// `--theta-from` and `--theta-to`, deg: the flexion range of both
/// subcommands.
#[derive(Debug, Args)]
pub struct FlexionArgs {
    /// Start of the flexion range, deg.
    #[arg(
        long = "theta-from",
        value_name = "DEG",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub theta_from_deg: f64,
    /// End of the flexion range, deg.
    #[arg(
        long = "theta-to",
        value_name = "DEG",
        default_value_t = 90.0,
        allow_negative_numbers = true
    )]
    pub theta_to_deg: f64,
}

impl FlexionArgs {
    /// The range as a grid of `step_deg` steps.
    fn grid(&self, step_deg: f64) -> Result<ThetaGrid> {
        Ok(ThetaGrid::new(
            Angle::from_deg(self.theta_from_deg),
            Angle::from_deg(self.theta_to_deg),
            Angle::from_deg(step_deg),
        )?)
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
    /// Link lengths l1 in mm, comma-separated (one curve per l1 and --h).
    #[arg(
        long = "l1",
        value_name = "MM,...",
        value_delimiter = ',',
        allow_negative_numbers = true,
        requires = "h_sets"
    )]
    pub l1_mm: Vec<f64>,
    /// h1,h2,h3,h4 in mm; repeat for more curves.
    #[arg(
        long = "h",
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
    #[arg(long = "step", value_name = "DEG", default_value_t = 0.5)]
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
    #[arg(long = "l1", value_name = "RANGE", default_value = "20..40")]
    pub l1: String,
    /// Range of h1, mm.
    #[arg(long, value_name = "RANGE", default_value = "20..30")]
    pub h1: String,
    /// Range of h2, mm.
    #[arg(long, value_name = "RANGE", default_value = "5..12")]
    pub h2: String,
    /// Range of h3, mm.
    #[arg(long, value_name = "RANGE", default_value = "20..30")]
    pub h3: String,
    /// Range of h4, mm.
    #[arg(long, value_name = "RANGE", default_value = "7..15")]
    pub h4: String,
    /// The flexion range.
    #[command(flatten)]
    pub flexion: FlexionArgs,
    /// Flexion step for evaluating the objectives, deg.
    #[arg(long = "step", value_name = "DEG", default_value_t = 1.0)]
    pub step_deg: f64,
    /// Safety margin, mm: 2 l1 - |AC| and the distance from O1 to line AC must
    /// stay at least this large over the whole range (> 0).
    #[arg(
        long = "margin",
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
}

/// Runs `exoglove design`.
pub fn run(args: &DesignArgs) -> Result<()> {
    match &args.command {
        DesignCommand::Sweep(a) => run_sweep(a),
        DesignCommand::Optimize(a) => run_optimize(a),
    }
}

// ---------------------------------------------------------------- sweep ---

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

struct Family {
    name: String,
    title: String,
    members: Vec<(String, Geometry)>,
    /// Whether the curves are ordered by one growing parameter (trend makes sense).
    ordered: bool,
    preset: Option<Preset>,
    /// For a sweep over l1 x h: the curves of each fixed h (l1 growing) and
    /// of each fixed l1 (h in the order given), each with its own trend.
    groups: Vec<Group>,
}

/// Curves of a cross sweep that share all but one parameter.
struct Group {
    /// What is fixed, e.g. `h = 15/10/15/10 mm`.
    fixed: String,
    /// What varies: `l1` or `h`.
    swept: &'static str,
    /// Indices into the members, in the order of the varying parameter.
    members: Vec<usize>,
}

/// Most curves one sweep may draw (beyond this the legend is unreadable).
const MAX_CURVES: usize = 12;

fn fmt_mm(v: f64) -> String {
    // Shortest round-trip form: 25 rather than 25.0, 22.4364 as given.
    format!("{v}")
}

fn parse_h(s: &str) -> Result<[f64; 4]> {
    common::list(
        s,
        |p| common::number(p, || format!("--h {s:?}: {p:?} is not a number")),
        |_| format!("--h {s:?} needs exactly four values h1,h2,h3,h4"),
    )
}

fn family(args: &SweepArgs) -> Result<Family> {
    if let Some(id) = &args.preset {
        let p = Preset::from_id(id).with_context(|| format!("unknown preset {id:?}"))?;
        return Ok(Family {
            name: args.name.clone().unwrap_or_else(|| p.id().to_owned()),
            title: args.title.clone().unwrap_or_else(|| p.title().to_owned()),
            members: p.members(),
            ordered: true,
            preset: Some(p),
            groups: Vec::new(),
        });
    }
    if let Some(path) = &args.file {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read sweep file {}", path.display()))?;
        let f: SweepFile = toml::from_str(&text)
            .with_context(|| format!("sweep file {} is not valid", path.display()))?;
        let members = f
            .curve
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let label = c.label.clone().unwrap_or_else(|| {
                    format!(
                        "#{}: l1 {} h {}",
                        i + 1,
                        fmt_mm(c.l1_mm),
                        c.h_mm.map(fmt_mm).join("/")
                    )
                });
                (label, Geometry::new(c.l1_mm, c.h_mm))
            })
            .collect();
        return Ok(Family {
            name: args.name.clone().unwrap_or_else(|| "sweep".to_owned()),
            title: args
                .title
                .clone()
                .or(f.title)
                .unwrap_or_else(|| format!("Sweep from {}", path.display())),
            members,
            ordered: true,
            preset: None,
            groups: Vec::new(),
        });
    }
    let hs: Vec<[f64; 4]> = args
        .h_sets
        .iter()
        .map(|s| parse_h(s))
        .collect::<Result<_>>()?;
    let (many_l1, many_h) = (args.l1_mm.len() > 1, hs.len() > 1);
    let mut members = Vec::new();
    for h in &hs {
        for &l1 in &args.l1_mm {
            let hl = h.map(fmt_mm).join("/");
            let label = match (many_l1, many_h) {
                (true, false) => format!("l1 = {} mm", fmt_mm(l1)),
                (false, true) => format!("h = {hl} mm"),
                _ => format!("l1 = {} mm, h = {hl} mm", fmt_mm(l1)),
            };
            members.push((label, Geometry::new(l1, *h)));
        }
    }
    let title = args
        .title
        .clone()
        .unwrap_or_else(|| match (many_l1, many_h) {
            (true, false) => format!("Effect of l1 (h = {} mm)", hs[0].map(fmt_mm).join(", ")),
            (false, true) => format!("Effect of h (l1 = {} mm)", fmt_mm(args.l1_mm[0])),
            (false, false) => "Sensitivity and torque of one linkage".to_owned(),
            (true, true) => "Sweep of l1 and h".to_owned(),
        });
    // Members are h-major: index = ih * (number of l1) + il.
    let n_l1 = args.l1_mm.len();
    let mut groups = Vec::new();
    if many_l1 && many_h {
        for (ih, h) in hs.iter().enumerate() {
            groups.push(Group {
                fixed: format!("h = {} mm", h.map(fmt_mm).join("/")),
                swept: "l1",
                members: (0..n_l1).map(|il| ih * n_l1 + il).collect(),
            });
        }
        for (il, l1) in args.l1_mm.iter().enumerate() {
            groups.push(Group {
                fixed: format!("l1 = {} mm", fmt_mm(*l1)),
                swept: "h",
                members: (0..hs.len()).map(|ih| ih * n_l1 + il).collect(),
            });
        }
    }
    Ok(Family {
        name: args.name.clone().unwrap_or_else(|| "sweep".to_owned()),
        title,
        members,
        ordered: !(many_l1 && many_h),
        preset: None,
        groups,
    })
}

#[derive(Serialize)]
struct ViolationOut {
    check: &'static str,
    meaning: &'static str,
    from_deg: f64,
    to_deg: f64,
    worst_margin_mm: f64,
}

#[derive(Serialize)]
struct CurveOut {
    label: String,
    l1_mm: f64,
    h_mm: [f64; 4],
    min_k: Option<f64>,
    theta_at_min_k_deg: Option<f64>,
    min_torque_per_newton_nmm: Option<f64>,
    theta_at_min_torque_deg: Option<f64>,
    violations: Vec<ViolationOut>,
}

#[derive(Serialize)]
struct SpanOut {
    direction: &'static str,
    from_deg: f64,
    to_deg: f64,
}

#[derive(Serialize)]
struct TrendOut {
    k: Vec<SpanOut>,
    torque: Vec<SpanOut>,
}

#[derive(Serialize)]
struct GroupTrendOut {
    fixed: String,
    swept: &'static str,
    k: Vec<SpanOut>,
    torque: Vec<SpanOut>,
    #[serde(skip)]
    text: (String, String),
}

#[derive(Serialize)]
struct FilesOut {
    csv: String,
    svg: String,
    png: String,
}

#[derive(Serialize)]
struct SweepOut {
    name: String,
    title: String,
    theta_from_deg: f64,
    theta_to_deg: f64,
    theta_step_deg: f64,
    curves: Vec<CurveOut>,
    trend: Option<TrendOut>,
    /// With l1 x h sweeps: a trend per group of curves that differ in one
    /// parameter.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    trends_by_group: Vec<GroupTrendOut>,
    paper_claim: Option<&'static str>,
    files: FilesOut,
}

fn spans_out(s: &[TrendSpan]) -> Vec<SpanOut> {
    s.iter()
        .map(|s| SpanOut {
            direction: s.direction.id(),
            from_deg: s.from.deg(),
            to_deg: s.to.deg(),
        })
        .collect()
}

fn describe_spans(s: &[TrendSpan]) -> String {
    // Bisected ends land within 1e-9 deg of 0; print them as 0, not -0.00.
    let z = |v: f64| if v.abs() < 1e-6 { 0.0 } else { v };
    s.iter()
        .map(|s| {
            let (from, to) = (z(s.from.deg()), z(s.to.deg()));
            if to - from < 1e-3 {
                format!("{} at {from:.1} deg", s.direction)
            } else {
                format!("{} on {from:.2}..{to:.2} deg", s.direction)
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn run_sweep(args: &SweepArgs) -> Result<()> {
    let fam = family(args)?;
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
    let grid = args.flexion.grid(args.step_deg)?;
    let curves = sweep_all(&fam.members, &grid)?;
    let trend = if fam.ordered && curves.len() > 1 {
        Some(trend(&curves)?)
    } else {
        None
    };
    // A sweep over l1 x h has no single swept parameter: one trend per
    // group of curves that differ in one parameter only.
    let group_trends = fam
        .groups
        .iter()
        .map(|g| {
            let members: Vec<Curve> = g.members.iter().map(|&i| curves[i].clone()).collect();
            exoglove_design::trend::trend(&members).map(|t| GroupTrendOut {
                fixed: g.fixed.clone(),
                swept: g.swept,
                k: spans_out(&t.k),
                torque: spans_out(&t.torque),
                text: (describe_spans(&t.k), describe_spans(&t.torque)),
            })
        })
        .collect::<Result<Vec<_>, _>>()?;

    let figure = exoglove_plot::design::sweep_figure(&fam.title, &curves);
    let files = write_outputs(&args.out, &fam.name, &sweep_csv(&curves)?, &figure)?;

    let summary = SweepOut {
        name: fam.name.clone(),
        title: fam.title.clone(),
        theta_from_deg: args.flexion.theta_from_deg,
        theta_to_deg: args.flexion.theta_to_deg,
        theta_step_deg: args.step_deg,
        curves: curves.iter().map(curve_out).collect(),
        trend: trend.as_ref().map(|t: &Trend| TrendOut {
            k: spans_out(&t.k),
            torque: spans_out(&t.torque),
        }),
        trends_by_group: group_trends,
        paper_claim: fam.preset.map(|p| p.paper_claim().text),
        files,
    };
    if args.json {
        return out::json(&summary);
    }
    let mut text = format!("{}: {}", summary.name, summary.title);
    for c in &summary.curves {
        let min = |v: Option<f64>, at: Option<f64>, unit: &str| match (v, at) {
            (Some(v), Some(at)) => format!("{v:.4}{unit} at {at:.1} deg"),
            _ => "undefined".to_owned(),
        };
        text += &format!(
            "\n  {}: min k {}, min torque per newton {}",
            c.label,
            min(c.min_k, c.theta_at_min_k_deg, ""),
            min(
                c.min_torque_per_newton_nmm,
                c.theta_at_min_torque_deg,
                " N mm/N"
            ),
        );
        if c.violations.is_empty() {
            text += &format!(
                "; Eqs 7-10 hold on {}..{} deg",
                args.flexion.theta_from_deg, args.flexion.theta_to_deg
            );
        }
        for v in &c.violations {
            text += &format!(
                "\n    FAILS {} on {:.2}..{:.2} deg (worst margin {:.3} mm): {}",
                v.check, v.from_deg, v.to_deg, v.worst_margin_mm, v.meaning
            );
        }
    }
    if let Some(t) = &trend {
        text += "\n  as the parameter grows (curves in the order listed):";
        text += &format!("\n    k:      {}", describe_spans(&t.k));
        text += &format!("\n    torque: {}", describe_spans(&t.torque));
    }
    for g in &summary.trends_by_group {
        text += &format!(
            "\n  with {}, as {} changes in the order listed:",
            g.fixed, g.swept
        );
        text += &format!("\n    k:      {}", g.text.0);
        text += &format!("\n    torque: {}", g.text.1);
    }
    if let Some(claim) = summary.paper_claim {
        text += &format!("\n  the paper says: {claim}");
    }
    text += &format!(
        "\nwrote {}\n      {}\n      {}",
        summary.files.csv, summary.files.svg, summary.files.png
    );
    out::line(&text)
}

fn curve_out(c: &Curve) -> CurveOut {
    let mk = c.min_k();
    let mt = c.min_torque_per_newton_nmm();
    CurveOut {
        label: c.label.clone(),
        l1_mm: c.geometry.l1_mm,
        h_mm: c.geometry.h_mm,
        min_k: mk.map(|m| m.1),
        theta_at_min_k_deg: mk.map(|m| m.0.deg()),
        min_torque_per_newton_nmm: mt.map(|m| m.1),
        theta_at_min_torque_deg: mt.map(|m| m.0.deg()),
        violations: c
            .violations
            .iter()
            .map(|v| ViolationOut {
                check: v.check.id(),
                meaning: v.check.formula(),
                from_deg: v.from.deg(),
                to_deg: v.to.deg(),
                worst_margin_mm: v.worst_margin_mm,
            })
            .collect(),
    }
}

fn sweep_csv(curves: &[Curve]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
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
    ])?;
    let opt = |v: Option<f64>| v.map(|v| format!("{v:.9}")).unwrap_or_default();
    for (i, c) in curves.iter().enumerate() {
        let g = &c.geometry;
        for p in &c.points {
            let t = p.theta.rad();
            let fails: Vec<&str> = c
                .violations
                .iter()
                .filter(|v| t >= v.from.rad() - 1e-12 && t <= v.to.rad() + 1e-12)
                .map(|v| v.check.id())
                .collect();
            w.write_record([
                (i + 1).to_string(),
                c.label.clone(),
                fmt_mm(g.l1_mm),
                fmt_mm(g.h_mm[0]),
                fmt_mm(g.h_mm[1]),
                fmt_mm(g.h_mm[2]),
                fmt_mm(g.h_mm[3]),
                format!("{:.6}", p.theta.deg()),
                opt(p.alpha.map(|a| a.deg())),
                opt(p.k),
                opt(p.torque_per_newton_nmm),
                format!("{:.9}", p.margins.closure_margin_mm),
                format!("{:.9}", p.margins.arm_margin_mm),
                p.ok.to_string(),
                fails.join(";"),
            ])?;
        }
    }
    w.into_inner().context("CSV buffer")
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

/// Writes `stem.csv`, `stem.svg`, `stem.png` into `dir`.
fn write_outputs(
    dir: &Path,
    stem: &str,
    csv: &[u8],
    figure: &exoglove_plot::Figure,
) -> Result<FilesOut> {
    let svg = exoglove_plot::render_svg(figure)?;
    let png = exoglove_plot::render_png(figure)?;
    let dir = OutDir::create(dir)?;
    let write = |ext: &str, bytes: &[u8]| dir.write(&format!("{stem}.{ext}"), bytes);
    Ok(FilesOut {
        csv: write("csv", csv)?,
        svg: write("svg", svg.as_bytes())?,
        png: write("png", &png)?,
    })
}

// ------------------------------------------------------------- optimize ---

fn parse_range(name: &'static str, s: &str) -> Result<ParamRange> {
    let (lo, hi) = common::lo_hi(s, |p| {
        common::number(p, || {
            format!("--{name} {s:?}: {p:?} is not a number (use LO..HI or one value)")
        })
    })?;
    Ok(ParamRange::new(name, lo, hi)?)
}

#[derive(Serialize)]
struct DesignOut {
    rank: usize,
    l1_mm: f64,
    h_mm: [f64; 4],
    min_k: f64,
    theta_at_min_k_deg: f64,
    min_torque_per_newton_nmm: f64,
    theta_at_min_torque_deg: f64,
    size_mm: f64,
    alpha_from_deg: f64,
    alpha_to_deg: f64,
}

#[derive(Serialize)]
struct RangeOut {
    lo_mm: f64,
    hi_mm: f64,
}

#[derive(Serialize)]
struct OptimizeOut {
    seed: u64,
    l1_mm: RangeOut,
    h_mm: [RangeOut; 4],
    theta_from_deg: f64,
    theta_to_deg: f64,
    theta_step_deg: f64,
    margin_mm: f64,
    evaluated: usize,
    feasible: usize,
    front_size: usize,
    shown: Vec<DesignOut>,
    files: FilesOut,
}

fn design_out(rank: usize, d: &exoglove_design::Design) -> DesignOut {
    let o = &d.objectives;
    DesignOut {
        rank,
        l1_mm: d.geometry.l1_mm,
        h_mm: d.geometry.h_mm,
        min_k: o.min_k,
        theta_at_min_k_deg: o.theta_at_min_k.deg(),
        min_torque_per_newton_nmm: o.min_torque_per_newton_nmm,
        theta_at_min_torque_deg: o.theta_at_min_torque.deg(),
        size_mm: o.size_mm,
        alpha_from_deg: d.alpha_from.deg(),
        alpha_to_deg: d.alpha_to.deg(),
    }
}

fn front_csv(front: &exoglove_design::Front) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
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
    ])?;
    for (i, d) in front.designs.iter().enumerate() {
        let r = design_out(i + 1, d);
        w.write_record([
            r.rank.to_string(),
            format!("{:.6}", r.l1_mm),
            format!("{:.6}", r.h_mm[0]),
            format!("{:.6}", r.h_mm[1]),
            format!("{:.6}", r.h_mm[2]),
            format!("{:.6}", r.h_mm[3]),
            format!("{:.9}", r.min_k),
            format!("{:.3}", r.theta_at_min_k_deg),
            format!("{:.9}", r.min_torque_per_newton_nmm),
            format!("{:.3}", r.theta_at_min_torque_deg),
            format!("{:.6}", r.size_mm),
            format!("{:.4}", r.alpha_from_deg),
            format!("{:.4}", r.alpha_to_deg),
        ])?;
    }
    w.into_inner().context("CSV buffer")
}

/// Shows an indicatif bar on stderr once the search has run for a second
/// (and only on a terminal: indicatif hides it otherwise).
struct LateBar {
    bar: indicatif::ProgressBar,
    start: Instant,
    shown: bool,
}

impl LateBar {
    fn new() -> Self {
        let bar = indicatif::ProgressBar::with_draw_target(
            Some(1),
            indicatif::ProgressDrawTarget::hidden(),
        );
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{spinner} optimize [{elapsed_precise}] {wide_bar} {pos}/{len} designs",
        ) {
            bar.set_style(style);
        }
        LateBar {
            bar,
            start: Instant::now(),
            shown: false,
        }
    }

    fn update(&mut self, p: Progress) {
        if !self.shown && self.start.elapsed() > Duration::from_secs(1) {
            self.bar
                .set_draw_target(indicatif::ProgressDrawTarget::stderr());
            self.shown = true;
        }
        self.bar.set_length(p.total as u64);
        self.bar.set_position(p.done as u64);
    }
}

fn run_optimize(args: &OptimizeArgs) -> Result<()> {
    let spec = SearchSpec {
        l1_mm: parse_range("l1", &args.l1)?,
        h_mm: [
            parse_range("h1", &args.h1)?,
            parse_range("h2", &args.h2)?,
            parse_range("h3", &args.h3)?,
            parse_range("h4", &args.h4)?,
        ],
        flexion: args.flexion.grid(args.step_deg)?,
        margin_mm: args.margin_mm,
        grid_points: args.grid,
        rounds: args.rounds,
        samples: args.samples,
        max_front: args.max_front,
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(args.seed);
    let mut bar = LateBar::new();
    let front = optimize::search(&spec, &mut rng, &mut |p| bar.update(p))?;
    bar.bar.finish_and_clear();

    let n = if args.points == 0 {
        front.designs.len()
    } else {
        args.points
    };
    let mut shown = optimize::spread(&front.designs, n);
    shown.sort_by(|&a, &b| {
        front.designs[a]
            .objectives
            .size_mm
            .total_cmp(&front.designs[b].objectives.size_mm)
    });
    let title = format!(
        "Pareto front: l1 {}, h1 {}, h2 {}, h3 {}, h4 {} mm over {}..{} deg, margin {} mm (seed {})",
        args.l1,
        args.h1,
        args.h2,
        args.h3,
        args.h4,
        args.flexion.theta_from_deg,
        args.flexion.theta_to_deg,
        args.margin_mm,
        args.seed
    );
    let figure = exoglove_plot::design::front_figure(&title, &front, &shown);
    let files = write_outputs(&args.out, "front", &front_csv(&front)?, &figure)?;
    let rng_out = |r: &ParamRange| RangeOut {
        lo_mm: r.lo_mm,
        hi_mm: r.hi_mm,
    };
    let summary = OptimizeOut {
        seed: args.seed,
        l1_mm: rng_out(&spec.l1_mm),
        h_mm: spec.h_mm.each_ref().map(rng_out),
        theta_from_deg: args.flexion.theta_from_deg,
        theta_to_deg: args.flexion.theta_to_deg,
        theta_step_deg: args.step_deg,
        margin_mm: args.margin_mm,
        evaluated: front.evaluated,
        feasible: front.feasible,
        front_size: front.designs.len(),
        shown: shown
            .iter()
            .enumerate()
            .map(|(i, &j)| design_out(i + 1, &front.designs[j]))
            .collect(),
        files,
    };
    if args.json {
        return out::json(&summary);
    }
    let mut text = format!(
        "seed {}; l1 {} mm, h1 {} mm, h2 {} mm, h3 {} mm, h4 {} mm; flexion {}..{} deg in {} deg steps; margin {} mm",
        args.seed,
        args.l1,
        args.h1,
        args.h2,
        args.h3,
        args.h4,
        args.flexion.theta_from_deg,
        args.flexion.theta_to_deg,
        args.step_deg,
        args.margin_mm
    );
    text += &format!(
        "\nevaluated {} designs, {} feasible (Eqs 7-10 over the whole range); Pareto front {} designs, {} shown (spread over the front, by size)",
        summary.evaluated,
        summary.feasible,
        summary.front_size,
        summary.shown.len()
    );
    text += &format!(
        "\n{:>3} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>6} {:>11} {:>6} {:>8} {:>13}",
        "#",
        "l1_mm",
        "h1_mm",
        "h2_mm",
        "h3_mm",
        "h4_mm",
        "min_k",
        "@deg",
        "min_tau/F",
        "@deg",
        "size_mm",
        "alpha_deg"
    );
    for d in &summary.shown {
        text += &format!(
            "\n{:>3} {:>7.2} {:>7.2} {:>7.2} {:>7.2} {:>7.2} {:>7.4} {:>6.1} {:>11.3} {:>6.1} {:>8.2} {:>6.1}..{:<6.1}",
            d.rank,
            d.l1_mm,
            d.h_mm[0],
            d.h_mm[1],
            d.h_mm[2],
            d.h_mm[3],
            d.min_k,
            d.theta_at_min_k_deg,
            d.min_torque_per_newton_nmm,
            d.theta_at_min_torque_deg,
            d.size_mm,
            d.alpha_from_deg,
            d.alpha_to_deg
        );
    }
    text += "\nmin_tau/F: smallest torque per newton of muscle force over the range, N mm/N; size: 2 l1 + h1 + h2 + h3 + h4";
    text += &format!(
        "\nwrote {}\n      {}\n      {}",
        summary.files.csv, summary.files.svg, summary.files.png
    );
    out::line(&text)
}
