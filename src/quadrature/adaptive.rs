//! Adaptive Gauss–Legendre quadrature of a pair of integrands on [a, b]: recursive
//! bisection, each panel by the 16-point rule ([`super::gauss_legendre`]), a panel kept when
//! its two halves agree with it.

use std::sync::OnceLock;

/// 16-point Gauss–Legendre nodes and weights on [−1, 1].
fn gl16() -> &'static (Vec<f64>, Vec<f64>) {
    static NODES: OnceLock<(Vec<f64>, Vec<f64>)> = OnceLock::new();
    NODES.get_or_init(|| super::gauss_legendre(16).unwrap_or_else(|_| (vec![0.0], vec![2.0])))
}

fn gl_panel(f: &impl Fn(f64) -> (f64, f64), a: f64, b: f64) -> (f64, f64) {
    let (x, w) = gl16();
    let (c, h) = (0.5 * (a + b), 0.5 * (b - a));
    let mut s = (0.0, 0.0);
    for (xi, wi) in x.iter().zip(w) {
        let v = f(c + h * xi);
        s.0 += wi * v.0;
        s.1 += wi * v.1;
    }
    (s.0 * h, s.1 * h)
}

/// ∫ₐᵇ of a pair of functions by adaptive 16-point Gauss–Legendre: a panel is accepted when
/// it agrees with its two halves to a relative 10⁻¹³ (of the larger component) or `abs_tol`
/// per unit length; depth ≤ 40. 0 for b ≤ a.
pub fn adaptive_gauss_legendre(
    f: &impl Fn(f64) -> (f64, f64),
    a: f64,
    b: f64,
    abs_tol: f64,
) -> (f64, f64) {
    fn rec(
        f: &impl Fn(f64) -> (f64, f64),
        a: f64,
        b: f64,
        whole: (f64, f64),
        depth: u32,
        abs_tol: f64,
    ) -> (f64, f64) {
        let m = 0.5 * (a + b);
        let l = gl_panel(f, a, m);
        let r = gl_panel(f, m, b);
        let sum = (l.0 + r.0, l.1 + r.1);
        let err = (sum.0 - whole.0).abs().max((sum.1 - whole.1).abs());
        let scale = sum.0.abs().max(sum.1.abs());
        if depth == 0 || err <= 1e-13 * scale + abs_tol * (b - a) {
            return sum;
        }
        let lr = rec(f, a, m, l, depth - 1, abs_tol);
        let rr = rec(f, m, b, r, depth - 1, abs_tol);
        (lr.0 + rr.0, lr.1 + rr.1)
    }
    if b <= a {
        return (0.0, 0.0);
    }
    let whole = gl_panel(f, a, b);
    rec(f, a, b, whole, 40, abs_tol)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_a_peaked_pair_to_the_tolerance() {
        // ∫₀¹ (1/(1e-4 + x²), cos 30x) = (100 atan 100, sin(30)/30).
        let f = |x: f64| (1.0 / (1e-4 + x * x), (30.0 * x).cos());
        let (a, b) = adaptive_gauss_legendre(&f, 0.0, 1.0, 1e-18);
        let want_a = 100.0 * 100f64.atan();
        assert!((a / want_a - 1.0).abs() < 1e-12, "{a} vs {want_a}");
        assert!((b - 30f64.sin() / 30.0).abs() < 1e-13, "{b}");
        assert_eq!(adaptive_gauss_legendre(&f, 1.0, 1.0, 1e-18), (0.0, 0.0));
    }
}
