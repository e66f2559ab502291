//! The current droplet code against the recorded Mitsuba 3 numbers: tests/mitsuba_volpath.rs
//! and tests/mitsuba_peer.rs check the recorded renders against references, and the
//! efficiency study compares recorded droplet numbers with them; this test runs droplet's
//! slab path tracer now, on the same slabs (validation/peers/mitsuba/volpath_results.json:
//! σ_t = 1, collimated sun at μ₀, radiance at μ in the sun's azimuth, index-matched), with
//! the phase functions Mitsuba used (isotropic, HG 0.9, droplet's own rain table
//! rain.json, which rain_550nm.txt was written from).
//!
//! Cheap: 40 000 camera paths a case (~0.1–1 s), enough for droplet's standard error to be
//! of the order of Mitsuba's. The rain table's multiple-scattering cases run with the
//! forward peak truncated at 1° (the approximation the efficiency study compares). Each case must agree within 3 combined standard errors:
//! |droplet − Mitsuba| ≤ 3 √(σ_d² + σ_M²). Excluded, with their reasons in the file: the
//! case whose Mitsuba estimator has infinite variance and the float32-film diagnostic. With
//! the 17 cases kept, an exact pair fails by chance with probability ≈ 1 − 0.9973^17 ≈ 4.5 %
//! per seed; the seeds are fixed, so the outcome is reproducible.

use std::path::PathBuf;
use std::sync::Arc;

use droplet::sampling::phase_sampler::PhaseSampler;
use droplet::table::io::read_json;
use droplet::volume::slab::{Integrator, SlabSpec};
use droplet::volume::{PathTracer, Phase};
use serde_json::Value;

fn folder() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("validation/peers/mitsuba")
}

fn phase(name: &str, rain: &Phase) -> Phase {
    match name {
        "isotropic" => Phase::Isotropic,
        "table:rain_550nm" => rain.clone(),
        hg => Phase::hg(hg.strip_prefix("hg:").unwrap().parse().unwrap()).unwrap(),
    }
}

#[test]
fn droplet_now_agrees_with_recorded_mitsuba() {
    let text = std::fs::read_to_string(folder().join("volpath_results.json")).unwrap();
    let doc: Value = serde_json::from_str(&text).unwrap();
    let table = read_json(&folder().join("rain.json")).unwrap();
    let rain = Phase::Table(Arc::new(PhaseSampler::new(&table.columns[0]).unwrap()));
    let mut checked = 0;
    for (k, c) in doc["cases"].as_array().unwrap().iter().enumerate() {
        let name = c["name"].as_str().unwrap();
        if c["estimator_variance"] != "finite" || !c["diagnostic"].is_null() {
            println!("{name}: skipped (infinite variance or diagnostic)");
            continue;
        }
        let f = |key: &str| c[key].as_f64().unwrap();
        let (omega, tau, mu0, mu) = (f("omega"), f("tau"), f("mu0"), f("mu"));
        let (m, ms) = (f("mitsuba_radiance"), f("mitsuba_stderr"));
        let top = c["side"] == "top";
        // Mitsuba's max_depth 2 is single scattering (one event); −1 and 1001 are unlimited
        // (1001 events: ω^1000 < 10⁻⁴ of a path's weight).
        let tracer = match c["max_depth"].as_i64().unwrap() {
            2 => PathTracer {
                max_events: Some(1),
                ..PathTracer::default()
            },
            _ => PathTracer::default(),
        };
        // τ = 1000 stands for the half-space in the Mitsuba runs.
        let tau = if tau >= 1000.0 { f64::INFINITY } else { tau };
        let mut s = SlabSpec {
            albedo: omega,
            optical_depth: tau,
            phase: phase(c["phase"].as_str().unwrap(), &rain),
            mu0,
            view_mu: mu,
            ..SlabSpec::default()
        };
        s.integrator = Integrator::Path(tracer);
        s.samples = 40_000;
        s.seed = 500 + k as u64;
        // The rain table's multiple scattering with its diffraction peak truncated at 1°, as
        // in the efficiency study: untraced, next-event estimation through the 0.03° lobe is
        // heavy-tailed and 10⁵ paths read low with small apparent errors (README, Volumes).
        let multiple_table = c["phase"] == "table:rain_550nm" && c["max_depth"] != 2;
        let truncate = multiple_table.then(|| 1f64.to_radians());
        let e = s.radiance_only(top, truncate, &|_| {}).unwrap();
        let (d, ds) = (e.mean[0], e.stderr[0]);
        let se = ds.hypot(ms);
        println!(
            "{name}: droplet {d:.6} ± {ds:.1e}, Mitsuba {m:.6} ± {ms:.1e}: {:+.2} σ",
            (d - m) / se
        );
        assert!(
            (d - m).abs() <= 3.0 * se,
            "{name}: droplet {d} ± {ds} vs Mitsuba {m} ± {ms}"
        );
        checked += 1;
    }
    assert!(checked >= 15, "only {checked} cases checked");
}
