//! `exoglove replay`: plays a CSV recording back through the publishers at
//! the recorded pace (or `--speed X`), as if the glove were live.
//!
//! The recording's `hello` sidecar (`FILE.hello.json`, written by the CSV
//! recorder) is the dashboard's `hello`: it draws the recorded calibration
//! (h1..h4, E_max, phalanx lengths, device). `--udp-out` and `--osc` carry
//! samples only, as they do live (`exoglove run` sends them no `hello`), so
//! a client reads the same stream from a replay as from the glove; the
//! sidecar itself is that `hello` message, for a client that wants it.
//!
//! A recording whose calibration changed while it ran (a recalibration
//! from the dashboard, a reconnection) has every `hello` in its history
//! (`FILE.hellos.jsonl`, with the first row each applies to): the
//! dashboard then gets the first one at the start and each later one as
//! the replay reaches its row, so it draws each part of the recording with
//! the calibration it was measured with.
//!
//! A recording without a sidecar (made before sidecars existed) replays
//! exactly as before, with a one-line note: the dashboard draws the glove
//! description's nominal geometry. A sidecar that cannot be read or does not
//! fit the recording stops the replay with an error naming it, rather than
//! falling back: a researcher looking at a replay must not be shown,
//! silently, a calibration other than the recorded one. Moving the sidecar
//! aside replays on the nominal geometry, deliberately.
//!
//! Limits: `--speed` is `inf` or within [0.01, 100] (checked before the
//! file is read). A step of the capture clock of more than 10 s either way
//! between two rows is not waited for (the row follows the previous one at
//! once) and a note names the row. A file that ends mid-row (cut short)
//! replays its whole rows with a note naming the file and the rows; the
//! exit status stays 0, as the rows played are whole and correct.

use crate::live::{self, LiveControl};
use anyhow::{Context, Result, bail};
use clap::Args;
use exoglove_device::unix_ns;
use exoglove_live::LiveState;
use exoglove_live::profile::ProfileStore;
use exoglove_publish::message::sample_json;
use exoglove_publish::sidecar::sidecar_path;
use exoglove_publish::{HelloMsg, Publisher, Recording, RecordingError};
use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::Ordering;

/// Arguments of `exoglove replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// A recording made with `exoglove run --record FILE`.
    pub file: PathBuf,
    /// Pace: 1 = as recorded, 2 = twice as fast, inf = as fast as possible;
    /// finite speeds within 0.01..=100.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Publish OSC to HOST:PORT.
    #[arg(long, value_name = "HOST:PORT")]
    pub osc: Option<String>,
    /// Publish JSON lines over UDP to HOST:PORT.
    #[arg(long, value_name = "HOST:PORT")]
    pub udp_out: Option<String>,
    /// Serve the dashboard on this port.
    #[arg(long)]
    pub port: Option<u16>,
    /// Address the dashboard binds.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// Glove description (for drawing the hand when the recording has no
    /// hello sidecar); default: the shipped one.
    #[arg(long, value_name = "FILE")]
    pub glove: Option<PathBuf>,
}

/// Runs `exoglove replay`.
pub fn run(args: &ReplayArgs) -> Result<()> {
    exoglove_publish::replay::check_speed(args.speed).context("--speed")?;
    let rec = match Recording::open(&args.file) {
        Ok(rec) => rec,
        Err(RecordingError::Sidecar(e)) => {
            return Err(anyhow::Error::new(e).context(format!(
                "cannot replay {} with its recorded calibration (move {} aside to replay on the glove description's nominal geometry)",
                args.file.display(),
                sidecar_path(&args.file).display()
            )));
        }
        Err(e) => return Err(e.into()),
    };
    note_damage(&rec, &args.file);
    let mut rec = rec;
    if let (Some(last), Some(h)) = (rec.hellos.last(), &rec.hello)
        && &last.hello != h
    {
        // The sidecar is the recording's latest hello: a history that does
        // not end with it belongs to another state of the files.
        eprintln!(
            "note: {} does not end with the hello of {}: replaying with the latter only",
            exoglove_publish::sidecar::history_path(&args.file).display(),
            sidecar_path(&args.file).display()
        );
        rec.hellos.clear();
    }
    if rec.samples.is_empty() {
        bail!("recording {} holds no samples", args.file.display());
    }
    let clock = rec.play(args.speed).context("--speed")?;
    let mut publishers: Vec<Box<dyn Publisher>> = Vec::new();
    if let Some(t) = &args.osc {
        publishers.push(Box::new(exoglove_publish::osc::OscPublisher::new(t)?));
    }
    if let Some(t) = &args.udp_out {
        publishers.push(Box::new(exoglove_publish::udp_json::UdpJsonPublisher::new(
            t,
        )?));
    }
    let mut hellos_to: Option<exoglove_server::Hub> = None;
    let _server = match args.port {
        Some(port) => {
            let desc = live::load_glove(args.glove.as_deref())?;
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
            let addr = SocketAddr::new(args.bind, port);
            let control = LiveControl {
                state,
                sim: None,
                store: ProfileStore::new(None),
                force_pause: None,
                safety: None,
                haptics: Default::default(),
            };
            let config = exoglove_server::ServeConfig::new(
                addr,
                exoglove_server::Token::generate()?,
                format!("replay:{}", args.file.display()),
            );
            let s = exoglove_server::serve(config, hub, Arc::new(control)).with_context(|| {
                format!("cannot serve the dashboard on {addr} (use --port to pick another)")
            })?;
            eprintln!("dashboard: {}", s.url());
            eprintln!("{}", s.banner());
            Some(s)
        }
        None => None,
    };
    if publishers.is_empty() {
        bail!("nothing to publish to: give --udp-out, --osc or --port");
    }
    match &rec.hello {
        Some(h) => eprintln!("calibration: {}", describe(h, &args.file)),
        None => eprintln!(
            "note: {} has no hello sidecar ({}): the calibration shown comes from the glove description (nominal geometry), not from the recording",
            args.file.display(),
            sidecar_path(&args.file).display()
        ),
    }
    eprintln!(
        "replaying {} samples ({:.1} s recorded, {} joints) at {}x",
        rec.samples.len(),
        rec.duration().as_secs_f64(),
        rec.joints.len(),
        args.speed
    );
    let stop = live::ctrl_c_flag();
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
    crate::out::line(&format!("replayed {n} samples"))
}

/// The notes on a damaged recording: the rows its capture clock jumps at
/// (not waited for; the first few named) and a last row cut short.
fn note_damage(rec: &Recording, file: &std::path::Path) {
    const NAMED: usize = 5;
    let jumps = rec.clock_jumps();
    for j in jumps.iter().take(NAMED) {
        eprintln!(
            "note: {} row {}: capture_ns steps by {:+.3} s (more than {} s): replayed without that wait",
            file.display(),
            j.row,
            j.step_s(),
            exoglove_publish::replay::MAX_CLOCK_STEP.as_secs()
        );
    }
    if jumps.len() > NAMED {
        eprintln!(
            "note: {}: {} more capture-clock jumps, not waited for either",
            file.display(),
            jumps.len() - NAMED
        );
    }
    if rec.skipped_partial_bytes > 0 {
        eprintln!(
            "note: {} ends mid-row (cut short): replaying its {} whole rows; the {} bytes of row {} are skipped",
            file.display(),
            rec.samples.len(),
            rec.skipped_partial_bytes,
            rec.samples.len() + 1
        );
    }
}

/// One line on the recorded hello: where from, how much of it is calibrated, which device.
fn describe(h: &HelloMsg, file: &std::path::Path) -> String {
    let calibrated = h.joints.iter().filter(|j| j.calibrated).count();
    format!(
        "recorded, from {} ({calibrated} of {} joints calibrated; device {}, firmware {})",
        sidecar_path(file).display(),
        h.joints.len(),
        h.device_id.as_deref().unwrap_or("unknown"),
        h.firmware.as_deref().unwrap_or("unknown"),
    )
}
