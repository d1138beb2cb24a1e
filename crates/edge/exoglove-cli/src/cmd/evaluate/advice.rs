//! The text of `exoglove evaluate --advise-postures`, rendered from the
//! library's report.

use exoglove_eval::report::{AdviceReport, CandidateReport};

use super::table;

/// `0/27.5/60` (blocks to 1e-6 deg).
fn blocks(c: &CandidateReport) -> String {
    c.blocks
        .iter()
        .map(|b| format!("{}", (b.deg() * 1e6).round() / 1e6))
        .collect::<Vec<_>>()
        .join("/")
}

fn row(label: &str, c: &CandidateReport) -> String {
    format!(
        "\n  {:<12} {:<26} mean RMS {:.3}  median {}  p90 {}  max median {}  {:+.1}% vs 0/30/60/90{}",
        label,
        blocks(c),
        c.mean_rms.deg(),
        table::cell(c.rms.median),
        table::cell(c.rms.p90),
        table::cell(c.max.median),
        c.better_than_paper_percent,
        if c.failures > 0 {
            format!(" ({} failed)", c.failures)
        } else {
            String::new()
        }
    )
}

/// The whole text output of the advice.
pub fn render(o: &AdviceReport) -> String {
    let mut text = table::describe(&o.setting, o.search_trials, o.seed);
    text += &format!(
        "\nposture advice for estimator {}: blocks within {}..{} deg, at least {} deg apart; {} search trials, figures below on {} independent validation trials (common random numbers)",
        o.estimator.id(),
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
    if let Some(best) = o.best() {
        text += &format!(
            "\ncheck with: exoglove evaluate --methods optimal-lsq,{}@{} --seed {}",
            o.estimator.id(),
            blocks(best),
            o.seed + 1
        );
    }
    text
}
