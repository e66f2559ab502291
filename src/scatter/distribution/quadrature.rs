//! The radius quadratures of a [`SizeDistribution`]: composite Gauss–Legendre over the
//! distribution's interval and the equal-area radii (see the [parent module](super)).

use super::{
    GAMMA_AREA_TAIL, GAUSS_HALF_WIDTH, MAX_RADII, MIN_RADIUS_UM, PANEL_POINTS,
    RAIN_MAX_DIAMETER_MM, Shape, SizeDistribution,
};
use crate::error::{Error, Result};
use crate::quadrature::gauss_legendre::composite_gauss_legendre;
use crate::scatter::model::RADIUS_UM;
use crate::special::{
    gamma_p, gamma_q, gamma_upper_quantile, std_normal_cdf, std_normal_pdf, std_normal_sf,
};

impl SizeDistribution {
    /// The radius quadrature with `radii` nodes (Mono: always one). See the
    /// [module documentation](super) for the rule per distribution.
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
    /// angle, see the [module documentation](super)): their error is then the ripple's
    /// amplitude over the square root of the number of effectively independent nodes, which
    /// is `radii` here and about `radii`/2.3 for the Gauss rule's nodes across ±4σ (whose
    /// outer nodes carry little weight). For smooth integrands it converges only as the
    /// midpoint rule does, O(radii⁻²), where the Gauss rule is exact to rounding; and its
    /// number moments are estimates, so cross-sections per drop come from the Gauss rule
    /// ([`size_average_with_rule`](super::size_average_with_rule)). The shares come from
    /// the area-weighted cumulative distribution, integrated by the trapezoid rule on 2¹⁴
    /// points in ln r and inverted exactly between them (the radii agree with the closed-form
    /// quantiles to 4×10⁻⁷ for gamma and 6×10⁻⁸ for a lognormal of 100 % spread,
    /// tests/distribution.rs).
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

/// Radii and number fractions from [`SizeDistribution::quadrature`].
#[derive(Debug, Clone, PartialEq)]
pub struct RadiusQuadrature {
    pub(super) radius_um: Vec<f64>,
    pub(super) weight: Vec<f64>,
    pub(super) range_um: (f64, f64),
    pub(super) truncated_number_fraction: f64,
    pub(super) truncated_area_fraction: f64,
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
