//! J₀ and J₁ of a real argument, both per call as Fraunhofer diffraction needs them:
//! droplet's `special::bessel::bessel_j01` against complex-bessel (Amos's algorithm, the
//! reference it is tested against, called once per order), on the same 10⁴ arguments,
//! measured in the same run. Two sets: log-spaced over [10⁻², 10⁵] (every method of the
//! module), and the arguments v = xθ of one diffraction pattern (x = 5712, a 500 µm drop at
//! 550 nm, θ every 0.018° from 0 to 180°). Reported as (J₀, J₁) pairs per second.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use droplet::special::bessel::bessel_j01;
use num_complex::Complex64;
use std::hint::black_box;

const COUNT: u32 = 10_000;

fn log_spaced() -> Vec<f64> {
    (0..COUNT)
        .map(|i| 1e-2 * 1e7f64.powf(f64::from(i) / f64::from(COUNT - 1)))
        .collect()
}

fn pattern() -> Vec<f64> {
    (0..COUNT)
        .map(|i| 5712.0 * std::f64::consts::PI * f64::from(i) / f64::from(COUNT - 1))
        .collect()
}

fn bench_set(c: &mut Criterion, name: &str, v: &[f64]) {
    let mut g = c.benchmark_group(name);
    g.throughput(Throughput::Elements(v.len() as u64));
    // Build the Taylor node table outside the measurement.
    bessel_j01(2.0);
    g.bench_function("droplet", |b| {
        b.iter(|| {
            v.iter()
                .map(|&x| {
                    let (j0, j1) = bessel_j01(black_box(x));
                    j0 + j1
                })
                .sum::<f64>()
        })
    });
    g.bench_function("complex_bessel", |b| {
        b.iter(|| {
            v.iter()
                .map(|&x| {
                    let z = Complex64::new(black_box(x), 0.0);
                    complex_bessel::besselj(0.0, z).unwrap().re
                        + complex_bessel::besselj(1.0, z).unwrap().re
                })
                .sum::<f64>()
        })
    });
    g.finish();
}

fn bench(c: &mut Criterion) {
    bench_set(c, "bessel_j01_log_spaced", &log_spaced());
    bench_set(c, "bessel_j01_pattern", &pattern());
}

criterion_group!(benches, bench);
criterion_main!(benches);
