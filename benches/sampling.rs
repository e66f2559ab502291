//! Inverse-CDF sampling speed, on one thread, per sample.
//!
//! * `inverse_cdf_4096`: [`PiecewiseLinear1D`] over a 4096-point table (a forward peak four
//!   decades high on a quadratic grid, a ripple, a run of zeros): `sample` (x and its pdf,
//!   cut-point lookup), the same with a plain binary search over the CDF (the peer, in the
//!   same run), `sample` followed by `pdf(x)` (a second, binary-search lookup), and `pdf`
//!   alone. Target: ≤ 20 ns per sample.
//! * `phase_sampler`: [`PhaseSampler`] over a 4096-point phase table and over the Mie table
//!   of a 500 µm drop at 550 nm with the sun's disc: θ alone (`sample_theta`: segment +
//!   Newton) and full directions (`DirectionSampler::sample`: + azimuth and frame), beside
//!   the uniform-sphere and Henyey–Greenstein samplers.
//!
//! Each iteration draws a batch of 4096 precomputed uniform numbers; throughput is per
//! sample. Run: `cargo bench --bench sampling`.

use std::f64::consts::PI;
use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use droplet::sampling::DirectionSampler;
use droplet::sampling::inverse_cdf::PiecewiseLinear1D;
use droplet::sampling::phase_sampler::PhaseSampler;
use droplet::sampling::sphere::{HenyeyGreenstein, UniformSphere};
use droplet::table::{self, TableColumn};
use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

const POINTS: usize = 4096;
const BATCH: usize = 4096;

/// θ on a quadratic grid over [0, π] and a phase-like function: a forward peak 10⁴ above
/// the floor, a ripple, and a run of zeros.
fn table() -> (Vec<f64>, Vec<f64>) {
    let x: Vec<f64> = (0..POINTS)
        .map(|i| PI * (i as f64 / (POINTS - 1) as f64).powi(2))
        .collect();
    let f = x
        .iter()
        .map(|&t| {
            if (2.0..2.1).contains(&t) {
                0.0
            } else {
                1e4 * (-t / 0.01).exp() + 1.0 + 0.5 * (40.0 * t).sin()
            }
        })
        .collect();
    (x, f)
}

fn uniforms(seed: u64) -> Vec<f64> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    (0..BATCH).map(|_| rng.random()).collect()
}

fn column(theta: Vec<f64>, p: Vec<f64>) -> TableColumn {
    let mut c = TableColumn {
        q_ext: 2.0,
        q_sca: 2.0,
        ..TableColumn::phase_only(550.0, theta, p, 1.0)
    };
    let n = c.integral();
    c.phase_per_sr.iter_mut().for_each(|v| *v /= n);
    c
}

fn inverse_cdf(c: &mut Criterion) {
    let (x, f) = table();
    let d = PiecewiseLinear1D::new(&x, &f).unwrap();
    let us = uniforms(1);
    let xs: Vec<f64> = us.iter().map(|&u| d.sample(u).0).collect();
    let mut group = c.benchmark_group("inverse_cdf_4096");
    group.throughput(Throughput::Elements(BATCH as u64));
    group.bench_function("sample_guide_table", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &u in black_box(&us) {
                let (x, pdf) = d.sample(u);
                acc += x + pdf;
            }
            acc
        })
    });
    group.bench_function("sample_binary_search", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &u in black_box(&us) {
                let (x, pdf) = d.sample_bisection(u);
                acc += x + pdf;
            }
            acc
        })
    });
    group.bench_function("sample_then_pdf_lookup", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &u in black_box(&us) {
                let (x, _) = d.sample(u);
                acc += x + d.pdf(x);
            }
            acc
        })
    });
    group.bench_function("pdf", |b| {
        b.iter(|| black_box(&xs).iter().map(|&x| d.pdf(x)).sum::<f64>())
    });
    group.finish();
}

fn mie_column() -> TableColumn {
    table::mie_water_table(500.0, &[550.0], 1e-3, table::SunProfile::Uniform)
        .unwrap()
        .columns
        .remove(0)
}

fn phase_sampler(c: &mut Criterion) {
    let (x, f) = table();
    let mie = mie_column();
    eprintln!("Mie 500 µm table: {} points", mie.theta_rad.len());
    let tables = [("4096", column(x, f)), ("mie_500um", mie)];
    let us = uniforms(2);
    let vs = uniforms(3);
    let wi = DVec3::new(0.3, -0.5, 0.8).normalize();
    let mut group = c.benchmark_group("phase_sampler");
    group.throughput(Throughput::Elements(BATCH as u64));
    for (name, col) in &tables {
        let s = PhaseSampler::new(col).unwrap();
        group.bench_function(format!("{name}/sample_theta"), |b| {
            b.iter(|| {
                black_box(&us)
                    .iter()
                    .map(|&u| {
                        let (t, q) = s.sample_theta(u);
                        t + q
                    })
                    .sum::<f64>()
            })
        });
        group.bench_function(format!("{name}/sample_direction"), |b| {
            b.iter(|| {
                let mut acc = 0.0;
                for (&u, &v) in black_box(&us).iter().zip(&vs) {
                    let d = s.sample(wi, [u, v]).unwrap();
                    acc += d.wo.x + d.weight;
                }
                acc
            })
        });
        let uniform = UniformSphere::new(col);
        group.bench_function(format!("{name}/uniform_sphere_direction"), |b| {
            b.iter(|| {
                let mut acc = 0.0;
                for (&u, &v) in black_box(&us).iter().zip(&vs) {
                    let d = uniform.sample(wi, [u, v]).unwrap();
                    acc += d.wo.x + d.weight;
                }
                acc
            })
        });
    }
    let hg = HenyeyGreenstein::new(0.85).unwrap();
    group.bench_function("henyey_greenstein_direction", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (&u, &v) in black_box(&us).iter().zip(&vs) {
                let d = hg.sample(wi, [u, v]).unwrap();
                acc += d.wo.x + d.weight;
            }
            acc
        })
    });
    group.finish();
}

criterion_group!(benches, inverse_cdf, phase_sampler);
criterion_main!(benches);
