//! The current droplet code against DISORT's recorded numbers
//! (validation/peers/disort_slab.json, written by validation/peers/disort_slab.py with
//! CDISORT 2.1.3 through pydisort, 64 streams): five finite slabs, isotropic and
//! Henyey–Greenstein (g = 0.7, 0.5, −0.3, the HG ones seen at φ = 90°), R, T and the
//! radiances leaving the top and the bottom. No Python here.
//!
//! Two checks a case:
//! * the tests' own adding–doubling solver (tests/common) against DISORT, two independent
//!   deterministic methods: within 10⁻⁶ absolute on R and T and 10⁻⁵ relative on the
//!   radiances (measured: ≤ 9·10⁻⁸ and ≤ 10⁻⁷; the solver's thin-layer start is good to
//!   ~10⁻⁷, DISORT's radiances are without its intensity correction, which at 64 streams
//!   and these mild phase functions moves nothing at that level);
//! * droplet's photon tracer (R, T) and camera path tracer (radiances) now, 100 000 samples,
//!   within 3 standard errors of DISORT.

mod common;

use std::path::PathBuf;

use common::adding_doubling::{Problem, solve_slab};
use droplet::sampling::DirectionSampler;
use droplet::volume::Phase;
use droplet::volume::slab::SlabSpec;
use glam::DVec3;
use serde_json::Value;

fn recorded() -> Value {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("validation/peers/disort_slab.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn droplet_and_adding_doubling_agree_with_disort() {
    let doc = recorded();
    let cases = doc["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 5);
    for (k, c) in cases.iter().enumerate() {
        let f = |key: &str| c[key].as_f64().unwrap();
        let name = c["name"].as_str().unwrap();
        let phase = match c["phase"].as_str().unwrap() {
            "isotropic" => Phase::Isotropic,
            _ => Phase::hg(f("g")).unwrap(),
        };
        let (omega, tau, mu0, mu) = (f("omega"), f("tau"), f("mu0"), f("mu"));
        let phi = f("phi_deg").to_radians();
        let p = |cos: f64| {
            let s = (1.0 - cos * cos).max(0.0).sqrt();
            phase.eval(DVec3::Z, DVec3::new(s, 0.0, cos))
        };
        let ad = solve_slab(&Problem {
            albedo: omega,
            tau,
            mu0,
            view_mu: mu,
            azimuth: phi,
            phase: &p,
            nodes: 24,
            modes: if phi == 0.0 { 1 } else { 48 },
        });
        let mut s = SlabSpec {
            albedo: omega,
            optical_depth: tau,
            phase: phase.clone(),
            mu0,
            view_mu: mu,
            ..SlabSpec::default()
        };
        s.azimuth_rad = phi;
        s.samples = 100_000;
        s.seed = 700 + k as u64;
        let r = s.run(&|_| {}).unwrap();
        let rows = [
            (
                "R",
                f("reflectance"),
                ad.reflectance,
                r.reflectance,
                r.stderr.reflectance,
                false,
            ),
            (
                "T",
                f("transmittance"),
                ad.transmittance,
                r.transmittance,
                r.stderr.transmittance,
                false,
            ),
            (
                "L up",
                f("radiance_up"),
                ad.radiance_up,
                r.radiance_up,
                r.stderr.radiance_up,
                true,
            ),
            (
                "L down",
                f("radiance_down"),
                ad.radiance_down,
                r.radiance_down,
                r.stderr.radiance_down,
                true,
            ),
        ];
        for (what, disort, ad, mc, se, relative) in rows {
            let tol = if relative { 1e-5 * disort } else { 1e-6 };
            println!(
                "{name} {what}: DISORT {disort:.6}, adding–doubling {ad:.6} ({:+.1e}), \
                 droplet {mc:.6} ± {se:.1e} ({:+.2} σ)",
                ad - disort,
                (mc - disort) / se
            );
            assert!(
                (ad - disort).abs() <= tol,
                "{name} {what}: AD {ad} vs DISORT {disort}"
            );
            assert!(
                (mc - disort).abs() <= 3.0 * se,
                "{name} {what}: droplet {mc} ± {se} vs DISORT {disort}"
            );
        }
    }
}
