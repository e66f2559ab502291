//! The volume integrators against answers known in closed form or published: single
//! scattering in a slab, the van de Hulst table, the white furnace, energy conservation, the
//! paper's estimator options, spectral lanes, reproducibility and bad input.
//!
//! Every Monte Carlo comparison is at 3 standard errors of the stated sample count with a
//! fixed seed (so it cannot flake), plus the reference's own rounding where it is printed to
//! few digits.

use std::f64::consts::PI;
use std::sync::{Arc, OnceLock};

use droplet::sampling::DirectionSampler;
use droplet::sampling::phase_sampler::PhaseSampler;
use droplet::volume::estimate::estimate;
use droplet::volume::reference::SemiInfinite;
use droplet::volume::slab::{Illumination, Integrator, SlabResult, SlabSpec};
use droplet::volume::{
    Environment, Homogeneous, Lights, Optics, PathTracer, Phase, Ray, Scene, SingleScatter, Sun,
    Weighting,
};
use glam::DVec3;
use rand::Rng;

fn transport() -> &'static serde_json::Value {
    static T: OnceLock<serde_json::Value> = OnceLock::new();
    T.get_or_init(|| {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/validation/references/transport.json"
        );
        serde_json::from_str(&std::fs::read_to_string(path).expect("transport.json")).unwrap()
    })
}

/// The phase function of 1 mm water drops at 550 nm (Mie, sun disc, tolerance 1e-2): the
/// hard case of the white furnace, its forward peak ~0.02° wide.
fn mie_1mm() -> Phase {
    static P: OnceLock<Phase> = OnceLock::new();
    P.get_or_init(|| {
        let t = droplet::table::mie_water_table(
            1000.0,
            &[550.0],
            1e-2,
            droplet::table::SunProfile::Uniform,
        )
        .unwrap();
        Phase::Table(Arc::new(PhaseSampler::new(&t.columns[0]).unwrap()))
    })
    .clone()
}

fn spec(
    albedo: f64,
    tau: f64,
    phase: Phase,
    mu0: f64,
    mu: f64,
    integrator: Integrator,
) -> SlabSpec {
    SlabSpec {
        albedo,
        optical_depth: tau,
        phase,
        mu0,
        view_mu: mu,
        azimuth_rad: 0.0,
        illumination: Illumination::Collimated,
        integrator,
        samples: 100_000,
        seed: 7,
    }
}

fn run(s: &SlabSpec) -> SlabResult {
    s.run(&|_| {}).unwrap()
}

fn within(what: &str, value: f64, stderr: f64, reference: f64, extra: f64) {
    let tol = 3.0 * stderr + extra;
    if stderr > 1e-12 * value.abs() {
        let z = (value - reference) / stderr;
        println!("{what}: {value:.6} ± {stderr:.1e} vs {reference:.6}: {z:+.2} σ");
    } else {
        let d = value - reference;
        println!("{what}: {value:.6} (no variance) vs {reference:.6}: diff {d:.1e}");
    }
    assert!(
        (value - reference).abs() <= tol,
        "{what}: {value} ± {stderr} vs reference {reference}: |diff| = {:.3e} > {tol:.3e}",
        (value - reference).abs()
    );
}

/// The single-scattering closed forms of transport.json (van de Hulst; Prahl 1988 eqs.
/// 3.30–3.32), written out here independently of the library's own `reference` module.
fn single_closed_form(s: &SlabSpec) -> (f64, f64) {
    let (w, tau, mu0, mu) = (s.albedo, s.optical_depth, s.mu0, s.view_mu);
    let sun = s.sun_direction();
    let p_up = s.phase.eval(sun, s.outgoing(true));
    let p_down = s.phase.eval(sun, s.outgoing(false));
    let up = w * p_up * mu0 / (mu0 + mu) * (1.0 - (-tau * (1.0 / mu0 + 1.0 / mu)).exp());
    let down = if (mu - mu0).abs() < 1e-12 {
        w * p_down * tau / mu0 * (-tau / mu0).exp()
    } else {
        w * p_down * mu0 / (mu0 - mu) * ((-tau / mu0).exp() - (-tau / mu).exp())
    };
    (up, down)
}

#[test]
fn single_scattering_matches_the_closed_forms() {
    let check = &transport()["single_scattering_slab"]["check"];
    assert_eq!(check["reflected_radiance"].as_f64().unwrap(), 0.042336);
    let hg = Phase::hg(0.7).unwrap();
    let cases = [
        (0.8, 2.0, Phase::Isotropic, 1.0, 0.5, 0.0),
        (0.5, 0.3, Phase::Isotropic, 0.6, 0.9, 0.0),
        (0.9, 1.0, hg.clone(), 0.8, 0.4, PI),
        (0.9, 1.0, hg.clone(), 0.8, 0.4, 0.0),
        (0.95, 0.5, hg, 0.5, 0.5, 1.0),
        (1.0, 0.2, mie_1mm(), 0.7, 0.7, PI),
        (1.0, 0.2, mie_1mm(), 0.9, 0.3, 2.0),
    ];
    for (i, (w, tau, phase, mu0, mu, phi)) in cases.into_iter().enumerate() {
        for integrator in [
            SingleScatter::Marching {
                step: 0.01,
                jitter: true,
            },
            SingleScatter::FreeFlight,
        ] {
            let mut s = spec(
                w,
                tau,
                phase.clone(),
                mu0,
                mu,
                Integrator::Single(integrator),
            );
            s.azimuth_rad = phi;
            s.samples = 40_000;
            let r = run(&s);
            let (up, down) = single_closed_form(&s);
            if i == 0 {
                within("check value", up, 0.0, 0.042336, 5e-7);
            }
            let what = format!("case {i} {} {integrator:?}", phase.name());
            within(
                &format!("{what} up"),
                r.radiance_up,
                r.stderr.radiance_up,
                up,
                1e-12 * up,
            );
            within(
                &format!("{what} down"),
                r.radiance_down,
                r.stderr.radiance_down,
                down,
                1e-12 * down,
            );
        }
    }
}

#[test]
fn the_path_tracer_cut_at_one_event_is_single_scattering() {
    for phase in [Phase::Isotropic, Phase::hg(0.8).unwrap()] {
        let mut s = spec(
            0.9,
            1.5,
            phase.clone(),
            0.7,
            0.6,
            Integrator::Single(SingleScatter::Marching {
                step: 0.005,
                jitter: true,
            }),
        );
        s.azimuth_rad = 2.5;
        let march = run(&s);
        s.integrator = Integrator::Path(PathTracer {
            max_events: Some(1),
            ..PathTracer::default()
        });
        s.seed = 99;
        let path = run(&s);
        for (what, a, sa, b, sb) in [
            (
                "up",
                path.radiance_up,
                path.stderr.radiance_up,
                march.radiance_up,
                march.stderr.radiance_up,
            ),
            (
                "down",
                path.radiance_down,
                path.stderr.radiance_down,
                march.radiance_down,
                march.stderr.radiance_down,
            ),
        ] {
            let se = sa.hypot(sb);
            assert!(
                (a - b).abs() <= 3.0 * se,
                "{} {what}: path {a} vs marching {b} (σ {se})",
                phase.name()
            );
        }
    }
}

#[test]
fn van_de_hulst_table_12() {
    let v = &transport()["van_de_hulst_1980_table_12"];
    let (w, tau, mu) = (
        v["omega"].as_f64().unwrap(),
        v["tau"].as_f64().unwrap(),
        v["mu"].as_f64().unwrap(),
    );
    for (side, key) in [("top", "R"), ("bottom", "T")] {
        let mu0s = v[side]["mu0"].as_array().unwrap();
        let vals = v[side][key].as_array().unwrap();
        for (m0, val) in mu0s.iter().zip(vals) {
            let (m0, val) = (m0.as_f64().unwrap(), val.as_f64().unwrap());
            let mut s = spec(
                w,
                tau,
                Phase::Isotropic,
                m0,
                mu,
                Integrator::Path(PathTracer::default()),
            );
            s.samples = 200_000;
            let r = run(&s);
            // L = R μ₀ E⊥/π; the table's 5 decimals allow ±5e-6 in R.
            let (l, se) = if side == "top" {
                (r.radiance_up, r.stderr.radiance_up)
            } else {
                (r.radiance_down, r.stderr.radiance_down)
            };
            within(
                &format!("{side} μ0 = {m0}"),
                l,
                se,
                val * m0 / PI,
                5e-6 * m0 / PI,
            );
        }
    }
}

#[test]
fn energy_is_conserved() {
    for (w, tau, phase) in [
        (0.8, 2.0, Phase::Isotropic),
        (0.99, 1.0, Phase::hg(0.9).unwrap()),
        (0.5, 5.0, mie_1mm()),
    ] {
        let mut s = spec(
            w,
            tau,
            phase,
            0.6,
            0.5,
            Integrator::Path(PathTracer {
                russian_roulette: false,
                ..PathTracer::default()
            }),
        );
        s.samples = 20_000;
        let r = run(&s);
        // Without roulette every photon's tallies sum to its unit power.
        let sum = r.reflectance + r.transmittance + r.absorbed + r.lost;
        assert!((sum - 1.0).abs() < 1e-9, "R + T + A = {sum}");
        s.integrator = Integrator::Path(PathTracer::default());
        let r = run(&s);
        let sum = r.reflectance + r.transmittance + r.absorbed;
        // The standard error of a sum is at most the sum of the standard errors.
        let se = r.stderr.reflectance + r.stderr.transmittance + r.stderr.absorbed;
        within("R + T + A with roulette", sum, se, 1.0, 0.0);
    }
}

#[test]
fn semi_infinite_reflectance_at_normal_incidence() {
    let cases = transport()["semi_infinite_isotropic"]["cases"]
        .as_array()
        .unwrap();
    for c in cases {
        let w = c["omega"].as_f64().unwrap();
        if w == 1.0 {
            continue; // R = 1 exactly, and paths in a conservative half-space have no mean length.
        }
        let mut s = spec(
            w,
            f64::INFINITY,
            Phase::Isotropic,
            1.0,
            0.5,
            Integrator::Path(PathTracer::default()),
        );
        s.samples = 100_000;
        let r = run(&s);
        within(
            &format!("R(1), ω = {w}"),
            r.reflectance,
            r.stderr.reflectance,
            c["R_normal_incidence"].as_f64().unwrap(),
            5e-6,
        );
        // The reflected radiance at μ = 0.5: ω μ₀ H(μ) H(μ₀)/(4π(μ + μ₀)), H solved by the
        // library's reference module (itself checked against transport.json's H(1)).
        let exact = SemiInfinite::new(w).unwrap().radiance(1.0, 0.5).unwrap();
        within(
            &format!("L(0.5), ω = {w}"),
            r.radiance_up,
            r.stderr.radiance_up,
            exact,
            1e-9,
        );
        // Spherical albedo: the same medium under the diffuse planar light.
        s.illumination = Illumination::Diffuse;
        let r = run(&s);
        within(
            &format!("spherical albedo, ω = {w}"),
            r.reflectance,
            r.stderr.reflectance,
            c["spherical_albedo"].as_f64().unwrap(),
            5e-6,
        );
    }
}

/// The radiance seen along `samples` random camera rays entering a conservative medium in a
/// uniform environment of radiance 1: the white furnace. Returns (mean, stderr) of the mean
/// over lanes.
fn furnace<const N: usize>(
    density: &dyn droplet::volume::Density,
    optics: [&Optics; N],
    aim: DVec3,
    samples: u64,
    rotate: bool,
) -> (f64, f64) {
    let lights = Lights {
        environment: Some(Environment { radiance: 1.0 }),
        ..Lights::default()
    };
    let tracer = PathTracer::default();
    let e = estimate::<1, _>(samples, 3, &|_| {}, |rng| {
        // A random lane order per sample: the hero is then a uniformly random lane.
        let k = if rotate { rng.random_range(0..N) } else { 0 };
        let lanes: [&Optics; N] = std::array::from_fn(|j| optics[(j + k) % N]);
        let scene = Scene::new(density, lanes, lights);
        let dir =
            DVec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, -1.0).normalize();
        let ray = Ray::new(aim - 10.0 * dir, dir).unwrap();
        let l = tracer.radiance(&scene, ray, rng);
        [l.iter().sum::<f64>() / N as f64]
    });
    (e.mean[0], e.stderr[0])
}

#[test]
fn white_furnace_in_a_slab() {
    let slab = Homogeneous::slab(0.0, 5.0, 1.0).unwrap();
    for phase in [Phase::Isotropic, Phase::hg(0.9).unwrap(), mie_1mm()] {
        let o = Optics::new(1.0, 1.0, phase.clone()).unwrap();
        let (l, se) = furnace(&slab, [&o], DVec3::new(0.0, 0.0, 2.5), 20_000, false);
        // Each path returns exactly its weight, 1 up to the table's normalisation M^s.
        within(&format!("furnace {}", phase.name()), l, se, 1.0, 1e-6);
    }
    // Four lanes with different phase functions and extinctions: spectral MIS must keep each
    // unbiased.
    let lanes = [
        Optics::new(1.0, 1.0, Phase::Isotropic).unwrap(),
        Optics::new(0.7, 1.0, Phase::hg(0.5).unwrap()).unwrap(),
        Optics::new(1.3, 1.0, Phase::hg(0.9).unwrap()).unwrap(),
        Optics::new(1.0, 1.0, mie_1mm()).unwrap(),
    ];
    let (l, se) = furnace(
        &slab,
        [&lanes[0], &lanes[1], &lanes[2], &lanes[3]],
        DVec3::new(0.0, 0.0, 2.5),
        20_000,
        true,
    );
    within("furnace, four lanes", l, se, 1.0, 1e-6);
}

#[test]
fn spectral_lanes_are_unbiased_with_a_random_hero() {
    // A sunlit slab, four lanes with different optics: the mean over lanes (hero a random
    // lane) against the mean of four one-lane runs.
    let slab = Homogeneous::slab(0.0, 1.0, 1.0).unwrap();
    let lanes = [
        Optics::new(1.0, 0.9, Phase::Isotropic).unwrap(),
        Optics::new(0.6, 0.99, Phase::hg(0.6).unwrap()).unwrap(),
        Optics::new(1.4, 0.7, Phase::hg(-0.3).unwrap()).unwrap(),
        Optics::new(1.0, 1.0, mie_1mm()).unwrap(),
    ];
    let sun = Sun::collimated(DVec3::new(0.6, 0.0, -0.8), 1.0).unwrap();
    let lights = Lights {
        sun: Some(sun),
        ..Lights::default()
    };
    let wo = DVec3::new(-0.3, 0.2, 0.9).normalize();
    let ray = Ray::new(DVec3::new(0.0, 0.0, 1.0) + wo, -wo).unwrap();
    let tracer = PathTracer::default();
    let n = 200_000;
    let joint = estimate::<1, _>(n, 5, &|_| {}, |rng| {
        let k = rng.random_range(0..4);
        let l: [&Optics; 4] = std::array::from_fn(|j| &lanes[(j + k) % 4]);
        let scene = Scene::new(&slab, l, lights);
        [tracer.radiance(&scene, ray, rng).iter().sum::<f64>() / 4.0]
    });
    let mut sum = 0.0;
    let mut var = 0.0;
    for o in &lanes {
        let e = estimate::<1, _>(n, 6, &|_| {}, |rng| {
            let scene = Scene::new(&slab, [o], lights);
            tracer.radiance(&scene, ray, rng)
        });
        sum += e.mean[0] / 4.0;
        var += (e.stderr[0] / 4.0).powi(2);
    }
    let se = var.sqrt().hypot(joint.stderr[0]);
    assert!(
        (joint.mean[0] - sum).abs() <= 3.0 * se,
        "lanes {} vs separate {sum} (σ {se})",
        joint.mean[0]
    );
}

#[test]
fn identical_lanes_equal_one_lane() {
    let slab = Homogeneous::slab(0.0, 1.0, 1.0).unwrap();
    let o = Optics::new(1.0, 0.9, Phase::hg(0.7).unwrap()).unwrap();
    let sun = Sun::collimated(DVec3::new(0.6, 0.0, -0.8), 1.0).unwrap();
    let lights = Lights {
        sun: Some(sun),
        ..Lights::default()
    };
    let ray = Ray::new(DVec3::new(0.0, 0.0, 2.0), -DVec3::Z).unwrap();
    let one = Scene::new(&slab, [&o], lights);
    let four = Scene::new(&slab, [&o; 4], lights);
    for i in 0..200u64 {
        let mut a = droplet::sampling::chi2::sample_stream(1, i);
        let mut b = a.clone();
        let l1 = PathTracer::default().radiance(&one, ray, &mut a)[0];
        let l4 = PathTracer::default().radiance(&four, ray, &mut b);
        for v in l4 {
            assert!(
                (v - l1).abs() <= 1e-12 * l1.abs().max(1e-300),
                "{v} vs {l1}"
            );
        }
    }
}

#[test]
fn the_papers_options_measured() {
    // Semi-infinite, ω = 0.99, isotropic, the paper's diffuse planar light: the exact
    // albedo is transport.json's spherical albedo.
    let albedo = transport()["semi_infinite_isotropic"]["cases"][1]["spherical_albedo"]
        .as_f64()
        .unwrap();
    let mut s = spec(
        0.99,
        f64::INFINITY,
        Phase::Isotropic,
        1.0,
        0.5,
        Integrator::Path(PathTracer::default()),
    );
    s.illumination = Illumination::Diffuse;
    s.samples = 50_000;
    let unbiased = run(&s);
    within(
        "unbiased spherical albedo",
        unbiased.reflectance,
        unbiased.stderr.reflectance,
        albedo,
        5e-6,
    );

    // The cut loses energy, less as K grows; at K = 4 the loss is far beyond the noise.
    let mut last = 0.0;
    for k in [1, 4, 16, 64] {
        s.integrator = Integrator::Path(PathTracer::paper(k, Weighting::Unbiased, 0.0).unwrap());
        let r = run(&s);
        assert!(
            r.radiance_up > last,
            "K = {k}: {} not above {last}",
            r.radiance_up
        );
        last = r.radiance_up;
        if k <= 16 {
            assert!(
                unbiased.radiance_up - r.radiance_up
                    > 5.0 * r.stderr.radiance_up.hypot(unbiased.stderr.radiance_up)
            );
        }
    }
    // (1/(4π))^s on top of f/q: a once-scattered path is worth 1/(4π) of itself.
    s.integrator = Integrator::Path(PathTracer::paper(1, Weighting::PaperEvents, 0.0).unwrap());
    let events = run(&s);
    s.integrator = Integrator::Path(PathTracer::paper(1, Weighting::Unbiased, 0.0).unwrap());
    let plain = run(&s);
    // Zero-order light (the planar light seen directly) is absent from a semi-infinite slab,
    // so the ratio is 1/(4π) to rounding: same seed, same paths.
    assert!((events.radiance_up * 4.0 * PI / plain.radiance_up - 1.0).abs() < 1e-9);
}

#[test]
fn only_paths_reaching_the_light_agree_with_next_event_estimation() {
    // A sun with a 5° disc can be hit by escaping paths: counting only those (the paper) and
    // connecting every event to it are two unbiased estimators of the same radiance.
    let slab = Homogeneous::slab(0.0, 1.0, 1.0).unwrap();
    let o = Optics::new(1.0, 0.95, Phase::hg(0.5).unwrap()).unwrap();
    let sun = Sun::new(DVec3::new(0.3, 0.0, -1.0), 5f64.to_radians(), 1.0).unwrap();
    let lights = Lights {
        sun: Some(sun),
        ..Lights::default()
    };
    let scene = Scene::new(&slab, [&o], lights);
    let wo = DVec3::new(-0.5, 0.1, 0.8).normalize();
    let ray = Ray::new(DVec3::new(0.0, 0.0, 1.0) + wo, -wo).unwrap();
    let run =
        |t: PathTracer, n| estimate::<1, _>(n, 4, &|_| {}, |rng| t.radiance(&scene, ray, rng));
    let nee = run(PathTracer::default(), 100_000);
    let hit = run(
        PathTracer {
            next_event: false,
            ..PathTracer::default()
        },
        400_000,
    );
    let se = nee.stderr[0].hypot(hit.stderr[0]);
    println!(
        "NEE {} ± {}, light only {} ± {}",
        nee.mean[0], nee.stderr[0], hit.mean[0], hit.stderr[0]
    );
    assert!((nee.mean[0] - hit.mean[0]).abs() <= 3.0 * se);
    // And hitting is the worse estimator: the disc is a 0.6 % target.
    assert!(hit.stderr[0] > 3.0 * nee.stderr[0]);
}

#[test]
fn same_numbers_on_any_thread_count() {
    let s = {
        let mut s = spec(
            0.9,
            1.0,
            Phase::hg(0.8).unwrap(),
            0.7,
            0.5,
            Integrator::Path(PathTracer::default()),
        );
        s.samples = 10_000;
        s
    };
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let a = pool(1).install(|| run(&s));
    let b = pool(2).install(|| run(&s));
    assert_eq!(a, b);
}

#[test]
fn bad_slab_input_is_an_error() {
    let ok = spec(
        0.5,
        1.0,
        Phase::Isotropic,
        1.0,
        0.5,
        Integrator::Path(PathTracer::default()),
    );
    let bad = [
        SlabSpec {
            albedo: 1.5,
            ..ok.clone()
        },
        SlabSpec {
            albedo: -0.1,
            ..ok.clone()
        },
        SlabSpec {
            optical_depth: -1.0,
            ..ok.clone()
        },
        SlabSpec {
            mu0: 0.0,
            ..ok.clone()
        },
        SlabSpec {
            view_mu: 1.5,
            ..ok.clone()
        },
        SlabSpec {
            samples: 0,
            ..ok.clone()
        },
        SlabSpec {
            integrator: Integrator::Path(PathTracer {
                max_events: Some(0),
                ..PathTracer::default()
            }),
            ..ok.clone()
        },
        SlabSpec {
            integrator: Integrator::Single(SingleScatter::Marching {
                step: 0.0,
                jitter: true,
            }),
            ..ok.clone()
        },
    ];
    for s in bad {
        assert!(s.run(&|_| {}).is_err(), "{s:?} accepted");
    }
    assert!(PathTracer::paper(4, Weighting::PaperEvents, 1.0).is_err());
}

#[test]
fn white_furnace_in_a_cloud_grid() {
    // Delta tracking through a procedural cloud (optical diameter ~ 6 at the core).
    let cloud = droplet::volume::grid::CloudSpec {
        resolution: [32, 32, 32],
        ..Default::default()
    }
    .generate()
    .unwrap();
    for phase in [Phase::Isotropic, Phase::hg(0.9).unwrap(), mie_1mm()] {
        let o = Optics::new(4.0, 1.0, phase.clone()).unwrap();
        let (l, se) = furnace(&cloud, [&o], DVec3::new(0.0, 0.0, -0.2), 4_000, false);
        within(&format!("cloud furnace {}", phase.name()), l, se, 1.0, 1e-6);
    }
}

#[test]
fn marching_is_biased_in_a_cloud_and_free_flight_is_not() {
    // Single scattering of a sunlit cloud: free-flight sampling with ratio tracking is
    // unbiased, so it agrees with fine marching; coarse marching departs.
    let cloud = droplet::volume::grid::CloudSpec {
        resolution: [32, 32, 32],
        ..Default::default()
    }
    .generate()
    .unwrap();
    let o = Optics::new(8.0, 0.95, Phase::hg(0.6).unwrap()).unwrap();
    let lights = Lights {
        sun: Some(Sun::collimated(DVec3::new(1.0, 0.2, -0.3), 1.0).unwrap()),
        ..Lights::default()
    };
    let scene = Scene::new(&cloud, [&o], lights);
    let run = |m: SingleScatter, n: u64| {
        estimate::<1, _>(n, 11, &|_| {}, |rng| {
            // Camera rays over a small patch of the cloud's sunlit side.
            let target = DVec3::new(
                -0.2 + 0.1 * rng.random::<f64>(),
                0.1 * rng.random::<f64>(),
                -0.2,
            );
            let dir = DVec3::new(0.2, 1.0, 0.1).normalize();
            m.radiance(&scene, Ray::new(target - 3.0 * dir, dir).unwrap(), rng)
        })
    };
    let ff = run(SingleScatter::FreeFlight, 100_000);
    let fine = run(
        SingleScatter::Marching {
            step: 0.01,
            jitter: true,
        },
        4_000,
    );
    let coarse = run(
        SingleScatter::Marching {
            step: 0.25,
            jitter: true,
        },
        10_000,
    );
    let se = ff.stderr[0].hypot(fine.stderr[0]);
    // Fine marching's own bias is below its noise at this step (a cell is 0.0625 wide).
    assert!(
        (ff.mean[0] - fine.mean[0]).abs() <= 3.0 * se,
        "free flight {} vs fine marching {} (σ {se})",
        ff.mean[0],
        fine.mean[0]
    );
    let se = ff.stderr[0].hypot(coarse.stderr[0]);
    assert!(
        (ff.mean[0] - coarse.mean[0]).abs() > 5.0 * se,
        "coarse marching {} should depart from {} (σ {se})",
        coarse.mean[0],
        ff.mean[0]
    );
}

#[test]
fn marching_sees_the_background_through_a_thin_slab_at_any_step() {
    // An environment of radiance 1 seen through a slab of optical depth 1 along the ray:
    // e^{-1} exactly, whatever the step, even when no march point falls inside the slab.
    let slab = Homogeneous::slab(0.0, 1.0, 1.0).unwrap();
    let o = Optics::new(1.0, 0.5, Phase::Isotropic).unwrap();
    let lights = Lights {
        environment: Some(Environment { radiance: 1.0 }),
        ..Lights::default()
    };
    let scene = Scene::new(&slab, [&o], lights);
    let ray = Ray::new(DVec3::new(0.0, 0.0, 2.0), -DVec3::Z).unwrap();
    for step in [0.1, 0.9, 1.5, 3.0] {
        for jitter in [true, false] {
            let m = SingleScatter::Marching { step, jitter };
            for i in 0..50u64 {
                let mut rng = droplet::sampling::chi2::sample_stream(2, i);
                let l = m.radiance(&scene, ray, &mut rng)[0];
                assert!((l - (-1f64).exp()).abs() < 1e-12, "step {step}: {l}");
            }
        }
    }
}

#[test]
fn marching_ends_in_a_half_space_with_a_clear_lane() {
    let half = Homogeneous::slab(f64::NEG_INFINITY, 0.0, 1.0).unwrap();
    let clear = Optics::new(0.0, 1.0, Phase::Isotropic).unwrap();
    let murky = Optics::new(1.0, 0.9, Phase::Isotropic).unwrap();
    let lights = Lights {
        sun: Some(Sun::collimated(DVec3::new(0.0, 0.6, -0.8), 1.0).unwrap()),
        ..Lights::default()
    };
    let scene = Scene::new(&half, [&murky, &clear], lights);
    let ray = Ray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::new(0.3, 0.0, -1.0)).unwrap();
    let mut rng = droplet::sampling::chi2::sample_stream(3, 0);
    let m = SingleScatter::Marching {
        step: 0.1,
        jitter: true,
    };
    let l = m.radiance(&scene, ray, &mut rng);
    assert!(l[0] > 0.0 && l[1] == 0.0, "{l:?}");
    // And with no extinction at all.
    let empty = Homogeneous::slab(f64::NEG_INFINITY, 0.0, 0.0).unwrap();
    let scene = Scene::new(&empty, [&murky], lights);
    assert_eq!(m.radiance(&scene, ray, &mut rng), [0.0]);
}

#[test]
fn a_slab_of_zero_thickness_passes_the_diffuse_light() {
    let mut s = spec(
        0.5,
        0.0,
        Phase::Isotropic,
        1.0,
        0.5,
        Integrator::Path(PathTracer::default()),
    );
    s.illumination = Illumination::Diffuse;
    s.samples = 1000;
    let r = run(&s);
    assert!(
        (r.radiance_down - 1.0 / PI).abs() < 1e-12,
        "{}",
        r.radiance_down
    );
    assert!((r.transmittance - 1.0).abs() < 1e-12);
    // Single scattering gathers the sun only: under the planar light it is refused.
    s.integrator = Integrator::Single(SingleScatter::FreeFlight);
    assert!(s.run(&|_| {}).is_err());
}

#[test]
fn a_small_sun_disc_keeps_its_irradiance() {
    for a in [1e-6, 1e-4, 0.01] {
        let sun = Sun::new(DVec3::new(0.2, 0.1, -1.0), a, 1.0).unwrap();
        // Radiance inside the disc times its solid angle is E⊥; just outside it is 0.
        let axis = -sun.direction();
        assert!((sun.radiance_toward(axis) * sun.solid_angle() - 1.0).abs() < 1e-12);
        let frame = droplet::sampling::sphere::Frame::from_unit(axis);
        let inside = frame.direction((0.99 * a).sin(), (0.99 * a).cos(), 1.0);
        let outside = frame.direction((1.01 * a).sin(), (1.01 * a).cos(), 1.0);
        assert!(sun.radiance_toward(inside) > 0.0, "α = {a}");
        assert_eq!(sun.radiance_toward(outside), 0.0, "α = {a}");
    }
    assert!(Sun::new(DVec3::Z, 1e-9, 1.0).is_err());
}
