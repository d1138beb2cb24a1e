//! theta-from-alpha over a large batch (the 1 kHz pipeline's inner loop).
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use exoglove_core::{Angle, Geometry, JointModel};
use std::hint::black_box;

fn bench_theta(c: &mut Criterion) {
    let pip = JointModel::new("index.pip", &Geometry::PAPER_INDEX_PIP).expect("paper geometry");
    let (lo, hi) = pip.alpha_range();
    let n = 1 << 16;
    let alphas: Vec<Angle> = (0..n)
        .map(|i| lo + (hi - lo) * (f64::from(i) / f64::from(n)))
        .collect();
    let mut out = vec![Angle::ZERO; alphas.len()];
    let mut g = c.benchmark_group("theta_from_alpha");
    g.throughput(Throughput::Elements(alphas.len() as u64));
    g.bench_with_input(BenchmarkId::new("batch", n), &alphas, |b, a| {
        b.iter(|| pip.theta_batch(black_box(a), &mut out).expect("in range"))
    });
    g.finish();
    let mut g = c.benchmark_group("theta_from_alpha_single");
    g.throughput(Throughput::Elements(1));
    g.bench_function("checked", |b| {
        b.iter(|| {
            pip.theta(black_box(Angle::from_deg(58.34)))
                .expect("in range")
        })
    });
    g.finish();
}

criterion_group!(benches, bench_theta);
criterion_main!(benches);
