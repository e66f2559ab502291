//! Fraunhofer diffraction by a disc of the drop's cross-section: the forward peak that ray
//! optics adds to its orders (Bohren & Huffman 1983, §4.4; van de Hulst 1957, §8.3), with
//! J₀, J₁ from [`special::bessel`](crate::special::bessel) (series, Taylor nodes and Hankel's
//! expansion; valid for every real argument).

use std::f64::consts::PI;

use crate::special::bessel::{bessel_j01, j1_over_z};

/// Fraunhofer diffraction by the projected disc, per polarisation, in |S|²/x² units:
///
/// ```text
/// |S|²/x² = (x²/4) (2 J₁(xθ)/(xθ))²        (= x²/4 at θ = 0),
/// ```
///
/// the Airy pattern of a disc of radius a (van de Hulst §8.3; formula sheet §2.4). In the
/// small-angle measure 2πθ dθ it carries π (one projected area) per polarisation, the
/// encircled part within θ being π(1 − J₀²(xθ) − J₁²(xθ)) (Rayleigh): with the geometric
/// orders' π this gives Q_ext = 2. Its tail at large θ is that of a sharp-edged disc; the
/// sphere's own diffraction is much weaker there (Debye p = 0 at 90°, x = 1000, equals the
/// pure reflection r²/4 to 2·10⁻⁴, §4.4), but the tail carries < 1% of the local intensity
/// for x ≥ 1000. Returns NaN only for NaN input; x and θ are taken as |x|, |θ|.
pub fn diffraction_intensity(x: f64, theta_rad: f64) -> f64 {
    let j = j1_over_z(x.abs() * theta_rad.abs());
    x * x * j * j
}

/// The Fraunhofer amplitude S₁ = S₂ = x² J₁(xθ)/(xθ) (real, Bohren & Huffman convention:
/// S(0) = x²/2, which by the optical theorem Q_ext = 4 Re S(0)/x² is Q_ext = 2).
pub fn diffraction_amplitude(x: f64, theta_rad: f64) -> f64 {
    let x = x.abs();
    let v = x * theta_rad.abs();
    x * x * j1_over_z(v)
}

/// The energy of the Fraunhofer pattern inside the cone θ (paraxial measure 2πθ dθ) per
/// polarisation, in a² units: π(1 − J₀²(xθ) − J₁²(xθ)) (Rayleigh's encircled energy).
pub fn diffraction_encircled_energy(x: f64, theta_rad: f64) -> f64 {
    let v = x.abs() * theta_rad.abs();
    let (j0, j1) = bessel_j01(v);
    PI * (1.0 - j0 * j0 - j1 * j1)
}

/// The Fraunhofer pattern's mean cosine, 1 − ⟨θ²⟩/2 with ⟨θ²⟩ integrated to θ = π:
/// 1 − (π²/2)[J₁²(v) − J₀(v)J₂(v)], v = πx (∫₀^V v J₁² dv = (V²/2)(J₁² − J₀J₂)).
pub(crate) fn diffraction_mean_cosine(x: f64) -> f64 {
    let v = PI * x;
    let (j0, j1) = bessel_j01(v);
    let j2 = 2.0 * j1 / v - j0;
    (1.0 - 0.5 * PI * PI * (j1 * j1 - j0 * j2)).clamp(-1.0, 1.0)
}
