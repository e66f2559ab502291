//! Random streams: the one home of SplitMix64 and of the per-sample and per-chunk generators.
//!
//! SplitMix64 (Steele, Lea & Flood 2014, "Fast splittable pseudorandom number generators",
//! OOPSLA; the output mix uses the constants of Stafford's "Mix13") is used here in three
//! ways:
//!
//! * [`mix64`], its bijective output function, as a hash (noise lattices, seed mixing);
//! * [`splitmix64`] = mix64(x + γ), γ = 0x9e3779b97f4a7c15, one step of the generator from
//!   state x, used to decorrelate seeds;
//! * [`SplitMix64`], the sequential generator, where a short stream of uniforms is all that
//!   is needed (the layout of a procedural cloud).
//!
//! The Monte Carlo estimators draw from `Pcg64Mcg` (O'Neill 2014, PCG) generators whose
//! 128-bit state is built from SplitMix64 outputs: [`sample_stream`]`(seed, i)` gives sample
//! i of a run its own generator (the χ² test, the slab estimators, the renderer), and
//! [`chunk_stream`]`(seed, c)` gives chunk c of the ray-shooting histogram its own. A result
//! therefore depends on the seed and the sample index only, never on the thread count.

use rand_pcg::Pcg64Mcg;

/// The golden-ratio increment γ = ⌊2⁶⁴/φ⌋ of SplitMix64 (odd, so x ↦ x + γ has period 2⁶⁴).
pub const GOLDEN_GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// SplitMix64's output function: a bijective 64-bit mix (constants of Stafford's Mix13).
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// One SplitMix64 step from state `x`: mix64(x + γ).
#[inline]
pub fn splitmix64(x: u64) -> u64 {
    mix64(x.wrapping_add(GOLDEN_GAMMA))
}

/// A uniform number in [0, 1) from the top 53 bits of `x`.
#[inline]
pub fn unit_f64(x: u64) -> f64 {
    (x >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The sequential SplitMix64 generator: state += γ, output mix64(state).
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator whose first step adds γ to `state`.
    pub fn new(state: u64) -> Self {
        Self(state)
    }

    /// The next 64-bit output.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(GOLDEN_GAMMA);
        mix64(self.0)
    }

    /// The next uniform in [0, 1) (53 bits).
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        unit_f64(self.next_u64())
    }
}

/// The generator of sample `index` of a run with `seed`: a `Pcg64Mcg` whose 128-bit state is
/// (h(k) << 64) | h(k ⊕ 0x5851f42d4c957f2d), k = h(seed) + index · γ, h = [`splitmix64`].
/// Distinct indices give distinct k for a given seed.
pub fn sample_stream(seed: u64, index: u64) -> Pcg64Mcg {
    let k = splitmix64(seed).wrapping_add(index.wrapping_mul(GOLDEN_GAMMA));
    let hi = splitmix64(k) as u128;
    let lo = splitmix64(k ^ 0x5851_f42d_4c95_7f2d) as u128;
    Pcg64Mcg::new((hi << 64) | lo)
}

/// The generator of chunk `chunk` of a run with `seed`: a `Pcg64Mcg` whose 128-bit state is
/// (a << 64) | b, a = h(seed ⊕ h(chunk)), b = h(a ⊕ 0xd1b54a32d192ed03), h = [`splitmix64`].
pub fn chunk_stream(seed: u64, chunk: u64) -> Pcg64Mcg {
    let a = splitmix64(seed ^ splitmix64(chunk));
    let b = splitmix64(a ^ 0xd1b5_4a32_d192_ed03);
    Pcg64Mcg::new((u128::from(a) << 64) | u128::from(b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngCore;

    #[test]
    fn splitmix64_matches_the_reference_sequence() {
        // The first outputs of SplitMix64 seeded with 0, from Vigna's splitmix64.c.
        let mut g = SplitMix64::new(0);
        assert_eq!(g.next_u64(), 0xe220_a839_7b1d_cdaf);
        assert_eq!(g.next_u64(), 0x6e78_9e6a_a1b9_65f4);
        assert_eq!(splitmix64(0), 0xe220_a839_7b1d_cdaf);
    }

    #[test]
    fn streams_are_distinct_and_reproducible() {
        let a = sample_stream(1, 0).next_u64();
        assert_ne!(a, sample_stream(1, 1).next_u64());
        assert_ne!(a, sample_stream(2, 0).next_u64());
        assert_eq!(a, sample_stream(1, 0).next_u64());
        let c = chunk_stream(1, 0).next_u64();
        assert_ne!(c, chunk_stream(1, 1).next_u64());
        assert_eq!(c, chunk_stream(1, 0).next_u64());
        assert!(unit_f64(u64::MAX) < 1.0 && unit_f64(0) == 0.0);
    }
}
