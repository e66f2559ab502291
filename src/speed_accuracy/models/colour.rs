//! The study's colour error: the bow's XYZ from the trapezoid rule over the study's
//! wavelengths (CIE 1931 observer × ASTM G-173 sun), CIELAB against the sun's chromaticity
//! at the reference's peak luminance, compared by CIEDE2000.

use super::reference::Context;
use crate::error::{Error, Result};
use crate::spectrum::ciede2000::xyz_to_lab;

/// The CIELAB frame of the study: the white of the sun's chromaticity at the reference's
/// peak luminance.
pub(super) struct ColourFrame {
    white: [f64; 3],
}

impl ColourFrame {
    pub(super) fn new(ctx: &Context, reference: &[Vec<f64>]) -> Result<Self> {
        let sun = ctx
            .xyz_weight
            .iter()
            .fold([0.0; 3], |a, w| [a[0] + w[0], a[1] + w[1], a[2] + w[2]]);
        let peak = (ctx.phase_lo..ctx.phase_hi)
            .map(|j| xyz_at(ctx, reference, j)[1])
            .fold(0.0, f64::max);
        if !(peak > 0.0 && sun[1] > 0.0) {
            return Err(Error::InvalidInput {
                name: "reference",
                reason: "the reference bow has no luminance".into(),
            });
        }
        Ok(Self {
            white: sun.map(|c| c * peak / sun[1]),
        })
    }

    /// L*a*b* at every angle of the colour window.
    pub(super) fn lab(&self, ctx: &Context, view: &[Vec<f64>]) -> Vec<[f64; 3]> {
        (ctx.colour_lo..ctx.colour_hi)
            .map(|j| xyz_to_lab(xyz_at(ctx, view, j), self.white))
            .collect()
    }
}

fn xyz_at(ctx: &Context, view: &[Vec<f64>], j: usize) -> [f64; 3] {
    let mut xyz = [0.0; 3];
    for (w, p) in ctx.xyz_weight.iter().zip(view) {
        for k in 0..3 {
            xyz[k] += w[k] * p[j];
        }
    }
    xyz
}
