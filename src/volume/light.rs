//! Lights: the sun (a directional light with an angular disc), the paper's imaginary
//! infinite planar light, and a uniform environment (the white furnace's).
//!
//! Emission is in relative units: the sun's irradiance E⊥ on a surface facing it, and
//! radiances; the spectral film multiplies by the solar spectrum. All directions are
//! propagation directions (where the light travels).

use std::f64::consts::PI;

use glam::DVec3;

use super::Ray;
use crate::error::{Error, Range, Result};
use crate::sampling::sphere::Frame;

/// The sun: irradiance E⊥ from a disc of angular radius α around −`direction`.
///
/// α = 0 is a delta (collimated) light, reached only by next-event estimation. For α > 0 the
/// disc has radiance E⊥/Ω with Ω = 2π(1 − cos α) its solid angle (uniform: no limb
/// darkening), next-event estimation samples it uniformly, and a path that escapes into it
/// sees it.
///
/// A droplet table built with the sun's disc already convolved (`TableSpec::sun_disc`)
/// must be lit by α = 0, or the disc is counted twice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sun {
    direction: DVec3,
    frame: Frame,
    angular_radius_rad: f64,
    irradiance: f64,
}

/// The sun's mean angular radius, 0.2665° (formula sheet; DESIGN.md).
pub const SUN_ANGULAR_RADIUS_DEG: f64 = 0.2665;

/// The smallest disc radius kept as a disc (below it E⊥/Ω and the cap test lose their digits).
pub const MIN_DISC_RAD: f64 = 1e-7;

/// Valid angular radii of a sun, radians (0, or at least [`MIN_DISC_RAD`]).
pub const SUN_RADIUS_RAD: Range = Range::closed(0.0, 0.5 * PI);

impl Sun {
    /// A sun whose light travels along `direction` (normalised), irradiance E⊥ ≥ 0.
    pub fn new(direction: DVec3, angular_radius_rad: f64, irradiance: f64) -> Result<Self> {
        let frame = Frame::from_vector(direction).ok_or_else(|| Error::InvalidInput {
            name: "sun direction",
            reason: format!("must be finite and non-zero, got {direction}"),
        })?;
        SUN_RADIUS_RAD.check("angular_radius_rad", angular_radius_rad)?;
        if angular_radius_rad > 0.0 && angular_radius_rad < MIN_DISC_RAD {
            return Err(Error::InvalidInput {
                name: "angular_radius_rad",
                reason: format!(
                    "{angular_radius_rad} rad is a point in double precision; give 0 for a collimated sun or at least {MIN_DISC_RAD} rad"
                ),
            });
        }
        Range::closed(0.0, f64::MAX).check("irradiance", irradiance)?;
        Ok(Self {
            direction: frame.to_world(DVec3::Z),
            frame,
            angular_radius_rad,
            irradiance,
        })
    }

    /// A collimated sun (α = 0).
    pub fn collimated(direction: DVec3, irradiance: f64) -> Result<Self> {
        Self::new(direction, 0.0, irradiance)
    }

    /// The propagation direction of its light (unit).
    pub fn direction(&self) -> DVec3 {
        self.direction
    }

    /// E⊥.
    pub fn irradiance(&self) -> f64 {
        self.irradiance
    }

    /// α, radians.
    pub fn angular_radius_rad(&self) -> f64 {
        self.angular_radius_rad
    }

    /// Whether it is a delta light.
    pub fn is_delta(&self) -> bool {
        self.angular_radius_rad == 0.0
    }

    /// The disc's solid angle 2π(1 − cos α) = 4π sin²(α/2), sr.
    pub fn solid_angle(&self) -> f64 {
        let s = (0.5 * self.angular_radius_rad).sin();
        4.0 * PI * s * s
    }

    /// A direction toward the sun (from a point, opposite to its light) and the weight
    /// E⊥ / (radiance-to-irradiance pdf): for α = 0, (−direction, E⊥); for α > 0 the direction
    /// is uniform in the cone and the weight is L Ω = E⊥. `u` is used only for α > 0.
    #[inline]
    pub fn sample_toward(&self, u: [f64; 2]) -> (DVec3, f64) {
        if self.is_delta() {
            return (-self.direction, self.irradiance);
        }
        // Uniform in the cone: 1 − cos θ uniform on [0, 1 − cos α].
        let s = (0.5 * self.angular_radius_rad).sin();
        let m = 2.0 * s * s * u[0];
        let cos_t = 1.0 - m;
        let sin_t = (m * (2.0 - m)).max(0.0).sqrt();
        let d = self.frame.direction(sin_t, cos_t, 2.0 * PI * u[1]);
        (-d, self.irradiance)
    }

    /// The radiance arriving at a point from the sky direction `toward` (unit, pointing away
    /// from the point): E⊥/Ω inside the disc, 0 outside and for a delta sun.
    #[inline]
    pub fn radiance_toward(&self, toward: DVec3) -> f64 {
        if self.irradiance == 0.0 {
            return 0.0;
        }
        if self.in_disc(toward) {
            self.irradiance / self.solid_angle()
        } else {
            0.0
        }
    }

    /// Whether the sky direction `toward` (unit) lies in the disc (never for a delta sun).
    #[inline]
    pub fn in_disc(&self, toward: DVec3) -> bool {
        if self.is_delta() {
            return false;
        }
        // Inside the cap by the chord, |d − n|² = 4 sin²(θ/2) ≤ 4 sin²(α/2): no cancellation
        // for small discs, as 1 − cos α would have.
        let h = (0.5 * self.angular_radius_rad).sin();
        (-toward - self.direction).length_squared() <= 4.0 * h * h
    }
}

/// The paper's imaginary infinite planar light: the plane through `origin` with unit normal
/// `direction`, emitting uniform radiance L into the half-space `direction` points into.
///
/// A path in front of the plane travelling back toward it (ω · direction < 0) crosses it, ends
/// there and collects L. Its irradiance on a surface parallel to it is π L. (Our reading of
/// the paper, which names origin and direction; a diffuse emitter is the one whose emission a
/// crossing path can collect with non-zero probability.)
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarLight {
    origin: DVec3,
    direction: DVec3,
    radiance: f64,
}

impl PlanarLight {
    /// The plane through `origin`, emitting radiance L ≥ 0 along `direction`'s side.
    pub fn new(origin: DVec3, direction: DVec3, radiance: f64) -> Result<Self> {
        let Ray { origin, direction } = Ray::checked("planar light", origin, direction)?;
        Range::closed(0.0, f64::MAX).check("radiance", radiance)?;
        Ok(Self {
            origin,
            direction,
            radiance,
        })
    }

    /// The unit normal, the direction its light travels.
    pub fn direction(&self) -> DVec3 {
        self.direction
    }

    /// Its radiance L.
    pub fn radiance(&self) -> f64 {
        self.radiance
    }

    /// The distance along the ray (x, ω) to the plane if the ray reaches its emitting face.
    #[inline]
    pub fn hit(&self, x: DVec3, w: DVec3) -> Option<f64> {
        let c = w.dot(self.direction);
        if c >= 0.0 {
            return None;
        }
        let t = (self.origin - x).dot(self.direction) / c;
        (t >= 0.0).then_some(t)
    }
}

/// A uniform environment of radiance L in every direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Environment {
    /// L ≥ 0.
    pub radiance: f64,
}

/// The lights of a scene; any may be absent.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Lights {
    /// The sun, reached by next-event estimation (and, for α > 0, by escaping paths that
    /// do not use next-event estimation).
    pub sun: Option<Sun>,
    /// The paper's planar light, reached only by crossing it.
    pub planar: Option<PlanarLight>,
    /// A uniform environment, reached only by escaping.
    pub environment: Option<Environment>,
}

impl Lights {
    /// The radiance an escaping ray from x along ω collects (planar light and environment;
    /// the sun's disc too when `include_sun`).
    #[inline]
    pub fn escape_radiance(&self, x: DVec3, w: DVec3, include_sun: bool) -> f64 {
        let mut l = 0.0;
        if let Some(p) = &self.planar
            && p.hit(x, w).is_some()
        {
            l += p.radiance;
        }
        if let Some(e) = &self.environment {
            l += e.radiance;
        }
        if include_sun && let Some(s) = &self.sun {
            l += s.radiance_toward(w);
        }
        l
    }

    /// The direction a bias toward the light aims at (toward the sun, else toward the planar
    /// light's face), if any light has one.
    pub fn bias_target(&self) -> Option<DVec3> {
        self.sun
            .map(|s| -s.direction())
            .or(self.planar.map(|p| -p.direction()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sun_disc_radiance_times_solid_angle_is_irradiance() {
        let a = SUN_ANGULAR_RADIUS_DEG.to_radians();
        let sun = Sun::new(DVec3::new(0.3, -0.2, -1.0), a, 2.0).unwrap();
        let inside = -sun.direction();
        assert!((sun.radiance_toward(inside) * sun.solid_angle() - 2.0).abs() < 1e-12);
        // 2π(1 − cos α), the textbook form.
        assert!((sun.solid_angle() - 2.0 * PI * (1.0 - a.cos())).abs() < 1e-15);
        for u in [[0.0, 0.0], [0.999, 0.3], [0.5, 0.9]] {
            let (d, w) = sun.sample_toward(u);
            assert!((d.length() - 1.0).abs() < 1e-12 && w == 2.0);
            assert!(
                sun.radiance_toward(d) > 0.0,
                "sampled direction outside the disc"
            );
        }
        assert_eq!(sun.radiance_toward(DVec3::X), 0.0);
    }

    #[test]
    fn planar_light_is_one_sided() {
        let p = PlanarLight::new(DVec3::new(0.0, 0.0, 10.0), -DVec3::Z, 1.0).unwrap();
        assert_eq!(p.hit(DVec3::ZERO, DVec3::Z), Some(10.0));
        assert_eq!(p.hit(DVec3::ZERO, -DVec3::Z), None);
        assert_eq!(p.hit(DVec3::new(0.0, 0.0, 11.0), DVec3::Z), None);
    }

    #[test]
    fn bad_lights_are_errors() {
        assert!(Sun::new(DVec3::ZERO, 0.0, 1.0).is_err());
        assert!(Sun::new(DVec3::Z, -0.1, 1.0).is_err());
        assert!(Sun::new(DVec3::Z, 0.0, -1.0).is_err());
        assert!(PlanarLight::new(DVec3::ZERO, DVec3::Z, f64::NAN).is_err());
    }
}
