//! Playing a CSV recording back through the publishers at the recorded pace
//! (or faster), as if the glove were live.
//!
//! The recording's `hello` sidecar (`FILE.hello.json`, written by the CSV
//! recorder) is the dashboard's `hello`: it draws the recorded calibration
//! (h1..h4, E_max, phalanx lengths, device). The datagram streams carry
//! samples only, as they do live, so a client reads the same stream from a
//! replay as from the glove; the sidecar itself is that `hello` message, for
//! a client that wants it.
//!
//! A recording whose calibration changed while it ran (a recalibration
//! from the dashboard, a reconnection) has every `hello` in its history
//! (`FILE.hellos.jsonl`, with the first row each applies to): the
//! dashboard then gets the first one at the start and each later one as
//! the replay reaches its row, so it draws each part of the recording with
//! the calibration it was measured with.
//!
//! A recording without a sidecar (made before sidecars existed) replays
//! exactly as before, with a note: the dashboard draws the glove
//! description's nominal geometry. A sidecar that cannot be read or does not
//! fit the recording stops the replay with an error naming it, rather than
//! falling back: a researcher looking at a replay must not be shown,
//! silently, a calibration other than the recorded one.

use crate::control::LiveControl;
use crate::error::{Result, RuntimeError};
use crate::events::{Event, Reporter};
use crate::plan::DashboardPlan;
use exoglove_device::unix_ns;
use exoglove_live::LiveState;
use exoglove_live::profile::ProfileStore;
use exoglove_publish::message::sample_json;
use exoglove_publish::sidecar::{history_path, sidecar_path};
use exoglove_publish::{HelloMsg, Publisher, Recording, RecordingError};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A replay.
#[derive(Debug, Clone)]
pub struct ReplayPlan {
    /// A recording made with `exoglove run --record FILE`.
    pub file: PathBuf,
    /// Pace: 1 = as recorded, `inf` = as fast as possible; finite speeds
    /// within 0.01..=100.
    pub speed: f64,
    /// OSC to `HOST:PORT`.
    pub osc: Option<String>,
    /// UDP JSON lines to `HOST:PORT`.
    pub udp_out: Option<String>,
    /// The dashboard.
    pub dashboard: Option<DashboardPlan>,
    /// Glove description (for drawing the hand when the recording has no
    /// hello sidecar); `None`: the shipped one.
    pub glove: Option<PathBuf>,
}

/// Replays `plan` until its end or `stop`; returns the samples replayed.
pub fn replay(plan: &ReplayPlan, reporter: &dyn Reporter, stop: &AtomicBool) -> Result<u64> {
    let note = |s: &str| reporter.event(None, Event::Note(s));
    exoglove_publish::replay::check_speed(plan.speed)
        .map_err(|e| RuntimeError::step("--speed", e))?;
    let mut rec = match Recording::open(&plan.file) {
        Ok(rec) => rec,
        Err(RecordingError::Sidecar(e)) => {
            return Err(RuntimeError::step(
                format!(
                    "cannot replay {} with its recorded calibration (move {} aside to replay on the glove description's nominal geometry)",
                    plan.file.display(),
                    sidecar_path(&plan.file).display()
                ),
                e,
            ));
        }
        // The error names the file (a reader's error names only its line).
        Err(e) if !e.to_string().contains(&plan.file.display().to_string()) => {
            return Err(RuntimeError::step(plan.file.display().to_string(), e));
        }
        Err(e) => return Err(e.into()),
    };
    for n in damage_notes(&rec, &plan.file) {
        note(&n);
    }
    if let (Some(last), Some(h)) = (rec.hellos.last(), &rec.hello)
        && &last.hello != h
    {
        // The sidecar is the recording's latest hello: a history that does
        // not end with it belongs to another state of the files.
        note(&format!(
            "note: {} does not end with the hello of {}: replaying with the latter only",
            history_path(&plan.file).display(),
            sidecar_path(&plan.file).display()
        ));
        rec.hellos.clear();
    }
    if rec.samples.is_empty() {
        return Err(RuntimeError::plan(format!(
            "recording {} holds no samples",
            plan.file.display()
        )));
    }
    let clock = rec
        .play(plan.speed)
        .map_err(|e| RuntimeError::step("--speed", e))?;
    let streams = crate::plan::StreamsPlan {
        osc: plan.osc.clone(),
        udp_out: plan.udp_out.clone(),
        skeleton: false,
    };
    let mut publishers: Vec<Box<dyn Publisher>> = Vec::new();
    if let Some(t) = &streams.osc {
        publishers.push(Box::new(exoglove_publish::osc::OscPublisher::new(t)?));
    }
    if let Some(t) = &streams.udp_out {
        publishers.push(Box::new(exoglove_publish::udp_json::UdpJsonPublisher::new(
            t,
        )?));
    }
    let mut hellos_to: Option<exoglove_server::Hub> = None;
    let _server = match &plan.dashboard {
        Some(d) => {
            let desc = crate::files::load_glove(plan.glove.as_deref())?;
            let hub = exoglove_server::Hub::new();
            let sink = hub.clone();
            let state = Arc::new(
                LiveState::new(desc)?.with_hello_sink(Box::new(move |h| sink.set_hello(h))),
            );
            // The first recorded hello (the latest one, the sidecar's,
            // without a history); later ones as the replay reaches them.
            let first = rec.hellos.first().map(|h| h.hello.clone());
            hub.set_hello(
                first
                    .or_else(|| rec.hello.clone())
                    .unwrap_or_else(|| state.hello()),
            );
            hellos_to = Some(hub.clone());
            publishers.push(Box::new(hub.publisher()));
            let control = LiveControl {
                state,
                sim: None,
                store: ProfileStore::new(None),
                force_pause: None,
                safety: None,
                haptics: Default::default(),
                warn: Arc::new(|_| {}),
            };
            let config = exoglove_server::ServeConfig::new(
                d.bind,
                exoglove_server::Token::generate()?,
                format!("replay:{}", plan.file.display()),
            );
            let s = exoglove_server::serve(config, hub, Arc::new(control)).map_err(|source| {
                RuntimeError::Serve {
                    addr: d.bind,
                    advice: "use --port to pick another",
                    source,
                }
            })?;
            reporter.event(
                None,
                Event::Dashboard {
                    url: &s.url(),
                    banner: &s.banner(),
                    gloves: 1,
                },
            );
            Some(s)
        }
        None => None,
    };
    if publishers.is_empty() {
        return Err(RuntimeError::plan(
            "nothing to publish to: give --udp-out, --osc or --port",
        ));
    }
    match &rec.hello {
        Some(h) => note(&format!("calibration: {}", describe(h, &plan.file))),
        None => note(&format!(
            "note: {} has no hello sidecar ({}): the calibration shown comes from the glove description (nominal geometry), not from the recording",
            plan.file.display(),
            sidecar_path(&plan.file).display()
        )),
    }
    note(&format!(
        "replaying {} samples ({:.1} s recorded, {} joints) at {}x",
        rec.samples.len(),
        rec.duration().as_secs_f64(),
        rec.joints.len(),
        plan.speed
    ));
    let mut n = 0u64;
    // The recorded hellos after the first, each sent as its first row comes.
    let mut later = rec.hellos.iter().skip(1).peekable();
    for s in clock {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        while let Some(h) = later.next_if(|h| h.first_row <= n) {
            if let Some(hub) = &hellos_to {
                hub.set_hello(h.hello.clone());
            }
        }
        let mut s = s.clone();
        s.publish_ns = unix_ns();
        let json = sample_json(&s);
        for p in &mut publishers {
            p.publish(&s, &json)?;
        }
        n += 1;
    }
    for p in &mut publishers {
        p.flush()?;
    }
    Ok(n)
}

/// The notes on a damaged recording: the rows its capture clock jumps at
/// (not waited for; the first few named) and a last row cut short.
fn damage_notes(rec: &Recording, file: &Path) -> Vec<String> {
    const NAMED: usize = 5;
    let mut notes = Vec::new();
    let jumps = rec.clock_jumps();
    for j in jumps.iter().take(NAMED) {
        notes.push(format!(
            "note: {} row {}: capture_ns steps by {:+.3} s (more than {} s): replayed without that wait",
            file.display(),
            j.row,
            j.step_s(),
            exoglove_publish::replay::MAX_CLOCK_STEP.as_secs()
        ));
    }
    if jumps.len() > NAMED {
        notes.push(format!(
            "note: {}: {} more capture-clock jumps, not waited for either",
            file.display(),
            jumps.len() - NAMED
        ));
    }
    if rec.skipped_partial_bytes > 0 {
        notes.push(format!(
            "note: {} ends mid-row (cut short): replaying its {} whole rows; the {} bytes of row {} are skipped",
            file.display(),
            rec.samples.len(),
            rec.skipped_partial_bytes,
            rec.samples.len() + 1
        ));
    }
    notes
}

/// One line on the recorded hello: where from, how much of it is calibrated, which device.
fn describe(h: &HelloMsg, file: &Path) -> String {
    let calibrated = h.joints.iter().filter(|j| j.calibrated).count();
    format!(
        "recorded, from {} ({calibrated} of {} joints calibrated; device {}, firmware {})",
        sidecar_path(file).display(),
        h.joints.len(),
        h.device_id.as_deref().unwrap_or("unknown"),
        h.firmware.as_deref().unwrap_or("unknown"),
    )
}
