//! The live pipeline under load: the simulated glove on a real
//! pseudo-terminal, 8 joints, at several sample rates; for each, the
//! capture-to-publish latency percentiles, drops, corrupt frames and the
//! CPU used (simulator and pipeline together, one process).
//!
//! `cargo bench -p exoglove-live --bench live_rates` (60 s at 1 kHz, 10 s at
//! each higher rate). `EXOGLOVE_BENCH_SECS=N` sets the 1 kHz duration.
//! Not a timed test: it prints figures; nothing asserts on them.
#![allow(missing_docs)]

use exoglove_core::Angle;
use exoglove_device::{Link, LinkError, SerialLink, SessionConfig};
use exoglove_glove::{GloveDescription, HandModel};
use exoglove_live::{Pipeline, PipelineConfig};
use exoglove_publish::{PublishError, Publisher, SampleMsg};
use exoglove_sim::{NoiseModel, Script, SimDevice, VirtualHand};
use exoglove_sim_runner::{SimEndpoint, SimRunner};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, RwLock};
use std::time::{Duration, Instant};

/// A publisher that serialises to a UDP socket nobody reads (a realistic sink).
struct UdpSink(std::net::UdpSocket);
impl Publisher for UdpSink {
    fn name(&self) -> &str {
        "udp-sink"
    }
    fn publish(&mut self, _s: &SampleMsg, json: &str) -> Result<(), PublishError> {
        let _ = self.0.send(json.as_bytes());
        Ok(())
    }
}

/// CPU seconds (user + system) of this process, from /proc/self/stat.
fn cpu_s() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    let after = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    // fields after ')' start at index 0 = state; utime is field 14 overall -> index 11 here.
    (ticks(11) + ticks(12)) / 100.0
}

fn run(rate_hz: u32, secs: f64, force_feedback: bool) {
    let d = GloveDescription::default_glove();
    let script = Script::OpenClose {
        lo: Angle::from_deg(5.0),
        hi: Angle::from_deg(80.0),
        period_us: 2_000_000,
    };
    let hand = VirtualHand::new(&d, |_| None, script, NoiseModel::default(), 1).expect("sim hand");
    let sim = SimRunner::start(SimDevice::new(hand, &d, 1), SimEndpoint::Pty { link: None })
        .expect("sim");
    let path = std::path::PathBuf::from(sim.address());
    let model = HandModel::with_geometry(&d, |n| sim.device().hand().truth(n)).expect("model");
    let sink = std::net::UdpSocket::bind("127.0.0.1:0").expect("udp");
    sink.connect("127.0.0.1:9").expect("udp connect"); // discard port
    let cfg = PipelineConfig {
        session: SessionConfig {
            rate_hz,
            need_angle_channels: 8,
            ..SessionConfig::default()
        },
        duration: Some(Duration::from_secs_f64(secs)),
        ..PipelineConfig::default()
    };
    let pipeline = Pipeline::new(
        Arc::new(RwLock::new(model)),
        vec![Box::new(UdpSink(sink))],
        Box::new(()),
        cfg,
    );
    let connect = Box::new(move || -> Result<Box<dyn Link>, LinkError> {
        Ok(Box::new(SerialLink::open(&path, Duration::from_millis(5))?))
    });
    let (c0, t0) = (cpu_s(), Instant::now());
    let r = pipeline.run(connect, &AtomicBool::new(false));
    let (cpu, wall) = (cpu_s() - c0, t0.elapsed().as_secs_f64());
    drop(sim);
    let expected = f64::from(rate_hz) * secs;
    println!(
        "| {rate_hz:>6}{} | {secs:>5.0} | {:>9} | {:>6.1}% | {:>5} | {:>7} | {:>8.0} | {:>8.0} | {:>8.0} | {:>5.0}% |",
        if force_feedback {
            " + force feedback"
        } else {
            ""
        },
        r.published,
        100.0 * r.published as f64 / expected,
        r.drops,
        r.corrupt_frames,
        r.latency_p50_us,
        r.latency_p99_us,
        r.latency_max_us,
        100.0 * cpu / wall
    );
}

fn main() {
    // `cargo test --benches` runs bench targets with no arguments' --bench flag; only measure under `cargo bench`.
    if !std::env::args().any(|a| a == "--bench") {
        return;
    }
    let secs_1k: f64 = std::env::var("EXOGLOVE_BENCH_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60.0);
    println!(
        "8 joints, simulated glove on a pseudo-terminal, pipeline publishing JSON over UDP; CPU = sim + pipeline"
    );
    println!(
        "|  rate_hz | secs | published | of rate | drops | corrupt | p50_us | p99_us | max_us | cpu |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    run(1000, secs_1k, false);
    run(1000, (secs_1k / 6.0).max(2.0), true);
    for rate in [2000, 5000, 10_000, 15_000, 20_000] {
        run(rate, (secs_1k / 6.0).max(2.0), false);
    }
}
