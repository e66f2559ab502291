//! Free flights and transmittance through a medium for N wavelengths at once, the hero
//! (lane 0) driving the sampling, and the spectral-MIS bookkeeping that keeps every lane
//! unbiased.
//!
//! # The lane state
//!
//! A path is sampled once, with the densities of the hero wavelength; each lane j has its own
//! path contribution f_j and would have had its own path density p_j had it been the hero.
//! [`LaneState`] keeps β_j = f_j / p_hero and r_k = p_k / p_hero, and the one-sample
//! balance-heuristic estimate of lane j is β_j · g_j / ((1/N) Σ_k r_k) (Wilkie et al., "Hero
//! wavelength spectral sampling", EGSR 2014; the same ratios pbrt-v4's volumetric path tracer
//! keeps as r_u). With one lane, r = 1 and β is the usual throughput f/p.
//!
//! # Free flights
//!
//! * Homogeneous media: the distance t is drawn from σ_h e^{−σ_h t} (σ_h the hero's
//!   extinction); a real collision at t multiplies β_j by σ_s,j e^{−σ_t,j t}/(σ_h e^{−σ_h t})
//!   and r_k by σ_t,k e^{−σ_t,k t}/(σ_h e^{−σ_h t}); an escape past the exit at distance L by
//!   e^{−(σ_t,j − σ_h) L} (both).
//! * Heterogeneous media: delta tracking against the majorant σ̄ = max d · max_j σ_t,j.
//!   Tentative collisions are real with probability σ_t,h(x)/σ̄ (β_j ×= σ_s,j/σ_t,h,
//!   r_k ×= σ_t,k/σ_t,h) and null otherwise (β_j and r_j ×= σ_n,j/σ_n,h, σ_n = σ̄ − σ_t).
//!
//! Real collisions always scatter, the absorbed part being carried in β (σ_s rather than
//! σ_t in the numerator): "absorption as weight".
//!
//! # Transmittance
//!
//! Exact exp(−d σ_t,j ℓ) in homogeneous media; ratio tracking otherwise,
//! T_j = Π (1 − σ_t,j(x_i)/σ̄) over tentative collisions drawn with σ̄ (Novák et al. 2014),
//! unbiased for every lane from one set of collisions.

use glam::DVec3;
use rand::Rng;

use super::medium::{Density, Ray};
use super::optics::Optics;

/// The medium as the integrators see it for N wavelengths: density × optics per lane.
pub struct Medium<'a, const N: usize> {
    density: &'a dyn Density,
    optics: [&'a Optics; N],
    /// Per-lane extinction at unit density.
    sigma_t: [f64; N],
    /// Per-lane scattering at unit density.
    sigma_s: [f64; N],
    /// The majorant of delta tracking, max d · max σ_t.
    sigma_bar: f64,
    homogeneous: Option<f64>,
}

/// Where a free flight ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Flight {
    /// A real collision at distance t, point x.
    Scatter {
        /// Distance from the ray origin.
        t: f64,
        /// The point.
        x: DVec3,
    },
    /// The ray left the medium at distance `t_exit` (+∞ if it never entered or the medium
    /// is unbounded and the flight ran out of collisions) without a real collision.
    Escape {
        /// Where it left (or the origin if it never entered).
        t_exit: f64,
    },
}

/// Spectral-MIS path state (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaneState<const N: usize> {
    /// f_j / p_hero.
    pub beta: [f64; N],
    /// p_k / p_hero.
    pub r: [f64; N],
}

impl<const N: usize> Default for LaneState<N> {
    fn default() -> Self {
        Self {
            beta: [1.0; N],
            r: [1.0; N],
        }
    }
}

impl<const N: usize> LaneState<N> {
    /// The balance-heuristic estimate of each lane for a path whose last factor is `g_j`:
    /// β_j g_j / mean(r).
    #[inline]
    pub fn estimate(&self, g: [f64; N]) -> [f64; N] {
        let mean = self.r.iter().sum::<f64>() / N as f64;
        if mean.is_nan() || mean <= 0.0 {
            return [0.0; N];
        }
        std::array::from_fn(|j| self.beta[j] * g[j] / mean)
    }

    /// The largest lane estimate of a unit factor: what Russian roulette compares with.
    #[inline]
    pub fn max_throughput(&self) -> f64 {
        self.estimate([1.0; N]).into_iter().fold(0.0, f64::max)
    }

    /// Multiplies β_j by `f[j]` and r_k by `p[k]`.
    #[inline]
    pub fn scale(&mut self, f: [f64; N], p: [f64; N]) {
        for j in 0..N {
            self.beta[j] *= f[j];
            self.r[j] *= p[j];
        }
    }

    /// Divides every β by q (Russian-roulette survival).
    #[inline]
    pub fn survive(&mut self, q: f64) {
        for b in &mut self.beta {
            *b /= q;
        }
    }
}

/// Delta-tracking flights in unbounded heterogeneous media end after this majorant optical
/// depth with an escape (e^{−700} is below the smallest normal f64). Bounded media never
/// reach it.
const MAX_OPTICAL_DEPTH: f64 = 700.0;

impl<'a, const N: usize> Medium<'a, N> {
    /// The medium of `density` with the optics of each lane (lane 0 the hero).
    pub fn new(density: &'a dyn Density, optics: [&'a Optics; N]) -> Self {
        let sigma_t = optics.map(|o| o.sigma_t);
        let sigma_s = optics.map(|o| o.sigma_t * o.albedo);
        let max_sigma = sigma_t.iter().copied().fold(0.0, f64::max);
        Self {
            density,
            optics,
            sigma_t,
            sigma_s,
            sigma_bar: density.max_density() * max_sigma,
            homogeneous: density.homogeneous(),
        }
    }

    /// The optics of lane j.
    #[inline]
    pub fn optics(&self, j: usize) -> &'a Optics {
        self.optics[j]
    }

    /// The density field.
    pub fn density(&self) -> &'a dyn Density {
        self.density
    }

    /// Per-lane extinction at unit density.
    pub fn sigma_t(&self) -> [f64; N] {
        self.sigma_t
    }

    /// Samples the next real collision along `ray` (its origin may be inside or outside the
    /// medium), updating `state`.
    pub fn sample_flight<R: Rng + ?Sized>(
        &self,
        ray: &Ray,
        rng: &mut R,
        state: &mut LaneState<N>,
    ) -> Flight {
        let Some((t0, t1)) = self.density.interval(ray, f64::INFINITY) else {
            return Flight::Escape { t_exit: 0.0 };
        };
        if let Some(d) = self.homogeneous {
            let sig: [f64; N] = self.sigma_t.map(|s| d * s);
            let sh = sig[0];
            let len = t1 - t0;
            let tau = if sh > 0.0 {
                -(1.0 - rng.random::<f64>()).ln()
            } else {
                f64::INFINITY
            };
            let s = tau / sh;
            if s >= len || sh.is_nan() || sh <= 0.0 {
                if N > 1 && len.is_finite() {
                    let f: [f64; N] = std::array::from_fn(|j| (-(sig[j] - sh) * len).exp());
                    state.scale(f, f);
                }
                return Flight::Escape { t_exit: t1 };
            }
            let t = t0 + s;
            if N == 1 {
                state.scale([self.optics[0].albedo; N], [1.0; N]);
            } else {
                let hero = sh * (-sh * s).exp();
                let f: [f64; N] =
                    std::array::from_fn(|j| d * self.sigma_s[j] * (-sig[j] * s).exp() / hero);
                let p: [f64; N] = std::array::from_fn(|j| sig[j] * (-sig[j] * s).exp() / hero);
                state.scale(f, p);
            }
            return Flight::Scatter { t, x: ray.at(t) };
        }
        // Delta tracking.
        let sb = self.sigma_bar;
        if sb.is_nan() || sb <= 0.0 {
            return Flight::Escape { t_exit: t1 };
        }
        let mut t = t0;
        let mut tau_total = 0.0;
        loop {
            let step = -(1.0 - rng.random::<f64>()).ln();
            tau_total += step;
            t += step / sb;
            if t >= t1 || (t1.is_infinite() && tau_total > MAX_OPTICAL_DEPTH) {
                return Flight::Escape { t_exit: t1 };
            }
            let x = ray.at(t);
            let d = self.density.density(x);
            let sig: [f64; N] = self.sigma_t.map(|s| d * s);
            let sh = sig[0];
            if rng.random::<f64>() * sb < sh {
                if N == 1 {
                    state.scale([self.optics[0].albedo; N], [1.0; N]);
                } else {
                    let f: [f64; N] = std::array::from_fn(|j| d * self.sigma_s[j] / sh);
                    let p: [f64; N] = std::array::from_fn(|j| sig[j] / sh);
                    state.scale(f, p);
                }
                return Flight::Scatter { t, x };
            }
            if N > 1 {
                let nh = sb - sh;
                let f: [f64; N] = std::array::from_fn(|j| (sb - sig[j]) / nh);
                state.scale(f, f);
            }
        }
    }

    /// The transmittance of each lane from the ray origin to distance `t_max` along it
    /// (`f64::INFINITY`: out of the medium).
    pub fn transmittance<R: Rng + ?Sized>(&self, ray: &Ray, t_max: f64, rng: &mut R) -> [f64; N] {
        let Some((t0, t1)) = self.density.interval(ray, t_max) else {
            return [1.0; N];
        };
        if let Some(d) = self.homogeneous {
            let len = t1 - t0;
            if !len.is_finite() {
                return self.sigma_t.map(|s| if d * s > 0.0 { 0.0 } else { 1.0 });
            }
            return self.sigma_t.map(|s| (-d * s * len).exp());
        }
        let sb = self.sigma_bar;
        let mut tr = [1.0; N];
        if sb.is_nan() || sb <= 0.0 {
            return tr;
        }
        let mut t = t0;
        loop {
            t += -(1.0 - rng.random::<f64>()).ln() / sb;
            if t >= t1 {
                return tr;
            }
            let d = self.density.density(ray.at(t));
            for (t, s) in tr.iter_mut().zip(&self.sigma_t) {
                *t *= 1.0 - d * s / sb;
            }
            if tr.iter().all(|&v| v < 1e-300) {
                return [0.0; N];
            }
        }
    }
}
