//! The importance sampler of real Mie tables passes the chi-square test at α = 0.01, Šidák-
//! corrected over the tables tested here, and its eval equals its pdf (weight 1): drops of
//! 10 µm, 100 µm and 1 mm, monodisperse and with a 10 % lognormal spread, at 550 nm. The
//! spread tables and the 1 mm one average over the sun's disc (the raw 1 mm function needs
//! 10⁶ test points and is the same sampler on a longer grid); their forward peaks are still
//! far narrower than a degree, which the harness's log-spaced θ cells resolve. The cells are
//! (θ, φ), 8 azimuth cells around wi, so the azimuth of the table sampler is tested on every
//! real table too, not only on the 10 µm one of tests/chi2_azimuth.rs.

use droplet::sampling::chi2::{Chi2Config, WeightCheck};
use droplet::sampling::phase_sampler::PhaseSampler;
use droplet::scatter::distribution::SizeDistribution;
use droplet::scatter::model::MieModel;
use droplet::table::{self, ColumnSource, DistributionSource, IndexSource, MonoSource, TableSpec};
use droplet::water::{IndexModel, Water};
use glam::DVec3;

/// Equal azimuth cells around wi (the sampler's φ in the frame of wi is tested with θ).
const PHI_BINS: usize = 8;

fn water() -> IndexSource {
    IndexSource::Water(Water::new(IndexModel::Iapws, 20.0).unwrap())
}

fn column(
    source: &dyn ColumnSource,
    radius: f64,
    distribution: String,
    sun_disc: bool,
) -> table::TableColumn {
    let spec = TableSpec {
        model: "mie".into(),
        radius_um: radius,
        distribution,
        wavelengths_nm: vec![550.0],
        tolerance: 1e-3,
        sun: if sun_disc {
            droplet::table::SunProfile::Uniform
        } else {
            droplet::table::SunProfile::Point
        },
        polarised: false,
    };
    table::build(&spec, source, &|| {})
        .unwrap()
        .columns
        .remove(0)
}

#[test]
fn mie_tables_pass_chi_square() {
    let mut cases: Vec<(String, table::TableColumn)> = Vec::new();
    for (radius, sun) in [(10.0, false), (100.0, false), (1000.0, true)] {
        let src = MonoSource {
            model: Box::new(MieModel),
            radius_um: radius,
            index: water(),
        };
        cases.push((
            format!("{radius} µm mono"),
            column(&src, radius, "mono".into(), sun),
        ));
    }
    for radius in [10.0, 100.0, 1000.0] {
        let dist = SizeDistribution::LogNormal {
            median_radius_um: radius,
            rel_spread: 0.1,
        };
        let radii = if radius > 500.0 { 8 } else { 16 };
        let src = DistributionSource::new(Box::new(MieModel), dist, water(), radii);
        cases.push((
            format!("{radius} µm, 10 %"),
            column(&src, radius, dist.name(), true),
        ));
    }
    let k = cases.len();
    let wi = DVec3::new(0.3, -0.5, 0.8).normalize();
    for (i, (name, col)) in cases.iter().enumerate() {
        let s = PhaseSampler::new(col).unwrap();
        let cfg = Chi2Config {
            samples: 1_000_000,
            seed: 100 + i as u64,
            sidak_tests: k,
            phi_bins: PHI_BINS,
            // Cell probabilities to 10⁻⁶ relative (the default 10⁻⁸ costs 5× the time with
            // φ cells): an error ≤ 10⁻⁶ E in a cell's expected count E ≤ 10⁶, below 10⁻³ √E,
            // adding at most Σ (10⁻⁶)² E = 10⁻⁶ to χ².
            quad_rel_tol: 1e-6,
            weight_check: WeightCheck::Equals(1.0),
            ..Chi2Config::new(wi)
        };
        let r = cfg.run(&s).unwrap();
        println!(
            "{name}: {} points, χ² = {:.1} / {} dof, p = {:.3}, eval/pdf deviation {:.1e}",
            col.theta_rad.len(),
            r.statistic,
            r.dof,
            r.p_value,
            r.eval_pdf_max_rel_diff
        );
        assert!(r.pass, "{name}: {r:?}");
        assert!(r.eval_pdf_max_rel_diff < 1e-9, "{name}");
        // Every φ cell holds its share N/8 (binomial σ ≈ 331 at N = 10⁶): an azimuth drawn
        // over part of the circle empties cells, one off by a constant shifts them.
        for phi in 0..PHI_BINS {
            let n: u64 = r.observed.iter().skip(phi).step_by(PHI_BINS).sum();
            let want = (cfg.samples / PHI_BINS) as f64;
            assert!(
                (n as f64 - want).abs() < 5.0 * 331.0,
                "{name}: φ cell {phi}: {n}"
            );
        }
    }
}
