//! Finite slabs against an independent reference: the photon tracer's R and T and the
//! camera path tracer's radiances leaving the top and the bottom, for isotropic,
//! Henyey–Greenstein and Mie-table phase functions, against the adding–doubling solver in
//! tests/common (its own check: energy conservation at ω = 1, the single-scattering limit,
//! and two quadrature orders agreeing).
//!
//! A finite slab is what sees a wrong free-flight length: R + T + A = 1 holds for any
//! density, and a semi-infinite slab is scale-invariant, but a flight density 1.5 times too
//! large makes a τ = 1 slab behave like τ = 1.5. Radiances are compared at φ = π/2 for the
//! anisotropic phases, where an azimuth drawn over half its range moves them.
//!
//! Monte Carlo results are accepted within 3 standard errors (fixed seeds) plus the solver's
//! error bound, twice the difference between 16 and 24 Gauss nodes per hemisphere.

mod common;

use std::f64::consts::PI;
use std::sync::Arc;

use common::adding_doubling::{Problem, SlabAnswer, solve_slab};
use droplet::sampling::DirectionSampler;
use droplet::sampling::phase_sampler::PhaseSampler;
use droplet::volume::Phase;
use droplet::volume::slab::{SlabResult, SlabSpec};
use glam::DVec3;

struct Case {
    name: &'static str,
    albedo: f64,
    tau: f64,
    mu0: f64,
    mu: f64,
    azimuth: f64,
    phase: Phase,
}

/// p(cos Θ) of a Phase (through its own eval, as the tracer sees it).
fn phase_of(phase: &Phase) -> impl Fn(f64) -> f64 + '_ {
    move |c: f64| {
        let s = (1.0 - c * c).max(0.0).sqrt();
        phase.eval(DVec3::Z, DVec3::new(s, 0.0, c))
    }
}

fn reference(c: &Case, nodes: usize, modes: usize) -> SlabAnswer {
    let p = phase_of(&c.phase);
    solve_slab(&Problem {
        albedo: c.albedo,
        tau: c.tau,
        mu0: c.mu0,
        view_mu: c.mu,
        azimuth: c.azimuth,
        phase: &p,
        nodes,
        modes,
    })
}

fn mie_small() -> Phase {
    // 0.5 µm water drops at 550 nm: a real table, g ≈ 0.8, forward peak ~10° wide.
    let t = droplet::table::mie_water_table(0.5, &[550.0], 1e-3, droplet::table::SunProfile::Point)
        .unwrap();
    Phase::Table(Arc::new(PhaseSampler::new(&t.columns[0]).unwrap()))
}

fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "isotropic ω 0.9 τ 1",
            albedo: 0.9,
            tau: 1.0,
            mu0: 0.6,
            mu: 0.5,
            azimuth: 0.0,
            phase: Phase::Isotropic,
        },
        Case {
            name: "HG 0.7 ω 0.99 τ 2",
            albedo: 0.99,
            tau: 2.0,
            mu0: 0.8,
            mu: 0.6,
            azimuth: 0.5 * PI,
            phase: Phase::hg(0.7).unwrap(),
        },
        Case {
            name: "Mie 0.5 µm ω 1 τ 0.5",
            albedo: 1.0,
            tau: 0.5,
            mu0: 0.5,
            mu: 0.7,
            azimuth: 0.5 * PI,
            phase: mie_small(),
        },
    ]
}

fn check(what: &str, mc: f64, se: f64, exact: f64, solver: f64) {
    let tol = 3.0 * se + solver;
    println!(
        "{what}: MC {mc:.5} ± {se:.1e} vs adding–doubling {exact:.5} (±{solver:.1e}): {:+.2} σ",
        (mc - exact) / se
    );
    assert!(
        (mc - exact).abs() <= tol,
        "{what}: {mc} ± {se} vs {exact}: |diff| {:.2e} > {tol:.2e}",
        (mc - exact).abs()
    );
}

#[test]
fn the_solver_conserves_energy_and_has_the_single_scattering_limit() {
    let iso = |_c: f64| 1.0 / (4.0 * PI);
    let base = Problem {
        albedo: 1.0,
        tau: 1.5,
        mu0: 0.7,
        view_mu: 0.4,
        azimuth: 0.0,
        phase: &iso,
        nodes: 16,
        modes: 1,
    };
    let a = solve_slab(&base);
    // The thin-layer start is exact to O(δ²) per layer, δ = 2⁻²⁴ τ: R + T = 1 to O(δτ) ≈ 10⁻⁷.
    assert!(
        (a.reflectance + a.transmittance - 1.0).abs() < 1e-6,
        "{a:?}"
    );
    // A thin slab: single scattering, L/E⊥ = ω μ₀/(4π(μ₀+μ)) (1 − e^{−τ(1/μ₀+1/μ)}); double
    // scattering adds a relative O(ωτ ln(1/τ)) ≈ 10⁻⁵ at τ = 10⁻⁶.
    let thin = Problem {
        albedo: 0.5,
        tau: 1e-6,
        ..base
    };
    let a = solve_slab(&thin);
    let l =
        0.5 * 0.7 / (4.0 * PI * (0.7 + 0.4)) * (1.0 - (-1e-6f64 * (1.0 / 0.7 + 1.0 / 0.4)).exp());
    assert!(
        (a.radiance_up / l - 1.0).abs() < 1e-4,
        "{} vs {l}",
        a.radiance_up
    );
    // The library's closed form for isotropic single scattering is an independent check of
    // the fluxes at small τ.
    let r1 = droplet::volume::reference::single_reflectance_isotropic(0.5, 1e-6, 0.7).unwrap();
    assert!(
        (a.reflectance / r1 - 1.0).abs() < 1e-3,
        "{} vs {r1}",
        a.reflectance
    );
}

#[test]
fn finite_slabs_match_adding_doubling() {
    for (k, c) in cases().into_iter().enumerate() {
        let modes = if c.azimuth == 0.0 && matches!(c.phase, Phase::Isotropic) {
            1
        } else {
            48
        };
        let fine = reference(&c, 24, modes);
        let coarse = reference(&c, 16, modes);
        let err = |a: f64, b: f64| 2.0 * (a - b).abs() + 1e-6;
        let mut s = SlabSpec {
            albedo: c.albedo,
            optical_depth: c.tau,
            phase: c.phase.clone(),
            mu0: c.mu0,
            view_mu: c.mu,
            ..SlabSpec::default()
        };
        s.azimuth_rad = c.azimuth;
        s.samples = 100_000;
        s.seed = 90 + k as u64;
        let r: SlabResult = s.run(&|_| {}).unwrap();
        let n = c.name;
        check(
            &format!("{n}: R"),
            r.reflectance,
            r.stderr.reflectance,
            fine.reflectance,
            err(fine.reflectance, coarse.reflectance),
        );
        check(
            &format!("{n}: T"),
            r.transmittance,
            r.stderr.transmittance,
            fine.transmittance,
            err(fine.transmittance, coarse.transmittance),
        );
        check(
            &format!("{n}: L up"),
            r.radiance_up,
            r.stderr.radiance_up,
            fine.radiance_up,
            err(fine.radiance_up, coarse.radiance_up),
        );
        check(
            &format!("{n}: L down"),
            r.radiance_down,
            r.stderr.radiance_down,
            fine.radiance_down,
            err(fine.radiance_down, coarse.radiance_down),
        );
    }
}
