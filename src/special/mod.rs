//! Special functions: the standard normal distribution, the regularised incomplete gamma
//! functions and a quantile of Q, and the exponential integrals Eₙ and Ei.
//!
//! * Φ and 1 − Φ through erfc, each accurate in its own tail (statrs' `erfc`).
//! * P(a, x) and Q(a, x) from statrs' `checked_gamma_lr`/`checked_gamma_ur` (series and
//!   continued fraction, Numerical Recipes §6.2), with the limits x ≤ 0 and x = ∞ exact.
//! * E₁ by its power series below 1 and the continued fraction of Abramowitz & Stegun 5.1.22
//!   above (modified Lentz evaluation), E₂ from E₁ by the recurrence A&S 5.1.14 or the same
//!   continued fraction, Ei through its series (A&S 5.1.10) and its asymptotic expansion
//!   (A&S 5.1.51).
//! * [`airy`]: Ai(z) for real z, fast, for Airy's rainbow theory.
//! * [`bessel`]: J₀(v) and J₁(v) for real v, fast, for Fraunhofer diffraction.

pub mod airy;
pub mod bessel;

use statrs::function::erf::erfc;
use statrs::function::gamma::{checked_gamma_lr, checked_gamma_ur};

/// Euler's constant γ.
pub const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;

/// φ(z), the standard normal density.
pub fn std_normal_pdf(z: f64) -> f64 {
    (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// Φ(z), the standard normal distribution function, accurate in the lower tail.
pub fn std_normal_cdf(z: f64) -> f64 {
    0.5 * erfc(-z / std::f64::consts::SQRT_2)
}

/// 1 − Φ(z), accurate in the upper tail.
pub fn std_normal_sf(z: f64) -> f64 {
    0.5 * erfc(z / std::f64::consts::SQRT_2)
}

/// P(a, x), the regularised lower incomplete gamma function (0 at x ≤ 0).
pub fn gamma_p(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        0.0
    } else if x.is_infinite() {
        1.0
    } else {
        checked_gamma_lr(a, x).unwrap_or(f64::NAN)
    }
}

/// Q(a, x) = 1 − P(a, x), accurate in the upper tail.
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        1.0
    } else if x.is_infinite() {
        0.0
    } else {
        checked_gamma_ur(a, x).unwrap_or(f64::NAN)
    }
}

/// The y with Q(a, y) = tail, by bisection (a > 0, 0 < tail < 1).
pub fn gamma_upper_quantile(a: f64, tail: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, a + 10.0);
    while gamma_q(a, hi) > tail {
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if gamma_q(a, mid) > tail {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    hi
}

/// E₁(x) for x > 0: the series −γ − ln x − Σ_{k≥1} (−x)^k/(k·k!) for x ≤ 1, else the
/// continued fraction of Abramowitz & Stegun 5.1.22.
pub fn exp_int_e1(x: f64) -> f64 {
    if x <= 1.0 {
        let mut sum = 0.0;
        let mut term = 1.0; // (−x)^k / k!
        for k in 1..60 {
            term *= -x / k as f64;
            let add = term / k as f64;
            sum += add;
            if add.abs() < 1e-17 * sum.abs().max(1e-300) {
                break;
            }
        }
        -EULER_GAMMA - x.ln() - sum
    } else {
        exp_int_continued_fraction(1, x)
    }
}

/// E₂(x) for x ≥ 0: e^{−x} − x E₁(x) for x ≤ 1 (no cancellation there), else the continued
/// fraction.
pub fn exp_int_e2(x: f64) -> f64 {
    if x == 0.0 {
        1.0
    } else if x <= 1.0 {
        (-x).exp() - x * exp_int_e1(x)
    } else {
        exp_int_continued_fraction(2, x)
    }
}

/// Eₙ(x) = e^{−x} / (x + n − 1·n/(x + n + 2 − 2(n + 1)/(x + n + 4 − …))) for x > 1,
/// evaluated by the modified Lentz method.
fn exp_int_continued_fraction(n: u32, x: f64) -> f64 {
    let tiny = 1e-300;
    let nf = n as f64;
    let b0 = x + nf;
    let mut f = b0;
    let mut c = b0;
    let mut d = 0.0;
    for k in 1..500 {
        let kf = k as f64;
        let a = -kf * (nf - 1.0 + kf);
        let b = x + nf + 2.0 * kf;
        d = b + a * d;
        if d.abs() < tiny {
            d = tiny;
        }
        d = 1.0 / d;
        c = b + a / c;
        if c.abs() < tiny {
            c = tiny;
        }
        let delta = c * d;
        f *= delta;
        if (delta - 1.0).abs() < 1e-16 {
            break;
        }
    }
    (-x).exp() / f
}

/// Σ_{k≥1} x^k/(k·k!) for 0 ≤ x ≤ 40 (all terms positive): Ei(x) − γ − ln x.
pub fn ei_series_part(x: f64) -> f64 {
    let mut sum = 0.0;
    let mut term = 1.0; // x^k / k!
    for k in 1..400 {
        term *= x / k as f64;
        let add = term / k as f64;
        sum += add;
        if add < 1e-17 * sum {
            break;
        }
    }
    sum
}

/// e^{−x} Ei(x) ≈ (1/x) Σ_{k≥0} k!/x^k for x > 40, summed to its smallest term (relative
/// error below 1e−16 there).
pub fn ei_scaled_asymptotic(x: f64) -> f64 {
    let mut sum = 1.0;
    let mut term = 1.0;
    for k in 1..200 {
        let next = term * k as f64 / x;
        if next > term || next < 1e-17 {
            break;
        }
        term = next;
        sum += term;
    }
    sum / x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_quantile_inverts_q() {
        let y = gamma_upper_quantile(3.0, 1e-12);
        assert!((gamma_q(3.0, y) / 1e-12 - 1.0).abs() < 1e-6, "{y}");
    }

    #[test]
    fn normal_tails_are_complements() {
        for z in [-8.0, -1.0, 0.0, 0.5, 3.0, 9.0] {
            assert!(
                (std_normal_cdf(z) + std_normal_sf(z) - 1.0).abs() < 1e-15,
                "{z}"
            );
            assert_eq!(std_normal_cdf(-z), std_normal_sf(z));
        }
        assert!((std_normal_pdf(0.0) - 0.398_942_280_401_432_7).abs() < 1e-16);
    }
}
