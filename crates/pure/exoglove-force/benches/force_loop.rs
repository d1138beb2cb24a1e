//! Latency of one force-loop step (the 1 kHz host loop's work per sample):
//! eight joints, the sphere scene, fingers in contact (brakes engaged,
//! controllers running) and, for comparison, out of contact.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use exoglove_core::Angle;
use exoglove_force::{ForceLoop, ForceSettings, SPHERE_SCENE_TOML, Scene};
use exoglove_glove::{GloveDescription, HandModel, JointReading, ReadingStatus};
use std::hint::black_box;

fn readings(hand: &HandModel, deg: f64) -> Vec<JointReading> {
    hand.joints()
        .map(|(_, m)| {
            let theta = Angle::from_deg(deg);
            JointReading {
                alpha: m.alpha(theta).expect("in range"),
                theta,
                status: ReadingStatus::Ok,
            }
        })
        .collect()
}

fn bench_step(c: &mut Criterion) {
    let desc = GloveDescription::default_glove();
    let hand = HandModel::nominal(&desc).expect("default glove");
    let scene = Scene::from_toml_str(SPHERE_SCENE_TOML).expect("shipped scene");
    let forces = vec![1.0; hand.len()];
    let mut g = c.benchmark_group("force_loop_step");
    for (label, deg) in [("in_contact", 40.0), ("free", 5.0)] {
        let mut lp = ForceLoop::new(&hand, &scene, &ForceSettings::default()).expect("loop");
        lp.set_enabled(true);
        let r = readings(&hand, deg);
        let mut t = 0u64;
        g.bench_function(label, |b| {
            b.iter(|| {
                t += 1000;
                black_box(
                    lp.step(t, t, black_box(&r), black_box(&forces))
                        .expect("valid"),
                )
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
