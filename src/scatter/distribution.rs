//! Drop-size distributions and size-averaged scattering.
//!
//! A real cloud or shower holds drops of many radii. [`SizeDistribution`] describes the
//! number of drops per unit radius, N(r), [`SizeDistribution::quadrature`] turns it into
//! radii rᵢ with number fractions wᵢ (Σ wᵢ = 1), and [`size_average`] runs any
//! [`ScatteringModel`] at those radii and returns the mean per drop (formula sheet §7):
//!
//! * ⟨dσ/dΩ⟩ = Σ wᵢ aᵢ² Iᵢ(θ) per polarisation, in µm² sr⁻¹ (Iᵢ is the model's |S|²/x²);
//! * ⟨C⟩ = Σ wᵢ π aᵢ² Qᵢ for extinction, scattering and absorption, in µm²;
//! * the phase function p(θ) = ⟨dσ/dΩ⟩_unpolarised / ⟨C_sca⟩ in sr⁻¹. This is the mixture of
//!   the drops' phase functions weighted by N(r) C_sca(r), the weighting of §7;
//! * Q = ⟨C⟩ / (π⟨a²⟩), relative to the mean geometric cross-section, and
//!   g = Σ wᵢ C_sca,ᵢ gᵢ / Σ wᵢ C_sca,ᵢ.
//!
//! [`size_average_converged`] doubles the number of radii until the phase function stops
//! changing.
//!
//! ```
//! use droplet::scatter::distribution::{SizeDistribution, size_average};
//! use droplet::scatter::model::MieModel;
//! use num_complex::Complex64;
//!
//! let dist = SizeDistribution::parse("lognormal:0.1", 20.0)?; // median 20 µm, σ_r/⟨r⟩ = 10 %
//! let theta: Vec<f64> = [130.0f64, 138.0, 145.0].iter().map(|d| d.to_radians()).collect();
//! let avg = size_average(&MieModel, &dist, 550.0, Complex64::new(1.334, 0.0), &theta, 64)?;
//! assert_eq!(avg.radii, 64);
//! assert!((avg.q_ext.unwrap() - 2.0).abs() < 0.1);
//! # Ok::<(), droplet::Error>(())
//! ```
//!
//! # The distributions
//!
//! | variant | N(r) ∝ | parameters | CLI form |
//! | --- | --- | --- | --- |
//! | [`Mono`](SizeDistribution::Mono) | δ(r − a) | radius | `mono` |
//! | [`Normal`](SizeDistribution::Normal) | exp(−(r − r̄)²/2σ²), r > 0 | r̄, s = σ/r̄ | `normal:SPREAD` |
//! | [`LogNormal`](SizeDistribution::LogNormal) | exp(−ln²(r/r_g)/2σ_ln²)/r | r_g (median), s = σ_r/⟨r⟩ | `lognormal:SPREAD` |
//! | [`Gamma`](SizeDistribution::Gamma) | D^μ e^{−ΛD}, D = 2r in mm | μ, Λ (mm⁻¹) | `gamma:MU,LAMBDA` |
//! | [`MarshallPalmer`](SizeDistribution::MarshallPalmer) | e^{−ΛD}, Λ = 4.1 R^{−0.21} mm⁻¹ | R (mm h⁻¹) | `marshall-palmer:RATE` |
//!
//! * **Normal** is the Gaussian restricted to r > 0 and renormalised. r̄ and σ are the
//!   parameters of the untruncated Gaussian, so the true mean is
//!   r̄ + σ φ(1/s)/Φ(1/s), larger than r̄ by less than 10⁻⁶ r̄ for s ≤ 0.2; the moments
//!   reported are those of the truncated density.
//! * **LogNormal** is parameterised by its median r_g = e^{⟨ln r⟩} (the centre of its
//!   symmetric shape in ln r) and by the same relative spread as Normal, the coefficient of
//!   variation s = σ_r/⟨r⟩, so `normal:0.1` and `lognormal:0.1` are equally wide. Then
//!   σ_ln² = ln(1 + s²) and ⟨r⟩ = r_g √(1 + s²).
//! * **Gamma** is N(D) = N₀ D^μ e^{−ΛD} with the diameter D in mm (§7); its moments are
//!   M_k = N₀ Γ(k + μ + 1)/Λ^{k+μ+1}. Only the shape matters here (N₀ cancels in the mean
//!   per drop). μ > −1 so that the number of drops is finite.
//! * **MarshallPalmer** is the μ = 0 gamma with N₀ = 8000 m⁻³ mm⁻¹ and Λ = 4.1 R^{−0.21}
//!   mm⁻¹ (§7); [`SizeDistribution::number_concentration_per_m3`] gives N₀/Λ.
//!
//! # Quadrature
//!
//! The functions averaged over r are oscillatory: at fixed θ, Mie's ripple (interference of
//! the reflected and rainbow rays) has a dominant period Δx ≈ 1.25 (at 140°, x ≈ 1000, with
//! faster components), and the supernumerary fringes move across θ as r^{−2/3}. A rule
//! that clusters its nodes at the centre (Gauss–Hermite, whose central spacing falls only
//! as n^{−1/2}) needs ~k² nodes to resolve k periods across the distribution, where
//! uniform spacing needs a few k. So every
//! distribution uses **composite Gauss–Legendre**: the covered interval, in a variable in
//! which the density is smooth, is cut into equal panels of [`PANEL_POINTS`] nodes (fewer
//! than that: one panel of n nodes), and each node is weighted by the panel weight times the
//! density and the Jacobian, then normalised so Σ wᵢ = 1. Node spacing is uniform in that
//! variable; for smooth integrands the error falls as h^{16}, and an oscillation is
//! resolved once there are ~3 nodes per period. The variable and interval:
//!
//! * Normal: r on [max(r̄ − 4σ, r_min), min(r̄ + 4σ, r_max)]. Beyond ±4σ lies 6.3×10⁻⁵,
//!   reported as the truncated fraction.
//! * LogNormal: ln r on [ln r_g − 4σ_ln, ln r_g + 4σ_ln + 2σ_ln²], clipped to
//!   [r_min, r_max] (the density is a Gaussian in ln r; the upper end also leaves 3.2×10⁻⁵
//!   of the area-weighted distribution, a lognormal with median r_g e^{2σ_ln²}).
//!
//!   ±4σ rather than a wider interval because the integrands oscillate in r (at a fixed
//!   angle |S|² has periods Δx ≈ 9 and ≈ 0.8 in the size parameter): the nodes are better
//!   spent where the weight is. Measured on a 50 µm, 10 % table with the sun's disc: the change
//!   from doubling 64 to 128 radii fell from 1.2 % (±7σ) to 0.7 % (±4σ).
//! * Gamma and Marshall–Palmer: D on [D_min, D_hi] with D_min = 2 r_min and
//!   D_hi = min([`RAIN_MAX_DIAMETER_MM`], D*), where D* leaves an area-weighted (D^{μ+2})
//!   tail of 10⁻¹², in the graded variable t = (D/D_hi)^{1/q}. The number integrand is then
//!   t^{q(μ+1)−1} e^{−ΛD}: q is the smallest of 1…4 that makes q(μ+1) an integer (so it is
//!   analytic: q = 1 for Marshall–Palmer and integer μ, q = 2 for μ = −½), else
//!   ⌈5/(μ+1)⌉ ≥ 2 (four continuous derivatives). Without it the D^μ factor at D = 0
//!   (singular for μ < 0, non-smooth for non-integer μ) would cost the number moments their
//!   accuracy: 5×10⁻⁴ at 256 radii for μ = 0.3, against 3×10⁻¹⁴ graded.
//! * Mono: one node, weight 1, for any requested count.
//!
//! No affordable rule resolves the ripple of large drops: at 500 µm and 10 % spread the
//! quadrature's ±4σ span some 4000 in x, hundreds of ripple periods even after the sun's
//! disc has removed the fast ones. The ripple that survives the disc (strongest at
//! 35–60°, where the reflected and refracted rays leave in nearly the same direction) is
//! then sampled, not integrated, and its error falls slowly, at best as the square root of
//! the number of independent nodes. [`SizeDistribution::equal_area`] places that many nodes
//! where the weight is — one at the middle of each of n equal shares of the cross-section
//! N a² — where the Gauss nodes across ±4σ count as about n/2.3. [`size_average_with_rule`]
//! with [`RadiusRule::EqualArea`] uses them for the intensities and the Gauss rule for every
//! efficiency; Mie tables use it. `droplet radii` measures the two rules against each
//! other (the README's "Tables" section gives the numbers).
//!
//! r_min = [`MIN_RADIUS_UM`] (0.01 µm: a drop smaller than that is not a drop and has
//! x < 0.2 in the visible) and r_max = the largest radius a [`Droplet`] accepts
//! ([`RADIUS_UM`]); for rain the cap is D = 8 mm (larger
//! drops break up, and are far from spherical well before). The number and area (N a²)
//! fractions outside the covered interval are computed in closed form and reported
//! ([`RadiusQuadrature::truncated_number_fraction`],
//! [`RadiusQuadrature::truncated_area_fraction`]); a distribution with more than half of
//! its drops or of its cross-section outside is an error (it yields no drops that can be
//! averaged). Whether every radius is inside a model's domain (x ≤ 10⁵ for Mie) is for the
//! model to check: [`size_average`] passes its error on.
//!
//! # Determinism
//!
//! The radii are computed in parallel (rayon) in chunks of consecutive radii, each summed
//! in order, and the chunks' sums are added in order. The chunk length, at least
//! [`CHUNK_RADII`] and large enough for at most [`MAX_CHUNKS`] chunks, depends on the number
//! of radii only, so the result is bit-identical for any number of threads.

use num_complex::Complex64;
use rayon::prelude::*;
use statrs::function::gamma::ln_gamma;

use crate::error::{Error, Range, Result};

pub use super::convergence::{Converged, Convergence, phase_change, size_average_converged};
use crate::quadrature::gauss_legendre::composite_gauss_legendre;
use crate::scatter::model::{Droplet, RADIUS_UM, ScatteringModel, check_angles};
use crate::special::{
    gamma_p, gamma_q, gamma_upper_quantile, std_normal_cdf, std_normal_pdf, std_normal_sf,
};

/// The smallest radius any quadrature uses, in µm.
pub const MIN_RADIUS_UM: f64 = 0.01;
/// The largest rain-drop diameter, in mm, where gamma and Marshall–Palmer are truncated.
pub const RAIN_MAX_DIAMETER_MM: f64 = 8.0;
/// Marshall–Palmer's intercept N₀, in m⁻³ mm⁻¹.
pub const MARSHALL_PALMER_N0_PER_M3_MM: f64 = 8000.0;
/// Valid relative spreads (σ_r/r̄ for Normal, σ_r/⟨r⟩ for LogNormal).
pub const REL_SPREAD: Range = Range::open_closed(0.0, 1.0);
/// Valid gamma shapes μ (μ > −1 for a finite number of drops).
pub const GAMMA_MU: Range = Range::open_closed(-1.0, 30.0);
/// Valid gamma slopes Λ in mm⁻¹.
pub const GAMMA_LAMBDA_PER_MM: Range = Range::open_closed(0.0, 1e4);
/// Valid rain rates in mm h⁻¹ (0 is no rain: no drops).
pub const RAIN_RATE_MM_H: Range = Range::open_closed(0.0, 1000.0);
/// The most radii a quadrature accepts.
pub const MAX_RADII: usize = 1 << 20;
/// Nodes per Gauss–Legendre panel.
pub const PANEL_POINTS: usize = 8;
/// The fewest radii per parallel work item.
pub const CHUNK_RADII: usize = 8;
/// The most parallel work items (each holds a partial sum per angle).
pub const MAX_CHUNKS: usize = 256;

/// Half-width of the Normal and LogNormal intervals, in standard deviations (see the module
/// documentation for why 4).
const GAUSS_HALF_WIDTH: f64 = 4.0;
/// The area-weighted tail the gamma interval leaves beyond D*.
const GAMMA_AREA_TAIL: f64 = 1e-12;
/// The valid CLI forms, for messages.
const FORMS: &str = "mono, normal:SPREAD, lognormal:SPREAD, gamma:MU,LAMBDA_PER_MM, \
                     marshall-palmer:RATE_MM_H (SPREAD relative, e.g. 0.1)";

/// A distribution of drop radii: the shape of the number density N(r).
///
/// See the [module documentation](self) for the definitions and the quadrature.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
#[non_exhaustive]
pub enum SizeDistribution {
    /// Every drop has the same radius.
    Mono {
        /// The radius in µm.
        radius_um: f64,
    },
    /// A Gaussian in r, truncated at r > 0 and renormalised.
    Normal {
        /// The mean r̄ of the untruncated Gaussian, in µm.
        mean_radius_um: f64,
        /// s = σ_r/r̄, in (0, 1].
        rel_spread: f64,
    },
    /// A Gaussian in ln r.
    LogNormal {
        /// The median r_g = e^{⟨ln r⟩}, in µm.
        median_radius_um: f64,
        /// The coefficient of variation s = σ_r/⟨r⟩, in (0, 1]; σ_ln² = ln(1 + s²).
        rel_spread: f64,
    },
    /// N(D) = N₀ D^μ e^{−ΛD}, D the diameter in mm.
    Gamma {
        /// The shape μ, in (−1, 30].
        mu: f64,
        /// The slope Λ in mm⁻¹.
        lambda_per_mm: f64,
    },
    /// Marshall–Palmer (1948): N(D) = N₀ e^{−ΛD}, N₀ = 8000 m⁻³ mm⁻¹, Λ = 4.1 R^{−0.21} mm⁻¹.
    MarshallPalmer {
        /// The rain rate R in mm h⁻¹.
        rain_rate_mm_h: f64,
    },
}

/// The shape of a distribution in the variables of its closed forms.
enum Shape {
    Mono(f64),
    /// Gaussian in r: mean, σ (µm).
    Normal(f64, f64),
    /// Gaussian in ln r: ln r_g, σ_ln.
    LogNormal(f64, f64),
    /// Gamma in D (mm): μ, Λ (mm⁻¹).
    Gamma(f64, f64),
}

impl SizeDistribution {
    /// Parses a CLI form: `mono`, `normal:SPREAD`, `lognormal:SPREAD`, `gamma:MU,LAMBDA`
    /// (Λ in mm⁻¹) or `marshall-palmer:RATE` (mm h⁻¹). SPREAD is relative (0.1 = 10 %).
    ///
    /// `radius_um` is the radius for `mono`, the mean r̄ for `normal` and the median r_g for
    /// `lognormal`; `gamma` and `marshall-palmer` set their own sizes and ignore it (it is
    /// then not checked). Case and surrounding spaces are ignored. The result is validated.
    pub fn parse(spec: &str, radius_um: f64) -> Result<Self> {
        let given = spec.trim();
        let lower = given.to_ascii_lowercase();
        let (kind, args) = match lower.split_once(':') {
            Some((k, a)) => (k.trim(), Some(a.trim())),
            None => (lower.as_str(), None),
        };
        let malformed = |why: &str| Error::InvalidInput {
            name: "size_distribution",
            reason: format!("`{given}`: {why}; valid forms: {FORMS}"),
        };
        let number = |s: &str, what: &str| -> Result<f64> {
            s.trim()
                .parse::<f64>()
                .map_err(|_| malformed(&format!("{what} `{}` is not a number", s.trim())))
        };
        let one = |what: &str| -> Result<f64> {
            match args {
                Some(a) if !a.is_empty() && !a.contains(',') => number(a, what),
                _ => Err(malformed(&format!("{kind} takes one number, {what}"))),
            }
        };
        let dist = match kind {
            "mono" => match args {
                None => Self::Mono { radius_um },
                Some(_) => return Err(malformed("mono takes no parameters")),
            },
            "normal" => Self::Normal {
                mean_radius_um: radius_um,
                rel_spread: one("the relative spread SPREAD")?,
            },
            "lognormal" => Self::LogNormal {
                median_radius_um: radius_um,
                rel_spread: one("the relative spread SPREAD")?,
            },
            "gamma" => {
                let parts: Vec<&str> = args.unwrap_or("").split(',').collect();
                if parts.len() != 2 {
                    return Err(malformed("gamma takes two numbers, MU,LAMBDA_PER_MM"));
                }
                Self::Gamma {
                    mu: number(parts[0], "MU")?,
                    lambda_per_mm: number(parts[1], "LAMBDA_PER_MM")?,
                }
            }
            "marshall-palmer" => Self::MarshallPalmer {
                rain_rate_mm_h: one("the rain rate RATE_MM_H")?,
            },
            _ => return Err(malformed("unknown size distribution")),
        };
        dist.check()?;
        Ok(dist)
    }

    /// The canonical CLI form (`normal:0.1`, `gamma:2,3.5`, ...): [`parse`](Self::parse) of
    /// it with the same radius gives the distribution back. The radius of `mono`, `normal`
    /// and `lognormal` is not part of it.
    pub fn name(&self) -> String {
        match *self {
            Self::Mono { .. } => "mono".into(),
            Self::Normal { rel_spread, .. } => format!("normal:{rel_spread}"),
            Self::LogNormal { rel_spread, .. } => format!("lognormal:{rel_spread}"),
            Self::Gamma { mu, lambda_per_mm } => format!("gamma:{mu},{lambda_per_mm}"),
            Self::MarshallPalmer { rain_rate_mm_h } => format!("marshall-palmer:{rain_rate_mm_h}"),
        }
    }

    /// Checks every parameter against its range.
    pub fn check(&self) -> Result<()> {
        match *self {
            Self::Mono { radius_um } => {
                RADIUS_UM.check("radius_um", radius_um)?;
            }
            Self::Normal {
                mean_radius_um,
                rel_spread,
            } => {
                RADIUS_UM.check("mean_radius_um", mean_radius_um)?;
                REL_SPREAD.check("rel_spread", rel_spread)?;
            }
            Self::LogNormal {
                median_radius_um,
                rel_spread,
            } => {
                RADIUS_UM.check("median_radius_um", median_radius_um)?;
                REL_SPREAD.check("rel_spread", rel_spread)?;
            }
            Self::Gamma { mu, lambda_per_mm } => {
                GAMMA_MU.check("mu", mu)?;
                GAMMA_LAMBDA_PER_MM.check("lambda_per_mm", lambda_per_mm)?;
            }
            Self::MarshallPalmer { rain_rate_mm_h } => {
                RAIN_RATE_MM_H.check("rain_rate_mm_h", rain_rate_mm_h)?;
            }
        }
        Ok(())
    }

    /// Marshall–Palmer's slope Λ = 4.1 R^{−0.21} in mm⁻¹ for a rain rate in mm h⁻¹.
    pub fn marshall_palmer_lambda_per_mm(rain_rate_mm_h: f64) -> Result<f64> {
        RAIN_RATE_MM_H.check("rain_rate_mm_h", rain_rate_mm_h)?;
        Ok(4.1 * rain_rate_mm_h.powf(-0.21))
    }

    fn shape(&self) -> Result<Shape> {
        self.check()?;
        Ok(match *self {
            Self::Mono { radius_um } => Shape::Mono(radius_um),
            Self::Normal {
                mean_radius_um,
                rel_spread,
            } => Shape::Normal(mean_radius_um, rel_spread * mean_radius_um),
            Self::LogNormal {
                median_radius_um,
                rel_spread,
            } => Shape::LogNormal(median_radius_um.ln(), ln_sigma(rel_spread)),
            Self::Gamma { mu, lambda_per_mm } => Shape::Gamma(mu, lambda_per_mm),
            Self::MarshallPalmer { rain_rate_mm_h } => {
                Shape::Gamma(0.0, Self::marshall_palmer_lambda_per_mm(rain_rate_mm_h)?)
            }
        })
    }

    /// The normalised number density in r, in µm⁻¹ (∫ N dr = 1 over r > 0), of the
    /// distribution as defined (Normal truncated at r > 0; gamma untruncated). 0 for r ≤ 0.
    /// Mono has no density (a Dirac delta): an error.
    pub fn density_per_um(&self, radius_um: f64) -> Result<f64> {
        if radius_um.is_nan() {
            return Err(Error::InvalidInput {
                name: "radius_um",
                reason: "NaN is not a radius".into(),
            });
        }
        let shape = self.shape()?;
        if radius_um <= 0.0 || radius_um.is_infinite() {
            return Ok(0.0);
        }
        Ok(match shape {
            Shape::Mono(_) => {
                return Err(Error::InvalidInput {
                    name: "size_distribution",
                    reason: "mono is a Dirac delta and has no density".into(),
                });
            }
            Shape::Normal(mean, sigma) => {
                gauss(radius_um, mean, sigma) / sigma / std_normal_cdf(mean / sigma)
            }
            Shape::LogNormal(ln_med, s_ln) => {
                gauss(radius_um.ln(), ln_med, s_ln) / s_ln / radius_um
            }
            Shape::Gamma(mu, lambda) => {
                // pdf in D (mm⁻¹) = Λ^{μ+1} D^μ e^{−ΛD}/Γ(μ+1); dD/dr = 2/1000 mm per µm.
                let d = 2e-3 * radius_um;
                let ln_pdf =
                    (mu + 1.0) * lambda.ln() + mu * d.ln() - lambda * d - ln_gamma(mu + 1.0);
                ln_pdf.exp() * 2e-3
            }
        })
    }

    /// The raw moment ⟨r^k⟩ of the normalised number density, in µm^k, in closed form, of
    /// the distribution as defined (Normal truncated at r > 0; gamma and Marshall–Palmer
    /// untruncated, ⟨D^k⟩ = Γ(k + μ + 1)/(Γ(μ + 1) Λ^k)). The quadrature's own moments are
    /// [`RadiusQuadrature::moment_um`].
    pub fn moment_um(&self, k: u32) -> Result<f64> {
        let kf = f64::from(k);
        Ok(match self.shape()? {
            Shape::Mono(a) => a.powi(k as i32),
            Shape::Normal(mean, sigma) => {
                // Truncated at 0: m₁ = r̄ + σ φ(1/s)/Φ(1/s), m_k = r̄ m_{k−1} + (k−1) σ² m_{k−2}.
                let z0 = mean / sigma;
                let mut prev = 1.0;
                let mut cur = mean + sigma * std_normal_pdf(z0) / std_normal_cdf(z0);
                if k == 0 {
                    return Ok(1.0);
                }
                for j in 2..=k {
                    let next = mean * cur + f64::from(j - 1) * sigma * sigma * prev;
                    prev = cur;
                    cur = next;
                }
                cur
            }
            Shape::LogNormal(ln_med, s_ln) => (kf * ln_med + 0.5 * kf * kf * s_ln * s_ln).exp(),
            Shape::Gamma(mu, lambda) => {
                let ln_dk = ln_gamma(kf + mu + 1.0) - ln_gamma(mu + 1.0) - kf * lambda.ln();
                (ln_dk + kf * 500f64.ln()).exp()
            }
        })
    }

    /// The mean radius ⟨r⟩ in µm.
    pub fn mean_radius_um(&self) -> Result<f64> {
        self.moment_um(1)
    }

    /// The effective radius ⟨r³⟩/⟨r²⟩ in µm: the mean radius of the area-weighted
    /// (N a²) distribution, which is what scattering by large drops sees.
    pub fn effective_radius_um(&self) -> Result<f64> {
        Ok(self.moment_um(3)? / self.moment_um(2)?)
    }

    /// The number of drops per m³ where the distribution fixes it (Marshall–Palmer:
    /// N₀/Λ); `None` for the shapes without a concentration.
    pub fn number_concentration_per_m3(&self) -> Result<Option<f64>> {
        Ok(match *self {
            Self::MarshallPalmer { rain_rate_mm_h } => Some(
                MARSHALL_PALMER_N0_PER_M3_MM / Self::marshall_palmer_lambda_per_mm(rain_rate_mm_h)?,
            ),
            _ => {
                self.check()?;
                None
            }
        })
    }

    /// The radius quadrature with `radii` nodes (Mono: always one). See the
    /// [module documentation](self) for the rule per distribution.
    pub fn quadrature(&self, radii: usize) -> Result<RadiusQuadrature> {
        if !(1..=MAX_RADII).contains(&radii) {
            return Err(Error::InvalidInput {
                name: "radii",
                reason: format!("the number of radii must be in [1, {MAX_RADII}], got {radii}"),
            });
        }
        let r_max = RADIUS_UM.max;
        // Each rule gives its nodes with the log of their unnormalised weights.
        let raw = |radius_um: Vec<f64>, log_w: Vec<f64>, range_um, (number, area): (f64, f64)| {
            RadiusQuadrature {
                radius_um,
                weight: log_w,
                range_um,
                truncated_number_fraction: number,
                truncated_area_fraction: area,
            }
        };
        let mut quad = match self.shape()? {
            Shape::Mono(a) => {
                return Ok(RadiusQuadrature {
                    radius_um: vec![a],
                    weight: vec![1.0],
                    range_um: (a, a),
                    truncated_number_fraction: 0.0,
                    truncated_area_fraction: 0.0,
                });
            }
            Shape::Normal(mean, sigma) => {
                let lo = (mean - GAUSS_HALF_WIDTH * sigma).max(MIN_RADIUS_UM);
                let hi = (mean + GAUSS_HALF_WIDTH * sigma).min(r_max);
                self.check_nonempty(lo, hi)?;
                let (x, w) = composite_gauss_legendre(lo, hi, radii, PANEL_POINTS)?;
                let lw = x
                    .iter()
                    .zip(&w)
                    .map(|(r, w)| w.ln() - 0.5 * ((r - mean) / sigma).powi(2))
                    .collect();
                raw(x, lw, (lo, hi), normal_outside(mean, sigma, lo, hi))
            }
            Shape::LogNormal(ln_med, s_ln) => {
                let lo = (ln_med - GAUSS_HALF_WIDTH * s_ln).max(MIN_RADIUS_UM.ln());
                // Up to 4σ_ln beyond the area-weighted median r_g e^{2σ_ln²} too.
                let hi = (ln_med + GAUSS_HALF_WIDTH * s_ln + 2.0 * s_ln * s_ln).min(r_max.ln());
                self.check_nonempty(lo.exp(), hi.exp())?;
                let (t, w) = composite_gauss_legendre(lo, hi, radii, PANEL_POINTS)?;
                let lw = t
                    .iter()
                    .zip(&w)
                    .map(|(t, w)| w.ln() - 0.5 * ((t - ln_med) / s_ln).powi(2))
                    .collect();
                let r = t.iter().map(|t| t.exp()).collect();
                let z = |t: f64| (t - ln_med) / s_ln;
                // r² N(r) is a lognormal with its median moved by 2σ_ln² in ln r.
                let number = std_normal_cdf(z(lo)) + std_normal_sf(z(hi));
                let area = std_normal_cdf(z(lo) - 2.0 * s_ln) + std_normal_sf(z(hi) - 2.0 * s_ln);
                raw(r, lw, (lo.exp(), hi.exp()), (number, area))
            }
            Shape::Gamma(mu, lambda) => {
                let d_lo = 2e-3 * MIN_RADIUS_UM;
                let d_hi = RAIN_MAX_DIAMETER_MM
                    .min(gamma_upper_quantile(mu + 3.0, GAMMA_AREA_TAIL) / lambda);
                self.check_nonempty(500.0 * d_lo, 500.0 * d_hi)?;
                // D = D_hi t^q: N(D) dD ∝ t^{q(μ+1)−1} e^{−ΛD} dt.
                let q = gamma_grading(mu);
                let t_lo = (d_lo / d_hi).powf(1.0 / q);
                let (t, w) = composite_gauss_legendre(t_lo, 1.0, radii, PANEL_POINTS)?;
                let d: Vec<f64> = t.iter().map(|t| d_hi * t.powf(q)).collect();
                let power = q * (mu + 1.0) - 1.0;
                let lw = t
                    .iter()
                    .zip(&w)
                    .zip(&d)
                    .map(|((t, w), d)| w.ln() + power * t.ln() - lambda * d)
                    .collect();
                let (a, a2) = (mu + 1.0, mu + 3.0);
                let number = gamma_p(a, lambda * d_lo) + gamma_q(a, lambda * d_hi);
                let area = gamma_p(a2, lambda * d_lo) + gamma_q(a2, lambda * d_hi);
                let r = d.iter().map(|d| 500.0 * d).collect();
                raw(r, lw, (500.0 * d_lo, 500.0 * d_hi), (number, area))
            }
        };
        let (number_out, area_out) = (quad.truncated_number_fraction, quad.truncated_area_fraction);
        if !(number_out <= 0.5 && area_out <= 0.5) {
            return Err(self.no_drops(&format!(
                "{:.3} % of its drops and {:.3} % of its cross-section (N a²) lie outside the \
                 radii [{MIN_RADIUS_UM}, {}] µm that can be averaged",
                100.0 * number_out,
                100.0 * area_out,
                self.radius_cap_um()
            )));
        }
        let top = quad
            .weight
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        quad.weight.iter_mut().for_each(|l| *l = (*l - top).exp());
        let total: f64 = quad.weight.iter().sum();
        if !(total > 0.0 && total.is_finite()) {
            return Err(self.no_drops("its density vanishes at every node"));
        }
        quad.weight.iter_mut().for_each(|w| *w /= total);
        quad.truncated_number_fraction = number_out.clamp(0.0, 1.0);
        quad.truncated_area_fraction = area_out.clamp(0.0, 1.0);
        Ok(quad)
    }

    /// `radii` radii that split the cross-section N(r) a² of the covered interval (the same as
    /// [`quadrature`](Self::quadrature)'s) into equal shares, each at the middle of its share
    /// by area, with number fractions ∝ 1/a² so that every node carries 1/`radii` of the
    /// area weight (Mono: the one radius).
    ///
    /// This is stratified sampling of the area-weighted distribution, for integrands that
    /// oscillate in r faster than any affordable rule resolves (a drop's |S|² at a fixed
    /// angle, see the [module documentation](self)): their error is then the ripple's
    /// amplitude over the square root of the number of effectively independent nodes, which
    /// is `radii` here and about `radii`/2.3 for the Gauss rule's nodes across ±4σ (whose
    /// outer nodes carry little weight). For smooth integrands it converges only as the
    /// midpoint rule does, O(radii⁻²), where the Gauss rule is exact to rounding; and its
    /// number moments are estimates, so cross-sections per drop come from the Gauss rule
    /// ([`size_average_with_rule`]). The shares come from the area-weighted cumulative
    /// distribution, integrated by the trapezoid rule on 2¹⁴ points in ln r and inverted
    /// exactly between them (the radii agree with the closed-form quantiles to 4×10⁻⁷ for gamma
    /// and 6×10⁻⁸ for a lognormal of 100 % spread, tests/distribution.rs).
    pub fn equal_area(&self, radii: usize) -> Result<RadiusQuadrature> {
        let gauss = self.quadrature(radii)?;
        if matches!(self.shape()?, Shape::Mono(_)) {
            return Ok(gauss);
        }
        const CDF_POINTS: usize = 1 << 14;
        let (lo, hi) = (gauss.range_um.0.ln(), gauss.range_um.1.ln());
        let step = (hi - lo) / (CDF_POINTS - 1) as f64;
        let t: Vec<f64> = (0..CDF_POINTS).map(|k| lo + step * k as f64).collect();
        // N(r) r² per unit ln r is N(r) r³.
        let f = t
            .iter()
            .map(|&t| Ok(self.density_per_um(t.exp())? * (3.0 * t).exp()))
            .collect::<Result<Vec<f64>>>()?;
        let mut cdf = Vec::with_capacity(CDF_POINTS);
        cdf.push(0.0);
        for k in 1..CDF_POINTS {
            cdf.push(cdf[k - 1] + 0.5 * step * (f[k - 1] + f[k]));
        }
        let total = cdf[CDF_POINTS - 1];
        if !(total > 0.0 && total.is_finite()) {
            return Err(self.no_drops("its cross-section vanishes on the covered radii"));
        }
        let radius_um: Vec<f64> = (0..radii)
            .map(|i| {
                let u = total * (i as f64 + 0.5) / radii as f64;
                let k = cdf.partition_point(|&c| c <= u).clamp(1, CDF_POINTS - 1);
                // The trapezoid CDF is quadratic in the step: C = C₀ + f₀hs + (f₁ − f₀)hs²/2;
                // its root s ∈ [0, 1] in the cancellation-free form.
                let (d, b, a) = (
                    u - cdf[k - 1],
                    f[k - 1] * step,
                    0.5 * (f[k] - f[k - 1]) * step,
                );
                let root = (b * b + 4.0 * a * d).max(0.0).sqrt();
                let s = if b + root > 0.0 {
                    2.0 * d / (b + root)
                } else {
                    0.5
                };
                (t[k - 1] + s.clamp(0.0, 1.0) * step).exp()
            })
            .collect();
        let inv: Vec<f64> = radius_um.iter().map(|r| 1.0 / (r * r)).collect();
        let sum: f64 = inv.iter().sum();
        Ok(RadiusQuadrature {
            weight: inv.iter().map(|v| v / sum).collect(),
            radius_um,
            ..gauss
        })
    }

    /// The upper radius cap in µm.
    fn radius_cap_um(&self) -> f64 {
        match self {
            Self::Gamma { .. } | Self::MarshallPalmer { .. } => 500.0 * RAIN_MAX_DIAMETER_MM,
            _ => RADIUS_UM.max,
        }
    }

    fn check_nonempty(&self, lo_um: f64, hi_um: f64) -> Result<()> {
        if lo_um < hi_um {
            Ok(())
        } else {
            Err(self.no_drops(&format!(
                "it has no drops in the radii [{MIN_RADIUS_UM}, {}] µm that can be averaged",
                self.radius_cap_um()
            )))
        }
    }

    /// The "yields no drops" error, naming the parameter that sets the size.
    fn no_drops(&self, why: &str) -> Error {
        let (name, value) = match *self {
            Self::Mono { radius_um } => ("radius_um", format!("{radius_um} µm")),
            Self::Normal { mean_radius_um, .. } => {
                ("mean_radius_um", format!("{mean_radius_um} µm"))
            }
            Self::LogNormal {
                median_radius_um, ..
            } => ("median_radius_um", format!("{median_radius_um} µm")),
            Self::Gamma { lambda_per_mm, .. } => ("lambda_per_mm", format!("{lambda_per_mm} mm⁻¹")),
            Self::MarshallPalmer { rain_rate_mm_h } => {
                ("rain_rate_mm_h", format!("{rain_rate_mm_h} mm h⁻¹"))
            }
        };
        Error::InvalidInput {
            name,
            reason: format!("{} with {name} = {value}: {why}", self.name()),
        }
    }
}

impl std::fmt::Display for SizeDistribution {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

/// σ_ln = √ln(1 + s²) of a lognormal with coefficient of variation s.
fn ln_sigma(rel_spread: f64) -> f64 {
    (rel_spread * rel_spread).ln_1p().sqrt()
}

/// Radii and number fractions from [`SizeDistribution::quadrature`].
#[derive(Debug, Clone, PartialEq)]
pub struct RadiusQuadrature {
    radius_um: Vec<f64>,
    weight: Vec<f64>,
    range_um: (f64, f64),
    truncated_number_fraction: f64,
    truncated_area_fraction: f64,
}

impl RadiusQuadrature {
    /// The number of radii.
    pub fn len(&self) -> usize {
        self.radius_um.len()
    }

    /// Always false: a quadrature has at least one radius.
    pub fn is_empty(&self) -> bool {
        self.radius_um.is_empty()
    }

    /// The radii in µm, ascending.
    pub fn radii_um(&self) -> &[f64] {
        &self.radius_um
    }

    /// The number fractions, summing to 1.
    pub fn weights(&self) -> &[f64] {
        &self.weight
    }

    /// The covered interval of radii in µm (Mono: the radius twice).
    pub fn range_um(&self) -> (f64, f64) {
        self.range_um
    }

    /// The fraction of the drops (by number) outside the covered interval.
    pub fn truncated_number_fraction(&self) -> f64 {
        self.truncated_number_fraction
    }

    /// The fraction of the geometric cross-section (N a²) outside the covered interval.
    pub fn truncated_area_fraction(&self) -> f64 {
        self.truncated_area_fraction
    }

    /// Σ wᵢ rᵢ^k in µm^k: the k-th moment of the covered, renormalised distribution.
    pub fn moment_um(&self, k: i32) -> f64 {
        self.radius_um
            .iter()
            .zip(&self.weight)
            .map(|(r, w)| w * r.powi(k))
            .sum()
    }
}

/// The number-weighted mean scattering of one drop of a distribution at one wavelength,
/// from [`size_average`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct SizeAveraged {
    /// The distribution averaged over.
    pub distribution: SizeDistribution,
    /// The model's name.
    pub model: String,
    /// The vacuum wavelength in nm.
    pub wavelength_nm: f64,
    /// The number of radii used.
    pub radii: usize,
    /// ⟨dσ/dΩ⟩ perpendicular = Σ wᵢ aᵢ² |S₁|²/x², µm² sr⁻¹, one per angle.
    pub perp_um2_per_sr: Vec<f64>,
    /// ⟨dσ/dΩ⟩ parallel = Σ wᵢ aᵢ² |S₂|²/x², µm² sr⁻¹.
    pub par_um2_per_sr: Vec<f64>,
    /// The mean geometric cross-section π⟨a²⟩ in µm².
    pub geometric_um2: f64,
    /// ⟨C_ext⟩ per drop in µm², where the model gives Q_ext at every radius.
    pub c_ext_um2: Option<f64>,
    /// ⟨C_sca⟩ per drop in µm².
    pub c_sca_um2: Option<f64>,
    /// ⟨C_abs⟩ per drop in µm².
    pub c_abs_um2: Option<f64>,
    /// ⟨C_ext⟩/(π⟨a²⟩).
    pub q_ext: Option<f64>,
    /// ⟨C_sca⟩/(π⟨a²⟩).
    pub q_sca: Option<f64>,
    /// ⟨C_abs⟩/(π⟨a²⟩).
    pub q_abs: Option<f64>,
    /// The asymmetry parameter weighted by C_sca: Σ wᵢ C_sca,ᵢ gᵢ / Σ wᵢ C_sca,ᵢ.
    pub g: Option<f64>,
    /// p(θ) = ⟨dσ/dΩ⟩_unpolarised/⟨C_sca⟩ in sr⁻¹ (∫ p dΩ = 1 over the sphere), where the
    /// model gives Q_sca.
    pub phase_per_sr: Option<Vec<f64>>,
    /// The number fraction of the distribution outside the radii used.
    pub truncated_number_fraction: f64,
    /// The area (N a²) fraction outside the radii used.
    pub truncated_area_fraction: f64,
}

impl SizeAveraged {
    /// The unpolarised ⟨dσ/dΩ⟩ = (perp + par)/2 in µm² sr⁻¹.
    pub fn unpolarised_um2_per_sr(&self) -> Vec<f64> {
        self.perp_um2_per_sr
            .iter()
            .zip(&self.par_um2_per_sr)
            .map(|(a, b)| (a + b) / 2.0)
            .collect()
    }
}

/// Sums over a run of radii: Σ w a² I per angle and polarisation, Σ w a², Σ w a² Q, and
/// Σ w a² Q_sca g. `None` once any radius lacks the quantity.
struct Partial {
    perp: Vec<f64>,
    par: Vec<f64>,
    a2: f64,
    ext: Option<f64>,
    sca: Option<f64>,
    abs: Option<f64>,
    sca_g: Option<f64>,
}

impl Partial {
    fn new(angles: usize) -> Self {
        Self {
            perp: vec![0.0; angles],
            par: vec![0.0; angles],
            a2: 0.0,
            ext: Some(0.0),
            sca: Some(0.0),
            abs: Some(0.0),
            sca_g: Some(0.0),
        }
    }

    fn add(&mut self, other: &Partial) {
        for (s, o) in self.perp.iter_mut().zip(&other.perp) {
            *s += o;
        }
        for (s, o) in self.par.iter_mut().zip(&other.par) {
            *s += o;
        }
        self.a2 += other.a2;
        let join = |s: Option<f64>, o: Option<f64>| Some(s? + o?);
        self.ext = join(self.ext, other.ext);
        self.sca = join(self.sca, other.sca);
        self.abs = join(self.abs, other.abs);
        self.sca_g = join(self.sca_g, other.sca_g);
    }
}

/// How [`size_average_with_rule`] places its radii.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RadiusRule {
    /// Composite Gauss–Legendre ([`SizeDistribution::quadrature`]) for everything: exact to
    /// rounding for integrands smooth in r (efficiencies, one Debye order, small drops).
    Gauss,
    /// The intensities at the equal-area radii ([`SizeDistribution::equal_area`]), for
    /// intensities that oscillate in r faster than the radii resolve (large drops), scaled
    /// to the ⟨C_sca⟩ of the Gauss rule, which also gives every efficiency, cross-section
    /// and g.
    EqualArea,
}

/// The number-weighted mean scattering per drop of `dist` at one wavelength, by `model`
/// at `radii` radii of [`SizeDistribution::quadrature`] (Mono: one): [`size_average_with_rule`]
/// with [`RadiusRule::Gauss`]. See the [module documentation](self) for what is averaged
/// and how.
///
/// `m` is the relative index at `wavelength_nm` (the same for every radius); `theta_rad`
/// are scattering angles in [0, π]. A radius outside the model's domain (Mie: x ≤ 10⁵) is
/// the model's error, passed on (the first such radius in ascending order, for any number of
/// threads).
pub fn size_average(
    model: &dyn ScatteringModel,
    dist: &SizeDistribution,
    wavelength_nm: f64,
    m: Complex64,
    theta_rad: &[f64],
    radii: usize,
) -> Result<SizeAveraged> {
    size_average_with_rule(
        model,
        dist,
        wavelength_nm,
        m,
        theta_rad,
        radii,
        RadiusRule::Gauss,
    )
}

/// Σ over the radii of `quad` of w a² times each quantity (the intensities only when
/// `theta_rad` is given), in parallel chunks summed in order.
fn accumulate(
    model: &dyn ScatteringModel,
    quad: &RadiusQuadrature,
    wavelength_nm: f64,
    m: Complex64,
    theta_rad: Option<&[f64]>,
) -> Result<Partial> {
    let n_angles = theta_rad.map_or(0, <[f64]>::len);
    // The chunking depends on the count only, never on the threads.
    let chunk = CHUNK_RADII.max(quad.len().div_ceil(MAX_CHUNKS));
    let chunks: Vec<Result<Partial>> = (0..quad.len().div_ceil(chunk))
        .into_par_iter()
        .map(|c| {
            let mut part = Partial::new(n_angles);
            let end = ((c + 1) * chunk).min(quad.len());
            for i in c * chunk..end {
                let a = quad.radius_um[i];
                let wa2 = quad.weight[i] * a * a;
                let drop = Droplet::new(a, wavelength_nm, m)?;
                if let Some(theta_rad) = theta_rad {
                    let int = model.intensities(&drop, theta_rad)?;
                    if int.perp.len() != n_angles || int.par.len() != n_angles {
                        return Err(Error::InvalidInput {
                            name: "model",
                            reason: format!(
                                "{} returned {} and {} intensities for {n_angles} angles",
                                model.name(),
                                int.perp.len(),
                                int.par.len()
                            ),
                        });
                    }
                    for j in 0..n_angles {
                        part.perp[j] += wa2 * int.perp[j];
                        part.par[j] += wa2 * int.par[j];
                    }
                }
                let q = model.efficiencies(&drop)?;
                part.a2 += wa2;
                let add = |s: Option<f64>, v: Option<f64>| Some(s? + wa2 * v?);
                part.ext = add(part.ext, q.q_ext);
                part.sca = add(part.sca, q.q_sca);
                part.abs = add(part.abs, q.q_abs);
                part.sca_g = add(part.sca_g, q.q_sca.zip(q.g).map(|(s, g)| s * g));
            }
            Ok(part)
        })
        .collect();
    let mut total = Partial::new(n_angles);
    for part in chunks {
        total.add(&part?);
    }
    Ok(total)
}

/// [`size_average`] with the radii placed by `rule`. With [`RadiusRule::EqualArea`] the
/// angular shape comes from the equal-area radii and its magnitude, every efficiency and
/// g from the Gauss radii (both `radii` of them), so ⟨dσ/dΩ⟩ integrates to the Gauss rule's
/// ⟨C_sca⟩ and p to 1.
pub fn size_average_with_rule(
    model: &dyn ScatteringModel,
    dist: &SizeDistribution,
    wavelength_nm: f64,
    m: Complex64,
    theta_rad: &[f64],
    radii: usize,
    rule: RadiusRule,
) -> Result<SizeAveraged> {
    check_angles(theta_rad)?;
    let quad = dist.quadrature(radii)?;
    // Validate the wavelength and index once, before any work.
    Droplet::new(quad.radius_um[0], wavelength_nm, m)?;
    let total = match rule {
        RadiusRule::Gauss => accumulate(model, &quad, wavelength_nm, m, Some(theta_rad))?,
        RadiusRule::EqualArea => {
            let strata = dist.equal_area(radii)?;
            let shape = accumulate(model, &strata, wavelength_nm, m, Some(theta_rad))?;
            let mut total = accumulate(model, &quad, wavelength_nm, m, None)?;
            // Scale the shape to the Gauss rule's C_sca (or, for a model without Q_sca,
            // to its geometric cross-section).
            let scale = match (total.sca, shape.sca) {
                (Some(a), Some(b)) if b > 0.0 => a / b,
                _ => total.a2 / shape.a2,
            };
            total.perp = shape.perp.iter().map(|v| scale * v).collect();
            total.par = shape.par.iter().map(|v| scale * v).collect();
            total
        }
    };
    let pi = std::f64::consts::PI;
    let geometric_um2 = pi * total.a2;
    let c = |s: Option<f64>| s.map(|s| pi * s);
    let (c_ext, c_sca, c_abs) = (c(total.ext), c(total.sca), c(total.abs));
    let q = |c: Option<f64>| c.map(|c| c / geometric_um2);
    let phase_per_sr = c_sca.filter(|&c| c > 0.0).map(|c_sca| {
        total
            .perp
            .iter()
            .zip(&total.par)
            .map(|(a, b)| (a + b) / 2.0 / c_sca)
            .collect()
    });
    let g = total
        .sca_g
        .zip(total.sca)
        .filter(|&(_, s)| s > 0.0)
        .map(|(sg, s)| sg / s);
    Ok(SizeAveraged {
        distribution: *dist,
        model: model.name(),
        wavelength_nm,
        radii: quad.len(),
        perp_um2_per_sr: total.perp,
        par_um2_per_sr: total.par,
        geometric_um2,
        c_ext_um2: c_ext,
        c_sca_um2: c_sca,
        c_abs_um2: c_abs,
        q_ext: q(c_ext),
        q_sca: q(c_sca),
        q_abs: q(c_abs),
        g,
        phase_per_sr,
        truncated_number_fraction: quad.truncated_number_fraction,
        truncated_area_fraction: quad.truncated_area_fraction,
    })
}

fn gauss(x: f64, mean: f64, sigma: f64) -> f64 {
    std_normal_pdf((x - mean) / sigma)
}

/// ∫_{z1}^{z2} (μ + σz)² φ(z) dz, z2 may be +∞.
fn gauss_r2_integral(mu: f64, sigma: f64, z1: f64, z2: f64) -> f64 {
    let mass = if z1 >= 0.0 {
        std_normal_sf(z1) - std_normal_sf(z2)
    } else {
        std_normal_cdf(z2) - std_normal_cdf(z1)
    };
    let pdf = |z: f64| {
        if z.is_finite() {
            std_normal_pdf(z)
        } else {
            0.0
        }
    };
    let zpdf = |z: f64| {
        if z.is_finite() {
            z * std_normal_pdf(z)
        } else {
            0.0
        }
    };
    // ∫φ = mass, ∫zφ = φ(z1) − φ(z2), ∫z²φ = mass + z1φ(z1) − z2φ(z2).
    mu * mu * mass
        + 2.0 * mu * sigma * (pdf(z1) - pdf(z2))
        + sigma * sigma * (mass + zpdf(z1) - zpdf(z2))
}

/// The number and area fractions of the r > 0 truncated Gaussian outside [lo, hi].
fn normal_outside(mean: f64, sigma: f64, lo: f64, hi: f64) -> (f64, f64) {
    let z = |r: f64| (r - mean) / sigma;
    let z0 = z(0.0);
    let total = std_normal_cdf(-z0);
    let below = if z(lo) <= 0.0 {
        std_normal_cdf(z(lo)) - std_normal_cdf(z0)
    } else {
        std_normal_sf(z0) - std_normal_sf(z(lo))
    };
    let number = (below + std_normal_sf(z(hi))) / total;
    let area_total = gauss_r2_integral(mean, sigma, z0, f64::INFINITY);
    let area = (gauss_r2_integral(mean, sigma, z0, z(lo))
        + gauss_r2_integral(mean, sigma, z(hi), f64::INFINITY))
        / area_total;
    (number, area)
}

/// The grading q of the gamma variable t = (D/D_hi)^{1/q}, in which the number integrand is
/// t^{q(μ+1)−1} e^{−ΛD_hi t^q} times a function of D = D_hi t^q: the smallest q ≤ 4 that
/// makes q(μ+1) an integer (then it is analytic in t: q = 1 for μ = 0, 1, 2, …, 2 for
/// μ = −½), else ⌈5/(μ+1)⌉ and at least 2 (then its power is ≥ 4: four continuous
/// derivatives at t = 0).
fn gamma_grading(mu: f64) -> f64 {
    for q in 1..=4 {
        let e = f64::from(q) * (mu + 1.0);
        if (e - e.round()).abs() < 1e-9 {
            return f64::from(q);
        }
    }
    (5.0 / (mu + 1.0)).ceil().max(2.0)
}
