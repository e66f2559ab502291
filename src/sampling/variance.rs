//! The variance study: how much importance sampling of a droplet table buys over naive
//! uniform-sphere sampling, per test function, in variance, time and efficiency
//! 1/(variance × time).
//!
//! Test functions h(θ) of the scattering angle: `bow-cone` (1 within 2° of the table's primary
//! bow, its peak in 130°–145°), `forward-cone` (1 for θ < 1°), `smooth`
//! (0.3 + μ² − 0.5 μ³ + 0.2 μ⁵, μ = cos θ). Monochromatic rows estimate ∫ f h dΩ at the
//! table's middle wavelength; the spectral rows (`hero`, `hero-mis`) estimate the
//! luminance-weighted ∫ ȳ(λ) ∫ f_λ h dΩ dλ over 380–780 nm, with f_λ interpolated linearly in λ
//! between the table's columns (a mixture, sampled exactly: column a with probability 1 − t,
//! b with t) and directions drawn at the hero. References are quadratures of the table's own
//! interpolant.

use std::time::Instant;

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use super::moments::Moments;
use super::phase_sampler::PhaseSampler;
use super::spectral::{
    HERO_WAVELENGTHS, HeroSet, VisibleWavelengths, balance_weights, hero_weights,
};
use super::sphere::UniformSphere;
use super::{DirectionSample, DirectionSampler};
use crate::error::{Error, Result};
use crate::spectrum::cie::y_bar;
use crate::table::{DropletTable, TableColumn};

/// One row of the study.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct VarianceRow {
    /// `bow-cone`, `forward-cone` or `smooth`.
    pub function: String,
    /// `naive`, `importance`, `hero` or `hero-mis`.
    pub sampler: String,
    /// The Monte Carlo estimate.
    pub estimate: f64,
    /// The quadrature reference.
    pub reference: f64,
    /// The variance of one sample's contribution.
    pub variance_per_sample: f64,
    /// The standard error of the estimate, √(variance/n).
    pub stderr: f64,
    /// MCNP's relative variance of the variance ([`Moments::vov`](super::moments::Moments::vov)).
    pub vov: f64,
    /// Wall time per sample, ns (one thread).
    pub ns_per_sample: f64,
    /// 1/(variance × time per sample in s).
    pub efficiency: f64,
}

#[derive(Clone, Copy)]
enum TestFn {
    Bow(f64),
    Forward,
    Smooth,
}

impl TestFn {
    fn name(self) -> &'static str {
        match self {
            TestFn::Bow(_) => "bow-cone",
            TestFn::Forward => "forward-cone",
            TestFn::Smooth => "smooth",
        }
    }

    fn h(self, theta: f64) -> f64 {
        match self {
            TestFn::Bow(b) => f64::from(u8::from((theta - b).abs() <= 2f64.to_radians())),
            TestFn::Forward => f64::from(u8::from(theta < 1f64.to_radians())),
            TestFn::Smooth => {
                let m = theta.cos();
                0.3 + m * m - 0.5 * m.powi(3) + 0.2 * m.powi(5)
            }
        }
    }
}

/// ∫ p h dΩ of a column's interpolant (composite Simpson, 200 000 intervals in θ, plus the
/// exact cone edges as breakpoints for the cones).
fn reference(col: &TableColumn, f: TestFn) -> f64 {
    let n = 200_000;
    let mut cuts = vec![0.0, std::f64::consts::PI];
    match f {
        TestFn::Bow(b) => cuts.extend([b - 2f64.to_radians(), b + 2f64.to_radians()]),
        TestFn::Forward => cuts.push(1f64.to_radians()),
        TestFn::Smooth => {}
    }
    cuts.sort_by(f64::total_cmp);
    let mut total = 0.0;
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let m = (n as f64 * (b - a) / std::f64::consts::PI).ceil().max(2.0) as usize * 2;
        let hstep = (b - a) / m as f64;
        let g = |t: f64| {
            col.phase(t)
                * f.h(t.min(b - 1e-15).max(a + 1e-15))
                * 2.0
                * std::f64::consts::PI
                * t.sin()
        };
        let mut s = g(a) + g(b);
        for k in 1..m {
            s += g(a + k as f64 * hstep) * if k % 2 == 1 { 4.0 } else { 2.0 };
        }
        total += s * hstep / 3.0;
    }
    total
}

fn stats(samples: &[f64]) -> (f64, f64, f64) {
    let n = samples.len() as f64;
    let mean = samples.iter().sum::<f64>() / n;
    let var = samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    let mut m = Moments::<1>::empty();
    for &x in samples {
        m.push([x]);
    }
    (mean, var, m.vov()[0])
}

fn row(
    function: TestFn,
    sampler: &str,
    values: &[f64],
    reference: f64,
    seconds: f64,
) -> VarianceRow {
    let (estimate, variance, vov) = stats(values);
    let ns = seconds / values.len() as f64 * 1e9;
    VarianceRow {
        function: function.name().into(),
        sampler: sampler.into(),
        estimate,
        reference,
        variance_per_sample: variance,
        stderr: (variance / values.len() as f64).sqrt(),
        vov,
        ns_per_sample: ns,
        efficiency: 1.0 / (variance * ns * 1e-9),
    }
}

/// A direction sampler's one-sample estimates of ∫ f h dΩ.
fn mono<S: DirectionSampler + ?Sized>(s: &S, f: TestFn, n: usize, seed: u64) -> (Vec<f64>, f64) {
    let wi = DVec3::Z;
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let mut out = Vec::with_capacity(n);
    let t0 = Instant::now();
    for _ in 0..n {
        let v = match s.sample(wi, [rng.random::<f64>(), rng.random::<f64>()]) {
            Some(DirectionSample { wo, weight, .. }) => {
                weight * f.h(wi.dot(wo).clamp(-1.0, 1.0).acos())
            }
            None => 0.0,
        };
        out.push(v);
    }
    (out, t0.elapsed().as_secs_f64())
}

/// What both the study and the error curves need of a table: a sampler per column, the
/// middle column for the monochromatic rows, the test functions (the bow cone centred on the
/// peak of that column's p in 130°–145°), and the naive sampler of that column.
struct Setup {
    samplers: Vec<PhaseSampler>,
    mid: usize,
    functions: [TestFn; 3],
    naive: UniformSphere<TableColumn>,
}

impl Setup {
    /// The samplers and test functions for `table`, after checking that `samples` is at
    /// least `min_samples`.
    fn new(table: &DropletTable, samples: usize, min_samples: usize) -> Result<Self> {
        if samples < min_samples {
            return Err(Error::InvalidInput {
                name: "samples",
                reason: format!("need at least {min_samples}, got {samples}"),
            });
        }
        let samplers = PhaseSampler::for_table(table)?;
        let mid = table.columns.len() / 2;
        let col = &table.columns[mid];
        let bow = (0..=15_000)
            .map(|k| (130.0 + k as f64 * 1e-3).to_radians())
            .max_by(|a, b| col.phase(*a).total_cmp(&col.phase(*b)))
            .unwrap_or(138f64.to_radians());
        Ok(Self {
            samplers,
            mid,
            functions: [TestFn::Bow(bow), TestFn::Forward, TestFn::Smooth],
            naive: UniformSphere::new(col.clone()),
        })
    }
}

/// The study on a table with samplers per column, `samples` per row.
pub fn variance_study(table: &DropletTable, samples: usize, seed: u64) -> Result<Vec<VarianceRow>> {
    let Setup {
        samplers,
        mid,
        functions,
        naive,
    } = Setup::new(table, samples, 2)?;
    let col = &table.columns[mid];
    let visible = VisibleWavelengths::new()?;
    let wl = table.wavelengths_nm();
    let mut rows = Vec::new();
    for (fi, &f) in functions.iter().enumerate() {
        let r = reference(col, f);
        let (v, t) = mono(&naive, f, samples, seed + 10 * fi as u64);
        rows.push(row(f, "naive", &v, r, t));
        let (v, t) = mono(&samplers[mid], f, samples, seed + 10 * fi as u64 + 1);
        rows.push(row(f, "importance", &v, r, t));
        if wl.len() >= 2 {
            let refs: Vec<f64> = table.columns.iter().map(|c| reference(c, f)).collect();
            let spectral_ref = spectral_reference(&wl, &refs)?;
            for (mis, name) in [(false, "hero"), (true, "hero-mis")] {
                let (v, t) = hero(
                    &visible,
                    &samplers,
                    &wl,
                    f,
                    samples,
                    seed + 10 * fi as u64 + 2,
                    mis,
                )?;
                rows.push(row(f, name, &v, spectral_ref, t));
            }
        }
    }
    Ok(rows)
}

/// (function, sampler, points (N, |error|, standard error)) of [`running_errors`].
pub type ErrorCurve = (String, String, Vec<(usize, f64, f64)>);

/// |running mean − reference| after N = 10, 100, …, `samples` samples, for each
/// (function, sampler) of the monochromatic rows: the error-against-samples curves of the
/// variance figure, with the standard error √(var/N) of the full run beside each point.
pub fn running_errors(table: &DropletTable, samples: usize, seed: u64) -> Result<Vec<ErrorCurve>> {
    let Setup {
        samplers,
        mid,
        functions,
        naive,
    } = Setup::new(table, samples, 10)?;
    let col = &table.columns[mid];
    let mut out = Vec::new();
    for (fi, f) in functions.into_iter().enumerate() {
        let r = reference(col, f);
        for (name, values) in [
            ("naive", mono(&naive, f, samples, seed + 10 * fi as u64).0),
            (
                "importance",
                mono(&samplers[mid], f, samples, seed + 10 * fi as u64 + 1).0,
            ),
        ] {
            let (_, var, _) = stats(&values);
            let mut curve = Vec::new();
            let mut sum = 0.0;
            let mut next = 10;
            for (k, v) in values.iter().enumerate() {
                sum += v;
                if k + 1 == next {
                    curve.push((
                        next,
                        (sum / next as f64 - r).abs(),
                        (var / next as f64).sqrt(),
                    ));
                    next *= 10;
                }
            }
            out.push((f.name().to_string(), name.to_string(), curve));
        }
    }
    Ok(out)
}

/// The column pair and weight of λ: p_λ = (1 − t) p_a + t p_b (clamped at the ends).
fn bracket(wl: &[f64], l: f64) -> (usize, usize, f64) {
    let k = wl.partition_point(|&w| w <= l).clamp(1, wl.len() - 1);
    let t = ((l - wl[k - 1]) / (wl[k] - wl[k - 1])).clamp(0.0, 1.0);
    (k - 1, k, t)
}

/// ∫ ȳ(λ) H(λ) dλ over 380–780 nm with H linear between the columns (0.1 nm trapezoid).
fn spectral_reference(wl: &[f64], h: &[f64]) -> Result<f64> {
    let n = 4000;
    let mut total = 0.0;
    for k in 0..=n {
        let l = 380.0 + 400.0 * k as f64 / n as f64;
        let (a, b, t) = bracket(wl, l);
        let w = if k == 0 || k == n { 0.5 } else { 1.0 };
        total += w * y_bar(l)? * ((1.0 - t) * h[a] + t * h[b]);
    }
    Ok(total * 400.0 / n as f64)
}

/// The mixture density and value of p_λ at the angle between wi and wo.
fn mixture(samplers: &[PhaseSampler], wl: &[f64], l: f64, wi: DVec3, wo: DVec3) -> (f64, f64) {
    let (a, b, t) = bracket(wl, l);
    let q = (1.0 - t) * samplers[a].pdf(wi, wo) + t * samplers[b].pdf(wi, wo);
    let f = (1.0 - t) * samplers[a].eval(wi, wo) + t * samplers[b].eval(wi, wo);
    (q, f)
}

fn hero(
    visible: &VisibleWavelengths,
    samplers: &[PhaseSampler],
    wl: &[f64],
    f: TestFn,
    n: usize,
    seed: u64,
    mis: bool,
) -> Result<(Vec<f64>, f64)> {
    let wi = DVec3::Z;
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let mut out = Vec::with_capacity(n);
    let t0 = Instant::now();
    for _ in 0..n {
        let set = HeroSet::sample(visible, rng.random::<f64>());
        // Direction from the hero's mixture: pick its column, then sample it.
        let (a, b, t) = bracket(wl, set.wavelength_nm[0]);
        let which = if rng.random::<f64>() < 1.0 - t { a } else { b };
        let Some(s) = samplers[which].sample(wi, [rng.random::<f64>(), rng.random::<f64>()]) else {
            out.push(0.0);
            continue;
        };
        let mut fv = [0.0; HERO_WAVELENGTHS];
        let mut qv = [0.0; HERO_WAVELENGTHS];
        for i in 0..HERO_WAVELENGTHS {
            (qv[i], fv[i]) = mixture(samplers, wl, set.wavelength_nm[i], wi, s.wo);
        }
        let weights = if mis {
            balance_weights(fv, qv)?.0
        } else {
            hero_weights(fv, qv[0])?
        };
        let h = f.h(wi.dot(s.wo).clamp(-1.0, 1.0).acos());
        let mut x = 0.0;
        for ((&l, &p), w) in set.wavelength_nm.iter().zip(&set.pdf).zip(weights) {
            x += y_bar(l)? * w * h / p / HERO_WAVELENGTHS as f64;
        }
        out.push(x);
    }
    Ok((out, t0.elapsed().as_secs_f64()))
}
