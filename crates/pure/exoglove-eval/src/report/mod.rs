//! The documents of a Monte Carlo of methods ([`EvaluateReport`]) and of a
//! posture advice ([`AdviceReport`]), built from the results: what every
//! face (`exoglove evaluate --json`, its text table, a binding) prints.
//!
//! Angles are [`Angle`]s (radians) inside; serialised, they are degrees
//! under keys ending in `_deg`, and a failed trial's infinity is `null`.
//! Two kinds of figure stay degrees inside: the reference table's (published
//! in degrees, [`reference::Figure`]) and the caller's own request
//! ([`AdviceAsGiven`]), echoed as given (60 deg through radians and back
//! would print as 59.99999999999999).
//!
//! The same results as tables of text cells ([`trials_rows`],
//! [`summary_rows`]) are what `exoglove evaluate --out` writes as CSV.

mod tables;

use exoglove_core::Angle;
use serde::{Serialize, Serializer};

pub use tables::{SUMMARY_HEADER, TRIALS_HEADER, summary_rows, trials_rows};

use crate::advise::{Advice, AdviceEstimator, AdviceSpec, Candidate};
use crate::reference::{self, PairCheck, Verdict};
use crate::stats::Summary;
use crate::uncertainty::{Comparison, Interval};
use crate::{BoundsRule, Evaluation, MethodSpec, MethodSummary, Plan, Setting, Truth};

/// A finite angle in deg, or `None` (`null`) for a failed trial's infinity.
fn finite_deg(a: Angle) -> Option<f64> {
    a.is_finite().then(|| a.deg())
}

fn ser_deg<S: Serializer>(a: &Angle, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(a.deg())
}

fn ser_finite_deg<S: Serializer>(a: &Angle, s: S) -> Result<S::Ok, S::Error> {
    finite_deg(*a).serialize(s)
}

fn ser_finite_pair<S: Serializer>(a: &[Angle; 2], s: S) -> Result<S::Ok, S::Error> {
    a.map(finite_deg).serialize(s)
}

fn ser_degs<S: Serializer>(a: &[Angle], s: S) -> Result<S::Ok, S::Error> {
    a.iter().map(|b| b.deg()).collect::<Vec<_>>().serialize(s)
}

/// Rounded to 1e-9 deg: 30, not 29.999999999999996.
fn ser_degs_rounded<S: Serializer>(a: &[Angle], s: S) -> Result<S::Ok, S::Error> {
    a.iter()
        .map(|b| (b.deg() * 1e9).round() / 1e9)
        .collect::<Vec<_>>()
        .serialize(s)
}

fn ser_verdict<S: Serializer>(v: &Verdict, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(v.text())
}

fn ser_estimator<S: Serializer>(e: &AdviceEstimator, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(e.id())
}

fn rad(r: f64) -> Angle {
    Angle::from_rad(r)
}

fn interval(i: Interval) -> [Angle; 2] {
    [rad(i.lo), rad(i.hi)]
}

/// Quantiles of a per-trial figure over the trials (failures infinite).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SummaryReport {
    /// Median.
    #[serde(rename = "median_deg", serialize_with = "ser_finite_deg")]
    pub median: Angle,
    /// First quartile.
    #[serde(rename = "q1_deg", serialize_with = "ser_finite_deg")]
    pub q1: Angle,
    /// Third quartile.
    #[serde(rename = "q3_deg", serialize_with = "ser_finite_deg")]
    pub q3: Angle,
    /// 10th percentile.
    #[serde(rename = "p10_deg", serialize_with = "ser_finite_deg")]
    pub p10: Angle,
    /// 90th percentile.
    #[serde(rename = "p90_deg", serialize_with = "ser_finite_deg")]
    pub p90: Angle,
    /// Mean of the scored (finite) trials.
    #[serde(rename = "mean_of_scored_deg", serialize_with = "ser_finite_deg")]
    pub mean_of_scored: Angle,
    /// Largest scored (finite) figure.
    #[serde(rename = "worst_scored_deg", serialize_with = "ser_finite_deg")]
    pub worst_scored: Angle,
}

impl SummaryReport {
    /// The quantiles of `s` (radians).
    pub fn new(s: &Summary) -> Self {
        SummaryReport {
            median: rad(s.median),
            q1: rad(s.q1),
            q3: rad(s.q3),
            p10: rad(s.p10),
            p90: rad(s.p90),
            mean_of_scored: rad(s.mean),
            worst_scored: rad(s.worst),
        }
    }
}

/// The cross-check's reference figure for a method's protocol (degrees, as
/// the reference table gives them).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReferenceReport {
    /// The reference table's column.
    pub column: &'static str,
    /// The reference's median full-range RMS, deg.
    pub rms_median_deg: f64,
    /// The reference's median full-range max, deg.
    pub max_median_deg: f64,
    /// (reference - ours) / reference of the median RMS, percent: positive
    /// beats it; `None` when our median failed.
    pub rms_beats_by_percent: Option<f64>,
    /// The same for the median max.
    pub max_beats_by_percent: Option<f64>,
}

/// (reference - ours) / reference, percent; `None` when ours failed.
fn beats(reference_deg: f64, ours: Angle) -> Option<f64> {
    finite_deg(ours).map(|o| 100.0 * (reference_deg - o) / reference_deg)
}

/// One method of the comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodReport {
    /// The method's id (`optimal`, `lsq@0/20/45/70`, ...).
    pub id: String,
    /// Its estimator's id.
    pub estimator: &'static str,
    /// Its blocks (serialised rounded to 1e-9 deg).
    #[serde(rename = "blocks_deg", serialize_with = "ser_degs_rounded")]
    pub blocks: Vec<Angle>,
    /// Trials in which it failed.
    pub failures: usize,
    /// The first failure's message.
    pub first_failure: Option<String>,
    /// Full-range RMS over the trials.
    pub rms: SummaryReport,
    /// Full-range max over the trials.
    pub max: SummaryReport,
    /// 95% bootstrap interval of the median RMS (seeded; failures count as
    /// infinite, shown as null).
    #[serde(rename = "rms_median_ci95_deg", serialize_with = "ser_finite_pair")]
    pub rms_median_ci95: [Angle; 2],
    /// 95% bootstrap interval of the median max.
    #[serde(rename = "max_median_ci95_deg", serialize_with = "ser_finite_pair")]
    pub max_median_ci95: [Angle; 2],
    /// The reference's figure for the same protocol, if it has one.
    pub reference: Option<ReferenceReport>,
}

impl MethodReport {
    /// Method `m`'s summary `sm` in `setting`.
    pub fn new(setting: &Setting, m: &MethodSpec, sm: &MethodSummary) -> Self {
        let median = |s: &Summary| rad(s.median);
        MethodReport {
            id: m.id.clone(),
            estimator: m.estimator.id(),
            blocks: m.blocks.clone(),
            failures: sm.failures,
            first_failure: sm.first_failure.clone(),
            rms: SummaryReport::new(&sm.rms),
            max: SummaryReport::new(&sm.max),
            rms_median_ci95: interval(sm.rms_median_interval),
            max_median_ci95: interval(sm.max_median_interval),
            reference: reference::figure(setting, m).map(|(c, f)| ReferenceReport {
                column: c.label(),
                rms_median_deg: f.rms_deg,
                max_median_deg: f.max_deg,
                rms_beats_by_percent: beats(f.rms_deg, median(&sm.rms)),
                max_beats_by_percent: beats(f.max_deg, median(&sm.max)),
            }),
        }
    }
}

/// One step of the ranking: `better` against the next method.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepReport {
    /// The method ranked better.
    pub better: String,
    /// The next one.
    pub worse: String,
    /// Median RMS of `worse` minus that of `better`.
    #[serde(
        rename = "median_rms_difference_deg",
        serialize_with = "ser_finite_deg"
    )]
    pub median_rms_difference: Angle,
    /// Paired-bootstrap 95% interval of that difference.
    #[serde(rename = "ci95_deg", serialize_with = "ser_finite_pair")]
    pub ci95: [Angle; 2],
    /// The interval contains zero: the data do not order the two.
    pub tied: bool,
    /// Share of the trials in which `better` had the smaller RMS.
    pub share_of_trials_better: f64,
}

impl StepReport {
    /// `better` against `worse`, compared by `c`.
    pub fn new(better: String, worse: String, c: &Comparison) -> Self {
        StepReport {
            better,
            worse,
            median_rms_difference: rad(c.difference),
            ci95: interval(c.interval),
            tied: c.tied(),
            share_of_trials_better: c.share_a_better,
        }
    }
}

/// A pair of the reference table's columns: the reference's order and ours.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OrderCheckReport {
    /// The method standing for the column the reference ranks better.
    pub better_by_reference: String,
    /// The method standing for the column it ranks worse.
    pub worse_by_reference: String,
    /// The reference's median RMS of the worse minus the better, deg.
    pub reference_gap_deg: f64,
    /// 95% Monte Carlo error of the reference's gap (two independent
    /// 300-trial medians), estimated from our intervals, deg.
    pub reference_error_deg: f64,
    /// Ours, paired: median RMS of `worse_by_reference` minus `better_by_reference`.
    #[serde(rename = "ours_difference_deg", serialize_with = "ser_finite_deg")]
    pub ours_difference: Angle,
    /// Its paired-bootstrap 95% interval.
    #[serde(rename = "ours_ci95_deg", serialize_with = "ser_finite_pair")]
    pub ours_ci95: [Angle; 2],
    /// The verdict (serialised as its text).
    #[serde(serialize_with = "ser_verdict")]
    pub verdict: Verdict,
    /// Whether the verdict is consistent with the reference.
    pub consistent: bool,
}

impl OrderCheckReport {
    /// The check `c`, its methods named by `id` (an index into the plan).
    pub fn new(c: &PairCheck, id: impl Fn(usize) -> String) -> Self {
        OrderCheckReport {
            better_by_reference: id(c.better_by_reference),
            worse_by_reference: id(c.worse_by_reference),
            reference_gap_deg: c.reference_gap_deg,
            reference_error_deg: c.reference_error_deg,
            ours_difference: rad(c.ours.difference),
            ours_ci95: interval(c.ours.interval),
            verdict: c.verdict,
            consistent: c.verdict.consistent(),
        }
    }
}

/// The simulated setting: truth, bounds, noise, scored range.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SettingReport {
    /// The truth's name (`pip`, `mp`, `custom`) or its ranges as text.
    pub truth: String,
    /// A fixed truth's l1, mm.
    pub l1_mm: Option<f64>,
    /// A fixed truth's h1..h4, mm.
    pub h_mm: Option<[f64; 4]>,
    /// The bounds given to the calibration, as text.
    pub bounds: String,
    /// The relations between the h, as text (`h1 < h3`).
    pub relations: Vec<String>,
    /// Placement error per posture, sd.
    #[serde(rename = "placement_sd_deg", serialize_with = "ser_deg")]
    pub placement_sd: Angle,
    /// Sensor noise per sample, sd.
    #[serde(rename = "sensor_sd_deg", serialize_with = "ser_deg")]
    pub sensor_sd: Angle,
    /// Samples per posture.
    pub samples: usize,
    /// Ruler error of each h, sd, mm.
    pub ruler_sd_mm: f64,
    /// Start of the scored range.
    #[serde(rename = "scored_from_deg", serialize_with = "ser_deg")]
    pub scored_from: Angle,
    /// End of the scored range.
    #[serde(rename = "scored_to_deg", serialize_with = "ser_deg")]
    pub scored_to: Angle,
    /// Step of the scored grid.
    #[serde(rename = "score_step_deg", serialize_with = "ser_deg")]
    pub score_step: Angle,
}

/// `fixed 20<h1<30, ...` or `ruler +- 5 mm`.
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

/// The truth's name and, when fixed, its l1 and h.
fn truth_text(s: &Setting) -> (String, Option<f64>, Option<[f64; 4]>) {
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

impl SettingReport {
    /// The setting `s`.
    pub fn new(s: &Setting) -> Self {
        let (truth, l1_mm, h_mm) = truth_text(s);
        SettingReport {
            truth,
            l1_mm,
            h_mm,
            bounds: bounds_text(&s.bounds),
            relations: s.relations.iter().map(|r| r.to_string()).collect(),
            placement_sd: s.noise.placement_sd,
            sensor_sd: s.noise.sensor_sd,
            samples: s.noise.samples,
            ruler_sd_mm: s.noise.ruler_sd_mm,
            scored_from: s.score_from,
            scored_to: s.score_to,
            score_step: s.score_step,
        }
    }
}

/// The files a caller wrote beside the document, as it names them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WrittenFiles {
    /// The CSV files.
    pub csv: Vec<String>,
    /// The SVG figure.
    pub svg: String,
    /// The PNG figure.
    pub png: String,
}

/// The comparison of methods: the setting, each method's figures, the
/// ranking with its paired steps, and our order against the reference's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvaluateReport {
    /// The master seed.
    pub seed: u64,
    /// Trials per method.
    pub trials: usize,
    /// The setting.
    pub setting: SettingReport,
    /// The methods, in plan order.
    pub methods: Vec<MethodReport>,
    /// Methods by median RMS, best first.
    pub ranking_by_rms: Vec<String>,
    /// The ranking with `~` between neighbours the data do not order (the
    /// paired 95% interval of their difference contains zero).
    pub ranking_by_rms_text: String,
    /// Each method of the ranking against the next.
    pub ranking_steps: Vec<StepReport>,
    /// Our order of the methods that reproduce the reference table's
    /// columns against the reference's (empty off the reference settings).
    pub reference_order: Vec<OrderCheckReport>,
    /// The files written beside the document (`null` when none).
    pub files: Option<WrittenFiles>,
}

impl EvaluateReport {
    /// The results `eval` of `plan`, with the reference comparisons; no files.
    pub fn new(plan: &Plan, eval: &Evaluation) -> Self {
        let id = |i: usize| plan.methods[i].id.clone();
        EvaluateReport {
            seed: plan.seed,
            trials: plan.trials,
            setting: SettingReport::new(&plan.setting),
            methods: plan
                .methods
                .iter()
                .zip(&eval.summaries)
                .map(|(m, sm)| MethodReport::new(&plan.setting, m, sm))
                .collect(),
            ranking_by_rms: eval.ranking.order.iter().map(|&i| id(i)).collect(),
            ranking_by_rms_text: eval.ranking.text(id),
            ranking_steps: eval
                .ranking
                .steps
                .iter()
                .map(|s| StepReport::new(id(s.better), id(s.worse), &s.comparison))
                .collect(),
            reference_order: reference::order_checks(plan, eval)
                .iter()
                .map(|c| OrderCheckReport::new(c, id))
                .collect(),
            files: None,
        }
    }
}

/// One block set of the advice, on the validation trials.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CandidateReport {
    /// The blocks, increasing.
    #[serde(rename = "blocks_deg", serialize_with = "ser_degs")]
    pub blocks: Vec<Angle>,
    /// Mean full-range RMS (the objective).
    #[serde(rename = "mean_rms_deg", serialize_with = "ser_deg")]
    pub mean_rms: Angle,
    /// Full-range RMS over the trials.
    pub rms: SummaryReport,
    /// Full-range max over the trials.
    pub max: SummaryReport,
    /// Failed fits.
    pub failures: usize,
    /// (paper - this) / paper of the mean RMS, percent.
    pub better_than_paper_percent: f64,
}

impl CandidateReport {
    /// `c`, against the paper's blocks' mean RMS `paper`.
    pub fn new(c: &Candidate, paper: &Candidate) -> Self {
        let p = paper.objective_rad;
        CandidateReport {
            blocks: c.blocks.clone(),
            mean_rms: rad(c.objective_rad),
            rms: SummaryReport::new(&c.rms),
            max: SummaryReport::new(&c.max),
            failures: c.failures,
            better_than_paper_percent: 100.0 * (p - c.objective_rad) / p,
        }
    }
}

/// The advice for one number of blocks.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SizeReport {
    /// Number of blocks.
    pub blocks: usize,
    /// Sets scored during the search.
    pub sets_scored: usize,
    /// The best sets, best first.
    pub best: Vec<CandidateReport>,
    /// Evenly spaced blocks over the range.
    pub evenly_spaced: CandidateReport,
}

/// The advice's block range and gap as the caller gave them, deg: echoed in
/// the document as given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdviceAsGiven {
    /// Lowest allowed block, deg.
    pub block_from_deg: f64,
    /// Highest allowed block, deg.
    pub block_to_deg: f64,
    /// Smallest gap between two blocks, deg.
    pub min_gap_deg: f64,
}

/// The posture advice: per number of blocks, the best sets and the evenly
/// spaced one, against the paper's 0/30/60/90.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AdviceReport {
    /// The master seed.
    pub seed: u64,
    /// The setting.
    pub setting: SettingReport,
    /// The estimator optimised for (serialised as `lsq` or `map`).
    #[serde(serialize_with = "ser_estimator")]
    pub estimator: AdviceEstimator,
    /// Lowest allowed block, deg, as given.
    pub block_from_deg: f64,
    /// Highest allowed block, deg, as given.
    pub block_to_deg: f64,
    /// Smallest gap between two blocks, deg, as given.
    pub min_gap_deg: f64,
    /// Trials of the search.
    pub search_trials: usize,
    /// Independent trials the figures are computed on.
    pub validation_trials: usize,
    /// The paper's blocks on the validation trials.
    pub paper_0_30_60_90: CandidateReport,
    /// Per number of blocks, in the order asked.
    pub sizes: Vec<SizeReport>,
}

impl AdviceReport {
    /// The advice `advice` of the search `spec` in setting `s` from `seed`,
    /// with the block range and gap as given.
    pub fn new(
        s: &Setting,
        spec: &AdviceSpec,
        given: AdviceAsGiven,
        advice: &Advice,
        seed: u64,
    ) -> Self {
        let paper = &advice.paper;
        AdviceReport {
            seed,
            setting: SettingReport::new(s),
            estimator: spec.estimator,
            block_from_deg: given.block_from_deg,
            block_to_deg: given.block_to_deg,
            min_gap_deg: given.min_gap_deg,
            search_trials: spec.trials,
            validation_trials: spec.validation_trials,
            paper_0_30_60_90: CandidateReport::new(paper, paper),
            sizes: advice
                .sizes
                .iter()
                .map(|z| SizeReport {
                    blocks: z.size,
                    sets_scored: z.evaluated,
                    best: z
                        .best
                        .iter()
                        .map(|c| CandidateReport::new(c, paper))
                        .collect(),
                    evenly_spaced: CandidateReport::new(&z.evenly_spaced, paper),
                })
                .collect(),
        }
    }

    /// The size's best set with the lowest mean RMS over all sizes.
    pub fn best(&self) -> Option<&CandidateReport> {
        self.sizes
            .iter()
            .flat_map(|z| z.best.first())
            .min_by(|a, b| a.mean_rms.rad().total_cmp(&b.mean_rms.rad()))
    }
}

#[cfg(test)]
mod tests {
    #![allow(
        clippy::float_cmp,
        reason = "the document carries the library's figures bit for bit"
    )]

    use super::*;
    use crate::advise::SizeAdvice;
    use crate::{NoiseModel, evaluate_serial};
    use serde_json::{Value, json};

    /// The keys of a JSON object, in the order written.
    struct Keys(Vec<String>);

    impl<'de> serde::Deserialize<'de> for Keys {
        fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            struct Visit;
            impl<'de> serde::de::Visitor<'de> for Visit {
                type Value = Keys;
                fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                    f.write_str("an object")
                }
                fn visit_map<A: serde::de::MapAccess<'de>>(
                    self,
                    mut m: A,
                ) -> Result<Keys, A::Error> {
                    let mut keys = Vec::new();
                    while let Some((k, _)) = m.next_entry::<String, serde::de::IgnoredAny>()? {
                        keys.push(k);
                    }
                    Ok(Keys(keys))
                }
            }
            d.deserialize_map(Visit)
        }
    }

    /// The keys of `t`'s document in order (a `Value` would sort them).
    fn keys<T: Serialize>(t: &T) -> Vec<String> {
        let text = serde_json::to_string(t).unwrap();
        serde_json::from_str::<Keys>(&text).unwrap().0
    }

    fn setting() -> Setting {
        Setting::paper_pip(NoiseModel::reference(Angle::from_deg(0.5)))
    }

    #[test]
    fn quantiles_are_degrees_and_a_failure_is_null() {
        let s = Summary {
            median: 0.01,
            q1: 0.005,
            q3: 0.02,
            p10: 0.001,
            p90: f64::INFINITY,
            mean: 0.012,
            worst: 0.03,
        };
        let r = SummaryReport::new(&s);
        let v = serde_json::to_value(&r).unwrap();
        assert_eq!(
            keys(&r),
            [
                "median_deg",
                "q1_deg",
                "q3_deg",
                "p10_deg",
                "p90_deg",
                "mean_of_scored_deg",
                "worst_scored_deg"
            ]
        );
        assert_eq!(v["median_deg"], json!(0.01f64.to_degrees()));
        assert_eq!(v["worst_scored_deg"], json!(0.03f64.to_degrees()));
        assert_eq!(v["p90_deg"], Value::Null);
    }

    #[test]
    fn the_setting_in_degrees_and_text() {
        let v = serde_json::to_value(SettingReport::new(&setting())).unwrap();
        assert_eq!(v["truth"], "pip");
        assert_eq!(v["l1_mm"], json!(30.0));
        assert_eq!(v["bounds"], "fixed 20<h1<30, 5<h2<12, 20<h3<30, 7<h4<15");
        assert_eq!(v["relations"], json!(["h1 < h3", "h2 < h4"]));
        assert_eq!(v["placement_sd_deg"], json!(0.5));
        assert_eq!(v["sensor_sd_deg"], json!(0.1));
        assert_eq!(v["scored_to_deg"], json!(90.0));
        let ranges = Setting {
            truth: Truth::Ranges {
                l1_mm: (28.0, 32.0),
                h_mm: [(20.0, 24.0), (7.0, 7.0), (24.0, 26.0), (10.0, 11.0)],
            },
            bounds: BoundsRule::AroundRuler { half_width_mm: 5.0 },
            ..setting()
        };
        let v = serde_json::to_value(SettingReport::new(&ranges)).unwrap();
        assert_eq!(
            v["truth"],
            "ranges l1 28..32, h 20..24, 7..7, 24..26, 10..11 mm"
        );
        assert_eq!((&v["l1_mm"], &v["h_mm"]), (&Value::Null, &Value::Null));
        assert_eq!(v["bounds"], "ruler +- 5 mm");
    }

    #[test]
    fn a_comparison_carries_the_summaries_in_degrees() {
        let methods = ["optimal-lsq", "three-posture"]
            .map(|m| MethodSpec::parse(m).unwrap())
            .to_vec();
        let plan = Plan::new(setting(), methods, 6, 3);
        let eval = evaluate_serial(&plan, &|| {}).unwrap();
        let report = EvaluateReport::new(&plan, &eval);
        let v = serde_json::to_value(&report).unwrap();
        assert_eq!(
            keys(&report),
            [
                "seed",
                "trials",
                "setting",
                "methods",
                "ranking_by_rms",
                "ranking_by_rms_text",
                "ranking_steps",
                "reference_order",
                "files"
            ]
        );
        assert_eq!(
            (v["seed"].as_u64(), v["trials"].as_u64()),
            (Some(3), Some(6))
        );
        assert_eq!(v["files"], Value::Null);
        let m = &v["methods"][0];
        assert_eq!(m["id"], "optimal-lsq");
        // Blocks to 1e-9 deg: 30, not 29.999999999999996.
        assert_eq!(m["blocks_deg"], json!([0.0, 30.0, 60.0, 90.0]));
        let s = &eval.summaries[0];
        assert_eq!(m["rms"]["median_deg"], json!(s.rms.median.to_degrees()));
        let ci = [s.rms_median_interval.lo, s.rms_median_interval.hi].map(f64::to_degrees);
        assert_eq!(m["rms_median_ci95_deg"], json!(ci));
        // The reference's 4-posture figures, and ours against them.
        let r = &m["reference"];
        assert_eq!(r["column"], "4 postures");
        let reference = r["rms_median_deg"].as_f64().unwrap();
        let beats = 100.0 * (reference - s.rms.median.to_degrees()) / reference;
        assert_eq!(r["rms_beats_by_percent"], json!(beats));
        assert_eq!(v["ranking_by_rms"].as_array().unwrap().len(), 2);
        assert_eq!(
            keys(&report.ranking_steps[0]),
            [
                "better",
                "worse",
                "median_rms_difference_deg",
                "ci95_deg",
                "tied",
                "share_of_trials_better"
            ]
        );
        // optimal-lsq against three-posture is one of the reference's pairs.
        let check = &v["reference_order"][0];
        assert_eq!(check["better_by_reference"], "optimal-lsq");
        assert_eq!(check["worse_by_reference"], "three-posture");
        let text = report.reference_order[0].verdict.text();
        assert_eq!(check["verdict"], text);
    }

    fn candidate(blocks_deg: &[f64], objective_rad: f64, failures: usize) -> Candidate {
        let rms = Summary::of(&[objective_rad * 0.9, objective_rad, f64::INFINITY]);
        Candidate {
            blocks: blocks_deg.iter().map(|&b| Angle::from_deg(b)).collect(),
            objective_rad,
            rms,
            max: Summary::of(&[2.0 * objective_rad]),
            failures,
        }
    }

    #[test]
    fn an_advice_against_the_paper_blocks() {
        let advice = Advice {
            paper: candidate(&[0.0, 30.0, 60.0, 90.0], 0.010, 0),
            sizes: vec![SizeAdvice {
                size: 3,
                best: vec![candidate(&[10.0, 65.0, 90.0], 0.008, 1)],
                evenly_spaced: candidate(&[0.0, 45.0, 90.0], 0.011, 0),
                evaluated: 155,
            }],
        };
        let spec = AdviceSpec {
            estimator: AdviceEstimator::RulerMap,
            ..AdviceSpec::new(8)
        };
        let given = AdviceAsGiven {
            block_from_deg: 0.0,
            block_to_deg: 60.0,
            min_gap_deg: 7.5,
        };
        let report = AdviceReport::new(&setting(), &spec, given, &advice, 5);
        let v = serde_json::to_value(&report).unwrap();
        assert_eq!(
            keys(&report),
            [
                "seed",
                "setting",
                "estimator",
                "block_from_deg",
                "block_to_deg",
                "min_gap_deg",
                "search_trials",
                "validation_trials",
                "paper_0_30_60_90",
                "sizes"
            ]
        );
        assert_eq!(v["estimator"], "map");
        // As given: 60 and 7.5, not 59.99999999999999 and 7.499999999999999.
        assert_eq!(
            (&v["block_to_deg"], &v["min_gap_deg"]),
            (&json!(60.0), &json!(7.5))
        );
        assert_eq!(v["search_trials"], json!(8));
        let paper = &v["paper_0_30_60_90"];
        assert_eq!(paper["better_than_paper_percent"], json!(0.0));
        assert_eq!(paper["mean_rms_deg"], json!(0.010f64.to_degrees()));
        assert_eq!(paper["rms"]["p90_deg"], Value::Null);
        let size = &v["sizes"][0];
        assert_eq!(
            (size["blocks"].as_u64(), size["sets_scored"].as_u64()),
            (Some(3), Some(155))
        );
        let best = &size["best"][0];
        assert_eq!(best["blocks_deg"][1], json!(Angle::from_deg(65.0).deg()));
        assert_eq!(
            best["better_than_paper_percent"],
            json!(100.0 * (0.010 - 0.008) / 0.010)
        );
        assert_eq!(best["failures"], json!(1));
        assert_eq!(report.best(), Some(&report.sizes[0].best[0]));
    }
}
