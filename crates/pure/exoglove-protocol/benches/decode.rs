//! Decode throughput of the sample stream (the 10 kHz hot path), in frames/s.
//!
//! `cargo bench -p exoglove-protocol --bench decode`
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use exoglove_protocol::{Decoder, Encoder, Frame, Pressure, Sample, StatusFlags, encode};
use std::hint::black_box;

/// A sample of the paper's glove: 8 angle sensors (thumb PIP/DIP, index and
/// middle MP/PIP/DIP), 3 force sensors, 8 muscle pressures.
fn sample(seq: u32) -> Frame {
    let mut s = Sample {
        seq,
        device_time_us: u64::from(seq) * 100,
        ack_seq: seq / 10,
        status: StatusFlags::STREAMING,
        ..Sample::default()
    };
    s.angle_counts
        .extend((0..8u16).map(|i| 1000 + i * 300 + (seq % 97) as u16));
    s.force_counts.extend([1200, -35, 70_000]);
    s.pressures
        .extend((0..8u16).map(|i| Pressure::from_deci_kpa(1500 + i)));
    Frame::Sample(s)
}

fn bench_decode(c: &mut Criterion) {
    const N: u32 = 10_000;
    let mut line = Vec::new();
    for seq in 0..N {
        encode(&sample(seq), &mut line);
    }
    let frame_len = line.len() / N as usize;

    let mut g = c.benchmark_group("decode_samples");
    g.throughput(Throughput::Elements(u64::from(N)));
    // The whole buffer in one push (a busy serial read).
    g.bench_with_input(BenchmarkId::new("one_push", frame_len), &line, |b, line| {
        b.iter(|| {
            let mut dec = Decoder::new();
            let mut ok = 0u32;
            for e in dec.push(black_box(line)) {
                ok += u32::from(e.is_ok());
            }
            assert_eq!(ok, N);
        })
    });
    // 64-byte reads (USB CDC packet size): frames split across pushes.
    g.bench_with_input(
        BenchmarkId::new("chunks_64", frame_len),
        &line,
        |b, line| {
            b.iter(|| {
                let mut dec = Decoder::new();
                let mut ok = 0u32;
                for chunk in black_box(line).chunks(64) {
                    for e in dec.push(chunk) {
                        ok += u32::from(e.is_ok());
                    }
                }
                assert_eq!(ok, N);
            })
        },
    );
    g.finish();

    let mut g = c.benchmark_group("encode_samples");
    g.throughput(Throughput::Elements(1));
    let frame = sample(12345);
    let mut enc = Encoder::new();
    g.bench_function("encoder", |b| {
        b.iter(|| black_box(enc.encode(black_box(&frame))).len())
    });
    g.finish();
}

criterion_group!(benches, bench_decode);
criterion_main!(benches);
