//! The paper's droplet function: a Monte Carlo histogram of rays shot through a sphere.
//!
//! Hegarty (2008, "Geometric and path tracing methods for simulating light transport
//! through volumes of water particles", ACM Crossroads, §3 and Figure 3) builds the droplet
//! function by tracing random rays through a spherical drop with Snell's law, the law of
//! reflection and Fresnel's equations, and counting the exit directions in buckets of
//! cos θ. [`RayMc`] does exactly that, in 3-D vector form, independently of the analytic
//! formulas of [`crate::scatter::geometric`], so that each checks the other:
//!
//! 1. A ray parallel to +z is born at a point uniform over the projected disc: impact
//!    parameter b = a√u₁, azimuth 2πu₂ (uniform in area).
//! 2. At every surface interaction, with cos θ the incidence cosine and R the Fresnel power
//!    reflectance of the ray's polarisation (R⊥ = r⊥², R∥ = r∥², with the indices on the
//!    two sides), the ray is reflected with probability R and refracted otherwise
//!    (r = (n₁ cos θ₁ − n₂ cos θ₂)/(n₁ cos θ₁ + n₂ cos θ₂) for ⊥,
//!    (n₂ cos θ₁ − n₁ cos θ₂)/(n₂ cos θ₁ + n₁ cos θ₂) for ∥).
//! 3. Inside, each chord of length ℓ is survived with probability exp(−αℓ), α = 4πk/λ
//!    (αℓ = 2kx ℓ/a); an absorbed ray is counted in `rays_absorbed`.
//! 4. A ray still inside after [`MAX_INTERNAL_BOUNCES`] internal reflections is counted in
//!    `rays_lost` (a fraction (1 − R)R^{1000} of the rays, all within ~10⁻³ rad of grazing).
//! 5. A ray that leaves adds one count to the bucket of its cos θ = d̂_out · ẑ.
//!
//! Polarisation: a ray stays in its plane of incidence, which is its scattering plane, so
//! its ⊥ and ∥ components never mix and each has its own Fresnel probabilities throughout.
//! [`Polarisation::Unpolarised`] therefore gives each ray a polarisation at birth, ⊥ or ∥
//! with probability ½, and keeps it: the histogram then estimates (I⊥ + I∥)/2 exactly.
//! Drawing each interaction with the mean (R⊥ + R∥)/2 instead would estimate a different,
//! wrong quantity, e.g. for p = 2 the mean of (1 − R)² R over the two polarisations is not
//! (1 − R̄)² R̄ (at the primary rainbow ray of water, ε² = 0.0878 ⊥ and 0.0033 ∥, mean
//! 0.0456, while R̄ = 0.0572 gives 0.0509, 12% too much).
//!
//! No diffraction: the paper has none, and a ray picture cannot produce it (it is the
//! other πa² of Q_ext = 2, [`crate::scatter::geometric::diffraction_intensity`]).
//!
//! Determinism: rays are processed in chunks of [`CHUNK_RAYS`]; chunk c draws from a
//! `Pcg64Mcg` seeded by [`crate::random::chunk_stream`]`(seed, c)`, the ray index fixes its chunk and
//! its place in the chunk's stream, the chunks run in parallel with rayon and are summed in
//! chunk order: the result is bit-identical for any number of threads.
//!
//! # Example
//!
//! ```
//! use droplet::scatter::model::Droplet;
//! use droplet::scatter::ray_mc::{Polarisation, RayMc};
//! use num_complex::Complex64;
//!
//! let drop = Droplet::new(100.0, 550.0, Complex64::new(1.333, 0.0))?;
//! let mc = RayMc::new(100_000, 180, 1, Polarisation::Unpolarised)?;
//! let r = mc.run(&drop)?;
//! assert_eq!(r.counts.iter().sum::<u64>() + r.rays_absorbed + r.rays_lost, r.rays);
//! let total: f64 = r.phase_per_sr.iter().sum::<f64>() * 4.0 * std::f64::consts::PI / 180.0;
//! assert!((total - 1.0).abs() < 1e-12); // ∫ p dΩ = 1
//! # Ok::<(), droplet::Error>(())
//! ```

use std::f64::consts::PI;

use rand::Rng;
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;

use crate::error::{Error, Range, Result};
use crate::random::chunk_stream;
use crate::scatter::model::{
    Droplet, Intensities, ModelEfficiencies, ScatteringModel, check_angles,
};

/// Internal reflections after which a ray is abandoned and counted as lost.
pub const MAX_INTERNAL_BOUNCES: u32 = 1000;

/// The highest order a ray can leave with (p = internal reflections + 1): every order.
pub const ALL_ORDERS: u32 = MAX_INTERNAL_BOUNCES + 1;

/// Rays per chunk, the unit of the random streams and of parallel work.
pub const CHUNK_RAYS: u64 = 1 << 16;

/// The largest number of rays accepted.
pub const MAX_RAYS: u64 = 1 << 40;

/// The largest number of buckets accepted.
pub const MAX_BUCKETS: usize = 10_000_000;

/// Which polarisation the rays carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Polarisation {
    /// Perpendicular to the scattering plane (TE, S₁): Fresnel R⊥ at every interaction.
    Perp,
    /// Parallel to the scattering plane (TM, S₂): Fresnel R∥ at every interaction.
    Par,
    /// Each ray ⊥ or ∥ with probability ½ at birth (see the module documentation).
    #[default]
    Unpolarised,
}

/// The paper's ray-shooting droplet function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayMc {
    rays: u64,
    buckets: usize,
    seed: u64,
    polarisation: Polarisation,
    max_order: u32,
}

impl Default for RayMc {
    /// 10⁶ rays, 1800 buckets, seed 0, unpolarised.
    fn default() -> Self {
        Self {
            rays: 1_000_000,
            buckets: 1800,
            seed: 0,
            polarisation: Polarisation::Unpolarised,
            max_order: ALL_ORDERS,
        }
    }
}

/// What a run of [`RayMc`] counted.
#[derive(Debug, Clone, PartialEq)]
pub struct RayMcResult {
    /// `buckets + 1` ascending bucket edges in cos θ, from −1 (backward) to 1 (forward),
    /// equally spaced.
    pub bucket_edges_cos: Vec<f64>,
    /// Rays that left the drop in each bucket.
    pub counts: Vec<u64>,
    /// The phase function of the scattered rays in each bucket, in sr⁻¹:
    /// counts / (N_scattered · 2π Δμ), so that Σ p ΔΩ = 1.
    pub phase_per_sr: Vec<f64>,
    /// The binomial standard error of `phase_per_sr`:
    /// √(c (1 − c/N_scattered)) / (N_scattered · 2π Δμ).
    pub stderr_per_sr: Vec<f64>,
    /// The intensity in each bucket in |S|²/x² units (dσ/dΩ over a², of the chosen
    /// polarisation, unpolarised = (⊥ + ∥)/2): counts/N · π / (2π Δμ). Each ray carries
    /// πa²/N of the power falling on the projected disc, so Σ I ΔΩ = π (1 − absorbed − lost)
    /// — the geometric part of Q_ext = 2, Q = 1 (no diffraction).
    pub intensity: Vec<f64>,
    /// The standard error of `intensity`, √c · π / (N · 2π Δμ) (Poisson).
    pub intensity_stderr: Vec<f64>,
    /// The rays shot, N.
    pub rays: u64,
    /// Rays absorbed inside (0 for k = 0).
    pub rays_absorbed: u64,
    /// Rays abandoned after [`MAX_INTERNAL_BOUNCES`] internal reflections.
    pub rays_lost: u64,
    /// Rays that left with an order p above [`RayMc::max_order`] (p = 0 for the external
    /// reflection, internal reflections + 1 after a refraction out): traced like every
    /// other ray, so the random streams do not depend on the cut, and left out of the
    /// histogram. 0 with every order.
    pub rays_beyond_max_order: u64,
    /// The mean cos θ of the scattered rays (the asymmetry parameter g of the histogram's
    /// phase function, computed from the exact exit directions, not the buckets).
    pub mean_cos: f64,
}

impl RayMcResult {
    /// Rays that left the drop with an order counted: N − absorbed − lost − beyond the
    /// highest order.
    pub fn rays_scattered(&self) -> u64 {
        self.rays - self.rays_absorbed - self.rays_lost - self.rays_beyond_max_order
    }

    /// The bucket index that contains cos θ (cos θ = 1 falls in the last bucket).
    pub fn bucket_of(&self, cos_theta: f64) -> usize {
        bucket_index(cos_theta, self.counts.len())
    }
}

fn bucket_index(mu: f64, buckets: usize) -> usize {
    let b = ((mu + 1.0) * 0.5 * buckets as f64).floor();
    if b.is_nan() || b < 0.0 {
        0
    } else {
        (b as usize).min(buckets - 1)
    }
}

impl RayMc {
    /// `rays` ≥ 1 rays (≤ [`MAX_RAYS`]) into `buckets` ≥ 1 equal buckets of cos θ
    /// (≤ [`MAX_BUCKETS`]), random streams from `seed`.
    pub fn new(rays: u64, buckets: usize, seed: u64, polarisation: Polarisation) -> Result<Self> {
        if !(1..=MAX_RAYS).contains(&rays) {
            return Err(Error::OutOfRange {
                name: "rays",
                value: rays as f64,
                range: Range::closed(1.0, MAX_RAYS as f64),
            });
        }
        if !(1..=MAX_BUCKETS).contains(&buckets) {
            return Err(Error::OutOfRange {
                name: "buckets",
                value: buckets as f64,
                range: Range::closed(1.0, MAX_BUCKETS as f64),
            });
        }
        Ok(Self {
            rays,
            buckets,
            seed,
            polarisation,
            max_order: ALL_ORDERS,
        })
    }

    /// The same settings counting only the rays that leave with order p ≤ `max_order`
    /// (≤ [`ALL_ORDERS`]), as the geometric models' P: the others are traced and counted in
    /// [`RayMcResult::rays_beyond_max_order`].
    pub fn with_max_order(mut self, max_order: u32) -> Result<Self> {
        if max_order > ALL_ORDERS {
            return Err(Error::OutOfRange {
                name: "max_order",
                value: f64::from(max_order),
                range: Range::closed(0.0, f64::from(ALL_ORDERS)),
            });
        }
        self.max_order = max_order;
        Ok(self)
    }

    /// The highest order counted ([`ALL_ORDERS`] unless [`Self::with_max_order`] set it).
    pub fn max_order(&self) -> u32 {
        self.max_order
    }

    /// The number of rays.
    pub fn rays(&self) -> u64 {
        self.rays
    }

    /// The number of buckets.
    pub fn buckets(&self) -> usize {
        self.buckets
    }

    /// The seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The polarisation traced.
    pub fn polarisation(&self) -> Polarisation {
        self.polarisation
    }

    /// The same settings with another polarisation.
    pub fn with_polarisation(mut self, polarisation: Polarisation) -> Self {
        self.polarisation = polarisation;
        self
    }

    /// Traces the rays through `drop` (its n = Re m bends them, k = Im m absorbs).
    pub fn run(&self, drop: &Droplet) -> Result<RayMcResult> {
        let n = crate::scatter::geometric::RAY_INDEX.check("m_re", drop.m().re)?;
        // Absorption coefficient per unit length in units of 1/a: α a = 4πk a/λ = 2 k x.
        let alpha_a = 2.0 * drop.m().im * drop.x();
        let chunks = self.rays.div_ceil(CHUNK_RAYS);
        let nb = self.buckets;
        let partial: Vec<Chunk> = (0..chunks)
            .into_par_iter()
            .map(|c| {
                let start = c * CHUNK_RAYS;
                let count = CHUNK_RAYS.min(self.rays - start);
                trace_chunk(
                    n,
                    alpha_a,
                    self.polarisation,
                    chunk_stream(self.seed, c),
                    count,
                    (nb, self.max_order),
                )
            })
            .collect();
        let mut counts = vec![0u64; nb];
        let (mut absorbed, mut lost, mut beyond, mut cos_sum) = (0u64, 0u64, 0u64, 0.0f64);
        for ch in &partial {
            for (a, b) in counts.iter_mut().zip(&ch.counts) {
                *a += b;
            }
            absorbed += ch.absorbed;
            lost += ch.lost;
            beyond += ch.beyond;
            cos_sum += ch.cos_sum;
        }
        let edges: Vec<f64> = (0..=nb)
            .map(|j| -1.0 + 2.0 * j as f64 / nb as f64)
            .collect();
        let n_rays = self.rays as f64;
        let scattered = self.rays - absorbed - lost - beyond;
        let ns = scattered.max(1) as f64;
        let d_omega = 2.0 * PI * 2.0 / nb as f64;
        let phase_per_sr = counts.iter().map(|&c| c as f64 / (ns * d_omega)).collect();
        let stderr_per_sr = counts
            .iter()
            .map(|&c| {
                let c = c as f64;
                (c * (1.0 - c / ns)).max(0.0).sqrt() / (ns * d_omega)
            })
            .collect();
        let intensity = counts
            .iter()
            .map(|&c| c as f64 / n_rays * PI / d_omega)
            .collect();
        let intensity_stderr = counts
            .iter()
            .map(|&c| (c as f64).sqrt() / n_rays * PI / d_omega)
            .collect();
        Ok(RayMcResult {
            bucket_edges_cos: edges,
            counts,
            phase_per_sr,
            stderr_per_sr,
            intensity,
            intensity_stderr,
            rays: self.rays,
            rays_absorbed: absorbed,
            rays_lost: lost,
            rays_beyond_max_order: beyond,
            mean_cos: if scattered > 0 { cos_sum / ns } else { 0.0 },
        })
    }
}

struct Chunk {
    counts: Vec<u64>,
    absorbed: u64,
    lost: u64,
    beyond: u64,
    cos_sum: f64,
}

type V3 = [f64; 3];

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn axpy(s: f64, a: V3, b: V3) -> V3 {
    [s * a[0] + b[0], s * a[1] + b[1], s * a[2] + b[2]]
}

fn normalise(a: V3) -> V3 {
    let l = dot(a, a).sqrt();
    [a[0] / l, a[1] / l, a[2] / l]
}

/// Fresnel power reflectance from index n1 into n2 at incidence cosine c1 ≥ 0; 1 beyond
/// the critical angle.
fn reflectance(n1: f64, n2: f64, c1: f64, perp: bool) -> (f64, f64) {
    let eta = n1 / n2;
    let s2 = eta * eta * (1.0 - c1 * c1).max(0.0);
    if s2 >= 1.0 {
        return (1.0, 0.0);
    }
    let c2 = (1.0 - s2).sqrt();
    let r = if perp {
        (n1 * c1 - n2 * c2) / (n1 * c1 + n2 * c2)
    } else {
        (n2 * c1 - n1 * c2) / (n2 * c1 + n1 * c2)
    };
    (r * r, c2)
}

/// Refracts unit direction d through a surface with unit normal nrm facing the ray
/// (d · nrm = −c1 < 0), eta = n1/n2, c2 the transmitted cosine.
fn refract(d: V3, nrm: V3, eta: f64, c1: f64, c2: f64) -> V3 {
    normalise(axpy(
        eta * c1 - c2,
        nrm,
        [eta * d[0], eta * d[1], eta * d[2]],
    ))
}

fn reflect(d: V3, nrm: V3) -> V3 {
    axpy(-2.0 * dot(d, nrm), nrm, d)
}

/// Traces `count` rays of one chunk on the unit sphere.
fn trace_chunk(
    n: f64,
    alpha_a: f64,
    pol: Polarisation,
    mut rng: Pcg64Mcg,
    count: u64,
    (buckets, max_order): (usize, u32),
) -> Chunk {
    let mut out = Chunk {
        counts: vec![0; buckets],
        absorbed: 0,
        lost: 0,
        beyond: 0,
        cos_sum: 0.0,
    };
    for _ in 0..count {
        // Birth: uniform over the projected disc, then the polarisation.
        let u1: f64 = rng.random();
        let u2: f64 = rng.random();
        let perp = match pol {
            Polarisation::Perp => true,
            Polarisation::Par => false,
            Polarisation::Unpolarised => rng.random::<f64>() < 0.5,
        };
        let b = u1.sqrt();
        let (sp, cp) = (2.0 * PI * u2).sin_cos();
        // Entry point on the front hemisphere (z < 0) of the unit sphere, d = +z.
        let z = -(1.0 - b * b).max(0.0).sqrt();
        let mut pos: V3 = [b * cp, b * sp, z];
        let mut d: V3 = [0.0, 0.0, 1.0];
        // First interaction, from air: outward normal = pos, cos θᵢ = −d · pos.
        let c1 = (-dot(d, pos)).clamp(0.0, 1.0);
        let (r, c2) = reflectance(1.0, n, c1, perp);
        // The order the ray leaves with: 0 reflected outside, internal reflections + 1.
        let mut order = 0u32;
        let out_dir = if rng.random::<f64>() < r {
            Some(reflect(d, pos))
        } else {
            d = refract(d, pos, 1.0 / n, c1, c2);
            // Inside: chords until the ray refracts out, is absorbed, or is lost.
            let mut bounces = 0u32;
            loop {
                // Next hit of the unit sphere from pos (|pos| = 1): t = −2 pos · d.
                let t = -2.0 * dot(pos, d);
                if alpha_a > 0.0 && rng.random::<f64>() >= (-alpha_a * t).exp() {
                    out.absorbed += 1;
                    break None;
                }
                pos = normalise(axpy(t, d, pos));
                // Inner side: the normal facing the ray is −pos; cos = d · pos.
                let ci = dot(d, pos).clamp(0.0, 1.0);
                let inward = [-pos[0], -pos[1], -pos[2]];
                let (r, ct) = reflectance(n, 1.0, ci, perp);
                if rng.random::<f64>() < r {
                    bounces += 1;
                    if bounces > MAX_INTERNAL_BOUNCES {
                        out.lost += 1;
                        break None;
                    }
                    d = normalise(reflect(d, inward));
                } else {
                    order = bounces + 1;
                    break Some(refract(d, inward, n, ci, ct));
                }
            }
        };
        if out_dir.is_some() && order > max_order {
            out.beyond += 1;
        } else if let Some(e) = out_dir {
            let mu = e[2].clamp(-1.0, 1.0);
            out.counts[bucket_index(mu, buckets)] += 1;
            out.cos_sum += mu;
        }
    }
    out
}

impl ScatteringModel for RayMc {
    fn name(&self) -> String {
        "ray-mc".into()
    }

    /// The bucket intensities at the buckets containing each cos θ. The trait needs both
    /// polarisations, so two runs are made, ⊥ and ∥, each with `rays` rays and the same
    /// seed (the `polarisation` setting only concerns [`RayMc::run`]).
    fn intensities(&self, drop: &Droplet, theta_rad: &[f64]) -> Result<Intensities> {
        check_angles(theta_rad)?;
        let perp = self.with_polarisation(Polarisation::Perp).run(drop)?;
        let par = self.with_polarisation(Polarisation::Par).run(drop)?;
        let pick = |r: &RayMcResult| {
            theta_rad
                .iter()
                .map(|t| r.intensity[r.bucket_of(t.cos())])
                .collect::<Vec<f64>>()
        };
        Ok(Intensities {
            perp: pick(&perp),
            par: pick(&par),
        })
    }

    /// From one run of the configured polarisation: q_ext = 1 (the projected disc, no
    /// diffraction), q_abs = absorbed/N, q_sca = scattered/N = 1 − q_abs − (lost + beyond
    /// the highest order)/N, g = the mean cos θ of the scattered rays.
    fn efficiencies(&self, drop: &Droplet) -> Result<ModelEfficiencies> {
        let r = self.run(drop)?;
        let n = r.rays as f64;
        Ok(ModelEfficiencies {
            q_ext: Some(1.0),
            q_sca: Some(r.rays_scattered() as f64 / n),
            q_abs: Some(r.rays_absorbed as f64 / n),
            g: Some(r.mean_cos),
        })
    }
}
