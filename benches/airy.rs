//! The Airy function Ai(z) on real z across a rainbow's window (−20 ≤ z ≤ 10): droplet's
//! Taylor-node evaluation against complex-bessel (Amos's algorithm, the reference it is
//! tested against), measured in the same run. Reported as ns per evaluation.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use droplet::special::airy::airy_ai;
use num_complex::Complex64;
use std::hint::black_box;

fn arguments() -> Vec<f64> {
    (0..1000)
        .map(|i| -20.0 + 30.0 * f64::from(i) / 999.0)
        .collect()
}

fn bench(c: &mut Criterion) {
    let z = arguments();
    let mut g = c.benchmark_group("airy_ai");
    g.throughput(Throughput::Elements(z.len() as u64));
    // Build the node table outside the measurement.
    airy_ai(0.0).unwrap();
    g.bench_function("droplet", |b| {
        b.iter(|| {
            z.iter()
                .map(|&v| airy_ai(black_box(v)).unwrap())
                .sum::<f64>()
        })
    });
    g.bench_function("complex_bessel", |b| {
        b.iter(|| {
            z.iter()
                .map(|&v| {
                    complex_bessel::airy(Complex64::new(black_box(v), 0.0))
                        .unwrap()
                        .re
                })
                .sum::<f64>()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
