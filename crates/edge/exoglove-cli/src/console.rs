//! The terminal face of a live session: renders the runtime's events as
//! lines on stderr (the calibration table on stdout), honours `--quiet`
//! (what changes what the glove does, a token a client needs and warnings
//! are shown even then), and is the person at the terminal whom a guided
//! calibration asks to place the fingers (or shows the simulated user's
//! progress). In a two-glove run every line of a glove starts with its hand.

use exoglove_runtime::{
    Angle, Event, GuidedError, Hand, Participant, Phase, Reporter, SafetyEvent, StatusMsg,
    device_id_hex,
};
use indicatif::{ProgressBar, ProgressStyle};
use std::collections::BTreeSet;
use std::sync::{Mutex, PoisonError};

/// Prints a session's events.
#[derive(Debug, Default)]
pub struct Console {
    /// Less output.
    quiet: bool,
    /// Whether the run drives the muscles: then a latched Stop is loud on
    /// every status line. Without force feedback the glove's latch is the
    /// run's own (its startup calibration or profile check ended with a
    /// Stop) and says so quietly, until a Stop the host did not expect.
    force_feedback: bool,
    /// The gloves that saw a real Stop (a safety event) since their last
    /// re-arm: their latch is loud whatever the run.
    stopped: Mutex<BTreeSet<Option<Hand>>>,
    /// The calibration table on stderr (stdout carries a JSON document).
    table_on_stderr: bool,
}

impl Console {
    /// A console, `quiet` or not, for a run with or without force feedback.
    pub fn new(quiet: bool, force_feedback: bool) -> Console {
        Console {
            quiet,
            force_feedback,
            stopped: Mutex::default(),
            table_on_stderr: false,
        }
    }

    /// The calibration table on stderr when `yes` (stdout then carries a
    /// JSON document).
    pub fn table_on_stderr(mut self, yes: bool) -> Console {
        self.table_on_stderr = yes;
        self
    }

    /// The latch on `hand`'s status line: loud (`STOP LATCHED`) with force
    /// feedback or after a real Stop, else what it means there.
    fn latch_note(&self, hand: Option<Hand>) -> &'static str {
        let stopped = self
            .stopped
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .contains(&hand);
        if self.force_feedback || stopped {
            ", STOP LATCHED"
        } else {
            ", glove: latched (force feedback off)"
        }
    }

    fn note_safety(&self, hand: Option<Hand>, event: &SafetyEvent) {
        let mut stopped = self.stopped.lock().unwrap_or_else(PoisonError::into_inner);
        match event {
            SafetyEvent::Rearmed => {
                stopped.remove(&hand);
            }
            SafetyEvent::WatchdogTrip { .. } => {}
            _ => {
                stopped.insert(hand);
            }
        }
    }
}

impl Reporter for Console {
    fn event(&self, hand: Option<Hand>, event: Event<'_>) {
        let who = hand.map(|h| format!("{h}: ")).unwrap_or_default();
        let quiet = self.quiet;
        // Lines shown unless --quiet, and lines always shown.
        let info = |line: String| {
            if !quiet {
                eprintln!("{who}{line}");
            }
        };
        let always = |line: String| eprintln!("{who}{line}");
        match event {
            Event::SimStarted { address, seed } => {
                info(format!("sim: simulated glove on {address} (seed {seed})"));
            }
            Event::Dashboard {
                url,
                banner,
                gloves,
            } => {
                let both = if gloves > 1 { " (both hands)" } else { "" };
                info(format!("dashboard: {url}{both}"));
                // The token and the exposure warning even when quiet:
                // without them a local client cannot drive the server, and
                // a network bind is loud.
                always(banner.to_owned());
            }
            Event::HapticsChannels {
                channels,
                token,
                hands,
            } => {
                let token_note = token.map_or_else(
                    || "the dashboard token (also in the run file)".to_owned(),
                    |t| format!("token {t}"),
                );
                let named = if hands.is_empty() {
                    String::new()
                } else {
                    format!(
                        ", joints named with their hand ({})",
                        hands
                            .iter()
                            .map(|h| format!("{h}.index.pip"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                };
                // Even when quiet: a client needs the token.
                always(format!(
                    "haptics: commands from applications on {}{named}; every message carries {token_note}",
                    channels.join(", ")
                ));
            }
            Event::NoHapticsChannel => info(
                "haptics: no command channel (--haptics-in, --osc-in or the dashboard)".into(),
            ),
            Event::ForceOn { objects } => info(format!(
                "force feedback: ON ({objects} objects); `exoglove stop` or Ctrl-C vents every muscle"
            )),
            Event::Smoothing(s) => info(format!(
                "smoothing: One Euro, {:.1} Hz at rest (lag {:.0} ms for slow motion)",
                s.min_cutoff_hz,
                s.slow_motion_lag_s() * 1e3
            )),
            Event::CalibratingOnSim => info(
                "calibrating against the simulated glove (four block postures; the simulated user places the fingers)".into(),
            ),
            Event::Calibrated(table) => {
                let head = hand.map(|h| format!("calibration of the {h} hand:\n"));
                let text = format!("{}{table}", head.unwrap_or_default());
                if self.table_on_stderr {
                    eprintln!("{text}");
                } else {
                    // A closed stdout is not an error here: the run goes on.
                    let _ = crate::out::line(&text);
                }
                // After the table, on stderr: joints whose fit block
                // placement and sensor noise cannot explain.
                for w in &table.warnings {
                    always(format!("warning: {w}"));
                }
            }
            Event::ProfileInstalled {
                path,
                user,
                created,
            } => info(format!(
                "profile: {} (user {user}, {created})",
                path.display()
            )),
            Event::NominalGeometry { device } => always(format!(
                "warning: no --profile or --user: measuring with the glove description's nominal geometry; angles may be off by degrees until you calibrate (exoglove calibrate --device {device} --user NAME)"
            )),
            Event::Warning(w) => always(format!("warning: {w}")),
            Event::Note(n) => always(n.to_owned()),
            Event::Status(s) => info(status_line(s, self.latch_note(hand))),
            // Always printed, even with --quiet: these change what the glove does.
            Event::Safety(e) => {
                self.note_safety(hand, e);
                always(safety_line(e));
            }
            Event::Connected {
                device_id,
                firmware,
                link,
            } => info(format!(
                "device: connected {link}: id {}, firmware {firmware}",
                device_id_hex(device_id)
            )),
            Event::DeviceOpened {
                link,
                device_id,
                firmware,
            } => always(format!(
                "device: {link} id {device_id:016x}, firmware {firmware}"
            )),
            Event::VentedAfterError { link } => {
                always(format!("safety: sent Stop to {link} before exiting"));
            }
            _ => {}
        }
    }

    fn participant(&self, _hand: Option<Hand>, simulated: bool) -> Box<dyn Participant + Send> {
        Box::new(TerminalUser {
            bar: None,
            simulated,
            quiet: self.quiet,
        })
    }
}

/// The status line of a glove, with `latch` for a latched Stop.
fn status_line(s: &StatusMsg, latch: &str) -> String {
    let safety = match (s.stop_latched, s.watchdog_trips) {
        (false, 0) => String::new(),
        (latched, trips) => format!(
            "{}, watchdog trips {trips}",
            if latched { latch } else { "" }
        ),
    };
    match (&s.note, s.connected) {
        (Some(n), false) => format!("device: disconnected: {n}"),
        _ => format!(
            "status: {:.0} Hz, drops {}, corrupt {}, latency p50 {:.0} us p99 {:.0} us, reconnects {}{safety}",
            s.rate_hz, s.drops, s.corrupt_frames, s.latency_p50_us, s.latency_p99_us, s.reconnects
        ),
    }
}

/// The line of a safety event.
fn safety_line(event: &SafetyEvent) -> String {
    match event {
        SafetyEvent::ExternalStop { device_time_us } => format!(
            "safety: the glove reports a Stop latched (device time {device_time_us} us) that this host did not send: force feedback stopped, heartbeats only; re-arm from the dashboard or restart exoglove run"
        ),
        SafetyEvent::Stopped => {
            "safety: Stop sent and acked: muscles vented, brakes released; latched until re-armed"
                .into()
        }
        SafetyEvent::Rearmed => "safety: re-armed: force feedback may resume".into(),
        SafetyEvent::HostStop => "safety: this host sent Stop (its exit, a lost link or a fault): no force until re-armed from the dashboard or a restart of exoglove run".into(),
        SafetyEvent::WatchdogTrip {
            device_time_us,
            total,
        } => format!(
            "safety: the glove's watchdog tripped and vented everything (device time {device_time_us} us; trips so far {total})"
        ),
    }
}

/// Guided calibration's participant at a terminal: prompts, Enter, a
/// progress bar (or the simulated user, who needs no Enter).
struct TerminalUser {
    bar: Option<ProgressBar>,
    /// The simulated user places the fingers: no Enter.
    simulated: bool,
    quiet: bool,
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
        if self.simulated {
            if !self.quiet {
                eprintln!("{msg} [simulated user]");
            }
        } else {
            eprintln!("{msg}, then press Enter (q + Enter to cancel)");
            let mut line = String::new();
            std::io::stdin()
                .read_line(&mut line)
                .map_err(|_| GuidedError::Cancelled)?;
            if line.trim() == "q" {
                return Err(GuidedError::Cancelled);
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
