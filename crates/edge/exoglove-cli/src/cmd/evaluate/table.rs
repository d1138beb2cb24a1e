//! The text output of `exoglove evaluate`: the setting line, the table of
//! methods with the cross-check's reference figures, the ranking and the
//! pairs whose order differs from the reference's. Rendered from the
//! library's report.

use exoglove_core::Angle;
use exoglove_eval::reference::Verdict;
use exoglove_eval::report::{
    EvaluateReport, MethodReport, OrderCheckReport, ReferenceReport, SettingReport, WrittenFiles,
};

/// A figure in deg to three decimals, or `fail` for a failed trial.
pub fn cell(a: Angle) -> String {
    if a.is_finite() {
        format!("{:.3}", a.deg())
    } else {
        "fail".into()
    }
}

/// A signed difference in deg to three decimals, or `fail`.
fn signed_cell(a: Angle) -> String {
    if a.is_finite() {
        format!("{:+.3}", a.deg())
    } else {
        "fail".into()
    }
}

/// One line on the setting: seed, truth, noise, bounds, trials, scored range.
pub fn describe(o: &SettingReport, trials: usize, seed: u64) -> String {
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
        o.placement_sd.deg(),
        o.sensor_sd.deg(),
        o.samples,
        o.ruler_sd_mm,
        o.bounds,
        if o.relations.is_empty() {
            String::new()
        } else {
            format!(", {}", o.relations.join(", "))
        },
        o.scored_from.deg(),
        o.scored_to.deg(),
        o.score_step.deg()
    )
}

/// The whole text output of a comparison of methods.
pub fn render(o: &EvaluateReport) -> String {
    let mut text = describe(&o.setting, o.trials, o.seed);
    text += "\nfull-range theta error of the calibrated theta(alpha), deg (median over trials; CI = 95% bootstrap interval of the median; IQR = quartiles)";
    text += &row(
        "method",
        ["RMS", "RMS CI", "RMS IQR", "RMS p90", "max", "fail"].map(String::from),
        "vs the cross-check reference (median RMS / max)",
    );
    for m in &o.methods {
        text += &method_row(m);
    }
    text += &format!(
        "\nranking by median RMS ('~': the paired 95% interval of the difference contains zero): {}",
        o.ranking_by_rms_text
    );
    text += &reference_order(&o.reference_order);
    if let Some(f) = &o.files {
        text += &files(f);
    }
    text
}

fn row(id: &str, cells: [String; 6], vs: &str) -> String {
    let [rms, ci, iqr, p90, max, fail] = cells;
    format!("\n{id:<22} {rms:>7} {ci:>13} {iqr:>15} {p90:>7} {max:>8} {fail:>6}  {vs}")
}

fn method_row(m: &MethodReport) -> String {
    let [lo, hi] = m.rms_median_ci95;
    let cells = [
        cell(m.rms.median),
        format!("{}..{}", cell(lo), cell(hi)),
        format!("{}..{}", cell(m.rms.q1), cell(m.rms.q3)),
        cell(m.rms.p90),
        cell(m.max.median),
        m.failures.to_string(),
    ];
    let vs = m.reference.as_ref().map_or_else(|| "-".into(), versus);
    row(&m.id, cells, &vs)
}

/// `4 postures: 0.29 / 0.52; RMS beats it by 5%, max 3% worse`.
fn versus(r: &ReferenceReport) -> String {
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

/// How many reference pairs agree, and each that does not.
fn reference_order(checks: &[OrderCheckReport]) -> String {
    if checks.is_empty() {
        return String::new();
    }
    let agree = checks
        .iter()
        .filter(|c| c.verdict == Verdict::Agrees)
        .count();
    let mut text = format!(
        "\nvs the cross-check reference's order of its columns: {agree} of {} pairs agree significantly",
        checks.len()
    );
    for c in checks.iter().filter(|c| c.verdict != Verdict::Agrees) {
        text += &format!(
            "\n  reference: {} < {} by {:.2} deg (its Monte Carlo error +-{:.2}); here the difference is {} deg, 95% [{}..{}]: {}",
            c.better_by_reference,
            c.worse_by_reference,
            c.reference_gap_deg,
            c.reference_error_deg,
            signed_cell(c.ours_difference),
            signed_cell(c.ours_ci95[0]),
            signed_cell(c.ours_ci95[1]),
            c.verdict.text()
        );
    }
    text
}

fn files(f: &WrittenFiles) -> String {
    format!(
        "\nwrote {}\n      {}\n      {}",
        f.csv.join("\n      "),
        f.svg,
        f.png
    )
}
