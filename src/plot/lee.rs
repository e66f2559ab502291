//! The Lee diagram (R. L. Lee Jr., Appl. Opt. 37, 1506 (1998)): the colour of light scattered
//! at angle θ by drops of radius r, under sunlight, as an image with r along x (log scale)
//! and θ along y. Each column is one monodisperse (or size-averaged) rainbow, normalised to
//! its own peak luminance, so the eye sees colour and structure at every size.
//!
//! Per pixel: XYZ = Σ_λ E(λ) ⟨dσ/dΩ⟩(θ; r, λ) (x̄, ȳ, z̄)(λ) Δλ, with E the ASTM G-173
//! extraterrestrial spectrum, the CIE 1931 2° observer and unpolarised Lorenz–Mie
//! intensities; then Y normalised to the column's maximum, linear sRGB (D65), gamut mapped by
//! desaturation at constant luminance, and sRGB-encoded (formula sheet §8's pipeline).

use std::path::Path;

use plotters::prelude::*;
use rayon::prelude::*;

use crate::error::{Error, Range, Result};
use crate::scatter::distribution::{SizeDistribution, size_average};
use crate::scatter::model::{Droplet, MieModel, ScatteringModel};
use crate::spectrum::cie::cmf;
use crate::spectrum::solar::AstmG173;
use crate::spectrum::srgb::{GamutMapping, xyz_to_srgb};
use crate::water::Water;

/// What to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct LeeSpec {
    /// Smallest and largest radius, µm (log-spaced columns).
    pub radius_um: (f64, f64),
    /// Columns (radii).
    pub columns: usize,
    /// Scattering-angle range, degrees.
    pub angles_deg: (f64, f64),
    /// Rows (angles).
    pub rows: usize,
    /// Vacuum wavelengths, nm, evenly spaced (their spacing is Δλ).
    pub wavelengths_nm: Vec<f64>,
    /// Relative spread of a normal size distribution around each column's radius, or none.
    pub spread: Option<f64>,
    /// Radii averaged per column when `spread` is set.
    pub radii_per_column: usize,
}

/// An RGB image, rows from the largest θ (top) down.
#[derive(Debug, Clone, PartialEq)]
pub struct LeeImage {
    /// The spec it was made from.
    pub spec: LeeSpec,
    /// Encoded sRGB in [0, 1], `rows × columns`, row-major, top row = largest θ.
    pub rgb: Vec<[f64; 3]>,
    /// The radii of the columns, µm.
    pub radii_um: Vec<f64>,
}

fn check(spec: &LeeSpec) -> Result<()> {
    let (r0, r1) = spec.radius_um;
    Range::open_closed(0.0, 1e5).check("radius_um", r0)?;
    Range::open_closed(0.0, 1e5).check("radius_um", r1)?;
    if r1 <= r0 {
        return Err(Error::InvalidInput {
            name: "radius_um",
            reason: format!("need min < max, got {r0}:{r1}"),
        });
    }
    let (a0, a1) = spec.angles_deg;
    Range::closed(0.0, 180.0).check("angles_deg", a0)?;
    Range::closed(0.0, 180.0).check("angles_deg", a1)?;
    if a1 <= a0 {
        return Err(Error::InvalidInput {
            name: "angles_deg",
            reason: format!("need min < max, got {a0}:{a1}"),
        });
    }
    for (name, v) in [("columns", spec.columns), ("rows", spec.rows)] {
        if !(2..=4000).contains(&v) {
            return Err(Error::InvalidInput {
                name,
                reason: format!("must be in [2, 4000], got {v}"),
            });
        }
    }
    if spec.wavelengths_nm.len() < 2 {
        return Err(Error::InvalidInput {
            name: "wavelengths_nm",
            reason: "need at least two wavelengths".into(),
        });
    }
    if let Some(s) = spec.spread {
        Range::open_closed(0.0, 1.0).check("spread", s)?;
    }
    Ok(())
}

/// Computes the diagram (columns in parallel; the image does not depend on the thread count).
pub fn lee_image(spec: &LeeSpec, water: &Water) -> Result<LeeImage> {
    check(spec)?;
    let (r0, r1) = spec.radius_um;
    let radii: Vec<f64> = (0..spec.columns)
        .map(|i| r0 * (r1 / r0).powf(i as f64 / (spec.columns - 1) as f64))
        .collect();
    let (a0, a1) = spec.angles_deg;
    // Top row first: the largest θ (the inside of the primary bow) at the top.
    let theta: Vec<f64> = (0..spec.rows)
        .map(|j| (a1 - (a1 - a0) * j as f64 / (spec.rows - 1) as f64).to_radians())
        .collect();
    let wl = &spec.wavelengths_nm;
    let dl = (wl[wl.len() - 1] - wl[0]) / (wl.len() - 1) as f64;
    let weights: Vec<[f64; 3]> = wl
        .iter()
        .map(|&l| {
            let e = AstmG173::Extraterrestrial.irradiance_w_m2_nm(l)?;
            let c = cmf(l)?;
            Ok([e * c[0] * dl, e * c[1] * dl, e * c[2] * dl])
        })
        .collect::<Result<_>>()?;
    let indices: Vec<_> = wl.iter().map(|&l| water.index(l)).collect::<Result<_>>()?;
    let columns: Vec<Vec<[f64; 3]>> = radii
        .par_iter()
        .map(|&r| {
            let mut xyz = vec![[0.0; 3]; theta.len()];
            for (k, &l) in wl.iter().enumerate() {
                let m = indices[k];
                let intensity: Vec<f64> = match spec.spread {
                    None => {
                        let drop = Droplet::new(r, l, m)?;
                        MieModel
                            .intensities(&drop, &theta)?
                            .unpolarised()
                            .iter()
                            .map(|v| v * r * r)
                            .collect()
                    }
                    Some(s) => {
                        let dist = SizeDistribution::Normal {
                            mean_radius_um: r,
                            rel_spread: s,
                        };
                        size_average(&MieModel, &dist, l, m, &theta, spec.radii_per_column)?
                            .unpolarised_um2_per_sr()
                    }
                };
                for (px, v) in xyz.iter_mut().zip(&intensity) {
                    for c in 0..3 {
                        px[c] += weights[k][c] * v;
                    }
                }
            }
            let peak = xyz.iter().map(|p| p[1]).fold(0.0, f64::max);
            xyz.iter()
                .map(|p| {
                    let s = if peak > 0.0 { 1.0 / peak } else { 0.0 };
                    xyz_to_srgb([p[0] * s, p[1] * s, p[2] * s], GamutMapping::Desaturate)
                })
                .collect::<Result<Vec<[f64; 3]>>>()
        })
        .collect::<Result<_>>()?;
    let mut rgb = vec![[0.0; 3]; spec.rows * spec.columns];
    for (i, col) in columns.iter().enumerate() {
        for (j, px) in col.iter().enumerate() {
            rgb[j * spec.columns + i] = *px;
        }
    }
    Ok(LeeImage {
        spec: spec.clone(),
        rgb,
        radii_um: radii,
    })
}

/// Draws one or more diagrams side by side, with axes, and writes a PNG atomically.
pub fn write_lee_png(
    panels: &[(&str, &LeeImage)],
    path: &Path,
    panel_width: u32,
    height: u32,
) -> Result<()> {
    super::register_fonts();
    let width = panel_width * panels.len().max(1) as u32;
    let mut buf = vec![255u8; width as usize * height as usize * 3];
    let result = (|| -> std::result::Result<(), String> {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let areas = root.split_evenly((1, panels.len().max(1)));
        for ((title, img), area) in panels.iter().zip(areas) {
            let s = &img.spec;
            let (r0, r1) = s.radius_um;
            let (a0, a1) = s.angles_deg;
            let mut chart = ChartBuilder::on(&area)
                .caption(*title, ("sans-serif", 20))
                .margin(10)
                .x_label_area_size(44)
                .y_label_area_size(60)
                .build_cartesian_2d((r0..r1).log_scale(), a0..a1)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("drop radius (µm)")
                .y_desc("scattering angle θ (deg)")
                .label_style(("sans-serif", 14))
                .draw()
                .map_err(|e| e.to_string())?;
            let ratio = (r1 / r0).powf(0.5 / (s.columns - 1) as f64);
            let dy = 0.5 * (a1 - a0) / (s.rows - 1) as f64;
            let cells = (0..s.rows).flat_map(|j| (0..s.columns).map(move |i| (i, j)));
            chart
                .draw_series(cells.map(|(i, j)| {
                    let px = img.rgb[j * s.columns + i];
                    let c = RGBColor(
                        (px[0] * 255.0).round() as u8,
                        (px[1] * 255.0).round() as u8,
                        (px[2] * 255.0).round() as u8,
                    );
                    let r = img.radii_um[i];
                    let th = a1 - (a1 - a0) * j as f64 / (s.rows - 1) as f64;
                    Rectangle::new([(r / ratio, th - dy), (r * ratio, th + dy)], c.filled())
                }))
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())
    })();
    result.map_err(|e| Error::InvalidInput {
        name: "figure",
        reason: format!("drawing failed: {e}"),
    })?;
    super::write_png(path, &buf, width, height)
}
