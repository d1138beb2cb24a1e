//! `exoglove design optimize`: run the search, render the front.

use anyhow::Result;
use exoglove_design::optimize::{self, Progress};
use exoglove_design::report::{self, DesignReport, OptimizeReport};
use rand::SeedableRng;
use std::time::{Duration, Instant};

use super::args::OptimizeArgs;
use super::files::{write_outputs, wrote};
use crate::out;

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

    fn update(&mut self, p: Progress, quiet: bool) {
        if !quiet && !self.shown && self.start.elapsed() > Duration::from_secs(1) {
            self.bar
                .set_draw_target(indicatif::ProgressDrawTarget::stderr());
            self.shown = true;
        }
        self.bar.set_length(p.total as u64);
        self.bar.set_position(p.done as u64);
    }
}

/// Runs `exoglove design optimize`.
pub fn run(args: &OptimizeArgs) -> Result<()> {
    let spec = args.search()?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(args.seed);
    let mut bar = LateBar::new();
    let front = optimize::search(&spec, &mut rng, &mut |p| bar.update(p, args.quiet))?;
    bar.bar.finish_and_clear();
    let shown = report::shown(&front, args.points);
    let figure = exoglove_plot::design::front_figure(&title(args), &front, &shown);
    let table = (report::FRONT_HEADER, report::front_rows(&front));
    let files = write_outputs(&args.out, "front", table, &figure)?;
    let flexion = args.flexion.as_given(args.step_deg);
    let mut summary = OptimizeReport::new(&spec, flexion, args.seed, &front, &shown);
    summary.files = Some(files);
    if args.json {
        out::json(&summary)
    } else {
        out::line(&render(args, &summary))
    }
}

fn title(args: &OptimizeArgs) -> String {
    format!(
        "Pareto front: l1 {}, h1 {}, h2 {}, h3 {}, h4 {} mm over {}..{} deg, margin {} mm (seed {})",
        args.l1_mm,
        args.h1_mm,
        args.h2_mm,
        args.h3_mm,
        args.h4_mm,
        args.flexion.theta_from_deg,
        args.flexion.theta_to_deg,
        args.margin_mm,
        args.seed
    )
}

/// The text summary: the search, the counts, the table of shown designs.
fn render(args: &OptimizeArgs, s: &OptimizeReport) -> String {
    let mut text = format!(
        "seed {}; l1 {} mm, h1 {} mm, h2 {} mm, h3 {} mm, h4 {} mm; flexion {}..{} deg in {} deg steps; margin {} mm",
        args.seed,
        args.l1_mm,
        args.h1_mm,
        args.h2_mm,
        args.h3_mm,
        args.h4_mm,
        s.theta_from_deg,
        s.theta_to_deg,
        s.theta_step_deg,
        s.margin_mm
    );
    text += &format!(
        "\nevaluated {} designs, {} feasible (Eqs 7-10 over the whole range); Pareto front {} designs, {} shown (spread over the front, by size)",
        s.evaluated,
        s.feasible,
        s.front_size,
        s.shown.len()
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
    for d in &s.shown {
        text += &design_row(d);
    }
    text += "\nmin_tau/F: smallest torque per newton of muscle force over the range, N mm/N; size: 2 l1 + h1 + h2 + h3 + h4";
    text += &s.files.as_ref().map(wrote).unwrap_or_default();
    text
}

fn design_row(d: &DesignReport) -> String {
    format!(
        "\n{:>3} {:>7.2} {:>7.2} {:>7.2} {:>7.2} {:>7.2} {:>7.4} {:>6.1} {:>11.3} {:>6.1} {:>8.2} {:>6.1}..{:<6.1}",
        d.rank,
        d.l1_mm,
        d.h_mm[0],
        d.h_mm[1],
        d.h_mm[2],
        d.h_mm[3],
        d.min_k,
        d.theta_at_min_k.deg(),
        d.min_torque_per_newton_nmm,
        d.theta_at_min_torque.deg(),
        d.size_mm,
        d.alpha_from.deg(),
        d.alpha_to.deg()
    )
}
