//! Drop-size distributions (src/scatter/distribution.rs): moments against closed forms
//! (formula sheet §7), the radius quadrature, averaging (Mono is the model itself; the
//! averaged phase function is normalised and its g is the C_sca-weighted g), convergence in
//! the number of radii, the §7 polydispersity washout table, determinism across thread
//! counts, and bad input.
//!
//! Each test prints what it measured (`cargo test --release --test distribution --
//! --nocapture`).

use std::f64::consts::PI;
use std::time::Instant;

use droplet::Error;
use droplet::quadrature::gauss_legendre;
use droplet::scatter::debye::Debye;
use droplet::scatter::distribution::{
    Convergence, MIN_RADIUS_UM, RAIN_MAX_DIAMETER_MM, RadiusRule, SizeDistribution, phase_change,
    size_average, size_average_converged, size_average_with_rule,
};
use droplet::scatter::model::{Droplet, MieModel, ScatteringModel};
use num_complex::Complex64;
use statrs::function::gamma::{gamma_lr, ln_gamma};

/// n at 550 nm, 20 °C (formula sheet §2.2, as printed; real).
const N_550: f64 = 1.334683;

fn water() -> Complex64 {
    Complex64::new(N_550, 0.0)
}

/// Angles from `a` to `b` degrees in steps of `step`, in radians.
fn grid_deg(a: f64, b: f64, step: f64) -> Vec<f64> {
    let n = ((b - a) / step).round() as usize;
    (0..=n)
        .map(|i| (a + step * i as f64).to_radians())
        .collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn normal(mean_radius_um: f64, rel_spread: f64) -> SizeDistribution {
    SizeDistribution::parse(&format!("normal:{rel_spread}"), mean_radius_um).unwrap()
}

fn lognormal(median_radius_um: f64, rel_spread: f64) -> SizeDistribution {
    SizeDistribution::parse(&format!("lognormal:{rel_spread}"), median_radius_um).unwrap()
}

/// Every distribution the tests sweep, with a count of radii.
fn zoo() -> Vec<SizeDistribution> {
    vec![
        SizeDistribution::Mono { radius_um: 250.0 },
        normal(250.0, 0.01),
        normal(250.0, 0.3),
        normal(10.0, 1.0),
        lognormal(100.0, 0.1),
        lognormal(5.0, 1.0),
        SizeDistribution::parse("gamma:2,3.5", 0.0).unwrap(),
        SizeDistribution::parse("gamma:-0.5,2", 0.0).unwrap(),
        SizeDistribution::parse("gamma:0.3,10", 0.0).unwrap(),
        SizeDistribution::parse("marshall-palmer:5", 0.0).unwrap(),
    ]
}

/// ∫ f(r) dr over [lo, hi] by composite Simpson with `n` (even) intervals.
fn simpson(lo: f64, hi: f64, n: usize, f: impl Fn(f64) -> f64) -> f64 {
    let h = (hi - lo) / n as f64;
    let mut s = f(lo) + f(hi);
    for i in 1..n {
        s += f(lo + h * i as f64) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

/// §7 table: Λ = 4.1 R^{−0.21} and the area-weighted mean radius 1.5/Λ (the mean of the
/// shape-3 gamma D² e^{−ΛD}, halved) at R = 1, 5, 25 mm/h: 4.100, 2.924, 2.086 mm⁻¹ and
/// 0.366, 0.513, 0.719 mm, to the sheet's three decimals (±0.0005). The closed-form moments
/// are those of the untruncated distribution; the quadrature's (truncated at D = 8 mm) must
/// equal the truncated closed form to 1e-10, and differ from the untruncated one by less
/// than 20× the reported truncated area fraction (the r³ tail beyond ΛD = y is ≈ y/3 times
/// the r² tail). The area-weighted spread is 1/√3 (§7: 57.7 %).
#[test]
fn marshall_palmer_matches_the_formula_sheet() {
    for (rate, lambda_sheet, r_eff_sheet_mm) in [
        (1.0, 4.100, 0.366),
        (5.0, 2.924, 0.513),
        (25.0, 2.086, 0.719),
    ] {
        let dist = SizeDistribution::parse(&format!("marshall-palmer:{rate}"), 1.0).unwrap();
        let lambda = SizeDistribution::marshall_palmer_lambda_per_mm(rate).unwrap();
        let r_eff_mm = dist.effective_radius_um().unwrap() / 1000.0;
        let (m2, m3, m4) = (
            dist.moment_um(2).unwrap(),
            dist.moment_um(3).unwrap(),
            dist.moment_um(4).unwrap(),
        );
        let cv_area = (m4 / m2 - (m3 / m2).powi(2)).sqrt() / (m3 / m2);
        let conc = dist.number_concentration_per_m3().unwrap().unwrap();
        let quad = dist.quadrature(256).unwrap();
        let q_eff_mm = quad.moment_um(3) / quad.moment_um(2) / 1000.0;
        // Truncated closed form: ⟨D^k⟩ over [D_lo, D_hi] ∝ Γ(k+1) [P(k+1, ΛD)]/Λ^k.
        let (lo, hi) = quad.range_um();
        let (d_lo, d_hi) = (lo / 500.0, hi / 500.0);
        let part = |k: f64| {
            (ln_gamma(k + 1.0) - k * lambda.ln()).exp()
                * (gamma_lr(k + 1.0, lambda * d_hi) - gamma_lr(k + 1.0, lambda * d_lo))
        };
        let trunc_eff_mm = part(3.0) / part(2.0) / 2.0;
        println!(
            "R = {rate:>2} mm/h: Λ = {lambda:.4} (sheet {lambda_sheet}), r_eff = {r_eff_mm:.5} mm \
             (sheet {r_eff_sheet_mm}), quadrature {q_eff_mm:.7} vs truncated closed form \
             {trunc_eff_mm:.7}, D ≤ {d_hi} mm leaves {:.2e} of N a², area CV {cv_area:.5}, \
             N = {conc:.1} m⁻³",
            quad.truncated_area_fraction()
        );
        assert!((lambda - lambda_sheet).abs() < 5e-4);
        assert!((r_eff_mm - r_eff_sheet_mm).abs() < 5e-4);
        assert!(rel(r_eff_mm, 1.5 / lambda) < 1e-12);
        assert!(rel(q_eff_mm, trunc_eff_mm) < 1e-10);
        assert!(rel(q_eff_mm, r_eff_mm) < 20.0 * quad.truncated_area_fraction() + 1e-12);
        assert_eq!(d_hi, RAIN_MAX_DIAMETER_MM);
        assert!((cv_area - 1.0 / 3f64.sqrt()).abs() < 1e-12);
        assert!(rel(conc, 8000.0 / lambda) < 1e-15);
    }
}

/// Gamma moments: the closed form M_k/M_0 = Γ(k + μ + 1)/(Γ(μ + 1) Λ^k) (§7) to 1e-12, and
/// the quadrature's moments (256 radii) against the closed form over its covered interval
/// [D_lo, D_hi] (regularised incomplete gamma functions), k = 0…4, to 1e-9, for μ = 2, −0.5
/// (the singular N ∝ D^{−1/2}, handled by the variable v = D^{μ+1}) and 0.3.
#[test]
fn gamma_moments_match_closed_forms() {
    for (mu, lambda) in [(2.0, 3.5), (-0.5, 2.0), (0.3, 10.0)] {
        let dist = SizeDistribution::Gamma {
            mu,
            lambda_per_mm: lambda,
        };
        let quad = dist.quadrature(256).unwrap();
        let (lo, hi) = quad.range_um();
        let (d_lo, d_hi) = (lo / 500.0, hi / 500.0);
        let part = |k: f64| {
            (ln_gamma(k + mu + 1.0) - k * lambda.ln()).exp()
                * (gamma_lr(k + mu + 1.0, lambda * d_hi) - gamma_lr(k + mu + 1.0, lambda * d_lo))
        };
        let mut worst: f64 = 0.0;
        for k in 0..=4u32 {
            let kf = f64::from(k);
            let closed = (ln_gamma(kf + mu + 1.0) - ln_gamma(mu + 1.0) - kf * lambda.ln()).exp()
                * 500f64.powi(k as i32);
            assert!(rel(dist.moment_um(k).unwrap(), closed) < 1e-12);
            let truncated = part(kf) / part(0.0) * 500f64.powi(k as i32);
            let e = rel(quad.moment_um(k as i32), truncated);
            worst = worst.max(e);
            assert!(e < 1e-9, "μ = {mu}, k = {k}: {e:.2e}");
        }
        println!(
            "gamma μ = {mu}, Λ = {lambda}: D in [{d_lo:.1e}, {d_hi:.3}] mm, worst quadrature \
             moment error {worst:.1e}, truncated number {:.1e}, area {:.1e}",
            quad.truncated_number_fraction(),
            quad.truncated_area_fraction()
        );
    }
}

/// Normal (truncated at r > 0) and lognormal moments. Closed forms: for s = 0.01 the
/// Gaussian's ⟨r⟩ = r̄, ⟨r²⟩ = r̄²(1 + s²) (truncation below 10⁻³⁰⁰); for the lognormal
/// ⟨r⟩ = r_g √(1 + s²) and σ_r/⟨r⟩ = s exactly, to 1e-12. Against an independent Simpson
/// integration of `density_per_um` (200 000 intervals in ln r): the closed forms k = 0…3 to
/// 1e-8, including normal:1.0, where truncation at 0 matters (⟨r⟩ = 1.288 r̄); the
/// quadrature's moments at 256 radii equal Simpson's over the covered interval (renormalised)
/// to 1e-9, and the number Simpson finds outside it is the reported truncated fraction.
#[test]
fn normal_and_lognormal_moments_match_closed_forms() {
    let d = normal(250.0, 0.01);
    assert!(rel(d.moment_um(1).unwrap(), 250.0) < 1e-14);
    assert!(rel(d.moment_um(2).unwrap(), 250.0 * 250.0 * (1.0 + 1e-4)) < 1e-14);
    for s in [0.1, 1.0] {
        let d = lognormal(100.0, s);
        let (m1, m2) = (d.moment_um(1).unwrap(), d.moment_um(2).unwrap());
        assert!(rel(m1, 100.0 * (1.0 + s * s).sqrt()) < 1e-12);
        assert!(rel((m2 / (m1 * m1) - 1.0).sqrt(), s) < 1e-12);
    }
    for dist in [
        normal(250.0, 0.3),
        normal(10.0, 1.0),
        lognormal(100.0, 0.1),
        lognormal(5.0, 1.0),
    ] {
        let quad = dist.quadrature(256).unwrap();
        let (lo, hi) = quad.range_um();
        // Simpson in ln r (to resolve the lognormal's long tail): over the whole support,
        // and over the quadrature's covered interval.
        let moment = |a: f64, b: f64, k: i32| {
            simpson(a.ln(), b.ln(), 200_000, |t| {
                let r = t.exp();
                dist.density_per_um(r).unwrap() * r.powi(k) * r
            })
        };
        let covered = moment(lo, hi, 0);
        let mut line = format!("{dist} (covers [{lo:.4}, {hi:.1}] µm):");
        for k in 0..=3 {
            let numeric = moment(1e-14, 2e4, k);
            let closed = dist.moment_um(k as u32).unwrap();
            assert!(
                rel(numeric, closed) < 1e-8,
                "{dist} k = {k}: {numeric} vs {closed}"
            );
            let e = rel(quad.moment_um(k), moment(lo, hi, k) / covered);
            line += &format!(" ⟨r^{k}⟩ = {closed:.6e} (quadrature {e:.1e});");
            assert!(e < 1e-9, "{dist} k = {k}: {e}");
        }
        println!(
            "{line} outside: number {:.1e}, area {:.1e}",
            quad.truncated_number_fraction(),
            quad.truncated_area_fraction()
        );
        assert!((1.0 - covered - quad.truncated_number_fraction()).abs() < 1e-9);
    }
    // The truncated Gaussian at s = 1: ⟨r⟩ = r̄ + σ φ(1)/Φ(1) = 1.28760 r̄.
    assert!((normal(10.0, 1.0).mean_radius_um().unwrap() / 10.0 - 1.287_600).abs() < 1e-6);
}

/// The quadrature: exactly the requested count (Mono: 1), ascending radii inside the covered
/// interval and above MIN_RADIUS_UM, positive weights summing to 1 (to 1e-14).
#[test]
fn quadrature_weights_are_number_fractions() {
    for dist in zoo() {
        for n in [1, 2, 7, 8, 9, 33, 256, 1000] {
            let q = dist.quadrature(n).unwrap();
            let want = if matches!(dist, SizeDistribution::Mono { .. }) {
                1
            } else {
                n
            };
            assert_eq!(q.len(), want, "{dist}");
            let sum: f64 = q.weights().iter().sum();
            assert!((sum - 1.0).abs() < 1e-14, "{dist} n = {n}: Σw = {sum}");
            assert!(q.weights().iter().all(|&w| w > 0.0), "{dist} n = {n}");
            let (lo, hi) = q.range_um();
            assert!(q.radii_um().windows(2).all(|p| p[1] > p[0]));
            assert!(
                q.radii_um()
                    .iter()
                    .all(|&r| r >= lo && r <= hi && r >= MIN_RADIUS_UM)
            );
        }
    }
}

/// The equal-area radii: the requested count (Mono: its one radius), ascending inside the
/// Gauss rule's covered interval, number fractions summing to 1 and w r² the same at every
/// node (1e-12), and each node at the middle of its share of N a²: against the closed-form
/// area-weighted distributions, truncated to the covered interval, a lognormal with median
/// r_g e^{2σ²} (statrs' normal quantile) and, for gamma in D, Gamma(μ + 3, Λ) (statrs'
/// inverse CDF), within 1e-6 relative (the rule's own CDF is a trapezoid sum on 2¹⁴ points;
/// measured: 4e-7 for gamma, 6e-8 for lognormal).
#[test]
fn equal_area_radii_split_the_cross_section_evenly() {
    use statrs::distribution::{ContinuousCDF, Gamma, Normal};
    let z = Normal::new(0.0, 1.0).unwrap();
    for dist in zoo() {
        for n in [1, 7, 16, 100] {
            let q = dist.equal_area(n).unwrap();
            let mono = matches!(dist, SizeDistribution::Mono { .. });
            assert_eq!(q.len(), if mono { 1 } else { n }, "{dist}");
            let (lo, hi) = q.range_um();
            assert_eq!((lo, hi), dist.quadrature(n).unwrap().range_um());
            assert!(q.radii_um().windows(2).all(|p| p[1] > p[0]), "{dist}");
            assert!(q.radii_um().iter().all(|&r| r >= lo && r <= hi));
            let sum: f64 = q.weights().iter().sum();
            assert!((sum - 1.0).abs() < 1e-14, "{dist}: Σw = {sum}");
            let wr2: Vec<f64> = q
                .weights()
                .iter()
                .zip(q.radii_um())
                .map(|(w, r)| w * r * r)
                .collect();
            assert!(wr2.iter().all(|v| rel(*v, wr2[0]) < 1e-12), "{dist}");
            // The closed-form quantile of each node's share.
            let share =
                |i: usize, f_lo: f64, f_hi: f64| f_lo + (i as f64 + 0.5) / n as f64 * (f_hi - f_lo);
            let want: Option<Vec<f64>> = match dist {
                SizeDistribution::LogNormal {
                    median_radius_um,
                    rel_spread,
                } => {
                    let s = (1.0 + rel_spread * rel_spread).ln().sqrt();
                    let mu = median_radius_um.ln() + 2.0 * s * s;
                    let cdf = |r: f64| z.cdf((r.ln() - mu) / s);
                    Some(
                        (0..n)
                            .map(|i| (mu + s * z.inverse_cdf(share(i, cdf(lo), cdf(hi)))).exp())
                            .collect(),
                    )
                }
                SizeDistribution::Gamma {
                    mu, lambda_per_mm, ..
                } => {
                    let g = Gamma::new(mu + 3.0, lambda_per_mm).unwrap();
                    let (d_lo, d_hi) = (2e-3 * lo, 2e-3 * hi);
                    Some(
                        (0..n)
                            .map(|i| 500.0 * g.inverse_cdf(share(i, g.cdf(d_lo), g.cdf(d_hi))))
                            .collect(),
                    )
                }
                _ => None,
            };
            if let Some(want) = want.filter(|_| !mono) {
                let worst = q
                    .radii_um()
                    .iter()
                    .zip(&want)
                    .map(|(r, w)| rel(*r, *w))
                    .fold(0.0, f64::max);
                println!("{dist}, {n} equal-area radii: worst |r/r_closed − 1| = {worst:.1e}");
                assert!(worst < 1e-6, "{dist} n = {n}: {worst}");
            }
        }
    }
}

/// The equal-area average keeps every efficiency, cross-section and g of the Gauss rule bit
/// for bit (they are computed by it), scales its intensities to the Gauss ⟨C_sca⟩, so p
/// integrates to 1 (1e-10, Gauss–Legendre in cos θ as above, lognormal:0.3 about 2 µm, 64
/// radii), and for Mono is the Gauss average itself.
#[test]
fn equal_area_average_keeps_the_gauss_efficiencies() {
    let (mu, w) = gauss_legendre(400).unwrap();
    let theta: Vec<f64> = mu.iter().rev().map(|c| c.acos()).collect();
    let w: Vec<f64> = w.iter().rev().copied().collect();
    let dist = lognormal(2.0, 0.3);
    let avg = |d: &SizeDistribution, rule| {
        size_average_with_rule(&MieModel, d, 550.0, water(), &theta, 64, rule).unwrap()
    };
    let (g, e) = (
        avg(&dist, RadiusRule::Gauss),
        avg(&dist, RadiusRule::EqualArea),
    );
    assert_eq!(
        (
            g.q_ext,
            g.q_sca,
            g.c_ext_um2,
            g.c_sca_um2,
            g.g,
            g.geometric_um2
        ),
        (
            e.q_ext,
            e.q_sca,
            e.c_ext_um2,
            e.c_sca_um2,
            e.g,
            e.geometric_um2
        )
    );
    let p = e.phase_per_sr.as_ref().unwrap();
    let norm: f64 = (0..p.len()).map(|j| 2.0 * PI * w[j] * p[j]).sum();
    let c: f64 = (0..p.len())
        .map(|j| 2.0 * PI * w[j] * e.unpolarised_um2_per_sr()[j])
        .sum();
    println!(
        "equal-area, {dist}: ∫p dΩ = {norm:.14}, ∫⟨dσ/dΩ⟩ dΩ / ⟨C_sca⟩ = {:.14}",
        c / e.c_sca_um2.unwrap()
    );
    assert!((norm - 1.0).abs() < 1e-10);
    assert!((c / e.c_sca_um2.unwrap() - 1.0).abs() < 1e-10);
    let mono = SizeDistribution::Mono { radius_um: 20.0 };
    assert_eq!(
        avg(&mono, RadiusRule::Gauss),
        avg(&mono, RadiusRule::EqualArea)
    );
}

/// Mono averaging is the model itself: ⟨dσ/dΩ⟩ = a² I bit for bit, C = π a² Q bit for
/// bit, and the phase function and g to 1e-15 relative (they are formed in another order),
/// for Mie and for Debye p = 2 (which gives Q_sca only: C_ext, C_abs, g are None). The
/// requested count (here 64) is ignored: one radius.
#[test]
fn mono_average_equals_the_model() {
    let theta = grid_deg(0.0, 180.0, 5.0);
    let a = 37.5;
    let drop = Droplet::new(a, 550.0, water()).unwrap();
    let mono = SizeDistribution::Mono { radius_um: a };
    let debye = Debye::new(2).unwrap();
    for model in [&MieModel as &dyn ScatteringModel, &debye] {
        let avg = size_average(model, &mono, 550.0, water(), &theta, 64).unwrap();
        let i = model.intensities(&drop, &theta).unwrap();
        let q = model.efficiencies(&drop).unwrap();
        assert_eq!(avg.radii, 1);
        for j in 0..theta.len() {
            assert_eq!(avg.perp_um2_per_sr[j], a * a * i.perp[j]);
            assert_eq!(avg.par_um2_per_sr[j], a * a * i.par[j]);
        }
        let q_sca = q.q_sca.unwrap();
        assert_eq!(avg.c_sca_um2, Some(PI * (a * a * q_sca)));
        assert_eq!(avg.c_ext_um2, q.q_ext.map(|q| PI * (a * a * q)));
        assert_eq!(avg.c_abs_um2, q.q_abs.map(|q| PI * (a * a * q)));
        assert_eq!(avg.geometric_um2, PI * (a * a));
        assert!(rel(avg.q_sca.unwrap(), q_sca) < 1e-15);
        let p = i.phase_per_sr(q_sca).unwrap();
        let avg_p = avg.phase_per_sr.as_ref().unwrap();
        let worst = (0..theta.len())
            .map(|j| rel(avg_p[j], p[j]))
            .fold(0.0, f64::max);
        assert!(worst < 1e-15, "{}: {worst:.1e}", model.name());
        match (avg.g, q.g) {
            (Some(ga), Some(gm)) => assert!((ga - gm).abs() < 1e-15),
            (None, None) => {}
            other => panic!("g: {other:?}"),
        }
        println!(
            "{}: Mono = model; phase function within {worst:.1e}",
            model.name()
        );
    }
}

/// The averaged Mie phase function over the whole sphere: ∫ p dΩ = 1 and ∫ p cos θ dΩ = g
/// (the C_sca-weighted g) to 1e-10, with Gauss–Legendre in cos θ (400 nodes, exact for the
/// largest drop's N ≈ 200 terms). lognormal:0.3 about 2 µm at 550 nm, 64 radii; Q_ext and
/// Q_sca relative to π⟨a²⟩ equal ⟨C⟩/(π⟨a²⟩).
#[test]
fn averaged_phase_function_is_normalised_and_its_g_is_the_weighted_g() {
    let (mu, w) = gauss_legendre(400).unwrap();
    let theta: Vec<f64> = mu.iter().rev().map(|c| c.acos()).collect();
    let w: Vec<f64> = w.iter().rev().copied().collect();
    let mu: Vec<f64> = mu.iter().rev().copied().collect();
    let dist = lognormal(2.0, 0.3);
    let avg = size_average(&MieModel, &dist, 550.0, water(), &theta, 64).unwrap();
    let p = avg.phase_per_sr.as_ref().unwrap();
    let norm: f64 = (0..p.len()).map(|j| 2.0 * PI * w[j] * p[j]).sum();
    let g: f64 = (0..p.len()).map(|j| 2.0 * PI * w[j] * p[j] * mu[j]).sum();
    println!(
        "{dist} about 2 µm: ∫p dΩ = {norm:.14}, ∫p cosθ dΩ = {g:.12} vs g = {:.12}; Q_ext = {:.6}, \
         Q_sca = {:.6}",
        avg.g.unwrap(),
        avg.q_ext.unwrap(),
        avg.q_sca.unwrap()
    );
    assert!((norm - 1.0).abs() < 1e-10);
    assert!((g - avg.g.unwrap()).abs() < 1e-10);
    assert!(
        rel(
            avg.q_ext.unwrap(),
            avg.c_ext_um2.unwrap() / avg.geometric_um2
        ) < 1e-15
    );
    assert!(
        rel(
            avg.geometric_um2,
            PI * dist.quadrature(64).unwrap().moment_um(2)
        ) < 1e-14
    );
    assert!(avg.q_abs.unwrap().abs() < 1e-12);
}

/// Convergence in the number of radii: Mie, lognormal:0.1 about 100 µm, 550 nm, 130–145° in
/// 0.1° steps. The changes of the phase function (relative L1 over solid angle) between
/// successive doublings fall (each at most 1.25× the previous, the last < 1/5 of the
/// first), and the doubling helper, from 64 radii with a tolerance of 1 %, stops with the
/// change below it. The ripple of Mie (reflection against the rainbow rays, dominant period
/// Δx ≈ 1.25 at fixed θ, faster components besides) must be resolved across the
/// distribution, which here (x from 570 to 2340) takes thousands of radii.
#[test]
fn mie_average_converges_as_radii_double() {
    let theta = grid_deg(130.0, 145.0, 0.1);
    let dist = lognormal(100.0, 0.1);
    let conv = Convergence {
        rel_tol: 1e-2,
        start_radii: 64,
        max_radii: 8192,
    };
    let t = Instant::now();
    let got = size_average_converged(&MieModel, &dist, 550.0, water(), &theta, &conv).unwrap();
    let changes: Vec<f64> = got.history.iter().filter_map(|h| h.1).collect();
    println!(
        "{dist} about 100 µm: changes {:?}, stopped at {} radii in {:.2?}; Q_sca = {:.6}, g = {:.6}",
        got.history,
        got.radii,
        t.elapsed(),
        got.average.q_sca.unwrap(),
        got.average.g.unwrap()
    );
    assert_eq!(got.average.radii, got.radii);
    assert!(*changes.last().unwrap() < conv.rel_tol);
    assert!(changes.len() >= 3);
    assert!(
        changes.windows(2).all(|c| c[1] < 1.25 * c[0]),
        "{changes:?}"
    );
    assert!(changes.last().unwrap() * 5.0 < changes[0], "{changes:?}");
    assert!(got.radii <= conv.max_radii);
}

/// The first-supernumerary visibility of the unpolarised point-source p = 2 bow, and the
/// positions of its extrema: the main peak (the largest value; it must be inside the
/// window), the first minimum after it, then the next maximum (which must not be the
/// window's last point). Walking down then up from the peak is robust to a curve that keeps
/// only two maxima (30 %).
fn visibility(theta_deg: &[f64], i: &[f64]) -> (f64, [f64; 3]) {
    let peak = (0..i.len()).max_by(|&a, &b| i[a].total_cmp(&i[b])).unwrap();
    assert!(
        peak > 0 && peak + 1 < i.len(),
        "main peak at the window's edge"
    );
    let mut j = peak;
    while j + 1 < i.len() && i[j + 1] <= i[j] {
        j += 1;
    }
    let min1 = j;
    while j + 1 < i.len() && i[j + 1] >= i[j] {
        j += 1;
    }
    let max2 = j;
    assert!(
        min1 > peak && max2 > min1 && max2 + 1 < i.len(),
        "no second maximum"
    );
    (
        (i[max2] - i[min1]) / (i[max2] + i[min1]),
        [theta_deg[peak], theta_deg[min1], theta_deg[max2]],
    )
}

/// Formula sheet §7 washout table: Debye p = 2, unpolarised, point source, a₀ = 250 µm,
/// λ = 550 nm, n = 1.334683 (real), Gaussian in r (normal:SPREAD, truncated at r > 0),
/// weight N·a² (the number-weighted mean of a² I). 138–142° in 0.01° steps, 64 radii
/// (composite Gauss–Legendre over r̄ ± 4σ, clipped at 0.01 µm): the p = 2 term alone is
/// smooth in r at fixed θ (no p = 0 ripple), so 32 radii already agree with 512 to 1e-6.
/// Within 0.03 of the sheet at every spread (measured: within 0.006, the residual being the
/// sheet's ±3σ cut, next test); at 30 % the visibility at 32 and 128 radii agrees with 64 to
/// 1e-5.
#[test]
fn washout_table_matches_the_formula_sheet() {
    let theta = grid_deg(138.0, 142.0, 0.01);
    let theta_deg: Vec<f64> = theta.iter().map(|t| t.to_degrees()).collect();
    let debye = Debye::new(2).unwrap();
    let table = [
        (0.0, 0.868),
        (0.01, 0.867),
        (0.02, 0.863),
        (0.05, 0.838),
        (0.10, 0.752),
        (0.20, 0.509),
        (0.30, 0.317),
    ];
    let vis_at = |s: f64, radii: usize| {
        let dist = if s == 0.0 {
            SizeDistribution::Mono { radius_um: 250.0 }
        } else {
            normal(250.0, s)
        };
        let avg = size_average(&debye, &dist, 550.0, water(), &theta, radii).unwrap();
        visibility(&theta_deg, &avg.unpolarised_um2_per_sr())
    };
    println!("σ_r/r   visibility (sheet)   peak, min 1, max 2 (deg)");
    for (s, sheet) in table {
        let t = Instant::now();
        let (v, at) = vis_at(s, 64);
        println!(
            "{:>5.0} %  {v:.4} ({sheet})   {:.2}, {:.2}, {:.2}   {:.2?}",
            100.0 * s,
            at[0],
            at[1],
            at[2],
            t.elapsed()
        );
        assert!((v - sheet).abs() < 0.03, "σ/r = {s}: {v} vs {sheet}");
    }
    let v64 = vis_at(0.3, 64).0;
    for n in [32, 128] {
        let v = vis_at(0.3, n).0;
        println!("30 %, {n} radii: {v:.7} (64: {v64:.7})");
        assert!((v - v64).abs() < 1e-5);
    }
}

/// Why the table above sits 0.003–0.006 below the sheet at 10–30 %: the sheet's Gaussian was
/// cut at ±3σ. Averaging the same Debye p = 2 intensities over r̄ ± 3σ only (48-point
/// Gauss–Legendre in r, weight N·a², outside the library's quadrature) gives the sheet's
/// 0.752, 0.509, 0.317 to 0.001, where the Gaussian to ±4σ gives 0.749, 0.503, 0.311.
#[test]
fn washout_sheet_used_a_three_sigma_gaussian() {
    let theta = grid_deg(138.0, 142.0, 0.01);
    let theta_deg: Vec<f64> = theta.iter().map(|t| t.to_degrees()).collect();
    let debye = Debye::new(2).unwrap();
    let (t, w) = gauss_legendre(48).unwrap();
    for (s, sheet) in [(0.10, 0.752), (0.20, 0.509), (0.30, 0.317)] {
        let sigma = 250.0 * s;
        let mut sum = vec![0.0; theta.len()];
        for (t, w) in t.iter().zip(&w) {
            let r: f64 = 250.0 + 3.0 * sigma * t;
            let weight = w * (-0.5 * (3.0 * t).powi(2)).exp() * r * r;
            let i = debye
                .intensities(&Droplet::new(r, 550.0, water()).unwrap(), &theta)
                .unwrap();
            for ((s, a), b) in sum.iter_mut().zip(&i.perp).zip(&i.par) {
                *s += weight * (a + b);
            }
        }
        let (v, _) = visibility(&theta_deg, &sum);
        println!(
            "{:.0} %, Gaussian cut at ±3σ: {v:.4} (sheet {sheet})",
            100.0 * s
        );
        assert!((v - sheet).abs() < 1e-3, "{s}: {v}");
    }
}

/// The same average on 1, 2 and 3 threads is bit-identical (chunks set by the count only,
/// summed in order): 203 radii about 30 µm (chunks of 8), and 3001 about 2 µm (more than
/// 256 × 8, so chunks of 12); and 203 equal-area radii about 30 µm.
#[test]
fn average_is_identical_for_any_thread_count() {
    let theta = grid_deg(130.0, 145.0, 0.25);
    for (dist, radii) in [(lognormal(30.0, 0.2), 203), (lognormal(2.0, 0.3), 3001)] {
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| size_average(&MieModel, &dist, 550.0, water(), &theta, radii).unwrap())
        };
        let one = run(1);
        for threads in [2, 3] {
            let other = run(threads);
            assert_eq!(one, other, "{dist}, {threads} threads");
        }
        println!("{dist}: 1, 2, 3 threads identical ({} radii)", one.radii);
    }
    // The equal-area rule (two accumulations, then a scale) likewise.
    let dist = lognormal(30.0, 0.2);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                size_average_with_rule(
                    &MieModel,
                    &dist,
                    550.0,
                    water(),
                    &theta,
                    203,
                    RadiusRule::EqualArea,
                )
                .unwrap()
            })
    };
    let one = run(1);
    for threads in [2, 3] {
        assert_eq!(one, run(threads), "equal-area, {threads} threads");
    }
}

/// name() gives the canonical CLI form back, and parse(name()) the same distribution.
#[test]
fn names_round_trip() {
    for (spec, r, name) in [
        ("mono", 12.5, "mono"),
        ("Normal:0.1", 250.0, "normal:0.1"),
        (" lognormal:0.05 ", 250.0, "lognormal:0.05"),
        ("gamma:2,3.5", 0.0, "gamma:2,3.5"),
        ("gamma: -0.5 , 2", f64::NAN, "gamma:-0.5,2"),
        ("marshall-palmer:5", -1.0, "marshall-palmer:5"),
    ] {
        let d = SizeDistribution::parse(spec, r).unwrap();
        assert_eq!(d.name(), name);
        assert_eq!(d.to_string(), name);
        let again = SizeDistribution::parse(&d.name(), r).unwrap();
        assert!(again == d || r.is_nan(), "{spec}");
    }
    assert_eq!(
        SizeDistribution::parse("normal:0.1", 250.0).unwrap(),
        SizeDistribution::Normal {
            mean_radius_um: 250.0,
            rel_spread: 0.1
        }
    );
}

fn message(e: Error) -> String {
    e.to_string()
}

/// Bad input is an Error naming the parameter, never a panic.
#[test]
fn bad_input_is_an_error() {
    let forms =
        "mono, normal:SPREAD, lognormal:SPREAD, gamma:MU,LAMBDA_PER_MM, marshall-palmer:RATE_MM_H";
    // Malformed strings list the valid forms.
    for spec in [
        "",
        "gauss:0.1",
        "normal",
        "normal:",
        "normal:abc",
        "normal:0.1,0.2",
        "mono:3",
        "gamma:1",
        "gamma:1,2,3",
        "gamma:a,b",
        "marshall-palmer",
        "lognormal:0.1:2",
    ] {
        let e = message(SizeDistribution::parse(spec, 100.0).unwrap_err());
        assert!(
            e.contains("size_distribution") && e.contains(forms),
            "{spec}: {e}"
        );
    }
    // Zero, negative, NaN and too large parameters name the parameter and its range.
    for (spec, name) in [
        ("normal:0", "rel_spread"),
        ("normal:-0.1", "rel_spread"),
        ("lognormal:0", "rel_spread"),
        ("lognormal:NaN", "rel_spread"),
        ("normal:2", "rel_spread"),
        ("gamma:-1,2", "mu"),
        ("gamma:2,0", "lambda_per_mm"),
        ("gamma:2,-3", "lambda_per_mm"),
        ("gamma:2,inf", "lambda_per_mm"),
        ("marshall-palmer:0", "rain_rate_mm_h"),
        ("marshall-palmer:-5", "rain_rate_mm_h"),
    ] {
        let e = SizeDistribution::parse(spec, 100.0).unwrap_err();
        assert!(
            matches!(e, Error::OutOfRange { name: n, .. } if n == name),
            "{spec}: {e}"
        );
    }
    for (spec, r, name) in [
        ("mono", 0.0, "radius_um"),
        ("normal:0.1", -3.0, "mean_radius_um"),
    ] {
        let e = SizeDistribution::parse(spec, r).unwrap_err();
        assert!(
            matches!(e, Error::OutOfRange { name: n, .. } if n == name),
            "{spec}: {e}"
        );
    }
    // Distributions that yield no drops in the radii that can be averaged.
    for (dist, name) in [
        (normal(0.001, 0.1), "mean_radius_um"),
        (lognormal(1e-3, 0.1), "median_radius_um"),
        (lognormal(1e5, 1.0), "median_radius_um"),
        (
            SizeDistribution::Gamma {
                mu: 2.0,
                lambda_per_mm: 1e-3,
            },
            "lambda_per_mm",
        ),
        (
            SizeDistribution::Gamma {
                mu: -0.99,
                lambda_per_mm: 1.0,
            },
            "lambda_per_mm",
        ),
    ] {
        let e = dist.quadrature(16).unwrap_err();
        println!("{e}");
        assert!(
            matches!(&e, Error::InvalidInput { name: n, .. } if *n == name),
            "{dist}: {e}"
        );
    }
    let ok = lognormal(10.0, 0.1);
    assert!(ok.quadrature(0).is_err());
    assert!(ok.quadrature(usize::MAX).is_err());
    assert!(ok.density_per_um(f64::NAN).is_err());
    assert_eq!(ok.density_per_um(-1.0).unwrap(), 0.0);
    assert!(
        SizeDistribution::Mono { radius_um: 1.0 }
            .density_per_um(1.0)
            .is_err()
    );
    let bad = SizeDistribution::Normal {
        mean_radius_um: f64::NAN,
        rel_spread: 0.1,
    };
    assert!(bad.quadrature(8).is_err() && bad.moment_um(1).is_err());
    // Averaging: wavelength, index, angles, and radii outside Mie's domain (x > 10⁵).
    let th = [2.4];
    assert!(size_average(&MieModel, &ok, 0.0, water(), &th, 8).is_err());
    assert!(size_average(&MieModel, &ok, 550.0, Complex64::new(1.33, -0.1), &th, 8).is_err());
    assert!(size_average(&MieModel, &ok, 550.0, water(), &[4.0], 8).is_err());
    let huge = SizeDistribution::Mono { radius_um: 5e4 };
    let e = size_average(&MieModel, &huge, 550.0, water(), &th, 1).unwrap_err();
    assert!(matches!(e, Error::OutOfRange { name: "x", .. }), "{e}");
    // Convergence: tolerance, counts, angle order, and not converging.
    let conv = |rel_tol, start_radii, max_radii| Convergence {
        rel_tol,
        start_radii,
        max_radii,
    };
    let th2 = [2.3, 2.4, 2.5];
    for c in [
        conv(0.0, 8, 64),
        conv(f64::NAN, 8, 64),
        conv(1e-3, 0, 64),
        conv(1e-3, 128, 64),
    ] {
        assert!(size_average_converged(&MieModel, &ok, 550.0, water(), &th2, &c).is_err());
    }
    let unsorted = [2.5, 2.4];
    assert!(
        size_average_converged(&MieModel, &ok, 550.0, water(), &unsorted, &conv(0.1, 8, 64))
            .is_err()
    );
    let e = size_average_converged(&MieModel, &ok, 550.0, water(), &th2, &conv(1e-12, 2, 8))
        .unwrap_err();
    assert!(matches!(e, Error::NotConverged { .. }), "{e}");
    assert!(phase_change(&[], &[], &[]).is_err());
    assert!(phase_change(&th2, &[1.0; 3], &[1.0; 2]).is_err());
    // Mono converges at once with exactly one radius.
    let mono = SizeDistribution::Mono { radius_um: 20.0 };
    let got = size_average_converged(&MieModel, &mono, 550.0, water(), &th2, &conv(1e-12, 8, 64))
        .unwrap();
    assert_eq!((got.radii, got.average.radii, got.history.len()), (1, 1, 1));
}

/// Arbitrary strings and numbers never panic the parser or the quadrature.
#[test]
fn parser_and_quadrature_never_panic() {
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    let config = Config {
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha));
    let kinds = prop_oneof![
        Just("mono"),
        Just("normal"),
        Just("lognormal"),
        Just("gamma"),
        Just("marshall-palmer"),
        Just("x")
    ];
    let num = prop_oneof![
        any::<f64>(),
        -2.0..2.0f64,
        0.0..50.0f64,
        Just(f64::NAN),
        Just(f64::INFINITY)
    ];
    runner
        .run(
            &(
                kinds,
                num.clone(),
                num.clone(),
                num,
                "[ -~]{0,12}",
                1..40usize,
            ),
            |(kind, a, b, r, junk, n)| {
                for spec in [
                    format!("{kind}:{a}"),
                    format!("{kind}:{a},{b}"),
                    format!("{kind}{junk}"),
                    junk.clone(),
                ] {
                    if let Ok(d) = SizeDistribution::parse(&spec, r) {
                        if let Ok(q) = d.quadrature(n) {
                            let s: f64 = q.weights().iter().sum();
                            prop_assert!((s - 1.0).abs() < 1e-12);
                            prop_assert!(q.radii_um().iter().all(|r| r.is_finite() && *r > 0.0));
                        }
                        let _ = d.moment_um(3);
                        let _ = d.density_per_um(r);
                    }
                }
                Ok(())
            },
        )
        .unwrap();
}
