//! Guided calibration's participant at a terminal: prompts, Enter, a
//! progress bar (or the simulated user, who needs no Enter).

use exoglove_core::Angle;
use exoglove_live::guided::{GuidedError, Participant, Phase};
use exoglove_sim_runner::SimHandle;
use indicatif::{ProgressBar, ProgressStyle};
use std::sync::Arc;

/// Terminal participant: prompts, waits for Enter (unless `auto`), shows a progress bar.
pub struct TerminalUser {
    bar: Option<ProgressBar>,
    sim: Option<Arc<SimHandle>>,
    quiet: bool,
}

impl TerminalUser {
    /// A person at this terminal (`sim: None`), or the simulated user
    /// (`sim: Some`), who needs no Enter.
    pub fn new(sim: Option<Arc<SimHandle>>, quiet: bool) -> Self {
        TerminalUser {
            bar: None,
            sim,
            quiet,
        }
    }
}

impl Participant for TerminalUser {
    fn place(&mut self, block: Angle, k: usize, n: usize) -> Result<(), GuidedError> {
        let msg = format!(
            "posture {}/{}: rest the hand on the standard block's {:.0} deg face (MP and PIP joints at {:.0} deg; DIP follows)",
            k + 1,
            n,
            block.deg(),
            block.deg()
        );
        match &self.sim {
            Some(sim) => {
                if !self.quiet {
                    eprintln!("{msg} [simulated user]");
                }
                let now = sim.now_us();
                sim.device().hand_mut().place(block, now);
            }
            None => {
                eprintln!("{msg}, then press Enter (q + Enter to cancel)");
                let mut line = String::new();
                std::io::stdin()
                    .read_line(&mut line)
                    .map_err(|_| GuidedError::Cancelled)?;
                if line.trim() == "q" {
                    return Err(GuidedError::Cancelled);
                }
            }
        }
        if !self.quiet {
            let bar = ProgressBar::new(100);
            bar.set_style(
                ProgressStyle::with_template("  {prefix:>9} [{bar:30}] {pos:>3}% {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            self.bar = Some(bar);
        }
        Ok(())
    }

    fn progress(&mut self, phase: Phase, fraction: f64, stillness_sd: Angle) {
        if let Some(bar) = &self.bar {
            #[allow(
                clippy::cast_possible_truncation,
                clippy::cast_sign_loss,
                reason = "fraction is 0..=1"
            )]
            bar.set_position((fraction.clamp(0.0, 1.0) * 100.0) as u64);
            match phase {
                Phase::Settling => {
                    bar.set_prefix("settling");
                    bar.set_message(format!("stillness: alpha sd {:.3} deg", stillness_sd.deg()));
                }
                Phase::Capturing => {
                    bar.set_prefix("capturing");
                    bar.set_message(String::new());
                }
            }
        }
    }

    fn captured(&mut self, _block: Angle) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}
