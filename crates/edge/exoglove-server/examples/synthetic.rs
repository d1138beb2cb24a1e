//! The dashboard against a synthetic moving hand and a mock [`Control`],
//! for the browser tests and for working on the page without the pipeline.
//!
//! ```text
//! cargo run -p exoglove-server --example synthetic -- [--bind 127.0.0.1:0] [--rate 200]
//! ```
//!
//! Prints `dashboard: http://ADDR/` once it listens. Reads commands on
//! stdin, one a line:
//!
//! - `disconnect` (the device goes away: status `connected: false`, no
//!   samples), `connect`;
//! - `geometry NAME L1 H1,H2,H3,H4` (mm): a recalibration of joint `NAME`;
//!   the stream and `hello` use the new geometry from then on (a geometry
//!   that cannot reach part of the motion gives invalid readings there);
//! - `force MODE`: the force-feedback block of every sample, `active` (the
//!   default), `stale`, `vented`, `disabled`, or `off` (no `force` at all);
//! - `force-pause deny` / `force-pause allow`: whether the wizard may pause
//!   force feedback (`POST /api/force/pause`; allowed by default, and while
//!   paused an `active` loop reports `disabled`);
//! - `quit`.
//!
//! `--no-force` starts with `force off`.
//!
//! The hand is the default glove on its nominal geometry; every joint opens
//! and closes (DIP by Eq 16); alpha comes from each joint's model plus a
//! little deterministic noise. The mock calibration evaluates the current
//! model at the captured alpha, so its residuals are the placement error and
//! the noise: a real check that the wizard sends the right samples.
//!
//! Force feedback is a periodic grasp of a soft virtual ball: a finger
//! touches it once its joints close past about half their motion; each
//! joint of a touching finger is braked and its set-point grows with how far
//! the joint has closed past the touch (0.25 N per degree, at most 15 N);
//! the measured force follows the set-point with a 30 ms lag and 0.05 N of
//! noise, quantised to 0.01 N like the glove's sensor; the pressure is the
//! Chou-Hannaford muscle's (6 mm, 25 deg braid, 5 % contraction: 5.16 kPa
//! per N).

use exoglove_core::{Angle, Geometry, JointModel, anatomy::dip_from_pip};
use exoglove_glove::{GloveDescription, JointKind};
use exoglove_live::guided::Stillness;
use exoglove_schema::{
    ForceMsg, HelloMsg, JointInfo, JointValue, SampleMsg, StatusMsg, StillnessMsg, sample_json,
};
use exoglove_server::{
    CalibrateRequest, CalibrateResponse, Control, Hub, JointFit, ServeConfig, Token, serve,
};
use std::collections::BTreeMap;
use std::io::BufRead;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// One joint of the synthetic hand.
struct Joint {
    name: String,
    kind: JointKind,
    /// The geometry in use and its model (replaced by a `geometry` command).
    model: Mutex<(Geometry, JointModel)>,
    /// Range of the open-close motion, degrees.
    amplitude_deg: f64,
    /// Fixed placement error on the block, degrees.
    placement_deg: f64,
}

impl Joint {
    /// The geometry and model in use.
    fn model(&self) -> std::sync::MutexGuard<'_, (Geometry, JointModel)> {
        self.model
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Flexion at which the joint touches the virtual ball, degrees.
    fn touch_deg(&self) -> f64 {
        5.0 + 0.55 * self.amplitude_deg
    }

    /// The finger's name (`index` of `index.pip`).
    fn finger(&self) -> &str {
        self.name.split('.').next().unwrap_or(&self.name)
    }
}

/// What the force-feedback block of each sample says (`force MODE`).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum ForceMode {
    Off,
    Active,
    Stale,
    Vented,
    Disabled,
}

impl ForceMode {
    fn parse(s: &str) -> Option<ForceMode> {
        Some(match s {
            "off" => ForceMode::Off,
            "active" => ForceMode::Active,
            "stale" => ForceMode::Stale,
            "vented" => ForceMode::Vented,
            "disabled" => ForceMode::Disabled,
            _ => return None,
        })
    }

    fn wire(self) -> &'static str {
        match self {
            ForceMode::Off => "off",
            ForceMode::Active => "active",
            ForceMode::Stale => "stale",
            ForceMode::Vented => "vented",
            ForceMode::Disabled => "disabled",
        }
    }
}

/// Newtons per degree of closing past the touch.
const GRASP_N_PER_DEG: f64 = 0.25;
/// The muscles' force limit, N.
const MAX_FORCE_N: f64 = 15.0;
/// Lag of the measured force behind the set-point, s.
const FORCE_LAG_S: f64 = 0.03;
/// Chou and Hannaford's McKibben muscle at fixed contraction: F = g P with
/// g = (pi D^2 / 4) [3 (1 - eps)^2 / tan^2 th0 - 1 / sin^2 th0]
/// (D = 6 mm, th0 = 25 deg, eps = 0.05), in N per kPa.
fn muscle_n_per_kpa() -> f64 {
    let d_m = 6e-3;
    let th0 = 25f64.to_radians();
    let eps = 0.05;
    let bracket = 3.0 * (1.0 - eps) * (1.0 - eps) / th0.tan().powi(2) - 1.0 / th0.sin().powi(2);
    std::f64::consts::PI * d_m * d_m / 4.0 * bracket * 1e3
}

/// The synthetic force loop's state: the measured forces, lagging.
struct ForceSynth {
    measured_n: Vec<f64>,
}

impl ForceSynth {
    /// The force block for flexions `thetas` (deg, per joint) after `dt_s`.
    fn step(
        &mut self,
        mode: ForceMode,
        joints: &[Joint],
        thetas: &[f64],
        dt_s: f64,
        noise: &mut Noise,
    ) -> Option<ForceMsg> {
        if mode == ForceMode::Off {
            self.measured_n.iter_mut().for_each(|m| *m = 0.0);
            return None;
        }
        // A finger touches the ball when any of its joints closes past its touch angle.
        let touching: Vec<&str> = joints
            .iter()
            .zip(thetas)
            .filter(|(j, t)| **t > j.touch_deg())
            .map(|(j, _)| j.finger())
            .collect();
        let active = mode == ForceMode::Active;
        let mut setpoint_n = Vec::with_capacity(joints.len());
        let mut braked = Vec::with_capacity(joints.len());
        for (j, t) in joints.iter().zip(thetas) {
            let touch = active && touching.contains(&j.finger());
            braked.push(touch);
            setpoint_n.push(if touch {
                (GRASP_N_PER_DEG * (t - j.touch_deg())).clamp(0.0, MAX_FORCE_N)
            } else {
                0.0
            });
        }
        let follow = 1.0 - (-dt_s / FORCE_LAG_S).exp();
        let mut measured_n = Vec::with_capacity(joints.len());
        for (m, s) in self.measured_n.iter_mut().zip(&setpoint_n) {
            *m += (s - *m) * follow;
            measured_n.push(((*m + 0.05 * noise.next()) * 100.0).round() / 100.0);
        }
        let g = muscle_n_per_kpa();
        Some(ForceMsg {
            mode: mode.wire().to_owned(),
            joints: joints.iter().map(|j| j.name.clone()).collect(),
            pressure_kpa: setpoint_n.iter().map(|s| s / g).collect(),
            setpoint_n,
            measured_n,
            braked,
            contacts: if touching.is_empty() {
                vec![]
            } else {
                vec!["ball".to_owned()]
            },
            joint_mode: Vec::new(),
            holder: None,
        })
    }
}

/// What the simulated user is doing.
#[derive(Clone, Copy)]
enum Pose {
    /// Opening and closing the hand.
    Moving,
    /// Holding the fingers on the block at `block_deg`, moved there from
    /// `from` (theta per joint, deg) starting at `since`.
    Block { block_deg: f64, since: Instant },
}

struct World {
    joints: Vec<Joint>,
    pose: Mutex<(Pose, Vec<f64>)>,
    connected: AtomicBool,
    force_mode: Mutex<ForceMode>,
    /// Force feedback paused by the wizard until then.
    force_paused_until: Mutex<Option<Instant>>,
    /// Whether the wizard may pause it (`force-pause deny|allow`).
    force_pause_allowed: AtomicBool,
    start: Instant,
    hub: Hub,
    /// The joints as `hello` describes them (changed by `geometry` and by
    /// the mock calibration).
    infos: Mutex<Vec<JointInfo>>,
    last_fit: Mutex<Option<CalibrateResponse>>,
}

const MOVE_S: f64 = 0.4;

impl World {
    /// Changes the joints `hello` describes, then sends the new `hello`.
    fn update_hello(&self, change: impl FnOnce(&mut [JointInfo])) {
        let hello = {
            let mut infos = self
                .infos
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            change(&mut infos);
            hello_of(infos.clone())
        };
        self.hub.set_hello(hello);
    }

    /// Flexion of every joint now, degrees.
    fn thetas(&self, now: Instant) -> Vec<f64> {
        let t = now.duration_since(self.start).as_secs_f64();
        let mut pose = self
            .pose
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let script: Vec<f64> = self
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| {
                let phase = 0.35 * i as f64;
                let s = 0.5 - 0.5 * (std::f64::consts::TAU * t / 4.0 + phase).cos();
                5.0 + j.amplitude_deg * s
            })
            .collect();
        let out = match pose.0 {
            Pose::Moving => script,
            Pose::Block { block_deg, since } => {
                let u = (now.duration_since(since).as_secs_f64() / MOVE_S).min(1.0);
                let ease = 0.5 - 0.5 * (std::f64::consts::PI * u).cos();
                self.joints
                    .iter()
                    .zip(&pose.1)
                    .map(|(j, from)| {
                        let goal = match j.kind {
                            JointKind::Dip => dip_from_pip(Angle::from_deg(block_deg)).deg(),
                            _ => block_deg,
                        } + j.placement_deg;
                        from + (goal - from) * ease
                    })
                    .collect()
            }
        };
        pose.1.clone_from(&out);
        out
    }

    /// A recalibration of joint `name`: new geometry for the stream and `hello`.
    fn set_geometry(&self, name: &str, geometry: Geometry) -> Result<(), String> {
        let joint = self
            .joints
            .iter()
            .find(|j| j.name == name)
            .ok_or_else(|| format!("no joint {name:?} on this glove"))?;
        let model = JointModel::new(name, &geometry).map_err(|e| e.to_string())?;
        *joint.model() = (geometry, model);
        self.update_hello(|infos| {
            for j in infos.iter_mut().filter(|j| j.name == name) {
                j.l1_mm = geometry.l1_mm;
                j.h_mm = geometry.h_mm;
                j.calibrated = true;
                j.e_max_deg = None;
            }
        });
        Ok(())
    }

    fn place(&self, block_deg: f64) {
        let now = Instant::now();
        let current = self.thetas(now);
        let mut pose = self
            .pose
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        *pose = (
            Pose::Block {
                block_deg,
                since: now,
            },
            current,
        );
    }
}

/// Tiny deterministic noise (xorshift), so the example needs no RNG crate.
struct Noise(u64);

impl Noise {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        // Uniform in [-1, 1).
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

struct Mock(Arc<World>);

impl Control for Mock {
    fn calibrate(&self, request: CalibrateRequest) -> Result<CalibrateResponse, String> {
        let mut joints = BTreeMap::new();
        for (name, postures) in &request.joints {
            let joint = self
                .0
                .joints
                .iter()
                .find(|j| &j.name == name)
                .ok_or_else(|| format!("no joint {name:?} on this glove"))?;
            let (geometry, model) = joint.model().clone();
            let mut residuals_deg = Vec::new();
            for p in postures {
                let mean = p.alpha_deg.iter().sum::<f64>() / p.alpha_deg.len() as f64;
                let theta = model
                    .theta(Angle::from_deg(mean))
                    .map_err(|e| e.to_string())?;
                residuals_deg.push(theta.deg() - p.theta_deg);
            }
            let id = geometry.identifiable();
            joints.insert(
                name.clone(),
                JointFit {
                    e_max_deg: residuals_deg.iter().fold(0.0, |m: f64, r| m.max(r.abs())),
                    residuals_deg,
                    h_mm: geometry.h_mm,
                    r1_mm: id.r1_mm,
                    r2_mm: id.r2_mm,
                    phi_deg: id.phi.deg(),
                    expected_rms_deg: None,
                    expected_rms_p90_deg: None,
                },
            );
        }
        let response = CalibrateResponse { joints };
        // Like the pipeline: the new calibration shows in hello.
        self.0.update_hello(|infos| {
            for j in infos.iter_mut() {
                if let Some(fit) = response.joints.get(&j.name) {
                    j.calibrated = true;
                    j.e_max_deg = Some(fit.e_max_deg);
                }
            }
        });
        *self
            .0
            .last_fit
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner) = Some(response.clone());
        Ok(response)
    }

    fn save_profile(&self, user: &str) -> Result<String, String> {
        let fit = self
            .0
            .last_fit
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .clone()
            .ok_or("nothing calibrated yet")?;
        let dir = std::env::temp_dir().join("exoglove-synthetic");
        std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
        let path = dir.join(format!("{user}.json"));
        let text = serde_json::to_string_pretty(&fit).map_err(|e| e.to_string())?;
        std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(path.display().to_string())
    }

    fn sim_place(&self, block_deg: f64) -> Result<(), String> {
        self.0.place(block_deg);
        Ok(())
    }

    fn sim_release(&self) -> Result<(), String> {
        let mut pose = self
            .0
            .pose
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        pose.0 = Pose::Moving;
        Ok(())
    }

    fn simulated(&self) -> bool {
        true
    }

    fn stillness(&self) -> StillnessMsg {
        // The pipeline's own definition, so that the page behaves here as it
        // does against `exoglove run`.
        Stillness::DEFAULT.to_msg()
    }

    fn pause_force_feedback(&self, for_s: f64) -> Result<(), String> {
        if !self.0.force_pause_allowed.load(Ordering::Relaxed) {
            return Err(
                "force-pause deny: this synthetic pipeline refuses to pause force feedback".into(),
            );
        }
        *self
            .0
            .force_paused_until
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner) =
            (for_s > 0.0).then(|| Instant::now() + Duration::from_secs_f64(for_s));
        Ok(())
    }
}

fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}

/// The joints of the synthetic hand as `hello` describes them at the start:
/// the nominal geometry, not calibrated.
fn infos_of(joints: &[Joint]) -> Vec<JointInfo> {
    joints
        .iter()
        .map(|j| {
            let geometry = j.model().0;
            JointInfo {
                name: j.name.clone(),
                l1_mm: geometry.l1_mm,
                h_mm: geometry.h_mm,
                calibrated: false,
                e_max_deg: None,
            }
        })
        .collect()
}

/// The synthetic device's `hello` for `joints` (phalanx lengths by the
/// library's rule, as the pipeline sends them).
fn hello_of(joints: Vec<JointInfo>) -> HelloMsg {
    HelloMsg::new(
        format!("{} (synthetic example)", env!("CARGO_PKG_VERSION")),
        Some("5y47e71c".into()),
        Some("0.0.0".into()),
        joints,
    )
}

/// Prints `exoglove_core`'s linkage points for every joint of the default
/// glove at a few flexions, as JSON, so the browser tests can check that
/// the dashboard's JavaScript draws the same linkage.
fn print_linkage_golden() -> Result<(), Box<dyn std::error::Error>> {
    let desc = GloveDescription::default_glove();
    let mut cases = Vec::new();
    for spec in &desc.joints {
        let name = spec.name.to_string();
        for theta_deg in [-10.0, 0.0, 20.0, 45.0, 70.0, 90.0] {
            let theta = Angle::from_deg(theta_deg);
            let p = spec.nominal.linkage_points(&name, theta)?;
            cases.push(serde_json::json!({
                "joint": name,
                "h_mm": spec.nominal.h_mm,
                "l1_mm": spec.nominal.l1_mm,
                "theta_rad": theta.rad(),
                "o1_mm": p.o1_mm,
                "a_mm": p.a_mm,
                "b_mm": p.b_mm,
                "c_mm": p.c_mm,
            }));
        }
    }
    println!("{}", serde_json::Value::Array(cases));
    Ok(())
}

/// `L1` and `H1,H2,H3,H4` of a `geometry` command, mm.
fn parse_geometry(l1: &str, h: &str) -> Result<Geometry, String> {
    let l1_mm: f64 = l1
        .parse()
        .map_err(|_| format!("l1 {l1:?} is not a number of mm"))?;
    let h_mm: Vec<f64> = h
        .split(',')
        .map(|x| {
            x.parse()
                .map_err(|_| format!("h {x:?} is not a number of mm"))
        })
        .collect::<Result<_, _>>()?;
    let h_mm: [f64; 4] = h_mm
        .try_into()
        .map_err(|_| "h needs four values H1,H2,H3,H4".to_owned())?;
    Ok(Geometry::new(l1_mm, h_mm))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut bind: SocketAddr = "127.0.0.1:0".parse()?;
    let mut rate_hz = 200.0_f64;
    let mut force_mode = ForceMode::Active;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--bind" => bind = args.next().ok_or("--bind ADDR")?.parse()?,
            "--rate" => rate_hz = args.next().ok_or("--rate HZ")?.parse()?,
            "--no-force" => force_mode = ForceMode::Off,
            "--print-linkage-golden" => return print_linkage_golden(),
            other => return Err(format!("unknown argument {other:?}").into()),
        }
    }
    if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= 10_000.0) {
        return Err("--rate must be in (0, 10000] Hz".into());
    }
    let desc = GloveDescription::default_glove();
    let mut joints = Vec::new();
    for (i, spec) in desc.joints.iter().enumerate() {
        let name = spec.name.to_string();
        let model = JointModel::new(name.clone(), &spec.nominal)?;
        let kind = spec.name.kind;
        let amplitude_deg = match (spec.name.finger.as_str(), kind) {
            ("thumb", _) => 45.0,
            (_, JointKind::Mp) => 70.0,
            (_, JointKind::Pip) => 85.0,
            (_, JointKind::Dip) => 55.0,
        };
        joints.push(Joint {
            name,
            kind,
            model: Mutex::new((spec.nominal, model)),
            amplitude_deg,
            placement_deg: 0.3 * ((i as f64) * 2.1).sin(),
        });
    }
    let hub = Hub::new();
    let infos = infos_of(&joints);
    hub.set_hello(hello_of(infos.clone()));
    let n = joints.len();
    let world = Arc::new(World {
        joints,
        pose: Mutex::new((Pose::Moving, vec![0.0; n])),
        connected: AtomicBool::new(true),
        force_mode: Mutex::new(force_mode),
        force_paused_until: Mutex::new(None),
        force_pause_allowed: AtomicBool::new(true),
        start: Instant::now(),
        hub: hub.clone(),
        infos: Mutex::new(infos),
        last_fit: Mutex::new(None),
    });
    // A test fixture: no run file (it is stopped by a signal, which would
    // leave the file behind).
    let config = ServeConfig::new(bind, Token::generate()?, "synthetic").run_dir(None);
    let server = serve(config, hub.clone(), Arc::new(Mock(world.clone())))?;
    println!("dashboard: {}", server.url());
    println!("{}", server.banner());

    // Commands on stdin.
    {
        let world = world.clone();
        std::thread::spawn(move || {
            for line in std::io::stdin().lock().lines() {
                let Ok(line) = line else { break };
                let words: Vec<&str> = line.split_whitespace().collect();
                match words.as_slice() {
                    ["disconnect"] => world.connected.store(false, Ordering::Relaxed),
                    ["connect"] => world.connected.store(true, Ordering::Relaxed),
                    ["quit"] => std::process::exit(0),
                    ["geometry", name, l1, h] => match parse_geometry(l1, h)
                        .and_then(|g| world.set_geometry(name, g).map(|()| g))
                    {
                        Ok(g) => eprintln!(
                            "synthetic: {name}: l1 = {} mm, h = {:?} mm",
                            g.l1_mm, g.h_mm
                        ),
                        Err(e) => eprintln!("synthetic: geometry {name}: {e}"),
                    },
                    ["force-pause", "deny"] => {
                        world.force_pause_allowed.store(false, Ordering::Relaxed);
                        *world
                            .force_paused_until
                            .lock()
                            .unwrap_or_else(std::sync::PoisonError::into_inner) = None;
                    }
                    ["force-pause", "allow"] => {
                        world.force_pause_allowed.store(true, Ordering::Relaxed);
                    }
                    ["force", mode] => match ForceMode::parse(mode) {
                        Some(m) => {
                            *world
                                .force_mode
                                .lock()
                                .unwrap_or_else(std::sync::PoisonError::into_inner) = m;
                            eprintln!("synthetic: force feedback {}", m.wire());
                        }
                        None => eprintln!(
                            "synthetic: force MODE: active, stale, vented, disabled or off, not {mode:?}"
                        ),
                    },
                    [] => {}
                    _ => eprintln!("synthetic: unknown command {:?}", line.trim()),
                }
            }
        });
    }

    let period = Duration::from_secs_f64(1.0 / rate_hz);
    let mut noise = Noise(0x9e37_79b9_7f4a_7c15);
    let mut force_noise = Noise(0x2545_f491_4f6c_dd1d);
    let mut force = ForceSynth {
        measured_n: vec![0.0; n],
    };
    let mut seq: u32 = 0;
    let mut next = Instant::now();
    let mut last_status = Instant::now();
    hub.set_status(StatusMsg {
        session: 1,
        haptics: None,
        connected: true,
        rate_hz: 0.0,
        drops: 0,
        corrupt_frames: 0,
        latency_p50_us: 0.0,
        latency_p99_us: 0.0,
        latency_max_us: 0.0,
        reconnects: 0,
        note: Some("starting".into()),
        stop_latched: false,
        watchdog_trips: 0,
    });
    let mut sent_in_interval = 0u32;
    let mut was_connected = true;
    let mut reconnects = 0u64;
    loop {
        let now = Instant::now();
        let connected = world.connected.load(Ordering::Relaxed);
        if connected && !was_connected {
            reconnects += 1;
        }
        if connected {
            let capture_ns = now_ns();
            let thetas = world.thetas(now);
            let mut values = BTreeMap::new();
            for (j, theta_deg) in world.joints.iter().zip(&thetas) {
                let theta = Angle::from_deg(*theta_deg);
                let guard = j.model();
                let model = &guard.1;
                let value = match model.alpha(theta) {
                    Ok(alpha) => {
                        let alpha = alpha + Angle::from_deg(0.1 * noise.next());
                        match model.theta(alpha) {
                            Ok(t) => JointValue {
                                theta_rad: t.rad(),
                                alpha_rad: alpha.rad(),
                                ok: true,
                            },
                            Err(_) => JointValue {
                                theta_rad: 0.0,
                                alpha_rad: alpha.rad(),
                                ok: false,
                            },
                        }
                    }
                    Err(_) => JointValue {
                        theta_rad: 0.0,
                        alpha_rad: 0.0,
                        ok: false,
                    },
                };
                values.insert(j.name.clone(), value);
            }
            let mut mode = *world
                .force_mode
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            let paused = world
                .force_paused_until
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner)
                .is_some_and(|until| now < until);
            if paused && mode == ForceMode::Active {
                mode = ForceMode::Disabled;
            }
            let force_msg = force.step(
                mode,
                &world.joints,
                &thetas,
                period.as_secs_f64(),
                &mut force_noise,
            );
            let sample = SampleMsg {
                seq,
                session: 1,
                device_time_us: u64::try_from(now.duration_since(world.start).as_micros())
                    .unwrap_or(u64::MAX),
                capture_ns,
                publish_ns: now_ns(),
                joints: values,
                forces_n: force.measured_n.clone(),
                force: force_msg,
            };
            hub.publish_json(sample_json(&sample).into());
            seq = seq.wrapping_add(1);
            sent_in_interval += 1;
        }
        if now.duration_since(last_status) >= Duration::from_secs(1) || connected != was_connected {
            let secs = now.duration_since(last_status).as_secs_f64().max(1e-3);
            hub.set_status(StatusMsg {
                session: 1,
                haptics: None,
                connected,
                rate_hz: f64::from(sent_in_interval) / secs,
                drops: 0,
                corrupt_frames: 0,
                latency_p50_us: 35.0,
                latency_p99_us: 80.0,
                latency_max_us: 210.0,
                reconnects,
                note: (!connected).then(|| "device gone, retrying in 1.0 s".to_owned()),
                stop_latched: false,
                watchdog_trips: 0,
            });
            last_status = now;
            sent_in_interval = 0;
        }
        was_connected = connected;
        next += period;
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        } else {
            next = now;
        }
    }
}
