//! Airy's theory of the rainbow (orders p = 2, 3), joined to geometric optics for the other
//! orders and to Fraunhofer diffraction, so that it gives a whole phase function.
//!
//! Near the Descartes angle Θ_R of order p the outgoing wavefront is cubic,
//! y(s) = h s³/(3a²), with (formula sheet §3.1)
//!
//! h = ((p² − 1)²/p²) √(p² − n²)/(n² − 1)^{3/2},
//!
//! and its 1-D Fraunhofer diffraction, times the azimuthal spreading a sin θ_{i,R}/(r² sin Θ),
//! gives the absolute intensity (formula sheet §3.2, in Mie's units |S|²/x² = (dσ/dΩ)/a²)
//!
//! |S_p|²/x² = ε²_{p,R} · 2π x^{1/3} h^{−2/3} · (sin θ_{i,R}/sin Θ) · Ai²(−x^{2/3} h^{−1/3} δ),
//!
//! where δ is the angle from Θ_R toward the lit side (Θ − Θ_R for p = 2, Θ_R − Θ for p = 3)
//! and ε_{p,R} the Fresnel amplitude factor of order p at the rainbow ray, per polarisation:
//! r⊥ = (1 − p)/(1 + p), r∥ = (n² − p)/(n² + p), ε_p = (1 − r²)(−r)^{p−1} (§2.3). Away from
//! the bow Ai² averages to 1/(2π√w) and the formula becomes the two-branch geometric sum.
//!
//! Airy theory assumes a constant amplitude along the wavefront. That holds for the
//! perpendicular polarisation of large drops; it fails for small drops (a ≲ 50 µm) and for the
//! parallel polarisation of the primary bow, whose Fresnel factor has a Brewster zero within
//! 0.8° of Θ_R (§2.3, §3.5). The tests assert both the agreement and the failure.
//!
//! Ai is evaluated with the `complex-bessel` crate (Amos, ACM TOMS 644).

use crate::error::Result;

/// The cubic-wavefront coefficient h of order p (formula sheet §3.1); the same function as
/// [`rainbow_h`](super::geometric::rainbow_h).
pub use super::geometric::rainbow_h as wavefront_h;

/// Ai(z) for real z, 0 where it underflows (deep in the shadow): the fast Taylor-node
/// evaluation of [`special::airy`](crate::special::airy).
pub use crate::special::airy::airy_ai;

/// The Fresnel amplitude factors (ε⊥, ε∥) of order p ≥ 2 at the rainbow ray, where
/// n cos θ_t = p cos θ_i (formula sheet §2.3).
pub fn rainbow_fresnel(n: f64, p: u32) -> (f64, f64) {
    let pf = f64::from(p);
    let eps = |r: f64| (1.0 - r * r) * (-r).powi(p as i32 - 1);
    (
        eps((1.0 - pf) / (1.0 + pf)),
        eps((n * n - pf) / (n * n + pf)),
    )
}

/// Whether the lit side of the order-p bow lies at Θ > Θ_R (true for p = 2) or at Θ < Θ_R
/// (p = 3): the deviation grows away from its minimum D_R, and Θ = D mod 2π when that lies
/// in [0, π], else 2π − (D mod 2π) (formula sheet §2.6).
pub fn lit_side_above(n: f64, p: u32) -> bool {
    let pf = f64::from(p);
    let theta_i = ((n * n - 1.0) / (pf * pf - 1.0)).sqrt().acos();
    let theta_t = (theta_i.sin() / n).asin();
    let d = 2.0 * theta_i - 2.0 * pf * theta_t + (pf - 1.0) * std::f64::consts::PI;
    d.rem_euclid(2.0 * std::f64::consts::PI) <= std::f64::consts::PI
}

/// Airy's intensity (perp, par) of order p ∈ {2, 3} at scattering angle Θ (radians), in units
/// of |S|²/x², for size parameter x and real index n; `transmission` multiplies both (the
/// absorption along the rainbow ray's p chords, 1 for none).
pub fn bow_intensity(
    x: f64,
    n: f64,
    p: u32,
    theta_rad: f64,
    transmission: f64,
) -> Result<(f64, f64)> {
    Bow::new(x, n, p, transmission)?.at(theta_rad)
}

/// What [`bow_intensity`] needs of one bow (order, drop, index), computed once for the
/// angles it is asked at.
#[derive(Debug, Clone, Copy)]
struct Bow {
    theta_r: f64,
    lit_above: bool,
    /// x^{2/3} h^{−1/3}: the Airy variable per radian.
    scale: f64,
    /// 2π x^{1/3} h^{−2/3} sin θᵢ,R × transmission.
    amplitude: f64,
    e_perp2: f64,
    e_par2: f64,
}

impl Bow {
    fn new(x: f64, n: f64, p: u32, transmission: f64) -> Result<Self> {
        let h = wavefront_h(n, p)?;
        let theta_r = super::geometric::rainbow_angle_rad(n, p)?;
        let theta_i = ((n * n - 1.0) / (f64::from(p).powi(2) - 1.0)).sqrt().acos();
        let (e_perp, e_par) = rainbow_fresnel(n, p);
        Ok(Self {
            theta_r,
            lit_above: lit_side_above(n, p),
            scale: x.powf(2.0 / 3.0) * h.powf(-1.0 / 3.0),
            amplitude: 2.0 * std::f64::consts::PI * x.cbrt() * h.powf(-2.0 / 3.0) * theta_i.sin(),
            e_perp2: e_perp * e_perp,
            e_par2: e_par * e_par,
        })
        .map(|b| Self {
            amplitude: b.amplitude * transmission,
            ..b
        })
    }

    fn at(&self, theta_rad: f64) -> Result<(f64, f64)> {
        let delta = if self.lit_above {
            theta_rad - self.theta_r
        } else {
            self.theta_r - theta_rad
        };
        let ai = airy_ai(-(self.scale * delta))?;
        let sin_t = theta_rad.sin();
        if sin_t <= 0.0 {
            // The azimuthal factor diverges only at Θ = 0, π, far outside any bow's Airy
            // region for n in (1, p); the Airy amplitude there is the geometric limit,
            // handled by the caller's join.
            return Ok((0.0, 0.0));
        }
        let common = self.amplitude / sin_t * ai * ai;
        Ok((self.e_perp2 * common, self.e_par2 * common))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Formula sheet §3.1: h = 4.8521 (p = 2) and 27.6612 (p = 3) at 550 nm (Daimon 20 °C).
    #[test]
    fn wavefront_coefficients() {
        let n = crate::water::daimon_n(550.0, 20.0).unwrap();
        assert!((wavefront_h(n, 2).unwrap() - 4.8521).abs() < 1e-4);
        assert!((wavefront_h(n, 3).unwrap() - 27.6612).abs() < 1e-4);
    }

    /// Ai at the zeros of Ai and of Ai′ listed in the formula sheet §3.3.
    #[test]
    fn airy_function_values() {
        assert!((airy_ai(0.0).unwrap() - 0.355_028_053_887_817).abs() < 1e-14);
        for z in [2.338107, 4.087949, 5.520560] {
            assert!(airy_ai(-z).unwrap().abs() < 1e-6, "Ai(-{z})");
        }
        assert_eq!(airy_ai(200.0).unwrap(), 0.0);
    }

    /// The vectorised model (one sweep per order, the bows blended per radius) against the
    /// per-angle evaluation it replaced, kept here as the oracle: orders 2 and 3 by
    /// `bow_orders`, the others by `order_intensity`, plus diffraction. 1e-9 relative: both
    /// add the same terms, with roots and window integrals good to ~1e-13.
    #[test]
    fn vectorised_model_matches_the_per_angle_oracle() {
        use crate::scatter::geometric::diffraction_intensity;
        use crate::scatter::model::{Droplet, ScatteringModel};
        use crate::scatter::size_sum::size_sum_by_radius;
        let theta: Vec<f64> = (0..=1800)
            .map(|i| std::f64::consts::PI * i as f64 / 1800.0)
            .collect();
        let m = num_complex::Complex64::new(1.3335, 1.96e-9);
        let model = AiryModel::new(10).unwrap();
        for radius in [50.0, 500.0] {
            let drop = Droplet::new(radius, 550.0, m).unwrap();
            let fast = model.intensities(&drop, &theta).unwrap();
            for (j, &t) in theta.iter().enumerate() {
                let (mut a, mut b) = model.bow_orders(&drop, t).unwrap();
                for p in (0..=10).filter(|p| *p != 2 && *p != 3) {
                    let (u, v) = model.geometric.order_intensity(&drop, p, t).unwrap();
                    a += u;
                    b += v;
                }
                let d = diffraction_intensity(drop.x(), t);
                let close = |u: f64, v: f64| (u - v).abs() <= 1e-9 * u.abs().max(v.abs());
                assert!(
                    close(fast.perp[j], a + d) && close(fast.par[j], b + d),
                    "a {radius} µm θ {}°: ({}, {}) oracle ({}, {})",
                    t.to_degrees(),
                    fast.perp[j],
                    fast.par[j],
                    a + d,
                    b + d
                );
            }
        }
        // The size sum over 8 radii against the per-radius default.
        let radii = [400.0, 430.0, 460.0, 490.0, 510.0, 540.0, 570.0, 600.0];
        let weights = [0.05, 0.1, 0.15, 0.2, 0.2, 0.15, 0.1, 0.05];
        let job = crate::scatter::size_sum::SizeJob {
            radii_um: &radii,
            weights: &weights,
            wavelength_nm: 550.0,
            m,
            theta_rad: Some(&theta),
        };
        let fast = model.size_sum(&job).unwrap();
        let slow = size_sum_by_radius(&model, &job).unwrap();
        for j in 0..theta.len() {
            let close = |u: f64, v: f64| (u - v).abs() <= 1e-9 * u.abs().max(v.abs());
            assert!(close(fast.perp[j], slow.perp[j]) && close(fast.par[j], slow.par[j]));
        }
        assert!((fast.sca.unwrap() - slow.sca.unwrap()).abs() <= 1e-12 * slow.sca.unwrap());
    }

    #[test]
    fn lit_sides() {
        assert!(lit_side_above(1.334, 2));
        assert!(!lit_side_above(1.334, 3));
    }

    /// ε² at the rainbow ray, formula sheet §2.3 table (550 nm): perp 0.087791 (p = 2),
    /// 0.035156 (p = 3); par 3.320e-3, 3.689e-3.
    #[test]
    fn fresnel_at_the_rainbow_ray() {
        let n = 1.334683;
        let (a, b) = rainbow_fresnel(n, 2);
        assert!((a * a - 0.087791).abs() < 1e-6 && (b * b - 3.320e-3).abs() < 1e-6);
        let (a, b) = rainbow_fresnel(n, 3);
        assert!((a * a - 0.035156).abs() < 1e-6 && (b * b - 3.689e-3).abs() < 1e-6);
    }
}

/// Airy theory as a whole phase function: orders 2 and 3 from Airy's integral, every other
/// order from geometric optics, plus Fraunhofer diffraction.
///
/// Airy's cubic-wavefront approximation holds near the bow. Far on the lit side the true
/// amplitude along the wavefront is no longer constant and the geometric branches of orders
/// 2 and 3 are accurate (formula sheet §2.7: 1–2 % at a = 1 mm), so the model blends from
/// Airy to geometric optics between `blend_start` and `blend_end` Airy widths
/// Δ = h^{1/3} x^{−2/3} from Θ_R (default 20 to 40, i.e. past the ~15th supernumerary;
/// 6°–12° at a = 500 µm), with a smooth cubic weight. On the dark side Airy is kept: there
/// geometric optics has no light at all.
#[derive(Debug, Clone, Copy)]
pub struct AiryModel {
    geometric: super::geometric::Geometric,
    blend_start: f64,
    blend_end: f64,
}

impl AiryModel {
    /// With the other orders 0, 1, 4, …, `max_order` from geometric optics, with absorption
    /// along the chords and Fraunhofer diffraction.
    pub fn new(max_order: u32) -> Result<Self> {
        Ok(Self {
            geometric: super::geometric::Geometric::new(
                max_order,
                super::geometric::GeometricTerms::ALL,
            )?,
            blend_start: 20.0,
            blend_end: 40.0,
        })
    }

    /// The weight of geometric optics in the blend of order p at Θ for size parameter x:
    /// 0 up to `blend_start` Airy widths on the lit side (and on the whole dark side), 1 from
    /// `blend_end`, a smooth cubic between.
    fn blend(&self, x: f64, n: f64, p: u32) -> Result<impl Fn(f64) -> f64 + use<>> {
        let h = wavefront_h(n, p)?;
        let theta_r = super::geometric::rainbow_angle_rad(n, p)?;
        let width = h.cbrt() * x.powf(-2.0 / 3.0);
        let (start, end) = (self.blend_start, self.blend_end);
        Ok(move |theta_rad: f64| {
            let delta = if p == 2 {
                theta_rad - theta_r
            } else {
                theta_r - theta_rad
            };
            let s = ((delta / width - start) / (end - start)).clamp(0.0, 1.0);
            s * s * (3.0 - 2.0 * s)
        })
    }

    /// Orders 2 and 3 at Θ for one drop, per angle: Airy, blended into geometric optics on
    /// the far lit side. The reference for [`Self::add_bows`].
    #[cfg(test)]
    fn bow_orders(&self, drop: &super::model::Droplet, theta_rad: f64) -> Result<(f64, f64)> {
        let x = drop.x();
        let n = drop.m().re;
        let mut perp = 0.0;
        let mut par = 0.0;
        for p in [2u32, 3] {
            if n >= f64::from(p) {
                continue;
            }
            let weight = self.blend(x, n, p)?(theta_rad);
            let (mut ap, mut aq) = (0.0, 0.0);
            if weight < 1.0 {
                (ap, aq) = bow_intensity(x, n, p, theta_rad, rainbow_transmission(drop, p))?;
            }
            let (mut gp, mut gq) = (0.0, 0.0);
            if weight > 0.0 {
                (gp, gq) = self.geometric.order_intensity(drop, p, theta_rad)?;
            }
            perp += (1.0 - weight) * ap + weight * gp;
            par += (1.0 - weight) * aq + weight * gq;
        }
        Ok((perp, par))
    }

    /// Adds Σᵣ wᵣaᵣ² × orders 2 and 3 of each drop (Airy blended into geometric optics) at
    /// every angle: the Airy part per radius where its blend weight is below 1, the
    /// geometric part from one sweep of the branches for every radius
    /// ([`Geometric::order_size_sum`](super::geometric::Geometric) with the blend weights).
    fn add_bows(
        &self,
        drops: &super::geometric::Drops,
        theta_rad: &[f64],
        perp: &mut [f64],
        par: &mut [f64],
    ) -> Result<()> {
        let n = drops.drops[0].m().re;
        for p in [2u32, 3] {
            if n >= f64::from(p) {
                continue;
            }
            let weights: Vec<Vec<f64>> = drops
                .drops
                .iter()
                .map(|d| {
                    let blend = self.blend(d.x(), n, p)?;
                    Ok(theta_rad.iter().map(|&t| blend(t)).collect())
                })
                .collect::<Result<_>>()?;
            for (r, drop) in drops.drops.iter().enumerate() {
                let bow = Bow::new(drop.x(), n, p, rainbow_transmission(drop, p))?;
                for (j, &t) in theta_rad.iter().enumerate() {
                    let w = weights[r][j];
                    if w < 1.0 {
                        let (a, b) = bow.at(t)?;
                        perp[j] += drops.wa2[r] * (1.0 - w) * a;
                        par[j] += drops.wa2[r] * (1.0 - w) * b;
                    }
                }
            }
            let blend = |r: usize, j: usize| weights[r][j];
            let (a, b) =
                self.geometric
                    .order_size_sum_weighted(drops, p, theta_rad, Some(&blend))?;
            for j in 0..theta_rad.len() {
                perp[j] += a[j];
                par[j] += b[j];
            }
        }
        Ok(())
    }

    /// The size sum of every order and diffraction over `drops` at `theta_rad`.
    fn intensity_sum(
        &self,
        drops: &super::geometric::Drops,
        theta_rad: &[f64],
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        let others: Vec<u32> = (0..=self.geometric.max_order())
            .filter(|p| *p != 2 && *p != 3)
            .collect();
        let sum = self
            .geometric
            .geometric_size_sum(drops, Some(theta_rad), &others, false)?;
        let (mut perp, mut par) = (sum.perp, sum.par);
        self.add_bows(drops, theta_rad, &mut perp, &mut par)?;
        Ok((perp, par))
    }
}

/// The absorption along the rainbow ray's p chords, exp(−α p 2a cos θₜ,R).
fn rainbow_transmission(drop: &super::model::Droplet, p: u32) -> f64 {
    let n = drop.m().re;
    let pf = f64::from(p);
    let cos_t = (pf * ((n * n - 1.0) / (pf * pf - 1.0)).sqrt()) / n;
    let alpha = 4.0 * std::f64::consts::PI * drop.m().im / (drop.wavelength_nm() * 1e-3);
    (-alpha * pf * 2.0 * drop.radius_um() * cos_t).exp()
}

impl super::model::ScatteringModel for AiryModel {
    fn name(&self) -> String {
        "airy".into()
    }

    fn intensities(
        &self,
        drop: &super::model::Droplet,
        theta_rad: &[f64],
    ) -> Result<super::model::Intensities> {
        super::model::check_angles(theta_rad)?;
        let drops = super::geometric::Drops::one(*drop);
        let (perp, par) = self.intensity_sum(&drops, theta_rad)?;
        Ok(super::model::Intensities { perp, par })
    }

    fn size_sum(
        &self,
        job: &crate::scatter::size_sum::SizeJob,
    ) -> Result<crate::scatter::size_sum::SizeSum> {
        let drops = super::geometric::Drops::new(job)?;
        let mut sum = self.geometric.geometric_size_sum(&drops, None, &[], true)?;
        if let Some(theta_rad) = job.theta_rad {
            super::model::check_angles(theta_rad)?;
            (sum.perp, sum.par) = self.intensity_sum(&drops, theta_rad)?;
        }
        Ok(sum)
    }

    fn efficiencies(
        &self,
        drop: &super::model::Droplet,
    ) -> Result<super::model::ModelEfficiencies> {
        // Airy redistributes the light of orders 2 and 3 in angle but carries the same energy
        // as their geometric rays, so the totals are geometric optics'.
        super::model::ScatteringModel::efficiencies(&self.geometric, drop)
    }
}
