//! Every droplet model on the same job: a = 500 µm, 550 nm (water, IAPWS 20 °C), 3600
//! angles over [0°, 180°], so that speed can be charted against accuracy. ray-mc is also
//! measured as rays per second on every core. The size sums: the same wavelength and 3601
//! angles (every 0.05°) over 16 radii of a 10 % lognormal distribution around 500 µm, the
//! job of a size-averaged table column, for Mie and the ray models at P = 3 (what a bow
//! needs) and P = 10 (the default).
//!
//! Run: `cargo bench --bench models`.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use droplet::scatter::airy::AiryModel;
use droplet::scatter::debye::Debye;
use droplet::scatter::distribution::SizeDistribution;
use droplet::scatter::geometric::{Geometric, GeometricInterference, GeometricTerms};
use droplet::scatter::model::{Droplet, MieModel, ScatteringModel};
use droplet::scatter::ray_mc::{Polarisation, RayMc};
use droplet::scatter::size_sum::SizeJob;
use droplet::water::{IndexModel, Water};

fn drop() -> Droplet {
    let m = Water::new(IndexModel::Iapws, 20.0)
        .unwrap()
        .index(550.0)
        .unwrap();
    Droplet::new(500.0, 550.0, m).unwrap()
}

fn models(c: &mut Criterion) {
    let d = drop();
    let theta: Vec<f64> = (0..3600)
        .map(|i| std::f64::consts::PI * i as f64 / 3599.0)
        .collect();
    let list: Vec<Box<dyn ScatteringModel>> = vec![
        Box::new(MieModel),
        Box::new(Debye::new(2).unwrap()),
        Box::new(AiryModel::new(10).unwrap()),
        Box::new(Geometric::new(10, GeometricTerms::ALL).unwrap()),
        Box::new(GeometricInterference::new(10, GeometricTerms::ALL).unwrap()),
    ];
    let mut group = c.benchmark_group("models_3600_angles");
    group.sample_size(10);
    group.throughput(Throughput::Elements(theta.len() as u64));
    for m in &list {
        group.bench_function(BenchmarkId::from_parameter(m.name()), |b| {
            b.iter(|| black_box(m.intensities(&d, &theta).unwrap()))
        });
    }
    group.finish();
}

fn ray_mc(c: &mut Criterion) {
    let d = drop();
    let rays = 2_000_000u64;
    let mut group = c.benchmark_group("ray_mc");
    group.sample_size(10);
    group.throughput(Throughput::Elements(rays));
    let r = RayMc::new(rays, 3600, 1, Polarisation::Unpolarised).unwrap();
    group.bench_function("rays_all_cores", |b| {
        b.iter(|| black_box(r.run(&d).unwrap()))
    });
    group.finish();
}

fn size_sums(c: &mut Criterion) {
    let m = drop().m();
    let quad = SizeDistribution::parse("lognormal:0.1", 500.0)
        .unwrap()
        .quadrature(16)
        .unwrap();
    let theta: Vec<f64> = (0..=3600)
        .map(|i| std::f64::consts::PI * i as f64 / 3600.0)
        .collect();
    let list: Vec<(&str, Box<dyn ScatteringModel>)> = vec![
        ("mie", Box::new(MieModel)),
        (
            "geometric_p3",
            Box::new(Geometric::new(3, GeometricTerms::ALL).unwrap()),
        ),
        (
            "geometric_p10",
            Box::new(Geometric::new(10, GeometricTerms::ALL).unwrap()),
        ),
        ("airy_p3", Box::new(AiryModel::new(3).unwrap())),
        ("airy_p10", Box::new(AiryModel::new(10).unwrap())),
    ];
    let mut group = c.benchmark_group("size_sum_16_radii_3601_angles");
    group.sample_size(10);
    group.throughput(Throughput::Elements(theta.len() as u64));
    for (name, model) in &list {
        group.bench_function(BenchmarkId::from_parameter(name), |b| {
            b.iter(|| {
                black_box(
                    model
                        .size_sum(&SizeJob {
                            radii_um: quad.radii_um(),
                            weights: quad.weights(),
                            wavelength_nm: 550.0,
                            m,
                            theta_rad: Some(&theta),
                        })
                        .unwrap(),
                )
            })
        });
    }
    // One radius of the same job, for the cost of the other 15.
    for (name, model) in &list[1..3] {
        group.bench_function(BenchmarkId::new("one_radius", name), |b| {
            b.iter(|| {
                black_box(
                    model
                        .size_sum(&SizeJob {
                            radii_um: &[500.0],
                            weights: &[1.0],
                            wavelength_nm: 550.0,
                            m,
                            theta_rad: Some(&theta),
                        })
                        .unwrap(),
                )
            })
        });
    }
    group.finish();
}

criterion_group!(benches, models, ray_mc, size_sums);
criterion_main!(benches);
