//! Light as a function of wavelength, and how it turns into colour.
//!
//! This layer sits just above [`water`](crate::water) and below everything that scatters or
//! renders; it uses nothing but [`error`](crate::error).
//!
//! * [`cie`]: the CIE 1931 2° colour-matching functions x̄, ȳ, z̄ (1 nm, 360–830 nm).
//! * [`xyz`]: tristimulus integrals X, Y, Z of a spectrum (trapezoid rule) and the
//!   chromaticity (x, y).
//! * [`solar`]: the ASTM G-173-03 solar spectra, extraterrestrial and direct + circumsolar.
//! * [`blackbody`]: Planck's law, and a blackbody sun of 5778 K seen from the Earth.
//! * [`srgb`]: XYZ ↔ linear sRGB (IEC 61966-2-1, D65), the sRGB transfer curve and gamut
//!   mapping.
//! * [`ciede2000`]: CIE L*a*b* and the colour differences ΔE*ab and CIEDE2000 ΔE₀₀.
//! * [`tabulated`]: the interpolated tables behind `cie` and `solar`.
//!
//! A spectrum is anything that implements [`Spectrum`]: a closure `Fn(f64) -> f64` of the
//! wavelength in nm, or one of the tabulated or analytic spectra here, which can refuse a
//! wavelength outside their domain with an [`Error`](crate::Error) instead of inventing a
//! value.
//!
//! ```
//! use droplet::spectrum::{blackbody::Blackbody, solar::AstmG173, srgb, xyz};
//!
//! // The sun above the atmosphere, over the visible range at the table's 1 nm.
//! let sun = xyz::xyz_of(&AstmG173::Extraterrestrial, 380.0, 780.0, 1.0)?;
//! let [x, y] = xyz::chromaticity(sun)?;
//! assert!((x - 0.3234).abs() < 1e-4 && (y - 0.3327).abs() < 1e-4);
//!
//! // Equal energy: any closure of the wavelength is a spectrum.
//! let e = xyz::xyz_of(&|_l: f64| 1.0, 360.0, 830.0, 1.0)?;
//! assert!((e[1] - 106.857).abs() < 1e-3);
//!
//! // A 5778 K blackbody, scaled to a display white, as 8-bit-ready sRGB.
//! let bb = xyz::xyz_of(&Blackbody::sun(), 360.0, 830.0, 1.0)?;
//! let rgb = srgb::xyz_to_srgb(bb.map(|c| c / bb[1]), srgb::GamutMapping::Desaturate)?;
//! assert!(rgb.iter().all(|c| (0.0..=1.0).contains(c)));
//! # Ok::<(), droplet::Error>(())
//! ```

pub mod blackbody;
pub mod cie;
pub mod ciede2000;
pub mod solar;
pub mod srgb;
pub mod tabulated;
pub mod xyz;

use crate::error::{Range, Result};

/// The positive reals (0, ∞): the domain of wavelengths in nm and of temperatures in K.
pub const POSITIVE: Range = Range {
    min: 0.0,
    max: f64::INFINITY,
    min_inclusive: false,
    max_inclusive: false,
};

/// A spectral quantity: a value at each vacuum wavelength in nm.
///
/// Closures `Fn(f64) -> f64` are spectra (they accept every wavelength); the spectra of this
/// layer return an [`Error`](crate::Error) for a wavelength outside their domain. A closure
/// passed where a `Spectrum` is expected needs its argument's type written out
/// (`|l: f64| …`), because Rust infers closure types only from `Fn` bounds.
pub trait Spectrum {
    /// The value at `wavelength_nm`.
    fn value(&self, wavelength_nm: f64) -> Result<f64>;
}

impl<F: Fn(f64) -> f64> Spectrum for F {
    fn value(&self, wavelength_nm: f64) -> Result<f64> {
        Ok(self(wavelength_nm))
    }
}
