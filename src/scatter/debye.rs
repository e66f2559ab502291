//! The Debye series: each Mie partial wave split into the wave reflected off the drop (p = 0,
//! with diffraction) and the waves that enter, make p − 1 internal reflections and leave
//! (p ≥ 1). The p = 2 term alone is the primary rainbow with its supernumeraries, free of the
//! p = 0 ripple and of every other order.
//!
//! ```
//! use droplet::scatter::debye::Debye;
//! use num_complex::Complex64;
//!
//! let rainbow = Debye::new(2)?;
//! let (s1, _s2) = rainbow.amplitudes(1000.0, Complex64::new(1.333, 0.0), &[139f64.to_radians()])?;
//! assert!((s1[0].norm_sqr() / 1e6 - 0.68367).abs() < 1e-5); // the pinned value of tests/debye.rs
//! # Ok::<(), droplet::Error>(())
//! ```
//!
//! # The series (Hovenac & Lock 1992)
//!
//! With the Riccati–Bessel functions ψₙ(z) = z jₙ(z), ξₙ = ψₙ + iχₙ = z hₙ⁽¹⁾(z) (outgoing)
//! and ζₙ = ψₙ − iχₙ = 2ψₙ − ξₙ = z hₙ⁽²⁾(z) (incoming), χₙ = z yₙ, primes d/dz, arguments x
//! outside and y = mx inside, E. A. Hovenac and J. A. Lock, "Assessing the contributions of
//! surface waves and complex rays to far-field Mie scattering by use of the Debye series",
//! J. Opt. Soc. Am. A 9, 781 (1992), define for aₙ
//!
//! * D = ξ(x) ζ′(y) − m ξ′(x) ζ(y),
//! * R₂₂ = [m ζ′(x) ζ(y) − ζ(x) ζ′(y)]/D (external reflection),
//! * R₁₁ = [m ξ′(x) ξ(y) − ξ(x) ξ′(y)]/D (internal reflection),
//! * T₁₂ = −2i/D, T₂₁ = m T₁₂ (transmission in and out),
//!
//! and the same for bₙ with m moved to the other product. Then
//!
//! a⁽⁰⁾ = (1 − R₂₂)/2,  a⁽ᵖ⁾ = −½ T₂₁T₁₂ R₁₁ᵖ⁻¹ (p ≥ 1),  Σₚ a⁽ᵖ⁾ = ½[1 − R₂₂ − T₂₁T₁₂/(1 − R₁₁)] = aₙ,
//!
//! and the amplitudes S₁,ₚ, S₂,ₚ are the Mie sums over a⁽ᵖ⁾, b⁽ᵖ⁾. Conventions are Bohren &
//! Huffman's, as in [`crate::scatter::mie`]: e^{−iωt}, m = n + ik with k ≥ 0 absorbing.
//!
//! # How it is computed without overflow
//!
//! Written with the functions themselves the factors overflow (ζ(y) ~ e^{Im y}, ξ(x) grows
//! super-exponentially for n > x). As in Shen & Wang (H. Shen and L. Wang, Appl. Opt. 49,
//! 2422 (2010)) and stable Mie codes, every factor is written with logarithmic derivatives
//! and bounded ratios instead; the forms, derived here from Hovenac & Lock's definitions and
//! checked against a 50-digit evaluation of them, are given where they are computed (the
//! private `waves`). tests/debye.rs checks that the orders sum back to the Mie coefficients.
//!
//! # Number of terms
//!
//! Order p needs more partial waves than Wiscombe's N = x + 4.05x^{1/3} + 2 (the waves
//! just beyond the edge tunnel in and out with an internal reflection factor close to 1).
//! Each order keeps the waves down to 10⁻¹⁴ of its largest coefficient, computed to
//! ⌊x + 8x^{1/3} + 16⌋ and, when a bound says that is short (absorbing drops at high p),
//! to ⌊X + 8X^{1/3} + 16⌋, X = max(x, Re(m) x); the rule is stated in full at the private
//! `waves_for`.
//!
//! # Domain
//!
//! The Mie domain (x ∈ [10⁻⁶, 10⁵], Re m ∈ (0, 10], Im m ∈ [0, 10]) and p ≤ [`MAX_ORDER`].
//! Re m < 1 (a bubble) needs nothing special here: the same formulas hold and the sum is
//! tested against Mie at m = 0.75.

use num_complex::Complex64;

use crate::error::{Error, Range, Result};
use crate::scatter::mie::{amplitude_sums, check_domain, log_derivative};
use crate::scatter::model::{
    Droplet, Intensities, ModelEfficiencies, ScatteringModel, check_angles,
};

/// The highest order p accepted.
pub const MAX_ORDER: u32 = 1000;
/// Valid orders p.
pub const ORDER: Range = Range::closed(0.0, MAX_ORDER as f64);
/// The most partial waves [`DebyeSeries::with_terms`] accepts.
pub const MAX_TERMS: usize = 1 << 20;
/// The relative level below which trailing partial waves of an order are dropped.
const TRUNCATION: f64 = 1e-14;

/// ξₙ(z) = z hₙ⁽¹⁾(z) by the upward recurrence ξₙ = ((2n − 1)/z) ξₙ₋₁ − ξₙ₋₂ from
/// ξ₋₁ = e^{iz}, ξ₀ = −i e^{iz}; the two stored values share a scale e^ln (renormalised when
/// they leave [10⁻¹⁰⁰, 10¹⁰⁰]).
#[derive(Debug, Clone, Copy)]
struct Riccati {
    prev: Complex64,
    cur: Complex64,
    ln: f64,
    /// e^{−2 ln}, updated with `ln`.
    inv_scale2: f64,
}

impl Riccati {
    fn new(z: Complex64) -> Self {
        let c = Complex64::cis(z.re);
        Self {
            prev: c,
            cur: -Complex64::i() * c,
            ln: -z.im,
            inv_scale2: (2.0 * z.im).exp(),
        }
    }

    /// Advances from ξₙ₋₁ to ξₙ and returns D³ₙ = ξₙ′/ξₙ = ξₙ₋₁/ξₙ − n/z.
    fn step(&mut self, n: usize, inv_z: Complex64) -> Complex64 {
        let next = inv_z * (2 * n - 1) as f64 * self.cur - self.prev;
        self.prev = self.cur;
        self.cur = next;
        let a2 = next.norm_sqr();
        if !(1e-200..=1e200).contains(&a2) {
            let a = a2.sqrt();
            self.prev /= a;
            self.cur /= a;
            self.ln += a.ln();
            self.inv_scale2 = (-2.0 * self.ln).exp();
        }
        self.prev / self.cur - inv_z * n as f64
    }
}

/// The Debye factors of one partial wave (one n, one of aₙ or bₙ).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Wave {
    /// a⁽⁰⁾ = (1 − R₂₂)/2.
    p0: Complex64,
    /// a⁽¹⁾ = −T₂₁T₁₂/2.
    p1: Complex64,
    /// R₁₁.
    r11: Complex64,
    /// Σ_{p≥1} a⁽ᵖ⁾ = a⁽¹⁾/(1 − R₁₁).
    tail: Complex64,
}

/// zᵏ by repeated squaring.
fn powu(z: Complex64, mut k: u32) -> Complex64 {
    let mut base = z;
    let mut acc = Complex64::new(1.0, 0.0);
    while k > 0 {
        if k & 1 == 1 {
            acc *= base;
        }
        k >>= 1;
        if k > 0 {
            base *= base;
        }
    }
    acc
}

impl Wave {
    /// a⁽ᵖ⁾.
    fn term(&self, p: u32) -> Complex64 {
        if p == 0 {
            self.p0
        } else {
            self.p1 * powu(self.r11, p - 1)
        }
    }

    /// Σ_{p>P} a⁽ᵖ⁾ = a⁽¹⁾ R₁₁ᴾ/(1 − R₁₁) (for P = 0, the whole internal part).
    fn remainder(&self, p_max: u32) -> Complex64 {
        self.tail * powu(self.r11, p_max)
    }
}

/// The partial waves computed first: ⌊x + 8x^{1/3} + 16⌋, well past the edge of the drop.
fn edge_terms(x: f64) -> usize {
    (x + 8.0 * x.cbrt() + 16.0).floor() as usize
}

/// The cap on the partial waves computed: ⌊X + 8X^{1/3} + 16⌋, X = max(x, Re(m) x).
fn cap_terms(x: f64, m: Complex64) -> usize {
    let big = x.max(m.re * x);
    (big + 8.0 * big.cbrt() + 16.0).floor() as usize
}

/// The Debye factors of partial waves n = 1, …, `n_terms`: [for aₙ, for bₙ] at index n − 1.
/// (x, m) must be in the domain and n_terms ≤ [`MAX_TERMS`].
///
/// # Without overflow
///
/// Written with the functions themselves the factors overflow: ζ(y) ~ e^{Im y}, ξ(x) grows
/// super-exponentially for n > x, and high orders need n up to |mx|. The remedy is the one
/// of Shen & Wang (H. Shen and L. Wang, Appl. Opt. 49, 2422 (2010)) and of stable Mie codes:
/// logarithmic derivatives and bounded ratios instead of the functions. The particular forms
/// below are derived here from Hovenac & Lock's definitions (and checked against a 50-digit
/// evaluation of those definitions): numerator and denominator of every factor are divided
/// by ξ(x)ψ(y), or by ξ(x)ξ(y). Let α = m, β = 1 for aₙ and α = 1, β = m for bₙ,
/// D¹ = ψ′/ψ, D³ = ξ′/ξ, D²(x) = D³(x)* (x is real), and
///
/// * E₁ = βD¹(y) − αD³(x), E₃ = βD³(y) − αD³(x), F₁ = βD¹(y) − αD²(x), F₃ = βD³(y) − αD²(x),
/// * ν = D³(y) − D¹(y) = i/(ψ(y)ξ(y)) (the Wronskian ψξ′ − ψ′ξ = i),
/// * ρ = ξ(y)/ψ(y) = −i ξ(y)² ν, and u = ξ(x)/|ξ(x)|.
///
/// With Q = 2E₁ − ρE₃ (that is D/(ξ(x)ψ(y)), using ζ = 2ψ − ξ):
///
/// R₁₁ = −ρE₃/Q,  R₂₂ = −u*²(2F₁ − ρF₃)/Q,  1 − R₁₁ = 2E₁/Q,
/// a⁽¹⁾ = −2imρν/(ξ(x)² Q²),  Σ_{p≥1} a⁽ᵖ⁾ = a⁽¹⁾/(1 − R₁₁) = −imρν/(ξ(x)² Q E₁).
///
/// These are used while |ρ| ≤ 1. Where |ρ| > 1 (always for real m; for n > |y| in general)
/// the same expressions divided through by ρ are used, with σ = 1/ρ: Q′ = 2σE₁ − E₃,
/// R₁₁ = −E₃/Q′, R₂₂ = −u*²(2σF₁ − F₃)/Q′, a⁽¹⁾ = −2imσν/(ξ(x)²Q′²),
/// Σ_{p≥1} a⁽ᵖ⁾ = −imν/(ξ(x)² Q′ E₁). Every quantity in them is bounded: |ρ| or |σ| ≤ 1, the
/// log-derivative combinations are O(n/x), and |1/ξₙ(x)²| ≤ 1. The one large function, ξ(y),
/// enters only through ρ, which is formed from a log magnitude and a phase, so it underflows
/// to 0 (opaque drop: no internal wave) instead of overflowing. Nothing divides by ψ(y) or
/// ζ(y), which have zeros (ψ on the real axis, ζ in the upper half-plane).
///
/// The pieces:
/// * D¹ₙ(y) by the downward recurrence Dₙ₋₁ = n/y − 1/(Dₙ + n/y), stable for all complex y,
///   started from the exact value at the top term ([`log_derivative`], Lentz's continued
///   fraction), as the Mie solver does; D¹ₙ(x) the same way, beyond the edge only.
/// * ξₙ(x) and ξₙ(y) by the upward recurrence ξₙ = ((2n − 1)/z) ξₙ₋₁ − ξₙ₋₂ from
///   ξ₋₁ = e^{iz}, ξ₀ = −ie^{iz}, carried with a separate log scale; D³ₙ = ξₙ₋₁/ξₙ − n/z.
///   For Im z ≥ 0 ξ is the dominant solution upward (|ξₙ/ψₙ| and |ξₙ/ζₙ| grow with n), so
///   rounding errors do not grow relative to it.
/// * a⁽⁰⁾ beyond the edge. Where τ = 2ψ(x)/ξ(x) is small (|τ| < 0.01, n well above x),
///   R₂₂ → 1 and 1 − R₂₂ would cancel. There u*² = τ − 1 and E − F = −αγ, with
///   τ = 2i/(ξ(x)²(D³(x) − D¹(x))) and γ = D³(x) − D²(x) = 2i/|ξ(x)|², give
///   1 − R₂₂ = [αγ(ρ − 2) + τ(2F₁ − ρF₃)]/Q (σ form: [αγ(1 − 2σ) + τ(2σF₁ − F₃)]/Q′),
///   which keeps a⁽⁰⁾ accurate relative to itself as it falls to 0.
/// * Powers R₁₁ᵖ⁻¹ by repeated squaring.
///
/// The orders sum back to the Mie coefficients to ~3×10⁻¹⁴ at x = 10³ and ~10⁻¹² at
/// x = 2×10⁴ (tests/debye.rs), the size of the Mie solver's own rounding there; each order
/// agrees with a 50-digit evaluation of Hovenac & Lock's definitions to 10⁻¹⁰.
fn waves(x: f64, m: Complex64, n_terms: usize) -> Result<Vec<[Wave; 2]>> {
    let y = m * x;
    let i = Complex64::i();
    let one = Complex64::new(1.0, 0.0);
    let mut d1 = vec![Complex64::new(0.0, 0.0); n_terms + 1];
    d1[n_terms] = log_derivative(n_terms, y)?;
    let inv_y = 1.0 / y;
    for n in (1..=n_terms).rev() {
        let ny = inv_y * n as f64;
        d1[n - 1] = ny - 1.0 / (d1[n] + ny);
    }
    // D¹ₙ(x), the same way, for 2ψ(x)/ξ(x) in a⁽⁰⁾ beyond the edge (n > x) only.
    let n_edge = (x.floor() as usize).min(n_terms);
    let mut d1x = vec![0.0; n_terms + 1];
    if n_edge < n_terms {
        d1x[n_terms] = log_derivative(n_terms, Complex64::new(x, 0.0))?.re;
        for n in (n_edge + 1..=n_terms).rev() {
            let nx = n as f64 / x;
            d1x[n - 1] = nx - 1.0 / (d1x[n] + nx);
        }
    }
    let inv_x = Complex64::new(1.0 / x, 0.0);
    let mut xi_x = Riccati::new(Complex64::new(x, 0.0));
    let mut xi_y = Riccati::new(y);
    let mut out = Vec::with_capacity(n_terms);
    for (n, &d1y) in d1.iter().enumerate().skip(1) {
        let d3x = xi_x.step(n, inv_x);
        let d3y = xi_y.step(n, inv_y);
        let d2x = d3x.conj();
        let nu = d3y - d1y;
        // ρ = −i ξ(y)² ν = w e^{2 ln_y} with w = −i c² ν (c the stored mantissa of ξ(y));
        // s = ρ where |ρ| ≤ 1, else σ = 1/ρ, each formed from ln |ρ| so that neither
        // overflows nor underflows early.
        let w_rho = -i * xi_y.cur * xi_y.cur * nu;
        let w2 = w_rho.norm_sqr();
        let ln_rho = 2.0 * xi_y.ln + 0.5 * w2.ln();
        let rho_form = ln_rho <= 0.0;
        let s = if rho_form {
            w_rho * ((ln_rho).exp() / w2.sqrt())
        } else {
            w_rho.conj() * ((-ln_rho).exp() / w2.sqrt())
        };
        // 1/|ξ(x)|² ≤ 1, 1/ξ(x)² = u*²/|ξ(x)|², γ = D³(x) − D²(x) = 2i/|ξ(x)|², and
        // τ = 2ψ(x)/ξ(x) = 2i/(ξ(x)²(D³(x) − D¹(x))) (Wronskian), so that u*² = τ − 1.
        // Beyond the edge, where |τ| < 0.01, 1 − R₂₂ is formed from τ and γ instead of u*²,
        // because R₂₂ → 1 there and a⁽⁰⁾ → 0.
        let cx2 = xi_x.cur.norm_sqr();
        let u2c = xi_x.cur.conj() * xi_x.cur.conj() / cx2;
        let inv_abs2 = xi_x.inv_scale2 / cx2;
        let inv_xi_x2 = u2c * inv_abs2;
        let gamma = Complex64::new(0.0, 2.0 * inv_abs2);
        let tau = if n > n_edge {
            2.0 * i * inv_xi_x2 / (d3x - d1x[n])
        } else {
            Complex64::new(1.0, 0.0)
        };
        let evanescent = tau.norm_sqr() < 1e-4;
        let mut pair = [Wave::default(); 2];
        for (w, (alpha, beta)) in pair.iter_mut().zip([(m, one), (one, m)]) {
            let e1 = beta * d1y - alpha * d3x;
            let e3 = beta * d3y - alpha * d3x;
            let f1 = beta * d1y - alpha * d2x;
            let f3 = beta * d3y - alpha * d2x;
            // Q, R₁₁, the numerator of 1 − R₂₂ = (Q + u*²·(R₂₂'s numerator))/Q with
            // u*² = τ − 1 and E − F = −αγ, and the factor of the tail (ρ or 1).
            let (q, r11_num, num, tail_s) = if rho_form {
                let q = 2.0 * e1 - s * e3;
                let num = if evanescent {
                    alpha * gamma * (s - 2.0) + tau * (2.0 * f1 - s * f3)
                } else {
                    q + u2c * (2.0 * f1 - s * f3)
                };
                (q, -s * e3, num, s)
            } else {
                let q = 2.0 * s * e1 - e3;
                let num = if evanescent {
                    alpha * gamma * (1.0 - 2.0 * s) + tau * (2.0 * s * f1 - f3)
                } else {
                    q + u2c * (2.0 * s * f1 - f3)
                };
                (q, -e3, num, one)
            };
            let inv_q = 1.0 / q;
            let c = -i * m * nu * inv_xi_x2 * inv_q;
            *w = Wave {
                p0: 0.5 * num * inv_q,
                p1: 2.0 * s * c * inv_q,
                r11: r11_num * inv_q,
                tail: c * tail_s / e1,
            };
        }
        let finite = pair.iter().all(|w| {
            [w.p0, w.p1, w.r11, w.tail]
                .iter()
                .all(|c| c.re.is_finite() && c.im.is_finite())
        });
        if !finite {
            return Err(Error::InvalidInput {
                name: "x, m",
                reason: format!(
                    "the Debye factors of partial wave n = {n} are not finite at x = {x}, m = {m}"
                ),
            });
        }
        out.push(pair);
    }
    Ok(out)
}

/// max(|Re z|, |Im z|): a magnitude within √2 of |z| that, unlike |z|², does not underflow
/// for the smallest orders (|a⁽ᵖ⁾| ~ 1e-170 happens).
fn mag(z: Complex64) -> f64 {
    z.re.abs().max(z.im.abs())
}

/// Where an order's partial waves are still significant, from the magnitudes
/// max(mag aₙ, mag bₙ): (the last n, 1-based and at least 1, above [`TRUNCATION`] of the
/// largest; the largest).
fn significant(mags: impl Iterator<Item = f64> + Clone) -> (usize, f64) {
    let top = mags.clone().fold(0.0, f64::max);
    let floor = TRUNCATION * top;
    let last = mags
        .enumerate()
        .filter(|&(_, v)| v > floor)
        .map(|(k, _)| k + 1)
        .last()
        .unwrap_or(1);
    (last, top)
}

/// Whether the waves computed so far (to the edge) may leave out significant waves of an
/// order whose largest magnitude is `top`. Beyond the edge every order p ≥ 1 is bounded by
/// its p = 1 factor (|R₁₁| ≤ 1), p = 0 and the remainder by their own factors, and all of
/// them fall off there with the tunnelling factor; so the last wave computed bounds the
/// rest. The test is 100 times stricter than the truncation.
fn needs_more(last: &[Wave; 2], top: f64) -> bool {
    let bound = last
        .iter()
        .map(|w| mag(w.p0).max(mag(w.p1)).max(mag(w.tail)))
        .fold(0.0, f64::max);
    bound > 1e-2 * TRUNCATION * top
}

/// The waves of (x, m) on which `keep` (returning (Nₚ, the largest magnitude)) is decided:
/// first to the edge, then, if the bound says so, to the cap. Returns the waves truncated to
/// the kept length.
///
/// # Number of terms
///
/// Order p needs more partial waves than Wiscombe's N = x + 4.05x^{1/3} + 2: the internal
/// reflection factor of the waves just beyond the edge (n ≳ x, tunnelling in and out) is
/// close to 1, so relative to the geometric waves (|R₁₁| a Fresnel factor) their share of
/// order p grows ~p-fold. Tazaki's code sums to max(N, |mx|) + 15.
/// Here:
///
/// 1. The waves are computed to the edge n_edge = ⌊x + 8x^{1/3} + 16⌋.
/// 2. Order p keeps n = 1, …, Nₚ, Nₚ the last n at which a⁽ᵖ⁾ₙ or b⁽ᵖ⁾ₙ exceeds 10⁻¹⁴ of
///    the order's largest coefficient (in max(|Re|, |Im|), which does not underflow).
/// 3. Beyond the edge every order p ≥ 1 is bounded by the p = 1 factor of the last wave
///    computed (|R₁₁| ≤ 1, and the tunnelling factor falls with n). If that bound is not
///    100 times below the truncation level, the waves are recomputed to the cap
///    ⌊X + 8X^{1/3} + 16⌋, X = max(x, Re(m) x), and step 2 is repeated. This happens for
///    absorbing drops at high p, whose light is carried by waves just below |mx| (they graze
///    inside and are hardly absorbed).
///
/// For a transparent drop this gives Nₚ ≈ x + (6.6 + log₁₀(p)/3) x^{1/3}: at x = 10³,
/// Nₚ = 1065 … 1076 for p = 0 … 1000 (Wiscombe's N = 1042); at x = 5000, 5111 … 5130 (5071).
/// For m = 1.333 + 0.001i at x = 10³, p = 100 keeps 1091 and p = 1000 keeps 1370 ≈ |mx| + 37.
/// The dropped waves change an order's amplitudes by less than 10⁻¹² of its peak, while
/// Wiscombe's N leaves p = 100 off by 7×10⁻⁶ of its peak at x = 10³ (tests/debye.rs).
/// [`DebyeSeries::new`] keeps the largest Nₚ of its orders and of the remainder.
fn waves_for(
    x: f64,
    m: Complex64,
    keep: impl Fn(&[[Wave; 2]]) -> (usize, f64),
) -> Result<Vec<[Wave; 2]>> {
    let cap = cap_terms(x, m);
    let edge = edge_terms(x).min(cap);
    let mut w = waves(x, m, edge)?;
    let (mut n, top) = keep(&w);
    if edge < cap && needs_more(&w[edge - 1], top) {
        w = waves(x, m, cap)?;
        n = keep(&w).0;
    }
    w.truncate(n);
    Ok(w)
}

/// (Nₚ, largest magnitude) of order p.
fn keep_order(w: &[[Wave; 2]], p: u32) -> (usize, f64) {
    let coef: Vec<f64> = w
        .iter()
        .map(|v| mag(v[0].term(p)).max(mag(v[1].term(p))))
        .collect();
    significant(coef.iter().copied())
}

/// (N, smallest of the largest magnitudes) for all orders p ≤ P and the remainder, from
/// logarithms taken once per wave (so that P up to 1000 stays cheap).
fn keep_series(w: &[[Wave; 2]], p_max: u32) -> (usize, f64) {
    let ln = |c: Complex64| mag(c).ln();
    // Per wave and polarisation: ln mag of a⁽⁰⁾, a⁽¹⁾, the tail, and ln |R₁₁| (the modulus,
    // since it is raised to powers).
    let logs: Vec<[[f64; 4]; 2]> = w
        .iter()
        .map(|v| v.map(|u| [ln(u.p0), ln(u.p1), u.r11.norm().ln(), ln(u.tail)]))
        .collect();
    // l + k ln|R₁₁| without 0·(−∞) when R₁₁ = 0.
    let times = |k: f64, lr: f64| if k == 0.0 { 0.0 } else { k * lr };
    let floor = TRUNCATION.ln();
    let mut n = 1;
    let mut smallest_top = f64::INFINITY;
    let mut account = |f: &dyn Fn(&[f64; 4]) -> f64| {
        let vals: Vec<f64> = logs.iter().map(|l| f(&l[0]).max(f(&l[1]))).collect();
        let top = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if let Some(last) = vals.iter().rposition(|&v| v > top + floor) {
            n = n.max(last + 1);
        }
        smallest_top = smallest_top.min(top);
    };
    account(&|l| l[0]);
    for p in 1..=p_max {
        let k = f64::from(p - 1);
        account(&|l| l[1] + times(k, l[2]));
    }
    let kp = f64::from(p_max);
    account(&|l| l[3] + times(kp, l[2]));
    (n, smallest_top.exp())
}

/// S₁, S₂ at scattering angles θ (radians, in [0, π]) from coefficient sequences aₙ, bₙ
/// (n = 1, … at index n − 1): the Bohren & Huffman sums, by the Mie solver's kernel.
pub fn amplitudes(
    a: &[Complex64],
    b: &[Complex64],
    theta_rad: &[f64],
) -> Result<(Vec<Complex64>, Vec<Complex64>)> {
    check_angles(theta_rad)?;
    let mu: Vec<f64> = theta_rad.iter().map(|t| t.cos()).collect();
    let mut s1 = vec![Complex64::new(0.0, 0.0); mu.len()];
    let mut s2 = s1.clone();
    amplitude_sums(a, b, &mu, &mut s1, &mut s2)?;
    Ok((s1, s2))
}

/// The scattering efficiency of a coefficient sequence, (2/x²) Σ (2n + 1)(|aₙ|² + |bₙ|²):
/// the integral over the sphere of (|S₁|² + |S₂|²)/2 divided by π x².
pub fn q_sca_of(x: f64, a: &[Complex64], b: &[Complex64]) -> f64 {
    let s: f64 = a
        .iter()
        .zip(b)
        .enumerate()
        .map(|(k, (an, bn))| (2 * k + 3) as f64 * (an.norm_sqr() + bn.norm_sqr()))
        .sum();
    2.0 * s / (x * x)
}

fn check_order(p: u32) -> Result<()> {
    ORDER.check("p", f64::from(p))?;
    Ok(())
}

/// One term of the Debye series, order p: p = 0 diffraction and external reflection,
/// p = 1 transmission, p = 2 the primary rainbow, p = 3 the secondary, ...
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Debye {
    p: u32,
}

impl Debye {
    /// Order p, 0 ≤ p ≤ [`MAX_ORDER`].
    pub fn new(p: u32) -> Result<Self> {
        check_order(p)?;
        Ok(Self { p })
    }

    /// The order p.
    pub fn p(&self) -> u32 {
        self.p
    }

    /// a⁽ᵖ⁾ₙ, b⁽ᵖ⁾ₙ for n = 1, …, Nₚ (index n − 1), Nₚ chosen as the module doc says.
    pub fn coefficients(&self, x: f64, m: Complex64) -> Result<(Vec<Complex64>, Vec<Complex64>)> {
        check_domain(x, m)?;
        let p = self.p;
        let w = waves_for(x, m, |w| keep_order(w, p))?;
        Ok(w.iter().map(|v| (v[0].term(p), v[1].term(p))).unzip())
    }

    /// Nₚ, the number of partial waves [`coefficients`](Self::coefficients) keeps.
    pub fn terms(&self, x: f64, m: Complex64) -> Result<usize> {
        check_domain(x, m)?;
        let p = self.p;
        Ok(waves_for(x, m, |w| keep_order(w, p))?.len())
    }

    /// S₁,ₚ, S₂,ₚ at scattering angles θ in radians, θ ∈ [0, π].
    pub fn amplitudes(
        &self,
        x: f64,
        m: Complex64,
        theta_rad: &[f64],
    ) -> Result<(Vec<Complex64>, Vec<Complex64>)> {
        check_angles(theta_rad)?;
        let (a, b) = self.coefficients(x, m)?;
        amplitudes(&a, &b, theta_rad)
    }

    /// The scattering efficiency of this order alone, (2/x²) Σ (2n + 1)(|a⁽ᵖ⁾ₙ|² + |b⁽ᵖ⁾ₙ|²) =
    /// ∫ (|S₁,ₚ|² + |S₂,ₚ|²)/2 dΩ / (π x²). For p = 0 it includes diffraction (≈ 1 for a large
    /// drop). The orders interfere, so these do not add up to the Mie Q_sca.
    pub fn q_sca(&self, x: f64, m: Complex64) -> Result<f64> {
        let (a, b) = self.coefficients(x, m)?;
        Ok(q_sca_of(x, &a, &b))
    }
}

impl ScatteringModel for Debye {
    fn name(&self) -> String {
        format!("debye:{}", self.p)
    }

    fn intensities(&self, drop: &Droplet, theta_rad: &[f64]) -> Result<Intensities> {
        let x = drop.x();
        let (s1, s2) = self.amplitudes(x, drop.m(), theta_rad)?;
        let x2 = x * x;
        Ok(Intensities {
            perp: s1.iter().map(|s| s.norm_sqr() / x2).collect(),
            par: s2.iter().map(|s| s.norm_sqr() / x2).collect(),
        })
    }

    fn efficiencies(&self, drop: &Droplet) -> Result<ModelEfficiencies> {
        Ok(ModelEfficiencies {
            q_sca: Some(self.q_sca(drop.x(), drop.m())?),
            ..ModelEfficiencies::default()
        })
    }
}

/// All orders p = 0, …, P of one sphere, and the remainder Σ_{p>P}, on a common set of
/// partial waves n = 1, …, [`terms`](Self::terms), so that
/// Σ_{p≤P} a⁽ᵖ⁾ₙ + remainderₙ = aₙ (and likewise bₙ) for every n.
#[derive(Debug, Clone)]
pub struct DebyeSeries {
    x: f64,
    m: Complex64,
    p_max: u32,
    waves: Vec<[Wave; 2]>,
}

impl DebyeSeries {
    /// Orders 0, …, `p_max` of the sphere (x, m), on the largest Nₚ of those orders and the
    /// remainder.
    pub fn new(x: f64, m: Complex64, p_max: u32) -> Result<Self> {
        check_domain(x, m)?;
        check_order(p_max)?;
        let waves = waves_for(x, m, |w| keep_series(w, p_max))?;
        Ok(Self { x, m, p_max, waves })
    }

    /// The same on exactly `n_terms` partial waves (1 to [`MAX_TERMS`]), for example
    /// Wiscombe's N to compare with a default Mie solve.
    pub fn with_terms(x: f64, m: Complex64, p_max: u32, n_terms: usize) -> Result<Self> {
        check_domain(x, m)?;
        check_order(p_max)?;
        if !(1..=MAX_TERMS).contains(&n_terms) {
            return Err(Error::InvalidInput {
                name: "n_terms",
                reason: format!("must be in [1, {MAX_TERMS}], got {n_terms}"),
            });
        }
        Ok(Self {
            x,
            m,
            p_max,
            waves: waves(x, m, n_terms)?,
        })
    }

    /// The size parameter x.
    pub fn x(&self) -> f64 {
        self.x
    }

    /// The relative index m.
    pub fn m(&self) -> Complex64 {
        self.m
    }

    /// The highest order P held separately.
    pub fn p_max(&self) -> u32 {
        self.p_max
    }

    /// The number of partial waves N.
    pub fn terms(&self) -> usize {
        self.waves.len()
    }

    /// a⁽ᵖ⁾ₙ, b⁽ᵖ⁾ₙ for n = 1, …, N, for p ≤ P.
    pub fn coefficients(&self, p: u32) -> Result<(Vec<Complex64>, Vec<Complex64>)> {
        Range::closed(0.0, f64::from(self.p_max)).check("p", f64::from(p))?;
        Ok(self
            .waves
            .iter()
            .map(|w| (w[0].term(p), w[1].term(p)))
            .unzip())
    }

    /// The remainder Σ_{p>P} a⁽ᵖ⁾ₙ = −½ T₂₁T₁₂ R₁₁ᴾ/(1 − R₁₁), and the same for bₙ.
    pub fn remainder(&self) -> (Vec<Complex64>, Vec<Complex64>) {
        self.waves
            .iter()
            .map(|w| (w[0].remainder(self.p_max), w[1].remainder(self.p_max)))
            .unzip()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn powers_by_squaring() {
        let z = Complex64::new(0.3, -0.8);
        let mut want = Complex64::new(1.0, 0.0);
        for k in 0..40u32 {
            assert!((powu(z, k) - want).norm() < 1e-14 * want.norm().max(1e-300));
            want *= z;
        }
    }

    #[test]
    fn riccati_matches_closed_forms() {
        // ξ₁(z) = −e^{iz}(1 + i/z) ... from ξ₁ = ξ₀/z − ξ₋₁ = −i e^{iz}/z − e^{iz}.
        let z = Complex64::new(2.5, 0.7);
        let mut r = Riccati::new(z);
        let d3 = r.step(1, 1.0 / z);
        let xi1 = -(z * Complex64::i()).exp() * (1.0 + Complex64::i() / z);
        assert!((r.cur * r.ln.exp() - xi1).norm() < 1e-14 * xi1.norm());
        let xi0 = -Complex64::i() * (z * Complex64::i()).exp();
        assert!((d3 - (xi0 / xi1 - 1.0 / z)).norm() < 1e-14);
    }
}
