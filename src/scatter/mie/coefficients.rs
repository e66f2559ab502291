//! The Mie coefficients aₙ, bₙ (Bohren & Huffman 1983, Eq. 4.88 with the logarithmic
//! derivative Dₙ of Eq. 4.89).
//!
//! aₙ = [(Dₙ(mx)/m + n/x) ψₙ(x) − ψₙ₋₁(x)] / [(Dₙ(mx)/m + n/x) ξₙ(x) − ξₙ₋₁(x)]
//! bₙ = [(m Dₙ(mx) + n/x) ψₙ(x) − ψₙ₋₁(x)] / [(m Dₙ(mx) + n/x) ξₙ(x) − ξₙ₋₁(x)]
//!
//! with ψₙ(ρ) = ρ jₙ(ρ), χₙ(ρ) = −ρ yₙ(ρ), ξₙ = ψₙ − iχₙ and Dₙ = ψₙ′/ψₙ.
//!
//! How each piece is computed, and why:
//! * **Dₙ(z)** by the downward recurrence Dₙ₋₁ = n/z − 1/(Dₙ + n/z), which is stable for every
//!   complex z, started at n₀ = max(N, ⌈|z|⌉) + 16 from the exact value there: Lentz's
//!   continued fraction for jₙ₋₁/jₙ (W. J. Lentz, Appl. Opt. 15, 668 (1976)), evaluated by
//!   the modified Lentz algorithm (Thompson & Barnett, J. Comput. Phys. 64, 490 (1986)).
//!   Above |z| the fraction converges in a few dozen steps.
//! * **χₙ(x)** by upward recurrence, stable because χ is the dominant solution.
//! * **ψₙ(x)** by upward recurrence while n ≤ ⌊x⌋, where it is stable; above, where the
//!   upward recurrence amplifies rounding and at small x cancels (ψ₁ = sin x/x − cos x), from
//!   the ratio ψₙ₋₁/ψₙ = Dₙ(x) + n/x with Dₙ(x) itself from the downward recurrence.
//!   There the same identity turns the numerators into ψₙ (Dₙ(mx)/m − Dₙ(x)) and
//!   ψₙ (m Dₙ(mx) − Dₙ(x)), without the cancellation of two terms of size n/x.
//! * **Absorption per order**: Re aₙ − |aₙ|² = −Im(Dₙ(mx)/m)/|Δₐ|² and
//!   Re bₙ − |bₙ|² = −Im(m Dₙ(mx))/|Δ_b|², Δ being the denominators above (from the
//!   Wronskian ψₙ₋₁χₙ − ψₙχₙ₋₁ = 1). So Q_abs is exactly 0 for real m and accurate relative
//!   to itself when it is tiny.

use num_complex::Complex64;

use crate::error::{Error, Result};

/// The most continued-fraction steps tried before giving up.
const MAX_LENTZ_STEPS: usize = 10_000_000;
/// How far above max(N, |z|) the downward recurrence starts.
const START_MARGIN: usize = 16;

/// Wiscombe's truncation N = ⌊x + 4.05 x^{1/3} + 2⌋ (MIEV0; Appl. Opt. 19, 1505 (1980)).
pub fn default_terms(x: f64) -> usize {
    (x + 4.05 * x.cbrt() + 2.0).floor() as usize
}

/// jₙ₋₁(z)/jₙ(z) by Lentz's continued fraction a₁ + 1/(a₂ + 1/(a₃ + …)),
/// aₖ = (−1)^{k+1} (2n + 2k − 1)/z.
fn bessel_ratio_cf(n: usize, z: Complex64) -> Result<Complex64> {
    const TINY: f64 = 1e-300;
    let inv_z = 1.0 / z;
    let term = |k: usize| {
        let s = if k % 2 == 1 { 1.0 } else { -1.0 };
        inv_z * (s * (2 * n + 2 * k - 1) as f64)
    };
    let mut f = term(1);
    if f.norm() == 0.0 {
        f = Complex64::new(TINY, 0.0);
    }
    let mut c = f;
    let mut d = Complex64::new(0.0, 0.0);
    for k in 2..MAX_LENTZ_STEPS {
        let a = term(k);
        d = a + d;
        if d.norm() == 0.0 {
            d = Complex64::new(TINY, 0.0);
        }
        c = a + 1.0 / c;
        if c.norm() == 0.0 {
            c = Complex64::new(TINY, 0.0);
        }
        d = 1.0 / d;
        let delta = c * d;
        f *= delta;
        if (delta - 1.0).norm() < 1e-15 {
            return Ok(f);
        }
    }
    Err(Error::NotConverged {
        what: "continued fraction for D_n(mx)",
        iterations: MAX_LENTZ_STEPS,
    })
}

/// The logarithmic derivative Dₙ(z) = ψₙ′(z)/ψₙ(z) of the Riccati–Bessel function, by the
/// same method the solver uses. z = m x with m in the Mie domain, n ≤ 2²⁰.
pub fn log_derivative(n: usize, z: Complex64) -> Result<Complex64> {
    if n > 1 << 20 {
        return Err(Error::InvalidInput {
            name: "n",
            reason: format!("must be at most 1048576, got {n}"),
        });
    }
    if !(z.re.is_finite() && z.im.is_finite()) || z.norm() == 0.0 || z.norm() > 1.5e6 {
        return Err(Error::InvalidInput {
            name: "z",
            reason: format!("need 0 < |z| <= 1.5e6, got {z}"),
        });
    }
    let mut d = Vec::new();
    log_derivatives(z, n, &mut d)?;
    Ok(d[n])
}

/// Dₙ(z) for n = 0, …, `n_max` into `out` (resized to n_max + 1).
pub(crate) fn log_derivatives(z: Complex64, n_max: usize, out: &mut Vec<Complex64>) -> Result<()> {
    let start = n_max.max(z.norm().ceil() as usize) + START_MARGIN;
    out.clear();
    out.resize(n_max + 1, Complex64::new(0.0, 0.0));
    let mut d = bessel_ratio_cf(start, z)? - start as f64 / z;
    let inv_z = 1.0 / z;
    for n in (1..=start).rev() {
        if n <= n_max {
            out[n] = d;
        }
        let nz = inv_z * n as f64;
        d = nz - 1.0 / (d + nz);
    }
    out[0] = d;
    Ok(())
}

/// Dₙ(x) for real x, n = 0, …, `n_max` (the same recurrence in real arithmetic).
pub(crate) fn log_derivatives_real(x: f64, n_max: usize, out: &mut Vec<f64>) -> Result<()> {
    let start = n_max.max(x.ceil() as usize) + START_MARGIN;
    out.clear();
    out.resize(n_max + 1, 0.0);
    let mut d = (bessel_ratio_cf(start, Complex64::new(x, 0.0))? - start as f64 / x).re;
    for n in (1..=start).rev() {
        if n <= n_max {
            out[n] = d;
        }
        let nx = n as f64 / x;
        d = nx - 1.0 / (d + nx);
    }
    out[0] = d;
    Ok(())
}

/// Scratch and results of one coefficient solve; reused across calls.
#[derive(Debug, Default, Clone)]
pub(crate) struct CoefficientBuffers {
    pub d_mx: Vec<Complex64>,
    pub d_x: Vec<f64>,
    /// aₙ at index n − 1.
    pub a: Vec<Complex64>,
    /// bₙ at index n − 1.
    pub b: Vec<Complex64>,
    /// (2n + 1)(Re aₙ − |aₙ|² + Re bₙ − |bₙ|²) at index n − 1.
    pub absorption: Vec<f64>,
}

/// Fills `buf.a`, `buf.b`, `buf.absorption` for n = 1, …, `n_terms`. Inputs are validated by
/// the caller. Returns the number of terms kept: fewer than asked only if χₙ leaves the
/// floating-point range first (an override far above the default truncation at small x),
/// where the remaining coefficients are zero to double precision.
pub(crate) fn compute(
    x: f64,
    m: Complex64,
    n_terms: usize,
    buf: &mut CoefficientBuffers,
) -> Result<usize> {
    buf.a.clear();
    buf.b.clear();
    buf.absorption.clear();
    if m == Complex64::new(1.0, 0.0) {
        // No scatterer: every coefficient vanishes identically. Computed, the numerators would
        // be differences of two routes to Dₙ(x) and leave rounding noise (Q_sca ~ 1e-31).
        buf.a.resize(n_terms, Complex64::default());
        buf.b.resize(n_terms, Complex64::default());
        buf.absorption.resize(n_terms, 0.0);
        return Ok(n_terms);
    }
    log_derivatives(m * x, n_terms, &mut buf.d_mx)?;
    log_derivatives_real(x, n_terms, &mut buf.d_x)?;
    let (sin, cos) = x.sin_cos();
    let (mut psi_prev, mut psi) = (cos, sin); // ψ₋₁, ψ₀
    let (mut chi_prev, mut chi) = (-sin, cos); // χ₋₁, χ₀
    let upward_limit = x.floor() as usize;
    let inv_m = 1.0 / m;
    for n in 1..=n_terms {
        let nx = n as f64 / x;
        let two_n_m1_x = (2 * n - 1) as f64 / x;
        let chi_n = two_n_m1_x * chi - chi_prev;
        let d = buf.d_mx[n];
        let da = d * inv_m + nx;
        let db = d * m + nx;
        let (psi_n, num_a, num_b) = if n <= upward_limit {
            let psi_n = two_n_m1_x * psi - psi_prev;
            (psi_n, da * psi_n - psi, db * psi_n - psi)
        } else {
            let dx = buf.d_x[n];
            let psi_n = psi / (dx + nx);
            (psi_n, (d * inv_m - dx) * psi_n, (d * m - dx) * psi_n)
        };
        let xi_n = Complex64::new(psi_n, -chi_n);
        let xi_prev = Complex64::new(psi, -chi);
        let den_a = da * xi_n - xi_prev;
        let den_b = db * xi_n - xi_prev;
        let (na, nb) = (den_a.norm_sqr(), den_b.norm_sqr());
        if !(na.is_finite() && nb.is_finite() && chi_n.is_finite()) {
            return Ok(n - 1);
        }
        let an = num_a / den_a;
        let bn = num_b / den_b;
        buf.a.push(an);
        buf.b.push(bn);
        let abs_a = -(d * inv_m).im / na;
        let abs_b = -(d * m).im / nb;
        buf.absorption.push((2 * n + 1) as f64 * (abs_a + abs_b));
        psi_prev = psi;
        psi = psi_n;
        chi_prev = chi;
        chi = chi_n;
    }
    Ok(n_terms)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn d0_is_cot() {
        let z = Complex64::new(3.7, 0.4);
        let mut d = Vec::new();
        log_derivatives(z, 5, &mut d).unwrap();
        let cot = z.cos() / z.sin();
        assert!((d[0] - cot).norm() < 1e-13 * cot.norm());
        let mut dr = Vec::new();
        log_derivatives_real(3.7, 5, &mut dr).unwrap();
        assert!((dr[0] - 3.7f64.cos() / 3.7f64.sin()).abs() < 1e-13);
    }

    #[test]
    fn truncation_is_wiscombes() {
        assert_eq!(default_terms(1e-6), 2);
        assert_eq!(default_terms(1000.0), 1042);
    }
}
