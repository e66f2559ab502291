//! A procedural cumulus cloud as a density grid: soft ellipsoidal blobs on a flat base,
//! eroded by fractal value noise ([`super::noise`]). [`CloudSpec`] states the construction.

use glam::DVec3;

use super::grid::{DensityGrid, STORED_DENSITY, allocate, geometry};
use super::medium::Aabb;
use super::noise::fractal_noise;
use crate::error::{Error, Range, Result};
use crate::random::{SplitMix64, mix64};

/// A procedural cumulus: a few soft ellipsoidal blobs on a flat base, eroded by fractal value
/// noise. Coordinates are relative to the box ([0, 1]³, z up), so the cloud stretches with it.
///
/// The blobs are a central tower, then alternately turrets bulging from its upper surface and
/// low skirts around it, placed by a SplitMix64 sequence from `seed`. For each point p: the
/// shape s(p) ∈ [0, 1] is the largest blob profile (1 inside half the ellipsoid's radius,
/// smoothly 0 at its surface; each ellipsoid's lower half is flattened to half the height,
/// and everything is cut off softly below the base plane z = 0.2); the noise n(p) ∈ [0, 1]
/// is fractal value noise (`octaves` octaves, lacunarity 2, gain ½, lowest frequency
/// `frequency` cycles per box, lattice values hashed from `seed`), its contrast raised by a
/// smoothstep over [0.2, 0.8]; then
///
/// f = s − detail · (1 − n),   d = density · clamp((f − threshold)/(1 − threshold), 0, 1).
///
/// The blobs stay inside [0.1, 0.9] horizontally and below z = 0.8, and the outermost layer
/// of cells is set to zero, so d vanishes on the box's faces. The result depends only on the
/// fields (not on any global random state): the same spec gives the same grid, bit for bit.
///
/// # Example
///
/// ```
/// use droplet::volume::Density;
/// use droplet::volume::grid::{CloudSpec, DensityGrid};
///
/// let spec = CloudSpec { resolution: [32, 32, 32], seed: 7, ..CloudSpec::default() };
/// let cloud = spec.generate()?;
/// assert!(cloud.max_density() > 0.0);
/// // A file for Mitsuba 3's `gridvolume`, and back, bit for bit.
/// let bytes = cloud.to_vol_bytes()?;
/// assert_eq!(DensityGrid::from_vol_bytes(&bytes)?, cloud);
/// # Ok::<(), droplet::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct CloudSpec {
    /// Cells per axis, each ≥ 3. Default 64³.
    pub resolution: [usize; 3],
    /// The box, in the medium's length unit. Default [−1, 1]³.
    pub bounds: Aabb,
    /// Seed of the blob layout and the noise. Default 1.
    pub seed: u64,
    /// Number of blobs, 1 to 64: one central tower and smaller ones around it. Default 6.
    pub blobs: usize,
    /// Noise octaves, 1 to 12. Default 4.
    pub octaves: u32,
    /// Lowest noise frequency in cycles per box length, in (0, 1024]. Default 4.
    pub frequency: f64,
    /// Erosion strength of the noise, in [0, 1]: 0 gives smooth blobs. Default 0.6.
    pub detail: f64,
    /// Threshold on f, in [0, 1): higher gives less coverage, a smaller cloud. Default 0.05.
    pub threshold: f64,
    /// The density where the normalised field is 1, in [0, f32::MAX]. Default 1.
    pub density: f64,
}

impl Default for CloudSpec {
    fn default() -> Self {
        Self {
            resolution: [64, 64, 64],
            bounds: Aabb {
                min: DVec3::splat(-1.0),
                max: DVec3::splat(1.0),
            },
            seed: 1,
            blobs: 6,
            octaves: 4,
            frequency: 4.0,
            detail: 0.6,
            threshold: 0.05,
            density: 1.0,
        }
    }
}

/// The height of the cloud base, relative to the box.
const CLOUD_BASE: f64 = 0.2;

/// One ellipsoid of the cloud: centre, horizontal radii, and the vertical radius above and
/// below the centre (flatter below).
#[derive(Debug, Clone, Copy)]
struct Blob {
    centre: DVec3,
    radius_x: f64,
    radius_y: f64,
    radius_up: f64,
    radius_down: f64,
}

impl Blob {
    /// 1 where the normalised distance is ≤ ½, smoothly 0 at 1 and beyond.
    #[inline]
    fn profile(&self, p: DVec3) -> f64 {
        let d = p - self.centre;
        let rz = if d.z > 0.0 {
            self.radius_up
        } else {
            self.radius_down
        };
        let q = DVec3::new(d.x / self.radius_x, d.y / self.radius_y, d.z / rz).length_squared();
        if q >= 1.0 {
            0.0
        } else {
            smoothstep(1.0, 0.5, q.sqrt())
        }
    }
}

/// The cubic smoothstep from e0 (0) to e1 (1); e0 > e1 gives a falling step.
#[inline]
fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

impl CloudSpec {
    /// Checks the fields (each error names the field and its valid range).
    fn validate(&self) -> Result<()> {
        let [nx, ny, nz] = self.resolution;
        if self.resolution.iter().any(|&r| r < 3) {
            return Err(Error::InvalidInput {
                name: "resolution",
                reason: format!("{nx}×{ny}×{nz}: a cloud needs at least 3 cells per axis"),
            });
        }
        Range::closed(1.0, 64.0).check("blobs", self.blobs as f64)?;
        Range::closed(1.0, 12.0).check("octaves", self.octaves as f64)?;
        Range::open_closed(0.0, 1024.0).check("frequency", self.frequency)?;
        Range::closed(0.0, 1.0).check("detail", self.detail)?;
        let threshold = Range {
            max_inclusive: false,
            ..Range::closed(0.0, 1.0)
        };
        threshold.check("threshold", self.threshold)?;
        STORED_DENSITY.check("density", self.density)?;
        Ok(())
    }

    /// The blobs, in box-relative coordinates: a central tower, then alternately turrets
    /// bulging from its upper surface and lower skirts around it, all inside [0.1, 0.9]
    /// horizontally and below z = 0.8.
    fn layout(&self) -> Vec<Blob> {
        let mut rng = SplitMix64::new(mix64(self.seed ^ 0x636c_6f75_6473_6861));
        let mut blobs = Vec::with_capacity(self.blobs);
        let main = Blob {
            centre: DVec3::new(
                0.5 + 0.04 * (rng.next_f64() - 0.5),
                0.5 + 0.04 * (rng.next_f64() - 0.5),
                CLOUD_BASE + 0.12,
            ),
            radius_x: 0.22 + 0.04 * rng.next_f64(),
            radius_y: 0.22 + 0.04 * rng.next_f64(),
            radius_up: 0.22 + 0.06 * rng.next_f64(),
            radius_down: 0.15,
        };
        blobs.push(main);
        for n in 1..self.blobs {
            let azimuth = std::f64::consts::TAU * rng.next_f64();
            let (r, centre) = if n % 2 == 1 {
                // A turret: centred at 0.8 of the way to the main blob's upper surface,
                // 20° to 80° above its equator.
                let elevation = (20.0 + 60.0 * rng.next_f64()).to_radians();
                let along = DVec3::new(
                    main.radius_x * elevation.cos() * azimuth.cos(),
                    main.radius_y * elevation.cos() * azimuth.sin(),
                    main.radius_up * elevation.sin(),
                );
                (0.08 + 0.06 * rng.next_f64(), main.centre + 0.8 * along)
            } else {
                // A skirt: low and further out.
                let distance = 0.15 + 0.1 * rng.next_f64();
                let r = 0.08 + 0.05 * rng.next_f64();
                let c = DVec3::new(
                    0.5 + distance * azimuth.cos(),
                    0.5 + distance * azimuth.sin(),
                    CLOUD_BASE + 0.3 * r,
                );
                (r, c)
            };
            let up = r * (0.8 + 0.4 * rng.next_f64());
            blobs.push(Blob {
                centre,
                radius_x: r * (0.9 + 0.2 * rng.next_f64()),
                radius_y: r * (0.9 + 0.2 * rng.next_f64()),
                radius_up: up,
                radius_down: 0.5 * up,
            });
        }
        blobs
    }

    /// The normalised field f ∈ [0, 1] at a box-relative point p (before `density`).
    fn field(&self, blobs: &[Blob], noise_seed: u64, p: DVec3) -> f64 {
        let base = smoothstep(CLOUD_BASE - 0.01, CLOUD_BASE + 0.03, p.z);
        if base == 0.0 {
            return 0.0;
        }
        let shape = base * blobs.iter().fold(0.0f64, |s, b| s.max(b.profile(p)));
        if shape <= self.threshold {
            // Noise only erodes: f ≤ shape ≤ threshold gives 0.
            return 0.0;
        }
        // The fractal sum clusters around ½: a smoothstep restores contrast.
        let n = smoothstep(
            0.2,
            0.8,
            fractal_noise(noise_seed, p * self.frequency, self.octaves),
        );
        let f = shape - self.detail * (1.0 - n);
        ((f - self.threshold) / (1.0 - self.threshold)).clamp(0.0, 1.0)
    }

    /// The cloud as a grid: values density · d ∈ [0, density] at the cell centres, zero on
    /// the outermost layer of cells. Deterministic for a spec.
    ///
    /// Errors: a resolution axis below 3, or a field outside its documented range.
    pub fn generate(&self) -> Result<DensityGrid> {
        self.validate()?;
        let (count, _) = geometry(&self.bounds, self.resolution)?;
        let [nx, ny, nz] = self.resolution;
        let blobs = self.layout();
        let noise_seed = mix64(self.seed ^ 0x6e6f_6973_6500_0000);
        let mut values = allocate(count, "resolution")?;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let edge =
                        i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1;
                    let v = if edge {
                        0.0
                    } else {
                        let p = DVec3::new(
                            (i as f64 + 0.5) / nx as f64,
                            (j as f64 + 0.5) / ny as f64,
                            (k as f64 + 0.5) / nz as f64,
                        );
                        self.density * self.field(&blobs, noise_seed, p)
                    };
                    values.push(v as f32);
                }
            }
        }
        DensityGrid::new(self.bounds, self.resolution, values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cloud_blobs_stay_inside_the_margins() {
        for seed in 0..50 {
            let spec = CloudSpec {
                seed,
                blobs: 64,
                ..CloudSpec::default()
            };
            for b in spec.layout() {
                let c = b.centre;
                assert!(c.x - b.radius_x >= 0.1 && c.x + b.radius_x <= 0.9, "{b:?}");
                assert!(c.y - b.radius_y >= 0.1 && c.y + b.radius_y <= 0.9, "{b:?}");
                assert!(c.z + b.radius_up <= 0.8, "{b:?}");
            }
        }
    }

    #[test]
    fn bad_cloud_specs_are_errors() {
        let d = CloudSpec::default();
        for spec in [
            CloudSpec {
                resolution: [2, 64, 64],
                ..d.clone()
            },
            CloudSpec {
                blobs: 0,
                ..d.clone()
            },
            CloudSpec {
                octaves: 0,
                ..d.clone()
            },
            CloudSpec {
                frequency: 0.0,
                ..d.clone()
            },
            CloudSpec {
                detail: 1.5,
                ..d.clone()
            },
            CloudSpec {
                threshold: 1.0,
                ..d.clone()
            },
            CloudSpec {
                density: -1.0,
                ..d.clone()
            },
            CloudSpec {
                density: f64::NAN,
                ..d.clone()
            },
        ] {
            assert!(spec.generate().is_err(), "{spec:?}");
        }
    }
}
