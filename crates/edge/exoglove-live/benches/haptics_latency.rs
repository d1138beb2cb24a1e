//! Command-to-Actuate latency of the haptics commands: a client sends UDP
//! JSON lines at 1 kHz to the host's `--haptics-in` listener; the time from
//! its send to the first Actuate frame written on the line (a real
//! pseudo-terminal to the simulated glove) that carries what it asked.
//!
//! The client asks a brake lock on index.pip, then a release, switching every
//! 10th command (10 ms), and renews the same state on the commands between;
//! a brake change leaves in the next Actuate, so each switch is one
//! measurement.
//!
//! `cargo bench -p exoglove-live --bench haptics_latency` (10 s;
//! `EXOGLOVE_BENCH_SECS=N` sets it). Not a timed test: it prints figures.
#![allow(missing_docs)]

use exoglove_device::{Link, LinkError, SerialLink, SessionConfig};
use exoglove_force::{ForceSettings, Scene};
use exoglove_glove::{GloveDescription, HandModel};
use exoglove_live::force::ForceFeedback;
use exoglove_live::haptics::{HapticsHub, HapticsListener, Wire};
use exoglove_live::{Pipeline, PipelineConfig};
use exoglove_protocol::{CommandBody, Decoder, Frame};
use exoglove_sim::{NoiseModel, Script, SimDevice, VirtualHand};
use exoglove_sim_runner::{SimEndpoint, SimRunner};
use std::net::UdpSocket;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, RwLock};
use std::time::{Duration, Instant};

type Marks = Arc<Mutex<Vec<(Instant, bool)>>>;

/// The serial link, noting when each Actuate leaves and index.pip's brake bit in it.
struct Tap {
    inner: SerialLink,
    dec: Decoder,
    channel: usize,
    marks: Marks,
}

impl Link for Tap {
    fn recv(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.inner.recv(buf)
    }
    fn send(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.inner.send(bytes)?;
        let t = Instant::now();
        for ev in self.dec.push(bytes) {
            if let Ok(Frame::Command(c)) = ev
                && let CommandBody::Actuate(a) = c.body
            {
                self.marks
                    .lock()
                    .unwrap()
                    .push((t, a.brakes.contains(self.channel)));
            }
        }
        Ok(())
    }
    fn describe(&self) -> String {
        self.inner.describe()
    }
}

fn main() {
    let secs: f64 = std::env::var("EXOGLOVE_BENCH_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10.0);
    let d = GloveDescription::default_glove();
    let hand = VirtualHand::new(
        &d,
        |_| None,
        Script::Hold {
            theta: exoglove_core::Angle::from_deg(20.0),
        },
        NoiseModel::default(),
        1,
    )
    .expect("sim hand");
    let sim = SimRunner::start(SimDevice::new(hand, &d, 1), SimEndpoint::Pty { link: None })
        .expect("sim");
    let path = std::path::PathBuf::from(sim.address());
    let model = HandModel::with_geometry(&d, |n| sim.device().hand().truth(n)).expect("model");
    let channel = model
        .joints()
        .find(|(s, _)| s.name.to_string() == "index.pip")
        .map(|(s, _)| s.muscle_channel)
        .expect("index.pip");
    let hub = HapticsHub::default();
    let ff = ForceFeedback::new(&model, Scene::default(), &ForceSettings::default())
        .expect("force loop")
        .with_haptics(&hub, &model, None);
    let listener = HapticsListener::bind("127.0.0.1:0".parse().unwrap(), Wire::JsonLines, hub)
        .expect("listener");
    let cfg = PipelineConfig {
        session: SessionConfig {
            rate_hz: 1000,
            need_angle_channels: 8,
            ..SessionConfig::default()
        },
        duration: Some(Duration::from_secs_f64(secs + 2.0)),
        ..PipelineConfig::default()
    };
    let pipeline = Pipeline::new(Arc::new(RwLock::new(model)), vec![], Box::new(()), cfg)
        .with_actuator(Box::new(ff))
        .rearm_at_start();
    let marks: Marks = Arc::default();
    let tap_marks = Arc::clone(&marks);
    let connect = Box::new(move || -> Result<Box<dyn Link>, LinkError> {
        Ok(Box::new(Tap {
            inner: SerialLink::open(&path, Duration::from_millis(5))?,
            dec: Decoder::new(),
            channel,
            marks: Arc::clone(&tap_marks),
        }))
    });
    let addr = listener.local_addr();
    let done = Arc::new(AtomicBool::new(false));
    let client_done = Arc::clone(&done);
    let client = std::thread::spawn(move || {
        let s = UdpSocket::bind("127.0.0.1:0").unwrap();
        s.connect(addr).unwrap();
        s.set_read_timeout(Some(Duration::from_millis(100)))
            .unwrap();
        let mut buf = [0u8; 4096];
        // Claim once the glove streams (the claim needs a first sample).
        loop {
            s.send(br#"{"op":"claim","client":"bench","ttl_ms":1000}"#)
                .unwrap();
            if let Ok(n) = s.recv(&mut buf)
                && std::str::from_utf8(&buf[..n])
                    .unwrap_or("")
                    .contains("\"ok\":true")
            {
                break;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        s.set_nonblocking(true).unwrap();
        let mut sends = Vec::new();
        let start = Instant::now();
        let mut k: u64 = 0;
        while start.elapsed().as_secs_f64() < secs {
            let lock = (k / 10).is_multiple_of(2);
            let msg = format!(r#"{{"op":"brake","joint":"index.pip","lock":{lock},"ttl_ms":200}}"#);
            let t = Instant::now();
            s.send(msg.as_bytes()).unwrap();
            if k.is_multiple_of(10) {
                sends.push((t, lock));
            }
            while s.recv(&mut buf).is_ok() {}
            k += 1;
            // 1 kHz: the next send at start + k ms.
            let next = start + Duration::from_micros(1000 * k);
            if let Some(wait) = next.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
        client_done.store(true, Ordering::Relaxed);
        (sends, k)
    });
    let report = pipeline.run(connect, &AtomicBool::new(false));
    let (sends, sent) = client.join().unwrap();
    let marks = marks.lock().unwrap();
    let mut lat_us: Vec<f64> = Vec::new();
    let mut missed = 0;
    for (t, v) in sends.iter().skip(1) {
        match marks.iter().find(|(m, b)| m >= t && b == v) {
            Some((m, _)) => lat_us.push(m.duration_since(*t).as_secs_f64() * 1e6),
            None => missed += 1,
        }
    }
    lat_us.sort_by(f64::total_cmp);
    let q = |p: f64| {
        if lat_us.is_empty() {
            return f64::NAN;
        }
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let i = ((p * lat_us.len() as f64).ceil() as usize).clamp(1, lat_us.len()) - 1;
        lat_us[i]
    };
    println!(
        "haptics command-to-Actuate latency, {sent} commands at 1 kHz over {secs} s, {} brake switches measured ({missed} without an Actuate): p50 {:.0} us, p99 {:.0} us, max {:.0} us; pipeline drops {}",
        lat_us.len(),
        q(0.5),
        q(0.99),
        lat_us.last().copied().unwrap_or(f64::NAN),
        report.drops
    );
    drop(listener);
    let _ = done;
}
