//! The multiple-scattering path tracer (the paper's Figure 5), unbiased by default, with the
//! paper's estimator options each a named field.
//!
//! A path starts on a camera ray and alternates free flights ([`Medium::sample_flight`]:
//! exact sampling in homogeneous media, delta tracking in grids) and scattering events
//! (directions importance-sampled from the hero wavelength's phase function, weights for the
//! other wavelengths by the balance heuristic, see [`tracking`](super::tracking)). At every
//! event it connects to the sun (next-event estimation, transmittance exact or by ratio
//! tracking); when it escapes it collects the environment and the planar light. Russian
//! roulette ends it without bias.
//!
//! # The paper's options
//!
//! The original paper (Hegarty 2008, in DESIGN.md) made four choices, each a field here:
//!
//! * [`weighting`](PathTracer::weighting): it weights a path by (1/(4π))^s. With s the number
//!   of scattering events ([`Weighting::PaperEvents`]) this is the product of s isotropic
//!   phase values; applied on top of the importance weight f/q (which is already right, and 1
//!   for an exactly sampled phase function) it scales a path of s events by (4π)^{−s}. With s
//!   the path's length ([`Weighting::PaperLength`], in the scene's length unit: mean free
//!   paths in the slab validations) it scales by (4π)^{−ℓ}.
//! * [`max_events`](PathTracer::max_events): paths with more scattering events are dropped,
//!   instead of Russian roulette. This loses the energy of long paths.
//! * [`next_event`](PathTracer::next_event) = false: only paths that reach a light count: no
//!   connection to the sun; a path collects light only by escaping into it (the sun's disc,
//!   the environment, the planar light). Unbiased if the light can be hit (a collimated sun
//!   cannot: its contribution is then zero).
//! * [`light_bias`](PathTracer::light_bias) b: directions are drawn with probability b from a
//!   cosine lobe around the direction toward the light and with 1 − b from the phase
//!   function. The paper weights them as if drawn from the phase function
//!   ([`correct_light_bias`](PathTracer::correct_light_bias) = false, biased by design);
//!   corrected, the density is the mixture and the estimator stays unbiased.
//!
//! The default ([`PathTracer::default`]) is the unbiased estimator; [`PathTracer::paper`]
//! sets all four the paper's way.

use std::f64::consts::PI;

use glam::DVec3;
use rand::Rng;

use super::medium::Ray;
use super::scene::Scene;
use super::tracking::{Flight, LaneState, Medium};
use crate::error::{Error, Range, Result};
use crate::sampling::DirectionSampler;
use crate::sampling::sphere::Frame;

/// How a path's contribution is weighted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Weighting {
    /// f/q at every event: unbiased.
    #[default]
    Unbiased,
    /// The paper's (1/(4π))^s with s the number of scattering events, on top of f/q.
    PaperEvents,
    /// The paper's (1/(4π))^s with s the path's length in the medium, on top of f/q.
    PaperLength,
    /// The paper's (1/(4π))^s with s the number of events, read as the normalisation of a
    /// droplet function f̃ = 4π p normalised to 4π (∫ f̃ dΩ = 4π): the path carries the
    /// product of f̃/q = 4π f/q, and (1/(4π))^s turns Π f̃ into Π p, the product of the s
    /// phase values (for the uniform sampler q = 1/(4π) this is the isotropic phase
    /// product). With the pdf divided out the estimator is the unbiased one; the weight
    /// applied here is the product of the two factors, 1 up to rounding.
    PaperNormalised,
}

impl Weighting {
    /// Parses `unbiased`, `events`, `length`.
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "unbiased" => Ok(Self::Unbiased),
            "events" => Ok(Self::PaperEvents),
            "length" => Ok(Self::PaperLength),
            "normalised" => Ok(Self::PaperNormalised),
            _ => Err(Error::InvalidInput {
                name: "weighting",
                reason: format!("unknown '{s}'; valid: unbiased, events, length, normalised"),
            }),
        }
    }
}

/// The path tracer and its options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathTracer {
    /// Scattering events after which a path is dropped (`None`: no cut).
    pub max_events: Option<u32>,
    /// Russian roulette from the third event on, with survival probability min(1, throughput).
    pub russian_roulette: bool,
    /// The path weighting.
    pub weighting: Weighting,
    /// Connect every event to the sun (next-event estimation). `false`: only paths that reach
    /// a light count.
    pub next_event: bool,
    /// Probability b ∈ [0, 1) of drawing a direction toward the light instead of from the
    /// phase function (0 = off).
    pub light_bias: f64,
    /// Weight light-biased directions by the mixture density (unbiased) rather than the
    /// phase function's (the paper).
    pub correct_light_bias: bool,
}

impl Default for PathTracer {
    fn default() -> Self {
        Self {
            max_events: None,
            russian_roulette: true,
            weighting: Weighting::Unbiased,
            next_event: true,
            light_bias: 0.0,
            correct_light_bias: true,
        }
    }
}

/// Valid light biases.
pub const LIGHT_BIAS: Range = Range {
    min: 0.0,
    max: 1.0,
    min_inclusive: true,
    max_inclusive: false,
};

/// A path that has scattered this many times ends (reached only by non-absorbing media with
/// no escape; say so if it matters).
pub const SAFETY_MAX_EVENTS: u32 = 1 << 20;

/// The first event at which Russian roulette may end a path.
const ROULETTE_FROM: u32 = 3;

impl PathTracer {
    /// The paper's estimator: paths cut after `max_events`, no Russian roulette, the given
    /// weighting, only paths reaching a light counted, and an uncorrected light bias.
    pub fn paper(max_events: u32, weighting: Weighting, light_bias: f64) -> Result<Self> {
        let p = Self {
            max_events: Some(max_events),
            russian_roulette: false,
            weighting,
            next_event: false,
            light_bias,
            correct_light_bias: false,
        };
        p.validate()?;
        Ok(p)
    }

    /// Checks the options: K ≥ 1, b ∈ [0, 1).
    pub fn validate(&self) -> Result<()> {
        if self.max_events == Some(0) {
            return Err(Error::OutOfRange {
                name: "max_events",
                value: 0.0,
                range: Range::closed(1.0, f64::from(u32::MAX)),
            });
        }
        LIGHT_BIAS.check("light_bias", self.light_bias)?;
        Ok(())
    }

    /// The radiance arriving along `ray` (reversed: the estimate of the light travelling
    /// toward the ray origin along −direction), one value per lane.
    pub fn radiance<const N: usize, R: Rng + ?Sized>(
        &self,
        scene: &Scene<'_, N>,
        ray: Ray,
        rng: &mut R,
    ) -> [f64; N] {
        let medium = &scene.medium;
        let lights = &scene.lights;
        let mut state = LaneState::<N>::default();
        let mut total = [0.0; N];
        let mut ray = ray;
        let mut events: u32 = 0;
        let mut length = 0.0;
        let bias_target = if self.light_bias > 0.0 {
            lights.bias_target()
        } else {
            None
        };
        loop {
            let entry = medium
                .density()
                .interval(&ray, f64::INFINITY)
                .map_or(0.0, |(t0, _)| t0);
            match medium.sample_flight(&ray, rng, &mut state) {
                Flight::Escape { t_exit } => {
                    if let Some(x) = scene.exit_point(&ray, t_exit) {
                        length += (t_exit - entry).max(0.0);
                        let include_sun = events == 0 || !self.next_event;
                        let le = lights.escape_radiance(x, ray.direction, include_sun);
                        if le > 0.0 {
                            let w = self.paper_factor(events, length);
                            add(&mut total, state.estimate([le; N]), w);
                        }
                    }
                    return total;
                }
                Flight::Scatter { t, x } => {
                    length += t - entry;
                    events += 1;
                    if self.max_events.is_some_and(|k| events > k) || events > SAFETY_MAX_EVENTS {
                        return total;
                    }
                    let wi = ray.direction;
                    if self.next_event
                        && let Some(sun) = &lights.sun
                    {
                        let (d, e) = sun.sample_toward([rng.random(), rng.random()]);
                        let shadow = Ray {
                            origin: x,
                            direction: d,
                        };
                        let tr = medium.transmittance(&shadow, f64::INFINITY, rng);
                        let g: [f64; N] =
                            std::array::from_fn(|j| medium.optics(j).phase.eval(wi, d) * tr[j] * e);
                        add(
                            &mut total,
                            state.estimate(g),
                            self.paper_factor(events, length),
                        );
                    }
                    if self.russian_roulette && events >= ROULETTE_FROM {
                        let q = state.max_throughput().min(1.0);
                        if q.is_nan() || q <= 0.0 || rng.random::<f64>() >= q {
                            return total;
                        }
                        state.survive(q);
                    }
                    let Some(wo) = self.scatter(medium, wi, bias_target, rng, &mut state) else {
                        return total;
                    };
                    ray = Ray {
                        origin: x,
                        direction: wo,
                    };
                }
            }
        }
    }

    /// The paper's weight for a path of `events` scattering events and `length` so far.
    #[inline]
    fn paper_factor(&self, events: u32, length: f64) -> f64 {
        match self.weighting {
            Weighting::Unbiased => 1.0,
            Weighting::PaperEvents => (4.0 * PI).powi(-(events as i32)),
            Weighting::PaperLength => (4.0 * PI).powf(-length),
            Weighting::PaperNormalised => {
                let normalised_to_4pi = (4.0 * PI).powi(events as i32);
                normalised_to_4pi * (4.0 * PI).powi(-(events as i32))
            }
        }
    }

    /// Draws the scattered direction at a real collision and updates the lane state; `None`
    /// ends the path (a zero weight).
    fn scatter<const N: usize, R: Rng + ?Sized>(
        &self,
        medium: &Medium<'_, N>,
        wi: DVec3,
        bias_target: Option<DVec3>,
        rng: &mut R,
        state: &mut LaneState<N>,
    ) -> Option<DVec3> {
        let b = if bias_target.is_some() {
            self.light_bias
        } else {
            0.0
        };
        let u = [rng.random::<f64>(), rng.random::<f64>()];
        let hero = &medium.optics(0).phase;
        let (wo, from_phase) = if b > 0.0 && rng.random::<f64>() < b {
            (cosine_lobe(bias_target?, u), None)
        } else {
            let s = hero.sample(wi, u)?;
            (s.wo, Some(s))
        };
        let lobe_pdf = |wo: DVec3| bias_target.map_or(0.0, |t| wo.dot(t).max(0.0) / PI);
        let q_of = |j: usize| -> f64 {
            let q_phase = match (j, from_phase) {
                (0, Some(s)) => s.pdf,
                _ => medium.optics(j).phase.pdf(wi, wo),
            };
            if b > 0.0 && self.correct_light_bias {
                (1.0 - b) * q_phase + b * lobe_pdf(wo)
            } else {
                q_phase
            }
        };
        let q: [f64; N] = std::array::from_fn(q_of);
        let qh = q[0];
        if qh.is_nan() || qh <= 0.0 {
            return None;
        }
        let f: [f64; N] = std::array::from_fn(|j| match (j, from_phase) {
            (0, Some(s)) => s.value / qh,
            _ => medium.optics(j).phase.eval(wi, wo) / qh,
        });
        state.scale(f, q.map(|v| v / qh));
        Some(wo)
    }
}

#[inline]
fn add<const N: usize>(total: &mut [f64; N], v: [f64; N], w: f64) {
    for j in 0..N {
        total[j] += v[j] * w;
    }
}

/// A cosine-weighted direction around the unit `axis` (density max(0, ω · axis)/π).
fn cosine_lobe(axis: DVec3, u: [f64; 2]) -> DVec3 {
    let frame = Frame::from_unit(axis);
    let r2 = u[0].clamp(0.0, 1.0);
    frame.direction(r2.sqrt(), (1.0 - r2).sqrt(), 2.0 * PI * u[1])
}
