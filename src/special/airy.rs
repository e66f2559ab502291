//! A fast Airy function Ai(z) for real z, for Airy's rainbow theory, which evaluates it at
//! every angle of a bow window.
//!
//! Ai satisfies y″ = z y. From a node z₀ where Ai(z₀) and Ai′(z₀) are known, the Taylor
//! coefficients cₙ = y⁽ⁿ⁾(z₀)/n! follow from the equation itself (differentiate it n times):
//!
//! ```text
//! c₀ = Ai(z₀),  c₁ = Ai′(z₀),  c₂ = z₀ c₀ / 2,
//! cₙ₊₂ = (z₀ cₙ + cₙ₋₁) / ((n + 1)(n + 2)),
//! ```
//!
//! so Ai(z₀ + d) = Σ cₙ dⁿ is a few dozen flops. The nodes are spaced h = 1/32 on
//! [−200, 100], their values taken once from `complex_bessel` (Amos's algorithm); with
//! |d| ≤ h/2 and |z₀| ≤ 200 the terms fall like (√|z₀| |d|)ⁿ/n! ≤ 0.23ⁿ/n!, so 16 terms
//! leave a truncation error below 10⁻¹⁹ of the envelope. Beyond the table:
//!
//! * z > 100: Ai(z) < e^{−666}, returned as 0 (it underflows double precision).
//! * z < −200: the oscillatory asymptotic expansion (Abramowitz & Stegun 10.4.60), with
//!   ζ = (2/3)|z|^{3/2} ≥ 1885,
//!   Ai(−x) = x^{−1/4} π^{−1/2} [sin(ζ + π/4) P(ζ) − cos(ζ + π/4) Q(ζ)],
//!   P = Σ (−1)ᵏ u₂ₖ ζ^{−2k}, Q = Σ (−1)ᵏ u₂ₖ₊₁ ζ^{−2k−1},
//!   uₖ = uₖ₋₁ (6k − 5)(6k − 3)(6k − 1) / (216 k (2k − 1)), u₀ = 1 (A&S 10.4.58); six terms
//!   are below 10⁻¹⁸ there.
//!
//! Accuracy against `complex_bessel` is tested to 10⁻¹⁰ of the envelope (|Ai| for z ≥ 0,
//! (π √|z|)^{−1/2} for z < 0, where Ai has zeros and a relative error means nothing).

use std::sync::OnceLock;

use num_complex::Complex64;

use crate::error::{Error, Range, Result};

/// Node spacing.
const H: f64 = 1.0 / 32.0;
/// The table's ends.
const Z_MIN: f64 = -200.0;
const Z_MAX: f64 = 100.0;
/// Taylor terms.
const TERMS: usize = 16;
/// 1/((n + 1)(n + 2)) for the coefficient recurrence.
const INV: [f64; TERMS] = {
    let mut a = [0.0; TERMS];
    let mut n = 1;
    while n < TERMS - 2 {
        a[n] = 1.0 / ((n + 1) * (n + 2)) as f64;
        n += 1;
    }
    a
};

/// Valid arguments (beyond ±10⁶ the phase ζ = (2/3)|z|^{3/2} carries no digits of z).
pub const AIRY_Z: Range = Range::closed(-1e6, 1e6);

struct Nodes {
    ai: Vec<f64>,
    aip: Vec<f64>,
}

fn nodes() -> Result<&'static Nodes> {
    static NODES: OnceLock<std::result::Result<Nodes, String>> = OnceLock::new();
    NODES
        .get_or_init(|| {
            let count = ((Z_MAX - Z_MIN) / H).round() as usize + 1;
            let mut ai = Vec::with_capacity(count);
            let mut aip = Vec::with_capacity(count);
            for k in 0..count {
                let z = Complex64::new(Z_MIN + k as f64 * H, 0.0);
                let a = complex_bessel::airy(z).map_err(|e| format!("Ai({}) failed: {e}", z.re))?;
                let d = complex_bessel::airyprime(z)
                    .map_err(|e| format!("Ai′({}) failed: {e}", z.re))?;
                ai.push(a.re);
                aip.push(d.re);
            }
            Ok(Nodes { ai, aip })
        })
        .as_ref()
        .map_err(|reason| Error::InvalidInput {
            name: "z",
            reason: reason.clone(),
        })
}

/// Ai(z) for real z (0 where it underflows, z > 100).
pub fn airy_ai(z: f64) -> Result<f64> {
    AIRY_Z.check("z", z)?;
    if z > Z_MAX {
        return Ok(0.0);
    }
    if z < Z_MIN {
        return Ok(oscillatory(-z));
    }
    let t = nodes()?;
    let k = ((z - Z_MIN) / H).round() as usize;
    let k = k.min(t.ai.len() - 1);
    let z0 = Z_MIN + k as f64 * H;
    let d = z - z0;
    let mut c = [0.0f64; TERMS];
    c[0] = t.ai[k];
    c[1] = t.aip[k];
    c[2] = z0 * c[0] / 2.0;
    for n in 1..TERMS - 2 {
        c[n + 2] = (z0 * c[n] + c[n - 1]) * INV[n];
    }
    Ok(c.iter().rev().fold(0.0, |acc, &cn| acc * d + cn))
}

/// Ai(−x) for x > 200 by the asymptotic expansion.
fn oscillatory(x: f64) -> f64 {
    let zeta = 2.0 / 3.0 * x * x.sqrt();
    let (mut p, mut q) = (0.0, 0.0);
    let mut u = 1.0;
    let mut zk = 1.0; // ζ^{−k}
    for k in 0..12usize {
        if k > 0 {
            let kf = k as f64;
            u *= (6.0 * kf - 5.0) * (6.0 * kf - 3.0) * (6.0 * kf - 1.0)
                / (216.0 * kf * (2.0 * kf - 1.0));
            zk /= zeta;
        }
        let term = u * zk;
        // (−1)^{⌊k/2⌋} into P for even k, into Q for odd k.
        let sign = if (k / 2) % 2 == 0 { 1.0 } else { -1.0 };
        if k % 2 == 0 {
            p += sign * term;
        } else {
            q += sign * term;
        }
        if term < 1e-18 {
            break;
        }
    }
    let phase = zeta + std::f64::consts::FRAC_PI_4;
    let (s, c) = phase.sin_cos();
    (s * p - c * q) / (std::f64::consts::PI.sqrt() * x.sqrt().sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference(z: f64) -> f64 {
        complex_bessel::airy(Complex64::new(z, 0.0)).unwrap().re
    }

    fn envelope(z: f64) -> f64 {
        if z >= 0.0 {
            reference(z).abs().max(f64::MIN_POSITIVE)
        } else {
            1.0 / (std::f64::consts::PI * (-z).sqrt()).sqrt()
        }
    }

    /// Against Amos's algorithm across the table, between nodes, and on the asymptotic side,
    /// to 1e-10 of the envelope.
    #[test]
    fn agrees_with_complex_bessel() {
        let mut worst: f64 = 0.0;
        let mut z = -1000.0;
        while z <= 99.0 {
            let got = airy_ai(z).unwrap();
            let err = (got - reference(z)).abs() / envelope(z);
            worst = worst.max(err);
            assert!(
                err <= 1e-10,
                "Ai({z}) = {got} against {}: {err:.1e}",
                reference(z)
            );
            // An irrational step visits every offset from the nodes.
            z += if z.abs() < 20.0 { 0.013_7 } else { 0.731 };
        }
        // Measured: 5e-12, at the far negative end, where the phase ζ = (2/3)|z|^{3/2} ≈ 2·10⁴
        // itself carries ζ ε ≈ 5e-12 of rounding in either code.
        println!("worst {worst:.1e}");
    }

    #[test]
    fn known_values_and_ends() {
        // Ai(0) = 3^{−2/3}/Γ(2/3) (A&S 10.4.4).
        assert!((airy_ai(0.0).unwrap() - 0.355_028_053_887_817_2).abs() < 1e-15);
        // The first zero a₁ = −2.338107410459767 (A&S Table 10.13).
        assert!(airy_ai(-2.338_107_410_459_767).unwrap().abs() < 1e-14);
        assert_eq!(airy_ai(150.0).unwrap(), 0.0);
        assert!(airy_ai(f64::NAN).is_err());
        assert!(airy_ai(-2e6).is_err());
    }
}
