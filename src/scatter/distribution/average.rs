//! The size average: the number-weighted mean scattering of one drop of a
//! [`SizeDistribution`] at one wavelength, over its radius quadrature (see the
//! [parent module](super) for what is averaged and for the determinism of the sum).

use num_complex::Complex64;
use rayon::prelude::*;

use super::{CHUNK_RADII, MAX_CHUNKS, RadiusQuadrature, SizeDistribution};
use crate::error::{Error, Result};
use crate::scatter::model::{Droplet, ScatteringModel, check_angles};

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
/// with [`RadiusRule::Gauss`]. See the [module documentation](super) for what is averaged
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
