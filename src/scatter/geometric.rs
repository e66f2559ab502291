//! Geometric (ray) optics of a sphere: the analytic Descartes / van de Hulst ray picture.
//!
//! A ray that meets the drop at incidence angle θᵢ ∈ [0, π/2] (impact parameter
//! b = a sin θᵢ) and is refracted to θₜ, sin θᵢ = n sin θₜ, leaves after p chords
//! (p = 0 external reflection, 1 direct transmission, 2 primary rainbow, 3 secondary, ...)
//! deviated by (formula sheet §2.1; van de Hulst 1957, *Light Scattering by Small Particles*,
//! §12.2)
//!
//! ```text
//! D_p(θᵢ) = 2θᵢ − 2pθₜ + (p − 1)π,      dD_p/dθᵢ = 2 − 2p cos θᵢ/(n cos θₜ),
//! ```
//!
//! and reaches the scattering angle Θ ∈ [0, π] obtained by reducing D modulo 2π and folding
//! it into [0, π] (§2.6). Its amplitude factor per polarisation is van de Hulst's
//! ε₀ = r, ε_p = (1 − r²)(−r)^{p−1} with the Fresnel coefficient r of the outer surface
//! (§2.3), and the bundle's spreading gives the per-branch intensity (§2.4)
//!
//! ```text
//! |S|²/x² = (dσ/dΩ)/a² = ε_p² · sin θᵢ cos θᵢ / (sin Θ · |dD_p/dθᵢ|),
//! ```
//!
//! summed over every branch θᵢ that lands on Θ. Optionally each chord of length
//! 2a cos θₜ attenuates the intensity by exp(−α 2a cos θₜ) = exp(−4 k x cos θₜ), α = 4πk/λ
//! (§2.5). The geometry uses n = Re m; Im m enters only through that attenuation.
//!
//! # Caustics
//!
//! The point intensity diverges where dD/dθᵢ = 0 (the rainbow of order p, Θ_R) and where an
//! off-axis ray reaches Θ = 0 or π (sin Θ → 0: the forward and glory caustics). Geometric
//! optics is not valid within a few Airy widths h^{1/3} x^{−2/3} of them (§3.1, §9). Every
//! public intensity of this module except [`Geometric::order_intensity_point`] is finite:
//! within [`Geometric::caustic_window_rad`] of a caustic it is the exact average of the
//! divergent intensity over an angular window of that width, computed in θᵢ space, where
//! the integrand ε² sin θᵢ cos θᵢ has no singularity (see
//! [`Geometric::order_intensity_averaged`]).
//!
//! # Models
//!
//! * [`Geometric`] (`geometric`): orders 0..=P added incoherently, plus Fraunhofer
//!   diffraction by the projected disc.
//! * [`GeometricInterference`] (`geometric-interference`): the same rays with their optical
//!   path and focal-line phases, added coherently (van de Hulst §12.3; MiePlot's "ray
//!   tracing with interference"), which gives supernumerary bows and the p = 0 / p = 2
//!   ripple.
//!
//! # Example
//!
//! ```
//! use droplet::scatter::geometric::{Geometric, rainbow_angle_rad};
//! use droplet::scatter::model::{Droplet, ScatteringModel};
//! use num_complex::Complex64;
//!
//! let n = 1.3347;
//! let drop = Droplet::new(500.0, 550.0, Complex64::new(n, 0.0))?; // radius µm, λ nm
//! let theta_r = rainbow_angle_rad(n, 2)?; // 138.16°
//! let g = Geometric::default(); // P = 10, absorption and diffraction on
//! let i = g.intensities(&drop, &[theta_r, 150f64.to_radians()])?;
//! assert!(i.perp.iter().all(|v| v.is_finite())); // finite on the caustic too
//! assert!(i.perp[0] > i.perp[1]); // the bow is bright
//! let q = g.efficiencies(&drop)?;
//! assert!((q.q_ext.unwrap() - 2.0).abs() < 1e-3);
//! # Ok::<(), droplet::Error>(())
//! ```

use std::f64::consts::{FRAC_PI_2, PI};

use rayon::prelude::*;

use super::diffraction::diffraction_mean_cosine;
pub use super::diffraction::{
    diffraction_amplitude, diffraction_encircled_energy, diffraction_intensity,
};
use crate::error::{Error, Range, Result};
use crate::quadrature::adaptive::adaptive_gauss_legendre;
use crate::scatter::model::{
    Droplet, Intensities, ModelEfficiencies, ScatteringModel, check_angles,
};
use crate::scatter::size_sum::{SizeJob, SizeSum};

/// The largest order P accepted anywhere in this module. Evaluating order p costs O(p) (its
/// deviation winds ≈ 0.27 p times around the circle), so a model with P orders costs O(P²)
/// per angle; the sum Σ_{p≤P} ε_p² misses (1 − R) R^P of the energy, 1.6·10⁻¹¹ of it for
/// n = 1.333 at P = 2000.
pub const MAX_ORDER: u32 = 2000;

/// The widest caustic window, in radians (reached for x ≲ 100, where geometric optics is no
/// better than a sketch anyway).
pub const MAX_CAUSTIC_WINDOW_RAD: f64 = 0.1;

/// Valid real parts n of the index for ray optics: a drop denser than the air around it.
pub const RAY_INDEX: Range = Range {
    min: 1.0,
    max: 10.0,
    min_inclusive: false,
    max_inclusive: true,
};

mod interference;
mod moments;
mod rays;
mod sizes;
pub(crate) use sizes::Drops;

pub use interference::GeometricInterference;
pub use rays::{
    Branch, branches, deviation_rad, fold_rad, fresnel_r, order_amplitude_factor,
    rainbow_angle_rad, rainbow_h, rainbow_incidence_rad,
};
use rays::{Optics, check_order};

/// Geometric optics of a sphere as a [`ScatteringModel`] (name `geometric`).
///
/// The intensity at Θ is Σ_{p=0}^{P} Σ_branches ε_p² 𝒟 (incoherent, no interference),
/// times the chord absorption if enabled, plus [`diffraction_intensity`] on both
/// polarisations if enabled. Near a caustic each order is replaced by its average over
/// [`Geometric::caustic_window_rad`] (see the module documentation): the result is finite
/// for every Θ ∈ [0, π].
///
/// Efficiencies (exact in the ray picture, each an integral over θᵢ):
/// * q_sca = (E⊥ + E∥)/(2π) + (1 with diffraction), where E = Σ_{p≤P} ∫ I_p dΩ, i.e. exactly
///   what [`ScatteringModel::intensities`] integrates to, so the phase function built from
///   them integrates to 1;
/// * q_abs = 1 − ⟨∫ 2 cos θᵢ sin θᵢ [R + (1 − R)² T/(1 − RT)] dθᵢ⟩, the energy absorbed
///   over all internal paths (T = exp(−4kx cos θₜ) per chord; 0 without absorption);
/// * q_ext = q_sca + q_abs = 2 − f_P (with diffraction), f_P the energy that leaves in
///   orders above P ([`Geometric::truncated_fraction`], 1.1·10⁻⁴ for n = 1.333 at
///   P = 10, 1.6·10⁻¹¹ at P = 2000);
/// * g = ⟨cos Θ⟩ over the same intensities, the diffraction part taken as the Fraunhofer
///   pattern's 1 − ⟨θ²⟩/2 to θ = π, 1 − (π²/2)(J₁² − J₀J₂)(πx) ≈ 1 − 1/x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometric {
    max_order: u32,
    absorption: bool,
    diffraction: bool,
}

impl Default for Geometric {
    /// P = 10, absorption and diffraction on.
    fn default() -> Self {
        Self {
            max_order: 10,
            absorption: true,
            diffraction: true,
        }
    }
}

fn check_drop(drop: &Droplet) -> Result<f64> {
    RAY_INDEX.check("m_re", drop.m().re)
}

/// Which terms a geometric model adds to the rays' Fresnel factors, named at the call site
/// (`GeometricTerms::ALL`, `GeometricTerms::ABSORPTION_ONLY`, ...).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GeometricTerms {
    /// The absorption along each chord, exp(−4kx cos θₜ) per chord.
    pub absorption: bool,
    /// Fraunhofer diffraction on both polarisations.
    pub diffraction: bool,
}

impl GeometricTerms {
    /// Chord absorption and diffraction, what every droplet model uses.
    pub const ALL: Self = Self {
        absorption: true,
        diffraction: true,
    };
    /// Chord absorption without diffraction: the rays alone.
    pub const ABSORPTION_ONLY: Self = Self {
        absorption: true,
        diffraction: false,
    };
    /// Diffraction without chord absorption.
    pub const DIFFRACTION_ONLY: Self = Self {
        absorption: false,
        diffraction: true,
    };
    /// Neither: the Fresnel factors of the rays alone, as for a non-absorbing drop.
    pub const NONE: Self = Self {
        absorption: false,
        diffraction: false,
    };
}

impl Geometric {
    /// A model with orders 0..=`max_order` (≤ [`MAX_ORDER`]) and the given terms.
    pub fn new(max_order: u32, terms: GeometricTerms) -> Result<Self> {
        let GeometricTerms {
            absorption,
            diffraction,
        } = terms;
        if max_order > MAX_ORDER {
            return Err(Error::OutOfRange {
                name: "max_order",
                value: f64::from(max_order),
                range: Range::closed(0.0, f64::from(MAX_ORDER)),
            });
        }
        Ok(Self {
            max_order,
            absorption,
            diffraction,
        })
    }

    /// The highest order P.
    pub fn max_order(&self) -> u32 {
        self.max_order
    }

    /// Whether chords absorb.
    pub fn absorption(&self) -> bool {
        self.absorption
    }

    /// Whether diffraction is added.
    pub fn diffraction(&self) -> bool {
        self.diffraction
    }

    fn optics(&self, drop: &Droplet, p: u32) -> Result<Optics> {
        let n = check_drop(drop)?;
        check_order(p)?;
        let kx4 = if self.absorption {
            4.0 * drop.m().im * drop.x()
        } else {
            0.0
        };
        Ok(Optics::new(n, p, kx4))
    }

    /// The full width in radians of the window over which order p is averaged near its
    /// caustics: the Airy unit h_p^{1/3} x^{−2/3} of its rainbow (formula sheet §3.1, §3.3:
    /// the main Airy peak sits 1.02 units from Θ_R; 0.97° for p = 2 at x = 1000), or
    /// x^{−2/3} for orders without a rainbow; at most [`MAX_CAUSTIC_WINDOW_RAD`].
    ///
    /// Order p is averaged (instead of evaluated at the point) when Θ lies within this
    /// width of its rainbow angle, of 0 or of π; the window is [Θ − w/2, Θ + w/2] ∩ [0, π].
    /// Just outside that zone the point value exceeds the window average by ≈ 3.5% near a
    /// rainbow (the 1/√δ divergence); elsewhere they agree to O(w²).
    pub fn caustic_window_rad(&self, drop: &Droplet, p: u32) -> Result<f64> {
        let n = check_drop(drop)?;
        check_order(p)?;
        let unit = drop.x().powf(-2.0 / 3.0);
        let h = rainbow_h(n, p).unwrap_or(1.0);
        Ok((h.cbrt() * unit).min(MAX_CAUSTIC_WINDOW_RAD))
    }

    /// The intensity (perp, par) of order p at Θ in |S|²/x² units, finite everywhere: the
    /// point value Σ_branches ε² T sin θᵢ cos θᵢ/(sin Θ |dD/dθᵢ|) away from caustics, the
    /// average over [`Self::caustic_window_rad`] near them. No diffraction.
    pub fn order_intensity(&self, drop: &Droplet, p: u32, theta_rad: f64) -> Result<(f64, f64)> {
        let o = self.optics(drop, p)?;
        Range::closed(0.0, PI).check("theta_rad", theta_rad)?;
        let w = self.caustic_window_rad(drop, p)?;
        let near_rainbow = rainbow_angle_rad(o.n, p)
            .map(|tr| (theta_rad - tr).abs() < w)
            .unwrap_or(false);
        if near_rainbow || theta_rad < w || theta_rad > PI - w {
            let lo = (theta_rad - 0.5 * w).max(0.0);
            let hi = (theta_rad + 0.5 * w).min(PI);
            return self.order_intensity_averaged(drop, p, lo, hi);
        }
        Ok(o.point_intensity(theta_rad))
    }

    /// Whether order p is averaged over its caustic window at Θ (see
    /// [`Self::caustic_window_rad`]), given that window's width and the order's rainbow angle.
    pub(super) fn in_window(theta_rad: f64, w: f64, rainbow: Option<f64>) -> bool {
        rainbow.is_some_and(|tr| (theta_rad - tr).abs() < w) || theta_rad < w || theta_rad > PI - w
    }

    /// [`Self::order_intensity`] at every angle (any order, each in [0, π]), perp and par:
    /// the same values (to the last few bits), much faster. The point values come from one
    /// continuation sweep per monotone branch of D_p (see [`Self::order_intensity`]'s point
    /// formula); the window averages near caustics from one pass of bucket integrals per
    /// cluster of overlapping windows, each window the sum of the buckets it spans.
    pub fn order_intensities(
        &self,
        drop: &Droplet,
        p: u32,
        theta_rad: &[f64],
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        check_angles(theta_rad)?;
        let o = self.optics(drop, p)?;
        let w = self.caustic_window_rad(drop, p)?;
        let rainbow = rainbow_angle_rad(o.n, p).ok();
        let idx = ascending(theta_rad);
        let (windowed, points): (Vec<usize>, Vec<usize>) = idx
            .iter()
            .partition(|&&j| Self::in_window(theta_rad[j], w, rainbow));
        let mut perp = vec![0.0; theta_rad.len()];
        let mut par = vec![0.0; theta_rad.len()];
        o.sweep(theta_rad, &points, |j, r| {
            let (a, b) = o.branch_flux(r);
            let sin_theta = theta_rad[j].sin();
            perp[j] += a / sin_theta;
            par[j] += b / sin_theta;
        });
        for (k, (a, b)) in averages_around(&o, theta_rad, &windowed, w)
            .into_iter()
            .enumerate()
        {
            perp[windowed[k]] = a;
            par[windowed[k]] = b;
        }
        Ok((perp, par))
    }

    /// The point intensity (perp, par) of order p at Θ with no caustic treatment: exact
    /// geometric optics, +∞ (never NaN) exactly on a caustic and arbitrarily large near one.
    pub fn order_intensity_point(
        &self,
        drop: &Droplet,
        p: u32,
        theta_rad: f64,
    ) -> Result<(f64, f64)> {
        let o = self.optics(drop, p)?;
        Range::closed(0.0, PI).check("theta_rad", theta_rad)?;
        Ok(o.point_intensity(theta_rad))
    }

    /// The solid-angle average of the order-p intensity over θ ∈ [θ_lo, θ_hi]:
    ///
    /// ```text
    /// ⟨I⟩ = ∫ I sin Θ dΘ / ∫ sin Θ dΘ = Σ ∫ ε² T sin θᵢ cos θᵢ dθᵢ / (cos θ_lo − cos θ_hi),
    /// ```
    ///
    /// the numerator over the θᵢ whose rays land in the window (I sin Θ dΘ =
    /// ε² sin θᵢ cos θᵢ dθᵢ on each branch, so no caustic appears). Exact up to the
    /// quadrature (relative 10⁻¹³) and root finding. θ_lo < θ_hi in [0, π].
    pub fn order_intensity_averaged(
        &self,
        drop: &Droplet,
        p: u32,
        theta_lo_rad: f64,
        theta_hi_rad: f64,
    ) -> Result<(f64, f64)> {
        let o = self.optics(drop, p)?;
        check_window(theta_lo_rad, theta_hi_rad)?;
        let mut e1 = [0.0];
        let mut e2 = [0.0];
        o.accumulate(&[theta_lo_rad, theta_hi_rad], &mut e1, &mut e2);
        let solid = cos_difference(theta_lo_rad, theta_hi_rad);
        Ok((e1[0] / solid, e2[0] / solid))
    }

    /// ∫ I_p dΩ over the sphere per polarisation (a² units): 2π ∫₀^{π/2} ε_p² T sin θᵢ cos θᵢ dθᵢ.
    /// Without absorption Σ_p of it is π per polarisation.
    pub fn order_energy(&self, drop: &Droplet, p: u32) -> Result<(f64, f64)> {
        let o = self.optics(drop, p)?;
        let (a, b) = o.integrate_weight(0.0, FRAC_PI_2);
        Ok((2.0 * PI * a, 2.0 * PI * b))
    }

    /// The solid-angle mean intensity (perp, par) over each bucket [θⱼ, θⱼ₊₁] of ascending
    /// edges in [0, π], summed over orders 0..=P, plus diffraction if enabled (its bucket
    /// energy from [`diffraction_encircled_energy`]). One sweep per order: each θᵢ root of a
    /// bucket edge is found once, so the cost is O(P² + P·buckets).
    pub fn bucket_intensities(&self, drop: &Droplet, edges_rad: &[f64]) -> Result<Intensities> {
        check_edges(edges_rad)?;
        let nb = edges_rad.len() - 1;
        let parts: Result<Vec<(Vec<f64>, Vec<f64>)>> = (0..=self.max_order)
            .into_par_iter()
            .map(|p| {
                let o = self.optics(drop, p)?;
                let mut e1 = vec![0.0; nb];
                let mut e2 = vec![0.0; nb];
                o.accumulate(edges_rad, &mut e1, &mut e2);
                Ok((e1, e2))
            })
            .collect();
        let mut perp = vec![0.0; nb];
        let mut par = vec![0.0; nb];
        for (e1, e2) in parts? {
            for j in 0..nb {
                perp[j] += e1[j];
                par[j] += e2[j];
            }
        }
        let x = drop.x();
        for j in 0..nb {
            let (lo, hi) = (edges_rad[j], edges_rad[j + 1]);
            let solid = cos_difference(lo, hi);
            let d = if self.diffraction {
                (diffraction_encircled_energy(x, hi) - diffraction_encircled_energy(x, lo))
                    / (2.0 * PI)
            } else {
                0.0
            };
            perp[j] = (perp[j] + d) / solid;
            par[j] = (par[j] + d) / solid;
        }
        Ok(Intensities { perp, par })
    }

    /// The fraction of the geometric (non-diffracted) energy leaving in orders above P,
    /// averaged over polarisation: ⟨∫ 2 sin θᵢ cos θᵢ (1 − R) R^P T^{P+1}/(1 − RT) dθᵢ⟩ —
    /// (1 − R)R^P per polarisation without absorption.
    pub fn truncated_fraction(&self, drop: &Droplet) -> Result<f64> {
        let m = self.moments(drop)?;
        Ok(((m.all.0 - m.upto.0) + (m.all.1 - m.upto.1)) / (2.0 * PI))
    }

    /// The energy and cosine moments of orders 0..=P (see [`moments`]).
    fn moments(&self, drop: &Droplet) -> Result<moments::Moments> {
        Ok(moments::moments(&self.optics(drop, 0)?, self.max_order))
    }

    /// (Σ over all orders, Σ over p ≤ P) of ∫ I dΩ per polarisation, from the closed form
    /// Σ_{p=0}^{P} ε_p² T^p = R + (1 − R)² T (1 − (RT)^P)/(1 − RT), by adaptive quadrature:
    /// the reference for [`moments`].
    #[cfg(test)]
    fn energy_sums(&self, drop: &Droplet) -> Result<((f64, f64), (f64, f64))> {
        let o = self.optics(drop, 0)?;
        let big_p = self.max_order;
        let f = |ti: f64| -> (f64, f64, f64, f64) {
            let fr = rays::Fresnel::at(o.n, ti);
            let ct = (1.0 - (ti.sin() / o.n).powi(2)).max(0.0).sqrt();
            let tau = o.kx4 * ct; // attenuation exponent of one chord
            let t = (-tau).exp();
            let one = |r: f64, omr: f64| -> (f64, f64) {
                let rr = r * r;
                // 1 − RT = (1 − T) + T(1 − R), without cancellation.
                let q = -(-tau).exp_m1() + t * omr;
                if q <= 0.0 {
                    return (1.0, 1.0);
                }
                let all = rr + omr * omr * t / q;
                let upto = if big_p == 0 {
                    rr
                } else {
                    let rt_p = (f64::from(big_p) * (-q).ln_1p()).exp();
                    rr + omr * omr * t * (1.0 - rt_p) / q
                };
                (all, upto)
            };
            let (a1, u1) = one(fr.r_perp, fr.t_perp);
            let (a2, u2) = one(fr.r_par, fr.t_par);
            let (s, c) = ti.sin_cos();
            let sc = s * c.max(0.0);
            (a1 * sc, u1 * sc, a2 * sc, u2 * sc)
        };
        let ga = |t: f64| {
            let v = f(t);
            (v.0, v.2)
        };
        let gu = |t: f64| {
            let v = f(t);
            (v.1, v.3)
        };
        // Split toward grazing: (1 − R)R^P concentrates there.
        let mut all = (0.0, 0.0);
        let mut upto = (0.0, 0.0);
        let mut lo = 0.0;
        let mut gap = FRAC_PI_2 * 0.5;
        while gap > 1e-13 {
            let hi = FRAC_PI_2 - gap;
            let a = adaptive_gauss_legendre(&ga, lo, hi, 1e-18);
            let u = adaptive_gauss_legendre(&gu, lo, hi, 1e-18);
            all = (all.0 + a.0, all.1 + a.1);
            upto = (upto.0 + u.0, upto.1 + u.1);
            lo = hi;
            gap *= 0.5;
        }
        let a = adaptive_gauss_legendre(&ga, lo, FRAC_PI_2, 1e-18);
        let u = adaptive_gauss_legendre(&gu, lo, FRAC_PI_2, 1e-18);
        all = (all.0 + a.0, all.1 + a.1);
        upto = (upto.0 + u.0, upto.1 + u.1);
        let s = 2.0 * PI;
        Ok(((s * all.0, s * all.1), (s * upto.0, s * upto.1)))
    }

    /// Σ_{p≤P} ∫ cos Θ I_p dΩ per polarisation, cos Θ = cos D_p(θᵢ), by adaptive quadrature
    /// per order: the reference for [`moments`].
    #[cfg(test)]
    fn cosine_moment(&self, drop: &Droplet) -> Result<(f64, f64)> {
        let mut acc = (0.0, 0.0);
        for p in 0..=self.max_order {
            let o = self.optics(drop, p)?;
            let f = |ti: f64| {
                let (a, b) = o.weight(ti);
                let c = o.deviation(ti).cos();
                (a * c, b * c)
            };
            // Absolute tolerance: the parts of high orders away from grazing are negligible
            // on the scale of the total (≈ 1/2) and need not be resolved.
            let r = integrate_toward_grazing(&f, 0.0, FRAC_PI_2, 1e-16);
            acc = (acc.0 + 2.0 * PI * r.0, acc.1 + 2.0 * PI * r.1);
        }
        Ok(acc)
    }
}

/// ∫ f over [a, b] ⊂ [0, π/2], split geometrically toward π/2 (where the energy of high
/// orders concentrates), each piece by [`adaptive_gauss_legendre`] with absolute tolerance `abs_tol`
/// per unit length.
fn integrate_toward_grazing(
    f: &impl Fn(f64) -> (f64, f64),
    a: f64,
    b: f64,
    abs_tol: f64,
) -> (f64, f64) {
    let mut acc = (0.0, 0.0);
    let mut lo = a;
    let mut gap = (FRAC_PI_2 - a) * 0.5;
    while gap > 1e-13 {
        let hi = FRAC_PI_2 - gap;
        if hi > lo && hi < b {
            let r = adaptive_gauss_legendre(f, lo, hi, abs_tol);
            acc.0 += r.0;
            acc.1 += r.1;
            lo = hi;
        }
        gap *= 0.5;
    }
    let r = adaptive_gauss_legendre(f, lo, b, abs_tol);
    (acc.0 + r.0, acc.1 + r.1)
}

/// The indices of `theta` in ascending order of angle (ties in index order).
fn ascending(theta: &[f64]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..theta.len()).collect();
    if theta.windows(2).any(|w| w[1] < w[0]) {
        idx.sort_by(|&a, &b| theta[a].total_cmp(&theta[b]));
    }
    idx
}

/// [`window_averages`] over the windows of width `w` centred on the angles `theta[j]` for
/// the indices `idx` (in ascending order of angle), clipped to [0, π].
fn averages_around(o: &Optics, theta: &[f64], idx: &[usize], w: f64) -> Vec<(f64, f64)> {
    let windows: Vec<(f64, f64)> = idx
        .iter()
        .map(|&j| {
            let t = theta[j];
            ((t - 0.5 * w).max(0.0), (t + 0.5 * w).min(PI))
        })
        .collect();
    window_averages(o, &windows)
}

/// The solid-angle mean intensity of one order over each window [lo, hi] (windows in
/// ascending order of lo and of hi, lo < hi): [`Geometric::order_intensity_averaged`] for
/// each, computed once per cluster of overlapping windows as bucket integrals between all
/// their edges ([`Optics::sweep_buckets`]), each window the sum of its buckets.
fn window_averages(o: &Optics, windows: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(windows.len());
    let mut start = 0;
    while start < windows.len() {
        let mut end = start + 1;
        let mut reach = windows[start].1;
        while end < windows.len() && windows[end].0 < reach {
            reach = reach.max(windows[end].1);
            end += 1;
        }
        let cluster = &windows[start..end];
        let mut edges: Vec<f64> = cluster.iter().flat_map(|&(a, b)| [a, b]).collect();
        edges.sort_by(|a, b| a.total_cmp(b));
        edges.dedup();
        let nb = edges.len() - 1;
        let mut e1 = vec![0.0; nb];
        let mut e2 = vec![0.0; nb];
        o.sweep_buckets(&edges, &mut e1, &mut e2);
        for &(lo, hi) in cluster {
            let i0 = edges.partition_point(|&e| e < lo);
            let i1 = edges.partition_point(|&e| e < hi);
            let (mut a, mut b) = (0.0, 0.0);
            for i in i0..i1 {
                a += e1[i];
                b += e2[i];
            }
            let solid = cos_difference(lo, hi);
            out.push((a / solid, b / solid));
        }
        start = end;
    }
    out
}

/// cos lo − cos hi = 2 sin((hi + lo)/2) sin((hi − lo)/2), without cancellation; times 2π
/// it is the solid angle of the zone [lo, hi].
pub(crate) fn cos_difference(lo: f64, hi: f64) -> f64 {
    2.0 * (0.5 * (hi + lo)).sin() * (0.5 * (hi - lo)).sin()
}

fn check_window(lo: f64, hi: f64) -> Result<()> {
    Range::closed(0.0, PI).check("theta_lo_rad", lo)?;
    Range::closed(0.0, PI).check("theta_hi_rad", hi)?;
    if hi <= lo {
        return Err(Error::InvalidInput {
            name: "theta_hi_rad",
            reason: format!("the window needs theta_lo_rad < theta_hi_rad, got [{lo}, {hi}]"),
        });
    }
    Ok(())
}

fn check_edges(edges: &[f64]) -> Result<()> {
    if edges.len() < 2 {
        return Err(Error::InvalidInput {
            name: "edges_rad",
            reason: format!("need at least 2 edges, got {}", edges.len()),
        });
    }
    for &e in edges {
        Range::closed(0.0, PI).check("edges_rad", e)?;
    }
    if edges.windows(2).any(|w| w[1] <= w[0]) {
        return Err(Error::InvalidInput {
            name: "edges_rad",
            reason: "edges must be strictly ascending".into(),
        });
    }
    Ok(())
}

fn efficiencies_common(model: &Geometric, drop: &Droplet) -> Result<ModelEfficiencies> {
    check_drop(drop)?;
    Ok(efficiencies_from(model, drop, &model.moments(drop)?))
}

/// The efficiencies of `drop` from its moments.
fn efficiencies_from(model: &Geometric, drop: &Droplet, m: &moments::Moments) -> ModelEfficiencies {
    let (all, upto) = (m.all, m.upto);
    let q_geo = (upto.0 + upto.1) / (2.0 * PI);
    let q_abs = if model.absorption && drop.m().im > 0.0 {
        (1.0 - (all.0 + all.1) / (2.0 * PI)).max(0.0)
    } else {
        0.0
    };
    let q_diff = if model.diffraction { 1.0 } else { 0.0 };
    let q_sca = q_geo + q_diff;
    let (c1, c2) = m.cosine;
    let cos_geo = (c1 + c2) / (2.0 * PI);
    let cos_diff = if model.diffraction {
        diffraction_mean_cosine(drop.x())
    } else {
        0.0
    };
    let g = if q_sca > 0.0 {
        Some((cos_geo + cos_diff) / q_sca)
    } else {
        None
    };
    ModelEfficiencies {
        q_ext: Some(q_sca + q_abs),
        q_sca: Some(q_sca),
        q_abs: Some(q_abs),
        g,
    }
}

impl ScatteringModel for Geometric {
    fn name(&self) -> String {
        "geometric".into()
    }

    fn intensities(&self, drop: &Droplet, theta_rad: &[f64]) -> Result<Intensities> {
        check_angles(theta_rad)?;
        check_drop(drop)?;
        let x = drop.x();
        let orders: Result<Vec<(Vec<f64>, Vec<f64>)>> = (0..=self.max_order)
            .into_par_iter()
            .map(|p| self.order_intensities(drop, p, theta_rad))
            .collect();
        let orders = orders?;
        let diffraction: Vec<f64> = if self.diffraction {
            theta_rad
                .par_iter()
                .map(|&t| diffraction_intensity(x, t))
                .collect()
        } else {
            vec![0.0; theta_rad.len()]
        };
        // Summed in order p = 0, 1, ..., P at each angle, as order_intensity would be.
        let mut perp = vec![0.0; theta_rad.len()];
        let mut par = vec![0.0; theta_rad.len()];
        for (a, b) in &orders {
            for j in 0..theta_rad.len() {
                perp[j] += a[j];
                par[j] += b[j];
            }
        }
        for j in 0..theta_rad.len() {
            perp[j] += diffraction[j];
            par[j] += diffraction[j];
        }
        Ok(Intensities { perp, par })
    }

    fn efficiencies(&self, drop: &Droplet) -> Result<ModelEfficiencies> {
        efficiencies_common(self, drop)
    }

    /// The ray branches once for every radius (module `sizes`): Σ w a² I over the radii
    /// equal to the per-radius sum to rounding (tested against it).
    fn size_sum(&self, job: &SizeJob) -> Result<SizeSum> {
        let drops = sizes::Drops::new(job)?;
        check_drop(&drops.drops[0])?;
        let orders: Vec<u32> = (0..=self.max_order).collect();
        self.geometric_size_sum(&drops, job.theta_rad, &orders, true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64;

    /// The all-orders fixed quadrature of [`moments`] against the adaptive quadrature per
    /// order it replaced (each to 10⁻¹³ relative or 10⁻¹⁸ absolute per unit θᵢ): orders 0 to
    /// 400, weak to strong absorption (4kx from 0 to 4), n from 1.2 to 2.5. Two quadratures
    /// each good to 10⁻¹³ relative differ by less than 10⁻¹² of the total energy (π per
    /// polarisation); measured: 1.2·10⁻¹⁴ at most.
    #[test]
    fn all_order_moments_match_the_adaptive_reference() {
        for (x, m) in [
            (6000.0, Complex64::new(1.3335, 2e-9)),
            (1000.0, Complex64::new(1.333, 1e-3)),
            (100.0, Complex64::new(1.2, 0.0)),
            (3000.0, Complex64::new(2.5, 1e-5)),
        ] {
            let drop = Droplet::new(x * 0.55 / (2.0 * PI), 550.0, m).unwrap();
            for p in [0, 1, 2, 3, 10, 40, 400] {
                let g = Geometric::new(p, GeometricTerms::ALL).unwrap();
                let fast = g.moments(&drop).unwrap();
                let (all, upto) = g.energy_sums(&drop).unwrap();
                let cos = g.cosine_moment(&drop).unwrap();
                for (name, a, b) in [
                    ("all perp", fast.all.0, all.0),
                    ("all par", fast.all.1, all.1),
                    ("upto perp", fast.upto.0, upto.0),
                    ("upto par", fast.upto.1, upto.1),
                    ("cos perp", fast.cosine.0, cos.0),
                    ("cos par", fast.cosine.1, cos.1),
                ] {
                    assert!(
                        (a - b).abs() <= 1e-12 * PI,
                        "x {x} m {m} P {p} {name}: fast {a} reference {b}"
                    );
                }
            }
        }
    }
}
