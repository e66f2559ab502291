//! The 15-point Gauss–Kronrod rule on [−1, 1] with its embedded 7-point Gauss rule.
//!
//! Kronrod (1965) extended the n-point Gauss rule by n + 1 nodes so that the 2n + 1 nodes
//! integrate polynomials of degree 3n + 1 exactly; for n = 7 the pair is exact to degree
//! 22 (Kronrod) and 13 (Gauss), and |K − G| estimates the error of K. The abscissae and
//! weights are those of QUADPACK's `qk15` (Piessens et al. 1983), checked by the tests.

// The non-negative Kronrod abscissae, their weights, and the Gauss weights of the abscissae
// XGK[1], XGK[3], XGK[5], XGK[7] = 0.
const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
const WGK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
const WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// The 15 nodes on [−1, 1] with their Kronrod and Gauss (0 off the Gauss nodes) weights.
pub struct KronrodRule {
    /// The nodes, ascending.
    pub x: [f64; 15],
    /// The Kronrod weights.
    pub wk: [f64; 15],
    /// The weights of the embedded 7-point Gauss rule, 0 at the other nodes.
    pub wg: [f64; 15],
}

/// The 7–15 Gauss–Kronrod pair on [−1, 1].
pub const GK15: KronrodRule = {
    let mut x = [0.0; 15];
    let mut wk = [0.0; 15];
    let mut wg = [0.0; 15];
    let mut i = 0;
    while i < 7 {
        x[i] = -XGK[i];
        x[14 - i] = XGK[i];
        wk[i] = WGK[i];
        wk[14 - i] = WGK[i];
        if i % 2 == 1 {
            wg[i] = WG[i / 2];
            wg[14 - i] = WG[i / 2];
        }
        i += 1;
    }
    wk[7] = WGK[7];
    wg[7] = WG[3];
    KronrodRule { x, wk, wg }
};

#[cfg(test)]
mod tests {
    use super::*;

    fn gk(f: impl Fn(f64) -> f64) -> (f64, f64) {
        let k = (0..15).map(|i| GK15.wk[i] * f(GK15.x[i])).sum();
        let g = (0..15).map(|i| GK15.wg[i] * f(GK15.x[i])).sum();
        (k, g)
    }

    #[test]
    fn gauss_kronrod_rule_is_exact_to_its_degree() {
        // ∫_{-1}^{1} x^d dx = 2/(d+1) for even d, 0 for odd d. Kronrod-15: degree 22;
        // Gauss-7: degree 13.
        for d in 0..=23 {
            let exact = if d % 2 == 0 {
                2.0 / (d + 1) as f64
            } else {
                0.0
            };
            let (k, g) = gk(|x| x.powi(d));
            if d <= 22 {
                assert!((k - exact).abs() < 1e-15, "K15 degree {d}: {k} vs {exact}");
            }
            if d <= 13 {
                assert!((g - exact).abs() < 1e-15, "G7 degree {d}: {g} vs {exact}");
            }
        }
        // Not exact beyond: the error estimate is not vacuous.
        assert!((gk(|x| x.powi(24)).0 - 2.0 / 25.0).abs() > 1e-12);
        assert!((gk(|x| x.powi(14)).1 - 2.0 / 15.0).abs() > 1e-6);
    }
}
