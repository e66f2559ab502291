//! The paper's ray-shooting droplet function (src/scatter/ray_mc.rs) against the analytic
//! geometric optics of src/scatter/geometric.rs, bucket by bucket.
//!
//! The two are independent implementations of the same physics: ray_mc traces 3-D vectors
//! with Snell's law and random Fresnel choices; geometric integrates ε_p² sin θᵢ cos θᵢ over
//! the θᵢ that land in each bucket. Every seed is fixed.

use std::f64::consts::PI;

use droplet::scatter::geometric::{Geometric, GeometricTerms};
use droplet::scatter::model::{Droplet, ScatteringModel};
use droplet::scatter::ray_mc::{Polarisation, RayMc, RayMcResult};
use num_complex::Complex64;
use statrs::distribution::{ChiSquared, ContinuousCDF};

/// Orders compared: ray_mc follows every ray to its exit (≤ 1000 internal reflections);
/// orders above 60 carry (1 − R)R⁶⁰, 5.8e-7 of the energy for n = 1.333, about one ray in
/// 10⁶, which the tests below cannot see.
const P_ANALYTIC: u32 = 60;

/// a = 100 µm at 550 nm (x = 1142), water-like n = 1.333, with k = 0 or k = 1e-4 (then a
/// chord through the centre absorbs 1 − exp(−4kx) = 37%).
fn drop(k: f64) -> Droplet {
    Droplet::new(100.0, 550.0, Complex64::new(1.333, k)).unwrap()
}

/// Expected counts per ray_mc bucket (ascending cos θ) and the expected absorbed fraction,
/// per polarisation (⊥, ∥), from the bucket-integrated analytic intensity.
struct Expected {
    perp: Vec<f64>,
    par: Vec<f64>,
    absorbed: (f64, f64),
}

fn expected(drop: &Droplet, buckets: usize) -> Expected {
    let g = Geometric::new(P_ANALYTIC, GeometricTerms::ABSORPTION_ONLY).unwrap();
    // θ edges ascending = cos edges descending.
    let edges: Vec<f64> = (0..=buckets)
        .rev()
        .map(|j| {
            (-1.0 + 2.0 * j as f64 / buckets as f64)
                .clamp(-1.0, 1.0)
                .acos()
        })
        .collect();
    let b = g.bucket_intensities(drop, &edges).unwrap();
    let solid = 2.0 * PI * 2.0 / buckets as f64;
    // Fraction of the rays per bucket = I ΔΩ / π; reverse to ascending cos.
    let frac = |v: &[f64]| -> Vec<f64> { v.iter().rev().map(|i| i * solid / PI).collect() };
    let (perp, par) = (frac(&b.perp), frac(&b.par));
    let absorbed = (
        1.0 - perp.iter().sum::<f64>(),
        1.0 - par.iter().sum::<f64>(),
    );
    Expected {
        perp,
        par,
        absorbed,
    }
}

/// Pearson's chi-square of the histogram (plus the absorbed count as one more cell when
/// `with_absorbed`), consecutive buckets pooled until each expected count is ≥ 5. Returns
/// (statistic, degrees of freedom, p-value).
fn chi_square(
    r: &RayMcResult,
    fractions: &[f64],
    absorbed: f64,
    with_absorbed: bool,
) -> (f64, usize, f64) {
    let n = r.rays as f64;
    let mut cells: Vec<(f64, f64)> = Vec::new();
    let (mut o, mut e) = (0.0, 0.0);
    for (c, f) in r.counts.iter().zip(fractions) {
        o += *c as f64;
        e += f * n;
        if e >= 5.0 {
            cells.push((o, e));
            o = 0.0;
            e = 0.0;
        }
    }
    if let Some(last) = cells.last_mut() {
        last.0 += o;
        last.1 += e;
    }
    if with_absorbed {
        cells.push((r.rays_absorbed as f64, absorbed * n));
    }
    let stat: f64 = cells.iter().map(|(o, e)| (o - e).powi(2) / e).sum();
    let dof = cells.len() - 1;
    let p = 1.0 - ChiSquared::new(dof as f64).unwrap().cdf(stat);
    (stat, dof, p)
}

/// Chi-square goodness of fit at α = 0.01 overall, Šidák-corrected over the 7 tests here
/// (α₁ = 1 − 0.99^{1/7} = 1.43e-3 each): ⊥, ∥, unpolarised, each with k = 0 and k = 1e-4
/// (10⁶ rays, 180 buckets; the absorbed count is one more cell), and the paper-sized default
/// (1800 buckets, unpolarised, 4·10⁶ rays). Pooling keeps every expected count ≥ 5. Lost
/// rays are asserted to be 0 (expected ≈ 10⁻¹ per 10⁶).
#[test]
fn histograms_pass_chi_square_against_analytic_buckets() {
    let alpha1 = 1.0 - 0.99f64.powf(1.0 / 7.0);
    for k in [0.0, 1e-4] {
        let d = drop(k);
        let ex = expected(&d, 180);
        for pol in [
            Polarisation::Perp,
            Polarisation::Par,
            Polarisation::Unpolarised,
        ] {
            let r = RayMc::new(1_000_000, 180, 11, pol)
                .unwrap()
                .run(&d)
                .unwrap();
            assert_eq!(r.rays_lost, 0);
            let (fr, ab): (Vec<f64>, f64) = match pol {
                Polarisation::Perp => (ex.perp.clone(), ex.absorbed.0),
                Polarisation::Par => (ex.par.clone(), ex.absorbed.1),
                Polarisation::Unpolarised => (
                    ex.perp
                        .iter()
                        .zip(&ex.par)
                        .map(|(a, b)| 0.5 * (a + b))
                        .collect(),
                    0.5 * (ex.absorbed.0 + ex.absorbed.1),
                ),
            };
            let (stat, dof, p) = chi_square(&r, &fr, ab, k > 0.0);
            println!("k {k} {pol:?}: chi2 {stat:.1} dof {dof} p {p:.3}");
            assert!(p > alpha1, "k {k} {pol:?}: chi2 {stat} dof {dof} p {p}");
            if k == 0.0 {
                assert_eq!(r.rays_absorbed, 0);
            }
        }
    }
    let d = drop(0.0);
    let ex = expected(&d, 1800);
    let fr: Vec<f64> = ex
        .perp
        .iter()
        .zip(&ex.par)
        .map(|(a, b)| 0.5 * (a + b))
        .collect();
    let mc = RayMc::new(
        4_000_000,
        RayMc::default().buckets(),
        12,
        Polarisation::Unpolarised,
    );
    let r = mc.unwrap().run(&d).unwrap();
    let (stat, dof, p) = chi_square(&r, &fr, 0.0, false);
    println!("1800 buckets: chi2 {stat:.1} dof {dof} p {p:.3}");
    assert!(p > alpha1, "1800 buckets: chi2 {stat} dof {dof} p {p}");
}

/// The Monte Carlo error falls as 1/√N: the RMS relative error of the bucket intensities
/// (buckets with ≥ 10 expected rays at the smallest N, the same set at every N) at
/// N = 10⁵, 10⁶, 10⁷ has a log-log slope of −0.5 ± 0.1 (least squares).
///
/// Why ±0.1: with three equally spaced points the slope is (y₃ − y₁)/2, y = log₁₀ RMS. The
/// mean of K ≈ 180 squared standardised errors has relative scatter √(2/K) ≈ 0.105, its
/// square root half that (0.053), i.e. 0.023 in log₁₀; the slope's scatter is therefore
/// √2 · 0.023/2 ≈ 0.016, and ±0.1 is ~6 of those. The rest of the band is room for an
/// error of the expected intensities themselves, which does not shrink with N and flattens
/// the slope: −0.4 would take an RMS reference error of ~12 % of the statistical error at
/// N = 10⁵ (r₃² = r₁²/100 + b² with r₃/r₁ = 10^−0.8). The band is not tuned to a measured
/// slope; a count that fell as 1/N^0.3 (a correlated generator) fails it.
#[test]
fn error_falls_as_one_over_sqrt_n() {
    let d = drop(0.0);
    let ex = expected(&d, 180);
    let ns = [100_000u64, 1_000_000, 10_000_000];
    let keep: Vec<usize> = (0..180)
        .filter(|&j| ex.perp[j] * ns[0] as f64 >= 10.0)
        .collect();
    let mut pts = Vec::new();
    for (i, &n) in ns.iter().enumerate() {
        let r = RayMc::new(n, 180, 100 + i as u64, Polarisation::Perp)
            .unwrap()
            .run(&d)
            .unwrap();
        let ms: f64 = keep
            .iter()
            .map(|&j| {
                let e = ex.perp[j] * n as f64;
                ((r.counts[j] as f64 - e) / e).powi(2)
            })
            .sum::<f64>()
            / keep.len() as f64;
        pts.push(((n as f64).log10(), ms.sqrt().log10()));
    }
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / 3.0;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / 3.0;
    let slope = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
        / pts.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
    println!("rms errors {pts:?} slope {slope:.3}");
    assert!((slope + 0.5).abs() < 0.1, "slope {slope}");
}

/// Bit-identical results on a 1-thread and a 2-thread rayon pool (and the global pool),
/// with a ray count that is not a multiple of the chunk size; other seeds differ.
#[test]
fn results_do_not_depend_on_thread_count() {
    let d = drop(1e-4);
    let mc = RayMc::new(300_001, 500, 7, Polarisation::Unpolarised).unwrap();
    let run_in = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| mc.run(&d).unwrap())
    };
    let (a, b) = (run_in(1), run_in(2));
    assert_eq!(a, b);
    assert_eq!(a.mean_cos.to_bits(), b.mean_cos.to_bits());
    assert_eq!(mc.run(&d).unwrap(), a);
    let other = RayMc::new(300_001, 500, 8, Polarisation::Unpolarised)
        .unwrap()
        .run(&d)
        .unwrap();
    assert_ne!(other.counts, a.counts);
}

/// Conservation and normalisation: scattered + absorbed + lost = N; Σ I ΔΩ = π·scattered/N
/// (the geometric Q = 1 per polarisation); Σ p ΔΩ = 1; the absorbed fraction and g agree
/// with the analytic model within 4 standard errors (binomial √(f(1 − f)/N) and sd(cos)/√N).
#[test]
fn energy_and_moments_match_the_analytic_model() {
    let d = drop(1e-4);
    let n = 1_000_000u64;
    let r = RayMc::new(n, 360, 3, Polarisation::Unpolarised)
        .unwrap()
        .run(&d)
        .unwrap();
    assert_eq!(r.rays_scattered() + r.rays_absorbed + r.rays_lost, n);
    let d_omega = 2.0 * PI * 2.0 / 360.0;
    let e: f64 = r.intensity.iter().sum::<f64>() * d_omega;
    assert!((e - PI * r.rays_scattered() as f64 / n as f64).abs() < 1e-12);
    let p: f64 = r.phase_per_sr.iter().sum::<f64>() * d_omega;
    assert!((p - 1.0).abs() < 1e-12);
    let g = Geometric::new(P_ANALYTIC, GeometricTerms::ABSORPTION_ONLY).unwrap();
    let q = g.efficiencies(&d).unwrap();
    let f = r.rays_absorbed as f64 / n as f64;
    let qa = q.q_abs.unwrap();
    let sd = (qa * (1.0 - qa) / n as f64).sqrt();
    assert!((f - qa).abs() < 4.0 * sd, "absorbed {f} vs {qa} ± {sd}");
    // sd(cos θ) from the histogram (bucket midpoints; the binning error is ≪ the bound).
    let ns = r.rays_scattered() as f64;
    let mids: Vec<f64> = r
        .bucket_edges_cos
        .windows(2)
        .map(|w| 0.5 * (w[0] + w[1]))
        .collect();
    let m2: f64 = r
        .counts
        .iter()
        .zip(&mids)
        .map(|(c, m)| *c as f64 * m * m)
        .sum::<f64>()
        / ns;
    let sd_cos = (m2 - r.mean_cos * r.mean_cos).sqrt();
    let gq = q.g.unwrap();
    assert!(
        (r.mean_cos - gq).abs() < 4.0 * sd_cos / ns.sqrt(),
        "g {} vs {gq}",
        r.mean_cos
    );
    // The stated standard errors are the binomial ones.
    let j = r.bucket_of(0.9);
    let c = r.counts[j] as f64;
    let want = (c * (1.0 - c / ns)).sqrt() / (ns * d_omega);
    assert!((r.stderr_per_sr[j] - want).abs() < 1e-15 * want.max(1.0));
}

/// The ScatteringModel face: intensities at θ are the bucket values (two runs, ⊥ and ∥),
/// finite at θ = 0 and π; efficiencies: q_ext = 1 = q_sca + q_abs + lost/N.
#[test]
fn scattering_model_interface() {
    let d = drop(0.0);
    let mc = RayMc::new(200_000, 180, 5, Polarisation::Perp).unwrap();
    assert_eq!(mc.name(), "ray-mc");
    let th = [0.0, 1.0, 2.4, PI];
    let v = mc.intensities(&d, &th).unwrap();
    let rp = mc.run(&d).unwrap();
    let rq = mc.with_polarisation(Polarisation::Par).run(&d).unwrap();
    for (i, t) in th.iter().enumerate() {
        assert!(v.perp[i].is_finite() && v.par[i].is_finite());
        assert_eq!(v.perp[i], rp.intensity[rp.bucket_of(t.cos())]);
        assert_eq!(v.par[i], rq.intensity[rq.bucket_of(t.cos())]);
    }
    assert_eq!(rp.bucket_of(1.0), 179);
    assert_eq!(rp.bucket_of(-1.0), 0);
    let q = mc.efficiencies(&d).unwrap();
    let lost = rp.rays_lost as f64 / rp.rays as f64;
    assert_eq!(q.q_ext, Some(1.0));
    assert!((q.q_sca.unwrap() + q.q_abs.unwrap() + lost - 1.0).abs() < 1e-15);
    assert!(mc.intensities(&d, &[-0.1]).is_err());
}

/// Bad input is an error naming the parameter, never a panic.
#[test]
fn bad_input_is_an_error() {
    let e = RayMc::new(0, 180, 0, Polarisation::Perp).unwrap_err();
    assert!(e.to_string().contains("rays"), "{e}");
    let e = RayMc::new(10, 0, 0, Polarisation::Perp).unwrap_err();
    assert!(e.to_string().contains("buckets"), "{e}");
    assert!(RayMc::new(u64::MAX, 10, 0, Polarisation::Perp).is_err());
    let bubble = Droplet::new(100.0, 550.0, Complex64::new(0.75, 0.0)).unwrap();
    let e = RayMc::default().run(&bubble).unwrap_err();
    assert!(e.to_string().contains("m_re"), "{e}");
}

/// Throughput on the machine (printed, not asserted: benches measure speed).
#[test]
fn throughput_report() {
    let d = drop(1e-4);
    let mc = RayMc::new(1_000_000, 1800, 1, Polarisation::Unpolarised).unwrap();
    let t = std::time::Instant::now();
    let r = mc.run(&d).unwrap();
    let s = t.elapsed().as_secs_f64();
    println!(
        "{} rays in {s:.3} s on {} threads: {:.2e} rays/s; lost {}",
        r.rays,
        rayon::current_num_threads(),
        r.rays as f64 / s,
        r.rays_lost
    );
}

/// `--orders` for the ray histogram: the cut keeps the random streams (every ray is traced
/// as before), so with the same seed each bucket holds at most the uncut count, and the rays
/// it leaves out are exactly the difference; their share matches geometric optics' closed
/// form Σ_{p>P} ε_p² = (1 − R)R^P, integrated over incidence and averaged over polarisation
/// (`Geometric::truncated_fraction`), within 3 binomial standard errors.
#[test]
fn max_order_cuts_the_histogram_as_geometric_optics_does() {
    let drop = Droplet::new(100.0, 550.0, Complex64::new(1.333, 0.0)).unwrap();
    let rays = 2_000_000;
    let all = RayMc::new(rays, 360, 11, Polarisation::Unpolarised)
        .unwrap()
        .run(&drop)
        .unwrap();
    let cut = RayMc::new(rays, 360, 11, Polarisation::Unpolarised)
        .unwrap()
        .with_max_order(3)
        .unwrap()
        .run(&drop)
        .unwrap();
    assert_eq!(all.rays_beyond_max_order, 0);
    assert_eq!(
        (cut.rays_absorbed, cut.rays_lost),
        (all.rays_absorbed, all.rays_lost)
    );
    assert!(cut.counts.iter().zip(&all.counts).all(|(c, a)| c <= a));
    let sum = |r: &RayMcResult| r.counts.iter().sum::<u64>();
    assert_eq!(sum(&all), sum(&cut) + cut.rays_beyond_max_order);
    let f = cut.rays_beyond_max_order as f64 / rays as f64;
    let want = Geometric::new(3, GeometricTerms::NONE)
        .unwrap()
        .truncated_fraction(&drop)
        .unwrap();
    let se = (want * (1.0 - want) / rays as f64).sqrt();
    assert!((f - want).abs() < 3.0 * se, "{f} against {want} ± {se}");
    assert!(RayMc::default().with_max_order(1002).is_err());
}
