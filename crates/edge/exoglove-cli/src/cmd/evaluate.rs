//! `exoglove evaluate`: Monte Carlo of calibration protocols (issue 7, item 3)
//! and, with `--advise-postures`, the block angles that minimise the expected
//! full-range error (item 4).
//!
//! The simulation, the methods and the statistics live in the pure
//! `exoglove-eval` crate; this edge parses degrees, runs the trials on a
//! rayon pool (results do not depend on the thread count: each trial has its
//! own random streams), shows a progress bar on a terminal, prints the
//! table or JSON and writes CSV + SVG + PNG box plots.

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use exoglove_core::{Angle, Geometry};
use exoglove_eval::advise::{self, AdviceEstimator, AdviceSpec, Candidate};
use exoglove_eval::method::blocks_text;
use exoglove_eval::stats::Summary;
use exoglove_eval::uncertainty::Interval;
use exoglove_eval::{
    BoundsRule, Evaluation, MethodSpec, NoiseModel, Outcome, Plan, Setting, Truth, reference,
};
use exoglove_plot::{Figure, LegendAt, Line, Panel, Scatter};
use serde::Serialize;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use crate::cmd::common::{self, OutDir};
use crate::exit::RuntimeFailure;
use crate::out;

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
        long = "placement-deg",
        value_name = "DEG",
        default_value_t = 0.5,
        allow_negative_numbers = true
    )]
    pub placement_deg: f64,
    /// Sensor noise per alpha sample: N(0, sd), deg.
    #[arg(
        long = "sensor-noise-deg",
        value_name = "DEG",
        default_value_t = 0.1,
        allow_negative_numbers = true
    )]
    pub sensor_noise_deg: f64,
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
    /// Directory for CSV, SVG and PNG (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Instead of comparing methods: search the block angles that minimise
    /// the expected full-range RMS (item 4 of issue 7).
    #[arg(long = "advise-postures")]
    pub advise_postures: bool,
    /// Numbers of blocks to advise on.
    #[arg(long, value_name = "LIST", value_delimiter = ',', default_values_t = [3usize, 4, 5])]
    pub sizes: Vec<usize>,
    /// Allowed block angles `LO..HI`, deg (e.g. 0..75 for a finger that cannot reach 90).
    #[arg(
        long = "block-range",
        value_name = "LO..HI",
        default_value = "0..90",
        allow_hyphen_values = true
    )]
    pub block_range: String,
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

fn setting(args: &EvaluateArgs) -> Result<Setting> {
    let noise = NoiseModel {
        placement_sd: Angle::from_deg(args.placement_deg),
        sensor_sd: Angle::from_deg(args.sensor_noise_deg),
        samples: args.samples,
        ruler_sd_mm: args.ruler_sd_mm,
    };
    let mut s = if let Some(r) = &args.truth_ranges {
        let [l1, h1, h2, h3, h4] = five("--truth-ranges", r, |p| range("--truth-ranges", p))?;
        Setting {
            name: "ranges".into(),
            truth: Truth::Ranges {
                l1_mm: l1,
                h_mm: [h1, h2, h3, h4],
            },
            bounds: BoundsRule::AroundRuler { half_width_mm: 5.0 },
            relations: Vec::new(),
            ..Setting::paper_pip(noise)
        }
    } else {
        match args.truth.trim().to_ascii_lowercase().as_str() {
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
        }
    };
    if let Some(b) = &args.bounds {
        let b = b.trim().to_ascii_lowercase();
        if b == "paper" {
            if !matches!(s.bounds, BoundsRule::Fixed(_)) {
                bail!("--bounds paper: the paper's bounds exist only for --truth pip or mp");
            }
        } else if let Some(w) = b.strip_prefix("ruler:") {
            s.bounds = BoundsRule::AroundRuler {
                half_width_mm: num("--bounds ruler:MM", w)?,
            };
        } else {
            bail!("--bounds {b:?}: use paper or ruler:MM");
        }
    }
    s.score_step = Angle::from_deg(args.score_step_deg);
    s.validate()?;
    Ok(s)
}

fn methods(args: &EvaluateArgs) -> Result<Vec<MethodSpec>> {
    if args.methods.is_empty() {
        return Ok(MethodSpec::standard());
    }
    let mut out: Vec<MethodSpec> = Vec::new();
    for m in &args.methods {
        let spec = MethodSpec::parse(m)?;
        if out.iter().any(|o| o.id == spec.id) {
            bail!("--methods: {} is listed twice", spec.id);
        }
        out.push(spec);
    }
    Ok(out)
}

fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        if n == 0 {
            bail!("--threads 0: need at least one thread");
        }
        b = b.num_threads(n);
    }
    b.build()
        .map_err(|e| RuntimeFailure(format!("cannot start worker threads: {e}")).into())
}

fn bar(len: u64, what: &str) -> indicatif::ProgressBar {
    let target = if std::io::stderr().is_terminal() {
        indicatif::ProgressDrawTarget::stderr()
    } else {
        indicatif::ProgressDrawTarget::hidden()
    };
    let bar = indicatif::ProgressBar::with_draw_target(Some(len), target);
    let template = format!("{{spinner}} {what} [{{elapsed_precise}}] {{wide_bar}} {{pos}}/{{len}}");
    if let Ok(style) = indicatif::ProgressStyle::with_template(&template) {
        bar.set_style(style);
    }
    bar
}

/// A finite value, or `None` (JSON `null`) for a failed trial's infinity.
fn fin(rad: f64) -> Option<f64> {
    rad.is_finite().then(|| rad.to_degrees())
}

fn cell(rad: f64) -> String {
    if rad.is_finite() {
        format!("{:.3}", rad.to_degrees())
    } else {
        "fail".into()
    }
}

fn opt_cell(deg: Option<f64>) -> String {
    deg.map_or_else(|| "fail".into(), |d| format!("{d:+.3}"))
}

fn interval_out(i: Interval) -> [Option<f64>; 2] {
    [fin(i.lo), fin(i.hi)]
}

#[derive(Serialize)]
struct SummaryOut {
    median_deg: Option<f64>,
    q1_deg: Option<f64>,
    q3_deg: Option<f64>,
    p10_deg: Option<f64>,
    p90_deg: Option<f64>,
    mean_of_scored_deg: Option<f64>,
    worst_scored_deg: Option<f64>,
}

fn summary_out(s: &Summary) -> SummaryOut {
    SummaryOut {
        median_deg: fin(s.median),
        q1_deg: fin(s.q1),
        q3_deg: fin(s.q3),
        p10_deg: fin(s.p10),
        p90_deg: fin(s.p90),
        mean_of_scored_deg: fin(s.mean),
        worst_scored_deg: fin(s.worst),
    }
}

#[derive(Serialize)]
struct ReferenceOut {
    column: &'static str,
    rms_median_deg: f64,
    max_median_deg: f64,
    /// (reference - ours) / reference of the median RMS, percent: positive beats it.
    rms_beats_by_percent: Option<f64>,
    max_beats_by_percent: Option<f64>,
}

#[derive(Serialize)]
struct MethodOut {
    id: String,
    estimator: &'static str,
    blocks_deg: Vec<f64>,
    failures: usize,
    first_failure: Option<String>,
    rms: SummaryOut,
    max: SummaryOut,
    /// 95% bootstrap interval of the median RMS (seeded; failures count as
    /// infinite, shown as null).
    rms_median_ci95_deg: [Option<f64>; 2],
    /// 95% bootstrap interval of the median max.
    max_median_ci95_deg: [Option<f64>; 2],
    reference: Option<ReferenceOut>,
}

/// One step of the ranking: `better` against the next method.
#[derive(Serialize)]
struct StepOut {
    better: String,
    worse: String,
    /// Median RMS of `worse` minus that of `better`.
    median_rms_difference_deg: Option<f64>,
    /// Paired-bootstrap 95% interval of that difference.
    ci95_deg: [Option<f64>; 2],
    /// The interval contains zero: the data do not order the two.
    tied: bool,
    /// Share of the trials in which `better` had the smaller RMS.
    share_of_trials_better: f64,
}

/// A pair of the notes' columns: their order and ours.
#[derive(Serialize)]
struct OrderCheckOut {
    better_by_reference: String,
    worse_by_reference: String,
    reference_gap_deg: f64,
    /// 95% Monte Carlo error of the reference's gap (two independent
    /// 300-trial medians), estimated from our intervals.
    reference_error_deg: f64,
    /// Ours, paired: median RMS of `worse_by_reference` minus `better_by_reference`.
    ours_difference_deg: Option<f64>,
    ours_ci95_deg: [Option<f64>; 2],
    verdict: &'static str,
    consistent: bool,
}

#[derive(Serialize)]
struct SettingOut {
    truth: String,
    l1_mm: Option<f64>,
    h_mm: Option<[f64; 4]>,
    bounds: String,
    relations: Vec<String>,
    placement_sd_deg: f64,
    sensor_sd_deg: f64,
    samples: usize,
    ruler_sd_mm: f64,
    scored_from_deg: f64,
    scored_to_deg: f64,
    score_step_deg: f64,
}

#[derive(Serialize)]
struct FilesOut {
    csv: Vec<String>,
    svg: String,
    png: String,
}

#[derive(Serialize)]
struct EvaluateOut {
    seed: u64,
    trials: usize,
    setting: SettingOut,
    methods: Vec<MethodOut>,
    /// Methods by median RMS, best first.
    ranking_by_rms: Vec<String>,
    /// The ranking with `~` between neighbours the data do not order (the
    /// paired 95% interval of their difference contains zero).
    ranking_by_rms_text: String,
    ranking_steps: Vec<StepOut>,
    /// Our order of the methods that reproduce the notes' columns against
    /// theirs (empty off the notes' settings).
    reference_order: Vec<OrderCheckOut>,
    files: Option<FilesOut>,
}

fn bounds_text(b: &BoundsRule) -> String {
    match b {
        BoundsRule::Fixed(b) => format!(
            "fixed {}",
            b.h_mm
                .iter()
                .enumerate()
                .map(|(i, (lo, hi))| format!("{lo}<h{}<{hi}", i + 1))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        BoundsRule::AroundRuler { half_width_mm } => format!("ruler +- {half_width_mm} mm"),
    }
}

fn setting_out(s: &Setting) -> SettingOut {
    let (truth, l1, h) = match &s.truth {
        Truth::Fixed(g) => (s.name.clone(), Some(g.l1_mm), Some(g.h_mm)),
        Truth::Ranges { l1_mm, h_mm } => (
            format!(
                "ranges l1 {}..{}, h {} mm",
                l1_mm.0,
                l1_mm.1,
                h_mm.iter()
                    .map(|(a, b)| format!("{a}..{b}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            None,
            None,
        ),
    };
    SettingOut {
        truth,
        l1_mm: l1,
        h_mm: h,
        bounds: bounds_text(&s.bounds),
        relations: s.relations.iter().map(|r| r.to_string()).collect(),
        placement_sd_deg: s.noise.placement_sd.deg(),
        sensor_sd_deg: s.noise.sensor_sd.deg(),
        samples: s.noise.samples,
        ruler_sd_mm: s.noise.ruler_sd_mm,
        scored_from_deg: s.score_from.deg(),
        scored_to_deg: s.score_to.deg(),
        score_step_deg: s.score_step.deg(),
    }
}

fn beats(reference_deg: f64, ours_rad: f64) -> Option<f64> {
    fin(ours_rad).map(|o| 100.0 * (reference_deg - o) / reference_deg)
}

fn describe(s: &Setting, trials: usize, seed: u64) -> String {
    let o = setting_out(s);
    let truth = match (o.l1_mm, o.h_mm) {
        (Some(l1), Some(h)) => format!(
            "{} (l1 {l1} mm, h {} mm)",
            o.truth,
            h.map(|v| format!("{v}")).join("/")
        ),
        _ => o.truth.clone(),
    };
    format!(
        "seed {seed}; truth {truth}; placement sd {} deg, sensor sd {} deg x {} samples, ruler sd {} mm; bounds {}{}; {trials} trials; scored over {}..{} deg every {} deg",
        o.placement_sd_deg,
        o.sensor_sd_deg,
        o.samples,
        o.ruler_sd_mm,
        o.bounds,
        if o.relations.is_empty() {
            String::new()
        } else {
            format!(", {}", o.relations.join(", "))
        },
        o.scored_from_deg,
        o.scored_to_deg,
        o.score_step_deg
    )
}

/// Runs `exoglove evaluate`.
pub fn run(args: &EvaluateArgs) -> Result<()> {
    let s = setting(args)?;
    if args.advise_postures {
        return run_advice(args, &s);
    }
    let methods = methods(args)?;
    let plan = Plan::new(s, methods, args.trials, args.seed);
    plan.validate()?;
    let pool = pool(args.threads)?;
    let pb = bar(args.trials as u64, "evaluate");
    let eval = pool.install(|| exoglove_eval::evaluate_parallel(&plan, &|| pb.inc(1)))?;
    pb.finish_and_clear();

    let files = match &args.out {
        Some(dir) => Some(write_files(dir, &plan, &eval)?),
        None => None,
    };
    let method_out: Vec<MethodOut> = plan
        .methods
        .iter()
        .zip(&eval.summaries)
        .map(|(m, sm)| MethodOut {
            id: m.id.clone(),
            estimator: m.estimator.id(),
            // Rounded to 1e-9 deg: 30 deg, not 29.999999999999996.
            blocks_deg: m
                .blocks
                .iter()
                .map(|b| (b.deg() * 1e9).round() / 1e9)
                .collect(),
            failures: sm.failures,
            first_failure: sm.first_failure.clone(),
            rms: summary_out(&sm.rms),
            max: summary_out(&sm.max),
            rms_median_ci95_deg: interval_out(sm.rms_median_interval),
            max_median_ci95_deg: interval_out(sm.max_median_interval),
            reference: reference::figure(&plan.setting, m).map(|(c, f)| ReferenceOut {
                column: c.label(),
                rms_median_deg: f.rms_deg,
                max_median_deg: f.max_deg,
                rms_beats_by_percent: beats(f.rms_deg, sm.rms.median),
                max_beats_by_percent: beats(f.max_deg, sm.max.median),
            }),
        })
        .collect();
    let id = |i: usize| plan.methods[i].id.clone();
    let ranking_steps = eval
        .ranking
        .steps
        .iter()
        .map(|s| StepOut {
            better: id(s.better),
            worse: id(s.worse),
            median_rms_difference_deg: fin(s.comparison.difference),
            ci95_deg: interval_out(s.comparison.interval),
            tied: s.comparison.tied(),
            share_of_trials_better: s.comparison.share_a_better,
        })
        .collect();
    let reference_order = reference::order_checks(&plan, &eval)
        .into_iter()
        .map(|c| OrderCheckOut {
            better_by_reference: id(c.better_by_reference),
            worse_by_reference: id(c.worse_by_reference),
            reference_gap_deg: c.reference_gap_deg,
            reference_error_deg: c.reference_error_deg,
            ours_difference_deg: fin(c.ours.difference),
            ours_ci95_deg: interval_out(c.ours.interval),
            verdict: c.verdict.text(),
            consistent: c.verdict.consistent(),
        })
        .collect();
    let summary = EvaluateOut {
        seed: args.seed,
        trials: args.trials,
        setting: setting_out(&plan.setting),
        methods: method_out,
        ranking_by_rms: eval.ranking.order.iter().map(|&i| id(i)).collect(),
        ranking_by_rms_text: eval.ranking.text(id),
        ranking_steps,
        reference_order,
        files,
    };
    if args.json {
        return out::json(&summary);
    }
    let mut text = describe(&plan.setting, args.trials, args.seed);
    text += "\nfull-range theta error of the calibrated theta(alpha), deg (median over trials; CI = 95% bootstrap interval of the median; IQR = quartiles)";
    text += &format!(
        "\n{:<22} {:>7} {:>13} {:>15} {:>7} {:>8} {:>6}  {}",
        "method",
        "RMS",
        "RMS CI",
        "RMS IQR",
        "RMS p90",
        "max",
        "fail",
        "vs the notes' reference (median RMS / max)"
    );
    for m in &summary.methods {
        let sm = eval
            .summaries
            .iter()
            .find(|x| x.id == m.id)
            .context("summary")?;
        let iqr = format!("{}..{}", cell(sm.rms.q1), cell(sm.rms.q3));
        let ci = format!(
            "{}..{}",
            cell(sm.rms_median_interval.lo),
            cell(sm.rms_median_interval.hi)
        );
        let vs = match &m.reference {
            Some(r) => {
                let word = |p: Option<f64>| match p {
                    Some(p) if p >= 0.0 => format!("beats it by {p:.0}%"),
                    Some(p) => format!("{:.0}% worse", -p),
                    None => "n/a".into(),
                };
                format!(
                    "{}: {:.2} / {:.2}; RMS {}, max {}",
                    r.column,
                    r.rms_median_deg,
                    r.max_median_deg,
                    word(r.rms_beats_by_percent),
                    word(r.max_beats_by_percent)
                )
            }
            None => "-".into(),
        };
        text += &format!(
            "\n{:<22} {:>7} {:>13} {:>15} {:>7} {:>8} {:>6}  {}",
            m.id,
            cell(sm.rms.median),
            ci,
            iqr,
            cell(sm.rms.p90),
            cell(sm.max.median),
            m.failures,
            vs
        );
    }
    text += &format!(
        "\nranking by median RMS ('~': the paired 95% interval of the difference contains zero): {}",
        summary.ranking_by_rms_text
    );
    if !summary.reference_order.is_empty() {
        let agree = summary
            .reference_order
            .iter()
            .filter(|c| c.verdict == reference::Verdict::Agrees.text())
            .count();
        text += &format!(
            "\nvs the notes' order of their columns: {agree} of {} pairs agree significantly",
            summary.reference_order.len()
        );
        for c in summary
            .reference_order
            .iter()
            .filter(|c| c.verdict != reference::Verdict::Agrees.text())
        {
            text += &format!(
                "\n  notes: {} < {} by {:.2} deg (their Monte Carlo error +-{:.2}); here the difference is {} deg, 95% [{}..{}]: {}",
                c.better_by_reference,
                c.worse_by_reference,
                c.reference_gap_deg,
                c.reference_error_deg,
                opt_cell(c.ours_difference_deg),
                opt_cell(c.ours_ci95_deg[0]),
                opt_cell(c.ours_ci95_deg[1]),
                c.verdict
            );
        }
    }
    if let Some(f) = &summary.files {
        text += &format!(
            "\nwrote {}\n      {}\n      {}",
            f.csv.join("\n      "),
            f.svg,
            f.png
        );
    }
    out::line(&text)
}

fn write_files(dir: &Path, plan: &Plan, eval: &Evaluation) -> Result<FilesOut> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "trial",
        "method",
        "status",
        "rms_deg",
        "max_deg",
        "l1_mm",
        "h1_mm",
        "h2_mm",
        "h3_mm",
        "h4_mm",
        "ruler_h1_mm",
        "ruler_h2_mm",
        "ruler_h3_mm",
        "ruler_h4_mm",
        "failure",
    ])?;
    for t in &eval.trials {
        for (m, o) in plan.methods.iter().zip(&t.outcomes) {
            let (status, rms, max, why) = match o {
                Outcome::Scored(s) => (
                    "scored",
                    format!("{:.6}", s.rms.deg()),
                    format!("{:.6}", s.max.deg()),
                    String::new(),
                ),
                Outcome::Failed(w) => ("failed", String::new(), String::new(), w.clone()),
            };
            let mut rec = vec![t.trial.to_string(), m.id.clone(), status.into(), rms, max];
            rec.push(format!("{}", t.truth.l1_mm));
            rec.extend(t.truth.h_mm.iter().map(|v| format!("{v:.6}")));
            rec.extend(t.ruler_mm.iter().map(|v| format!("{v:.6}")));
            rec.push(why);
            w.write_record(&rec)?;
        }
    }
    let trials_csv = w.into_inner().context("CSV buffer")?;
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "method",
        "blocks_deg",
        "failures",
        "rms_median_deg",
        "rms_median_ci95_lo_deg",
        "rms_median_ci95_hi_deg",
        "rms_q1_deg",
        "rms_q3_deg",
        "rms_p10_deg",
        "rms_p90_deg",
        "max_median_deg",
        "max_q1_deg",
        "max_q3_deg",
        "max_p90_deg",
        "reference_rms_deg",
        "reference_max_deg",
    ])?;
    for (m, s) in plan.methods.iter().zip(&eval.summaries) {
        let c = |r: f64| fin(r).map(|d| format!("{d:.6}")).unwrap_or_default();
        let r = reference::figure(&plan.setting, m);
        w.write_record([
            m.id.clone(),
            blocks_text(&m.blocks),
            s.failures.to_string(),
            c(s.rms.median),
            c(s.rms_median_interval.lo),
            c(s.rms_median_interval.hi),
            c(s.rms.q1),
            c(s.rms.q3),
            c(s.rms.p10),
            c(s.rms.p90),
            c(s.max.median),
            c(s.max.q1),
            c(s.max.q3),
            c(s.max.p90),
            r.map(|(_, f)| f.rms_deg.to_string()).unwrap_or_default(),
            r.map(|(_, f)| f.max_deg.to_string()).unwrap_or_default(),
        ])?;
    }
    let summary_csv = w.into_inner().context("CSV buffer")?;
    let fig = box_figure(plan, eval);
    let svg = exoglove_plot::render_svg(&fig)?;
    let png = exoglove_plot::render_png(&fig)?;
    let dir = OutDir::create(dir)?;
    Ok(FilesOut {
        csv: vec![
            dir.write("evaluate-trials.csv", &trials_csv)?,
            dir.write("evaluate-summary.csv", &summary_csv)?,
        ],
        svg: dir.write("evaluate.svg", svg.as_bytes())?,
        png: dir.write("evaluate.png", &png)?,
    })
}

/// Box plots (p10, quartiles, median, p90) of the full-range RMS and max per
/// method, built from exoglove-plot's lines, with the notes' reference
/// medians as points. Method `i` sits at x = i; the legend names it.
fn box_figure(plan: &Plan, eval: &Evaluation) -> Figure {
    let cap = |v: f64, top: f64| if v.is_finite() { v.to_degrees() } else { top };
    let panel = |title: &str,
                 pick: fn(&exoglove_eval::MethodSummary) -> (&Summary, Interval),
                 ref_of: fn(&reference::Figure) -> f64| {
        let top = eval
            .summaries
            .iter()
            .map(|s| pick(s).0.p90)
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::max)
            .to_degrees()
            * 1.15
            + 1e-3;
        let mut lines = Vec::new();
        let mut refs = Vec::new();
        for (i, (m, s)) in plan.methods.iter().zip(&eval.summaries).enumerate() {
            let x = (i + 1) as f64;
            let (q, ci) = pick(s);
            let (p10, q1, med, q3, p90) = (
                cap(q.p10, top),
                cap(q.q1, top),
                cap(q.median, top),
                cap(q.q3, top),
                cap(q.p90, top),
            );
            // The notch: the median's 95% bootstrap interval (kept inside
            // the box); two notches that do not overlap differ.
            let (lo, hi) = (cap(ci.lo, top).clamp(q1, q3), cap(ci.hi, top).clamp(q1, q3));
            let (w, n) = (0.3, 0.15);
            lines.push(Line {
                label: format!("{} {}", i + 1, m.id),
                segments: vec![
                    vec![
                        (x - w, q1),
                        (x + w, q1),
                        (x + w, lo),
                        (x + n, med),
                        (x + w, hi),
                        (x + w, q3),
                        (x - w, q3),
                        (x - w, hi),
                        (x - n, med),
                        (x - w, lo),
                        (x - w, q1),
                    ],
                    vec![(x - n, med), (x + n, med)],
                    vec![(x, p10), (x, q1)],
                    vec![(x, q3), (x, p90)],
                ],
                color: i,
                width: 2,
            });
            if let Some((_, f)) = reference::figure(&plan.setting, m) {
                refs.push((x, ref_of(&f)));
            }
        }
        let mut scatters = Vec::new();
        if !refs.is_empty() {
            scatters.push(Scatter {
                label: "notes' reference median".into(),
                points: refs,
                tags: Vec::new(),
                color: 6,
                radius: 5,
            });
        }
        Panel {
            title: title.into(),
            x_label: "method (number in the legend)".into(),
            y_label: "deg".into(),
            x_range: Some((0.3, plan.methods.len() as f64 + 0.7 + 2.5)),
            y_from_zero: true,
            y_max: Some(top),
            lines,
            scatters,
            bands: Vec::new(),
            legend: LegendAt::UpperRight,
        }
    };
    let n = &plan.setting.noise;
    Figure {
        title: format!(
            "Calibration Monte Carlo: {} trials, placement {} deg, sensor {} deg x {}, ruler {} mm (seed {})",
            plan.trials,
            n.placement_sd.deg(),
            n.sensor_sd.deg(),
            n.samples,
            n.ruler_sd_mm,
            plan.seed
        ),
        panels: vec![
            panel(
                "full-range RMS error",
                |s| (&s.rms, s.rms_median_interval),
                |f| f.rms_deg,
            ),
            panel(
                "full-range max error",
                |s| (&s.max, s.max_median_interval),
                |f| f.max_deg,
            ),
        ],
        size: (1500, 650),
        note: Some(
            "boxes: quartiles and median, notched at the median's 95% bootstrap interval; whiskers: p10..p90; failed trials count as worst".into(),
        ),
    }
}

// -------------------------------------------------------------- advice ---

#[derive(Serialize)]
struct CandidateOut {
    blocks_deg: Vec<f64>,
    mean_rms_deg: f64,
    rms: SummaryOut,
    max: SummaryOut,
    failures: usize,
    /// (paper - this) / paper of the mean RMS, percent.
    better_than_paper_percent: f64,
}

#[derive(Serialize)]
struct SizeOut {
    blocks: usize,
    sets_scored: usize,
    best: Vec<CandidateOut>,
    evenly_spaced: CandidateOut,
}

#[derive(Serialize)]
struct AdviceOut {
    seed: u64,
    setting: SettingOut,
    estimator: &'static str,
    block_from_deg: f64,
    block_to_deg: f64,
    min_gap_deg: f64,
    search_trials: usize,
    validation_trials: usize,
    paper_0_30_60_90: CandidateOut,
    sizes: Vec<SizeOut>,
}

fn run_advice(args: &EvaluateArgs, s: &Setting) -> Result<()> {
    let (from, to) = range("--block-range", &args.block_range)?;
    let spec = AdviceSpec {
        sizes: args.sizes.clone(),
        block_from: Angle::from_deg(from),
        block_to: Angle::from_deg(to),
        min_gap: Angle::from_deg(args.min_gap_deg),
        estimator: match args.advise_estimator {
            AdviseEstimatorArg::Lsq => AdviceEstimator::LeastSquares,
            AdviseEstimatorArg::Map => AdviceEstimator::RulerMap,
        },
        keep: args.keep,
        ..AdviceSpec::new(args.trials)
    };
    let pool = pool(args.threads)?;
    let pb = bar(0, "advise (block sets scored)");
    let advice =
        pool.install(|| advise::advise(s, &spec, args.seed, &|n| pb.set_position(n as u64)))?;
    pb.finish_and_clear();
    let paper_mean = advice.paper.objective_rad;
    let cand = |c: &Candidate| CandidateOut {
        blocks_deg: c.blocks.iter().map(|b| b.deg()).collect(),
        mean_rms_deg: c.objective_rad.to_degrees(),
        rms: summary_out(&c.rms),
        max: summary_out(&c.max),
        failures: c.failures,
        better_than_paper_percent: 100.0 * (paper_mean - c.objective_rad) / paper_mean,
    };
    let o = AdviceOut {
        seed: args.seed,
        setting: setting_out(s),
        estimator: match spec.estimator {
            AdviceEstimator::LeastSquares => "lsq",
            AdviceEstimator::RulerMap => "map",
        },
        block_from_deg: from,
        block_to_deg: to,
        min_gap_deg: args.min_gap_deg,
        search_trials: spec.trials,
        validation_trials: spec.validation_trials,
        paper_0_30_60_90: cand(&advice.paper),
        sizes: advice
            .sizes
            .iter()
            .map(|z| SizeOut {
                blocks: z.size,
                sets_scored: z.evaluated,
                best: z.best.iter().map(cand).collect(),
                evenly_spaced: cand(&z.evenly_spaced),
            })
            .collect(),
    };
    if args.json {
        return out::json(&o);
    }
    let mut text = describe(s, args.trials, args.seed);
    text += &format!(
        "\nposture advice for estimator {}: blocks within {from}..{to} deg, at least {} deg apart; {} search trials, figures below on {} independent validation trials (common random numbers)",
        o.estimator, args.min_gap_deg, spec.trials, spec.validation_trials
    );
    let row = |label: &str, c: &CandidateOut| {
        format!(
            "\n  {:<12} {:<26} mean RMS {:.3}  median {}  p90 {}  max median {}  {:+.1}% vs 0/30/60/90{}",
            label,
            c.blocks_deg
                .iter()
                .map(|b| format!("{}", (b * 1e6).round() / 1e6))
                .collect::<Vec<_>>()
                .join("/"),
            c.mean_rms_deg,
            c.rms
                .median_deg
                .map_or("fail".into(), |v| format!("{v:.3}")),
            c.rms.p90_deg.map_or("fail".into(), |v| format!("{v:.3}")),
            c.max
                .median_deg
                .map_or("fail".into(), |v| format!("{v:.3}")),
            c.better_than_paper_percent,
            if c.failures > 0 {
                format!(" ({} failed)", c.failures)
            } else {
                String::new()
            }
        )
    };
    text += &row("paper", &o.paper_0_30_60_90);
    for z in &o.sizes {
        text += &format!("\n{} blocks ({} sets scored):", z.blocks, z.sets_scored);
        for (i, c) in z.best.iter().enumerate() {
            text += &row(&format!("best #{}", i + 1), c);
        }
        text += &row("evenly", &z.evenly_spaced);
    }
    text += "\n(+% = lower expected full-range RMS than the paper's blocks)";
    if let Some(best) = o
        .sizes
        .iter()
        .flat_map(|z| z.best.first())
        .min_by(|a, b| a.mean_rms_deg.total_cmp(&b.mean_rms_deg))
    {
        let est = if o.estimator == "map" { "map" } else { "lsq" };
        text += &format!(
            "\ncheck with: exoglove evaluate --methods optimal-lsq,{est}@{} --seed {}",
            best.blocks_deg
                .iter()
                .map(|b| format!("{}", (b * 1e6).round() / 1e6))
                .collect::<Vec<_>>()
                .join("/"),
            args.seed + 1
        );
    }
    out::line(&text)
}
