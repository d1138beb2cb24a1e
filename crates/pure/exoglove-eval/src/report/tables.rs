//! The tables of a Monte Carlo of methods, as text cells: one row per trial
//! and method ([`TRIALS_HEADER`], [`trials_rows`]) and one per method
//! ([`SUMMARY_HEADER`], [`summary_rows`]). Writing them (as CSV, into
//! files) is the caller's job.
//!
//! Angles are degrees to 1e-6; a failed trial's figures, and a quantile
//! that failures make infinite, are empty cells.

use crate::method::blocks_text;
use crate::{Evaluation, MethodSpec, MethodSummary, Outcome, Plan, TrialOutcome, reference};

/// The columns of [`trials_rows`].
pub const TRIALS_HEADER: [&str; 15] = [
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
];

/// The columns of [`summary_rows`].
pub const SUMMARY_HEADER: [&str; 16] = [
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
];

/// One row per trial and method of `eval` (the results of `plan`), trial by
/// trial, the methods in plan order: the true geometry, the ruler values,
/// and the scored figures or the failure's message.
pub fn trials_rows(plan: &Plan, eval: &Evaluation) -> Vec<[String; 15]> {
    eval.trials
        .iter()
        .flat_map(|t| {
            plan.methods
                .iter()
                .zip(&t.outcomes)
                .map(move |(m, o)| trial_row(t, m, o))
        })
        .collect()
}

fn trial_row(t: &TrialOutcome, m: &MethodSpec, o: &Outcome) -> [String; 15] {
    let (status, rms, max, why) = match o {
        Outcome::Scored(s) => (
            "scored",
            format!("{:.6}", s.rms.deg()),
            format!("{:.6}", s.max.deg()),
            String::new(),
        ),
        Outcome::Failed(w) => ("failed", String::new(), String::new(), w.clone()),
    };
    let [h1, h2, h3, h4] = t.truth.h_mm.map(|v| format!("{v:.6}"));
    let [r1, r2, r3, r4] = t.ruler_mm.map(|v| format!("{v:.6}"));
    [
        t.trial.to_string(),
        m.id.clone(),
        status.into(),
        rms,
        max,
        format!("{}", t.truth.l1_mm),
        h1,
        h2,
        h3,
        h4,
        r1,
        r2,
        r3,
        r4,
        why,
    ]
}

/// One row per method of `plan`, in plan order: its blocks, failures, the
/// quantiles of its figures over the trials of `eval`, and the reference's
/// figures for its protocol (empty where the reference has none).
pub fn summary_rows(plan: &Plan, eval: &Evaluation) -> Vec<[String; 16]> {
    plan.methods
        .iter()
        .zip(&eval.summaries)
        .map(|(m, s)| summary_row(plan, m, s))
        .collect()
}

fn summary_row(plan: &Plan, m: &MethodSpec, s: &MethodSummary) -> [String; 16] {
    let c = |r: f64| {
        if r.is_finite() {
            format!("{:.6}", r.to_degrees())
        } else {
            String::new()
        }
    };
    let r = reference::figure(&plan.setting, m);
    [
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
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{NoiseModel, Score, Setting, evaluate_serial};
    use exoglove_core::Angle;

    fn evaluation() -> (Plan, Evaluation) {
        let setting = Setting::paper_pip(NoiseModel::reference(Angle::from_deg(0.5)));
        let methods = ["optimal-lsq", "two-posture"]
            .map(|m| MethodSpec::parse(m).unwrap())
            .to_vec();
        let plan = Plan::new(setting, methods, 3, 3);
        let eval = evaluate_serial(&plan, &|| {}).unwrap();
        (plan, eval)
    }

    #[test]
    fn a_row_per_trial_and_method_in_degrees() {
        let (plan, mut eval) = evaluation();
        eval.trials[1].outcomes[0] = Outcome::Scored(Score {
            rms: Angle::from_deg(0.25),
            max: Angle::from_deg(1.5),
        });
        eval.trials[1].outcomes[1] = Outcome::Failed("no fit, \"h2\"".into());
        let rows = trials_rows(&plan, &eval);
        assert_eq!(rows.len(), 3 * 2);
        for row in &rows {
            assert_eq!(row.len(), TRIALS_HEADER.len());
        }
        assert_eq!(
            rows[2][..5],
            ["1", "optimal-lsq", "scored", "0.250000", "1.500000"]
        );
        // The paper's PIP joint: l1 as given, h to 1e-6 mm.
        assert_eq!(
            rows[2][5..10],
            ["30", "22.436400", "7.056400", "24.991500", "10.515600"]
        );
        assert_eq!(rows[2][14], "");
        assert_eq!(rows[3][..5], ["1", "two-posture", "failed", "", ""]);
        assert_eq!(rows[3][14], "no fit, \"h2\"");
    }

    #[test]
    fn a_row_per_method_with_the_reference() {
        let (plan, mut eval) = evaluation();
        eval.summaries[1].rms.p90 = f64::INFINITY;
        let rows = summary_rows(&plan, &eval);
        assert_eq!(rows.len(), 2);
        for row in &rows {
            assert_eq!(row.len(), SUMMARY_HEADER.len());
        }
        let s = &eval.summaries[0];
        assert_eq!(rows[0][..3], ["optimal-lsq", "0/30/60/90", "0"]);
        assert_eq!(rows[0][3], format!("{:.6}", s.rms.median.to_degrees()));
        let (_, f) = reference::figure(&plan.setting, &plan.methods[0]).unwrap();
        assert_eq!(
            rows[0][14..],
            [f.rms_deg.to_string(), f.max_deg.to_string()]
        );
        // A quantile that failures make infinite is an empty cell.
        assert_eq!((rows[1][1].as_str(), rows[1][9].as_str()), ("0/90", ""));
    }
}
