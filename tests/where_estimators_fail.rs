//! Where the volume estimators fail, and where they do not, each measured here with a fixed
//! seed and asserted both ways, with MCNP's relative variance of the variance (VOV, limit 0.1)
//! as the flag. Slab of optical depth τ, sun at μ₀ = 0.5, view μ = 0.9 unless stated.
//!
//! VOV flags heavy tails (an estimator whose standard error cannot be trusted), not bias: a
//! biased estimator with light tails passes it, which is why the paper's cut is asserted by
//! its mean.

use std::sync::Arc;

use droplet::sampling::phase_sampler::PhaseSampler;
use droplet::volume::Phase;
use droplet::volume::estimate::{Estimate, VOV_LIMIT};
use droplet::volume::path::{PathTracer, Weighting};
use droplet::volume::slab::{Illumination, Integrator, SlabSpec};

fn spec(albedo: f64, tau: f64, phase: Phase, tracer: PathTracer, n: u64, seed: u64) -> SlabSpec {
    let mut s = SlabSpec {
        albedo,
        optical_depth: tau,
        phase,
        mu0: 0.5,
        view_mu: 0.9,
        ..SlabSpec::default()
    };
    s.integrator = Integrator::Path(tracer);
    s.samples = n;
    s.seed = seed;
    s
}

fn up(s: &SlabSpec, truncate: Option<f64>) -> Estimate<1> {
    s.radiance_only(true, truncate, &|_| {}).unwrap()
}

fn show(name: &str, e: &Estimate<1>) {
    println!(
        "{name}: {:.6} ± {:.2e} ({:.1} %), VOV {:.4}",
        e.mean[0],
        e.stderr[0],
        100.0 * e.stderr[0] / e.mean[0],
        e.vov[0]
    );
}

/// The 500 µm Mie table at 550 nm with the sun's disc (monodisperse).
fn rain() -> Phase {
    let t =
        droplet::table::mie_water_table(500.0, &[550.0], 1e-3, droplet::table::SunProfile::Uniform)
            .unwrap();
    Phase::Table(Arc::new(PhaseSampler::new(&t.columns[0]).unwrap()))
}

/// The exact (untruncated) diffraction peak, 10⁵ paths, radiance up, τ = 2, ω = 1 (a
/// cheaper version of the 4·10⁵-path target, monodisperse table). Measured (seed
/// 11): truncated at 1° 0.016656 ± 2.0 %, VOV 0.002; exact and unguided 0.009446 ± 2.1 %,
/// VOV 0.003 — 43 % low, and neither the standard error nor the VOV shows it: the missing
/// light is in paths that reach the peak around the sun by chance, too rare to have been
/// drawn once. Sun-guided with ε = 0.1: 0.015768 ± 3.4 %, VOV 0.013, within 3σ + 1 % of
/// the truncated value; ε = 0.5: 0.012068 ± 8.5 %, VOV 0.12 (flagged: the factor 1/(1 − ε)
/// on every phase-drawn event compounds over a long path). The truncated answer is itself
/// insensitive to the cone (0.5°/1°/2° within 0.3 % at 4·10⁵ paths on the rain table).
#[test]
fn exact_peak_is_low_and_unflagged_unless_guided() {
    let n = 100_000;
    let plain = spec(1.0, 2.0, rain(), PathTracer::default(), n, 11);
    let exact = up(&plain, None);
    let truncated = up(&plain, Some(1f64.to_radians()));
    let guided = |eps: f64| {
        let tracer = PathTracer {
            sun_guiding: eps,
            ..PathTracer::default()
        };
        up(&spec(1.0, 2.0, rain(), tracer, n, 11), None)
    };
    let (g1, g5) = (guided(0.1), guided(0.5));
    for (name, e) in [
        ("exact", &exact),
        ("truncated", &truncated),
        ("0.1", &g1),
        ("0.5", &g5),
    ] {
        show(name, e);
    }
    let t = truncated.mean[0];
    assert!(truncated.vov[0] < VOV_LIMIT);
    // The failure VOV cannot see: > 20 % low (≫ 3σ) with a VOV under the limit.
    assert!(exact.mean[0] < 0.8 * t && exact.vov[0] < VOV_LIMIT);
    assert!(t - exact.mean[0] > 10.0 * exact.stderr[0].hypot(truncated.stderr[0]));
    // Guided at 0.1: within 3σ + 1 % of the truncated estimate, error under 5 %, VOV passes.
    assert!((t - g1.mean[0]).abs() <= 3.0 * g1.stderr[0].hypot(truncated.stderr[0]) + 0.01 * t);
    assert!(g1.stderr[0] < 0.05 * g1.mean[0] && g1.vov[0] < VOV_LIMIT);
    // Too much guiding is heavy-tailed, and VOV flags it.
    assert!(g5.vov[0] > VOV_LIMIT, "{}", g5.vov[0]);
}

/// The corrected light bias (unbiased in the mean) under the planar light, no NEE, ω = 0.99,
/// τ = 4, HG 0.5, 10⁵ paths. Measured (seed 5): b = 0 0.158528 ± 0.3 %, VOV 0.00002;
/// b = 0.5 0.149826 ± 1.7 %, VOV 0.078; b = 0.75 0.190340 ± 19 %, VOV 0.62. The weight
/// p/((1 − b) p + b lobe) ≤ 1/(1 − b) per event compounds over the ~1/(1 − ω) events of a
/// path: the variance is infinite once (1 − b)⁻¹ ω exceeds what the path-length tail allows,
/// and VOV flags it at b = 0.75 (at b = 0.5 it is just under the limit at this n).
#[test]
fn corrected_light_bias_is_heavy_tailed_at_high_albedo() {
    let n = 100_000;
    let run = |b: f64| {
        let t = PathTracer {
            next_event: false,
            light_bias: b,
            correct_light_bias: true,
            ..PathTracer::default()
        };
        let mut s = spec(0.99, 4.0, Phase::hg(0.5).unwrap(), t, n, 5);
        s.illumination = Illumination::Diffuse;
        up(&s, None)
    };
    let (b0, b5, b75) = (run(0.0), run(0.5), run(0.75));
    for (name, e) in [("b = 0", &b0), ("b = 0.5", &b5), ("b = 0.75", &b75)] {
        show(name, e);
    }
    assert!(b0.vov[0] < 1e-3);
    assert!(b5.vov[0] > 100.0 * b0.vov[0]);
    assert!(b75.vov[0] > VOV_LIMIT);
    assert!(b75.stderr[0] > 10.0 * b0.stderr[0]);
}

/// The paper's cut at K events (and its (1/(4π))^s weight) is biased, with light tails: VOV
/// passes it, the mean does not. Planar light, ω = 0.9, τ = 1, HG 0.5, 10⁵ paths (seed 5):
/// unbiased (light only, no NEE) 0.047786 ± 0.7 %; K = 1 0.014447 (−70 %), K = 4 with the
/// weight 0.001236 (−97 %), both VOV 0.0002.
#[test]
fn paper_cut_is_biased_and_vov_cannot_tell() {
    let n = 100_000;
    let run = |t: PathTracer| {
        let mut s = spec(0.9, 1.0, Phase::hg(0.5).unwrap(), t, n, 5);
        s.illumination = Illumination::Diffuse;
        up(&s, None)
    };
    let truth = run(PathTracer {
        next_event: false,
        ..PathTracer::default()
    });
    let k1 = run(PathTracer::paper(1, Weighting::Unbiased, 0.0).unwrap());
    let k4 = run(PathTracer::paper(4, Weighting::PaperEvents, 0.0).unwrap());
    for (name, e) in [("unbiased", &truth), ("K = 1", &k1), ("K = 4, events", &k4)] {
        show(name, e);
        assert!(e.vov[0] < VOV_LIMIT);
    }
    assert!(k1.mean[0] < 0.4 * truth.mean[0]);
    assert!(k4.mean[0] < 0.05 * truth.mean[0]);
}
