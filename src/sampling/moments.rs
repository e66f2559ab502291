//! Streamed sample moments up to the fourth, and MCNP's relative variance of the variance
//! (VOV), the statistic that says whether a Monte Carlo standard error can be trusted: a
//! heavy-tailed estimator (infinite or nearly infinite variance) shows a small, stable-looking
//! standard error long before its mean converges, and a VOV above 0.1 flags it (X-5 Monte
//! Carlo Team, MCNP manual, LA-UR-03-1987, ch. 2 §VI: the ten statistical checks).

/// Running central moments of M quantities: the mean and the sums of squared, cubed and
/// fourth-power deviations, updated one sample at a time and merged pairwise (Welford; the
/// higher moments by Pébay's update and merge formulas, Sandia report SAND2008-6212), so the
/// relative variance of the variance streams without keeping the samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moments<const M: usize> {
    n: f64,
    mean: [f64; M],
    m2: [f64; M],
    m3: [f64; M],
    m4: [f64; M],
}

impl<const M: usize> Default for Moments<M> {
    fn default() -> Self {
        Self::empty()
    }
}

impl<const M: usize> Moments<M> {
    /// No samples.
    pub fn empty() -> Self {
        Self {
            n: 0.0,
            mean: [0.0; M],
            m2: [0.0; M],
            m3: [0.0; M],
            m4: [0.0; M],
        }
    }

    /// Adds one sample.
    pub fn push(&mut self, v: [f64; M]) {
        self.n += 1.0;
        let n = self.n;
        for (k, &x) in v.iter().enumerate() {
            let d = x - self.mean[k];
            let dn = d / n;
            let t = d * dn * (n - 1.0);
            let (m2, m3) = (self.m2[k], self.m3[k]);
            self.m4[k] +=
                t * dn * dn * (n * n - 3.0 * n + 3.0) + 6.0 * dn * dn * m2 - 4.0 * dn * m3;
            self.m3[k] += t * dn * (n - 2.0) - 3.0 * dn * m2;
            self.mean[k] += dn;
            self.m2[k] += d * (x - self.mean[k]);
        }
    }

    /// Adds the samples of `o`.
    pub fn merge(&mut self, o: &Self) {
        if o.n == 0.0 {
            return;
        }
        let (na, nb) = (self.n, o.n);
        let n = na + nb;
        for k in 0..M {
            let d = o.mean[k] - self.mean[k];
            let (m2a, m2b, m3a, m3b) = (self.m2[k], o.m2[k], self.m3[k], o.m3[k]);
            let d2 = d * d;
            self.m4[k] += o.m4[k]
                + d2 * d2 * na * nb * (na * na - na * nb + nb * nb) / (n * n * n)
                + 6.0 * d2 * (na * na * m2b + nb * nb * m2a) / (n * n)
                + 4.0 * d * (na * m3b - nb * m3a) / n;
            self.m3[k] +=
                m3b + d2 * d * na * nb * (na - nb) / (n * n) + 3.0 * d * (na * m2b - nb * m2a) / n;
            self.mean[k] += d * o.n / n;
            self.m2[k] += o.m2[k] + d * d * self.n * o.n / n;
        }
        self.n = n;
    }

    /// The number of samples.
    pub fn count(&self) -> u64 {
        self.n as u64
    }

    /// The sample means.
    pub fn mean(&self) -> [f64; M] {
        self.mean
    }

    /// The unbiased sample variances s² (NaN below two samples).
    pub fn variance(&self) -> [f64; M] {
        let n = self.n;
        self.m2
            .map(|m2| if n > 1.0 { m2 / (n - 1.0) } else { f64::NAN })
    }

    /// MCNP's relative variance of the variance, VOV = Σ(x − x̄)⁴ / (Σ(x − x̄)²)² − 1/N: the
    /// estimated relative variance of s²/N, small (< 0.1, MCNP's test) when the variance and
    /// so the confidence interval can be trusted. 0 when every sample is equal (the estimate
    /// is then exact), NaN with no samples.
    pub fn vov(&self) -> [f64; M] {
        let n = self.n;
        std::array::from_fn(|k| {
            if n == 0.0 {
                f64::NAN
            } else if self.m2[k] == 0.0 {
                0.0
            } else {
                self.m4[k] / (self.m2[k] * self.m2[k]) - 1.0 / n
            }
        })
    }
}

/// VOV above this flags an estimate whose standard error is not to be trusted (MCNP's limit).
pub const VOV_LIMIT: f64 = 0.1;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vov_streams_and_merges_as_the_two_pass_formula() {
        // A skewed sample: the streamed and chunk-merged VOV equals the two-pass one to
        // rounding (1e-10 relative; 10⁴ values with a heavy tail).
        let xs: Vec<f64> = (0..10_000)
            .map(|i| {
                let u = (f64::from(i) + 0.5) / 10_000.0;
                u.powi(-2).min(1e6) * if i % 3 == 0 { 1.0 } else { 0.1 }
            })
            .collect();
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let m2: f64 = xs.iter().map(|x| (x - mean).powi(2)).sum();
        let m4: f64 = xs.iter().map(|x| (x - mean).powi(4)).sum();
        let want = m4 / (m2 * m2) - 1.0 / n;
        let mut a = Moments::<1>::empty();
        for x in &xs[..3000] {
            a.push([*x]);
        }
        let mut b = Moments::<1>::empty();
        for x in &xs[3000..] {
            b.push([*x]);
        }
        a.merge(&b);
        let got = a.vov()[0];
        assert!((got / want - 1.0).abs() < 1e-10, "{got} vs {want}");
        let mut c = Moments::<1>::empty();
        c.push([2.0]);
        c.push([2.0]);
        assert_eq!(c.vov()[0], 0.0);
        assert!(Moments::<1>::empty().vov()[0].is_nan());
    }
}
