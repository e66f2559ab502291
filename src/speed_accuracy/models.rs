//! Speed against accuracy for the droplet models: the bow of the default rain drops from each
//! model and setting, as one point (wall time, error against the converged answer).
//!
//! # The job
//!
//! Drops of median radius 500 µm with a 10 % lognormal spread (σ_r/⟨r⟩ = 0.1), water at
//! 20 °C (IAPWS R9-97 index), lit by the sun's disc (ρ = 0.2665°). Each point produces the
//! phase function p(θ, λ) on θ ∈ [124°, 146°] every 0.01° at 380–780 nm every 20 nm (21
//! wavelengths); the study then averages it over the sun's disc with
//! [`sun_disc_average`] and compares it with the reference on
//! θ ∈ [125°, 145°] only, a degree inside the evaluated range, so the disc average is never
//! truncated where it is compared.
//!
//! * **Reference**: Lorenz–Mie, size-averaged over [`ModelStudy::reference_radii`] = 128
//!   radii of [`SizeDistribution::quadrature`]. Doubling to 256 radii changes it by
//!   2.8·10⁻³ in phase error and 0.12 in mean ΔE₀₀ (measured with
//!   [`ModelStudy::check_reference`]; at 550 nm alone the changes 16→32→64→128→256 were
//!   7.8, 5.2, 4.0, 2.0 ·10⁻³): the size average converges only as ~n^{−1/2}, because at a
//!   fixed angle the Mie ripple oscillates in x with periods (Δx ≈ 1 to 9) far below the
//!   node spacing (Δx ≈ 40 at 550 nm and 128 radii), so the nodes sample it like random
//!   draws and only the sun's disc damps it. Errors below ~3·10⁻³ (phase) or ~0.1 (ΔE) are
//!   therefore not resolved by this reference; 256 radii would cost another 7 s and still
//!   leave ~2·10⁻³.
//! * **Angles**: 0.01° is fine enough for the reference: after the sun's disc, p on 0.01°
//!   differs from p on 0.00125° by ≤ 1.3·10⁻⁴ (relative L1, 380–780 nm, monodisperse or
//!   averaged), 20 times below the reference's own residual. (The quick preset's 0.02° gives
//!   up to 3·10⁻³ at 380 nm.)
//! * **Mie** size-averaged at fewer radii, and monodisperse (one drop of 500 µm: the fine
//!   ripple and the full-contrast supernumeraries that the spread washes out).
//! * **Airy** ([`AiryModel::new`]`(10)`), **geometric optics**
//!   ([`Geometric::new`]`(10, GeometricTerms::ALL)`: orders 0–10, absorption, diffraction) and
//!   **geometric optics with interference** ([`GeometricInterference::new`]`(10,
//!   GeometricTerms::ALL)`), each size-averaged and monodisperse.
//! * **The paper's ray-shooting histogram** ([`RayMc`], unpolarised), monodisperse as in the
//!   paper, at 10⁴–10⁷ rays per wavelength in 1800 equal buckets of cos θ (the crate's
//!   default: 0.095° wide at the primary bow; the paper does not state its count). Each θ of
//!   the grid takes the value of the bucket that holds cos θ.
//!
//! # What is compared: the light each model sends into the bow
//!
//! Every model is expressed alike, as its mean differential cross-section per drop over the
//! mean geometric cross-section of its drops, Ī(θ) = ⟨dσ/dΩ⟩/⟨a²⟩ (Mie's |S|²/x² units,
//! unpolarised), divided by the reference's π Q̄_sca(λ):
//!
//! p(θ, λ) = Ī_model(θ, λ) / (π Q̄_sca,ref(λ)),
//!
//! so that the reference is exactly its own phase function (p = ⟨dσ/dΩ⟩/⟨C_sca⟩) and every
//! other model is judged on the light it sends into the bow, not on its own normalisation:
//! the ray histogram has no diffraction (Q = 1, not 2), and normalised over the sphere on its
//! own it would put twice the light into the bow. For the other models Q_sca is within
//! 0.5 % of the reference's, so this is their own phase function to that precision.
//!
//! # The two errors
//!
//! 1. **Phase**: the integrated relative error ∫_bow |p − p_ref| dΩ / ∫_bow p_ref dΩ over
//!    θ ∈ [125°, 145°] ([`phase_change`], solid-angle weights), averaged over the wavelengths.
//! 2. **Colour**: the bow's colour at each θ,
//!    XYZ(θ) = ∫ (x̄, ȳ, z̄)(λ) S(λ) p̄(θ, λ) dλ, with S the ASTM G-173 extraterrestrial sun
//!    and the trapezoid rule on the study's wavelengths (the same quadrature for every
//!    point), converted to CIELAB against a white of the sun's own chromaticity, XYZ_n =
//!    XYZ_sun · Y_peak/Y_sun, where Y_peak is the reference's largest Y on [125°, 145°]: the
//!    brightest point of the reference bow is L* = 100. The error is the mean CIEDE2000
//!    difference ([`ciede2000`], k_L = k_C = k_H = 1) over θ ∈ [127°, 145°], every grid
//!    angle weighted alike, as the pixels across a rendered bow would be. It is the colour
//!    of single-scattered sunlight seen against a black sky — no sky light, no multiple
//!    scattering, no tone mapping — and stands in for the mean ΔE of a rendered bow against
//!    the converged one.
//!
//! # Time
//!
//! The wall time ([`std::time::Instant`]) of producing that point's p(θ, λ) at every
//! wavelength, and nothing else: the sun's disc average, the errors and the colour are the
//! study's, the same for every point, and not counted. Every point runs its wavelengths in
//! parallel with rayon on all the machine's cores (2 here), each model with its own inner
//! parallelism (over radii in [`size_average`], over angles in the geometric models, over ray
//! chunks in [`RayMc`]). A size average includes the model's efficiencies at every radius,
//! as [`size_average`] computes them. Times are from one run, on a machine that may be
//! doing other work; `cargo bench` gives the careful per-model numbers.
//!
//! # Measured
//!
//! The default study on the README's machine (2 vCPUs), one run: **63 s** wall in all (84 s
//! of CPU; 143 s when other jobs shared the machine, with the same errors).
//!
//! | model | setting | seconds | phase error | ΔE₀₀ |
//! | --- | --- | --- | --- | --- |
//! | mie | 128 radii (reference) | 6.64 | 0 | 0 |
//! | mie | 4 radii | 0.22 | 2.78e-2 | 0.740 |
//! | mie | 8 radii | 0.43 | 1.44e-2 | 0.615 |
//! | mie | 16 radii | 0.84 | 6.10e-3 | 0.198 |
//! | mie | 32 radii | 1.67 | 4.85e-3 | 0.141 |
//! | mie | 64 radii | 3.38 | 4.06e-3 | 0.148 |
//! | mie | monodisperse | 0.058 | 3.23e-2 | 0.883 |
//! | airy | 16 radii | 4.84 | 2.07e-2 | 0.852 |
//! | airy | monodisperse | 0.30 | 4.58e-2 | 1.492 |
//! | geometric | 16 radii | 7.02 | 1.07e-1 | 2.486 |
//! | geometric | monodisperse | 0.52 | 1.06e-1 | 2.481 |
//! | geometric-interference | 16 radii | 11.4 | 5.73e-2 | 1.909 |
//! | geometric-interference | monodisperse | 0.71 | 7.68e-2 | 2.306 |
//! | ray-mc | 1e4 rays, 1800 buckets | 0.021 | 2.88e-1 | 10.48 |
//! | ray-mc | 1e5 rays | 0.20 | 1.63e-1 | 5.53 |
//! | ray-mc | 1e6 rays | 2.28 | 1.30e-1 | 3.19 |
//! | ray-mc | 1e7 rays | 19.7 | 1.23e-1 | 2.90 |
//! | mie | 256 radii (reference check) | — | 2.81e-3 | 0.116 |
//!
//! The errors are deterministic (the same to every digit in three runs); the times are not:
//! on a shared machine every point took 1.5–3 times as long (the reference check: 24.9 s
//! in a run where the reference took 15.7 s).
//!
//! * **Mie is the whole Pareto front** (with the 10⁴-ray histogram only as the fastest,
//!   worst point): with this Mie kernel one monodisperse Mie answer (0.06 s) is faster than
//!   any approximation and more accurate than all but size-averaged Airy, which costs 80
//!   times more; 16 radii (0.8 s) are within 6·10⁻³ and ΔE 0.2, below the ~1 ΔE that is
//!   visible.
//! * **Geometric optics** misses the bow's shape by ~11 % (ΔE 2.5) whatever the size
//!   average: its Descartes angle does not depend on the radius, and it has no
//!   supernumeraries and no light in Alexander's band. **The interference sum** has the
//!   supernumeraries and halves that at 16 radii; **Airy** is the best approximation
//!   (2 %, ΔE 0.85), still 3.4 times Mie's 16-radii error at 6 times its time.
//! * **The ray histogram** converges to ray optics, not to the bow: its error falls as
//!   N^{−1/2} against its own limit (`tests/speed_accuracy_models.rs`), but against the
//!   reference it flattens at ray optics' 11 % from 10⁶ rays; 10⁷ rays take 20 s for ΔE 2.9.
//!
//! # Wavelengths: 20 nm
//!
//! 21 wavelengths every 20 nm. The colour integral converges quickly in the step (the CIE
//! functions are smooth on a 20 nm scale, and every point shares the quadrature, so what
//! matters is that the errors compare like with like); every wavelength costs the same, so
//! 25 nm (17 wavelengths) would save 19 % of the time, and 10 nm would double it. The study
//! keeps 20 nm to stay within ~90 s on 2 cores.
//!
//! # Example
//!
//! ```no_run
//! use droplet::speed_accuracy::models::ModelStudy;
//!
//! let result = ModelStudy::default().run(&|msg| eprintln!("{msg}"))?;
//! for p in result.pareto() {
//!     println!("{} {}: {:.2} s, {:.2e}, ΔE {:.2}", p.model, p.setting, p.seconds,
//!              p.phase_error, p.delta_e);
//! }
//! result.write_png(std::path::Path::new("figures/speed_accuracy_models.png"))?;
//! # Ok::<(), droplet::Error>(())
//! ```

use std::f64::consts::PI;
use std::path::Path;
use std::time::Instant;

use num_complex::Complex64;
use rayon::prelude::*;

use crate::error::{Error, Range, Result};
use crate::plot::{LineChart, PALETTE, Series};
use crate::scatter::airy::AiryModel;
use crate::scatter::distribution::{SizeDistribution, phase_change, size_average};
use crate::scatter::geometric::{Geometric, GeometricInterference, GeometricTerms};
use crate::scatter::model::{Droplet, MieModel, ScatteringModel};
use crate::scatter::ray_mc::{Polarisation, RayMc};
use crate::spectrum::cie;
pub use crate::spectrum::ciede2000::{ciede2000, delta_e76, xyz_to_lab};
use crate::spectrum::solar::AstmG173;
use crate::table::{SUN_RADIUS_RAD, sun_disc_average};
use crate::water::{IndexModel, Water};

/// The most angles a study evaluates per wavelength.
pub const MAX_ANGLES: usize = 200_000;

/// Geometric order P summed by the Airy and geometric models of the study.
pub const GEOMETRIC_MAX_ORDER: u32 = 10;

/// A droplet model of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Family {
    /// Lorenz–Mie ([`MieModel`]).
    Mie,
    /// Airy theory for orders 2, 3 with geometric optics for the others ([`AiryModel`]).
    Airy,
    /// Geometric optics, orders added incoherently, with diffraction ([`Geometric`]).
    Geometric,
    /// Geometric optics with interference ([`GeometricInterference`]).
    GeometricInterference,
}

impl Family {
    /// The name as `droplet phase --model` spells it.
    pub fn name(self) -> &'static str {
        match self {
            Family::Mie => "mie",
            Family::Airy => "airy",
            Family::Geometric => "geometric",
            Family::GeometricInterference => "geometric-interference",
        }
    }

    fn model(self) -> Result<Box<dyn ScatteringModel>> {
        Ok(match self {
            Family::Mie => Box::new(MieModel),
            Family::Airy => Box::new(AiryModel::new(GEOMETRIC_MAX_ORDER)?),
            Family::Geometric => {
                Box::new(Geometric::new(GEOMETRIC_MAX_ORDER, GeometricTerms::ALL)?)
            }
            Family::GeometricInterference => Box::new(GeometricInterference::new(
                GEOMETRIC_MAX_ORDER,
                GeometricTerms::ALL,
            )?),
        })
    }
}

/// One point of the study: a model and its setting.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum Setting {
    /// An analytic model, size-averaged over `radii` radii of the study's distribution, or
    /// monodisperse (one drop of the median radius) when `radii` is `None`.
    Analytic {
        /// The model.
        family: Family,
        /// Radii of the size average; `None` for monodisperse.
        radii: Option<usize>,
    },
    /// A Lorenz–Mie droplet table as a renderer reads it: size-averaged over `radii` radii,
    /// the sun's disc, the adaptive grid of `tolerance` (∫|p − p̂| dΩ), linear interpolation.
    /// Its time is the whole table build (the fine sampling, the disc, the refinement).
    MieTable {
        /// The table's tolerance, in (0, 1).
        tolerance: f64,
        /// Radii of the size average.
        radii: usize,
    },
    /// The paper's ray-shooting histogram, monodisperse, unpolarised.
    RayMc {
        /// Rays per wavelength.
        rays: u64,
        /// Equal buckets of cos θ over [−1, 1].
        buckets: usize,
    },
}

impl Setting {
    /// The model's name (`mie`, `airy`, `geometric`, `geometric-interference`, `ray-mc`).
    pub fn model_name(&self) -> &'static str {
        match self {
            Setting::Analytic { family, .. } => family.name(),
            Setting::MieTable { .. } => "mie table",
            Setting::RayMc { .. } => "ray-mc",
        }
    }

    /// The setting in words (`32 radii`, `monodisperse`, `1e6 rays, 1800 buckets`).
    pub fn describe(&self) -> String {
        match *self {
            Setting::Analytic { radii: Some(n), .. } => format!("{n} radii"),
            Setting::Analytic { radii: None, .. } => "monodisperse".into(),
            Setting::MieTable { tolerance, radii } => {
                format!("tolerance {tolerance:.0e}, {radii} radii")
            }
            Setting::RayMc { rays, buckets } => {
                let e = (rays as f64).log10();
                if (e - e.round()).abs() < 1e-9 {
                    format!("1e{} rays, {buckets} buckets", e.round())
                } else {
                    format!("{rays} rays, {buckets} buckets")
                }
            }
        }
    }

    /// The family a chart line connects: each analytic model averaged or monodisperse, and
    /// the ray histogram.
    fn series_key(&self) -> String {
        self.model_name().to_string()
    }
}

/// The study's settings. [`Default`] is the full study (about 63 s on 2 cores);
/// [`ModelStudy::quick`] a coarse one for tests.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ModelStudy {
    /// Median radius of the lognormal distribution, µm (default 500).
    pub median_radius_um: f64,
    /// Relative spread σ_r/⟨r⟩ of the lognormal distribution (default 0.1).
    pub rel_spread: f64,
    /// Water temperature, °C, for the IAPWS index (default 20).
    pub temperature_c: f64,
    /// Vacuum wavelengths in nm, strictly ascending, within 360–830 nm (default 380–780 nm
    /// every 20 nm). The colour integral uses the trapezoid rule on them (any spacing).
    pub wavelengths_nm: Vec<f64>,
    /// The evaluated angles [lo, hi] in degrees (default [124°, 146°]).
    pub eval_deg: (f64, f64),
    /// Spacing of the evaluated angles in degrees (default 0.01°).
    pub step_deg: f64,
    /// Where the phase error is taken, degrees (default [125°, 145°]); also where the
    /// reference's peak Y sets L* = 100.
    pub phase_window_deg: (f64, f64),
    /// Where the mean ΔE is taken, degrees (default [127°, 145°]).
    pub colour_window_deg: (f64, f64),
    /// Angular radius of the sun's disc in radians (default [`SUN_RADIUS_RAD`]).
    pub sun_radius_rad: f64,
    /// Radii of the Mie reference (default 128).
    pub reference_radii: usize,
    /// Also compute the reference at twice its radii and report the change
    /// ([`ModelStudyResult::reference_residual`]); default off (it triples the reference's
    /// cost).
    pub check_reference: bool,
    /// The points besides the reference, in the order they are run.
    pub points: Vec<Setting>,
    /// Seed of the ray histograms (point k of `points`, wavelength i: seed + 1000 k + i).
    pub seed: u64,
}

fn analytic(family: Family, radii: Option<usize>) -> Setting {
    Setting::Analytic { family, radii }
}

/// Mie at each of `mie_radii` and monodisperse; Airy, geometric and geometric with
/// interference at `other_radii` and monodisperse; the ray histogram at each of `rays`
/// (1800 buckets); 16-radius Mie tables at each of `tolerances`.
fn settings(
    mie_radii: &[usize],
    other_radii: usize,
    rays: &[u64],
    tolerances: &[f64],
) -> Vec<Setting> {
    let mut points: Vec<Setting> = mie_radii
        .iter()
        .map(|&n| analytic(Family::Mie, Some(n)))
        .collect();
    points.push(analytic(Family::Mie, None));
    for f in [
        Family::Airy,
        Family::Geometric,
        Family::GeometricInterference,
    ] {
        points.push(analytic(f, Some(other_radii)));
        points.push(analytic(f, None));
    }
    points.extend(rays.iter().map(|&rays| Setting::RayMc {
        rays,
        buckets: 1800,
    }));
    points.extend(tolerances.iter().map(|&tolerance| Setting::MieTable {
        tolerance,
        radii: 16,
    }));
    points
}

impl Default for ModelStudy {
    /// The full study: Mie at 4, 8, 16, 32, 64 radii and monodisperse; Airy, geometric and
    /// geometric with interference at 16 radii and monodisperse; the ray histogram at
    /// 10⁴–10⁷ rays, 1800 buckets; Mie tables at tolerances 1e-1, 1e-2, 1e-3; reference 128
    /// radii; 21 wavelengths; 0.01° spacing.
    fn default() -> Self {
        let points = settings(
            &[4, 8, 16, 32, 64],
            16,
            &[10_000, 100_000, 1_000_000, 10_000_000],
            &[1e-1, 1e-2, 1e-3],
        );
        Self {
            median_radius_um: crate::table::RAIN_MEDIAN_RADIUS_UM,
            rel_spread: crate::table::RAIN_REL_SPREAD,
            temperature_c: 20.0,
            wavelengths_nm: (0..=20).map(|i| 380.0 + 20.0 * f64::from(i)).collect(),
            eval_deg: (124.0, 146.0),
            step_deg: 0.01,
            phase_window_deg: (125.0, 145.0),
            colour_window_deg: (127.0, 145.0),
            sun_radius_rad: SUN_RADIUS_RAD,
            reference_radii: 128,
            check_reference: false,
            points,
            seed: 1,
        }
    }
}

impl ModelStudy {
    /// A coarse study for tests (a few seconds on 2 cores): 400–700 nm every 50 nm, 0.02°
    /// spacing, reference 32 radii; Mie at 4, 8, 16 radii and monodisperse; Airy, geometric
    /// and geometric with interference at 4 radii and monodisperse; the ray histogram at
    /// 10⁴, 10⁵, 10⁶ rays, 1800 buckets.
    pub fn quick() -> Self {
        let points = settings(&[4, 8, 16], 4, &[10_000, 100_000, 1_000_000], &[]);
        Self {
            wavelengths_nm: (0..=6).map(|i| 400.0 + 50.0 * f64::from(i)).collect(),
            step_deg: 0.02,
            reference_radii: 32,
            points,
            ..Self::default()
        }
    }

    /// The size distribution of the study.
    pub fn distribution(&self) -> Result<SizeDistribution> {
        let d = SizeDistribution::LogNormal {
            median_radius_um: self.median_radius_um,
            rel_spread: self.rel_spread,
        };
        d.check()?;
        Ok(d)
    }

    /// The evaluated angles in radians, ascending.
    pub fn angles_rad(&self) -> Result<Vec<f64>> {
        let (lo, hi) = self.eval_deg;
        Range::closed(0.0, 180.0).check("eval_deg.0", lo)?;
        Range::closed(lo, 180.0).check("eval_deg.1", hi)?;
        if !(self.step_deg > 0.0 && self.step_deg.is_finite()) {
            return Err(Error::OutOfRange {
                name: "step_deg",
                value: self.step_deg,
                range: Range::open_closed(0.0, 180.0),
            });
        }
        let n = ((hi - lo) / self.step_deg).round();
        if !(n >= 2.0 && n < MAX_ANGLES as f64) {
            return Err(Error::InvalidInput {
                name: "step_deg",
                reason: format!(
                    "[{lo}, {hi}]° every {}° gives {n} intervals; need 2 to {}",
                    self.step_deg,
                    MAX_ANGLES - 1
                ),
            });
        }
        let n = n as usize;
        Ok((0..=n)
            .map(|k| {
                let d = if k == n {
                    hi
                } else {
                    lo + self.step_deg * k as f64
                };
                d.to_radians()
            })
            .collect())
    }

    fn check(&self) -> Result<()> {
        let w = &self.wavelengths_nm;
        if w.len() < 2 {
            return Err(Error::InvalidInput {
                name: "wavelengths_nm",
                reason: format!("need at least 2 wavelengths, got {}", w.len()),
            });
        }
        for &l in w {
            Range::closed(360.0, 830.0).check("wavelengths_nm", l)?;
        }
        if w.windows(2).any(|p| p[1] <= p[0]) {
            return Err(Error::InvalidInput {
                name: "wavelengths_nm",
                reason: "wavelengths must increase strictly".into(),
            });
        }
        Range::closed(0.0, 0.1).check("sun_radius_rad", self.sun_radius_rad)?;
        let margin = self.sun_radius_rad.to_degrees();
        let (lo, hi) = self.eval_deg;
        for (name, (a, b)) in [
            ("phase_window_deg", self.phase_window_deg),
            ("colour_window_deg", self.colour_window_deg),
        ] {
            if !(a < b && a >= lo + margin && b <= hi - margin) {
                return Err(Error::InvalidInput {
                    name,
                    reason: format!(
                        "[{a}, {b}]° must be an interval inside the evaluated [{lo}, {hi}]° by at \
                         least the sun's radius {margin:.4}°, so the disc average is whole"
                    ),
                });
            }
        }
        if self.reference_radii < 1 {
            return Err(Error::InvalidInput {
                name: "reference_radii",
                reason: "need at least one radius".into(),
            });
        }
        for p in &self.points {
            match *p {
                Setting::Analytic { radii: Some(0), .. } => {
                    return Err(Error::InvalidInput {
                        name: "points",
                        reason: "a size average needs at least one radius".into(),
                    });
                }
                Setting::RayMc { rays, buckets } => {
                    RayMc::new(rays, buckets, 0, Polarisation::Unpolarised)?;
                }
                Setting::MieTable { tolerance, radii } => {
                    crate::table::TOLERANCE.check("tolerance", tolerance)?;
                    if radii == 0 {
                        return Err(Error::InvalidInput {
                            name: "points",
                            reason: "a table needs at least one radius".into(),
                        });
                    }
                }
                Setting::Analytic { .. } => {}
            }
        }
        self.distribution()?;
        Ok(())
    }

    /// Runs the study: the reference, then every point, each timed; `progress` is called
    /// once per point with a line of text. Errors from a model (out of its domain) are
    /// passed on.
    pub fn run(&self, progress: &dyn Fn(&str)) -> Result<ModelStudyResult> {
        self.check()?;
        let ctx = Context::new(self)?;
        // The reference: its intensities and Q_sca per wavelength.
        let reference = analytic(Family::Mie, Some(self.reference_radii));
        let t0 = Instant::now();
        let ref_raw = ctx.analytic(Family::Mie, Some(self.reference_radii))?;
        let ref_seconds = t0.elapsed().as_secs_f64();
        let q_ref: Vec<f64> = ref_raw
            .iter()
            .map(|(_, q)| {
                q.filter(|q| *q > 0.0).ok_or_else(|| Error::InvalidInput {
                    name: "reference",
                    reason: "Mie gave no positive Q_sca".into(),
                })
            })
            .collect::<Result<_>>()?;
        let ref_i: Vec<Vec<f64>> = ref_raw.into_iter().map(|(i, _)| i).collect();
        let ref_view = ctx.observe(&ref_i, &q_ref)?;
        let colour = ColourFrame::new(&ctx, &ref_view)?;
        let ref_lab = colour.lab(&ctx, &ref_view);
        let score =
            |model: &str, setting: String, seconds: f64, view: &[Vec<f64>]| -> Result<ModelPoint> {
                let mut phase = 0.0;
                for (r, p) in ref_view.iter().zip(view) {
                    phase += phase_change(
                        &ctx.theta_rad[ctx.phase_lo..ctx.phase_hi],
                        &r[ctx.phase_lo..ctx.phase_hi],
                        &p[ctx.phase_lo..ctx.phase_hi],
                    )?;
                }
                let lab = colour.lab(&ctx, view);
                let de = ref_lab
                    .iter()
                    .zip(&lab)
                    .map(|(a, b)| ciede2000(*a, *b))
                    .sum::<f64>()
                    / lab.len() as f64;
                Ok(ModelPoint {
                    model: model.into(),
                    setting,
                    seconds,
                    phase_error: phase / view.len() as f64,
                    delta_e: de,
                })
            };
        let describe_ref = format!("{} radii (reference)", self.reference_radii);
        let mut points = vec![score(
            reference.model_name(),
            describe_ref,
            ref_seconds,
            &ref_view,
        )?];
        progress(&points[0].line());
        let mut settings = vec![reference];
        for (k, s) in self.points.iter().enumerate() {
            let t = Instant::now();
            let (view, seconds) = match *s {
                Setting::Analytic { family, radii } => {
                    let raw: Vec<Vec<f64>> = ctx
                        .analytic(family, radii)?
                        .into_iter()
                        .map(|(i, _)| i)
                        .collect();
                    let seconds = t.elapsed().as_secs_f64();
                    (ctx.observe(&raw, &q_ref)?, seconds)
                }
                Setting::RayMc { rays, buckets } => {
                    let raw = ctx.ray_mc(rays, buckets, self.seed.wrapping_add(k as u64 * 1000))?;
                    let seconds = t.elapsed().as_secs_f64();
                    (ctx.observe(&raw, &q_ref)?, seconds)
                }
                // Already normalised and averaged over the sun's disc by the table.
                Setting::MieTable { tolerance, radii } => {
                    let view = ctx.table(tolerance, radii)?;
                    (view, t.elapsed().as_secs_f64())
                }
            };
            let p = score(s.model_name(), s.describe(), seconds, &view)?;
            progress(&p.line());
            points.push(p);
            settings.push(*s);
        }
        let reference_residual = if self.check_reference {
            let n2 = 2 * self.reference_radii;
            let t = Instant::now();
            let raw: Vec<Vec<f64>> = ctx
                .analytic(Family::Mie, Some(n2))?
                .into_iter()
                .map(|(i, _)| i)
                .collect();
            let seconds = t.elapsed().as_secs_f64();
            let view = ctx.observe(&raw, &q_ref)?;
            let p = score(
                "mie",
                format!("{n2} radii (reference check)"),
                seconds,
                &view,
            )?;
            progress(&p.line());
            Some(p)
        } else {
            None
        };
        Ok(ModelStudyResult {
            study: self.clone(),
            points,
            settings,
            reference_residual,
        })
    }
}

/// One wavelength of a size average: Ī(θ) and Q̄_sca.
type Column = (Vec<f64>, Option<f64>);

/// What the study computes once: angles, indices, windows, colour weights.
struct Context {
    water: Water,
    radius_um: f64,
    dist: SizeDistribution,
    wavelengths_nm: Vec<f64>,
    m: Vec<Complex64>,
    theta_rad: Vec<f64>,
    sun_radius_rad: f64,
    /// Index range [lo, hi) of the phase window in `theta_rad`.
    phase_lo: usize,
    phase_hi: usize,
    /// Index range [lo, hi) of the colour window.
    colour_lo: usize,
    colour_hi: usize,
    /// Trapezoid weight × cmf × sun per wavelength.
    xyz_weight: Vec<[f64; 3]>,
}

fn window(theta_rad: &[f64], (lo, hi): (f64, f64)) -> (usize, usize) {
    let tol = 1e-9;
    let a = theta_rad.partition_point(|t| t.to_degrees() < lo - tol);
    let b = theta_rad.partition_point(|t| t.to_degrees() <= hi + tol);
    (a, b)
}

impl Context {
    fn new(s: &ModelStudy) -> Result<Self> {
        let water = Water::new(IndexModel::Iapws, s.temperature_c)?;
        let m = s
            .wavelengths_nm
            .iter()
            .map(|&l| water.index(l))
            .collect::<Result<Vec<_>>>()?;
        let theta_rad = s.angles_rad()?;
        let (phase_lo, phase_hi) = window(&theta_rad, s.phase_window_deg);
        let (colour_lo, colour_hi) = window(&theta_rad, s.colour_window_deg);
        if phase_hi < phase_lo + 2 || colour_hi < colour_lo + 1 {
            return Err(Error::InvalidInput {
                name: "step_deg",
                reason: "too few angles in the comparison windows".into(),
            });
        }
        let w = &s.wavelengths_nm;
        let n = w.len();
        let mut xyz_weight = Vec::with_capacity(n);
        for i in 0..n {
            let left = if i > 0 { w[i] - w[i - 1] } else { 0.0 };
            let right = if i + 1 < n { w[i + 1] - w[i] } else { 0.0 };
            let trap = 0.5 * (left + right);
            let c = cie::cmf(w[i])?;
            let sun = AstmG173::Extraterrestrial.irradiance_w_m2_nm(w[i])?;
            xyz_weight.push(c.map(|c| trap * c * sun));
        }
        Ok(Self {
            water,
            radius_um: s.median_radius_um,
            dist: s.distribution()?,
            wavelengths_nm: s.wavelengths_nm.clone(),
            m,
            theta_rad,
            sun_radius_rad: s.sun_radius_rad,
            phase_lo,
            phase_hi,
            colour_lo,
            colour_hi,
            xyz_weight,
        })
    }

    /// Ī(θ) = ⟨dσ/dΩ⟩/⟨a²⟩ (unpolarised, |S|²/x² units) and Q̄_sca per wavelength.
    fn analytic(&self, family: Family, radii: Option<usize>) -> Result<Vec<Column>> {
        let model = family.model()?;
        let (dist, n) = match radii {
            Some(n) => (self.dist, n),
            None => (
                SizeDistribution::Mono {
                    radius_um: self.radius_um,
                },
                1,
            ),
        };
        self.wavelengths_nm
            .par_iter()
            .zip(&self.m)
            .map(|(&l, &m)| {
                let avg = size_average(model.as_ref(), &dist, l, m, &self.theta_rad, n)?;
                let a2 = avg.geometric_um2 / PI;
                let i = avg
                    .unpolarised_um2_per_sr()
                    .into_iter()
                    .map(|v| v / a2)
                    .collect();
                Ok((i, avg.q_sca))
            })
            .collect()
    }

    /// p(θ) per wavelength read from a droplet table built as a renderer would build it.
    fn table(&self, tolerance: f64, radii: usize) -> Result<Vec<Vec<f64>>> {
        let recipe = crate::table::TableRecipe {
            radius_um: self.radius_um,
            index: crate::table::IndexSpec::of(&crate::table::IndexSource::Water(self.water)),
            ..crate::table::TableRecipe::mie(self.dist, radii, &self.wavelengths_nm)
                .with_sun(crate::table::SunProfile::Uniform)
                .with_tolerance(tolerance)
        };
        let table = recipe.build(&|| {})?;
        Ok(table
            .columns
            .iter()
            .map(|c| self.theta_rad.iter().map(|&t| c.phase(t)).collect())
            .collect())
    }

    /// The ray histogram's Ī(θ) per wavelength: each angle takes its bucket's intensity.
    fn ray_mc(&self, rays: u64, buckets: usize, seed: u64) -> Result<Vec<Vec<f64>>> {
        self.wavelengths_nm
            .par_iter()
            .zip(&self.m)
            .enumerate()
            .map(|(i, (&l, &m))| {
                let drop = Droplet::new(self.radius_um, l, m)?;
                let mc = RayMc::new(
                    rays,
                    buckets,
                    seed.wrapping_add(i as u64),
                    Polarisation::Unpolarised,
                )?;
                let r = mc.run(&drop)?;
                Ok(self
                    .theta_rad
                    .iter()
                    .map(|t| r.intensity[r.bucket_of(t.cos())])
                    .collect())
            })
            .collect()
    }

    /// p = Ī/(π Q̄_ref), averaged over the sun's disc, per wavelength.
    fn observe(&self, raw: &[Vec<f64>], q_ref: &[f64]) -> Result<Vec<Vec<f64>>> {
        if raw.len() != q_ref.len() {
            return Err(Error::InvalidInput {
                name: "points",
                reason: "a model returned the wrong number of wavelengths".into(),
            });
        }
        raw.par_iter()
            .zip(q_ref)
            .map(|(i, q)| {
                let p: Vec<f64> = i.iter().map(|v| v / (PI * q)).collect();
                sun_disc_average(&self.theta_rad, &p, self.sun_radius_rad)
            })
            .collect()
    }
}

/// The CIELAB frame of the study: the white of the sun's chromaticity at the reference's
/// peak luminance.
struct ColourFrame {
    white: [f64; 3],
}

impl ColourFrame {
    fn new(ctx: &Context, reference: &[Vec<f64>]) -> Result<Self> {
        let sun = ctx
            .xyz_weight
            .iter()
            .fold([0.0; 3], |a, w| [a[0] + w[0], a[1] + w[1], a[2] + w[2]]);
        let peak = (ctx.phase_lo..ctx.phase_hi)
            .map(|j| xyz_at(ctx, reference, j)[1])
            .fold(0.0, f64::max);
        if !(peak > 0.0 && sun[1] > 0.0) {
            return Err(Error::InvalidInput {
                name: "reference",
                reason: "the reference bow has no luminance".into(),
            });
        }
        Ok(Self {
            white: sun.map(|c| c * peak / sun[1]),
        })
    }

    /// L*a*b* at every angle of the colour window.
    fn lab(&self, ctx: &Context, view: &[Vec<f64>]) -> Vec<[f64; 3]> {
        (ctx.colour_lo..ctx.colour_hi)
            .map(|j| xyz_to_lab(xyz_at(ctx, view, j), self.white))
            .collect()
    }
}

fn xyz_at(ctx: &Context, view: &[Vec<f64>], j: usize) -> [f64; 3] {
    let mut xyz = [0.0; 3];
    for (w, p) in ctx.xyz_weight.iter().zip(view) {
        for k in 0..3 {
            xyz[k] += w[k] * p[j];
        }
    }
    xyz
}

/// One point of the study.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ModelPoint {
    /// The model (`mie`, `airy`, `geometric`, `geometric-interference`, `ray-mc`).
    pub model: String,
    /// The setting (`32 radii`, `monodisperse`, `1e6 rays, 1800 buckets`, ...).
    pub setting: String,
    /// Wall time to produce p(θ, λ) at every wavelength, s.
    pub seconds: f64,
    /// ∫_bow |p − p_ref| dΩ / ∫_bow p_ref dΩ after the sun's disc, mean over wavelengths.
    pub phase_error: f64,
    /// Mean CIEDE2000 of the bow's colour against the reference's.
    pub delta_e: f64,
}

impl ModelPoint {
    fn line(&self) -> String {
        format!(
            "{} {}: {:.3} s, phase error {:.3e}, ΔE00 {:.3}",
            self.model, self.setting, self.seconds, self.phase_error, self.delta_e
        )
    }
}

/// Which error a chart or a Pareto front is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// [`ModelPoint::phase_error`].
    Phase,
    /// [`ModelPoint::delta_e`].
    Colour,
}

impl Metric {
    fn of(self, p: &ModelPoint) -> f64 {
        match self {
            Metric::Phase => p.phase_error,
            Metric::Colour => p.delta_e,
        }
    }
}

/// The measured points, the reference first.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ModelStudyResult {
    /// The settings the study ran with.
    pub study: ModelStudy,
    /// Every point; the first is the reference (errors 0 by construction).
    pub points: Vec<ModelPoint>,
    /// The setting of each point, in the same order.
    pub settings: Vec<Setting>,
    /// The reference at twice its radii against the reference, if
    /// [`ModelStudy::check_reference`]: how far the reference itself is from converged.
    pub reference_residual: Option<ModelPoint>,
}

impl ModelStudyResult {
    /// The points not dominated in (time, phase error, ΔE): no other point is at least as
    /// fast and at least as accurate in both errors, and better in one. The reference is a
    /// point like the others (it is a real option, with errors 0 by definition). In the
    /// order of [`Self::points`].
    pub fn pareto(&self) -> Vec<&ModelPoint> {
        self.front(&|p| [p.seconds, p.phase_error, p.delta_e])
    }

    /// The points not dominated in (time, `metric`).
    pub fn pareto_by(&self, metric: Metric) -> Vec<&ModelPoint> {
        self.front(&|p| [p.seconds, metric.of(p), 0.0])
    }

    fn front(&self, key: &dyn Fn(&ModelPoint) -> [f64; 3]) -> Vec<&ModelPoint> {
        let dominates = |a: [f64; 3], b: [f64; 3]| {
            a.iter().zip(&b).all(|(x, y)| x <= y) && a.iter().zip(&b).any(|(x, y)| x < y)
        };
        self.points
            .iter()
            .filter(|p| !self.points.iter().any(|q| dominates(key(q), key(p))))
            .collect()
    }

    /// A chart of `metric` against log₁₀ seconds: one line per model connecting its
    /// settings in order of time, with a marker at every point. Points with error 0 (the
    /// reference) cannot be drawn on the log axis; the reference's time is in the title.
    pub fn chart(&self, metric: Metric) -> LineChart {
        let mut keys: Vec<String> = Vec::new();
        for s in &self.settings {
            let k = s.series_key();
            if !keys.contains(&k) {
                keys.push(k);
            }
        }
        let mut series = Vec::new();
        // PALETTE[5] is too close to [1] beside it, and [7] marks the reference check.
        const ORDER: [usize; 6] = [0, 1, 2, 3, 4, 6];
        let colour_of = |i: usize| PALETTE[ORDER[i % ORDER.len()]];
        for (i, key) in keys.iter().enumerate() {
            let mut pts: Vec<(f64, f64)> = self
                .settings
                .iter()
                .zip(&self.points)
                .filter(|(s, _)| &s.series_key() == key)
                .map(|(_, p)| (p.seconds.max(1e-9).log10(), metric.of(p)))
                .filter(|(_, y)| *y > 0.0)
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let rgb = colour_of(i);
            let label = self.series_label(key);
            series.push(Series {
                label,
                x: pts.iter().map(|p| p.0).collect(),
                y: pts.iter().map(|p| p.1).collect(),
                rgb,
                dashed: false,
                width: 2,
            });
            series.push(Series {
                label: String::new(),
                x: pts.iter().map(|p| p.0).collect(),
                y: pts.iter().map(|p| p.1).collect(),
                rgb,
                dashed: true,
                width: 3,
            });
        }
        if let Some(r) = &self.reference_residual {
            let y = metric.of(r);
            if y > 0.0 {
                series.push(Series {
                    label: format!(
                        "reference: its change at {}",
                        r.setting.replace(" (reference check)", "")
                    ),
                    x: vec![-9.0, 9.0],
                    y: vec![y, y],
                    rgb: PALETTE[7],
                    dashed: false,
                    width: 1,
                });
            }
        }
        let xs: Vec<f64> = self
            .points
            .iter()
            .map(|p| p.seconds.max(1e-9).log10())
            .collect();
        let ys: Vec<f64> = self
            .points
            .iter()
            .map(|p| metric.of(p))
            .chain(self.reference_residual.iter().map(|r| metric.of(r)))
            .filter(|y| *y > 0.0)
            .collect();
        let x0 = xs.iter().copied().fold(f64::INFINITY, f64::min);
        let x1 = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (x0, x1) = if x0.is_finite() && x1.is_finite() {
            ((x0 - 0.2).floor().max(-6.0), (x1 + 0.2).ceil().min(6.0))
        } else {
            (-2.0, 2.0)
        };
        let y0 = ys.iter().copied().fold(f64::INFINITY, f64::min);
        let y1 = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (y0, y1) = if y0.is_finite() && y1.is_finite() {
            // A decade above the data for the legend.
            (
                10f64.powf(y0.log10().floor()),
                10f64.powf((y1.log10() + 0.8).ceil()),
            )
        } else {
            (1e-3, 1.0)
        };
        let reference = &self.points[0];
        let s = &self.study;
        let (what, y_label) = match metric {
            Metric::Phase => (
                "Bow phase function",
                format!(
                    "∫|p − p_ref| dΩ / ∫p_ref dΩ, {}–{}°",
                    s.phase_window_deg.0, s.phase_window_deg.1
                ),
            ),
            Metric::Colour => (
                "Bow colour",
                format!(
                    "mean ΔE00, {}–{}°",
                    s.colour_window_deg.0, s.colour_window_deg.1
                ),
            ),
        };
        LineChart {
            title: format!(
                "{what} against time; reference Mie, {} radii: {:.1} s",
                s.reference_radii, reference.seconds
            ),
            x_label: format!(
                "log10 seconds for p(θ, λ): a = {} µm, {} % spread, {} λ × {} angles",
                s.median_radius_um,
                100.0 * s.rel_spread,
                s.wavelengths_nm.len(),
                s.angles_rad().map(|a| a.len()).unwrap_or(0)
            ),
            y_label,
            x_range: (x0, x1),
            y_range: (y0, y1),
            log_y: true,
            series,
        }
    }

    /// The legend of one family: its name and the range of its settings.
    fn series_label(&self, key: &str) -> String {
        let mut radii: Vec<usize> = Vec::new();
        let mut mono = false;
        let mut rays: Vec<u64> = Vec::new();
        for s in self.settings.iter().skip(1) {
            if s.series_key() != key {
                continue;
            }
            match *s {
                Setting::Analytic { radii: Some(n), .. } => radii.push(n),
                Setting::Analytic { radii: None, .. } => mono = true,
                Setting::RayMc { rays: n, .. } => rays.push(n),
                Setting::MieTable { radii: n, .. } => radii.push(n),
            }
        }
        let span = |v: &mut Vec<u64>, unit: &str| -> Option<String> {
            v.sort_unstable();
            match (v.first(), v.last()) {
                (Some(a), Some(b)) if a == b => Some(format!("{a} {unit}")),
                (Some(a), Some(b)) => Some(format!("{a}–{b} {unit}")),
                _ => None,
            }
        };
        let mut parts = Vec::new();
        if mono {
            parts.push("mono".to_string());
        }
        let mut r: Vec<u64> = radii.iter().map(|&n| n as u64).collect();
        parts.extend(span(&mut r, "radii"));
        if !rays.is_empty() {
            let lo = rays.iter().min().copied().unwrap_or(1) as f64;
            let hi = rays.iter().max().copied().unwrap_or(1) as f64;
            parts.push(format!(
                "mono, 10^{:.0}–10^{:.0} rays",
                lo.log10(),
                hi.log10()
            ));
        }
        let name = if key == "ray-mc" {
            "ray-mc (paper)"
        } else {
            key
        };
        format!("{name}: {}", parts.join(", "))
    }

    /// The phase-error chart ([`Self::chart`] of [`Metric::Phase`]).
    pub fn chart_phase(&self) -> LineChart {
        self.chart(Metric::Phase)
    }

    /// The colour-error chart ([`Self::chart`] of [`Metric::Colour`]).
    pub fn chart_colour(&self) -> LineChart {
        self.chart(Metric::Colour)
    }

    /// Writes both charts, phase above colour, as one PNG of 1000 × 1120 pixels.
    pub fn write_png(&self, path: &Path) -> Result<()> {
        let (w, h) = (1000, 560);
        let mut rgb = self.chart_phase().render(w, h)?;
        rgb.extend(self.chart_colour().render(w, h)?);
        crate::plot::write_png(path, &rgb, w, 2 * h)
    }

    /// The points as a Markdown table (model, setting, seconds, phase error, ΔE00).
    pub fn markdown(&self) -> String {
        let mut s = String::from(
            "| model | setting | seconds | phase error | ΔE00 |\n| --- | --- | --- | --- | --- |\n",
        );
        for p in self.points.iter().chain(self.reference_residual.iter()) {
            s += &format!(
                "| {} | {} | {:.3} | {:.2e} | {:.3} |\n",
                p.model, p.setting, p.seconds, p.phase_error, p.delta_e
            );
        }
        s
    }
}
