//! Tanh-sinh (double-exponential) quadrature on [0, π/2] (Takahasi & Mori 1974): the
//! substitution θ = (π/4)(1 + tanh((π/2) sinh u)) makes the integrand decay doubly
//! exponentially in u, so the trapezoid rule in u converges fast even with end-point
//! singularities. The integrand is given θ and π/2 − θ, both formed without cancellation.

use std::f64::consts::{FRAC_PI_2, PI};

/// Halvings of the tanh-sinh step, from 1/2 down to 2⁻¹⁰.
pub const TANH_SINH_LEVELS: usize = 9;

/// ∫₀^{π/2} f(θ, π/2 − θ) dθ by the tanh-sinh rule θ = (π/4)(1 + tanh((π/2) sinh u)),
/// u ∈ [−4, 4] (beyond, the weights are below 10⁻³⁵), the step halved until two estimates
/// agree to `tol` (relative, or absolute below 1). `None` if they never do.
pub fn tanh_sinh_half_pi(f: impl Fn(f64, f64) -> f64, tol: f64) -> Option<f64> {
    const U_MAX: f64 = 4.0;
    // The term at u: f(θ, δ) dθ/du, with θ and δ = π/2 − θ both without cancellation.
    let term = |u: f64| {
        let v = FRAC_PI_2 * u.sinh();
        let e = (-2.0 * v).exp();
        let theta = FRAC_PI_2 / (1.0 + e);
        let delta = FRAC_PI_2 * e / (1.0 + e);
        let cv = v.cosh();
        let weight = PI * PI / 8.0 * u.cosh() / (cv * cv);
        if weight == 0.0 {
            0.0
        } else {
            f(theta, delta) * weight
        }
    };
    let mut h = 0.5;
    let n0 = (U_MAX / h) as i64;
    let mut sum: f64 = (-n0..=n0).map(|k| term(k as f64 * h)).sum();
    let mut estimate = h * sum;
    for _ in 0..TANH_SINH_LEVELS {
        h *= 0.5;
        let n = (U_MAX / h) as i64;
        sum += (-n..=n)
            .filter(|k| k % 2 != 0)
            .map(|k| term(k as f64 * h))
            .sum::<f64>();
        let next = h * sum;
        if (next - estimate).abs() <= tol * next.abs().max(1.0) {
            return Some(next);
        }
        estimate = next;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_smooth_and_singular_integrands() {
        // ∫ sin θ = 1; ∫ ln θ = (π/2)(ln(π/2) − 1), singular at 0; ∫ cos θ via π/2 − θ.
        let one = tanh_sinh_half_pi(|t, _| t.sin(), 1e-13).unwrap();
        assert!((one - 1.0).abs() < 1e-13, "{one}");
        let log = tanh_sinh_half_pi(|t, _| t.ln(), 1e-13).unwrap();
        let want = FRAC_PI_2 * (FRAC_PI_2.ln() - 1.0);
        assert!((log - want).abs() < 1e-12, "{log} vs {want}");
        let c = tanh_sinh_half_pi(|_, d| d.sin(), 1e-13).unwrap();
        assert!((c - 1.0).abs() < 1e-13, "{c}");
    }
}
