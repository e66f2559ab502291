//! The two integrators behind one type, for the renderer and the slab experiment.

use rand::Rng;

use super::medium::Ray;
use super::path::PathTracer;
use super::scene::Scene;
use super::single_scatter::SingleScatter;
use crate::error::Result;

/// A volume integrator: single scattering or the path tracer, as the renderer and the slab
/// experiment run them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// Sunlight scattered once (and the background through the medium).
    Single(SingleScatter),
    /// All orders of scattering.
    Path(PathTracer),
}

impl Integrator {
    /// Checks the integrator's options.
    pub fn validate(&self) -> Result<()> {
        match self {
            Self::Single(s) => s.validate(),
            Self::Path(p) => p.validate(),
        }
    }

    /// The radiance along `ray` for each of the scene's lanes.
    #[inline]
    pub fn radiance<const N: usize, R: Rng + ?Sized>(
        &self,
        scene: &Scene<'_, N>,
        ray: Ray,
        rng: &mut R,
    ) -> [f64; N] {
        match self {
            Self::Single(s) => s.radiance(scene, ray, rng),
            Self::Path(p) => p.radiance(scene, ray, rng),
        }
    }

    /// A short description: `single (marching, step 12.5, jittered)`, `path (unbiased)`,
    /// `path (paper: K = 64, events, b = 0)`, ...
    pub fn name(&self) -> String {
        match self {
            Self::Single(SingleScatter::FreeFlight) => "single (free flight)".into(),
            Self::Single(SingleScatter::Marching { step, jitter }) => format!(
                "single (marching, step {step:.3} m{})",
                if *jitter { ", jittered" } else { "" }
            ),
            Self::Path(p) if *p == PathTracer::default() => "path (unbiased)".into(),
            Self::Path(p) => format!(
                "path (K = {}, {:?}, next event {}, roulette {}, light bias {}{}{})",
                p.max_events.map_or("∞".to_string(), |k| k.to_string()),
                p.weighting,
                p.next_event,
                p.russian_roulette,
                p.light_bias,
                if p.correct_light_bias {
                    ", corrected"
                } else {
                    ""
                },
                if p.sun_guiding > 0.0 {
                    format!(", sun guiding {}", p.sun_guiding)
                } else {
                    String::new()
                }
            ),
        }
    }
}
