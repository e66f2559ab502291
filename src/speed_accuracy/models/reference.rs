//! The study's evaluation context and its reference: every model's Ī(θ, λ) on the study's
//! angles, normalised by the reference's π Q̄_sca and averaged over the sun's disc.

use std::f64::consts::PI;

use num_complex::Complex64;
use rayon::prelude::*;

use super::settings::{Family, ModelStudy};
use crate::error::{Error, Result};
use crate::scatter::distribution::{SizeDistribution, size_average};
use crate::scatter::model::Droplet;
use crate::scatter::ray_mc::{Polarisation, RayMc};
use crate::spectrum::cie;
use crate::spectrum::solar::AstmG173;
use crate::table::sun_disc_average;
use crate::water::{IndexModel, Water};

/// One wavelength of a size average: Ī(θ) and Q̄_sca.
pub(super) type Column = (Vec<f64>, Option<f64>);

/// What the study computes once: angles, indices, windows, colour weights.
pub(super) struct Context {
    pub(super) water: Water,
    pub(super) radius_um: f64,
    pub(super) dist: SizeDistribution,
    pub(super) wavelengths_nm: Vec<f64>,
    pub(super) m: Vec<Complex64>,
    pub(super) theta_rad: Vec<f64>,
    pub(super) sun_radius_rad: f64,
    /// Index range [lo, hi) of the phase window in `theta_rad`.
    pub(super) phase_lo: usize,
    pub(super) phase_hi: usize,
    /// Index range [lo, hi) of the colour window.
    pub(super) colour_lo: usize,
    pub(super) colour_hi: usize,
    /// Trapezoid weight × cmf × sun per wavelength.
    pub(super) xyz_weight: Vec<[f64; 3]>,
}

fn window(theta_rad: &[f64], (lo, hi): (f64, f64)) -> (usize, usize) {
    let tol = 1e-9;
    let a = theta_rad.partition_point(|t| t.to_degrees() < lo - tol);
    let b = theta_rad.partition_point(|t| t.to_degrees() <= hi + tol);
    (a, b)
}

impl Context {
    pub(super) fn new(s: &ModelStudy) -> Result<Self> {
        let water = Water::new(IndexModel::Iapws, s.temperature_c)?;
        let m = s
            .wavelengths_nm
            .iter()
            .map(|&l| water.index(l))
            .collect::<Result<Vec<_>>>()?;
        let theta_rad = s.angles_rad()?;
        let (phase_lo, phase_hi) = window(&theta_rad, s.phase_window_deg);
        let (colour_lo, colour_hi) = window(&theta_rad, s.colour_window_deg);
        if phase_hi < phase_lo + 2 || colour_hi < colour_lo + 1 {
            return Err(Error::InvalidInput {
                name: "step_deg",
                reason: "too few angles in the comparison windows".into(),
            });
        }
        let w = &s.wavelengths_nm;
        let n = w.len();
        let mut xyz_weight = Vec::with_capacity(n);
        for i in 0..n {
            let left = if i > 0 { w[i] - w[i - 1] } else { 0.0 };
            let right = if i + 1 < n { w[i + 1] - w[i] } else { 0.0 };
            let trap = 0.5 * (left + right);
            let c = cie::cmf(w[i])?;
            let sun = AstmG173::Extraterrestrial.irradiance_w_m2_nm(w[i])?;
            xyz_weight.push(c.map(|c| trap * c * sun));
        }
        Ok(Self {
            water,
            radius_um: s.median_radius_um,
            dist: s.distribution()?,
            wavelengths_nm: s.wavelengths_nm.clone(),
            m,
            theta_rad,
            sun_radius_rad: s.sun_radius_rad,
            phase_lo,
            phase_hi,
            colour_lo,
            colour_hi,
            xyz_weight,
        })
    }

    /// Ī(θ) = ⟨dσ/dΩ⟩/⟨a²⟩ (unpolarised, |S|²/x² units) and Q̄_sca per wavelength.
    pub(super) fn analytic(
        &self,
        family: Family,
        radii: Option<usize>,
        orders: Option<u32>,
    ) -> Result<Vec<Column>> {
        let model = family.model(orders)?;
        let (dist, n) = match radii {
            Some(n) => (self.dist, n),
            None => (
                SizeDistribution::Mono {
                    radius_um: self.radius_um,
                },
                1,
            ),
        };
        self.wavelengths_nm
            .par_iter()
            .zip(&self.m)
            .map(|(&l, &m)| {
                let avg = size_average(model.as_ref(), &dist, l, m, &self.theta_rad, n)?;
                let a2 = avg.geometric_um2 / PI;
                let i = avg
                    .unpolarised_um2_per_sr()
                    .into_iter()
                    .map(|v| v / a2)
                    .collect();
                Ok((i, avg.q_sca))
            })
            .collect()
    }

    /// p(θ) per wavelength read from a droplet table built as a renderer would build it.
    pub(super) fn table(&self, tolerance: f64, radii: usize) -> Result<Vec<Vec<f64>>> {
        let recipe = crate::table::TableRecipe {
            radius_um: self.radius_um,
            index: crate::table::IndexSpec::of(&crate::table::IndexSource::Water(self.water)),
            ..crate::table::TableRecipe::mie(self.dist, radii, &self.wavelengths_nm)
                .with_sun(crate::table::SunProfile::Uniform)
                .with_tolerance(tolerance)
        };
        let table = recipe.build(&|| {})?;
        Ok(table
            .columns
            .iter()
            .map(|c| self.theta_rad.iter().map(|&t| c.phase(t)).collect())
            .collect())
    }

    /// The ray histogram's Ī(θ) per wavelength: each angle takes its bucket's intensity.
    pub(super) fn ray_mc(&self, rays: u64, buckets: usize, seed: u64) -> Result<Vec<Vec<f64>>> {
        self.wavelengths_nm
            .par_iter()
            .zip(&self.m)
            .enumerate()
            .map(|(i, (&l, &m))| {
                let drop = Droplet::new(self.radius_um, l, m)?;
                let mc = RayMc::new(
                    rays,
                    buckets,
                    seed.wrapping_add(i as u64),
                    Polarisation::Unpolarised,
                )?;
                let r = mc.run(&drop)?;
                Ok(self
                    .theta_rad
                    .iter()
                    .map(|t| r.intensity[r.bucket_of(t.cos())])
                    .collect())
            })
            .collect()
    }

    /// p = Ī/(π Q̄_ref), averaged over the sun's disc, per wavelength.
    pub(super) fn observe(&self, raw: &[Vec<f64>], q_ref: &[f64]) -> Result<Vec<Vec<f64>>> {
        if raw.len() != q_ref.len() {
            return Err(Error::InvalidInput {
                name: "points",
                reason: "a model returned the wrong number of wavelengths".into(),
            });
        }
        raw.par_iter()
            .zip(q_ref)
            .map(|(i, q)| {
                let p: Vec<f64> = i.iter().map(|v| v / (PI * q)).collect();
                sun_disc_average(&self.theta_rad, &p, self.sun_radius_rad)
            })
            .collect()
    }
}
