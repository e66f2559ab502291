//! An adding–doubling solver of the scalar radiative transfer equation in a homogeneous
//! plane-parallel slab, written for the tests (independent of the library's transport code;
//! it uses only the phase function's values and Gauss–Legendre nodes).
//!
//! # Method
//!
//! Radiance is represented at the nodes μᵢ of an n-point Gauss–Legendre rule on (0, 1) in
//! each hemisphere ("double Gauss"), plus nodes of zero weight (the view directions: they
//! receive light but return none into the field), plus one collimated state B: the sun's
//! beam of irradiance E⊥ = 1 travelling down at μ₀. The azimuth is expanded in Fourier
//! modes: for mode m the phase function enters as
//!
//! ```text
//! P_m(μ, μ′) = (1/2π) ∫₀^{2π} p(cos Θ) cos mφ dφ,   cos Θ = ∓μμ′ + √(1−μ²)√(1−μ′²) cos φ
//! ```
//!
//! (− for reflection: down in, up out; + for transmission), by Gauss–Legendre on [0, π] in
//! pieces graded toward φ = 0 where a forward peak sits. The radiance at relative azimuth φ
//! is L(φ) = Σ_m (2 − δ_m0) L_m cos mφ; the fluxes need only m = 0.
//!
//! A layer of thickness δ = τ/2^k (k such that δ ≤ 2⁻²⁴ τ… and at most 10⁻⁶) starts from
//! single scattering (the infinitesimal generator): for diffuse input at node j (quadrature
//! weight cⱼ = 2π wⱼ),
//! R_ij = ω δ cⱼ P_m(−μᵢ, μⱼ)/μᵢ, T_ij = δ_ij (1 − δ/μᵢ) + ω δ cⱼ P_m(μᵢ, μⱼ)/μᵢ, and for the
//! beam R_iB = ω δ P_m(−μᵢ, μ₀)/μᵢ, T_iB likewise, T_BB = e^{−δ/μ₀}. Its error is O(δ²)
//! per layer, O(δτ) in the end. Doubling a homogeneous layer (the same R and T from either
//! side, by the mirror symmetry of p(cos Θ)):
//!
//! ```text
//! Γ = (I − R R)⁻¹,   R₂ = R + T Γ R T,   T₂ = T Γ T.
//! ```
//!
//! For m = 0 the discrete phase matrix of each input column is rescaled so that
//! Σᵢ cᵢ (P(−μᵢ, μⱼ) + P(μᵢ, μⱼ)) = 1 (the quadrature of ∫ p dΩ = 1), which makes the
//! solver conserve energy exactly at ω = 1; the same factor multiplies the column in every
//! mode. The remaining error is that of the n-point rule on the azimuth-averaged phase
//! function; a test compares two orders to bound it.

use std::f64::consts::PI;

use droplet::quadrature::gauss_legendre;

/// The slab's answers, for E⊥ = 1 along μ₀ (radiances per unit E⊥, the beam excluded).
#[derive(Debug, Clone, Copy)]
pub struct SlabAnswer {
    pub reflectance: f64,
    /// Including the unscattered beam.
    pub transmittance: f64,
    pub radiance_up: f64,
    pub radiance_down: f64,
}

/// A slab problem.
pub struct Problem<'a> {
    pub albedo: f64,
    pub tau: f64,
    pub mu0: f64,
    pub view_mu: f64,
    /// Relative azimuth of the view (0: the sun's azimuth of travel).
    pub azimuth: f64,
    /// p(cos Θ), normalised to ∫ p dΩ = 1.
    pub phase: &'a dyn Fn(f64) -> f64,
    /// Gauss nodes per hemisphere.
    pub nodes: usize,
    /// Fourier modes 0..modes (1: azimuth-averaged radiances).
    pub modes: usize,
}

/// Dense row-major square matrix helpers.
fn mul(a: &[f64], b: &[f64], n: usize) -> Vec<f64> {
    let mut c = vec![0.0; n * n];
    for i in 0..n {
        for k in 0..n {
            let aik = a[i * n + k];
            if aik == 0.0 {
                continue;
            }
            for j in 0..n {
                c[i * n + j] += aik * b[k * n + j];
            }
        }
    }
    c
}

/// Solves A X = B (n × n each) by Gaussian elimination with partial pivoting.
fn solve(mut a: Vec<f64>, mut b: Vec<f64>, n: usize) -> Vec<f64> {
    for col in 0..n {
        let piv = (col..n)
            .max_by(|&x, &y| a[x * n + col].abs().total_cmp(&a[y * n + col].abs()))
            .unwrap();
        if piv != col {
            for j in 0..n {
                a.swap(col * n + j, piv * n + j);
                b.swap(col * n + j, piv * n + j);
            }
        }
        let d = a[col * n + col];
        assert!(d.abs() > 1e-300, "singular doubling matrix");
        for row in col + 1..n {
            let f = a[row * n + col] / d;
            if f == 0.0 {
                continue;
            }
            for j in col..n {
                a[row * n + j] -= f * a[col * n + j];
            }
            for j in 0..n {
                b[row * n + j] -= f * b[col * n + j];
            }
        }
    }
    for col in (0..n).rev() {
        let d = a[col * n + col];
        for j in 0..n {
            let mut s = b[col * n + j];
            for k in col + 1..n {
                s -= a[col * n + k] * b[k * n + j];
            }
            b[col * n + j] = s / d;
        }
    }
    b
}

/// The φ nodes and weights on [0, π]: 24-point Gauss–Legendre on pieces graded toward 0
/// (where a forward peak sits) and then at most 0.05 wide, so that cos mφ up to m = 48
/// (≤ 0.4 periods a piece) is integrated to rounding.
fn azimuth_rule() -> (Vec<f64>, Vec<f64>) {
    let gl = gauss_legendre(24).unwrap();
    let mut edges = vec![0.0, 0.003, 0.01, 0.03];
    let steps = ((PI - 0.03) / 0.05).ceil() as usize;
    edges.extend((1..=steps).map(|k| 0.03 + (PI - 0.03) * k as f64 / steps as f64));
    let (mut phi, mut wt) = (Vec::new(), Vec::new());
    for e in edges.windows(2) {
        let (mid, half) = (0.5 * (e[0] + e[1]), 0.5 * (e[1] - e[0]));
        for (x, w) in gl.0.iter().zip(&gl.1) {
            phi.push(mid + half * x);
            wt.push(half * w);
        }
    }
    (phi, wt)
}

/// P_m = (1/2π) ∫₀^{2π} p(a + b cos φ) cos mφ dφ for m = 0..modes.
fn azimuth_moments(
    phase: &dyn Fn(f64) -> f64,
    a: f64,
    b: f64,
    cos_table: &[Vec<f64>],
    rule: &(Vec<f64>, Vec<f64>),
) -> Vec<f64> {
    let values: Vec<f64> = rule
        .0
        .iter()
        .zip(&rule.1)
        .map(|(phi, w)| w * phase((a + b * phi.cos()).clamp(-1.0, 1.0)))
        .collect();
    cos_table
        .iter()
        .map(|c| values.iter().zip(c).map(|(v, c)| v * c).sum::<f64>() / PI)
        .collect()
}

/// Solves the problem.
pub fn solve_slab(p: &Problem) -> SlabAnswer {
    let (x, w) = gauss_legendre(p.nodes).unwrap();
    // Nodes on (0, 1).
    let mu: Vec<f64> = x.iter().map(|x| 0.5 * (x + 1.0)).collect();
    let c: Vec<f64> = w.iter().map(|w| 2.0 * PI * 0.5 * w).collect();
    let ng = p.nodes;
    // States: ng Gauss nodes, the view node, the beam.
    let (v, bm) = (ng, ng + 1);
    let n = ng + 2;
    let mus: Vec<f64> = mu.iter().copied().chain([p.view_mu, p.mu0]).collect();
    let weight = |j: usize| if j < ng { c[j] } else { 0.0 };
    let rule = azimuth_rule();
    let cos_table: Vec<Vec<f64>> = (0..p.modes)
        .map(|m| rule.0.iter().map(|phi| (m as f64 * phi).cos()).collect())
        .collect();
    let sin = |m: f64| (1.0 - m * m).max(0.0).sqrt();

    // Thin layer.
    let mut k = 0;
    while p.tau / 2f64.powi(k) > 1e-6 || k < 24 {
        k += 1;
    }
    let delta = p.tau / 2f64.powi(k);

    // The mode-0 normalisation of each input column j (Gauss nodes and the beam).
    let inputs: Vec<usize> = (0..ng).chain([bm]).collect();
    // moments[(i * n + j) * 2 + up][m]
    let mut moments = vec![Vec::new(); n * n * 2];
    for i in 0..n {
        if i == bm {
            continue;
        }
        for &j in &inputs {
            let (mi, mj) = (mus[i], mus[j]);
            for up in [false, true] {
                let a = if up { -mi * mj } else { mi * mj };
                moments[(i * n + j) * 2 + usize::from(up)] =
                    azimuth_moments(p.phase, a, sin(mi) * sin(mj), &cos_table, &rule);
            }
        }
    }
    let moment =
        |i: usize, j: usize, up: bool, m: usize| moments[(i * n + j) * 2 + usize::from(up)][m];
    let mut norm = vec![1.0; n];
    for &j in &inputs {
        let s: f64 = (0..ng)
            .map(|i| c[i] * (moment(i, j, true, 0) + moment(i, j, false, 0)))
            .sum();
        norm[j] = 1.0 / s;
    }

    let mut up_rad = 0.0;
    let mut down_rad = 0.0;
    let (mut refl, mut trans) = (0.0, 0.0);
    for m in 0..p.modes {
        let mut r = vec![0.0; n * n];
        let mut t = vec![0.0; n * n];
        for i in 0..n {
            if i == bm {
                continue;
            }
            for &j in &inputs {
                let cj = if j == bm { 1.0 } else { weight(j) };
                let f = p.albedo * delta * cj * norm[j] / mus[i];
                r[i * n + j] = f * moment(i, j, true, m);
                t[i * n + j] += f * moment(i, j, false, m);
            }
            t[i * n + i] += 1.0 - delta / mus[i];
        }
        t[bm * n + bm] = (-delta / p.mu0).exp();
        for _ in 0..k {
            let rr = mul(&r, &r, n);
            let mut a = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    a[i * n + j] = f64::from(u8::from(i == j)) - rr[i * n + j];
                }
            }
            // Γ T and Γ R T.
            let gt = solve(a.clone(), t.clone(), n);
            let rt = mul(&r, &t, n);
            let grt = solve(a, rt, n);
            let r2 = {
                let mut x = mul(&t, &grt, n);
                for (xi, ri) in x.iter_mut().zip(&r) {
                    *xi += ri;
                }
                x
            };
            t = mul(&t, &gt, n);
            r = r2;
        }
        let factor = if m == 0 { 1.0 } else { 2.0 };
        let cos_m = (m as f64 * p.azimuth).cos();
        up_rad += factor * cos_m * r[v * n + bm];
        down_rad += factor * cos_m * t[v * n + bm];
        if m == 0 {
            let up: f64 = (0..ng).map(|i| c[i] * mu[i] * r[i * n + bm]).sum();
            let dn: f64 = (0..ng).map(|i| c[i] * mu[i] * t[i * n + bm]).sum();
            refl = up / p.mu0;
            trans = (dn + p.mu0 * t[bm * n + bm]) / p.mu0;
        }
    }
    SlabAnswer {
        reflectance: refl,
        transmittance: trans,
        radiance_up: up_rad,
        radiance_down: down_rad,
    }
}
