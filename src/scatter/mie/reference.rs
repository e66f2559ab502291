//! A plain Lorenz–Mie solver, transcribed from the textbook: the oracle for the fast path.
//!
//! This follows BHMIE (Bohren & Huffman 1983, Appendix A) step by step: Dₙ(mx) by downward
//! recurrence from zero, ψₙ and χₙ by upward recurrence, aₙ and bₙ
//! from Eq. 4.88, and for every angle its own loop over n with the recurrences for πₙ and
//! τₙ. It has no blocking, no vector code, no special cases and no ratio forms, so it is easy
//! to check by eye. One change from BHMIE: the downward recurrence starts at
//! 2 max(N, |mx|) + 50 instead of max(N, |mx|) + 15, because BHMIE's start leaves errors of
//! ~1e-10 in Dₙ(mx) near n ≈ |mx|, while above |mx| each step shrinks the start error by
//! about (|mx|/2n)², so from twice as high it is gone. It is slower, and it loses digits
//! where the fast path does not (ψ₁ cancels for x ≲ 10⁻², so keep x ≳ 0.1 when comparing),
//! which is why it is not the default.

use num_complex::Complex64;

use super::{check_domain, default_terms};
use crate::error::Result;

/// The coefficients of one sphere by the textbook method.
#[derive(Debug, Clone)]
pub struct ReferenceMie {
    /// Size parameter.
    pub x: f64,
    /// aₙ for n = 1, …, N (index n − 1).
    pub a: Vec<Complex64>,
    /// bₙ for n = 1, …, N (index n − 1).
    pub b: Vec<Complex64>,
}

impl ReferenceMie {
    /// Solves (x, m) with `n_terms` terms (Wiscombe's default if `None`).
    pub fn solve(x: f64, m: Complex64, n_terms: Option<usize>) -> Result<Self> {
        check_domain(x, m)?;
        let nstop = n_terms.unwrap_or_else(|| default_terms(x));
        let y = m * x;
        let nmx = 2 * nstop.max(y.norm() as usize) + 50;
        let mut d = vec![Complex64::new(0.0, 0.0); nmx + 1];
        for n in (1..=nmx).rev() {
            let rn = n as f64;
            d[n - 1] = rn / y - 1.0 / (d[n] + rn / y);
        }
        let mut psi0 = x.cos();
        let mut psi1 = x.sin();
        let mut chi0 = -x.sin();
        let mut chi1 = x.cos();
        let mut xi1 = Complex64::new(psi1, -chi1);
        let mut a = Vec::with_capacity(nstop);
        let mut b = Vec::with_capacity(nstop);
        for (n, &dn) in d.iter().enumerate().take(nstop + 1).skip(1) {
            let rn = n as f64;
            let psi = (2.0 * rn - 1.0) * psi1 / x - psi0;
            let chi = (2.0 * rn - 1.0) * chi1 / x - chi0;
            let xi = Complex64::new(psi, -chi);
            let da = dn / m + rn / x;
            let db = dn * m + rn / x;
            a.push((da * psi - psi1) / (da * xi - xi1));
            b.push((db * psi - psi1) / (db * xi - xi1));
            psi0 = psi1;
            psi1 = psi;
            chi0 = chi1;
            chi1 = chi;
            xi1 = Complex64::new(psi1, -chi1);
        }
        Ok(Self { x, a, b })
    }

    /// S₁(μ), S₂(μ) at one cosine, summed term by term.
    pub fn amplitudes(&self, mu: f64) -> (Complex64, Complex64) {
        let mut s1 = Complex64::new(0.0, 0.0);
        let mut s2 = Complex64::new(0.0, 0.0);
        let mut pi_prev = 0.0;
        let mut pi = 1.0;
        for (i, (an, bn)) in self.a.iter().zip(&self.b).enumerate() {
            let n = (i + 1) as f64;
            let tau = n * mu * pi - (n + 1.0) * pi_prev;
            let w = (2.0 * n + 1.0) / (n * (n + 1.0));
            s1 += w * (an * pi + bn * tau);
            s2 += w * (an * tau + bn * pi);
            let next = ((2.0 * n + 1.0) * mu * pi - (n + 1.0) * pi_prev) / n;
            pi_prev = pi;
            pi = next;
        }
        (s1, s2)
    }

    /// Q_ext from the series, Q_sca, Q_back and g, as in BHMIE.
    pub fn efficiencies(&self) -> (f64, f64, f64, f64) {
        let x2 = self.x * self.x;
        let (mut ext, mut sca, mut gsum) = (0.0, 0.0, 0.0);
        let mut back = Complex64::new(0.0, 0.0);
        let n_max = self.a.len();
        for i in 0..n_max {
            let n = (i + 1) as f64;
            let (an, bn) = (self.a[i], self.b[i]);
            ext += (2.0 * n + 1.0) * (an.re + bn.re);
            sca += (2.0 * n + 1.0) * (an.norm_sqr() + bn.norm_sqr());
            back += (2.0 * n + 1.0) * (-1.0f64).powi(n as i32) * (an - bn);
            gsum += (2.0 * n + 1.0) / (n * (n + 1.0)) * (an * bn.conj()).re;
            if i + 1 < n_max {
                let (a1, b1) = (self.a[i + 1], self.b[i + 1]);
                gsum += n * (n + 2.0) / (n + 1.0) * (an * a1.conj() + bn * b1.conj()).re;
            }
        }
        let q_sca = 2.0 * sca / x2;
        (
            2.0 * ext / x2,
            q_sca,
            back.norm_sqr() / x2,
            4.0 * gsum / (x2 * q_sca),
        )
    }
}
