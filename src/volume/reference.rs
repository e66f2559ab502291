//! Answers known in closed or semi-analytic form for a plane-parallel medium: the oracles
//! the volume integrators are tested against.
//!
//! * Single scattering in a slab of any phase function: [`single_reflected_radiance`],
//!   [`single_transmitted_radiance`], and for isotropic scattering the once-scattered
//!   fractions [`single_reflectance_isotropic`], [`single_transmittance_isotropic`] in
//!   exponential integrals.
//! * The scattering angle of the slab geometry: [`scattering_angle`].
//! * Chandrasekhar's H-function for isotropic scattering, two independent ways:
//!   [`HFunction`] (the nonlinear integral equation, solved once on a grid) and
//!   [`h_function_integral`] (the explicit integral representation).
//! * The semi-infinite isotropic medium from H: [`SemiInfinite`].
//!
//! # Geometry and conventions
//!
//! The slab occupies 0 ≤ z ≤ τ in optical depth, its top face at z = τ. It is index-matched
//! (nothing is reflected or refracted at its faces) and lit on the top by collimated light
//! of irradiance E⊥ (measured on a plane perpendicular to the beam) propagating along
//!
//! d₀ = (√(1 − μ₀²), 0, −μ₀).
//!
//! Light leaving the top toward a viewer propagates along
//! d = (√(1 − μ²) cos φ, √(1 − μ²) sin φ, +μ), light leaving the bottom along
//! d = (√(1 − μ²) cos φ, √(1 − μ²) sin φ, −μ), φ being the azimuth relative to the sun's.
//! The scattering angle Θ between the two propagation directions has cos Θ = d₀ · d.
//!
//! μ₀, μ ∈ (0, 1] are direction cosines, ω ∈ [0, 1] the single-scattering albedo, τ ∈ [0, ∞]
//! the optical thickness, p(Θ) the phase function in sr⁻¹ with ∫ p dΩ = 1 (isotropic:
//! p = 1/(4π)). Radiances are returned relative to the irradiance, L/E⊥ in sr⁻¹.
//! Reflectance and transmittance are fractions of the incident power per unit area of the
//! face, μ₀E⊥: R = ∫ L μ dΩ / (μ₀ E⊥) over the exit hemisphere. The unscattered beam
//! (transmitted along d₀ with weight e^{−τ/μ₀}) is never included.
//!
//! # Sources
//!
//! * Single scattering: van de Hulst, *Multiple Light Scattering* (1980); S. Prahl, PhD
//!   thesis (1988), eqs. 3.30–3.32, as quoted in `validation/references/transport.json`.
//!   Both formulas are the depth integral L = ∫₀^τ ω p E⊥ e^{−t/μ₀} e^{−t′/μ} dt/μ (t′ the
//!   depth still to cross), re-derived here; the exponential-integral fractions are derived
//!   from them (see the functions).
//! * H-function: S. Chandrasekhar, *Radiative Transfer* (1950), ch. V: the equation
//!   H(μ) = 1 + (ω/2) μ H(μ) ∫₀¹ H(μ′)/(μ + μ′) dμ′, its alternative form
//!   1/H(μ) = √(1 − ω) + (ω/2) ∫₀¹ μ′ H(μ′)/(μ + μ′) dμ′ (the form he recommends for
//!   iteration), and the explicit solution in the complex plane, ln H(z) as a Cauchy
//!   integral of ln T along the imaginary axis, T the dispersion function (as summarised in
//!   Wikipedia's "Chandrasekhar's H-function", sections "alternate form" and "explicit
//!   solution in the complex plane"; Kawabata & Limaye, Astrophys. Space Sci. 332, 365
//!   (2011), doi:10.1007/s10509-010-0512-x, compute H to 11 figures from such a closed-form
//!   integral by Gauss–Legendre quadrature). For isotropic scattering T(it) = 1 − ω t
//!   arccot t, and t = cot θ gives the form used here; see [`h_function_integral`].
//! * Semi-infinite medium: R(μ₀) = 1 − H(μ₀)√(1 − ω) and
//!   L/E⊥ = ω μ₀ H(μ) H(μ₀) / (4π (μ + μ₀)) (Chandrasekhar 1950, as quoted in
//!   `transport.json`); the diffuse-illumination identity is derived in
//!   [`SemiInfinite::diffuse_radiance`].

use std::f64::consts::PI;

use crate::error::{Error, Range, Result};
use crate::quadrature::gauss_legendre::dyadic_gauss_legendre;
use crate::quadrature::tanh_sinh::{TANH_SINH_LEVELS, tanh_sinh_half_pi};
use crate::special::{EULER_GAMMA, ei_scaled_asymptotic, ei_series_part, exp_int_e1, exp_int_e2};

/// ω ∈ [0, 1].
const ALBEDO: Range = Range::closed(0.0, 1.0);
/// μ, μ₀ ∈ (0, 1] for the slab answers (grazing directions have no finite answer).
const COSINE: Range = Range::open_closed(0.0, 1.0);
/// μ ∈ [0, 1] for the H-function, which is defined (and equal to 1) at μ = 0.
const H_COSINE: Range = Range::closed(0.0, 1.0);
/// τ ∈ [0, ∞] (∞: a semi-infinite medium).
const THICKNESS: Range = Range {
    min: 0.0,
    max: f64::INFINITY,
    min_inclusive: true,
    max_inclusive: true,
};
/// p ∈ [0, ∞), finite.
const PHASE: Range = Range {
    min: 0.0,
    max: f64::INFINITY,
    min_inclusive: true,
    max_inclusive: false,
};
/// Any finite azimuth.
const AZIMUTH: Range = Range {
    min: f64::NEG_INFINITY,
    max: f64::INFINITY,
    min_inclusive: false,
    max_inclusive: false,
};

// ------------------------------------------------------------------------------------------
// Geometry
// ------------------------------------------------------------------------------------------

/// The face of the slab the light leaves by.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// The lit face z = τ: reflection, d = (…, +μ).
    Top,
    /// The far face z = 0: transmission, d = (…, −μ).
    Bottom,
}

/// The scattering angle Θ ∈ [0, π] (radians) between the sun's propagation direction
/// d₀ = (√(1 − μ₀²), 0, −μ₀) and the exit direction d = (√(1 − μ²) cos φ, √(1 − μ²) sin φ, ±μ)
/// (+ for [`Exit::Top`], − for [`Exit::Bottom`]), so that
///
/// cos Θ = √((1 − μ₀²)(1 − μ²)) cos φ ∓ μ₀ μ.
///
/// φ is the azimuth of the exit direction relative to the sun's, in radians (any finite
/// value). Θ = atan2(|d₀ × d|, d₀ · d), accurate also near 0 and π. Examples: at the top,
/// μ = μ₀, φ = π is exact backscatter (Θ = π); at the bottom, μ = μ₀, φ = 0 is the forward
/// direction (Θ = 0).
pub fn scattering_angle(mu0: f64, mu: f64, phi: f64, exit: Exit) -> Result<f64> {
    COSINE.check("mu0", mu0)?;
    COSINE.check("mu", mu)?;
    AZIMUTH.check("phi", phi)?;
    let sin0 = ((1.0 - mu0) * (1.0 + mu0)).sqrt();
    let sin1 = ((1.0 - mu) * (1.0 + mu)).sqrt();
    let d0 = [sin0, 0.0, -mu0];
    let z = match exit {
        Exit::Top => mu,
        Exit::Bottom => -mu,
    };
    let d = [sin1 * phi.cos(), sin1 * phi.sin(), z];
    let cross = [
        d0[1] * d[2] - d0[2] * d[1],
        d0[2] * d[0] - d0[0] * d[2],
        d0[0] * d[1] - d0[1] * d[0],
    ];
    let sin_theta = (cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]).sqrt();
    let cos_theta = d0[0] * d[0] + d0[1] * d[1] + d0[2] * d[2];
    Ok(sin_theta.atan2(cos_theta))
}

// ------------------------------------------------------------------------------------------
// Single scattering in a slab
// ------------------------------------------------------------------------------------------

fn check_single(omega: f64, tau: f64, mu0: f64, mu: f64, phase: f64) -> Result<()> {
    ALBEDO.check("omega", omega)?;
    THICKNESS.check("tau", tau)?;
    COSINE.check("mu0", mu0)?;
    COSINE.check("mu", mu)?;
    PHASE.check("phase", phase)?;
    Ok(())
}

/// Once-scattered radiance leaving the top of the slab, L/E⊥ in sr⁻¹:
///
/// L/E⊥ = ω p(Θ) μ₀/(μ₀ + μ) · (1 − e^{−τ (1/μ₀ + 1/μ)})
///
/// (van de Hulst 1980; Prahl 1988, eq. 3.30), with 1 − e^{−x} evaluated as −expm1(−x) so
/// that thin slabs keep full relative precision (L → ω p τ/μ as τ → 0). `phase` is
/// p(Θ) in sr⁻¹ at the scattering angle of the geometry ([`scattering_angle`] with
/// [`Exit::Top`]); τ = ∞ gives the semi-infinite medium.
///
/// # Errors
/// [`Error::OutOfRange`] unless ω ∈ [0, 1], τ ∈ [0, ∞], μ₀, μ ∈ (0, 1], p ∈ [0, ∞).
pub fn single_reflected_radiance(
    omega: f64,
    tau: f64,
    mu0: f64,
    mu: f64,
    phase: f64,
) -> Result<f64> {
    check_single(omega, tau, mu0, mu, phase)?;
    let escaped = -(-tau * (1.0 / mu0 + 1.0 / mu)).exp_m1();
    Ok(omega * phase * mu0 / (mu0 + mu) * escaped)
}

/// Once-scattered radiance leaving the bottom of the slab, L/E⊥ in sr⁻¹:
///
/// L/E⊥ = ω p(Θ) μ₀/(μ₀ − μ) · (e^{−τ/μ₀} − e^{−τ/μ}),  with the limit
/// L/E⊥ = ω p(Θ) (τ/μ₀) e^{−τ/μ₀} at μ = μ₀
///
/// (van de Hulst 1980; Prahl 1988, eq. 3.31). Both are computed from one form without
/// cancellation: with b = max(μ, μ₀) and d = τ |μ − μ₀|/(μ μ₀) ≥ 0,
///
/// L/E⊥ = ω p (τ/μ) e^{−τ/b} · (1 − e^{−d})/d,
///
/// where (1 − e^{−d})/d = −expm1(−d)/d → 1 as d → 0, so the function is continuous (and
/// accurate to rounding) across μ = μ₀ and never overflows. `phase` is p(Θ) at the
/// scattering angle of the geometry ([`scattering_angle`] with [`Exit::Bottom`]; μ = μ₀,
/// φ = 0 is the forward direction). The unscattered beam is not included. τ = ∞ gives 0.
///
/// # Errors
/// [`Error::OutOfRange`] unless ω ∈ [0, 1], τ ∈ [0, ∞], μ₀, μ ∈ (0, 1], p ∈ [0, ∞).
pub fn single_transmitted_radiance(
    omega: f64,
    tau: f64,
    mu0: f64,
    mu: f64,
    phase: f64,
) -> Result<f64> {
    check_single(omega, tau, mu0, mu, phase)?;
    if tau == 0.0 {
        return Ok(0.0);
    }
    let attenuation = (-tau / mu0.max(mu)).exp();
    if attenuation == 0.0 {
        return Ok(0.0);
    }
    let d = tau * (mu - mu0).abs() / (mu * mu0);
    let spread = if d == 0.0 { 1.0 } else { -(-d).exp_m1() / d };
    Ok(omega * phase * (tau / mu) * attenuation * spread)
}

/// The once-scattered reflectance of the slab for isotropic scattering (fraction of the
/// incident power μ₀E⊥ leaving the top after exactly one scattering):
///
/// R₁ = (2π/μ₀) ∫₀¹ L(μ) μ dμ = (ω/2) ∫₀¹ μ/(μ + μ₀) (1 − e^{−τ/μ₀ − τ/μ}) dμ
///    = (ω/2) [1 − μ₀ ln(1 + 1/μ₀) − e^{−τ/μ₀} (E₂(τ) − μ₀ E₁(τ)) − μ₀ E₁(τ (1 + μ₀)/μ₀)],
///
/// Eₙ the exponential integrals. Derived here: μ/(μ + μ₀) = 1 − μ₀/(μ + μ₀),
/// ∫₀¹ e^{−τ/μ} dμ = E₂(τ), and with x = 1/μ, ∫₀¹ e^{−τ/μ}/(μ + μ₀) dμ =
/// E₁(τ) − e^{τ/μ₀} E₁(τ (1 + μ₀)/μ₀). τ = ∞ gives the semi-infinite
/// (ω/2)(1 − μ₀ ln(1 + 1/μ₀)), the first-order term in ω of 1 − H(μ₀)√(1 − ω).
/// The bracket cancels as τ → 0 (R₁ ~ τ ln τ): the absolute error stays ~1e−16.
///
/// # Errors
/// [`Error::OutOfRange`] unless ω ∈ [0, 1], τ ∈ [0, ∞], μ₀ ∈ (0, 1].
pub fn single_reflectance_isotropic(omega: f64, tau: f64, mu0: f64) -> Result<f64> {
    ALBEDO.check("omega", omega)?;
    THICKNESS.check("tau", tau)?;
    COSINE.check("mu0", mu0)?;
    let semi = 1.0 - mu0 * (1.0 / mu0).ln_1p();
    if tau == 0.0 {
        return Ok(0.0);
    }
    if tau.is_infinite() {
        return Ok(0.5 * omega * semi);
    }
    let c = (-tau / mu0).exp();
    let bracket =
        semi - c * (exp_int_e2(tau) - mu0 * exp_int_e1(tau)) - mu0 * exp_int_e1(tau / mu0 + tau);
    Ok(0.5 * omega * bracket)
}

/// The once-scattered (diffuse) transmittance of the slab for isotropic scattering
/// (fraction of μ₀E⊥ leaving the bottom after exactly one scattering; the unscattered
/// e^{−τ/μ₀} is not included):
///
/// T₁ = (2π/μ₀) ∫₀¹ L(μ) μ dμ = (ω/2) ∫₀¹ μ/(μ₀ − μ) (e^{−τ/μ₀} − e^{−τ/μ}) dμ
///    = (ω/2) [E₂(τ) − c + μ₀ E₁(τ) + μ₀ c (Ei(τa) − ln a)],
///
/// c = e^{−τ/μ₀}, a = (1 − μ₀)/μ₀, Ei the exponential integral of positive argument.
/// Derived here: μ/(μ₀ − μ) = −1 + μ₀/(μ₀ − μ); the first part gives E₂(τ) − c, and
/// J = ∫₀¹ (c − e^{−τ/μ})/(μ₀ − μ) dμ (regular at μ₀), split into principal values, is
/// −c ln a − PV∫₀¹ e^{−τ/μ}/(μ₀ − μ) dμ, where with x = 1/μ the latter is
/// −E₁(τ) − c Ei(τa). Since Ei(x) = γ + ln x + Σ_{k≥1} x^k/(k·k!), the combination
/// Ei(τa) − ln a = γ + ln τ + Σ (τa)^k/(k·k!) is finite as μ₀ → 1 and is evaluated that
/// way for τa ≤ 40; above, c Ei(τa) = e^{−τ} (e^{−x} Ei(x)) by the asymptotic series, so
/// nothing overflows. τ = 0 and τ = ∞ give 0.
///
/// # Errors
/// [`Error::OutOfRange`] unless ω ∈ [0, 1], τ ∈ [0, ∞], μ₀ ∈ (0, 1].
pub fn single_transmittance_isotropic(omega: f64, tau: f64, mu0: f64) -> Result<f64> {
    ALBEDO.check("omega", omega)?;
    THICKNESS.check("tau", tau)?;
    COSINE.check("mu0", mu0)?;
    if tau == 0.0 || tau.is_infinite() {
        return Ok(0.0);
    }
    let c = (-tau / mu0).exp();
    let a = (1.0 - mu0) / mu0;
    let x = tau * a;
    // c (Ei(τa) − ln a)
    let tail = if x <= 40.0 {
        c * (EULER_GAMMA + tau.ln() + ei_series_part(x))
    } else {
        (-tau).exp() * ei_scaled_asymptotic(x) - c * a.ln()
    };
    let bracket = exp_int_e2(tau) - c + mu0 * (exp_int_e1(tau) + tail);
    Ok(0.5 * omega * bracket)
}

// ------------------------------------------------------------------------------------------
// Chandrasekhar's H-function, isotropic scattering
// ------------------------------------------------------------------------------------------

/// Gauss–Legendre points per panel of the H-function grid.
const H_POINTS: usize = 8;
/// Panels [2^{−k−1}, 2^{−k}], k = 0 … H_PANELS − 1, and [0, 2^{−H_PANELS}].
const H_PANELS: usize = 44;
/// Weight of the new iterate in the damped iteration (see [`HFunction::new`]).
const H_MIX: f64 = 2.0 / 3.0;
/// Iteration limit of [`HFunction::new`]; it needs about 35.
const H_MAX_ITERATIONS: usize = 500;

/// Chandrasekhar's H-function for isotropic scattering of albedo ω, solved once from the
/// nonlinear integral equation in the form
///
/// 1/H(μ) = √(1 − ω) + (ω/2) ∫₀¹ μ′ H(μ′)/(μ + μ′) dμ′,
///
/// on a fixed grid, then evaluated anywhere by the equation itself (Nyström
/// interpolation): [`eval`](Self::eval) costs one sum over the grid.
///
/// # Grid
/// H has a μ ln μ singularity at μ = 0 and the kernel 1/(μ + μ′) a pole at μ′ = −μ, which
/// approaches the interval as μ → 0. The grid is composite Gauss–Legendre (8 points) on
/// the panels [2^{−k−1}, 2^{−k}], k = 0 … 43, plus one panel [0, 2^{−44}]: every panel's
/// distance to both singularities is at least its own length, so each panel's rule
/// converges like 5.8^{−16} ≈ 6·10⁻¹³ for every μ ∈ [0, 1], and the last panel holds a
/// fraction < 10⁻¹³ of the integral. 360 nodes in all.
///
/// # Iteration
/// The plain iteration H ← 1/(√(1 − ω) + K H) has the Jacobian −diag(H²) K at the solution,
/// which is similar to a symmetric positive definite matrix (K is a Cauchy matrix times
/// positive weights) with eigenvalues in (0, λ_max], and λ_max = 1 exactly at ω = 1
/// (eigenvector H: diag(H²) K H = H (1 − √(1 − ω) H)). So at ω = 1 the plain iteration does
/// not converge. The damped iteration H ← (1 − β) H + β/(√(1 − ω) + K H) with β = 2/3 maps
/// that spectrum into [−1/3, 1/3): it converges by a factor ≥ 3 per step for every
/// ω ∈ [0, 1] (about 35 steps to 10⁻¹⁵). If it has not converged in 500 steps,
/// [`Error::NotConverged`].
///
/// # Example
/// ```
/// use droplet::volume::reference::HFunction;
/// let h = HFunction::new(1.0)?;
/// assert!((h.eval(1.0)? - 2.90781).abs() < 5e-6); // Chandrasekhar (1950)
/// # Ok::<(), droplet::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct HFunction {
    omega: f64,
    /// √(1 − ω).
    root: f64,
    nodes: Vec<f64>,
    weights: Vec<f64>,
    values: Vec<f64>,
    /// (ω/2) wⱼ μⱼ H(μⱼ): the Nyström sum's coefficients.
    coefficients: Vec<f64>,
    iterations: usize,
}

impl HFunction {
    /// Solves the H-equation for albedo ω ∈ [0, 1] (see the type's documentation).
    ///
    /// # Errors
    /// [`Error::OutOfRange`] unless ω ∈ [0, 1]; [`Error::NotConverged`] if the iteration
    /// fails.
    pub fn new(omega: f64) -> Result<Self> {
        ALBEDO.check("omega", omega)?;
        let root = (1.0 - omega).sqrt();
        let (nodes, weights) = h_grid()?;
        let n = nodes.len();
        // K_ij = (ω/2) wⱼ μⱼ / (μᵢ + μⱼ), row-major.
        let mut kernel = vec![0.0; n * n];
        for (i, row) in kernel.chunks_exact_mut(n).enumerate() {
            for (j, k) in row.iter_mut().enumerate() {
                *k = 0.5 * omega * weights[j] * nodes[j] / (nodes[i] + nodes[j]);
            }
        }
        let mut values = vec![1.0; n];
        let mut next = vec![0.0; n];
        let mut iterations = 0;
        loop {
            if iterations == H_MAX_ITERATIONS {
                return Err(Error::NotConverged {
                    what: "H-function iteration",
                    iterations,
                });
            }
            iterations += 1;
            let mut change: f64 = 0.0;
            for ((row, h), new) in kernel.chunks_exact(n).zip(&values).zip(&mut next) {
                let kh: f64 = row.iter().zip(&values).map(|(k, h)| k * h).sum();
                *new = (1.0 - H_MIX) * h + H_MIX / (root + kh);
                change = change.max((*new - h).abs());
            }
            std::mem::swap(&mut values, &mut next);
            if !change.is_finite() {
                return Err(Error::NotConverged {
                    what: "H-function iteration",
                    iterations,
                });
            }
            // H ≥ 1, so this is a relative tolerance; the error left is about change/2.
            if change <= 1e-15 {
                break;
            }
        }
        let coefficients = nodes
            .iter()
            .zip(&weights)
            .zip(&values)
            .map(|((mu, w), h)| 0.5 * omega * w * mu * h)
            .collect();
        Ok(Self {
            omega,
            root,
            nodes,
            weights,
            values,
            coefficients,
            iterations,
        })
    }

    /// The albedo ω.
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// The number of iterations the solution took.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// H(μ) for μ ∈ [0, 1], by the equation itself:
    /// H(μ) = 1/(√(1 − ω) + Σⱼ (ω/2) wⱼ μⱼ H(μⱼ)/(μ + μⱼ)).
    ///
    /// # Errors
    /// [`Error::OutOfRange`] unless μ ∈ [0, 1].
    pub fn eval(&self, mu: f64) -> Result<f64> {
        H_COSINE.check("mu", mu)?;
        Ok(self.eval_unchecked(mu))
    }

    fn eval_unchecked(&self, mu: f64) -> f64 {
        let sum: f64 = self
            .nodes
            .iter()
            .zip(&self.coefficients)
            .map(|(m, c)| c / (mu + m))
            .sum();
        1.0 / (self.root + sum)
    }

    /// The moment αₙ = ∫₀¹ H(μ) μⁿ dμ, by the grid's quadrature. Chandrasekhar's relation
    /// α₀ = 2 (1 − √(1 − ω))/ω (α₀ = 1 at ω = 0) checks the solution.
    pub fn moment(&self, n: u32) -> f64 {
        self.nodes
            .iter()
            .zip(&self.weights)
            .zip(&self.values)
            .map(|((mu, w), h)| w * h * mu.powi(n as i32))
            .sum()
    }
}

/// The composite Gauss–Legendre grid on [0, 1] of [`HFunction`].
fn h_grid() -> Result<(Vec<f64>, Vec<f64>)> {
    dyadic_gauss_legendre(H_POINTS, H_PANELS)
}

/// Chandrasekhar's explicit integral representation of the isotropic H-function, the
/// check on [`HFunction`] that shares nothing with it:
///
/// ln H(μ) = −(μ/π) ∫₀^{π/2} ln(1 − ω θ cot θ) / (cos²θ + μ² sin²θ) dθ,  ω ∈ [0, 1], μ ∈ [0, 1].
///
/// This is the general solution ln H(z) = −(z/π) ∫₀^∞ ln T(it)/(t² + z²) dt, T the
/// dispersion function (Chandrasekhar 1950, ch. V), with T(it) = 1 − ω t arccot t for
/// isotropic scattering and t = cot θ. (Checks: as ω → 0 it gives
/// H ≈ 1 + (ω/2) μ ln((1 + μ)/μ), the first iterate of the H-equation; as μ → 0 the kernel
/// μ/(cos²θ + μ² sin²θ) tends to (π/2) δ(θ − π/2), so H(0) = 1.)
///
/// Evaluated by tanh-sinh quadrature on [0, π/2] with both θ and π/2 − θ formed exactly,
/// which copes with the logarithmic singularity at θ = 0 when ω = 1 and the peak of width μ
/// at θ = π/2. The logarithm is taken without cancellation at both ends: as
/// ln_1p(−ω θ cot θ) where its argument is near 1 (θ → π/2, cot θ = tan(π/2 − θ)), and as
/// ln((1 − ω) + ω (1 − θ cot θ)) where it is near 0, with 1 − θ cot θ ≈ θ²/3 from its
/// series below θ = 0.1. The step is halved until two estimates agree to 10⁻¹³ (the error
/// is then far smaller: it agrees with [`HFunction`] to ~10⁻¹⁴).
///
/// # Errors
/// [`Error::OutOfRange`] unless ω ∈ [0, 1] and μ ∈ [0, 1]; [`Error::NotConverged`] if the
/// quadrature does not settle (not seen in that domain).
pub fn h_function_integral(omega: f64, mu: f64) -> Result<f64> {
    ALBEDO.check("omega", omega)?;
    H_COSINE.check("mu", mu)?;
    if omega == 0.0 || mu == 0.0 {
        return Ok(1.0);
    }
    let mu2 = mu * mu;
    let integrand = |theta: f64, delta: f64| {
        // ln(1 − ω θ cot θ), cot θ = tan δ: near θ = π/2 the argument is close to 1, so
        // ln_1p; near θ = 0 it may be close to 0, so (1 − ω) + ω (1 − θ cot θ).
        let x_cot_x = theta * delta.tan();
        let log_g = if omega * x_cot_x < 0.5 {
            (-omega * x_cot_x).ln_1p()
        } else {
            ((1.0 - omega) + omega * one_minus_x_cot_x(theta, delta)).ln()
        };
        let (sd, cd) = delta.sin_cos();
        log_g / (sd * sd + mu2 * cd * cd)
    };
    let integral = tanh_sinh_half_pi(integrand, 1e-13).ok_or(Error::NotConverged {
        what: "H-function explicit integral",
        iterations: TANH_SINH_LEVELS,
    })?;
    Ok((-mu / PI * integral).exp())
}

/// 1 − x cot x on [0, π/2], given x and π/2 − x: its Taylor series
/// x²/3 + x⁴/45 + 2x⁶/945 + x⁸/4725 + 2x¹⁰/93555 + … below 0.1 (terms fall by
/// (x/π)² ≤ 10⁻³, so five terms are exact to rounding), else 1 − x tan(π/2 − x).
fn one_minus_x_cot_x(x: f64, complement: f64) -> f64 {
    if x < 0.1 {
        let x2 = x * x;
        x2 * (1.0 / 3.0
            + x2 * (1.0 / 45.0 + x2 * (2.0 / 945.0 + x2 * (1.0 / 4725.0 + x2 * (2.0 / 93555.0)))))
    } else {
        1.0 - x * complement.tan()
    }
}

// ------------------------------------------------------------------------------------------
// Semi-infinite isotropic medium
// ------------------------------------------------------------------------------------------

/// A semi-infinite, index-matched medium of isotropic scatterers with albedo ω, lit from
/// above: every answer follows from its [`HFunction`].
#[derive(Debug, Clone)]
pub struct SemiInfinite {
    h: HFunction,
}

impl SemiInfinite {
    /// Solves H for albedo ω ∈ [0, 1].
    ///
    /// # Errors
    /// As [`HFunction::new`].
    pub fn new(omega: f64) -> Result<Self> {
        Ok(Self {
            h: HFunction::new(omega)?,
        })
    }

    /// The H-function.
    pub fn h(&self) -> &HFunction {
        &self.h
    }

    /// The albedo ω.
    pub fn omega(&self) -> f64 {
        self.h.omega
    }

    /// Reflectance for collimated light at μ₀ (reflected power / incident power μ₀E⊥):
    /// R(μ₀) = 1 − H(μ₀) √(1 − ω) (Chandrasekhar 1950). It equals
    /// (2π/μ₀) ∫₀¹ (L/E⊥)(μ, μ₀) μ dμ of [`radiance`](Self::radiance), by the H-equation.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] unless μ₀ ∈ (0, 1].
    pub fn reflectance(&self, mu0: f64) -> Result<f64> {
        COSINE.check("mu0", mu0)?;
        Ok(1.0 - self.h.root * self.h.eval_unchecked(mu0))
    }

    /// Reflected radiance for collimated light at μ₀, seen at μ (any azimuth: isotropic
    /// scattering makes it azimuth-independent), L/E⊥ in sr⁻¹:
    /// L/E⊥ = ω μ₀ H(μ) H(μ₀) / (4π (μ + μ₀)) (Chandrasekhar 1950). Reciprocity: the
    /// BRDF L/(μ₀E⊥) is symmetric in μ, μ₀ (L itself is not: it carries the cosine μ₀).
    ///
    /// # Errors
    /// [`Error::OutOfRange`] unless μ₀, μ ∈ (0, 1].
    pub fn radiance(&self, mu0: f64, mu: f64) -> Result<f64> {
        COSINE.check("mu0", mu0)?;
        COSINE.check("mu", mu)?;
        let (h, h0) = (self.h.eval_unchecked(mu), self.h.eval_unchecked(mu0));
        Ok(self.h.omega * mu0 * h * h0 / (4.0 * PI * (mu + mu0)))
    }

    /// Spherical albedo A = 2 ∫₀¹ R(μ₀) μ₀ dμ₀ = 1 − 2 √(1 − ω) α₁, α₁ = ∫₀¹ H μ dμ (from
    /// the grid). It is also the albedo under uniform diffuse illumination.
    pub fn spherical_albedo(&self) -> f64 {
        1.0 - 2.0 * self.h.root * self.h.moment(1)
    }

    /// Reflected radiance under uniform diffuse illumination of radiance Lₑ from the whole
    /// upper hemisphere, L(μ)/Lₑ = 1 − H(μ) √(1 − ω).
    ///
    /// Derivation: radiance Lₑ arriving from the solid angle dΩ₀ = dμ₀ dφ₀ around μ₀ is
    /// collimated irradiance E⊥ = Lₑ dΩ₀ (perpendicular to its direction; the cosine μ₀ is
    /// already inside [`radiance`](Self::radiance)), so
    /// L(μ)/Lₑ = ∫₀¹ ∫₀^{2π} (L/E⊥)(μ, μ₀) dφ₀ dμ₀ = (ω/2) H(μ) ∫₀¹ μ₀ H(μ₀)/(μ + μ₀) dμ₀,
    /// and by the H-equation the integral is (2/ω)(1/H(μ) − √(1 − ω)). (Weighting the
    /// integrand by a further μ₀ would count the cosine twice.) By reciprocity this is
    /// also R(μ) of [`reflectance`](Self::reflectance); at ω = 1 it is 1, the white
    /// furnace.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] unless μ ∈ (0, 1].
    pub fn diffuse_radiance(&self, mu: f64) -> Result<f64> {
        COSINE.check("mu", mu)?;
        Ok(1.0 - self.h.root * self.h.eval_unchecked(mu))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quadrature::gauss_legendre;

    /// ∫ₐᵇ f by an n-point Gauss–Legendre rule.
    fn gl(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
        let (x, w) = gauss_legendre(n).unwrap();
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        x.iter()
            .zip(&w)
            .map(|(x, w)| half * w * f(mid + half * x))
            .sum()
    }

    const ISO: f64 = 1.0 / (4.0 * PI);

    #[test]
    fn reflected_radiance_matches_the_depth_integral() {
        for (omega, tau, mu0, mu) in [
            (0.8, 2.0, 1.0, 0.5),
            (1.0, 0.01, 0.3, 0.9),
            (0.5, 7.0, 0.2, 0.1),
        ] {
            let got = single_reflected_radiance(omega, tau, mu0, mu, ISO).unwrap();
            let want = gl(
                |t| omega * ISO * (-t / mu0).exp() * (-t / mu).exp() / mu,
                0.0,
                tau,
                60,
            );
            assert!((got - want).abs() <= 1e-13 * want, "{got} vs {want}");
        }
    }

    #[test]
    fn transmitted_radiance_matches_the_depth_integral_across_mu0() {
        let (omega, tau, mu0) = (0.9, 1.5, 0.6);
        let depth = |mu: f64| {
            gl(
                |t| omega * ISO * (-t / mu0).exp() * (-(tau - t) / mu).exp() / mu,
                0.0,
                tau,
                60,
            )
        };
        let limit = omega * ISO * tau / mu0 * (-tau / mu0).exp();
        assert!(
            (single_transmitted_radiance(omega, tau, mu0, mu0, ISO).unwrap() - limit).abs() < 1e-16
        );
        for k in 1..=15 {
            for sign in [-1.0, 1.0] {
                let mu = mu0 * (1.0 + sign * 10f64.powi(-k));
                let got = single_transmitted_radiance(omega, tau, mu0, mu, ISO).unwrap();
                let want = depth(mu);
                assert!(
                    (got - want).abs() <= 2e-15 * want,
                    "mu = {mu}: {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn exponential_integrals_match_quadrature() {
        for x in [1e-6, 0.3, 1.0, 1.0000001, 2.5, 10.0, 60.0] {
            // E_n(x) = ∫₁^∞ e^{−x t}/tⁿ dt = ∫₀¹ e^{−x/s} s^{n−2} ds; split for accuracy.
            for n in [1, 2] {
                let f = |s: f64| (-x / s).exp() * s.powi(n - 2);
                let cuts: Vec<f64> = std::iter::once(0.0)
                    .chain((0..=14).rev().map(|k| 10f64.powi(-k)))
                    .collect();
                let want: f64 = cuts.windows(2).map(|p| gl(f, p[0], p[1], 40)).sum();
                let got = if n == 1 { exp_int_e1(x) } else { exp_int_e2(x) };
                assert!(
                    (got - want).abs() <= 1e-13 * want,
                    "E{n}({x}) = {got}, want {want}"
                );
            }
        }
        // Ei(x) − γ − ln x = ∫₀ˣ (e^t − 1)/t dt; and e^{−x} Ei(x) at the switch point.
        for x in [0.5, 5.0, 40.0] {
            let want = gl(|t| t.exp_m1() / t, 0.0, x, 80);
            assert!((ei_series_part(x) - want).abs() <= 1e-13 * want);
        }
        let at_40 = (-40f64).exp() * (EULER_GAMMA + 40f64.ln() + ei_series_part(40.0));
        assert!((ei_scaled_asymptotic(40.0) - at_40).abs() < 1e-14 * at_40);
    }

    #[test]
    fn once_scattered_fractions_match_the_hemispherical_integral() {
        for (omega, tau, mu0) in [
            (0.8, 2.0, 1.0),
            (1.0, 0.05, 0.5),
            (0.9, 1.0, 0.999999),
            (0.6, 3.0, 0.3),
            (1.0, 20.0, 0.1),
            (1.0, 0.7, 0.05),
        ] {
            let r = single_reflectance_isotropic(omega, tau, mu0).unwrap();
            let t = single_transmittance_isotropic(omega, tau, mu0).unwrap();
            let lr = |mu: f64| single_reflected_radiance(omega, tau, mu0, mu, ISO).unwrap() * mu;
            let lt = |mu: f64| single_transmitted_radiance(omega, tau, mu0, mu, ISO).unwrap() * mu;
            let hemi = |f: &dyn Fn(f64) -> f64| -> f64 {
                let mut cuts = vec![0.0, 0.01, 0.1, mu0, 1.0];
                cuts.sort_by(f64::total_cmp);
                cuts.dedup();
                2.0 * PI / mu0 * cuts.windows(2).map(|p| gl(f, p[0], p[1], 64)).sum::<f64>()
            };
            let (rq, tq) = (hemi(&lr), hemi(&lt));
            assert!(
                (r - rq).abs() < 1e-12,
                "R1({omega}, {tau}, {mu0}) = {r} vs {rq}"
            );
            assert!(
                (t - tq).abs() < 1e-12,
                "T1({omega}, {tau}, {mu0}) = {t} vs {tq}"
            );
        }
        // Thin conservative slab: everything removed from the beam is scattered once.
        let (tau, mu0) = (1e-5, 0.7);
        let once = single_reflectance_isotropic(1.0, tau, mu0).unwrap()
            + single_transmittance_isotropic(1.0, tau, mu0).unwrap();
        let removed = -(-tau / mu0).exp_m1();
        assert!((once - removed).abs() < 1e-3 * removed);
        // Semi-infinite limit.
        let r = single_reflectance_isotropic(0.5, f64::INFINITY, 0.5).unwrap();
        assert!((r - 0.25 * (1.0 - 0.5 * 3f64.ln())).abs() < 1e-16);
        let far = single_reflectance_isotropic(0.5, 1e3, 0.5).unwrap();
        assert!((far - r).abs() < 1e-16);
    }

    #[test]
    fn scattering_angle_geometry() {
        let back = scattering_angle(0.6, 0.6, PI, Exit::Top).unwrap();
        assert!((back - PI).abs() < 1e-15);
        let fwd = scattering_angle(0.6, 0.6, 0.0, Exit::Bottom).unwrap();
        assert!(fwd.abs() < 1e-15);
        // Sun overhead, viewer at μ = 0.5 on top: cos Θ = −μ₀μ = −0.5.
        let t = scattering_angle(1.0, 0.5, 1.234, Exit::Top).unwrap();
        assert!((t - 2.0 * PI / 3.0).abs() < 1e-15);
        // The closed form.
        let (mu0, mu, phi): (f64, f64, f64) = (0.3, 0.8, 0.7);
        let c = ((1.0 - mu0 * mu0) * (1.0 - mu * mu)).sqrt() * phi.cos();
        for (exit, z) in [(Exit::Top, -mu0 * mu), (Exit::Bottom, mu0 * mu)] {
            let got = scattering_angle(mu0, mu, phi, exit).unwrap().cos();
            assert!((got - (c + z)).abs() < 1e-15);
        }
    }

    #[test]
    fn h_methods_agree() {
        let mut worst: f64 = 0.0;
        for omega in [0.1, 0.5, 0.9, 0.99, 0.999, 1.0] {
            let h = HFunction::new(omega).unwrap();
            assert!(h.iterations() < 60, "{} iterations", h.iterations());
            for mu in [0.0, 1e-9, 1e-4, 0.01, 0.1, 0.3, 0.5, 0.77, 1.0] {
                let a = h.eval(mu).unwrap();
                let b = h_function_integral(omega, mu).unwrap();
                worst = worst.max((a - b).abs());
                assert!((a - b).abs() < 1e-11, "omega {omega}, mu {mu}: {a} vs {b}");
            }
        }
        eprintln!("H: equation vs explicit integral, worst difference {worst:.1e}");
    }

    #[test]
    fn h_moments() {
        for omega in [0.0, 0.3, 0.9, 1.0] {
            let h = HFunction::new(omega).unwrap();
            let root = (1.0 - omega).sqrt();
            let alpha0 = if omega == 0.0 {
                1.0
            } else {
                2.0 * (1.0 - root) / omega
            };
            assert!(
                (h.moment(0) - alpha0).abs() < 1e-12,
                "{omega}: {}",
                h.moment(0)
            );
        }
        // Conservative case: α₁ = 2/√3 (Chandrasekhar 1950, ch. V).
        let h = HFunction::new(1.0).unwrap();
        assert!(
            (h.moment(1) - 2.0 / 3f64.sqrt()).abs() < 1e-12,
            "{}",
            h.moment(1)
        );
    }

    #[test]
    fn out_of_range_inputs_name_the_parameter() {
        let name = |e: Error| match e {
            Error::OutOfRange { name, .. } => name,
            other => panic!("{other:?}"),
        };
        assert_eq!(name(HFunction::new(1.1).unwrap_err()), "omega");
        assert_eq!(name(HFunction::new(f64::NAN).unwrap_err()), "omega");
        assert_eq!(name(h_function_integral(0.5, -0.1).unwrap_err()), "mu");
        assert_eq!(
            name(single_reflected_radiance(0.5, -1.0, 0.5, 0.5, ISO).unwrap_err()),
            "tau"
        );
        assert_eq!(
            name(single_transmitted_radiance(0.5, 1.0, 0.0, 0.5, ISO).unwrap_err()),
            "mu0"
        );
        assert_eq!(
            name(single_transmitted_radiance(0.5, 1.0, 0.5, 0.5, f64::INFINITY).unwrap_err()),
            "phase"
        );
        assert_eq!(
            name(scattering_angle(0.5, 0.5, f64::NAN, Exit::Top).unwrap_err()),
            "phi"
        );
    }
}
