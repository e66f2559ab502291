//! Tristimulus values X, Y, Z of a spectrum, and its chromaticity (x, y).
//!
//! X = ∫ S(λ) x̄(λ) dλ, Y = ∫ S(λ) ȳ(λ) dλ, Z = ∫ S(λ) z̄(λ) dλ, with the CIE 1931 2°
//! functions of [`cie`] and **the trapezoid rule**: on a grid
//! λ₀ < … < λₙ, ∫ f dλ ≈ Σᵢ (λᵢ₊₁ − λᵢ)(fᵢ + fᵢ₊₁)/2. No normalising constant is applied:
//! the integrals carry the unit of S times nm (for an irradiance in W m⁻² nm⁻¹, X, Y, Z are
//! in W m⁻²; times 683 lm W⁻¹, Y is the illuminance in lux). Divide by a reference Y to get
//! relative values.
//!
//! colour-science's `sd_to_XYZ(..., method="Integration")` sums Σ fᵢ Δλ instead (the
//! rectangle rule, every point at full weight). On the same grid the two differ by exactly
//! half the two end terms, (f₀ + fₙ) Δλ/2: for the solar spectra here about 2·10⁻⁷ of Y
//! over 380–780 nm and 10⁻⁸ over 360–830 nm, where the CMFs are nearly 0. The tests check
//! both numbers.

use crate::error::{Error, Range, Result};
use crate::quadrature::trapezoid;
use crate::spectrum::{POSITIVE, Spectrum, cie};

/// The most intervals [`xyz_of`] evaluates (10⁸), so that a tiny step cannot hang a caller.
pub const MAX_INTERVALS: f64 = 1e8;

/// (X, Y, Z) = ∫ S(λ) (x̄, ȳ, z̄)(λ) dλ over lo_nm ≤ λ ≤ hi_nm by the trapezoid rule on the
/// uniform grid λᵢ = lo_nm + i step_nm, i = 0 … n, with λₙ = hi_nm.
///
/// `hi_nm − lo_nm` must be a whole number of steps (to 10⁻⁹ relative) and at most
/// [`MAX_INTERVALS`] steps. The colour-matching functions are 0 outside 360–830 nm, so a
/// wider range adds nothing. A non-finite value of the spectrum is an error naming the
/// wavelength.
///
/// ```
/// use droplet::spectrum::xyz::{chromaticity, xyz_of};
/// let e = xyz_of(&|_l: f64| 1.0, 360.0, 830.0, 1.0)?; // equal energy
/// let [x, y] = chromaticity(e)?;
/// assert!((x - 1.0 / 3.0).abs() < 1e-4 && (y - 1.0 / 3.0).abs() < 1e-4);
/// # Ok::<(), droplet::Error>(())
/// ```
pub fn xyz_of<S: Spectrum + ?Sized>(
    spectrum: &S,
    lo_nm: f64,
    hi_nm: f64,
    step_nm: f64,
) -> Result<[f64; 3]> {
    POSITIVE.check("lo_nm", lo_nm)?;
    Range {
        min: lo_nm,
        ..POSITIVE
    }
    .check("hi_nm", hi_nm)?;
    let span = hi_nm - lo_nm;
    Range::closed(span / MAX_INTERVALS, span).check("step_nm", step_nm)?;
    let n = (span / step_nm).round();
    if (n * step_nm - span).abs() > 1e-9 * span {
        return Err(Error::InvalidInput {
            name: "step_nm",
            reason: format!(
                "{step_nm} nm does not divide the range [{lo_nm}, {hi_nm}] nm into whole steps"
            ),
        });
    }
    let n = n as usize;
    let mut sum = [0.0; 3];
    for i in 0..=n {
        let l = if i == n {
            hi_nm
        } else {
            lo_nm + i as f64 * step_nm
        };
        let w = trapezoid::uniform_weight(i, n, step_nm);
        let s = value_checked(spectrum, l)?;
        let c = cie::cmf(l)?;
        for k in 0..3 {
            sum[k] += w * s * c[k];
        }
    }
    Ok(sum)
}

/// [X, Y, Z] of a sampled spectrum (λᵢ, Sᵢ) by the trapezoid rule on its own grid, which
/// may be non-uniform. The wavelengths must be positive, finite and strictly increasing, the
/// values finite, the two slices of equal length ≥ 2.
///
/// ```
/// use droplet::spectrum::xyz::{xyz_of, xyz_of_samples};
/// let l: Vec<f64> = (360..=830).map(f64::from).collect();
/// let s: Vec<f64> = l.iter().map(|&l| (l / 500.0).powi(2)).collect();
/// let a = xyz_of_samples(&l, &s)?;
/// let b = xyz_of(&|l: f64| (l / 500.0).powi(2), 360.0, 830.0, 1.0)?;
/// assert!((0..3).all(|k| (a[k] - b[k]).abs() < 1e-12 * b[k]));
/// # Ok::<(), droplet::Error>(())
/// ```
pub fn xyz_of_samples(wavelengths_nm: &[f64], values: &[f64]) -> Result<[f64; 3]> {
    if wavelengths_nm.len() != values.len() || values.len() < 2 {
        return Err(Error::InvalidInput {
            name: "values",
            reason: format!(
                "need as many values as wavelengths, at least 2 (got {} wavelengths, {} values)",
                wavelengths_nm.len(),
                values.len()
            ),
        });
    }
    let mut prev: Option<(f64, f64, [f64; 3])> = None;
    let mut sum = [0.0; 3];
    for (&l, &s) in wavelengths_nm.iter().zip(values) {
        POSITIVE.check("wavelengths_nm", l)?;
        finite("values", l, s)?;
        let c = cie::cmf(l)?;
        if let Some((l0, s0, c0)) = prev {
            if l <= l0 {
                return Err(Error::InvalidInput {
                    name: "wavelengths_nm",
                    reason: format!("must increase strictly, but {l} follows {l0}"),
                });
            }
            for k in 0..3 {
                sum[k] += trapezoid::cell(l - l0, s0 * c0[k], s * c[k]);
            }
        }
        prev = Some((l, s, c));
    }
    Ok(sum)
}

/// The chromaticity (x, y) = (X, Y)/(X + Y + Z). X + Y + Z must be finite and non-zero.
pub fn chromaticity(xyz: [f64; 3]) -> Result<[f64; 2]> {
    let sum = xyz[0] + xyz[1] + xyz[2];
    if !sum.is_finite() || sum == 0.0 || xyz.iter().any(|v| !v.is_finite()) {
        return Err(Error::InvalidInput {
            name: "xyz",
            reason: format!(
                "X + Y + Z must be finite and non-zero to have a chromaticity, got {xyz:?}"
            ),
        });
    }
    Ok([xyz[0] / sum, xyz[1] / sum])
}

/// XYZ of the chromaticity (x, y) at luminance Y: X = x Y/y, Z = (1 − x − y) Y/y. x and y
/// must be finite with y ≠ 0, and Y finite.
pub fn xyz_from_chromaticity(xy: [f64; 2], luminance_y: f64) -> Result<[f64; 3]> {
    if xy[1] == 0.0 || !(xy[0].is_finite() && xy[1].is_finite()) {
        return Err(Error::InvalidInput {
            name: "xy",
            reason: format!("need finite x, y with y ≠ 0, got {xy:?}"),
        });
    }
    Range {
        min: f64::NEG_INFINITY,
        ..POSITIVE
    }
    .check("luminance_y", luminance_y)?;
    let [x, y] = xy;
    Ok([
        x * luminance_y / y,
        luminance_y,
        (1.0 - x - y) * luminance_y / y,
    ])
}

/// The spectrum's value at `l`, as an error if it is not finite.
fn value_checked<S: Spectrum + ?Sized>(spectrum: &S, l: f64) -> Result<f64> {
    let s = spectrum.value(l)?;
    finite("spectrum", l, s)
}

fn finite(name: &'static str, l: f64, s: f64) -> Result<f64> {
    if s.is_finite() {
        Ok(s)
    } else {
        Err(Error::InvalidInput {
            name,
            reason: format!("value {s} at {l} nm is not finite"),
        })
    }
}
