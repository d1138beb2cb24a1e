//! The live glove end to end over a real pseudo-terminal: guided
//! calibration against the simulator, then the pipeline, whose angles must
//! agree with the simulator's hidden truth within the calibration's error;
//! and the device going away and coming back.

use exoglove_core::Angle;
use exoglove_device::{GloveSession, Link, SerialLink, SessionConfig};
use exoglove_glove::{GloveDescription, HandModel};
use exoglove_live::guided::{self, GuidedConfig, GuidedError, Participant};
use exoglove_live::pipeline::Observer;
use exoglove_live::{Pipeline, PipelineConfig};
use exoglove_publish::{PublishError, Publisher, SampleMsg, StatusMsg};
use exoglove_sim::{NoiseModel, Script, SimDevice, VirtualHand};
use exoglove_sim_runner::{SimEndpoint, SimHandle, SimRunner};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex, RwLock};
use std::time::Duration;

fn start_sim(script: Script, link: Option<PathBuf>, seed: u64) -> SimHandle {
    let d = GloveDescription::default_glove();
    let hand = VirtualHand::new(&d, |_| None, script, NoiseModel::default(), seed).unwrap();
    SimRunner::start(SimDevice::new(hand, &d, 0xE0), SimEndpoint::Pty { link }).unwrap()
}

fn open(path: &str) -> Box<dyn Link> {
    Box::new(SerialLink::open(std::path::Path::new(path), Duration::from_millis(20)).unwrap())
}

#[derive(Clone, Default)]
struct Collect(Arc<Mutex<Vec<SampleMsg>>>);
impl Publisher for Collect {
    fn name(&self) -> &str {
        "collect"
    }
    fn publish(&mut self, s: &SampleMsg, json: &str) -> Result<(), PublishError> {
        assert!(json.starts_with("{\"type\":\"sample\""), "{json}");
        self.0.lock().unwrap().push(s.clone());
        Ok(())
    }
}

#[derive(Clone, Default)]
struct Statuses(Arc<Mutex<Vec<StatusMsg>>>);
impl Observer for Statuses {
    fn status(&mut self, s: &StatusMsg) {
        self.0.lock().unwrap().push(s.clone());
    }
}

#[test]
fn guided_calibration_then_live_angles_match_the_hidden_truth() {
    let sim = start_sim(Script::Hold { theta: Angle::ZERO }, None, 11);
    let d = GloveDescription::default_glove();
    let cfg = SessionConfig {
        need_angle_channels: 8,
        ..SessionConfig::default()
    };
    let mut session = GloveSession::open(open(sim.address()), &cfg).unwrap();
    let gcfg = GuidedConfig {
        samples_per_posture: 100,
        ..GuidedConfig::default()
    };
    let result = guided::run(&mut session, &d, &mut SimulatedUser::new(&sim), &gcfg).unwrap();
    session.close();
    assert_eq!(result.joints.len(), 8);
    let index = &result.phalanges[&exoglove_core::Finger::Index];
    let kinds: Vec<_> = index.by_kind_mm().map(|(k, _)| k.as_str()).collect();
    assert_eq!(kinds, ["mp", "pip", "dip"]);
    for (spec, cal) in d.joints.iter().zip(&result.joints) {
        let truth = sim.device().hand().truth(&spec.name.to_string()).unwrap();
        let hi = if spec.name.kind == exoglove_glove::JointKind::Dip {
            exoglove_core::anatomy::dip_from_pip(Angle::from_deg(90.0))
        } else {
            Angle::from_deg(90.0)
        };
        let (rms, max) = guided::error_against_truth(cal, &truth, (Angle::ZERO, hi), 90).unwrap();
        // At the reference noise (four postures, 0.5 deg placement sd) this
        // protocol's full-range error is about 0.29 deg RMS (median) and
        // 0.52 deg max.
        // One draw can be unlucky; 1.5 deg max is far outside what a correct pipeline gives.
        assert!(
            rms.deg() < 1.0 && max.deg() < 1.5,
            "{}: rms {} max {}",
            spec.name,
            rms.deg(),
            max.deg()
        );
        assert!(
            cal.e_max.deg() < 1.5,
            "{}: E_max {}",
            spec.name,
            cal.e_max.deg()
        );
    }

    // Now run the pipeline on the calibration while the hand opens and closes.
    sim.device().hand_mut().set_script(Script::OpenClose {
        lo: Angle::from_deg(5.0),
        hi: Angle::from_deg(80.0),
        period_us: 1_000_000,
    });
    let cals: Vec<_> = result.joints.clone();
    let hand = HandModel::with_geometry(&d, |n| {
        cals.iter().find(|c| c.name == n).map(|c| c.geometry)
    })
    .unwrap();
    let collect = Collect::default();
    let statuses = Statuses::default();
    let pcfg = PipelineConfig {
        session: cfg,
        duration: Some(Duration::from_millis(1500)),
        status_interval: Duration::from_millis(250),
        ..PipelineConfig::default()
    };
    let path = sim.address().to_owned();
    let pipeline = Pipeline::new(
        Arc::new(RwLock::new(hand)),
        vec![Box::new(collect.clone())],
        Box::new(statuses.clone()),
        pcfg,
    );
    let report = pipeline.run(Box::new(move || Ok(open(&path))), &AtomicBool::new(false));
    let samples = collect.0.lock().unwrap();
    // How many arrive in 1.5 s depends on the machine's load; that they are
    // contiguous in seq and one device period apart does not.
    assert!(samples.len() > 50, "{} samples", samples.len());
    for w in samples.windows(2) {
        assert_eq!(w[1].seq, w[0].seq + 1, "a gap in seq");
        assert_eq!(w[1].device_time_us - w[0].device_time_us, 1000);
        assert_eq!(w[1].session, 1);
    }
    assert_eq!(report.drops, 0);
    assert_eq!(report.corrupt_frames, 0);
    // Compare each sample with the truth at its device time: true theta -> true alpha -> our theta.
    let mut worst: f64 = 0.0;
    let mut truth = Vec::new();
    for s in samples.iter().step_by(25) {
        sim.device().hand().true_theta(s.device_time_us, &mut truth);
        for (i, spec) in d.joints.iter().enumerate() {
            let v = s.joints[&spec.name.to_string()];
            assert!(v.ok);
            assert!(s.publish_ns >= s.capture_ns && s.capture_ns > 1_600_000_000_000_000_000);
            worst = worst.max((v.theta_rad - truth[i].rad()).abs().to_degrees());
        }
    }
    // calibration error (< 1.5) + sensor noise 0.1/k + quantisation
    assert!(worst < 2.0, "worst live error {worst} deg");
    let st = statuses.0.lock().unwrap();
    assert!(st.iter().any(|s| s.connected && s.rate_hz > 0.0), "{st:?}");
    assert!(report.latency_p99_us > 0.0);
}

/// Waits (generously: the machine may be loaded) until `cond` holds.
fn wait_until(what: &str, mut cond: impl FnMut() -> bool) {
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    while !cond() {
        assert!(std::time::Instant::now() < deadline, "timed out: {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn the_pipeline_reports_a_vanished_device_and_reconnects_when_it_returns() {
    let link = std::env::temp_dir().join(format!("exoglove-test-{}.tty", std::process::id()));
    let sim = start_sim(
        Script::Hold {
            theta: Angle::from_deg(30.0),
        },
        Some(link.clone()),
        3,
    );
    let d = GloveDescription::default_glove();
    let hand = HandModel::nominal(&d).unwrap();
    let collect = Collect::default();
    let statuses = Statuses::default();
    let pcfg = PipelineConfig {
        session: SessionConfig {
            need_angle_channels: 8,
            handshake_timeout: Duration::from_millis(400),
            ..SessionConfig::default()
        },
        duration: None,
        status_interval: Duration::from_millis(200),
        silence_timeout: Duration::from_millis(300),
        ..PipelineConfig::default()
    };
    let pipeline = Pipeline::new(
        Arc::new(RwLock::new(hand)),
        vec![Box::new(collect.clone())],
        Box::new(statuses.clone()),
        pcfg,
    );
    let l2 = link.clone();
    let connector = Box::new(
        move || -> Result<Box<dyn Link>, exoglove_device::LinkError> {
            Ok(Box::new(SerialLink::open(&l2, Duration::from_millis(20))?))
        },
    );
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let runner = std::thread::spawn(move || pipeline.run(connector, &stop2));
    wait_until("200 samples from the first device", || {
        collect.0.lock().unwrap().len() >= 200
    });
    sim.stop().unwrap(); // the device goes away (its pty closes, the link disappears)
    wait_until("the disconnection reported", || {
        statuses
            .0
            .lock()
            .unwrap()
            .iter()
            .any(|s| !s.connected && s.note.is_some())
    });
    let during = collect.0.lock().unwrap().len();
    // The device comes back, restarted: its seq starts again from 0.
    let sim2 = start_sim(
        Script::Hold {
            theta: Angle::from_deg(30.0),
        },
        Some(link.clone()),
        4,
    );
    wait_until("200 samples after the device came back", || {
        collect.0.lock().unwrap().len() >= during + 200
    });
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let report = runner.join().unwrap();
    drop(sim2);
    assert!(report.reconnects >= 1, "{report:?}");
    assert_eq!(u64::from(report.sessions), report.reconnects + 1);
    // Each device session has its own number, so (session, seq) names a
    // sample uniquely although seq restarted.
    let samples = collect.0.lock().unwrap();
    assert_eq!(samples[0].session, 1);
    assert!(samples[..during].iter().all(|s| s.session == 1));
    assert!(samples[during..].iter().all(|s| s.session >= 2));
    let mut keys: Vec<_> = samples.iter().map(|s| (s.session, s.seq)).collect();
    let n = keys.len();
    keys.sort_unstable();
    keys.dedup();
    assert_eq!(keys.len(), n, "(session, seq) repeated");
    let st = statuses.0.lock().unwrap();
    assert!(st.iter().any(|s| s.connected && s.session >= 2), "{st:?}");
    let _ = std::fs::remove_file(&link);
}

/// The simulated user: places the simulated fingers on the block when asked.
struct SimulatedUser<'a> {
    sim: &'a SimHandle,
}

impl<'a> SimulatedUser<'a> {
    fn new(sim: &'a SimHandle) -> Self {
        SimulatedUser { sim }
    }
}

impl Participant for SimulatedUser<'_> {
    fn place(&mut self, block: Angle, _k: usize, _n: usize) -> Result<(), GuidedError> {
        let now = self.sim.now_us();
        self.sim.device().hand_mut().place(block, now);
        Ok(())
    }
}
