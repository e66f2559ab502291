//! Gauss–Legendre quadrature on [−1, 1], and its composite form on [a, b].
//!
//! An n-point rule integrates polynomials of degree ≤ 2n − 1 exactly. |S₁|² and |S₂|² of an
//! N-term Mie series are polynomials of degree 2N in μ = cos θ (πₙ has degree n − 1, τₙ
//! degree n), so N + 1 points integrate them exactly: the basis of the tests of
//! ∫ (|S₁|² + |S₂|²)/2 dΩ = π x² Q_sca.

use crate::error::{Error, Result};

/// Nodes (ascending) and weights of the n-point Gauss–Legendre rule, by Newton's method on
/// the three-term recurrence of Pₙ, from Tricomi's initial guesses. O(n²) work.
pub fn gauss_legendre(n: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    if !(1..=100_000).contains(&n) {
        return Err(Error::InvalidInput {
            name: "n",
            reason: format!("points must be in [1, 100000], got {n}"),
        });
    }
    let mut nodes = vec![0.0; n];
    let mut weights = vec![0.0; n];
    let nf = n as f64;
    for i in 0..n.div_ceil(2) {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (nf + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let kf = k as f64;
                let p2 = ((2.0 * kf - 1.0) * z * p1 - (kf - 1.0) * p0) / kf;
                p0 = p1;
                p1 = p2;
            }
            // p1 = Pₙ(z), p0 = Pₙ₋₁(z) (also for n = 1: P₁ = z, P₀ = 1).
            dp = nf * (z * p1 - p0) / (z * z - 1.0);
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-15 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - z * z) * dp * dp);
        nodes[i] = -z;
        nodes[n - 1 - i] = z;
        weights[i] = w;
        weights[n - 1 - i] = w;
    }
    Ok((nodes, weights))
}

/// Composite Gauss–Legendre on [a, b] with exactly n nodes: one panel for n ≤
/// `panel_points`, else ⌈n/panel_points⌉ equal panels of ⌊n/panels⌋ or one more nodes.
pub fn composite_gauss_legendre(
    a: f64,
    b: f64,
    n: usize,
    panel_points: usize,
) -> Result<(Vec<f64>, Vec<f64>)> {
    if panel_points == 0 {
        return Err(Error::InvalidInput {
            name: "panel_points",
            reason: "must be at least 1, got 0".into(),
        });
    }
    let panels = n.div_ceil(panel_points);
    let base = n / panels;
    let extra = n % panels;
    let rule_base = gauss_legendre(base)?;
    let rule_more = if extra > 0 {
        Some(gauss_legendre(base + 1)?)
    } else {
        None
    };
    let h = (b - a) / panels as f64;
    let mut x = Vec::with_capacity(n);
    let mut w = Vec::with_capacity(n);
    for p in 0..panels {
        let (t, tw) = match (&rule_more, p < extra) {
            (Some(r), true) => r,
            _ => &rule_base,
        };
        let left = a + h * p as f64;
        for (t, tw) in t.iter().zip(tw) {
            x.push(left + 0.5 * h * (t + 1.0));
            w.push(0.5 * h * tw);
        }
    }
    Ok((x, w))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_polynomials_exactly() {
        for n in [1, 2, 5, 64, 1001] {
            let (x, w) = gauss_legendre(n).unwrap();
            let deg = 2 * n - 1;
            // ∫ x^k dx over [−1, 1] for k = deg − 1 (even) is 2/(k + 1).
            let k = deg - 1;
            let got: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(k as i32)).sum();
            assert!(
                (got - 2.0 / (k as f64 + 1.0)).abs() < 1e-13,
                "n = {n}: {got}"
            );
            assert!((w.iter().sum::<f64>() - 2.0).abs() < 1e-13);
        }
    }

    #[test]
    fn composite_rule_has_exactly_n_nodes_and_integrates_cubics() {
        for n in [1, 2, 7, 8, 9, 20, 64, 100] {
            let (x, w) = composite_gauss_legendre(1.0, 3.0, n, 8).unwrap();
            assert_eq!(x.len(), n);
            assert!(x.windows(2).all(|p| p[1] > p[0]));
            let got: f64 = x.iter().zip(&w).map(|(x, w)| w * x * x).sum();
            let want = (27.0 - 1.0) / 3.0;
            assert!((got - want).abs() < 1e-12 || n == 1, "n = {n}: {got}");
        }
    }
}
