//! The trapezoid rule: ∫ f dx ≈ Σᵢ (xᵢ₊₁ − xᵢ)(fᵢ + fᵢ₊₁)/2 on a grid x₀ < … < xₙ.
//!
//! Exact for f linear on each cell, so it is the integral of the piecewise-linear
//! interpolant: what the colour integrals over sampled spectra and the radius study's
//! ∫ |p − q| dΩ in cos θ use. The error for smooth f is −(b − a) h² f''/12 (any numerical
//! analysis text, e.g. Press et al., *Numerical Recipes*, 3rd ed., § 4.1).

/// One cell of the rule: ∫ over a cell of `width` whose ends have values `f0` and `f1`,
/// (f₀ + f₁)/2 · width.
#[inline]
pub fn cell(width: f64, f0: f64, f1: f64) -> f64 {
    0.5 * (f0 + f1) * width
}

/// The weight of node `i` of the rule on `n` equal steps of `step` (nodes 0 … n): half a
/// step at the two ends, a whole step inside (n ≥ 1).
#[inline]
pub fn uniform_weight(i: usize, n: usize, step: f64) -> f64 {
    if i == 0 || i == n { 0.5 * step } else { step }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Linear functions are integrated exactly, on uniform and uneven cells alike; a
    /// parabola carries the rule's h²/12 error.
    #[test]
    fn linear_is_exact_and_a_parabola_has_the_stated_error() {
        let x = [0.0, 0.5, 1.25, 2.0];
        let f = |x: f64| 3.0 * x - 1.0;
        let s: f64 = x
            .windows(2)
            .map(|c| cell(c[1] - c[0], f(c[0]), f(c[1])))
            .sum();
        assert_eq!(s, 4.0);
        let n = 10;
        let h = 1.0 / n as f64;
        let s: f64 = (0..=n)
            .map(|i| uniform_weight(i, n, h) * (i as f64 * h).powi(2))
            .sum();
        // ∫₀¹ x² dx = 1/3; the rule's error is (b − a) h² f''/12 = h²/6.
        assert!((s - (1.0 / 3.0 + h * h / 6.0)).abs() < 1e-15, "{s}");
    }
}
