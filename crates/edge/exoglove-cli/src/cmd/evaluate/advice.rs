//! `exoglove evaluate --advise-postures`: the typed advice as printed (JSON
//! structs) and its text.

use exoglove_eval::Setting;
use exoglove_eval::advise::{Advice, AdviceEstimator, Candidate};
use serde::{Serialize, Serializer};

use super::args::AdviceInput;
use super::json::{SettingOut, SummaryOut};
use super::table;

#[derive(Serialize)]
pub struct CandidateOut {
    pub blocks_deg: Vec<f64>,
    pub mean_rms_deg: f64,
    pub rms: SummaryOut,
    pub max: SummaryOut,
    pub failures: usize,
    /// (paper - this) / paper of the mean RMS, percent.
    pub better_than_paper_percent: f64,
}

#[derive(Serialize)]
pub struct SizeOut {
    pub blocks: usize,
    pub sets_scored: usize,
    pub best: Vec<CandidateOut>,
    pub evenly_spaced: CandidateOut,
}

#[derive(Serialize)]
pub struct AdviceOut {
    pub seed: u64,
    pub setting: SettingOut,
    /// Printed as `lsq` or `map`.
    #[serde(serialize_with = "estimator_id")]
    pub estimator: AdviceEstimator,
    pub block_from_deg: f64,
    pub block_to_deg: f64,
    pub min_gap_deg: f64,
    pub search_trials: usize,
    pub validation_trials: usize,
    pub paper_0_30_60_90: CandidateOut,
    pub sizes: Vec<SizeOut>,
    /// Trials per method in the setting line of the text.
    #[serde(skip)]
    pub trials: usize,
}

/// The estimator's name in `--methods` (`lsq@...`, `map@...`).
fn estimator_name(e: AdviceEstimator) -> &'static str {
    match e {
        AdviceEstimator::LeastSquares => "lsq",
        AdviceEstimator::RulerMap => "map",
    }
}

fn estimator_id<S: Serializer>(e: &AdviceEstimator, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(estimator_name(*e))
}

impl CandidateOut {
    fn new(c: &Candidate, paper_mean_rad: f64) -> Self {
        CandidateOut {
            blocks_deg: c.blocks.iter().map(|b| b.deg()).collect(),
            mean_rms_deg: c.objective_rad.to_degrees(),
            rms: SummaryOut::new(&c.rms),
            max: SummaryOut::new(&c.max),
            failures: c.failures,
            better_than_paper_percent: 100.0 * (paper_mean_rad - c.objective_rad) / paper_mean_rad,
        }
    }
}

impl AdviceOut {
    /// The advice as printed; `min_gap_deg` and `seed` as the user gave them.
    pub fn new(
        s: &Setting,
        input: &AdviceInput,
        advice: &Advice,
        min_gap_deg: f64,
        seed: u64,
        trials: usize,
    ) -> Self {
        let paper = advice.paper.objective_rad;
        let spec = &input.spec;
        AdviceOut {
            seed,
            setting: SettingOut::new(s),
            estimator: spec.estimator,
            block_from_deg: input.block_from_deg,
            block_to_deg: input.block_to_deg,
            min_gap_deg,
            search_trials: spec.trials,
            validation_trials: spec.validation_trials,
            paper_0_30_60_90: CandidateOut::new(&advice.paper, paper),
            sizes: advice
                .sizes
                .iter()
                .map(|z| SizeOut {
                    blocks: z.size,
                    sets_scored: z.evaluated,
                    best: z.best.iter().map(|c| CandidateOut::new(c, paper)).collect(),
                    evenly_spaced: CandidateOut::new(&z.evenly_spaced, paper),
                })
                .collect(),
            trials,
        }
    }
}

/// `0/27.5/60` (blocks to 1e-6 deg).
fn blocks(c: &CandidateOut) -> String {
    c.blocks_deg
        .iter()
        .map(|b| format!("{}", (b * 1e6).round() / 1e6))
        .collect::<Vec<_>>()
        .join("/")
}

fn row(label: &str, c: &CandidateOut) -> String {
    format!(
        "\n  {:<12} {:<26} mean RMS {:.3}  median {}  p90 {}  max median {}  {:+.1}% vs 0/30/60/90{}",
        label,
        blocks(c),
        c.mean_rms_deg,
        table::cell(c.rms.median_deg),
        table::cell(c.rms.p90_deg),
        table::cell(c.max.median_deg),
        c.better_than_paper_percent,
        if c.failures > 0 {
            format!(" ({} failed)", c.failures)
        } else {
            String::new()
        }
    )
}

/// The whole text output of the advice.
pub fn render(o: &AdviceOut) -> String {
    let mut text = table::describe(&o.setting, o.trials, o.seed);
    text += &format!(
        "\nposture advice for estimator {}: blocks within {}..{} deg, at least {} deg apart; {} search trials, figures below on {} independent validation trials (common random numbers)",
        estimator_name(o.estimator),
        o.block_from_deg,
        o.block_to_deg,
        o.min_gap_deg,
        o.search_trials,
        o.validation_trials
    );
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
        text += &format!(
            "\ncheck with: exoglove evaluate --methods optimal-lsq,{}@{} --seed {}",
            estimator_name(o.estimator),
            blocks(best),
            o.seed + 1
        );
    }
    text
}
