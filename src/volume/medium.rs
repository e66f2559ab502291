//! Where the drops are: the density of a medium in space, behind one trait.
//!
//! A medium is a [`Density`] (how many drops per unit volume, relative to a reference
//! density, as a function of position) times an [`Optics`](super::Optics) per wavelength
//! (extinction per unit density, albedo, phase function). The drops are the same everywhere,
//! so only their number varies: σ_t(x, λ) = d(x) σ_t(λ). This is all a rain curtain, a fog
//! bank or a cloud needs, and it keeps the majorant of delta tracking a product of two
//! maxima.
//!
//! Lengths are in the medium's own unit (metres in the scenes, optical depths in the slab
//! validations, where σ_t = 1).

use glam::DVec3;

use crate::error::{Error, Range, Result};

/// A ray o + t d, d unit, t ≥ 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Origin.
    pub origin: DVec3,
    /// Propagation direction (unit).
    pub direction: DVec3,
}

impl Ray {
    /// A ray; the direction is normalised (error if zero or not finite).
    pub fn new(origin: DVec3, direction: DVec3) -> Result<Self> {
        Self::checked("ray", origin, direction)
    }

    /// A ray whose error names `name` (a ray, or what it stands for: a planar light's
    /// point and normal).
    pub(crate) fn checked(name: &'static str, origin: DVec3, direction: DVec3) -> Result<Self> {
        let len = direction.length();
        if !(origin.is_finite() && len.is_finite() && len > 0.0) {
            return Err(Error::InvalidInput {
                name,
                reason: format!(
                    "origin {origin} and direction {direction} must be finite, the direction non-zero"
                ),
            });
        }
        Ok(Self {
            origin,
            direction: direction / len,
        })
    }

    /// The point at t.
    #[inline]
    pub fn at(&self, t: f64) -> DVec3 {
        self.origin + t * self.direction
    }
}

/// A density field d(x) ≥ 0 with bounded support.
pub trait Density: Send + Sync {
    /// The part [t₀, t₁] ⊂ [0, t_max] of the ray inside the support (where d may be
    /// non-zero), or `None` if it misses. t₁ may be +∞ for unbounded media.
    fn interval(&self, ray: &Ray, t_max: f64) -> Option<(f64, f64)>;
    /// d(x), ≥ 0 (0 outside the support).
    fn density(&self, x: DVec3) -> f64;
    /// An upper bound of d over the support: the majorant of delta and ratio tracking.
    fn max_density(&self) -> f64;
    /// `Some(d)` when d is the constant d inside the support: transmittance is then
    /// exp(−d σ_t ℓ) exactly and the integrators use it.
    fn homogeneous(&self) -> Option<f64> {
        None
    }
}

/// Axis-aligned box [min, max] (faces may be at ±∞), and the slab-ray interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: DVec3,
    /// Upper corner.
    pub max: DVec3,
}

impl Aabb {
    /// The box; needs min < max componentwise (infinite faces allowed, NaN not).
    pub fn new(min: DVec3, max: DVec3) -> Result<Self> {
        if min.is_nan() || max.is_nan() || !(min.cmplt(max).all()) {
            return Err(Error::InvalidInput {
                name: "box",
                reason: format!("needs min < max in every axis, got min {min}, max {max}"),
            });
        }
        Ok(Self { min, max })
    }

    /// Whether x is inside (closed).
    pub fn contains(&self, x: DVec3) -> bool {
        x.cmpge(self.min).all() && x.cmple(self.max).all()
    }

    /// [t₀, t₁] ∩ [0, t_max] of the ray inside the box (slab method; an axis the ray is
    /// parallel to either contains the origin or misses).
    pub fn interval(&self, ray: &Ray, t_max: f64) -> Option<(f64, f64)> {
        let (mut t0, mut t1) = (0.0f64, t_max);
        for a in 0..3 {
            let (o, d) = (ray.origin[a], ray.direction[a]);
            let (lo, hi) = (self.min[a], self.max[a]);
            if d == 0.0 {
                if o < lo || o > hi {
                    return None;
                }
                continue;
            }
            let inv = 1.0 / d;
            let (mut ta, mut tb) = ((lo - o) * inv, (hi - o) * inv);
            if ta > tb {
                std::mem::swap(&mut ta, &mut tb);
            }
            // An infinite face gives ±∞ (or NaN for ∞ − ∞, which cannot happen with finite o).
            t0 = t0.max(ta);
            t1 = t1.min(tb);
            if t0 > t1 {
                return None;
            }
        }
        Some((t0, t1))
    }
}

/// A homogeneous medium of constant density filling a box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Homogeneous {
    bounds: Aabb,
    density: f64,
}

/// Valid densities.
pub const DENSITY: Range = Range::closed(0.0, f64::MAX);

impl Homogeneous {
    /// Density `density` ≥ 0 inside `bounds`.
    pub fn new(bounds: Aabb, density: f64) -> Result<Self> {
        DENSITY.check("density", density)?;
        Ok(Self { bounds, density })
    }

    /// The plane-parallel slab `bottom` ≤ z ≤ `top`, unbounded in x and y (bottom may be
    /// −∞: a half-space).
    pub fn slab(bottom: f64, top: f64, density: f64) -> Result<Self> {
        if !(top.is_finite() && bottom < top) {
            return Err(Error::InvalidInput {
                name: "slab",
                reason: format!("needs bottom < top with a finite top, got [{bottom}, {top}]"),
            });
        }
        let inf = f64::INFINITY;
        Self::new(
            Aabb::new(DVec3::new(-inf, -inf, bottom), DVec3::new(inf, inf, top))?,
            density,
        )
    }

    /// The bounds.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }
}

impl Density for Homogeneous {
    fn interval(&self, ray: &Ray, t_max: f64) -> Option<(f64, f64)> {
        self.bounds.interval(ray, t_max)
    }

    fn density(&self, x: DVec3) -> f64 {
        if self.bounds.contains(x) {
            self.density
        } else {
            0.0
        }
    }

    fn max_density(&self) -> f64 {
        self.density
    }

    fn homogeneous(&self) -> Option<f64> {
        Some(self.density)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slab_interval_from_above_and_inside() {
        let slab = Homogeneous::slab(0.0, 2.0, 1.0).unwrap();
        let down = Ray::new(DVec3::new(0.0, 0.0, 5.0), DVec3::new(1.0, 0.0, -1.0)).unwrap();
        let (t0, t1) = slab.interval(&down, f64::INFINITY).unwrap();
        let s = 2f64.sqrt();
        assert!((t0 - 3.0 * s).abs() < 1e-12 && (t1 - 5.0 * s).abs() < 1e-12);
        let inside = Ray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::Z).unwrap();
        assert_eq!(slab.interval(&inside, f64::INFINITY), Some((0.0, 1.0)));
        let horizontal = Ray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::X).unwrap();
        assert_eq!(slab.interval(&horizontal, 7.0), Some((0.0, 7.0)));
        let away = Ray::new(DVec3::new(0.0, 0.0, 3.0), DVec3::Z).unwrap();
        assert_eq!(slab.interval(&away, f64::INFINITY), None);
    }

    #[test]
    fn half_space_is_unbounded_below() {
        let half = Homogeneous::slab(f64::NEG_INFINITY, 0.0, 1.0).unwrap();
        let down = Ray::new(DVec3::new(0.0, 0.0, 1.0), -DVec3::Z).unwrap();
        assert_eq!(
            half.interval(&down, f64::INFINITY),
            Some((1.0, f64::INFINITY))
        );
        assert_eq!(half.density(DVec3::new(3.0, 4.0, -1e9)), 1.0);
    }

    #[test]
    fn bad_geometry_is_an_error() {
        assert!(Homogeneous::slab(1.0, 1.0, 1.0).is_err());
        assert!(Homogeneous::slab(0.0, 1.0, -1.0).is_err());
        assert!(Aabb::new(DVec3::ZERO, DVec3::new(1.0, f64::NAN, 1.0)).is_err());
        assert!(Ray::new(DVec3::ZERO, DVec3::ZERO).is_err());
    }
}
