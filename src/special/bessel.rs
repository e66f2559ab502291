//! Fast Bessel functions J₀ and J₁ of a real argument, for Fraunhofer diffraction, which
//! evaluates them at every angle of every radius of a size distribution.
//!
//! Three regions, each with the method that is cheapest there at full double precision:
//!
//! * **0 ≤ v ≤ 1: the power series** (Abramowitz & Stegun 9.1.10; DLMF 10.2.2), with
//!   u = v²/4,
//!
//!   ```text
//!   J₀(v) = Σₖ (−u)ᵏ / (k!)²,     J₁(v)/v = ½ Σₖ (−u)ᵏ / (k! (k + 1)!),
//!   ```
//!
//!   ten terms (k ≤ 9): the first omitted one is below u¹⁰/(10!)² ≤ 8·10⁻²⁰, and the sum of
//!   the terms' magnitudes is at most I₀(1) = 1.27, so rounding stays below 10⁻¹⁶.
//!
//! * **1 < v < 25: Taylor polynomials about nodes** v₀ = 1 + i/4, |t| = |v − v₀| ≤ 1/8. The
//!   coefficients cₙ = J₀⁽ⁿ⁾(v₀)/n! follow from Bessel's equation v y″ + y′ + v y = 0
//!   (A&S 9.1.1) written in t = v − v₀:
//!
//!   ```text
//!   c₀ = J₀(v₀),  c₁ = −J₁(v₀),
//!   cₙ₊₂ = −[(n + 1)² cₙ₊₁ + v₀ cₙ + cₙ₋₁] / (v₀ (n + 1)(n + 2))     (c₋₁ = 0),
//!   ```
//!
//!   and J₁ = −J₀′ (A&S 9.1.28) has the coefficients −(n + 1)cₙ₊₁. Every derivative of J₀
//!   and J₁ is bounded by 1 on the real line (DLMF 10.14.1 and the derivative formulas
//!   10.6.7), so |cₙ tⁿ| ≤ 8⁻ⁿ/n!, and twelve terms (n ≤ 11) leave less than 4·10⁻²⁰.
//!   The node values J₀(v₀), J₁(v₀) come once, at first use, from **Miller's backward
//!   recurrence** Jₙ₋₁ = (2n/v) Jₙ − Jₙ₊₁ (A&S 9.1.27), started at order N = 2⌈(v₀ + 50)/2⌉
//!   from (0, 1) and normalised by 1 = J₀ + 2(J₂ + J₄ + …) (A&S 9.1.46; the method is
//!   A&S §9.12, example 1, and Numerical Recipes §6.5). There J_N(v₀) < 2·10⁻²⁹, so the
//!   start's relative error, of order J_N/Y_N < 10⁻⁵⁰, is nothing in double precision; J₀ and
//!   J₁ from the nodes agree with mpmath to 3.2·10⁻¹⁶ (absolute, 3000 random arguments).
//!
//! * **v ≥ 25: Hankel's asymptotic expansion** (A&S 9.2.5–9.2.10; DLMF 10.17.1–10.17.3),
//!
//!   ```text
//!   Jᵥ(v) = √(2/(πv)) [Pᵥ(v) cos χ − Qᵥ(v) sin χ],   χ = v − νπ/2 − π/4,
//!   Pᵥ = Σₖ (−1)ᵏ a₂ₖ(ν) / v²ᵏ,   Qᵥ = Σₖ (−1)ᵏ a₂ₖ₊₁(ν) / v²ᵏ⁺¹,
//!   aₖ(ν) = (4ν² − 1²)(4ν² − 3²)···(4ν² − (2k − 1)²) / (k! 8ᵏ).
//!   ```
//!
//!   For real v and ν = 0, 1 the remainder of P and of Q is bounded by the first omitted term
//!   (DLMF 10.17(iii)): through a₂₁ the omitted terms are below 2·10⁻¹⁸ at v ≥ 25, and
//!   through a₉ below 2·10⁻¹⁸ at v ≥ 100, so the expansion is cut at those two lengths.
//!   The phase is never formed as v − π/4, whose rounding would be an absolute error of
//!   ulp(v) (1.5·10⁻¹¹ at v = 10⁵): cos χ and sin χ are expanded with cos(π/4) = sin(π/4) =
//!   1/√2 into sin v and cos v of the exact argument, so for ν = 0
//!   J₀ = (πv)^{−1/2} [P₀ (cos v + sin v) + Q₀ (cos v − sin v)], and for ν = 1
//!   J₁ = (πv)^{−1/2} [P₁ (sin v − cos v) + Q₁ (sin v + cos v)].
//!   sin v and cos v share one argument reduction, v = kπ/128 + r with π/128 split in three
//!   parts so that the products k·Cᵢ are exact (Cody & Waite 1980, *Software Manual for the
//!   Elementary Functions*, ch. 8), a table of sin and cos of the 256 multiples, and the
//!   Taylor series of sin r and cos r for |r| ≤ π/256: one reduction where the standard
//!   library's sin and cos make two, and as accurate (within 1.1·10⁻¹⁶ of them, tested).
//!
//! Special values: NaN gives NaN, ±∞ gives (0, 0) (the limit, the envelope falling as
//! v^{−1/2}), and a negative argument uses the parities J₀(−v) = J₀(v), J₁(−v) = −J₁(v).
//! The accuracy measured against complex-bessel (Amos's algorithm, ACM TOMS 644) and
//! against published values is stated in the tests below.

use std::f64::consts::FRAC_1_PI;
use std::sync::OnceLock;

/// Below this the power series is used.
const SERIES_MAX: f64 = 1.0;
/// The first Taylor node, and the node spacing.
const NODE_MIN: f64 = 1.0;
const NODE_STEP: f64 = 0.25;
/// From here on Hankel's expansion is used.
const HANKEL_MIN: f64 = 25.0;
/// From here on the shorter Hankel expansion (through a₉) is enough.
const HANKEL_SHORT_MIN: f64 = 100.0;
/// Taylor terms per node.
const TAYLOR_TERMS: usize = 12;
/// Nodes 1, 1.25, …, 25 (the last one only reached by rounding just below 25).
const NODE_COUNT: usize = ((HANKEL_MIN - NODE_MIN) / NODE_STEP) as usize + 1;
/// Series terms (k ≤ 9).
const SERIES_TERMS: usize = 10;
/// Hankel terms per series: P and Q each through a₂₀, a₂₁ (long) and a₈, a₉ (short).
const HANKEL_LONG: usize = 11;
const HANKEL_SHORT: usize = 5;

/// (−1)ᵏ/(k!)² and (−1)ᵏ/(2 k! (k + 1)!): the series of J₀(v) and J₁(v)/v in u = v²/4.
const SERIES: ([f64; SERIES_TERMS], [f64; SERIES_TERMS]) = {
    let mut j0 = [0.0; SERIES_TERMS];
    let mut j1 = [0.0; SERIES_TERMS];
    let mut t0 = 1.0;
    let mut t1 = 0.5;
    let mut k = 0;
    while k < SERIES_TERMS {
        j0[k] = t0;
        j1[k] = t1;
        let kf = (k + 1) as f64;
        t0 = -t0 / (kf * kf);
        t1 = -t1 / (kf * (kf + 1.0));
        k += 1;
    }
    (j0, j1)
};

/// The Hankel coefficients (−1)ᵏ a₂ₖ(ν) (for P) and (−1)ᵏ a₂ₖ₊₁(ν) (for Q), ν = 0 or 1.
const fn hankel_coefficients(nu: f64) -> ([f64; HANKEL_LONG], [f64; HANKEL_LONG]) {
    let mut p = [0.0; HANKEL_LONG];
    let mut q = [0.0; HANKEL_LONG];
    let mu = 4.0 * nu * nu;
    let mut a = 1.0; // a_k(ν)
    let mut k = 0;
    while k < 2 * HANKEL_LONG {
        let sign = if (k / 2) % 2 == 0 { 1.0 } else { -1.0 };
        if k % 2 == 0 {
            p[k / 2] = sign * a;
        } else {
            q[k / 2] = sign * a;
        }
        let odd = (2 * k + 1) as f64;
        a = a * (mu - odd * odd) / (8.0 * (k + 1) as f64);
        k += 1;
    }
    (p, q)
}

const HANKEL_0: ([f64; HANKEL_LONG], [f64; HANKEL_LONG]) = hankel_coefficients(0.0);
const HANKEL_1: ([f64; HANKEL_LONG], [f64; HANKEL_LONG]) = hankel_coefficients(1.0);

/// The Taylor coefficients of J₀ and of J₁ at each node.
struct Nodes {
    j0: [[f64; TAYLOR_TERMS]; NODE_COUNT],
    j1: [[f64; TAYLOR_TERMS]; NODE_COUNT],
}

fn nodes() -> &'static Nodes {
    static NODES: OnceLock<Box<Nodes>> = OnceLock::new();
    NODES.get_or_init(|| {
        let mut t = Box::new(Nodes {
            j0: [[0.0; TAYLOR_TERMS]; NODE_COUNT],
            j1: [[0.0; TAYLOR_TERMS]; NODE_COUNT],
        });
        for i in 0..NODE_COUNT {
            let v0 = NODE_MIN + i as f64 * NODE_STEP;
            let (j0, j1) = miller_j01(v0);
            let mut c = [0.0; TAYLOR_TERMS + 1];
            c[0] = j0;
            c[1] = -j1;
            for n in 0..TAYLOR_TERMS - 1 {
                let nf = n as f64;
                let prev = if n == 0 { 0.0 } else { c[n - 1] };
                c[n + 2] = -((nf + 1.0) * (nf + 1.0) * c[n + 1] + v0 * c[n] + prev)
                    / (v0 * (nf + 1.0) * (nf + 2.0));
            }
            for n in 0..TAYLOR_TERMS {
                t.j0[i][n] = c[n];
                t.j1[i][n] = -((n + 1) as f64) * c[n + 1];
            }
        }
        t
    })
}

/// (J₀(v), J₁(v)) for v > 0 by Miller's backward recurrence, normalised by
/// J₀ + 2 Σ J₂ₖ = 1 (used for the Taylor nodes, 1 ≤ v ≤ 25).
pub(crate) fn miller_j01(v: f64) -> (f64, f64) {
    let start = 2 * ((v + 50.0) / 2.0).ceil() as usize;
    let two_over_v = 2.0 / v;
    // f_{n+1}, f_n, running from n = start down to 0.
    let (mut above, mut here) = (0.0f64, 1.0f64);
    // Σ 2 f_{2k} over k ≥ 1 seen so far (Neumaier's compensated sum: the terms alternate).
    let (mut sum, mut comp) = (0.0f64, 0.0f64);
    let mut j1 = 0.0;
    let mut n = start;
    while n > 0 {
        if n.is_multiple_of(2) {
            let term = 2.0 * here;
            let s = sum + term;
            comp += if sum.abs() >= term.abs() {
                (sum - s) + term
            } else {
                (term - s) + sum
            };
            sum = s;
        }
        let below = (n as f64) * two_over_v * here - above;
        above = here;
        here = below;
        n -= 1;
        if n == 1 {
            j1 = here;
        }
    }
    let norm = here + (sum + comp);
    (here / norm, j1 / norm)
}

/// (J₀(v), J₁(v)) for real v: see the module documentation for the method and accuracy.
pub fn bessel_j01(v: f64) -> (f64, f64) {
    if v < 0.0 {
        let (j0, j1) = bessel_j01(-v);
        return (j0, -j1);
    }
    if v.is_nan() {
        return (f64::NAN, f64::NAN);
    }
    if v <= SERIES_MAX {
        let (j0, j1_over_v) = series(v);
        return (j0, v * j1_over_v);
    }
    if v < HANKEL_MIN {
        return taylor(v);
    }
    if v.is_infinite() {
        return (0.0, 0.0);
    }
    if v < HANKEL_SHORT_MIN {
        hankel::<HANKEL_LONG>(v)
    } else {
        hankel::<HANKEL_SHORT>(v)
    }
}

/// J₁(v)/v for real v (½ at v = 0, from the series without a division below v = 1;
/// 0 at ±∞, NaN for NaN).
pub fn j1_over_z(v: f64) -> f64 {
    let v = v.abs();
    if v <= SERIES_MAX {
        series(v).1
    } else {
        bessel_j01(v).1 / v
    }
}

/// (J₀(v), J₁(v)/v) by the power series, 0 ≤ v ≤ 1.
fn series(v: f64) -> (f64, f64) {
    let u = 0.25 * v * v;
    horner_pair(&SERIES.0, &SERIES.1, u)
}

/// (Σ aₙ xⁿ, Σ bₙ xⁿ) by Horner's rule, the two chains interleaved.
fn horner_pair<const N: usize>(a: &[f64; N], b: &[f64; N], x: f64) -> (f64, f64) {
    let (mut p, mut q) = (a[N - 1], b[N - 1]);
    for n in (0..N - 1).rev() {
        p = p * x + a[n];
        q = q * x + b[n];
    }
    (p, q)
}

/// (J₀(v), J₁(v)) from the nearest Taylor node, 1 < v < 25.
fn taylor(v: f64) -> (f64, f64) {
    let t = nodes();
    // Nearest node (v > 1: truncating v − 1 + h/2 is rounding).
    let i = (((v - NODE_MIN) / NODE_STEP + 0.5) as usize).min(NODE_COUNT - 1);
    let d = v - (NODE_MIN + i as f64 * NODE_STEP);
    horner_pair(&t.j0[i], &t.j1[i], d)
}

/// (J₀(v), J₁(v)) by Hankel's expansion with the first `N` terms of each of P and Q
/// (v ≥ 25, finite).
fn hankel<const N: usize>(v: f64) -> (f64, f64) {
    let r = 1.0 / v;
    let w = r * r;
    let (p0c, q0c) = &HANKEL_0;
    let (p1c, q1c) = &HANKEL_1;
    let (mut p0, mut q0, mut p1, mut q1) = (p0c[N - 1], q0c[N - 1], p1c[N - 1], q1c[N - 1]);
    for k in (0..N - 1).rev() {
        p0 = p0 * w + p0c[k];
        q0 = q0 * w + q0c[k];
        p1 = p1 * w + p1c[k];
        q1 = q1 * w + q1c[k];
    }
    q0 *= r;
    q1 *= r;
    let (s, c) = sin_cos(v);
    let amp = (FRAC_1_PI * r).sqrt();
    let j0 = amp * (p0 * (c + s) + q0 * (c - s));
    let j1 = amp * (p1 * (s - c) + q1 * (s + c));
    (j0, j1)
}

/// π/128 in three parts: C₁ and C₂ with 27 significant bits (so k·C₁, k·C₂ are exact for
/// k < 2²⁶), C₃ the next 53 bits (the rest is below 10⁻³⁶), from mpmath at 300 bits.
const STEP_1: f64 = 0.024_543_692_590_668_797;
const STEP_2: f64 = 1.550_146_209_311_487e-11;
const STEP_3: f64 = 8.939_357_384_546_612e-20;
/// 128/π.
const INV_STEP: f64 = 40.743_665_431_525_21;
/// Below this the multiple k of π/128 is below 2²⁶ − 1.
const SIN_COS_MAX: f64 = 1.6e6;

/// sin and cos of jπ/128, j = 0 … 255.
struct Angles {
    sin: [f64; 256],
    cos: [f64; 256],
}

fn angles() -> &'static Angles {
    static ANGLES: OnceLock<Box<Angles>> = OnceLock::new();
    ANGLES.get_or_init(|| {
        // The first octant, m π/128 for m ≤ 32, as hi + lo (hi its double, lo the rest):
        // sin(hi + lo) = sin hi + lo cos hi to 10⁻³², lo being below 10⁻¹⁷.
        let octant: Vec<(f64, f64)> = (0..=32)
            .map(|m| {
                let m = f64::from(m);
                let hi = m * STEP_1 + m * STEP_2;
                let lo = ((m * STEP_1 - hi) + m * STEP_2) + m * STEP_3;
                let (s, c) = hi.sin_cos();
                (s + lo * c, c - lo * s)
            })
            .collect();
        let mut t = Box::new(Angles {
            sin: [0.0; 256],
            cos: [0.0; 256],
        });
        for j in 0..256 {
            let m = j % 64;
            // The second octant by sin(π/2 − a) = cos a.
            let (s, c) = if m <= 32 {
                octant[m]
            } else {
                let (s, c) = octant[64 - m];
                (c, s)
            };
            // Quadrants by sin(a + π/2) = cos a, cos(a + π/2) = −sin a.
            (t.sin[j], t.cos[j]) = match j / 64 {
                0 => (s, c),
                1 => (c, -s),
                2 => (-s, -c),
                _ => (-c, s),
            };
        }
        t
    })
}

/// (sin v, cos v) for v ≥ 0 with one argument reduction: v = kπ/128 + r, |r| ≤ π/256, by
/// Cody & Waite's split constant (exact products, so r is good to 10⁻¹⁸ absolute), then
/// sin(a + r) = sin a + (sin a (cos r − 1) + cos a sin r) with sin a, cos a from a table of
/// the 256 multiples and sin r, cos r − 1 by their Taylor series through r⁷ and r⁶ (the
/// omitted terms are below 10⁻²⁰). Beyond 1.6·10⁶, where k·C₁ would no longer be exact, the
/// standard library's sin and cos.
fn sin_cos(v: f64) -> (f64, f64) {
    if v >= SIN_COS_MAX {
        return v.sin_cos();
    }
    let k = (v * INV_STEP + 0.5) as u32;
    let kf = f64::from(k);
    let r = ((v - kf * STEP_1) - kf * STEP_2) - kf * STEP_3;
    let r2 = r * r;
    let sin_r = r * (1.0 + r2 * (-1.0 / 6.0 + r2 * (1.0 / 120.0 - r2 / 5040.0)));
    let cos_r_1 = r2 * (-0.5 + r2 * (1.0 / 24.0 - r2 / 720.0));
    let t = angles();
    let j = (k % 256) as usize;
    let (sa, ca) = (t.sin[j], t.cos[j]);
    (
        sa + (sa * cos_r_1 + ca * sin_r),
        ca + (ca * cos_r_1 - sa * sin_r),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64;

    /// The oscillation's envelope √(2/(πv)), capped at 1 (|J₀|, |J₁| ≤ 1, DLMF 10.14.1):
    /// where J has zeros only an error relative to this means anything.
    fn envelope(v: f64) -> f64 {
        (2.0 * FRAC_1_PI / v).sqrt().min(1.0)
    }

    fn amos(v: f64) -> (f64, f64) {
        let z = Complex64::new(v, 0.0);
        (
            complex_bessel::besselj(0.0, z).unwrap().re,
            complex_bessel::besselj(1.0, z).unwrap().re,
        )
    }

    #[test]
    fn special_values() {
        assert_eq!(bessel_j01(0.0), (1.0, 0.0));
        assert_eq!(bessel_j01(f64::INFINITY), (0.0, 0.0));
        assert_eq!(bessel_j01(f64::NEG_INFINITY), (0.0, 0.0));
        let (a, b) = bessel_j01(f64::NAN);
        assert!(a.is_nan() && b.is_nan());
        assert!(j1_over_z(f64::NAN).is_nan());
        assert_eq!(j1_over_z(0.0), 0.5);
        assert_eq!(j1_over_z(f64::INFINITY), 0.0);
        for v in [0.3, 1.7, 24.0, 30.0, 1e4] {
            let (a, b) = bessel_j01(v);
            assert_eq!(bessel_j01(-v), (a, -b), "{v}");
            assert_eq!(j1_over_z(-v), j1_over_z(v), "{v}");
        }
        // The smallest arguments: J₀ = 1 − v²/4 rounds to 1, J₁ = v/2 exactly.
        assert_eq!(bessel_j01(1e-300), (1.0, 5e-301));
    }

    /// J₀, J₁ at the arguments of A&S Table 9.1 (which lists them to 15 decimals) and at
    /// large ones, the digits from mpmath 1.3.0 at 40 significant digits. Tolerance 10⁻¹⁵ of
    /// the envelope (absolute where J is O(1)): the table's last place; measured ≤ 3.2·10⁻¹⁶
    /// (v < 25) and ≤ 4.2·10⁻¹⁶ of the envelope (v ≥ 25) on 6000 random arguments.
    #[test]
    fn published_values() {
        #[rustfmt::skip]
        let table = [
            (0.5, 0.938_469_807_240_812_9, 0.242_268_457_674_873_9),
            (1.0, 0.765_197_686_557_966_6, 0.440_050_585_744_933_5),
            (2.0, 0.223_890_779_141_235_67, 0.576_724_807_756_873_4),
            (3.0, -0.260_051_954_901_933_45, 0.339_058_958_525_936_5),
            (4.0, -0.397_149_809_863_847_35, -0.066_043_328_023_549_13),
            (5.0, -0.177_596_771_314_338_3, -0.327_579_137_591_465_23),
            (6.0, 0.150_645_257_250_996_92, -0.276_683_858_127_565_63),
            (7.0, 0.300_079_270_519_555_6, -0.004_682_823_482_345_833),
            (8.0, 0.171_650_807_137_553_9, 0.234_636_346_853_914_63),
            (9.0, -0.090_333_611_182_876_14, 0.245_311_786_573_325_28),
            (10.0, -0.245_935_764_451_348_35, 0.043_472_746_168_861_44),
            (12.0, 0.047_689_310_796_833_535, -0.223_447_104_490_627_6),
            (15.0, -0.014_224_472_826_780_772, 0.205_104_038_613_522_75),
            (17.0, -0.169_854_252_151_183_55, -0.097_668_492_757_780_65),
            (30.0, -0.086_367_983_581_040_21, -0.118_751_062_616_622_94),
            (100.0, 0.019_985_850_304_223_122, -0.077_145_352_014_112_16),
            (1000.0, 0.024_786_686_152_420_176, 0.004_728_311_907_089_524),
            (12345.678, 3.058_671_332_275_824_4e-05, -0.007_180_894_964_739_374),
            (1e5, -0.001_719_201_116_235_972_3, 0.001_846_757_562_882_567_7),
            (1e6, 0.000_331_043_013_739_873_76, -0.000_725_968_356_813_763),
        ];
        for (v, j0, j1) in table {
            let (a, b) = bessel_j01(v);
            let tol = 1e-15 * envelope(v);
            assert!((a - j0).abs() <= tol, "J0({v}) = {a:e}, published {j0:e}");
            assert!((b - j1).abs() <= tol, "J1({v}) = {b:e}, published {j1:e}");
        }
    }

    /// The tolerance against complex-bessel: 2·10⁻¹⁵ absolute below v = 25 and
    /// 2·10⁻¹⁵ of the envelope above. Both sides' errors add: measured against mpmath
    /// (40 digits) on 6000 random arguments, this module is within 3.2·10⁻¹⁶ absolute below
    /// 25 and 4.2·10⁻¹⁶ of the envelope above, and Amos within 1.0·10⁻¹⁵ absolute
    /// (largest near v = 15) and 6.7·10⁻¹⁶ of the envelope. No ulp(v) term is needed at large
    /// v: this module takes sin v and cos v of the exact argument (never v − π/4), and Amos
    /// agrees with mpmath to 4.3·10⁻¹⁶ of the envelope up to v = 10⁶.
    fn tolerance(v: f64) -> f64 {
        if v < HANKEL_MIN {
            2e-15
        } else {
            2e-15 * envelope(v)
        }
    }

    /// Checks `v` against Amos, returning the larger difference in units of the tolerance.
    fn check(v: f64) -> f64 {
        let (a, b) = bessel_j01(v);
        let (c, d) = amos(v);
        let tol = tolerance(v);
        assert!(
            (a - c).abs() <= tol && (b - d).abs() <= tol,
            "v = {v}: ({a:e}, {b:e}), Amos ({c:e}, {d:e}), tolerance {tol:e}"
        );
        (a - c).abs().max((b - d).abs()) / tol
    }

    #[test]
    fn agrees_with_complex_bessel_dense() {
        let mut worst: f64 = 0.0;
        // Log-spaced over [10⁻⁶, 10⁵] (11 decades × 1000) and every 0.002 on [0, 30].
        for i in 0..=11_000 {
            worst = worst.max(check(1e-6 * 10f64.powf(f64::from(i) / 1000.0)));
        }
        for i in 0..=15_000 {
            worst = worst.max(check(f64::from(i) * 0.002));
        }
        // Either side of each change of method, and of a few Taylor cells' edges.
        for edge in [
            SERIES_MAX,
            1.125,
            12.875,
            24.875,
            HANKEL_MIN,
            HANKEL_SHORT_MIN,
        ] {
            let mut v = edge;
            for _ in 0..4 {
                worst = worst.max(check(v));
                v = v.next_down();
            }
            let mut v = edge;
            for _ in 0..4 {
                v = v.next_up();
                worst = worst.max(check(v));
            }
        }
        eprintln!("largest difference from Amos: {worst:.2} of the tolerance");
    }

    /// Near the zeros, where only the absolute error means anything: the first five of J₀ and
    /// J₁ (A&S Table 9.5; digits from mpmath) and McMahon's expansion (A&S 9.5.12) for the
    /// s-th zero with s up to 3·10⁴ (v ≈ 10⁵). At a double z within δ of a zero of Jᵥ,
    /// |Jᵥ(z)| ≤ |Jᵥ′| δ + error ≤ envelope·(δ + 10⁻¹⁵); δ is half an ulp of z plus, for
    /// McMahon's three terms, below 10⁻⁹ at s ≥ 100 (the next term is O(β⁻⁵)).
    #[test]
    fn near_the_zeros() {
        let zeros = [
            (2.404_825_557_695_773, 3.831_705_970_207_512_5),
            (5.520_078_110_286_311, 7.015_586_669_815_619),
            (8.653_727_912_911_013, 10.173_468_135_062_722),
            (11.791_534_439_014_281, 13.323_691_936_314_223),
            (14.930_917_708_487_787, 16.470_630_050_877_634),
        ];
        for (z0, z1) in zeros {
            for (z, nu) in [(z0, 0), (z1, 1)] {
                let (a, b) = bessel_j01(z);
                let at_zero = if nu == 0 { a } else { b };
                let tol = envelope(z) * (0.5 * (z.next_up() - z) + 1e-15);
                assert!(at_zero.abs() <= tol, "J{nu}({z}) = {at_zero:e}");
                // And around it, against Amos.
                for k in -20..=20 {
                    check(z * (1.0 + f64::from(k) * 1e-9));
                }
            }
        }
        for s in [100u32, 101, 1000, 3183, 10_000, 31_831] {
            let s = f64::from(s);
            let beta0 = (s - 0.25) * std::f64::consts::PI;
            let z0 = beta0 + 1.0 / (8.0 * beta0) - 31.0 / (384.0 * beta0.powi(3));
            let beta1 = (s + 0.25) * std::f64::consts::PI;
            let z1 = beta1 - 3.0 / (8.0 * beta1) + 3.0 / (128.0 * beta1.powi(3));
            for (z, nu) in [(z0, 0), (z1, 1)] {
                let (a, b) = bessel_j01(z);
                let at_zero = if nu == 0 { a } else { b };
                // δ: the rounding of β (an ulp of z) and of z, and McMahon's remainder.
                let tol = envelope(z) * (2.0 * (z.next_up() - z) + 1e-9 / s + 1e-15);
                assert!(
                    at_zero.abs() <= tol,
                    "J{nu}({z}) = {at_zero:e}, tol {tol:e}"
                );
                for k in -20..=20 {
                    check(z + f64::from(k) * 1e-3);
                }
            }
        }
    }

    /// The Taylor nodes' values from Miller's recurrence against Amos.
    #[test]
    fn miller_nodes() {
        for i in 0..NODE_COUNT {
            let v0 = NODE_MIN + i as f64 * NODE_STEP;
            let (a, b) = miller_j01(v0);
            let (c, d) = amos(v0);
            assert!(
                (a - c).abs() <= 2e-15 && (b - d).abs() <= 2e-15,
                "{v0}: {a:e} {b:e} vs {c:e} {d:e}"
            );
        }
    }

    #[test]
    fn j1_over_z_is_the_ratio() {
        // Four terms of the series: the fifth is below 10⁻¹⁸ of ½ for v ≤ 0.01.
        for v in [1e-200f64, 1e-8, 1e-3, 0.01] {
            let direct = 0.5 * (1.0 - v * v / 8.0 + v.powi(4) / 192.0 - v.powi(6) / 9216.0);
            assert!((j1_over_z(v) - direct).abs() <= 1e-15 * direct, "{v}");
        }
        // J₁(1), A&S Table 9.1.
        assert!((j1_over_z(1.0) - 0.440_050_585_744_933_5).abs() <= 1e-15);
        for v in [1.0f64.next_up(), 3.0, 24.9, 25.1, 1e3, 1e5] {
            assert_eq!(j1_over_z(v), bessel_j01(v).1 / v, "{v}");
        }
    }

    /// The one-reduction sin and cos against the standard library's (each within an ulp or
    /// so; measured 1.1·10⁻¹⁶, tolerance ulp(1) = 2.2·10⁻¹⁶), on 2·10⁵ arguments over [25, 1.6·10⁶] and either side of the table's cells.
    #[test]
    fn sin_cos_matches_std() {
        let mut worst: f64 = 0.0;
        let mut probe = |v: f64| {
            let (s, c) = sin_cos(v);
            let (s0, c0) = v.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        };
        for i in 0..200_000 {
            probe(25.0 * (SIN_COS_MAX / 25.0).powf(f64::from(i) / 199_999.0));
        }
        for k in [1019u32, 4096, 65_535, 1 << 20, 65_000_000] {
            let edge = (f64::from(k) + 0.5) * std::f64::consts::PI / 128.0;
            for d in [-1e-9, 0.0, 1e-9] {
                probe(edge + d);
            }
        }
        eprintln!("largest difference from std sin/cos: {worst:e}");
        assert!(worst <= 2.3e-16, "{worst:e}");
    }
}
