//! How well a size-distribution table's radii average the Mie ripple.
//!
//! At rain sizes no affordable number of radii resolves the ripple of |S|² in the size
//! parameter (module [`distribution`](crate::scatter::distribution)), so the size average
//! carries an error of its own, separate from the table's interpolation tolerance. This
//! study measures it: the phase function at one wavelength, averaged over the sun's disc,
//! with n radii of each [`RadiusRule`], against a reference with many equal-area radii, as
//! ∫|p̄ₙ − p̄_ref| dΩ over the whole sphere and within three regions (the forward peak
//! θ < 2°, the bows 125–145°, the rest). All are evaluated on one fine grid, that of the
//! largest radius any of them uses, and integrated by the trapezoid rule in cos θ.

use std::f64::consts::PI;
use std::time::Instant;

use super::build::{DistributionSource, IndexSource, fine_grid_for};
use super::{ColumnSource, sun};
use crate::error::{Error, Result};
use crate::quadrature::trapezoid;
use crate::scatter::distribution::{RadiusRule, SizeDistribution};
use crate::scatter::model::MieModel;

/// What to measure.
#[derive(Debug, Clone, PartialEq)]
pub struct RadiiStudy {
    /// The size distribution (not Mono).
    pub distribution: SizeDistribution,
    /// The vacuum wavelength in nm.
    pub wavelength_nm: f64,
    /// The refractive index.
    pub index: IndexSource,
    /// The radius counts to compare, each with both rules.
    pub counts: Vec<usize>,
    /// The equal-area radii of the reference; more than every count.
    pub reference: usize,
    /// Average over the sun's disc first (as tables for rainbows do).
    pub sun_disc: bool,
}

/// One rule and count against the reference.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RadiiRow {
    /// The rule.
    pub rule: RadiusRule,
    /// The number of radii.
    pub radii: usize,
    /// ∫|p̄ₙ − p̄_ref| dΩ over the sphere.
    pub error: f64,
    /// The part of it at θ < 2°.
    pub forward: f64,
    /// The part at 125–145°.
    pub bows: f64,
    /// The rest.
    pub rest: f64,
    /// Wall-clock seconds to compute this average (its radii in parallel).
    pub seconds: f64,
}

impl RadiiStudy {
    fn source(&self, radii: usize, rule: RadiusRule) -> DistributionSource {
        DistributionSource {
            rule,
            ..DistributionSource::new(Box::new(MieModel), self.distribution, self.index, radii)
        }
    }

    /// Runs the study: the reference, then each count with the Gauss and the equal-area
    /// rule (rows in that order). `done` is called after each average.
    pub fn run(&self, done: &(dyn Fn() + Sync)) -> Result<Vec<RadiiRow>> {
        if matches!(self.distribution, SizeDistribution::Mono { .. }) {
            return Err(Error::InvalidInput {
                name: "distribution",
                reason: "a single radius has no size average to converge".into(),
            });
        }
        if self.counts.is_empty() || self.counts.iter().any(|&n| n == 0 || n >= self.reference) {
            return Err(Error::InvalidInput {
                name: "counts",
                reason: format!(
                    "each count must be at least 1 and below the reference's {} radii, got {:?}",
                    self.reference, self.counts
                ),
            });
        }
        let reference = self.source(self.reference, RadiusRule::EqualArea);
        let configs: Vec<(usize, RadiusRule)> = self
            .counts
            .iter()
            .flat_map(|&n| [(n, RadiusRule::Gauss), (n, RadiusRule::EqualArea)])
            .collect();
        let mut period = reference.finest_period_rad(self.wavelength_nm);
        for &(n, rule) in &configs {
            period = period.min(self.source(n, rule).finest_period_rad(self.wavelength_nm));
        }
        let theta = fine_grid_for(period, self.wavelength_nm, self.sun_disc, 1e-3)?;
        let smoothed = |src: &DistributionSource| -> Result<(Vec<f64>, f64)> {
            let t0 = Instant::now();
            let p = src.sample(self.wavelength_nm, &theta)?.phase_per_sr;
            let p = if self.sun_disc {
                sun::sun_disc_average(&theta, &p, sun::SUN_RADIUS_RAD)?
            } else {
                p
            };
            done();
            Ok((p, t0.elapsed().as_secs_f64()))
        };
        let (p_ref, _) = smoothed(&reference)?;
        configs
            .iter()
            .map(|&(radii, rule)| {
                let (p, seconds) = smoothed(&self.source(radii, rule))?;
                let [error, forward, bows, rest] = regions(&theta, &p, &p_ref);
                Ok(RadiiRow {
                    rule,
                    radii,
                    error,
                    forward,
                    bows,
                    rest,
                    seconds,
                })
            })
            .collect()
    }
}

/// ∫|p − q| dΩ by the trapezoid rule in cos θ: in all, at θ < 2°, at 125–145°, elsewhere
/// (each cell by its midpoint).
fn regions(theta: &[f64], p: &[f64], q: &[f64]) -> [f64; 4] {
    let mut out = [0.0; 4];
    for k in 0..theta.len() - 1 {
        let band = 2.0 * PI * (theta[k].cos() - theta[k + 1].cos());
        let d = trapezoid::cell(band, (p[k] - q[k]).abs(), (p[k + 1] - q[k + 1]).abs());
        let mid = (0.5 * (theta[k] + theta[k + 1])).to_degrees();
        let region = if mid < 2.0 {
            1
        } else if (125.0..145.0).contains(&mid) {
            2
        } else {
            3
        };
        out[0] += d;
        out[region] += d;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The regions add up to the total, and a function against itself is 0.
    #[test]
    fn regions_partition_the_sphere() {
        let theta: Vec<f64> = (0..=1800).map(|k| PI * k as f64 / 1800.0).collect();
        let p: Vec<f64> = theta.iter().map(|t| 1.0 + t.cos()).collect();
        let q = vec![1.0; theta.len()];
        let r = regions(&theta, &p, &q);
        assert!((r[0] - r[1] - r[2] - r[3]).abs() < 1e-14);
        // ∫|cos θ| dΩ = 2π.
        assert!((r[0] - 2.0 * PI).abs() < 1e-4, "{}", r[0]);
        assert_eq!(regions(&theta, &p, &p), [0.0; 4]);
    }
}
