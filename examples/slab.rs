//! A slab estimate against a published answer: van de Hulst's slab (ω = 0.8, τ = 2,
//! isotropic scattering, the sun overhead, seen at μ = 0.5). His Table 12 (Multiple Light
//! Scattering, 1980) gives the reflection function R = 0.28616, so the radiance leaving the
//! top is L/E⊥ = R/π. The unbiased path tracer (delta tracking, next-event estimation,
//! Russian roulette) estimates it, with its standard error.
//!
//! Run: `cargo run --release --example slab`

use droplet::volume::Phase;
use droplet::volume::slab::SlabSpec;

fn main() -> droplet::Result<()> {
    let mut spec = SlabSpec {
        albedo: 0.8,
        optical_depth: 2.0,
        phase: Phase::Isotropic,
        mu0: 1.0,
        view_mu: 0.5,
        ..SlabSpec::default()
    };
    spec.samples = 100_000;
    let r = spec.run(&|_| {})?;
    let exact = 0.28616 / std::f64::consts::PI;
    let z = (r.radiance_up - exact) / r.stderr.radiance_up;
    println!(
        "radiance up = {:.5} ± {:.1e} against van de Hulst's {exact:.5} ({z:+.1} σ)",
        r.radiance_up, r.stderr.radiance_up
    );
    println!(
        "R = {:.4} ± {:.1e}, T = {:.4} ± {:.1e}, A = {:.4} ± {:.1e} (photon tracer)",
        r.reflectance,
        r.stderr.reflectance,
        r.transmittance,
        r.stderr.transmittance,
        r.absorbed,
        r.stderr.absorbed
    );
    // 3 standard errors, plus the table's rounding (5 digits, ±5e-6 in R).
    assert!(
        (r.radiance_up - exact).abs() < 3.0 * r.stderr.radiance_up + 5e-6 / std::f64::consts::PI
    );
    Ok(())
}
