//! [`Geometric`]'s size sums: the ray branches once per wavelength for every radius of a
//! distribution.
//!
//! The branches θᵢ of order p reaching Θ, their Fresnel factors and spreading depend on the
//! index only. The radius enters in three places, each handled per radius here:
//! * the chord absorption exp(−4kx p cos θₜ) of each branch, summed over the radii as
//!   Σᵣ wᵣ aᵣ² e^{−κᵣ p cos θₜ} (κᵣ = 4k xᵣ) — by its Taylor series in κ from per-radius
//!   moments when max κᵣ p ≤ 1, exactly (one exponential per radius) beyond;
//! * the caustic windows (width ∝ x^{−2/3}): an angle within a radius's window of order p
//!   takes that radius's window average instead of the point value;
//! * Fraunhofer diffraction, per radius and angle.

use std::f64::consts::PI;

use rayon::prelude::*;

use super::rays::Optics;
use super::{Geometric, ascending, averages_around, diffraction_intensity, rainbow_angle_rad};
use crate::error::Result;
use crate::scatter::model::{Droplet, check_angles};
use crate::scatter::size_sum::{SizeJob, SizeSum, check_radii};

/// Terms of the absorption's Taylor series (its remainder (κp)^{N+1}/(N+1)! ≤ 1/19! for
/// κp ≤ 1, below 10⁻¹⁶ of the sum, whose terms alternate and never exceed e^{κp} ≤ e of it).
const TAYLOR_TERMS: usize = 19;

/// The drops of one size sum: radii with their weights w a², at one wavelength and index.
pub(crate) struct Drops {
    pub(crate) drops: Vec<Droplet>,
    pub(crate) wa2: Vec<f64>,
}

impl Drops {
    pub(crate) fn new(job: &SizeJob) -> Result<Self> {
        let SizeJob {
            radii_um,
            weights,
            wavelength_nm,
            m,
            ..
        } = *job;
        check_radii(radii_um, weights)?;
        let drops = radii_um
            .iter()
            .map(|&a| Droplet::new(a, wavelength_nm, m))
            .collect::<Result<Vec<_>>>()?;
        let wa2 = radii_um
            .iter()
            .zip(weights)
            .map(|(a, w)| w * a * a)
            .collect();
        Ok(Self { drops, wa2 })
    }

    /// One drop with weight 1: its own intensities.
    pub(crate) fn one(drop: Droplet) -> Self {
        Self {
            drops: vec![drop],
            wa2: vec![1.0],
        }
    }
}

/// A weight per (radius, angle) index that multiplies that radius's contribution there.
pub(crate) type Blend<'a> = &'a (dyn Fn(usize, usize) -> f64 + Sync);

impl Geometric {
    /// Σᵣ wᵣ aᵣ² I_p,r(Θⱼ) of order p over the drops: [`Geometric::order_intensities`] at
    /// each radius, weighted and summed, with the branches found once.
    pub(crate) fn order_size_sum(
        &self,
        drops: &Drops,
        p: u32,
        theta_rad: &[f64],
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        self.order_size_sum_weighted(drops, p, theta_rad, None)
    }

    /// [`Self::order_size_sum`] with each radius's contribution at each angle multiplied by
    /// `blend(r, j)` (Airy's blend into geometric optics), the absorption then summed
    /// exactly per radius.
    pub(crate) fn order_size_sum_weighted(
        &self,
        drops: &Drops,
        p: u32,
        theta_rad: &[f64],
        blend: Option<Blend>,
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        let nr = drops.drops.len();
        let optics: Vec<Optics> = drops
            .drops
            .iter()
            .map(|d| self.optics(d, p))
            .collect::<Result<_>>()?;
        let widths: Vec<f64> = drops
            .drops
            .iter()
            .map(|d| self.caustic_window_rad(d, p))
            .collect::<Result<_>>()?;
        let n = optics[0].n;
        let rainbow = rainbow_angle_rad(n, p).ok();
        // Radii by decreasing window: those whose window holds an angle come first.
        let mut by_width: Vec<usize> = (0..nr).collect();
        by_width.sort_by(|&a, &b| widths[b].total_cmp(&widths[a]));
        let sorted_w: Vec<f64> = by_width.iter().map(|&r| widths[r]).collect();
        // Moments of the radii outside the first k windows: Σ w a² (−κ)^n/n!, κ = 4kx·p,
        // the coefficients of the absorption's series in cos θₜ, one row per k (row k over
        // by_width[k..]).
        let kappa: Vec<f64> = optics.iter().map(|o| o.kx4 * f64::from(p)).collect();
        let kappa_max = kappa.iter().copied().fold(0.0, f64::max);
        let absorbing = kappa_max > 0.0;
        let taylor = absorbing && kappa_max <= 1.0;
        let terms = if taylor { TAYLOR_TERMS } else { 1 };
        let mut moments = vec![0.0; (nr + 1) * terms];
        for k in (0..nr).rev() {
            let r = by_width[k];
            for t in 0..terms {
                moments[k * terms + t] = moments[(k + 1) * terms + t];
            }
            let mut c = drops.wa2[r];
            for t in 0..terms {
                moments[k * terms + t] += c;
                c *= -kappa[r] / (t + 1) as f64;
            }
        }
        let idx = ascending(theta_rad);
        // How many radii hold each angle in their window of this order.
        let inside: Vec<usize> = theta_rad
            .iter()
            .map(|&t| {
                let dist = rainbow
                    .map_or(f64::INFINITY, |tr| (t - tr).abs())
                    .min(t)
                    .min(PI - t);
                sorted_w.partition_point(|&w| w > dist)
            })
            .collect();
        let points: Vec<usize> = idx.iter().copied().filter(|&j| inside[j] < nr).collect();
        let mut perp = vec![0.0; theta_rad.len()];
        let mut par = vec![0.0; theta_rad.len()];
        let rays = Optics::new(n, p, 0.0);
        rays.sweep(theta_rad, &points, |j, r| {
            let (a, b) = rays.branch_flux(r);
            let k = inside[j];
            let factor = if let Some(blend) = blend {
                let ct = r.nct / n;
                by_width[k..]
                    .iter()
                    .map(|&q| {
                        let t = if absorbing {
                            (-kappa[q] * ct).exp()
                        } else {
                            1.0
                        };
                        drops.wa2[q] * blend(q, j) * t
                    })
                    .sum()
            } else if !absorbing {
                moments[k * terms]
            } else if taylor {
                let ct = r.nct / n;
                let row = &moments[k * terms..(k + 1) * terms];
                row.iter().rev().fold(0.0, |acc, &m| acc * ct + m)
            } else {
                let ct = r.nct / n;
                by_width[k..]
                    .iter()
                    .map(|&q| drops.wa2[q] * (-kappa[q] * ct).exp())
                    .sum()
            };
            let sin_theta = theta_rad[j].sin();
            perp[j] += a * factor / sin_theta;
            par[j] += b * factor / sin_theta;
        });
        for (k, &r) in by_width.iter().enumerate() {
            let windowed: Vec<usize> = idx.iter().copied().filter(|&j| inside[j] > k).collect();
            if windowed.is_empty() {
                continue;
            }
            for (i, (a, b)) in averages_around(&optics[r], theta_rad, &windowed, widths[r])
                .into_iter()
                .enumerate()
            {
                let j = windowed[i];
                let wt = drops.wa2[r] * blend.map_or(1.0, |f| f(r, j));
                perp[j] += wt * a;
                par[j] += wt * b;
            }
        }
        Ok((perp, par))
    }

    /// The size sum of the given orders and diffraction (at `theta_rad`, if given), and of
    /// the efficiencies if `efficiencies` (else those sums are left at zero).
    pub(crate) fn geometric_size_sum(
        &self,
        drops: &Drops,
        theta_rad: Option<&[f64]>,
        orders: &[u32],
        efficiencies: bool,
    ) -> Result<SizeSum> {
        let n_angles = theta_rad.map_or(0, <[f64]>::len);
        let mut sum = SizeSum::new(n_angles);
        if let Some(theta_rad) = theta_rad {
            check_angles(theta_rad)?;
            let parts: Vec<(Vec<f64>, Vec<f64>)> = orders
                .par_iter()
                .map(|&p| self.order_size_sum(drops, p, theta_rad))
                .collect::<Result<_>>()?;
            for (a, b) in &parts {
                for j in 0..n_angles {
                    sum.perp[j] += a[j];
                    sum.par[j] += b[j];
                }
            }
            if self.diffraction {
                let d: Vec<f64> = theta_rad
                    .par_iter()
                    .map(|&t| {
                        drops
                            .drops
                            .iter()
                            .zip(&drops.wa2)
                            .map(|(drop, wa2)| wa2 * diffraction_intensity(drop.x(), t))
                            .sum()
                    })
                    .collect();
                for ((a, b), d) in sum.perp.iter_mut().zip(&mut sum.par).zip(&d) {
                    *a += d;
                    *b += d;
                }
            }
        }
        if efficiencies {
            // One quadrature for every radius: they differ only in their chord absorption.
            let optics: Vec<Optics> = drops
                .drops
                .iter()
                .map(|d| self.optics(d, 0))
                .collect::<Result<_>>()?;
            let kx4: Vec<f64> = optics.iter().map(|o| o.kx4).collect();
            let moments = super::moments::moments_many(optics[0].n, &kx4, self.max_order);
            for ((drop, &wa2), m) in drops.drops.iter().zip(&drops.wa2).zip(&moments) {
                sum.add_efficiencies(wa2, &super::efficiencies_from(self, drop, m));
            }
        }
        Ok(sum)
    }
}
