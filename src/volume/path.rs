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

use super::light::Sun;
use super::medium::Ray;
use super::optics::Phase;
use super::scene::Scene;
use super::tracking::{Flight, LaneState, Medium};
use crate::error::{Error, Range, Result};
use crate::sampling::DirectionSampler;
use crate::sampling::guided::PeakLobe;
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
    /// Sun-guided sampling ε ∈ [0, 1): at each scattering the next direction is drawn with
    /// probability ε from the phase function's forward peak re-centred on the sun (plus the
    /// sun's disc), else from the phase function, and weighted by the mixture density; 0 is
    /// off. Without a sun in the scene it does nothing. See [`SunGuide`].
    pub sun_guiding: f64,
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
            sun_guiding: 0.0,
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

/// Valid sun-guiding probabilities ε.
pub const SUN_GUIDING: Range = Range {
    min: 0.0,
    max: 1.0,
    min_inclusive: true,
    max_inclusive: false,
};

/// The half-angle θ_c of the forward cone sun-guided sampling draws from, radians (1°): the
/// cone truncation removes in the slab comparisons. It holds a rain drop's diffraction peak
/// and the sun's disc (0.27°); beyond it a 500 µm table falls to a few sr⁻¹, where phase
/// sampling at the previous event suffices. Not tuned (other cones not measured).
pub const SUN_GUIDE_CONE_RAD: f64 = 1.0 * PI / 180.0;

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
            sun_guiding: 0.0,
        };
        p.validate()?;
        Ok(p)
    }

    /// Checks the options: K ≥ 1, b ∈ [0, 1), ε ∈ [0, 1).
    pub fn validate(&self) -> Result<()> {
        if self.max_events == Some(0) {
            return Err(Error::OutOfRange {
                name: "max_events",
                value: 0.0,
                range: Range::closed(1.0, f64::from(u32::MAX)),
            });
        }
        LIGHT_BIAS.check("light_bias", self.light_bias)?;
        SUN_GUIDING.check("sun_guiding", self.sun_guiding)?;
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
        let guide = if self.sun_guiding > 0.0 {
            lights.sun.as_ref().map(|sun| SunGuide::new(sun, medium))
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
                        let q = match &guide {
                            // A path heading into the sun's peak has a future worth
                            // ~β p(wi, sun) per event, not β: survive by that.
                            Some(g) => (state.max_throughput() * g.future(medium, wi)).min(1.0),
                            None => state.max_throughput().min(1.0),
                        };
                        if q.is_nan() || q <= 0.0 || rng.random::<f64>() >= q {
                            return total;
                        }
                        state.survive(q);
                    }
                    let Some(wo) =
                        self.scatter(medium, wi, bias_target, guide.as_ref(), rng, &mut state)
                    else {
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
        guide: Option<&SunGuide<'_, N>>,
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
        let eps = self.sun_guiding;
        let (wo, from_phase) = if b > 0.0 && rng.random::<f64>() < b {
            (cosine_lobe(bias_target?, u), None)
        } else if let Some(g) = guide
            && rng.random::<f64>() < eps
        {
            (g.sample(u)?, None)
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
            let q_phase = match guide {
                Some(g) => (1.0 - eps) * q_phase + eps * g.pdf(j, wo),
                None => q_phase,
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

/// The guided density of sun-guided sampling for each lane (lane j's had it been the hero):
/// the lane's forward peak within [`SUN_GUIDE_CONE_RAD`] re-centred on the direction toward
/// the sun (a table's; the whole phase function for Henyey–Greenstein and isotropic), mixed
/// half and half with the sun's disc, uniform, when the sun has one.
///
/// With next-event estimation on, guiding changes only how the indirect path's directions are
/// drawn; the sun is still counted once, by NEE at each event (an escaping path collects no
/// sun). Without NEE the disc component makes a path escape into the sun's disc, which is then
/// how the sun is collected: one estimate either way, so nothing is counted twice.
pub struct SunGuide<'a, const N: usize> {
    lobes: [PeakLobe<'a>; N],
    disc: Option<&'a Sun>,
}

impl<'a, const N: usize> SunGuide<'a, N> {
    /// The guide toward `sun` for the lanes of `medium`.
    pub fn new(sun: &'a Sun, medium: &Medium<'a, N>) -> Self {
        let axis = -sun.direction();
        let lobes = std::array::from_fn(|j| {
            let phase = &medium.optics(j).phase;
            match phase {
                Phase::Table(t) | Phase::Uniform(t) => PeakLobe::cone(axis, t, SUN_GUIDE_CONE_RAD)
                    .unwrap_or_else(|| PeakLobe::whole(axis, phase)),
                _ => PeakLobe::whole(axis, phase),
            }
        });
        Self {
            lobes,
            disc: (!sun.is_delta()).then_some(sun),
        }
    }

    /// The factor by which Russian roulette raises the survival of a path travelling along
    /// `wi`: max(1, 4π p_hero(wi, toward the sun)), the next event's sun connection relative
    /// to an isotropic one. Without it a guided path (small β, its weight spent on reaching
    /// the peak) is killed just before the events that collect the peak.
    #[inline]
    pub fn future(&self, medium: &Medium<'_, N>, wi: DVec3) -> f64 {
        (4.0 * PI * medium.optics(0).phase.eval(wi, self.lobes[0].axis())).max(1.0)
    }

    /// A direction drawn from the hero's (lane 0's) guided density.
    #[inline]
    pub fn sample(&self, u: [f64; 2]) -> Option<DVec3> {
        match self.disc {
            Some(sun) if u[0] >= 0.5 => Some(sun.sample_toward([2.0 * u[0] - 1.0, u[1]]).0),
            Some(_) => self.lobes[0].sample([2.0 * u[0], u[1]]),
            None => self.lobes[0].sample(u),
        }
    }

    /// Lane j's guided density at `wo`, sr⁻¹.
    #[inline]
    pub fn pdf(&self, j: usize, wo: DVec3) -> f64 {
        let lobe = self.lobes[j].pdf(wo);
        match self.disc {
            Some(sun) => {
                let disc = if sun.in_disc(wo) {
                    1.0 / sun.solid_angle()
                } else {
                    0.0
                };
                0.5 * (lobe + disc)
            }
            None => lobe,
        }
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
