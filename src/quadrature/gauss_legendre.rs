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

/// The 4-point Gauss–Legendre rule mapped to [0, 1]: (node, weight), the nodes ascending,
/// correctly rounded (Abramowitz & Stegun, Table 25.4). [`gauss_legendre`]'s Newton
/// iteration gives the same rule to within an ulp; these constants keep the sun's disc
/// averages, which use them per grid cell, independent of that iteration.
pub const UNIT_4: [(f64, f64); 4] = [
    (0.069_431_844_202_973_71, 0.173_927_422_568_726_93),
    (0.330_009_478_207_571_9, 0.326_072_577_431_273_07),
    (0.669_990_521_792_428_1, 0.326_072_577_431_273_07),
    (0.930_568_155_797_026_3, 0.173_927_422_568_726_93),
];

/// The 6-point Gauss–Legendre rule mapped to [0, 1], as [`UNIT_4`].
pub const UNIT_6: [(f64, f64); 6] = [
    (0.033_765_242_898_423_98, 0.085_662_246_189_585_17),
    (0.169_395_306_766_867_74, 0.180_380_786_524_069_3),
    (0.380_690_406_958_401_5, 0.233_956_967_286_345_52),
    (0.619_309_593_041_598_5, 0.233_956_967_286_345_52),
    (0.830_604_693_233_132_3, 0.180_380_786_524_069_3),
    (0.966_234_757_101_576, 0.085_662_246_189_585_17),
];

/// Gauss–Legendre on [0, 1] graded toward 0: `points` nodes on each of the panels
/// [2^{−k−1}, 2^{−k}], k = 0 … `panels` − 1, and on [0, 2^{−panels}], listed in that order
/// (from [1/2, 1] toward 0, the nodes ascending within each panel). For integrands whose
/// derivative is singular at 0, such as the H-function's kernel μ/(μ + μ'), which equal
/// panels resolve slowly.
pub fn dyadic_gauss_legendre(points: usize, panels: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    let (x, w) = gauss_legendre(points)?;
    let mut nodes = Vec::with_capacity((panels + 1) * points);
    let mut weights = Vec::with_capacity(nodes.capacity());
    let mut panel = |a: f64, b: f64| {
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        for (xi, wi) in x.iter().zip(&w) {
            nodes.push(mid + half * xi);
            weights.push(half * wi);
        }
    };
    let mut hi: f64 = 1.0;
    for _ in 0..panels {
        panel(0.5 * hi, hi);
        hi *= 0.5;
    }
    panel(0.0, hi);
    Ok((nodes, weights))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tabulated unit rules are [`gauss_legendre`]'s, mapped to [0, 1], to an ulp.
    #[test]
    fn unit_rules_are_the_computed_ones() {
        for rule in [&UNIT_4[..], &UNIT_6[..]] {
            let (x, w) = gauss_legendre(rule.len()).unwrap();
            for ((u, v), (x, w)) in rule.iter().zip(x.iter().zip(&w)) {
                assert!((u - 0.5 * (x + 1.0)).abs() <= 2e-16, "{u} {x}");
                assert!((v - 0.5 * w).abs() <= 2e-16, "{v} {w}");
            }
        }
    }

    /// The dyadic grid covers [0, 1]: its weights sum to 1, and it integrates √μ (whose
    /// derivative is singular at 0) to 2/3 far better than its node count would uniformly.
    #[test]
    fn dyadic_grid_integrates_a_root_singularity() {
        let (x, w) = dyadic_gauss_legendre(8, 44).unwrap();
        assert_eq!(x.len(), 360);
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        let s: f64 = x.iter().zip(&w).map(|(x, w)| w * x.sqrt()).sum();
        assert!((s - 2.0 / 3.0).abs() < 1e-14, "{s}");
    }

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
