//! Value stability: fixed seeds give pinned numbers, so an accidental change of a random
//! stream (a reordered draw, a new seeding rule, a moved generator) is caught even when every
//! statistical test still passes. The numbers below were printed by this file's code at the
//! commit that added it; a deliberate change of stream must update them and say why in its
//! commit.
//!
//! Tolerance: 1e-12 relative. A change of stream moves these estimates by about their standard
//! error (1e-3 to 1e-1 relative at these sample counts); a harmless re-association of a
//! floating-point sum moves them by ~1e-15. Counts are compared exactly.

use droplet::sampling::DirectionSampler;
use droplet::sampling::chi2::{Chi2Config, sample_stream, unit_f64};
use droplet::sampling::phase_sampler::PhaseSampler;
use droplet::sampling::sphere::HenyeyGreenstein;
use droplet::scatter::model::Droplet;
use droplet::scatter::ray_mc::{Polarisation, RayMc};
use droplet::table::TableColumn;
use droplet::volume::grid::CloudSpec;
use droplet::volume::optics::Phase;
use droplet::volume::slab::SlabSpec;
use glam::DVec3;
use num_complex::Complex64;
use rand::RngCore;

fn close(name: &str, got: f64, pinned: f64) {
    let rel = (got - pinned).abs() / pinned.abs().max(1e-300);
    assert!(
        rel <= 1e-12,
        "{name}: {got:.16e} against the pinned {pinned:.16e} (relative {rel:.1e}): a random stream changed"
    );
}

#[test]
fn sample_streams_are_pinned() {
    let mut a = sample_stream(7, 0);
    let mut b = sample_stream(7, 1);
    let got = [a.next_u64(), a.next_u64(), b.next_u64()];
    println!("streams {got:?} {:.16e}", unit_f64(got[0]));
    assert_eq!(got, PINNED_STREAMS);
    close("unit_f64", unit_f64(got[0]), PINNED_UNIT);
}

#[test]
fn ray_mc_is_pinned() {
    let drop = Droplet::new(500.0, 550.0, Complex64::new(1.333, 0.0)).unwrap();
    let r = RayMc::new(20_000, 90, 7, Polarisation::Unpolarised)
        .unwrap()
        .run(&drop)
        .unwrap();
    let picked = [r.counts[0], r.counts[10], r.counts[45], r.counts[89]];
    println!("ray_mc {picked:?} {:.16e}", r.mean_cos);
    assert_eq!(picked, PINNED_RAY_MC_COUNTS);
    close("ray_mc mean cos", r.mean_cos, PINNED_RAY_MC_MEAN_COS);
}

#[test]
fn henyey_greenstein_sampler_is_pinned() {
    let hg = HenyeyGreenstein::new(0.7).unwrap();
    let mut rng = sample_stream(3, 5);
    let wi = DVec3::new(0.3, -0.4, 0.866_025_403_784_438_6).normalize();
    let mut sum = DVec3::ZERO;
    for _ in 0..1000 {
        let u = [unit_f64(rng.next_u64()), unit_f64(rng.next_u64())];
        sum += hg.sample(wi, u).unwrap().wo;
    }
    println!("hg {:.16e} {:.16e} {:.16e}", sum.x, sum.y, sum.z);
    close("hg x", sum.x, PINNED_HG[0]);
    close("hg y", sum.y, PINNED_HG[1]);
    close("hg z", sum.z, PINNED_HG[2]);
}

/// A tabulated HG(0.8) column on 361 points, drawn by the table sampler with one stream.
#[test]
fn table_sampler_is_pinned() {
    let theta: Vec<f64> = (0..=360)
        .map(|i| std::f64::consts::PI * i as f64 / 360.0)
        .collect();
    let hg = HenyeyGreenstein::new(0.8).unwrap();
    let p: Vec<f64> = theta
        .iter()
        .map(|&t| droplet::sampling::sphere::PhaseFunction::phase(&hg, t))
        .collect();
    let column = TableColumn::phase_only(550.0, theta, p, 1.0);
    let sampler = PhaseSampler::new(&column).unwrap();
    let mut rng = sample_stream(9, 2);
    let wi = DVec3::new(-0.2, 0.5, 0.3).normalize();
    let (mut sum, mut weights) = (DVec3::ZERO, 0.0);
    for _ in 0..1000 {
        let u = [unit_f64(rng.next_u64()), unit_f64(rng.next_u64())];
        let s = sampler.sample(wi, u).unwrap();
        sum += s.wo;
        weights += s.weight;
    }
    println!(
        "table {:.16e} {:.16e} {:.16e} {:.16e}",
        sum.x, sum.y, sum.z, weights
    );
    close("table x", sum.x, PINNED_TABLE[0]);
    close("table y", sum.y, PINNED_TABLE[1]);
    close("table z", sum.z, PINNED_TABLE[2]);
    close("table weights", weights, PINNED_TABLE[3]);
}

#[test]
fn slab_estimator_is_pinned() {
    let mut spec = SlabSpec {
        albedo: 0.9,
        optical_depth: 1.0,
        phase: Phase::hg(0.7).unwrap(),
        mu0: 0.5,
        view_mu: 0.8,
        ..SlabSpec::default()
    };
    spec.samples = 4000;
    spec.seed = 3;
    let r = spec.run(&|_| {}).unwrap();
    println!(
        "slab {:.16e} {:.16e} {:.16e} {:.16e}",
        r.reflectance, r.transmittance, r.radiance_up, r.radiance_down
    );
    close("slab R", r.reflectance, PINNED_SLAB[0]);
    close("slab T", r.transmittance, PINNED_SLAB[1]);
    close("slab radiance up", r.radiance_up, PINNED_SLAB[2]);
    close("slab radiance down", r.radiance_down, PINNED_SLAB[3]);
}

#[test]
fn procedural_cloud_is_pinned() {
    let spec = CloudSpec {
        resolution: [24, 24, 16],
        ..CloudSpec::default()
    };
    let grid = spec.generate().unwrap();
    let values = grid.values();
    let total: f64 = values.iter().map(|&v| f64::from(v)).sum();
    let nonzero = values.iter().filter(|&&v| v > 0.0).count();
    println!("cloud {total:.16e} {nonzero}");
    assert_eq!(nonzero, PINNED_CLOUD_NONZERO);
    close("cloud total", total, PINNED_CLOUD_TOTAL);
}

#[test]
fn chi2_harness_is_pinned() {
    let hg = HenyeyGreenstein::new(0.5).unwrap();
    let config = Chi2Config {
        samples: 20_000,
        seed: 11,
        phi_bins: 4,
        ..Chi2Config::new(DVec3::Z)
    };
    let report = config.run(&hg).unwrap();
    println!("chi2 {:.16e} {}", report.statistic, report.dof);
    assert_eq!(report.dof, PINNED_CHI2_DOF);
    close("chi2 statistic", report.statistic, PINNED_CHI2_STATISTIC);
}

const PINNED_STREAMS: [u64; 3] = [
    479346271696123450,
    7155855749996694969,
    15438762330774527419,
];
const PINNED_UNIT: f64 = 0.02598541345728811;
const PINNED_RAY_MC_COUNTS: [u64; 4] = [20, 145, 7, 3152];
const PINNED_RAY_MC_MEAN_COS: f64 = 0.7718030799002957;
const PINNED_HG: [f64; 3] = [207.08670938758678, -260.70897476219403, 603.1050625732734];
const PINNED_TABLE: [f64; 4] = [
    -257.73507274550644,
    643.3946996109224,
    387.62121546886743,
    1000.136606091387,
];
const PINNED_SLAB: [f64; 4] = [
    0.18918500000000016,
    0.6064175000000004,
    0.03113381700874695,
    0.1771022108799415,
];
const PINNED_CLOUD_NONZERO: usize = 291;
const PINNED_CLOUD_TOTAL: f64 = 155.7100084736012;
const PINNED_CHI2_DOF: usize = 254;
const PINNED_CHI2_STATISTIC: f64 = 241.3397841514466;
