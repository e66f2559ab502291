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
    let h = wavefront_h(n, p)?;
    let theta_r = super::geometric::rainbow_angle_rad(n, p)?;
    let theta_i = ((n * n - 1.0) / (f64::from(p).powi(2) - 1.0)).sqrt().acos();
    let delta = if lit_side_above(n, p) {
        theta_rad - theta_r
    } else {
        theta_r - theta_rad
    };
    let w = x.powf(2.0 / 3.0) * h.powf(-1.0 / 3.0) * delta;
    let ai = airy_ai(-w)?;
    let sin_t = theta_rad.sin();
    if sin_t <= 0.0 {
        // The azimuthal factor diverges only at Θ = 0, π, far outside any bow's Airy region
        // for n in (1, p); the Airy amplitude there is the geometric limit, handled by the
        // caller's join.
        return Ok((0.0, 0.0));
    }
    let common = 2.0 * std::f64::consts::PI * x.cbrt() * h.powf(-2.0 / 3.0) * theta_i.sin() / sin_t
        * ai
        * ai
        * transmission;
    let (e_perp, e_par) = rainbow_fresnel(n, p);
    Ok((e_perp * e_perp * common, e_par * e_par * common))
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

    /// Orders 2 and 3 at Θ: Airy, blended into geometric optics on the far lit side.
    fn bow_orders(&self, drop: &super::model::Droplet, theta_rad: f64) -> Result<(f64, f64)> {
        let x = drop.x();
        let n = drop.m().re;
        let mut perp = 0.0;
        let mut par = 0.0;
        for p in [2u32, 3] {
            if n >= f64::from(p) {
                continue;
            }
            let h = wavefront_h(n, p)?;
            let theta_r = super::geometric::rainbow_angle_rad(n, p)?;
            let width = h.cbrt() * x.powf(-2.0 / 3.0);
            let delta = if p == 2 {
                theta_rad - theta_r
            } else {
                theta_r - theta_rad
            };
            let s = ((delta / width - self.blend_start) / (self.blend_end - self.blend_start))
                .clamp(0.0, 1.0);
            let weight = s * s * (3.0 - 2.0 * s);
            let (mut ap, mut aq) = (0.0, 0.0);
            if weight < 1.0 {
                let cos_t =
                    (f64::from(p) * ((n * n - 1.0) / (f64::from(p).powi(2) - 1.0)).sqrt()) / n;
                let alpha =
                    4.0 * std::f64::consts::PI * drop.m().im / (drop.wavelength_nm() * 1e-3);
                let transmission = (-alpha * f64::from(p) * 2.0 * drop.radius_um() * cos_t).exp();
                (ap, aq) = bow_intensity(x, n, p, theta_rad, transmission)?;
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
        let x = drop.x();
        let mut out = super::model::Intensities {
            perp: Vec::with_capacity(theta_rad.len()),
            par: Vec::with_capacity(theta_rad.len()),
        };
        for &t in theta_rad {
            let (mut perp, mut par) = self.bow_orders(drop, t)?;
            for p in (0..=self.geometric.max_order()).filter(|p| *p != 2 && *p != 3) {
                let (a, b) = self.geometric.order_intensity(drop, p, t)?;
                perp += a;
                par += b;
            }
            let d = super::geometric::diffraction_intensity(x, t);
            out.perp.push(perp + d);
            out.par.push(par + d);
        }
        Ok(out)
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
