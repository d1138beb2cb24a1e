//! Latency percentiles of the force-loop step, one sample at a time (not a
//! criterion mean): 60 000 steps (60 s of a 1 kHz loop) of a grasp that
//! closes onto the sphere scene and opens again, each timed on its own.
//! Prints p50 / p99 / p99.9 / max in microseconds.
//!
//! `cargo bench -p exoglove-force --bench loop_jitter`
#![allow(missing_docs)]

use exoglove_core::Angle;
use exoglove_force::{ForceLoop, ForceSettings, SPHERE_SCENE_TOML, Scene};
use exoglove_glove::{GloveDescription, HandModel, JointReading, ReadingStatus};
use std::hint::black_box;
use std::time::Instant;

fn main() {
    // `cargo test --benches` runs bench targets with no argument list of its own; keep it quick there.
    let quick = std::env::args().all(|a| a != "--bench");
    let steps: u32 = if quick { 2_000 } else { 60_000 };
    let desc = GloveDescription::default_glove();
    let hand = HandModel::nominal(&desc).expect("default glove");
    let scene = Scene::from_toml_str(SPHERE_SCENE_TOML).expect("shipped scene");
    let mut lp = ForceLoop::new(&hand, &scene, &ForceSettings::default()).expect("loop");
    lp.set_enabled(true);
    let models: Vec<_> = hand.joints().map(|(_, m)| m.clone()).collect();
    let mut readings: Vec<JointReading> = Vec::with_capacity(models.len());
    let forces = vec![2.0; models.len()];
    let mut lat_us = Vec::with_capacity(steps as usize);
    for i in 0..steps {
        let t = u64::from(i) * 1000;
        // 2 s close-open cycle between 0 and 60 deg.
        let phase = f64::from(i % 2000) / 2000.0;
        let deg = 30.0 - 30.0 * (std::f64::consts::TAU * phase).cos();
        readings.clear();
        for m in &models {
            let theta = Angle::from_deg(deg);
            readings.push(JointReading {
                alpha: m.alpha(theta).expect("in range"),
                theta,
                status: ReadingStatus::Ok,
            });
        }
        let start = Instant::now();
        let out = lp.step(t, t, black_box(&readings), black_box(&forces));
        let el = start.elapsed();
        black_box(out.ok());
        lat_us.push(el.as_secs_f64() * 1e6);
    }
    // Steps over 100 us on a loaded machine are the scheduler's (a 4 ms tick), not the loop's.
    let over_100us = lat_us.iter().filter(|l| **l > 100.0).count();
    lat_us.sort_by(f64::total_cmp);
    let pct = |q: f64| {
        // 0 < q <= 1: the rank is in 1..=len.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let rank = ((q * lat_us.len() as f64).ceil() as usize).clamp(1, lat_us.len());
        lat_us[rank - 1]
    };
    println!(
        "force loop step over {steps} steps: p50 {:.2} us, p99 {:.2} us, p99.9 {:.2} us, max {:.2} us ({over_100us} steps over 100 us)",
        pct(0.50),
        pct(0.99),
        pct(0.999),
        lat_us[lat_us.len() - 1]
    );
}
