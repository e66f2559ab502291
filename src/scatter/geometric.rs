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

use num_complex::Complex64;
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

fn check_order(p: u32) -> Result<()> {
    if p > MAX_ORDER {
        return Err(Error::OutOfRange {
            name: "p",
            value: f64::from(p),
            range: Range::closed(0.0, f64::from(MAX_ORDER)),
        });
    }
    Ok(())
}

fn check_incidence(theta_i_rad: f64) -> Result<f64> {
    Range::closed(0.0, FRAC_PI_2).check("theta_i_rad", theta_i_rad)
}

/// The scattering angle Θ_R in radians of the order-p rainbow (p = 2 primary, 3 secondary)
/// for a real relative index n in (1, p).
pub fn rainbow_angle_rad(n: f64, p: u32) -> Result<f64> {
    let theta_i = rainbow_incidence_rad(n, p)?;
    let o = Optics::new(n, p, 0.0);
    Ok(fold_rad(o.deviation(theta_i)))
}

/// The incidence angle θᵢ,R in radians of the ray of minimum deviation of order p (the
/// rainbow ray), cos²θᵢ,R = (n² − 1)/(p² − 1) (formula sheet §2.2), for n in (1, p).
///
/// Its refraction angle is θₜ,R = arcsin(sin θᵢ,R / n), with n cos θₜ,R = p cos θᵢ,R.
pub fn rainbow_incidence_rad(n: f64, p: u32) -> Result<f64> {
    if p < 2 {
        return Err(Error::InvalidInput {
            name: "p",
            reason: format!("rainbows need p >= 2, got {p}"),
        });
    }
    check_order(p)?;
    let pf = f64::from(p);
    Range {
        min: 1.0,
        max: pf,
        min_inclusive: false,
        max_inclusive: false,
    }
    .check("n", n)?;
    Ok(((n * n - 1.0) / (pf * pf - 1.0)).sqrt().acos())
}

/// Van de Hulst's h = D''_R / (2 cos²θᵢ,R) = ((p² − 1)²/p²) √(p² − n²)/(n² − 1)^{3/2} of the
/// cubic rainbow wavefront (formula sheet §3.1): 4.8521 for p = 2 and 27.6612 for p = 3 at
/// n = 1.334683. The Airy angular unit of the bow is h^{1/3} x^{−2/3} rad.
pub fn rainbow_h(n: f64, p: u32) -> Result<f64> {
    rainbow_incidence_rad(n, p)?;
    let pf = f64::from(p);
    let p2 = pf * pf;
    Ok((p2 - 1.0).powi(2) / p2 * (p2 - n * n).sqrt() / (n * n - 1.0).powf(1.5))
}

/// The deviation D_p(θᵢ) = 2θᵢ − 2pθₜ + (p − 1)π in radians (formula sheet §2.1), unreduced.
pub fn deviation_rad(n: f64, p: u32, theta_i_rad: f64) -> Result<f64> {
    RAY_INDEX.check("n", n)?;
    check_order(p)?;
    check_incidence(theta_i_rad)?;
    Ok(Optics::new(n, p, 0.0).deviation(theta_i_rad))
}

/// The scattering angle Θ ∈ [0, π] reached by a deviation D (radians): D reduced modulo 2π
/// and folded, Θ = arccos(cos D), computed without the loss of digits of arccos near 0, π.
pub fn fold_rad(deviation_rad: f64) -> f64 {
    let r = deviation_rad.rem_euclid(2.0 * PI);
    if r <= PI { r } else { 2.0 * PI - r }
}

/// The Fresnel amplitude reflection coefficients (r⊥, r∥) of the outer surface, air → drop,
/// at incidence θᵢ (formula sheet §2.3):
///
/// ```text
/// r⊥ = (cos θᵢ − n cos θₜ)/(cos θᵢ + n cos θₜ),   r∥ = (n cos θᵢ − cos θₜ)/(n cos θᵢ + cos θₜ).
/// ```
///
/// ⊥ is TE (S₁), ∥ is TM (S₂), in the convention p̂ = ŝ × k̂ for every wave, so that at
/// normal incidence r∥ = −r⊥ = (n − 1)/(n + 1), matching S₂(π) = −S₁(π) of Bohren & Huffman.
/// At the inner surface the coefficient is −r, and t t′ = 1 − r².
pub fn fresnel_r(n: f64, theta_i_rad: f64) -> Result<(f64, f64)> {
    RAY_INDEX.check("n", n)?;
    check_incidence(theta_i_rad)?;
    let f = Fresnel::at(n, theta_i_rad);
    Ok((f.r_perp, f.r_par))
}

/// Van de Hulst's amplitude factors (ε⊥, ε∥) of order p at incidence θᵢ (formula sheet §2.3):
/// ε₀ = r, ε_p = (1 − r²)(−r)^{p−1} for p ≥ 1; Σ_p ε_p² = 1 for each polarisation.
pub fn order_amplitude_factor(n: f64, p: u32, theta_i_rad: f64) -> Result<(f64, f64)> {
    RAY_INDEX.check("n", n)?;
    check_order(p)?;
    check_incidence(theta_i_rad)?;
    let f = Fresnel::at(n, theta_i_rad);
    Ok((f.eps(p, true), f.eps(p, false)))
}

/// One geometric ray of order p reaching a scattering angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Branch {
    /// Incidence angle θᵢ in radians.
    pub theta_i_rad: f64,
    /// Refraction angle θₜ in radians.
    pub theta_t_rad: f64,
    /// The unreduced deviation D_p(θᵢ) in radians.
    pub deviation_rad: f64,
    /// dD_p/dθᵢ (zero at the rainbow ray).
    pub d_deviation: f64,
}

/// Every branch θᵢ ∈ [0, π/2] of order p whose folded deviation equals Θ.
///
/// D_p is monotone on [0, θᵢ,R] and on [θᵢ,R, π/2] (dD/dθᵢ = 2 − 2p cos θᵢ/(n cos θₜ) is
/// increasing in θᵢ, so it has at most one zero, the rainbow ray, which exists for
/// 2 ≤ p, n < p). On each piece every D = 2πk ± Θ inside its range is one branch, found by
/// Newton's method safeguarded by bisection to the last bits of θᵢ (|Δθᵢ| ≲ 10⁻¹⁵). Order
/// p has about 0.27 p branches per angle at large p. A root on the rainbow ray itself is
/// reported once per piece, i.e. twice.
pub fn branches(n: f64, p: u32, theta_rad: f64) -> Result<Vec<Branch>> {
    RAY_INDEX.check("n", n)?;
    check_order(p)?;
    Range::closed(0.0, PI).check("theta_rad", theta_rad)?;
    let o = Optics::new(n, p, 0.0);
    let mut out = Vec::new();
    o.for_each_branch(theta_rad, |ti| {
        out.push(Branch {
            theta_i_rad: ti,
            theta_t_rad: o.theta_t(ti),
            deviation_rad: o.deviation(ti),
            d_deviation: o.d_deviation(ti),
        })
    });
    Ok(out)
}

/// Fresnel coefficients at one incidence angle.
#[derive(Debug, Clone, Copy)]
struct Fresnel {
    r_perp: f64,
    r_par: f64,
    /// 1 − r⊥², computed without cancellation.
    t_perp: f64,
    /// 1 − r∥², computed without cancellation.
    t_par: f64,
}

impl Fresnel {
    fn at(n: f64, theta_i: f64) -> Self {
        let (s, ci) = theta_i.sin_cos();
        let ci = ci.max(0.0);
        // n cos θₜ = √(n² − sin²θᵢ) and cos θₜ.
        let nct = (n * n - s * s).max(0.0).sqrt();
        let ct = nct / n;
        let dp = ci + nct;
        let dq = n * ci + ct;
        Self {
            r_perp: (ci - nct) / dp,
            r_par: (n * ci - ct) / dq,
            t_perp: 4.0 * ci * nct / (dp * dp),
            t_par: 4.0 * n * ci * ct / (dq * dq),
        }
    }

    fn eps(&self, p: u32, perp: bool) -> f64 {
        let (r, t) = if perp {
            (self.r_perp, self.t_perp)
        } else {
            (self.r_par, self.t_par)
        };
        if p == 0 { r } else { t * powi_u(-r, p - 1) }
    }
}

fn powi_u(b: f64, e: u32) -> f64 {
    // e ≤ MAX_ORDER fits i32.
    b.powi(e as i32)
}

/// The ray optics of one order: index, order and absorption per chord.
#[derive(Debug, Clone, Copy)]
struct Optics {
    n: f64,
    p: u32,
    /// 4 k x: the intensity attenuation exponent per unit cos θₜ of one chord (0: none).
    kx4: f64,
}

impl Optics {
    fn new(n: f64, p: u32, kx4: f64) -> Self {
        Self { n, p, kx4 }
    }

    fn theta_t(&self, ti: f64) -> f64 {
        (ti.sin() / self.n).min(1.0).asin()
    }

    fn deviation(&self, ti: f64) -> f64 {
        let pf = f64::from(self.p);
        2.0 * ti - 2.0 * pf * self.theta_t(ti) + (pf - 1.0) * PI
    }

    /// cos θᵢ / (n cos θₜ) = dθₜ/dθᵢ.
    fn g(&self, ti: f64) -> f64 {
        let (s, c) = ti.sin_cos();
        c.max(0.0) / (self.n * self.n - s * s).sqrt()
    }

    fn d_deviation(&self, ti: f64) -> f64 {
        2.0 - 2.0 * f64::from(self.p) * self.g(ti)
    }

    /// The monotone pieces of D_p in θᵢ: split at the rainbow ray if there is one.
    fn pieces(&self) -> ([(f64, f64); 2], usize) {
        let pf = f64::from(self.p);
        if self.p >= 2 && self.n < pf {
            let tr = ((self.n * self.n - 1.0) / (pf * pf - 1.0)).sqrt().acos();
            ([(0.0, tr), (tr, FRAC_PI_2)], 2)
        } else {
            ([(0.0, FRAC_PI_2), (0.0, 0.0)], 1)
        }
    }

    /// The θᵢ in [u, v] (D monotone there) with D(θᵢ) = target, D(u) = du, D(v) = dv.
    fn solve(&self, u: f64, v: f64, du: f64, dv: f64, target: f64) -> f64 {
        if target == du {
            return u;
        }
        if target == dv {
            return v;
        }
        let inc = dv > du;
        let (mut lo, mut hi) = (u, v);
        let mut x = u + (target - du) / (dv - du) * (v - u);
        if !(x > lo && x < hi) {
            x = 0.5 * (lo + hi);
        }
        for _ in 0..200 {
            let g = self.deviation(x) - target;
            if g == 0.0 {
                return x;
            }
            if (g < 0.0) == inc {
                lo = x;
            } else {
                hi = x;
            }
            let dg = self.d_deviation(x);
            let mut xn = x - g / dg;
            if !(xn > lo && xn < hi) {
                xn = 0.5 * (lo + hi);
            }
            if (xn - x).abs() <= 4.0 * f64::EPSILON * x.abs().max(1e-3) || hi - lo <= 1e-16 {
                return xn;
            }
            x = xn;
        }
        x
    }

    /// Calls `f(θᵢ)` for every branch reaching the folded angle Θ.
    fn for_each_branch(&self, theta: f64, mut f: impl FnMut(f64)) {
        let (pieces, np) = self.pieces();
        for &(u, v) in &pieces[..np] {
            let (du, dv) = (self.deviation(u), self.deviation(v));
            let (dmin, dmax) = (du.min(dv), du.max(dv));
            let k_lo = ((dmin - PI) / (2.0 * PI)).floor() as i64;
            let k_hi = ((dmax + PI) / (2.0 * PI)).ceil() as i64;
            for k in k_lo..=k_hi {
                let base = 2.0 * PI * k as f64;
                let plus = base + theta;
                if plus >= dmin && plus <= dmax {
                    f(self.solve(u, v, du, dv, plus));
                }
                // Θ = 0 and Θ = π give one D per k, not two.
                if theta > 0.0 && theta < PI {
                    let minus = base - theta;
                    if minus >= dmin && minus <= dmax {
                        f(self.solve(u, v, du, dv, minus));
                    }
                }
            }
        }
    }

    /// ε⊥², ε∥² times the absorption of p chords, at θᵢ.
    fn eps2(&self, ti: f64) -> (f64, f64) {
        let fr = Fresnel::at(self.n, ti);
        let (a, b) = (fr.eps(self.p, true), fr.eps(self.p, false));
        let t = self.attenuation(ti);
        (a * a * t, b * b * t)
    }

    /// exp(−4 k x p cos θₜ).
    fn attenuation(&self, ti: f64) -> f64 {
        if self.kx4 == 0.0 || self.p == 0 {
            1.0
        } else {
            let ct = (1.0 - (ti.sin() / self.n).powi(2)).max(0.0).sqrt();
            (-self.kx4 * f64::from(self.p) * ct).exp()
        }
    }

    /// The energy density in θᵢ: ε² T sin θᵢ cos θᵢ (per polarisation); 2π times its
    /// integral over θᵢ is ∫ I dΩ over the angles those rays reach.
    fn weight(&self, ti: f64) -> (f64, f64) {
        let (e1, e2) = self.eps2(ti);
        let (s, c) = ti.sin_cos();
        let sc = s * c.max(0.0);
        (e1 * sc, e2 * sc)
    }

    /// The point intensity (perp, par) at Θ, summed over branches; +∞ at a caustic.
    fn point_intensity(&self, theta: f64) -> (f64, f64) {
        let sin_theta = theta.sin();
        let mut acc = (0.0, 0.0);
        self.for_each_branch(theta, |ti| {
            let dd = self.d_deviation(ti).abs();
            let (e1, e2) = self.eps2(ti);
            let ratio = if ti == 0.0 {
                // The central ray at Θ = 0 or π: sin θᵢ / sin Θ → 1/|D'(0)|.
                if dd > 0.0 {
                    1.0 / (dd * dd)
                } else {
                    f64::INFINITY
                }
            } else {
                let den = sin_theta * dd;
                if den > 0.0 {
                    ti.sin() * ti.cos().max(0.0) / den
                } else {
                    f64::INFINITY
                }
            };
            acc.0 += if e1 == 0.0 { 0.0 } else { e1 * ratio };
            acc.1 += if e2 == 0.0 { 0.0 } else { e2 * ratio };
        });
        acc
    }

    /// Adds, for each bucket [edges[j], edges[j+1]] of folded Θ (ascending edges in
    /// [0, π]), ∫ ε² T sin θᵢ cos θᵢ dθᵢ over the θᵢ whose rays land in it.
    fn accumulate(&self, edges: &[f64], perp: &mut [f64], par: &mut [f64]) {
        let (pieces, np) = self.pieces();
        let (e_lo, e_hi) = (edges[0], edges[edges.len() - 1]);
        let mut pts: Vec<f64> = Vec::new();
        for &(u, v) in &pieces[..np] {
            let (du, dv) = (self.deviation(u), self.deviation(v));
            let (dmin, dmax) = (du.min(dv), du.max(dv));
            // Sub-pieces between the multiples of π inside (dmin, dmax).
            let k0 = (dmin / PI).floor() as i64;
            let k1 = (dmax / PI).ceil() as i64;
            for k in k0..k1 {
                let a = (k as f64 * PI).max(dmin);
                let b = ((k + 1) as f64 * PI).min(dmax);
                if b <= a {
                    continue;
                }
                // Folded Θ = D − kπ (k even) or (k + 1)π − D (k odd).
                let even = k.rem_euclid(2) == 0;
                let to_d = |th: f64| {
                    if even {
                        k as f64 * PI + th
                    } else {
                        (k + 1) as f64 * PI - th
                    }
                };
                let (th_min, th_max) = if even {
                    (a - k as f64 * PI, b - k as f64 * PI)
                } else {
                    ((k + 1) as f64 * PI - b, (k + 1) as f64 * PI - a)
                };
                let lo = th_min.max(e_lo);
                let hi = th_max.min(e_hi);
                if hi <= lo {
                    continue;
                }
                // θᵢ at the sub-piece ends and at every edge inside.
                pts.clear();
                let ta = self.solve(u, v, du, dv, to_d(lo));
                let tb = self.solve(u, v, du, dv, to_d(hi));
                pts.push(ta);
                pts.push(tb);
                let j0 = edges.partition_point(|&e| e <= lo);
                let j1 = edges.partition_point(|&e| e < hi);
                for &e in &edges[j0..j1] {
                    pts.push(self.solve(u, v, du, dv, to_d(e)));
                }
                pts.sort_by(|a, b| a.total_cmp(b));
                for w in pts.windows(2) {
                    let (t0, t1) = (w[0], w[1]);
                    if t1 <= t0 {
                        continue;
                    }
                    let mid = 0.5 * (t0 + t1);
                    let th_mid = fold_rad(self.deviation(mid));
                    let j = edges.partition_point(|&e| e <= th_mid);
                    if j == 0 || j >= edges.len() {
                        continue;
                    }
                    let (i1, i2) = self.integrate_weight(t0, t1);
                    perp[j - 1] += i1;
                    par[j - 1] += i2;
                }
            }
        }
    }

    /// ∫ weight dθᵢ over [a, b], adaptive Gauss–Legendre; for p ≥ 4 the interval is first
    /// split geometrically toward grazing incidence, where R^{p−1} concentrates the energy
    /// of high orders in a layer of width ~1/p.
    fn integrate_weight(&self, a: f64, b: f64) -> (f64, f64) {
        let f = |t: f64| self.weight(t);
        if self.p < 4 || FRAC_PI_2 - b > 0.25 {
            return adaptive_gauss_legendre(&f, a, b, 1e-18);
        }
        integrate_toward_grazing(&f, a, b, 1e-18)
    }
}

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
        let (all, upto) = self.energy_sums(drop)?;
        Ok(((all.0 - upto.0) + (all.1 - upto.1)) / (2.0 * PI))
    }

    /// (Σ over all orders, Σ over p ≤ P) of ∫ I dΩ per polarisation, from the closed form
    /// Σ_{p=0}^{P} ε_p² T^p = R + (1 − R)² T (1 − (RT)^P)/(1 − RT).
    fn energy_sums(&self, drop: &Droplet) -> Result<((f64, f64), (f64, f64))> {
        let o = self.optics(drop, 0)?;
        let big_p = self.max_order;
        let f = |ti: f64| -> (f64, f64, f64, f64) {
            let fr = Fresnel::at(o.n, ti);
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

    /// Σ_{p≤P} ∫ cos Θ I_p dΩ per polarisation, cos Θ = cos D_p(θᵢ).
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
    let (all, upto) = model.energy_sums(drop)?;
    let q_geo = (upto.0 + upto.1) / (2.0 * PI);
    let q_abs = if model.absorption && drop.m().im > 0.0 {
        (1.0 - (all.0 + all.1) / (2.0 * PI)).max(0.0)
    } else {
        0.0
    };
    let q_diff = if model.diffraction { 1.0 } else { 0.0 };
    let q_sca = q_geo + q_diff;
    let (c1, c2) = model.cosine_moment(drop)?;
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
    Ok(ModelEfficiencies {
        q_ext: Some(q_sca + q_abs),
        q_sca: Some(q_sca),
        q_abs: Some(q_abs),
        g,
    })
}

impl ScatteringModel for Geometric {
    fn name(&self) -> String {
        "geometric".into()
    }

    fn intensities(&self, drop: &Droplet, theta_rad: &[f64]) -> Result<Intensities> {
        check_angles(theta_rad)?;
        check_drop(drop)?;
        let x = drop.x();
        let vals: Result<Vec<(f64, f64)>> = theta_rad
            .par_iter()
            .map(|&t| {
                let mut acc = (0.0, 0.0);
                for p in 0..=self.max_order {
                    let (a, b) = self.order_intensity(drop, p, t)?;
                    acc.0 += a;
                    acc.1 += b;
                }
                if self.diffraction {
                    let d = diffraction_intensity(x, t);
                    acc.0 += d;
                    acc.1 += d;
                }
                Ok(acc)
            })
            .collect();
        Ok(Intensities::from_pairs(&vals?))
    }

    fn efficiencies(&self, drop: &Droplet) -> Result<ModelEfficiencies> {
        efficiencies_common(self, drop)
    }
}

/// Ray optics with interference, a [`ScatteringModel`] (name `geometric-interference`).
///
/// Each branch j of each order p ≤ P contributes the complex amplitude (Bohren & Huffman
/// convention, e^{−iωt}, scattered field e^{ikr}/(−ikr) S)
///
/// ```text
/// S_j = −i x ε_j √(𝒟_j T_j) e^{iΦ_j} (−i)^{N_j},   Φ_j = 2x (p n cos θₜ − cos θᵢ),
/// ```
///
/// * Φ is the optical path of the ray relative to a ray scattered at the centre of the
///   drop (phase k z at the entry point z = −a cos θᵢ, n k 2a cos θₜ per chord, −k û·Q at
///   the exit point Q, û·Q = a cos θᵢ): van de Hulst's σ = 2x(sin τ − pn sin τ′) in his
///   glancing angles τ = π/2 − θᵢ, τ′ = π/2 − θₜ, i.e. σ = 2x(cos θᵢ − pn cos θₜ), with the
///   sign of the e^{−iωt} convention, Φ = −σ (§12.3; formula sheet §2.4). The p = 0 ray
///   has no chord: Φ = −2x cos θᵢ, and its reflection phase is the sign of ε₀ = r.
/// * The −i turns the ray's far field √(dσ/dΩ) e^{iΦ}/r into S (S = −ikr E e^{−ikr}).
/// * N_j counts the focal lines the ray crosses, each a phase −π/2 (the Gouy shift in
///   e^{−iωt}; from 2-D stationary phase of the exit wavefront). Derived here:
///   in the plane of incidence the neighbouring rays cross once per chord except the chord
///   where β′_k = 1 − 2k dθₜ/dθᵢ changes sign, plus once after exit if 0 < D′ < 1, which
///   sums to N_m = p for D′ > 0 and p − 1 for D′ < 0 (p ≥ 1; N_m = 0 for p = 0). The
///   sagittal focal line is the axis: N_s is the number of sign changes of the ray's
///   distance from the axis along its path (entry, the p vertices β_k = θᵢ + k(π − 2θₜ),
///   then −sin D at infinity). For p = 2 the branch θᵢ > θᵢ,R gets one −π/2 more than the
///   other, the rule the formula sheet §2.4 found against Debye (its +π/2 is the complex
///   conjugate convention).
/// * ε carries its sign (r < 0 for ⊥ at the outer surface); the ⊥ and ∥ bases are
///   ŝ = e_⊥ and p̂ = ŝ × k̂ = e_θ for every ray in the scattering plane, so rays exiting
///   on either side of the axis add without extra signs.
/// * T_j = exp(−4kx p cos θₜ) is the chord absorption, applied as √T to the amplitude.
///
/// Diffraction ([`diffraction_amplitude`], real) is added coherently to both S₁ and S₂ at
/// every angle if enabled: near forward it interferes with p = 1 as it should (against Mie
/// at x = 1000, m = 1.333, 0.2–5°, the log-rms ratio is 0.50 coherent and 0.90 with the
/// diffraction added incoherently); at large angles the Fraunhofer tail is weak (< 1% of
/// the intensity for x ≥ 1000) but its ripple is not in the sphere's true pattern (see
/// [`diffraction_intensity`]; at 10–20° it costs 0.12 against 0.10 without diffraction).
///
/// Near a caustic of order p (within [`Geometric::caustic_window_rad`] of its rainbow, of 0
/// or of π) the stationary-phase amplitude is invalid; that order is then added
/// incoherently as its window-averaged intensity, so every value is finite. Far from
/// caustics, averaged over many fringes, the intensity equals [`Geometric`]'s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GeometricInterference {
    geometric: Geometric,
}

impl GeometricInterference {
    /// Orders 0..=`max_order` and the given terms.
    pub fn new(max_order: u32, terms: GeometricTerms) -> Result<Self> {
        Ok(Self {
            geometric: Geometric::new(max_order, terms)?,
        })
    }

    /// The incoherent model with the same settings.
    pub fn incoherent(&self) -> Geometric {
        self.geometric
    }

    /// The coherent sum (S₁, S₂)/x of the branches of order p at Θ (so that |S/x|² is in
    /// the |S|²/x² units of the intensities), or `None` within the caustic window of that
    /// order, where the stationary-phase amplitude does not hold. No diffraction.
    pub fn order_amplitudes(
        &self,
        drop: &Droplet,
        p: u32,
        theta_rad: f64,
    ) -> Result<Option<(Complex64, Complex64)>> {
        let g = &self.geometric;
        let o = g.optics(drop, p)?;
        Range::closed(0.0, PI).check("theta_rad", theta_rad)?;
        let w = g.caustic_window_rad(drop, p)?;
        let near_rainbow = rainbow_angle_rad(o.n, p)
            .map(|tr| (theta_rad - tr).abs() < w)
            .unwrap_or(false);
        if near_rainbow || theta_rad < w || theta_rad > PI - w {
            return Ok(None);
        }
        let x = drop.x();
        let kx2 = 0.5 * o.kx4;
        let sin_theta = theta_rad.sin();
        let mut s1 = Complex64::new(0.0, 0.0);
        let mut s2 = Complex64::new(0.0, 0.0);
        o.for_each_branch(theta_rad, |ti| {
            let dd = o.d_deviation(ti);
            let den = sin_theta * dd.abs();
            if den <= 0.0 {
                return;
            }
            let div = (ti.sin() * ti.cos().max(0.0) / den).sqrt();
            let fr = Fresnel::at(o.n, ti);
            let tt = o.theta_t(ti);
            let ct = tt.cos();
            let pf = f64::from(p);
            let amp_t = if p == 0 { 1.0 } else { (-kx2 * pf * ct).exp() };
            let phase = 2.0 * x * (pf * o.n * ct - ti.cos());
            let nf = focal_lines(&o, ti, dd);
            // −i · (−i)^N = (−i)^{N+1}.
            let quarter = Complex64::new(0.0, -1.0).powu(nf + 1);
            let c = Complex64::from_polar(div * amp_t, phase) * quarter;
            s1 += c * fr.eps(p, true);
            s2 += c * fr.eps(p, false);
        });
        Ok(Some((s1, s2)))
    }
}

/// N = N_m + N_s focal lines crossed by the ray of order p at θᵢ (see
/// [`GeometricInterference`]).
fn focal_lines(o: &Optics, ti: f64, dd: f64) -> u32 {
    let p = o.p;
    let n_m = if p == 0 {
        0
    } else if dd > 0.0 {
        p
    } else {
        p - 1
    };
    let tt = o.theta_t(ti);
    let step = PI - 2.0 * tt;
    let mut n_s = 0;
    let mut prev = ti.sin().signum();
    let next_sign = |s: f64, prev: &mut f64, n: &mut u32| {
        if s != 0.0 {
            if *prev != 0.0 && s != *prev {
                *n += 1;
            }
            *prev = s;
        }
    };
    for k in 1..=p {
        let beta = ti + f64::from(k) * step;
        next_sign(beta.sin().signum(), &mut prev, &mut n_s);
    }
    let d = o.deviation(ti);
    next_sign((-d.sin()).signum(), &mut prev, &mut n_s);
    n_m + n_s
}

impl ScatteringModel for GeometricInterference {
    fn name(&self) -> String {
        "geometric-interference".into()
    }

    fn intensities(&self, drop: &Droplet, theta_rad: &[f64]) -> Result<Intensities> {
        check_angles(theta_rad)?;
        check_drop(drop)?;
        let g = &self.geometric;
        let x = drop.x();
        let vals: Result<Vec<(f64, f64)>> = theta_rad
            .par_iter()
            .map(|&t| {
                let mut s1 = Complex64::new(0.0, 0.0);
                let mut s2 = Complex64::new(0.0, 0.0);
                let mut inc = (0.0, 0.0);
                for p in 0..=g.max_order {
                    match self.order_amplitudes(drop, p, t)? {
                        Some((a, b)) => {
                            s1 += a;
                            s2 += b;
                        }
                        None => {
                            let (a, b) = g.order_intensity(drop, p, t)?;
                            inc.0 += a;
                            inc.1 += b;
                        }
                    }
                }
                if g.diffraction {
                    let d = diffraction_amplitude(x, t) / x;
                    s1 += d;
                    s2 += d;
                }
                Ok((s1.norm_sqr() + inc.0, s2.norm_sqr() + inc.1))
            })
            .collect();
        Ok(Intensities::from_pairs(&vals?))
    }

    fn efficiencies(&self, drop: &Droplet) -> Result<ModelEfficiencies> {
        efficiencies_common(&self.geometric, drop)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Formula sheet §2.2, Daimon 20 °C at 550 nm (n = 1.3346833 unrounded; the sheet's
    /// column prints 1.334683): 138.1661° and 128.6690°; higher orders p = 4 41.1195°,
    /// p = 5 44.4924°, p = 6 129.1871°. The sheet prints 4 decimals, so 0.5e-4° plus rounding.
    #[test]
    fn descartes_angles_match_formula_sheet() {
        let n = crate::water::daimon_n(550.0, 20.0).unwrap();
        for (p, want) in [
            (2, 138.1661),
            (3, 128.6690),
            (4, 41.1195),
            (5, 44.4924),
            (6, 129.1871),
        ] {
            let got = rainbow_angle_rad(n, p).unwrap().to_degrees();
            assert!((got - want).abs() < 0.6e-4, "p = {p}: {got} vs {want}");
        }
        assert!(rainbow_angle_rad(0.9, 2).is_err());
    }

    /// The root finder lands every branch on its target to 1e-12 rad in D.
    #[test]
    fn branches_hit_their_angle() {
        for p in [0, 1, 2, 3, 7, 40] {
            for deg in [0.0, 1.0, 45.0, 100.0, 138.0, 179.0, 180.0] {
                let th = f64::to_radians(deg);
                for b in branches(1.333, p, th).unwrap() {
                    let got = fold_rad(b.deviation_rad);
                    assert!((got - th).abs() < 1e-12, "p {p} Θ {deg}: {got}");
                }
            }
        }
    }
}
