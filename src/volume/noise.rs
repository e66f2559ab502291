//! Value noise on the integer lattice of ℝ³ and its fractal sum, for procedural media.
//!
//! Each lattice point gets a value in [0, 1) from a hash of its coordinates and a seed
//! ([`crate::random::mix64`]); [`value_noise`] interpolates the eight values around a point
//! with the quintic fade 6t⁵ − 15t⁴ + 10t³ (Perlin 2002, "Improving noise"), so the field is
//! C² across cells; [`fractal_noise`] sums octaves of doubling frequency and halving weight
//! (lacunarity 2, gain ½), each with its own lattice.

use glam::DVec3;

use super::grid::lerp;
use crate::random::{GOLDEN_GAMMA, mix64, unit_f64};

/// Hash of a lattice point to [0, 1).
#[inline]
pub fn lattice(seed: u64, i: i64, j: i64, k: i64) -> f64 {
    let h = (i as u64).wrapping_mul(0x8cb9_2ba7_2f3d_8dd7)
        ^ (j as u64).wrapping_mul(0xd6e8_feb8_6659_fd93)
        ^ (k as u64).wrapping_mul(0xa076_1d64_78bd_642f);
    unit_f64(mix64(mix64(h) ^ seed))
}

/// Value noise in [0, 1): lattice values at the integer points, interpolated with the quintic
/// fade 6t⁵ − 15t⁴ + 10t³ (C² across cells).
pub fn value_noise(seed: u64, p: DVec3) -> f64 {
    let cell = p.floor();
    let t = p - cell;
    let w = t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
    let (i, j, k) = (cell.x as i64, cell.y as i64, cell.z as i64);
    let l = |a: i64, b: i64, c: i64| lattice(seed, i + a, j + b, k + c);
    let plane = |c: i64| {
        lerp(
            lerp(l(0, 0, c), l(1, 0, c), w.x),
            lerp(l(0, 1, c), l(1, 1, c), w.x),
            w.y,
        )
    };
    lerp(plane(0), plane(1), w.z)
}

/// Fractal sum of value noise, normalised to [0, 1): octave o has frequency 2ᵒ and weight 2⁻ᵒ,
/// each with its own lattice.
pub fn fractal_noise(seed: u64, p: DVec3, octaves: u32) -> f64 {
    let (mut sum, mut total, mut amplitude, mut scale) = (0.0, 0.0, 1.0, 1.0);
    for o in 0..octaves {
        let octave_seed = mix64(seed ^ (o as u64 + 1).wrapping_mul(GOLDEN_GAMMA));
        sum += amplitude * value_noise(octave_seed, p * scale);
        total += amplitude;
        amplitude *= 0.5;
        scale *= 2.0;
    }
    sum / total
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64Mcg;

    #[test]
    fn value_noise_is_deterministic_bounded_and_continuous() {
        let mut rng = Pcg64Mcg::seed_from_u64(0x6772_6964);
        let (mut lo, mut hi) = (1.0f64, 0.0f64);
        for _ in 0..5_000 {
            let p = DVec3::new(rng.random(), rng.random(), rng.random()) * 20.0 - 10.0;
            let n = fractal_noise(7, p, 4);
            assert!((0.0..1.0).contains(&n));
            assert_eq!(n, fractal_noise(7, p, 4));
            assert!((fractal_noise(7, p + 1e-7, 4) - n).abs() < 1e-4);
            (lo, hi) = (lo.min(n), hi.max(n));
        }
        // It varies, and another seed gives another field.
        assert!(hi - lo > 0.4, "range [{lo}, {hi}]");
        let p = DVec3::new(0.3, 1.7, 2.2);
        assert_ne!(value_noise(1, p), value_noise(2, p));
        // Lattice points take their hashed values.
        assert_eq!(
            value_noise(3, DVec3::new(2.0, -1.0, 5.0)),
            lattice(3, 2, -1, 5)
        );
    }
}
