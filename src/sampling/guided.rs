//! A phase function's forward peak re-centred on another axis: the building block of
//! sun-guided direction sampling in the path tracer (detector directional importance sampling,
//! Buras & Mayer 2011, read backward from the camera).
//!
//! A camera path that scatters at x and then again at x' collects, by next-event estimation at
//! x', p(wo, d) with d the direction toward the sun. For a large drop p has a diffraction peak
//! a fraction of a degree wide, so that term is huge only when wo happens to point at the
//! sun; drawn from the phase function at x, wo does so rarely, and the estimator is
//! heavy-tailed. [`PeakLobe`] draws wo from the shape of that peak itself, p(θ) restricted to
//! θ ≤ θ_c around the axis (the sun's direction), with its exact density, so that a mixture of
//! it and the phase function (one-sample MIS) stays unbiased.

use glam::DVec3;

use super::DirectionSampler;
use super::inverse_cdf::clamp_unit;
use super::phase_sampler::PhaseSampler;
use super::sphere::{Frame, scattering_angle};

/// Directions drawn around a fixed axis from a phase function's shape: half from a table's
/// p(θ) restricted to its forward cone θ ≤ θ_c and half uniform in that cone, or a whole
/// phase function.
///
/// The uniform half is there because the peak's shape alone is not enough: a path arriving
/// a little outside the peak around the sun, at angle θ₁, reaches the peak at its next
/// event by scattering through its own forward peak with probability ≈ the overlap of the
/// two peaks (the peak convolved with itself, twice as wide), and then collects p(0) ≈ 10⁴
/// sr⁻¹: the density that makes that term bounded falls off like the self-convolved peak,
/// much slower than p(θ₁). A uniform cone is a simple exact density that covers it.
#[derive(Clone, Copy)]
pub struct PeakLobe<'a> {
    axis: DVec3,
    kind: Lobe<'a>,
}

#[derive(Clone, Copy)]
enum Lobe<'a> {
    /// ½ p(θ)/(M F(θ_c)) + ½ / Ω(θ_c) for θ ≤ θ_c, F the table's θ CDF.
    Cone {
        sampler: &'a PhaseSampler,
        theta_c: f64,
        mass: f64,
    },
    /// The whole phase function's density around the axis.
    Whole(&'a dyn DirectionSampler),
}

impl<'a> PeakLobe<'a> {
    /// The table's peak within θ_c of the unit `axis`; `None` if the cone holds no mass.
    pub fn cone(axis: DVec3, sampler: &'a PhaseSampler, theta_c_rad: f64) -> Option<Self> {
        let mass = sampler.invert_theta(theta_c_rad);
        (mass > 0.0).then_some(Self {
            axis,
            kind: Lobe::Cone {
                sampler,
                theta_c: theta_c_rad,
                mass,
            },
        })
    }

    /// The whole of `phase`'s density around the unit `axis` (for phase functions with no
    /// tabulated peak: Henyey–Greenstein, isotropic).
    pub fn whole(axis: DVec3, phase: &'a dyn DirectionSampler) -> Self {
        Self {
            axis,
            kind: Lobe::Whole(phase),
        }
    }

    /// The axis.
    pub fn axis(&self) -> DVec3 {
        self.axis
    }

    /// Draws a direction from two uniform numbers.
    #[inline]
    pub fn sample(&self, u: [f64; 2]) -> Option<DVec3> {
        match self.kind {
            Lobe::Cone {
                sampler,
                theta_c,
                mass,
            } => {
                let frame = Frame::from_unit(self.axis);
                let u0 = clamp_unit(u[0]);
                let phi = 2.0 * std::f64::consts::PI * clamp_unit(u[1]);
                if u0 < 0.5 {
                    let (theta, _) = sampler.sample_theta(2.0 * u0 * mass);
                    let (s, c) = theta.sin_cos();
                    Some(frame.direction(s, c, phi))
                } else {
                    // Uniform in the cone: 1 − cos θ uniform on [0, 2 sin²(θ_c/2)].
                    let h = (0.5 * theta_c).sin();
                    let m = 2.0 * h * h * (2.0 * u0 - 1.0);
                    Some(frame.direction((m * (2.0 - m)).max(0.0).sqrt(), 1.0 - m, phi))
                }
            }
            Lobe::Whole(p) => p.sample(self.axis, u).map(|s| s.wo),
        }
    }

    /// The density of `wo`, sr⁻¹. On the cone's edge a direction drawn within rounding of
    /// θ_c may read 0 here; a mixture with the phase function keeps such a weight finite.
    #[inline]
    pub fn pdf(&self, wo: DVec3) -> f64 {
        match self.kind {
            Lobe::Cone {
                sampler,
                theta_c,
                mass,
            } => {
                let theta = scattering_angle(self.axis, wo);
                if theta <= theta_c {
                    let h = (0.5 * theta_c).sin();
                    let uniform = 1.0 / (4.0 * std::f64::consts::PI * h * h);
                    0.5 * (sampler.phase(theta) / (sampler.normalisation() * mass) + uniform)
                } else {
                    0.0
                }
            }
            Lobe::Whole(p) => p.pdf(self.axis, wo),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::sphere::HenyeyGreenstein;
    use crate::table::TableColumn;
    use rand::{Rng, SeedableRng};

    fn peaked_column() -> TableColumn {
        // A narrow forward spike on a smooth floor, like a drop's diffraction peak.
        let theta: Vec<f64> = (0..=400)
            .map(|i| (f64::from(i) / 400.0).powi(3) * std::f64::consts::PI)
            .collect();
        let phase: Vec<f64> = theta
            .iter()
            .map(|t| 0.05 + 4000.0 * (-(t / 0.004).powi(2)).exp())
            .collect();
        TableColumn::phase_only(550.0, theta, phase, 1.0)
    }

    #[test]
    fn cone_density_integrates_to_one_and_stays_inside() {
        let s = PhaseSampler::new(&peaked_column()).unwrap();
        let axis = DVec3::new(0.3, -0.4, 0.5).normalize();
        let c = 1f64.to_radians();
        let lobe = PeakLobe::cone(axis, &s, c).unwrap();
        // Every draw lies in the cone, and E[1/pdf] over draws = the cone's solid angle
        // 2π(1 − cos θ_c): 20 000 draws, the estimate's relative standard error is ~1 %
        // (measured below), so 5 % is > 4σ.
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let n = 20_000;
        let (mut sum, mut sum2) = (0.0, 0.0);
        for _ in 0..n {
            let wo = lobe.sample([rng.random(), rng.random()]).unwrap();
            assert!(scattering_angle(axis, wo) <= c * (1.0 + 1e-9));
            let p = lobe.pdf(wo);
            assert!(p > 0.0);
            sum += 1.0 / p;
            sum2 += 1.0 / (p * p);
        }
        let mean = sum / f64::from(n);
        let se = ((sum2 / f64::from(n) - mean * mean) / f64::from(n)).sqrt();
        let omega = 2.0 * std::f64::consts::PI * (1.0 - c.cos());
        assert!(se < 0.02 * omega, "{se} vs {omega}");
        assert!((mean - omega).abs() < 0.05 * omega, "{mean} vs {omega}");
        assert_eq!(lobe.pdf(-axis), 0.0);
    }

    #[test]
    fn whole_lobe_is_the_phase_function_around_the_axis() {
        let hg = HenyeyGreenstein::new(0.8).unwrap();
        let axis = DVec3::Z;
        let lobe = PeakLobe::whole(axis, &hg);
        let wo = lobe.sample([0.3, 0.6]).unwrap();
        assert!((lobe.pdf(wo) - hg.pdf(axis, wo)).abs() < 1e-15);
        assert_eq!(lobe.axis(), axis);
    }
}
