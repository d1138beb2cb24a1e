//! One frame of 8 angle channels -> alpha and theta for every joint.
#![allow(missing_docs)]

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use exoglove_glove::{GloveDescription, HandModel};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let d = GloveDescription::default_glove();
    let hand = HandModel::nominal(&d).expect("nominal");
    let frames: Vec<Vec<u32>> = (0..1024u32)
        .map(|i| (0..8).map(|j| 400 + (i * 7 + j * 13) % 800).collect())
        .collect();
    let mut out = Vec::with_capacity(8);
    let mut g = c.benchmark_group("hand_evaluate");
    g.throughput(Throughput::Elements(frames.len() as u64));
    g.bench_function("8_joints_lut", |b| {
        b.iter(|| {
            for f in &frames {
                hand.evaluate(black_box(f), &mut out).expect("channels");
            }
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
