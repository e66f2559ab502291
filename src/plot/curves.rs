//! The numbers behind the scattering figures of `droplet figures`: Lorenz–Mie phase
//! functions of one drop at several wavelengths, every droplet model's intensity on one
//! grid of angles, the ray-shooting histogram and the geometric-optics bucket means it is
//! checked against (the paper's Figure 3). The CLI only draws what these return.

use crate::error::Result;
use crate::scatter::airy::AiryModel;
use crate::scatter::geometric::{Geometric, GeometricInterference, GeometricTerms};
use crate::scatter::mie::{MieCase, solve_spectrum};
use crate::scatter::model::{Droplet, MieModel, ScatteringModel};
use crate::scatter::ray_mc::{Polarisation, RayMc, RayMcResult};
use crate::water::Water;

/// `n + 1` angles `lo + i·step` in degrees, `n = round((hi − lo)/step)`.
pub fn degree_grid(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    (0..=((hi - lo) / step).round() as usize)
        .map(|i| lo + i as f64 * step)
        .collect()
}

/// The Lorenz–Mie phase function p(θ) (sr⁻¹) of a drop of `radius_um` in `water`, one curve
/// per wavelength, at the angles `theta_deg` (degrees).
pub fn mie_phase_curves(
    water: &Water,
    radius_um: f64,
    wavelengths_nm: &[f64],
    theta_deg: &[f64],
) -> Result<Vec<Vec<f64>>> {
    let cases: Vec<MieCase> = wavelengths_nm
        .iter()
        .map(|&wl| {
            Ok(MieCase {
                x: crate::size_parameter(radius_um, wl),
                m: water.index(wl)?,
            })
        })
        .collect::<Result<_>>()?;
    let theta: Vec<f64> = theta_deg.iter().map(|v| v.to_radians()).collect();
    Ok(solve_spectrum(&cases, &theta)?
        .into_iter()
        .map(|s| s.phase_per_sr)
        .collect())
}

/// The models of the bow comparison, in drawing order (the smooth geometric curve last, over
/// the oscillating ones): Lorenz–Mie, geometric optics with interference, Airy, geometric
/// optics; the ray-optics ones with 10 internal reflections and every term.
pub fn bow_models() -> Result<Vec<Box<dyn ScatteringModel>>> {
    Ok(vec![
        Box::new(MieModel),
        Box::new(GeometricInterference::new(10, GeometricTerms::ALL)?),
        Box::new(AiryModel::new(10)?),
        Box::new(Geometric::new(10, GeometricTerms::ALL)?),
    ])
}

/// Each model's unpolarised intensity (|S1|² + |S2|²)/(2x²) for `drop` at `theta_deg`.
pub fn model_curves(
    models: &[Box<dyn ScatteringModel>],
    drop: &Droplet,
    theta_deg: &[f64],
) -> Result<Vec<Vec<f64>>> {
    let theta: Vec<f64> = theta_deg.iter().map(|d| d.to_radians()).collect();
    models
        .iter()
        .map(|m| Ok(m.intensities(drop, &theta)?.unpolarised()))
        .collect()
}

/// The unpolarised ray-shooting histogram of `drop`: `rays` rays counted in `buckets` equal
/// buckets of cos θ, with seed 1.
pub fn ray_histogram(drop: &Droplet, rays: u64, buckets: usize) -> Result<RayMcResult> {
    RayMc::new(rays, buckets, 1, Polarisation::Unpolarised)?.run(drop)
}

/// The histogram's buckets whose centres lie in `[lo, hi]` degrees, as (centre in degrees,
/// intensity), in ascending angle.
pub fn histogram_by_angle(hist: &RayMcResult, lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let edges = &hist.bucket_edges_cos;
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for b in (0..hist.counts.len()).rev() {
        let centre = (0.5 * (edges[b] + edges[b + 1])).acos().to_degrees();
        if (lo..=hi).contains(&centre) {
            xs.push(centre);
            ys.push(hist.intensity[b]);
        }
    }
    (xs, ys)
}

/// The paper's Figure 3 beside the histogram: the bucket centres in cos θ (ascending) and
/// the geometric-optics bucket means (P = 50, absorption only, no diffraction) over the same
/// buckets, in the same order.
pub fn figure3_bucket_means(drop: &Droplet, hist: &RayMcResult) -> Result<(Vec<f64>, Vec<f64>)> {
    let geometric = Geometric::new(50, GeometricTerms::ABSORPTION_ONLY)?;
    let edges_rad: Vec<f64> = hist
        .bucket_edges_cos
        .iter()
        .rev()
        .map(|c| c.clamp(-1.0, 1.0).acos())
        .collect();
    let analytic = geometric
        .bucket_intensities(drop, &edges_rad)?
        .unpolarised();
    let n = hist.counts.len();
    let centres: Vec<f64> = (0..n)
        .map(|b| 0.5 * (hist.bucket_edges_cos[b] + hist.bucket_edges_cos[b + 1]))
        .collect();
    let by_cos: Vec<f64> = (0..n).map(|b| analytic[n - 1 - b]).collect();
    Ok((centres, by_cos))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degree_grid_holds_both_ends() {
        let g = degree_grid(125.0, 145.0, 0.005);
        assert_eq!(g.len(), 4001);
        assert_eq!(g[0], 125.0);
        assert!((g[4000] - 145.0).abs() < 1e-9);
    }
}
