//! The paper's estimator measured against an exact answer: the bias of each of its options
//! (the path cut, the two readings of its (1/(4π))^s weight, the light bias), one option at
//! a time with the others unbiased.
//!
//! The scene is the one with a closed form that the paper's own light can reach: a
//! semi-infinite medium of isotropic scatterers (ω = 0.99) under the paper's planar light
//! (diffuse, radiance 1/π, unit irradiance), seen at μ = 0.5. Chandrasekhar's answer is
//! L(μ) = (1 − H(μ)√(1 − ω))/π ([`SemiInfinite::diffuse_radiance`]).

use std::f64::consts::PI;

use serde::Serialize;

use super::path::{PathTracer, Weighting};
use super::reference::SemiInfinite;
use super::slab::{Illumination, Integrator, SlabSpec};
use crate::error::Result;

/// One estimator setting and what it measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BiasRow {
    /// The option varied: `reference`, `max_path`, `weighting`, `light_bias`.
    pub option: String,
    /// Its setting, in words.
    pub setting: String,
    /// The numeric setting (K, b; NaN where none).
    pub x: f64,
    /// The estimate of L/E.
    pub value: f64,
    /// Its standard error.
    pub stderr: f64,
    /// The exact answer.
    pub exact: f64,
    /// value/exact − 1.
    pub relative_bias: f64,
    /// (value − exact)/stderr.
    pub sigmas: f64,
}

/// The scene's albedo.
pub const OMEGA: f64 = 0.99;
/// The viewing cosine.
pub const VIEW_MU: f64 = 0.5;

/// The settings measured: (option, setting, x, tracer).
pub fn settings() -> Result<Vec<(String, String, f64, PathTracer)>> {
    // (Only paths reaching the light is no option here: the planar light is reached only by
    // crossing it anyway. tests/volume.rs compares it with next-event estimation on a sun
    // with a disc.)
    let mut v = vec![(
        "reference".to_string(),
        "unbiased: roulette, no weight, no bias".to_string(),
        f64::NAN,
        PathTracer::default(),
    )];
    for k in [1u32, 2, 4, 8, 16, 32, 64, 128, 256, 512] {
        v.push((
            "max_path".into(),
            format!("cut after K = {k} events"),
            f64::from(k),
            PathTracer::paper(k, Weighting::Unbiased, 0.0)?,
        ));
    }
    for (name, w) in [
        ("(1/(4π))^s, s = events", Weighting::PaperEvents),
        ("(1/(4π))^s, s = length", Weighting::PaperLength),
    ] {
        v.push((
            "weighting".into(),
            name.into(),
            f64::NAN,
            PathTracer {
                weighting: w,
                ..PathTracer::default()
            },
        ));
    }
    for b in [0.0, 0.1, 0.25, 0.5, 0.75] {
        v.push((
            "light_bias".into(),
            format!("b = {b}, uncorrected (paper)"),
            b,
            PathTracer {
                light_bias: b,
                correct_light_bias: false,
                ..PathTracer::default()
            },
        ));
        v.push((
            "light_bias_corrected".into(),
            format!("b = {b}, mixture density"),
            b,
            PathTracer {
                light_bias: b,
                correct_light_bias: true,
                ..PathTracer::default()
            },
        ));
    }
    Ok(v)
}

/// Runs every setting with `samples` camera paths each (seed `seed`); `progress` is told
/// of each setting done.
pub fn estimator_bias(
    samples: u64,
    seed: u64,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<BiasRow>> {
    let exact = SemiInfinite::new(OMEGA)?.diffuse_radiance(VIEW_MU)? / PI;
    let all = settings()?;
    let n = all.len();
    let mut rows = Vec::with_capacity(n);
    for (i, (option, setting, x, tracer)) in all.into_iter().enumerate() {
        let spec = SlabSpec {
            illumination: Illumination::Diffuse,
            integrator: Integrator::Path(tracer),
            samples,
            seed,
            albedo: OMEGA,
            optical_depth: f64::INFINITY,
            view_mu: VIEW_MU,
            ..SlabSpec::default()
        };
        let r = spec.run(&|_| {})?;
        let (value, stderr) = (r.radiance_up, r.stderr.radiance_up);
        rows.push(BiasRow {
            option,
            setting,
            x,
            value,
            stderr,
            exact,
            relative_bias: value / exact - 1.0,
            sigmas: (value - exact) / stderr,
        });
        progress(i + 1, n);
    }
    Ok(rows)
}
