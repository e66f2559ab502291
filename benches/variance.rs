//! Time per sample of the estimators the variance study compares, on a 500 µm Mie table with
//! the sun's disc at 550 nm: naive uniform-sphere sampling and the table's importance
//! sampler, one direction and weight per iteration, one thread. (`droplet variance` gives
//! the variances; efficiency = 1/(variance × time).)
//!
//! Run: `cargo bench --bench variance`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use droplet::sampling::DirectionSampler;
use droplet::sampling::phase_sampler::PhaseSampler;
use droplet::sampling::sphere::UniformSphere;
use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

fn samplers(c: &mut Criterion) {
    let t =
        droplet::table::mie_water_table(500.0, &[550.0], 1e-3, droplet::table::SunProfile::Uniform)
            .unwrap();
    let col = t.columns[0].clone();
    let importance = PhaseSampler::new(&col).unwrap();
    let naive = UniformSphere::new(col);
    let mut group = c.benchmark_group("variance_samplers");
    let mut rng = Pcg64Mcg::seed_from_u64(1);
    group.bench_function("naive", |b| {
        b.iter(|| black_box(naive.sample(DVec3::Z, [rng.random(), rng.random()])))
    });
    group.bench_function("importance", |b| {
        b.iter(|| black_box(importance.sample(DVec3::Z, [rng.random(), rng.random()])))
    });
    group.finish();
}

criterion_group!(benches, samplers);
criterion_main!(benches);
