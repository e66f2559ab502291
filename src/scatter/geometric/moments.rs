//! The energy moments of the ray orders (what [`Geometric`](super::Geometric)'s efficiencies
//! are made of), every order at once on one fixed quadrature in θᵢ.
//!
//! Per polarisation, with ε_p² T^p the energy fraction of order p at incidence θᵢ (formula
//! sheet §2.3, §2.5) and the weight 2π sin θᵢ cos θᵢ dθᵢ of the incident bundle:
//!
//! ```text
//! E_all  = 2π ∫ [R + (1 − R)² T/(1 − RT)] sin θᵢ cos θᵢ dθᵢ         (every order),
//! E_P    = 2π ∫ Σ_{p≤P} ε_p² T^p sin θᵢ cos θᵢ dθᵢ                   (orders 0..=P),
//! C_P    = 2π ∫ Σ_{p≤P} ε_p² T^p cos D_p(θᵢ) sin θᵢ cos θᵢ dθᵢ       (the cosine moment).
//! ```
//!
//! The integrand's order-independent parts (Fresnel factors, one chord's T, e^{2iθᵢ},
//! e^{−2iθₜ}) are computed once per node; order p + 1 follows from order p by
//! ε_{p+1}² T^{p+1} = ε_p² T^p · R T and e^{iD_{p+1}} = e^{iD_p} · e^{i(π − 2θₜ)}, since
//! D_p = 2θᵢ − π + p(π − 2θₜ). The nodes: Gauss–Legendre panels on [0, π/4] and on the
//! pieces [π/2 − 2g, π/2 − g], g = π/8, π/16, ... down to 10⁻¹³ (where (1 − R)R^p of high
//! orders concentrates), each piece cut into panels short enough that cos D_P turns by at
//! most 4 rad per panel. The adaptive integration per order that this replaces is kept as the
//! reference of the tests.

use std::f64::consts::{FRAC_PI_2, PI};

use super::rays::{Fresnel, Optics};
use num_complex::Complex64;

/// E_all, E_P and C_P per polarisation (perp, par), in a² units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Moments {
    pub(super) all: (f64, f64),
    pub(super) upto: (f64, f64),
    pub(super) cosine: (f64, f64),
}

/// The 16-point Gauss–Legendre rule on [−1, 1], computed once.
fn gauss_legendre_16() -> &'static (Vec<f64>, Vec<f64>) {
    static RULE: std::sync::OnceLock<(Vec<f64>, Vec<f64>)> = std::sync::OnceLock::new();
    RULE.get_or_init(|| {
        crate::quadrature::gauss_legendre::gauss_legendre(16)
            .expect("16 is a valid Gauss-Legendre order")
    })
}

/// The moments of orders 0..=`max_order` of the drop `o` describes (its `p` is ignored).
pub(super) fn moments(o: &Optics, max_order: u32) -> Moments {
    moments_many(o.n, &[o.kx4], max_order)[0]
}

/// [`moments`] for drops of one index n that differ only in their chord absorption
/// 4kx (one per entry of `kx4`): the nodes and their order-independent parts are shared,
/// each drop's result is the one [`moments`] gives it alone, to the bit.
pub(super) fn moments_many(n: f64, kx4: &[f64], max_order: u32) -> Vec<Moments> {
    let (x, w) = gauss_legendre_16();
    let mut acc = vec![[0.0f64; 6]; kx4.len()];
    let mut panel = |a: f64, b: f64| {
        let (c0, h) = (0.5 * (a + b), 0.5 * (b - a));
        for (xi, wi) in x.iter().zip(w) {
            let node = Node::at(n, c0 + h * xi);
            for (acc, &k) in acc.iter_mut().zip(kx4) {
                let v = node.integrand(k, max_order);
                for i in 0..6 {
                    acc[i] += wi * h * v[i];
                }
            }
        }
    };
    // Turns of cos D_P over a width: |dD/dθᵢ| ≤ 2P/n + 2.
    let rate = 2.0 * f64::from(max_order) / n + 2.0;
    let mut piece = |a: f64, b: f64| {
        let panels = ((b - a) * rate / 4.0).ceil().max(1.0) as usize;
        let step = (b - a) / panels as f64;
        for i in 0..panels {
            let lo = a + step * i as f64;
            let hi = if i + 1 == panels { b } else { lo + step };
            panel(lo, hi);
        }
    };
    let mut lo = 0.0;
    let mut gap = FRAC_PI_2 * 0.5;
    while gap > 1e-13 {
        let hi = FRAC_PI_2 - gap;
        piece(lo, hi);
        lo = hi;
        gap *= 0.5;
    }
    piece(lo, FRAC_PI_2);
    let s = 2.0 * PI;
    acc.into_iter()
        .map(|acc| Moments {
            all: (s * acc[0], s * acc[1]),
            upto: (s * acc[2], s * acc[3]),
            cosine: (s * acc[4], s * acc[5]),
        })
        .collect()
}

/// The order- and absorption-independent parts of the integrand at one node θᵢ.
struct Node {
    fr: Fresnel,
    ct: f64,
    sc: f64,
    /// e^{iD_0} = e^{i(2θᵢ − π)}.
    d0: Complex64,
    /// e^{i(π − 2θₜ)}, the phase step from order p to p + 1.
    step: Complex64,
}

impl Node {
    fn at(n: f64, ti: f64) -> Self {
        let (s, c) = ti.sin_cos();
        let c = c.max(0.0);
        let nct = (n * n - s * s).max(0.0).sqrt();
        let ct = nct / n;
        // sin θₜ = s/n.
        let st = s / n;
        Self {
            fr: Fresnel::from_cosines(n, c, nct),
            ct,
            sc: s * c,
            d0: Complex64::new(s * s - c * c, -2.0 * s * c),
            step: Complex64::new(st * st - ct * ct, 2.0 * st * ct),
        }
    }

    /// [E_all⊥, E_all∥, E_P⊥, E_P∥, C_P⊥, C_P∥] integrands, without the 2π, for chords of
    /// absorption 4kx.
    fn integrand(&self, kx4: f64, max_order: u32) -> [f64; 6] {
        let (fr, sc, d0, step) = (self.fr, self.sc, self.d0, self.step);
        let tau = kx4 * self.ct;
        let t = (-tau).exp();
        let mut out = [0.0; 6];
        for (k, (r, omr)) in [(fr.r_perp, fr.t_perp), (fr.r_par, fr.t_par)]
            .into_iter()
            .enumerate()
        {
            let rr = r * r;
            // 1 − RT = (1 − T) + T(1 − R), without cancellation.
            let q = -(-tau).exp_m1() + t * omr;
            let all = if q <= 0.0 {
                1.0
            } else {
                rr + omr * omr * t / q
            };
            // Order 0, then ε_p² T^p for p = 1..=P with its phase.
            let mut upto = rr;
            let mut cosine = rr * d0.re;
            let mut e = omr * omr * t;
            let mut z = d0;
            for _ in 1..=max_order {
                z *= step;
                upto += e;
                cosine += e * z.re;
                e *= rr * t;
            }
            out[k] = all * sc;
            out[2 + k] = upto * sc;
            out[4 + k] = cosine * sc;
        }
        out
    }
}
