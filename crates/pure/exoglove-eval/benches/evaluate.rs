//! Cost of one Monte Carlo trial of each standard method on the reference
//! setting, and of one fast least-squares fit (the posture search's unit).
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use exoglove_core::Angle;
use exoglove_eval::{MethodSpec, NoiseModel, Plan, Setting, run_trial};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let setting = Setting::paper_pip(NoiseModel::reference(Angle::from_deg(0.5)));
    let mut g = c.benchmark_group("trial");
    for m in MethodSpec::standard() {
        let plan = Plan::new(setting.clone(), vec![m.clone()], 1, 1);
        let mut t = 0usize;
        g.bench_function(&m.id, |b| {
            b.iter(|| {
                t += 1;
                black_box(run_trial(&plan, t).ok())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
