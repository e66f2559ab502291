//! A droplet table and an importance-sampled estimate checked against quadrature.
//!
//! Builds the Lorenz–Mie table of a 10 µm water drop at 550 nm (adaptive grid, tolerance
//! 10⁻³), draws scattered directions from it with the exact inverse-CDF sampler, and
//! estimates two integrals over the sphere: the mean cosine g = ∫ p cos θ dΩ and the share of
//! light scattered into the primary-bow window 135°–145°. Each estimate is compared with the
//! same integral of the table by quadrature, and with naive (uniform-sphere) sampling at the
//! same sample count.
//!
//! Run: `cargo run --release --example table_sampling`

use std::f64::consts::PI;

use droplet::sampling::DirectionSampler;
use droplet::sampling::chi2::{sample_stream, unit_f64};
use droplet::sampling::phase_sampler::PhaseSampler;
use droplet::sampling::sphere::{UniformSphere, scattering_angle};
use droplet::table::{SunProfile, mie_water_table};
use glam::DVec3;
use rand::RngCore;

const SAMPLES: u64 = 200_000;
const BOW_DEG: (f64, f64) = (135.0, 145.0);

fn main() -> droplet::Result<()> {
    let table = mie_water_table(10.0, &[550.0], 1e-3, SunProfile::Point)?;
    let column = &table.columns[0];
    println!(
        "table: 10 µm, 550 nm, {} grid points, Q_sca = {:.5}, g = {:.6}",
        column.theta_rad.len(),
        column.q_sca,
        column.g
    );
    let importance = PhaseSampler::new(column)?;
    let naive = UniformSphere::new(&importance);

    // Quadrature of the table's own interpolant over the bow window (Simpson, 2000 panels;
    // the interpolant is piecewise linear, so this is exact to ~1e-9 of the window).
    let (lo, hi) = (BOW_DEG.0.to_radians(), BOW_DEG.1.to_radians());
    let panels = 2000;
    let h = (hi - lo) / panels as f64;
    let f = |t: f64| 2.0 * PI * column.phase(t) * t.sin();
    let bow_quadrature = (0..=panels)
        .map(|i| {
            let c = if i == 0 || i == panels {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            c * f(lo + i as f64 * h)
        })
        .sum::<f64>()
        * h
        / 3.0;

    let wi = DVec3::Z;
    for (name, sampler) in [
        ("importance", &importance as &dyn DirectionSampler),
        ("naive", &naive as &dyn DirectionSampler),
    ] {
        let (g, bow) = estimate(sampler, wi, lo, hi);
        println!(
            "{name:>10}: g = {:.6} ± {:.1e} (table {:.6}), bow share = {:.6} ± {:.1e} (quadrature {:.6})",
            g.0, g.1, column.g, bow.0, bow.1, bow_quadrature
        );
        // 4 standard errors: the two checks together pass by chance with probability > 0.9998.
        assert!((g.0 - column.g).abs() < 4.0 * g.1, "{name} g");
        assert!((bow.0 - bow_quadrature).abs() < 4.0 * bow.1, "{name} bow");
    }
    Ok(())
}

/// Mean and standard error of f/pdf · cos θ and of f/pdf · [θ in the window].
fn estimate(
    sampler: &dyn DirectionSampler,
    wi: DVec3,
    lo: f64,
    hi: f64,
) -> ((f64, f64), (f64, f64)) {
    let mut rng = sample_stream(1, 0);
    let (mut s, mut s2, mut b, mut b2) = (0.0, 0.0, 0.0, 0.0);
    for _ in 0..SAMPLES {
        let u = [unit_f64(rng.next_u64()), unit_f64(rng.next_u64())];
        let Some(d) = sampler.sample(wi, u) else {
            continue;
        };
        let theta = scattering_angle(wi, d.wo);
        let x = d.weight * theta.cos();
        let y = if (lo..hi).contains(&theta) {
            d.weight
        } else {
            0.0
        };
        s += x;
        s2 += x * x;
        b += y;
        b2 += y * y;
    }
    let n = SAMPLES as f64;
    let stats = |s: f64, s2: f64| {
        let mean = s / n;
        (mean, ((s2 / n - mean * mean).max(0.0) / (n - 1.0)).sqrt())
    };
    (stats(s, s2), stats(b, b2))
}
