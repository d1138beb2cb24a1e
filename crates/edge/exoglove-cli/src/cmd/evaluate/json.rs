//! The typed results of `exoglove evaluate` as they are printed: degrees,
//! unit-suffixed keys, `null` for a failed trial's infinity. The same
//! structs feed the JSON (`--json`) and the text table.

use exoglove_eval::reference::{self, PairCheck, Verdict};
use exoglove_eval::stats::Summary;
use exoglove_eval::uncertainty::{Comparison, Interval};
use exoglove_eval::{BoundsRule, Evaluation, MethodSpec, MethodSummary, Plan, Setting, Truth};
use serde::{Serialize, Serializer};

/// A finite value in deg, or `None` (JSON `null`) for a failed trial's infinity.
pub fn fin(rad: f64) -> Option<f64> {
    rad.is_finite().then(|| rad.to_degrees())
}

fn interval_out(i: Interval) -> [Option<f64>; 2] {
    [fin(i.lo), fin(i.hi)]
}

/// Quantiles of a per-trial figure, deg.
#[derive(Serialize)]
pub struct SummaryOut {
    pub median_deg: Option<f64>,
    pub q1_deg: Option<f64>,
    pub q3_deg: Option<f64>,
    pub p10_deg: Option<f64>,
    pub p90_deg: Option<f64>,
    pub mean_of_scored_deg: Option<f64>,
    pub worst_scored_deg: Option<f64>,
}

impl SummaryOut {
    pub fn new(s: &Summary) -> Self {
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
}

/// The cross-check's reference figure for a method's protocol.
#[derive(Serialize)]
pub struct ReferenceOut {
    pub column: &'static str,
    pub rms_median_deg: f64,
    pub max_median_deg: f64,
    /// (reference - ours) / reference of the median RMS, percent: positive beats it.
    pub rms_beats_by_percent: Option<f64>,
    pub max_beats_by_percent: Option<f64>,
}

#[derive(Serialize)]
pub struct MethodOut {
    pub id: String,
    pub estimator: &'static str,
    pub blocks_deg: Vec<f64>,
    pub failures: usize,
    pub first_failure: Option<String>,
    pub rms: SummaryOut,
    pub max: SummaryOut,
    /// 95% bootstrap interval of the median RMS (seeded; failures count as
    /// infinite, shown as null).
    pub rms_median_ci95_deg: [Option<f64>; 2],
    /// 95% bootstrap interval of the median max.
    pub max_median_ci95_deg: [Option<f64>; 2],
    pub reference: Option<ReferenceOut>,
}

/// One step of the ranking: `better` against the next method.
#[derive(Serialize)]
pub struct StepOut {
    pub better: String,
    pub worse: String,
    /// Median RMS of `worse` minus that of `better`.
    pub median_rms_difference_deg: Option<f64>,
    /// Paired-bootstrap 95% interval of that difference.
    pub ci95_deg: [Option<f64>; 2],
    /// The interval contains zero: the data do not order the two.
    pub tied: bool,
    /// Share of the trials in which `better` had the smaller RMS.
    pub share_of_trials_better: f64,
}

/// A pair of the reference table's columns: the reference's order and ours.
#[derive(Serialize)]
pub struct OrderCheckOut {
    pub better_by_reference: String,
    pub worse_by_reference: String,
    pub reference_gap_deg: f64,
    /// 95% Monte Carlo error of the reference's gap (two independent
    /// 300-trial medians), estimated from our intervals.
    pub reference_error_deg: f64,
    /// Ours, paired: median RMS of `worse_by_reference` minus `better_by_reference`.
    pub ours_difference_deg: Option<f64>,
    pub ours_ci95_deg: [Option<f64>; 2],
    /// Printed as its text.
    #[serde(serialize_with = "verdict_text")]
    pub verdict: Verdict,
    pub consistent: bool,
}

fn verdict_text<S: Serializer>(v: &Verdict, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(v.text())
}

#[derive(Serialize)]
pub struct SettingOut {
    pub truth: String,
    pub l1_mm: Option<f64>,
    pub h_mm: Option<[f64; 4]>,
    pub bounds: String,
    pub relations: Vec<String>,
    pub placement_sd_deg: f64,
    pub sensor_sd_deg: f64,
    pub samples: usize,
    pub ruler_sd_mm: f64,
    pub scored_from_deg: f64,
    pub scored_to_deg: f64,
    pub score_step_deg: f64,
}

/// The files written with `--out`.
#[derive(Serialize)]
pub struct FilesOut {
    pub csv: Vec<String>,
    pub svg: String,
    pub png: String,
}

#[derive(Serialize)]
pub struct EvaluateOut {
    pub seed: u64,
    pub trials: usize,
    pub setting: SettingOut,
    pub methods: Vec<MethodOut>,
    /// Methods by median RMS, best first.
    pub ranking_by_rms: Vec<String>,
    /// The ranking with `~` between neighbours the data do not order (the
    /// paired 95% interval of their difference contains zero).
    pub ranking_by_rms_text: String,
    pub ranking_steps: Vec<StepOut>,
    /// Our order of the methods that reproduce the reference table's
    /// columns against the reference's (empty off the reference settings).
    pub reference_order: Vec<OrderCheckOut>,
    pub files: Option<FilesOut>,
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

fn truth_out(s: &Setting) -> (String, Option<f64>, Option<[f64; 4]>) {
    match &s.truth {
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
    }
}

impl SettingOut {
    pub fn new(s: &Setting) -> Self {
        let (truth, l1_mm, h_mm) = truth_out(s);
        SettingOut {
            truth,
            l1_mm,
            h_mm,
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
}

/// (reference - ours) / reference, percent; `None` when ours failed.
fn beats(reference_deg: f64, ours_rad: f64) -> Option<f64> {
    fin(ours_rad).map(|o| 100.0 * (reference_deg - o) / reference_deg)
}

impl MethodOut {
    fn new(setting: &Setting, m: &MethodSpec, sm: &MethodSummary) -> Self {
        MethodOut {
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
            rms: SummaryOut::new(&sm.rms),
            max: SummaryOut::new(&sm.max),
            rms_median_ci95_deg: interval_out(sm.rms_median_interval),
            max_median_ci95_deg: interval_out(sm.max_median_interval),
            reference: reference::figure(setting, m).map(|(c, f)| ReferenceOut {
                column: c.label(),
                rms_median_deg: f.rms_deg,
                max_median_deg: f.max_deg,
                rms_beats_by_percent: beats(f.rms_deg, sm.rms.median),
                max_beats_by_percent: beats(f.max_deg, sm.max.median),
            }),
        }
    }
}

fn step_out(better: String, worse: String, c: &Comparison) -> StepOut {
    StepOut {
        better,
        worse,
        median_rms_difference_deg: fin(c.difference),
        ci95_deg: interval_out(c.interval),
        tied: c.tied(),
        share_of_trials_better: c.share_a_better,
    }
}

fn order_check_out(c: &PairCheck, id: impl Fn(usize) -> String) -> OrderCheckOut {
    OrderCheckOut {
        better_by_reference: id(c.better_by_reference),
        worse_by_reference: id(c.worse_by_reference),
        reference_gap_deg: c.reference_gap_deg,
        reference_error_deg: c.reference_error_deg,
        ours_difference_deg: fin(c.ours.difference),
        ours_ci95_deg: interval_out(c.ours.interval),
        verdict: c.verdict,
        consistent: c.verdict.consistent(),
    }
}

impl EvaluateOut {
    /// The results of `plan`, with the reference comparisons.
    pub fn new(plan: &Plan, eval: &Evaluation, files: Option<FilesOut>) -> Self {
        let id = |i: usize| plan.methods[i].id.clone();
        let methods = plan
            .methods
            .iter()
            .zip(&eval.summaries)
            .map(|(m, sm)| MethodOut::new(&plan.setting, m, sm))
            .collect();
        let ranking_steps = eval
            .ranking
            .steps
            .iter()
            .map(|s| step_out(id(s.better), id(s.worse), &s.comparison))
            .collect();
        let reference_order = reference::order_checks(plan, eval)
            .iter()
            .map(|c| order_check_out(c, id))
            .collect();
        EvaluateOut {
            seed: plan.seed,
            trials: plan.trials,
            setting: SettingOut::new(&plan.setting),
            methods,
            ranking_by_rms: eval.ranking.order.iter().map(|&i| id(i)).collect(),
            ranking_by_rms_text: eval.ranking.text(id),
            ranking_steps,
            reference_order,
            files,
        }
    }
}
