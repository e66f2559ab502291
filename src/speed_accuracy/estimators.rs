//! Error against time for the estimators of one scene: naive against importance sampling of
//! the droplet function, and single against multiple scattering.
//!
//! The scene is a sunlit slab of rain: optical depth τ = 0.5, the 500 µm Mie table at 550 nm
//! (sun's disc, tolerance 10⁻³), no absorption worth counting (ω from the table), the sun at
//! μ₀ = 0.5 (60° from the zenith), seen from above at μ = cos 18° on the sun's side, so the
//! scattering angle is 138°: the primary bow. The quantity is the radiance leaving the top,
//! L/E⊥, and the reference is the unbiased path tracer with importance sampling at many
//! samples.
//!
//! Each estimator runs at sample counts growing by 4× with `repeats` independent seeds; a
//! point is (mean wall time, root-mean-square error over the repeats against the
//! reference, relative). Errors below about three times the reference's own standard error
//! are not resolved and are reported as they are.
//!
//! Every estimator but one works on the table with its forward diffraction peak truncated at
//! 1° ([`Optics::truncate_forward`]): light deflected by less than that counts as
//! unscattered. `path, importance, peak not truncated` keeps the peak, and shows the heavy
//! tail it gives next-event estimation (a path must find the 0.03°-wide lobe toward the sun
//! by chance); it estimates the untruncated answer, which differs from the truncated one by
//! the within-cone deflections only.
//!
//! * `path, importance`: multiple scattering, directions from the table's inverse CDF.
//! * `path, naive`: multiple scattering, directions uniform over the sphere (weight 4π p).
//! * `single, free flight`: single scattering, unbiased for what it computes; its error
//!   against the full answer is the multiple scattering it leaves out, plus noise.
//! * `single, marching`: the paper's ray marching with step 0.05 (optical depths).

use std::sync::Arc;
use std::time::Instant;

use glam::DVec3;
use serde::Serialize;

use crate::error::Result;
use crate::plot::{LineChart, PALETTE, Series};
use crate::sampling::phase_sampler::PhaseSampler;
use crate::volume::estimate::{Estimate, estimate};
use crate::volume::{
    Homogeneous, Lights, Optics, PathTracer, Phase, Ray, Scene, SingleScatter, Sun,
};

/// The forward peak inside this angle is truncated ([`Optics::truncate_forward`]) in every
/// estimator but one, which shows why.
pub const TRUNCATION_DEG: f64 = 1.0;

/// The study's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorStudy {
    /// Sample counts of each estimator.
    pub samples: Vec<u64>,
    /// Independent repeats per point.
    pub repeats: u64,
    /// Samples of the reference.
    pub reference_samples: u64,
    /// Slab optical depth.
    pub optical_depth: f64,
}

impl Default for EstimatorStudy {
    fn default() -> Self {
        Self {
            samples: vec![1_000, 4_000, 16_000, 64_000, 256_000],
            repeats: 8,
            reference_samples: 4_000_000,
            optical_depth: 0.5,
        }
    }
}

/// One point of a curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimatorPoint {
    /// The estimator.
    pub estimator: String,
    /// Samples per run.
    pub samples: u64,
    /// Mean wall time of a run, seconds.
    pub seconds: f64,
    /// RMS error over the repeats relative to the reference.
    pub relative_error: f64,
    /// Mean estimate.
    pub mean: f64,
}

/// The study's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimatorStudyResult {
    /// The reference L/E⊥ and its standard error.
    pub reference: (f64, f64),
    /// Every point.
    pub points: Vec<EstimatorPoint>,
}

/// The study's table: the 500 µm sun-disc Mie column at 550 nm.
fn rain_phase() -> Result<Arc<PhaseSampler>> {
    let t =
        crate::table::mie_water_table(500.0, &[550.0], 1e-3, crate::table::SunProfile::Uniform)?;
    Ok(Arc::new(PhaseSampler::new(&t.columns[0])?))
}

impl EstimatorStudy {
    /// Runs it; `progress` is told what is running.
    pub fn run(&self, progress: &dyn Fn(&str)) -> Result<EstimatorStudyResult> {
        progress("table");
        let table = rain_phase()?;
        let albedo = 1.0; // Water at 550 nm absorbs ~1e-9 of what 500 µm drops scatter.
        let slab = Homogeneous::slab(0.0, self.optical_depth, 1.0)?;
        let exact_peak = Optics::new(1.0, albedo, Phase::Table(table.clone()))?;
        let theta_c = TRUNCATION_DEG.to_radians();
        let importance = exact_peak.truncate_forward(theta_c)?;
        let naive = Optics::new(1.0, albedo, Phase::Uniform(table))?.truncate_forward(theta_c)?;
        let mu0: f64 = 0.5;
        let sun_dir = DVec3::new((1.0 - mu0 * mu0).sqrt(), 0.0, -mu0);
        let view = 18f64.to_radians();
        // On the sun's side (azimuth π from its travel): Θ = 180° − (60° − 18°) = 138°.
        let out = DVec3::new(-view.sin(), 0.0, view.cos());
        let lights = Lights {
            sun: Some(Sun::collimated(sun_dir, 1.0)?),
            ..Lights::default()
        };
        let ray = Ray::new(DVec3::new(0.0, 0.0, self.optical_depth + 1.0) + out, -out)?;
        let scene_i = Scene::new(&slab, [&importance], lights);
        let scene_n = Scene::new(&slab, [&naive], lights);
        let scene_x = Scene::new(&slab, [&exact_peak], lights);
        let tracer = PathTracer::default();
        type Run<'a> = Box<dyn Fn(u64, u64) -> Estimate<1> + Sync + 'a>;
        let estimators: Vec<(&str, Run)> = vec![
            (
                "path, importance",
                Box::new(|n, seed| {
                    estimate::<1, _>(n, seed, &|_| {}, |rng| tracer.radiance(&scene_i, ray, rng))
                }),
            ),
            (
                "path, naive",
                Box::new(|n, seed| {
                    estimate::<1, _>(n, seed, &|_| {}, |rng| tracer.radiance(&scene_n, ray, rng))
                }),
            ),
            (
                "path, importance, peak not truncated",
                Box::new(|n, seed| {
                    estimate::<1, _>(n, seed, &|_| {}, |rng| tracer.radiance(&scene_x, ray, rng))
                }),
            ),
            (
                "single, free flight",
                Box::new(|n, seed| {
                    estimate::<1, _>(n, seed, &|_| {}, |rng| {
                        SingleScatter::FreeFlight.radiance(&scene_i, ray, rng)
                    })
                }),
            ),
            (
                "single, marching (paper)",
                Box::new(|n, seed| {
                    let m = SingleScatter::Marching {
                        step: 0.05,
                        jitter: true,
                    };
                    estimate::<1, _>(n, seed, &|_| {}, |rng| m.radiance(&scene_i, ray, rng))
                }),
            ),
        ];
        progress("reference");
        let r = (estimators[0].1)(self.reference_samples, 1_000_000);
        let reference = (r.mean[0], r.stderr[0]);
        let mut points = Vec::new();
        for (name, f) in &estimators {
            progress(name);
            for &n in &self.samples {
                let mut se2 = 0.0;
                let mut mean = 0.0;
                let t0 = Instant::now();
                for k in 0..self.repeats {
                    let e = f(n, 1 + k);
                    se2 += (e.mean[0] - reference.0).powi(2);
                    mean += e.mean[0];
                }
                let reps = self.repeats as f64;
                points.push(EstimatorPoint {
                    estimator: name.to_string(),
                    samples: n,
                    seconds: t0.elapsed().as_secs_f64() / reps,
                    relative_error: (se2 / reps).sqrt() / reference.0,
                    mean: mean / reps,
                });
            }
        }
        Ok(EstimatorStudyResult { reference, points })
    }
}

impl EstimatorStudyResult {
    /// Relative RMS error against time, log–log (x holds log10 seconds, labelled in seconds).
    pub fn chart(&self) -> LineChart {
        let mut names: Vec<&str> = Vec::new();
        for p in &self.points {
            if !names.contains(&p.estimator.as_str()) {
                names.push(&p.estimator);
            }
        }
        let mut series = Vec::new();
        let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
        for (i, name) in names.iter().enumerate() {
            let pts: Vec<&EstimatorPoint> = self
                .points
                .iter()
                .filter(|p| p.estimator == *name)
                .collect();
            let x: Vec<f64> = pts.iter().map(|p| p.seconds.max(1e-7).log10()).collect();
            for v in &x {
                x0 = x0.min(*v);
                x1 = x1.max(*v);
            }
            let y: Vec<f64> = pts.iter().map(|p| p.relative_error).collect();
            const HUES: [usize; 5] = [1, 2, 3, 4, 6];
            let rgb = PALETTE[HUES[i % HUES.len()]];
            series.push(Series {
                label: name.to_string(),
                x: x.clone(),
                y: y.clone(),
                rgb,
                dashed: false,
                width: 2,
            });
            series.push(Series {
                label: String::new(),
                x,
                y,
                rgb,
                dashed: true,
                width: 2,
            });
        }
        let floor = 3.0 * self.reference.1 / self.reference.0;
        series.push(Series {
            label: "3σ of the reference".into(),
            x: vec![x0.floor(), x1.ceil()],
            y: vec![floor, floor],
            rgb: PALETTE[7],
            dashed: false,
            width: 1,
        });
        LineChart {
            title: "Estimators on a sunlit rain slab (τ = 0.5, 500 µm, 550 nm, Θ = 138°): error against time".into(),
            x_label: "seconds per run (2 cores)".into(),
            y_label: "relative RMS error of L/E⊥".into(),
            x_range: (x0.floor(), x1.ceil()),
            // Two decades above the largest error hold the legend clear of the data.
            y_range: (1e-3, 100.0),
            log_y: true,
            x_log10: Some("s"),
            series,
        }
    }
}
