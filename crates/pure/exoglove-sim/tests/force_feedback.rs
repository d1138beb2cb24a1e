//! Force feedback end to end, in process and time-stepped: the host's
//! `ForceLoop` (exoglove-force) closing the loop against the simulated glove
//! (brakes, muscles, force sensors of `exoglove_sim::force`).

use core::num::NonZeroU32;
use exoglove_core::Angle;
use exoglove_force::{
    FingerChain, ForceChannel, ForceLoop, ForceSettings, LoopMode, Pam, SPHERE_SCENE_TOML, Scene,
    SetPoints,
};
use exoglove_glove::{GloveDescription, HandModel, JointReading};
use exoglove_protocol::{
    Actuate, ArrayVec, ChannelMask, Command, CommandBody, Decoder, Frame, Pressure, Sample,
    StatusFlags, encode,
};
use exoglove_sim::{NoiseModel, Script, SimDevice, VirtualHand};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A 1 s close onto the sphere to 70 deg, 1.5 s hold, 1 s open, 1.5 s rest.
fn grasp() -> Script {
    Script::Grasp {
        hi: Angle::from_deg(70.0),
        close_us: 1_000_000,
        hold_us: 1_500_000,
    }
}

struct Rig {
    desc: GloveDescription,
    dev: SimDevice,
    hand: HandModel,
    lp: ForceLoop,
    t_us: u64,
    seq: u32,
    frames: Vec<Frame>,
    replies: Vec<Frame>,
    counts: Vec<u32>,
    readings: Vec<JointReading>,
    forces_n: Vec<f64>,
    /// The last sample and the set-points sent for it.
    last_sample: Option<Sample>,
    last_sent: Option<SetPoints>,
    /// Whether the host answers at all (false: host killed / link cut).
    host_alive: bool,
    /// A dead force sensor: the host reads zero whatever the tendon carries.
    sensor_dead: bool,
}

impl Rig {
    fn new(script: Script, scene: &Scene, settings: &ForceSettings, seed: u64) -> Rig {
        let desc = GloveDescription::default_glove();
        let vh = VirtualHand::new(&desc, |_| None, script, NoiseModel::default(), seed).unwrap();
        let mut dev = SimDevice::new(vh, &desc, 0xF0CE + seed);
        // The host is calibrated perfectly: the sim's hidden truth.
        let hand = HandModel::with_geometry(&desc, |n| dev.hand().truth(n)).unwrap();
        let mut lp = ForceLoop::new(&hand, scene, settings).unwrap();
        assert!(lp.set_enabled(true).is_none());
        let mut replies = Vec::new();
        let rate = CommandBody::SetSampleRate {
            rate_hz: NonZeroU32::new(1000).unwrap(),
        };
        dev.handle(
            &Frame::Command(Command { seq: 1, body: rate }),
            0,
            &mut replies,
        );
        let start = CommandBody::StartStreaming;
        dev.handle(
            &Frame::Command(Command {
                seq: 2,
                body: start,
            }),
            0,
            &mut replies,
        );
        Rig {
            desc,
            dev,
            hand,
            lp,
            t_us: 0,
            seq: 2,
            frames: Vec::new(),
            replies,
            counts: Vec::new(),
            readings: Vec::new(),
            forces_n: Vec::new(),
            last_sample: None,
            last_sent: None,
            host_alive: true,
            sensor_dead: false,
        }
    }

    fn send(&mut self, body: CommandBody) {
        self.seq += 1;
        let cmd = Frame::Command(Command {
            seq: self.seq,
            body,
        });
        self.dev.handle(&cmd, self.t_us, &mut self.replies);
    }

    /// Advances `dt_us` of device (= host) time: the glove polls, the host
    /// handles each sample and sends what the loop asks.
    fn advance(&mut self, dt_us: u64) {
        self.t_us += dt_us;
        self.frames.clear();
        self.dev.poll(self.t_us, &mut self.frames, 16);
        if !self.host_alive {
            return;
        }
        let frames = core::mem::take(&mut self.frames);
        for f in &frames {
            let Frame::Sample(s) = f else { continue };
            self.counts.clear();
            self.counts
                .extend(s.angle_counts.iter().map(|&c| u32::from(c)));
            self.hand
                .evaluate(&self.counts, &mut self.readings)
                .unwrap();
            self.forces_n.clear();
            for (spec, _) in self.hand.joints() {
                let c = s.force_counts.get(spec.force.channel).copied().unwrap_or(0);
                let f = if self.sensor_dead {
                    0.0
                } else {
                    spec.force.force_n(c)
                };
                self.forces_n.push(f);
            }
            let out = self
                .lp
                .step(self.t_us, s.device_time_us, &self.readings, &self.forces_n);
            let sp = match out {
                Ok(Some(sp)) => Some(sp),
                Ok(None) => None,
                Err(fault) => Some(*fault.safe),
            };
            if let Some(sp) = sp {
                self.send(CommandBody::Actuate(sp.to_actuate().unwrap()));
                self.last_sent = Some(sp);
            }
            self.last_sample = Some(s.clone());
        }
        self.frames = frames;
        if let Some(sp) = self.lp.tick(self.t_us) {
            self.send(CommandBody::Actuate(sp.to_actuate().unwrap()));
            self.last_sent = Some(sp);
        }
    }

    fn run_ms(&mut self, ms: u64) {
        for _ in 0..ms {
            self.advance(1000);
        }
    }

    /// The true (noise-free) flexion of every joint now, brakes' stops included.
    fn actual_theta(&self) -> Vec<Angle> {
        let mut out = Vec::new();
        self.dev
            .force()
            .actual_theta(self.dev.hand(), self.t_us, &mut out);
        out
    }

    /// The true force reaching each joint now, N.
    fn true_forces_n(&self) -> Vec<f64> {
        let s = self.last_sample.as_ref().unwrap();
        (0..self.desc.joints.len())
            .map(|i| {
                self.dev
                    .force()
                    .joint_force_n(i, self.dev.pressures_kpa(), s.brakes)
            })
            .collect()
    }
}

/// Smallest surface gap of each finger (thumb, index, middle) at the given
/// flexions (description order), mm, with the scene's own hand layout.
fn finger_gaps_mm(desc: &GloveDescription, scene: &Scene, thetas: &[Angle]) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for finger in ["thumb", "index", "middle"] {
        let layout = scene.hand.finger(finger).unwrap();
        let idx: Vec<usize> = desc
            .joints
            .iter()
            .enumerate()
            .filter(|(_, j)| j.name.finger.as_str() == finger)
            .map(|(i, _)| i)
            .collect();
        let first = 3 - idx.len(); // thumb: PIP and DIP only
        let f = FingerChain::new(finger, layout, layout.phalanx_mm[first..].to_vec()).unwrap();
        let th: Vec<Angle> = idx.iter().map(|&i| thetas[i]).collect();
        let pose = f.pose(&th);
        let mut contacts = Vec::new();
        let mut gaps = vec![0.0; th.len()];
        f.contacts(
            0,
            &pose,
            &vec![0.0; th.len()],
            scene,
            &mut contacts,
            &mut gaps,
        );
        out.push((
            finger.to_owned(),
            gaps.iter().copied().fold(f64::INFINITY, f64::min),
        ));
    }
    out
}

#[test]
fn grasping_a_sphere_brings_each_finger_to_rest_on_its_surface() {
    let scene = Scene::from_toml_str(SPHERE_SCENE_TOML).unwrap();
    let mut rig = Rig::new(grasp(), &scene, &ForceSettings::default(), 7);
    // Close (1 s) and hold for 1 s.
    rig.run_ms(2000);
    let held = rig.actual_theta();
    let mut script = Vec::new();
    rig.dev.hand().true_theta(rig.t_us, &mut script);
    for (finger, gap) in finger_gaps_mm(&rig.desc, &scene, &held) {
        eprintln!("{finger}: resting gap {gap:+.3} mm");
        assert!(
            (-0.6..=0.05).contains(&gap),
            "{finger} should rest on the ball: gap {gap} mm"
        );
    }
    // The script would close every MP and PIP joint to 70 deg; the brakes stopped them well short.
    for (i, j) in rig.desc.joints.iter().enumerate() {
        if j.name.kind != exoglove_glove::JointKind::Dip {
            assert!(
                held[i].deg() < script[i].deg() - 20.0,
                "{}: held at {} though the user closes to {}",
                j.name,
                held[i],
                script[i]
            );
        }
    }
    // At rest: no joint moves over the next 0.4 s (except by tremor below the lock).
    rig.run_ms(400);
    let later = rig.actual_theta();
    for (a, b) in held.iter().zip(&later) {
        assert!((a.deg() - b.deg()).abs() < 0.05, "{a} -> {b}");
    }
    let s = rig.last_sample.clone().unwrap();
    assert!(s.brakes.count() >= 6, "brakes {:?}", s.brakes);
    // Opening (the script from 2.5 s to 3.5 s) frees the fingers: brakes released, vented.
    rig.run_ms(1500);
    let s = rig.last_sample.clone().unwrap();
    assert!(s.brakes.is_empty(), "brakes {:?}", s.brakes);
    assert!(rig.dev.pressures_kpa().iter().all(|p| *p < 1.0));
}

#[test]
fn steady_state_force_error_is_within_5_percent_of_the_set_point() {
    // One channel, a constant 5 N set-point, brake engaged, the simulated
    // muscle 10 % off the host's model: the PI closes the gap.
    let desc = GloveDescription::default_glove();
    let vh = VirtualHand::new(
        &desc,
        |_| None,
        Script::Hold {
            theta: Angle::from_deg(30.0),
        },
        NoiseModel::default(),
        3,
    )
    .unwrap();
    let mut dev = SimDevice::new(vh, &desc, 0xF1);
    let mut replies = Vec::new();
    let mut seq = 0;
    let mut cmd = |dev: &mut SimDevice, body, t| {
        seq += 1;
        dev.handle(&Frame::Command(Command { seq, body }), t, &mut replies);
    };
    cmd(&mut dev, CommandBody::StartStreaming, 0);
    let j = desc.joint("index.pip").unwrap().clone();
    let settings = ForceSettings::default();
    let m = &j.muscle;
    let mut ch = ForceChannel::new(
        Pam::from_spec("index.pip", m).unwrap(),
        m.operating_contraction,
        m.max_force_n,
        m.max_pressure_kpa,
        &settings.controller,
    )
    .unwrap();
    let target = 5.0;
    let mut frames = Vec::new();
    let mut measured = Vec::new();
    let mut truth = Vec::new();
    let mut setpoints = Vec::new();
    for k in 1..=1500u64 {
        let t = k * 1000;
        frames.clear();
        dev.poll(t, &mut frames, 16);
        for f in &frames {
            let Frame::Sample(s) = f else { continue };
            let f_n = j.force.force_n(s.force_counts[j.force.channel]);
            let out = ch.step(target, f_n, 1e-3).unwrap();
            let mut pressures = ArrayVec::new();
            for c in 0..desc.muscle_channels() {
                let p = if c == j.muscle_channel {
                    out.pressure_kpa
                } else {
                    0.0
                };
                pressures.push(Pressure::from_kpa(p).unwrap());
            }
            let brakes = ChannelMask::from_channels([j.muscle_channel]).unwrap();
            cmd(
                &mut dev,
                CommandBody::Actuate(Actuate { brakes, pressures }),
                t,
            );
            if k > 1000 {
                measured.push(f_n);
                setpoints.push(out.setpoint_n);
                let i = desc.joints.iter().position(|x| x.name == j.name).unwrap();
                truth.push(dev.force().joint_force_n(i, dev.pressures_kpa(), brakes));
            }
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (ms, tr, sp) = (mean(&measured), mean(&truth), mean(&setpoints));
    let err_sensor = (ms - sp).abs() / sp;
    let err_true = (tr - sp).abs() / sp;
    let max_dev = truth
        .iter()
        .map(|f| (f - sp).abs() / sp)
        .fold(0.0, f64::max);
    eprintln!(
        "set-point {sp:.3} N: mean sensor {ms:.4} N ({:.3} %), mean true {tr:.4} N ({:.3} %), worst true {:.3} %",
        100.0 * err_sensor,
        100.0 * err_true,
        100.0 * max_dev
    );
    assert!((sp - target).abs() < 1e-12);
    assert!(err_sensor <= 0.05 && err_true <= 0.05 && max_dev <= 0.05);
}

#[test]
fn grasp_forces_track_their_set_points() {
    // The whole chain on the sphere: while the fingers rest on the ball, each
    // braked joint's measured force follows its set-point (window means).
    let stiff = SPHERE_SCENE_TOML.replace("stiffness_n_per_mm = 1.5", "stiffness_n_per_mm = 6.0");
    let scene = Scene::from_toml_str(&stiff).unwrap();
    let mut rig = Rig::new(grasp(), &scene, &ForceSettings::default(), 11);
    rig.run_ms(1700);
    let n = rig.desc.joints.len();
    let (mut sp_sum, mut meas_sum, mut true_sum) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let steps = 700;
    for _ in 0..steps {
        rig.advance(1000);
        let sent = rig.last_sent.clone().unwrap();
        let tf = rig.true_forces_n();
        for i in 0..n {
            sp_sum[i] += sent.joints[i].output.setpoint_n;
            meas_sum[i] += sent.joints[i].measured_n;
            true_sum[i] += tf[i];
        }
    }
    let mut checked = 0;
    for i in 0..n {
        let sp = sp_sum[i] / f64::from(steps);
        let me = meas_sum[i] / f64::from(steps);
        let tr = true_sum[i] / f64::from(steps);
        eprintln!(
            "{}: set-point {sp:.3} N, measured {me:.3} N, true {tr:.3} N",
            rig.desc.joints[i].name
        );
        if sp > 0.5 {
            checked += 1;
            assert!((me - sp).abs() <= 0.05 * sp, "{}", rig.desc.joints[i].name);
        } else if sp > 0.05 {
            // Light contacts (the thumb): the set-point flickers through
            // zero; the integral must survive it (it did not: 0.286 N set,
            // 0.240 N measured).
            assert!((me - sp).abs() <= 0.025, "{}", rig.desc.joints[i].name);
        }
    }
    assert!(checked >= 3, "only {checked} joints carried force");
}

#[test]
fn the_glove_vents_within_its_watchdog_when_the_host_goes_silent() {
    let scene = Scene::from_toml_str(
        &SPHERE_SCENE_TOML.replace("stiffness_n_per_mm = 1.5", "stiffness_n_per_mm = 6.0"),
    )
    .unwrap();
    let mut rig = Rig::new(grasp(), &scene, &ForceSettings::default(), 5);
    rig.run_ms(1800);
    assert!(!rig.last_sample.as_ref().unwrap().brakes.is_empty());
    assert!(rig.dev.pressures_kpa().iter().any(|p| *p > 1.0));
    let before: f64 = rig.true_forces_n().iter().sum();
    assert!(before > 0.5, "force before {before}");
    // The host is killed: nothing more reaches the glove. Poll every 100 us.
    rig.host_alive = false;
    let silent_from = rig.t_us;
    let mut force_zero_at = None;
    let mut pressure_low_at = None;
    let p0 = rig.dev.pressures_kpa().iter().copied().fold(0.0, f64::max);
    while rig.t_us < silent_from + 400_000 {
        rig.advance(100);
        let frames = core::mem::take(&mut rig.frames);
        for f in &frames {
            if let Frame::Sample(s) = f {
                rig.last_sample = Some(s.clone());
            }
        }
        if force_zero_at.is_none() && rig.true_forces_n().iter().all(|f| *f == 0.0) {
            force_zero_at = Some(rig.t_us);
        }
        let p = rig.dev.pressures_kpa().iter().copied().fold(0.0, f64::max);
        if pressure_low_at.is_none() && p < 0.05 * p0 {
            pressure_low_at = Some(rig.t_us);
        }
    }
    let trip = rig.dev.watchdog_trips()[0];
    let vent_ms = (trip.vented_at_us - trip.last_host_frame_us) as f64 / 1000.0;
    let force_ms = (force_zero_at.unwrap() - trip.last_host_frame_us) as f64 / 1000.0;
    let press_ms = (pressure_low_at.unwrap() - trip.last_host_frame_us) as f64 / 1000.0;
    eprintln!(
        "watchdog: vented {vent_ms:.1} ms after the last host frame; no force at any joint after {force_ms:.1} ms; every pressure below 5 % of {p0:.1} kPa after {press_ms:.1} ms"
    );
    assert!(vent_ms > 50.0 && vent_ms <= 50.2, "{vent_ms}");
    assert!(force_ms <= 51.2, "{force_ms}");
    let s = rig.last_sample.as_ref().unwrap();
    assert!(
        s.status
            .contains(StatusFlags::WATCHDOG_TRIPPED | StatusFlags::VENTED)
    );
    assert!(s.brakes.is_empty());
}

#[test]
fn the_host_commands_zero_force_when_the_sample_stream_goes_stale() {
    let scene = Scene::from_toml_str(
        &SPHERE_SCENE_TOML.replace("stiffness_n_per_mm = 1.5", "stiffness_n_per_mm = 6.0"),
    )
    .unwrap();
    let mut rig = Rig::new(grasp(), &scene, &ForceSettings::default(), 9);
    rig.run_ms(1800);
    assert!(rig.last_sent.as_ref().unwrap().mode == LoopMode::Active);
    assert!(!rig.last_sent.as_ref().unwrap().is_vented());
    // The glove-to-host direction is cut: the host sees no samples but keeps ticking.
    let cut = rig.t_us;
    let mut stale_at = None;
    for k in 1..=100u64 {
        let now = cut + k * 1000;
        if let Some(sp) = rig.lp.tick(now) {
            assert_eq!(sp.mode, LoopMode::Stale);
            assert!(sp.is_vented());
            stale_at.get_or_insert(now);
            rig.t_us = now;
            rig.send(CommandBody::Actuate(sp.to_actuate().unwrap()));
        }
    }
    let after_ms = (stale_at.unwrap() - cut) as f64 / 1000.0;
    eprintln!("stale stream: zero force commanded {after_ms:.0} ms after the last sample");
    assert!(after_ms > 20.0 && after_ms <= 21.0);
    // The glove obeyed: every set-point zero, every brake released.
    rig.host_alive = false;
    rig.advance(1000);
    let Some(Frame::Sample(s)) = rig.frames.last() else {
        panic!("no sample")
    };
    assert!(s.brakes.is_empty());
}

/// Runs a grasp rig and checks every command and every true force against the limits.
fn check_limits(rig: &mut Rig, ms: u64, max_force_n: f64, max_pressure_kpa: f64) -> (f64, f64) {
    let (mut worst_p, mut worst_f) = (0.0_f64, 0.0_f64);
    for _ in 0..ms {
        rig.advance(1000);
        if let Some(sp) = &rig.last_sent {
            for p in &sp.pressures_kpa {
                assert!(p.is_finite() && *p >= 0.0 && *p <= max_pressure_kpa, "{p}");
                worst_p = worst_p.max(*p);
            }
            for j in &sp.joints {
                assert!(j.output.setpoint_n <= max_force_n, "{j:?}");
                assert!(j.output.command_n.is_finite());
            }
        }
        for f in rig.true_forces_n() {
            worst_f = worst_f.max(f);
        }
    }
    (worst_p, worst_f)
}

#[test]
fn limits_hold_under_a_step_and_a_noisy_sensor() {
    // A very stiff ball: the scene asks for far more than the 4 N limit, at once.
    let scene = Scene::from_toml_str(
        &SPHERE_SCENE_TOML.replace("stiffness_n_per_mm = 1.5", "stiffness_n_per_mm = 500.0"),
    )
    .unwrap();
    let mut settings = ForceSettings::default();
    settings.muscle.max_force_n = Some(4.0);
    settings.muscle.max_pressure_kpa = Some(60.0);
    let mut rig = Rig::new(grasp(), &scene, &settings, 21);
    let (p, f) = check_limits(&mut rig, 2500, 4.0, 60.0);
    eprintln!(
        "step: highest pressure {p:.2} kPa (limit 60), highest true joint force {f:.3} N (limit 4)"
    );
    assert!(f <= 4.0 * 1.02, "true force {f}");
    // Now a sensor twenty times noisier (1 N sd).
    let mut rig = Rig::new(grasp(), &scene, &settings, 22);
    let mut params = rig.dev.force().params().clone();
    params.force_noise_sd_n = 1.0;
    rig.dev.force_mut().set_params(params).unwrap();
    let (p, f) = check_limits(&mut rig, 2500, 4.0, 60.0);
    eprintln!("noisy sensor: highest pressure {p:.2} kPa, highest true joint force {f:.3} N");
    // The commands hold their limits (checked every step above); the true
    // force follows a set-point at the limit within the noise the PI passes on.
    assert!(f <= 4.0 + 0.6, "true force {f}");
    // A dead sensor (reads 0 N): the integral grows, but the command headroom
    // (1.5 x the limit, model force) bounds the pull far below full pressure.
    let mut rig = Rig::new(grasp(), &scene, &settings, 23);
    rig.sensor_dead = true;
    let (p, f) = check_limits(&mut rig, 2500, 4.0, 60.0);
    eprintln!("dead sensor: highest pressure {p:.2} kPa, highest true joint force {f:.3} N");
    assert!(f <= 1.5 * 4.0, "true force {f}");
}

#[test]
fn garbage_into_the_host_loop_vents_and_never_gives_nan() {
    let scene = Scene::from_toml_str(SPHERE_SCENE_TOML).unwrap();
    let mut rig = Rig::new(grasp(), &scene, &ForceSettings::default(), 4);
    rig.run_ms(1500);
    assert!(!rig.last_sent.as_ref().unwrap().is_vented());
    let t = rig.t_us + 1000;
    let mut forces = rig.forces_n.clone();
    for bad in [f64::NAN, f64::INFINITY, -1e9, 1e12] {
        forces[3] = bad;
        let fault = rig.lp.step(t, t, &rig.readings, &forces).unwrap_err();
        assert!(fault.safe.is_vented(), "{bad}");
        assert!(fault.safe.pressures_kpa.iter().all(|p| p.is_finite()));
    }
    let mut readings = rig.readings.clone();
    readings[2].theta = Angle::from_rad(f64::NAN);
    let fault = rig.lp.step(t, t, &readings, &rig.forces_n).unwrap_err();
    assert!(fault.to_string().contains("index.mp"), "{fault}");
    let fault = rig
        .lp
        .step(t, t, &rig.readings[..3], &rig.forces_n)
        .unwrap_err();
    assert!(fault.to_string().contains("readings"), "{fault}");
    // Sent to the glove, the safe set-points vent it.
    rig.send(CommandBody::Actuate(fault.safe.to_actuate().unwrap()));
    rig.host_alive = false;
    rig.run_ms(200);
    assert!(rig.dev.pressures_kpa().iter().all(|p| *p < 0.1));
}

#[test]
fn garbage_commands_never_drive_the_glove_past_its_limits() {
    let desc = GloveDescription::default_glove();
    let vh = VirtualHand::new(&desc, |_| None, grasp(), NoiseModel::default(), 8).unwrap();
    let mut dev = SimDevice::new(vh, &desc, 0xF2);
    let max_kpa = desc
        .joints
        .iter()
        .map(|j| j.muscle.max_pressure_kpa)
        .fold(0.0, f64::max);
    let max_force = (0..desc.joints.len())
        .map(|i| dev.force().params().sheath_efficiency * dev.force().muscle_force_n(i, max_kpa))
        .fold(0.0, f64::max);
    let mut rng = ChaCha8Rng::seed_from_u64(0x6A2B);
    let mut replies = Vec::new();
    let mut frames = Vec::new();
    let mut dec = Decoder::new();
    dev.handle(
        &Frame::Command(Command {
            seq: 0,
            body: CommandBody::StartStreaming,
        }),
        0,
        &mut replies,
    );
    let mut worst = (0.0_f64, 0.0_f64);
    for k in 1..=3000u64 {
        let t = k * 1000;
        // Random actuate commands: pressures anywhere on the wire's range, any brakes, any count.
        // Mostly within the glove's channel count and pressure range (accepted), else anything.
        let wild = rng.random::<f64>() < 0.3;
        let n = rng.random_range(0..=if wild { 16usize } else { 8 });
        let mut pressures = ArrayVec::new();
        for _ in 0..n {
            let top = if wild { u16::MAX } else { 4000 };
            pressures.push(Pressure::from_deci_kpa(rng.random_range(0..=top)));
        }
        let body = CommandBody::Actuate(Actuate {
            brakes: ChannelMask::from_bits(rng.random()),
            pressures,
        });
        // Half of them travel as bytes with random corruption through the decoder.
        let frame = Frame::Command(Command {
            seq: u32::try_from(k).unwrap(),
            body,
        });
        if k % 2 == 0 {
            let mut bytes = Vec::new();
            encode(&frame, &mut bytes);
            for b in bytes.iter_mut() {
                if rng.random::<f64>() < 0.02 {
                    *b = rng.random();
                }
            }
            for ev in dec.push(&bytes).flatten() {
                dev.handle(&ev, t, &mut replies);
            }
        } else {
            dev.handle(&frame, t, &mut replies);
        }
        frames.clear();
        dev.poll(t, &mut frames, 16);
        for f in &frames {
            let Frame::Sample(s) = f else { continue };
            for p in &s.pressures {
                assert!(p.kpa() <= max_kpa + 0.05, "{}", p.kpa());
                worst.0 = worst.0.max(p.kpa());
            }
            for i in 0..desc.joints.len() {
                let f = dev.force().joint_force_n(i, dev.pressures_kpa(), s.brakes);
                assert!(f <= max_force + 1e-9, "{f}");
                worst.1 = worst.1.max(f);
            }
        }
    }
    eprintln!(
        "garbage commands: highest pressure {:.1} kPa (limit {max_kpa}), highest joint force {:.2} N (muscle at the limit: {max_force:.2} N)",
        worst.0, worst.1
    );
}
