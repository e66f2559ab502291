//! Sampling scattered directions: the inverse-CDF importance sampler over droplet tables,
//! the naive uniform-sphere sampler and Henyey–Greenstein, and the chi-square harness that
//! proves them.
//!
//! # Conventions
//!
//! Directions are unit `glam::DVec3` propagation directions; the scattering angle θ between
//! the incident direction `wi` (where the light travels) and the scattered `wo` has
//! cos θ = wi · wo (DESIGN.md; pbrt and Mitsuba flip the sign of wi). Densities are per
//! steradian of `wo`. Every sampler has `sample`, `pdf` and `eval` together: `eval` is the
//! phase function value f(wi, wo) in sr⁻¹ (∫ f dΩ = 1), `pdf` the density `sample` draws
//! with, and `sample` returns the weight f/pdf with the direction.

pub mod chi2;
pub mod guided;
pub mod inverse_cdf;
pub mod moments;
pub mod phase_sampler;
pub mod spectral;
pub mod sphere;
pub mod variance;

use glam::DVec3;

/// One sampled direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DirectionSample {
    /// The scattered direction (unit).
    pub wo: DVec3,
    /// Its density, sr⁻¹ (> 0).
    pub pdf: f64,
    /// The phase function there, sr⁻¹.
    pub value: f64,
    /// value / pdf.
    pub weight: f64,
}

/// A way to draw scattered directions around an incident one.
pub trait DirectionSampler: Sync {
    /// Draws `wo` for the incident direction `wi` (unit) from two uniform numbers in [0, 1);
    /// `None` only where the sampler has nothing to draw (a zero function).
    fn sample(&self, wi: DVec3, u: [f64; 2]) -> Option<DirectionSample>;
    /// The density of `wo` given `wi`, sr⁻¹.
    fn pdf(&self, wi: DVec3, wo: DVec3) -> f64;
    /// The phase function f(wi, wo), sr⁻¹.
    fn eval(&self, wi: DVec3, wo: DVec3) -> f64;
}
