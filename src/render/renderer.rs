//! The renderer: camera rays through a [`RenderScene`], radiance by a volume integrator for
//! four hero wavelengths at a time, into a spectral [`Film`].
//!
//! For pixel (px, py), index i = py · W + px, and sample s ∈ [0, spp), the sample's random
//! numbers come from its own stream [`sample_stream`]`(seed, i · spp + s)`, drawn in this
//! order:
//!
//! 1. ξ and k → the hero set, from
//!    [`VisibleWavelengths::colour_matching`] (density ∝ (x̄ + ȳ + z̄) S, see there for why
//!    not the luminance density [`VisibleWavelengths::new`]). The
//!    wavelengths are stratified over the pixel's samples: sample s takes v = (s + ξ)/spp and
//!    the set u = (k + v)/4 with k ∈ {0, 1, 2, 3} uniform, whose four wavelengths are the
//!    inverse CDF at (j + v)/4, j = 0 … 3, rotated as [`HeroSet::sample`] does, the hero being
//!    j = k. Each sample's u is uniform on [0, 1), so every sample is unbiased on its own and
//!    its hero is a uniformly random member of its set (what the lanes' spectral MIS needs,
//!    see [`tracking`](crate::volume::tracking)); across the pixel the 4 spp wavelengths fill
//!    4 spp equal strata of the density. (The film's
//!    [`standard_error`](Film::standard_error) treats samples as independent and so
//!    overstates the error of a stratified pixel.)
//! 2. one u per lane → its optics, [`SpectralOptics::select`](super::scene::SpectralOptics::select);
//! 3. two u → the sub-pixel position of the camera ray (box filter: the pixel's value
//!    estimates the mean radiance over its area);
//! 4. the integrator's own numbers.
//!
//! Rows are rendered in parallel with rayon, each into its own film tile, and the tiles are
//! merged into the image in row order. Since each sample's numbers depend only on (seed,
//! pixel, sample) and the tiles are disjoint, the film is **bit-identical for any number of
//! threads** ([`Film::merge`]).
//!
//! ```no_run
//! use droplet::render::renderer::{Integrator, RenderSettings, render};
//! use droplet::render::scene::RainbowScene;
//! use droplet::volume::PathTracer;
//!
//! let scene = RainbowScene::default().build(&|| {})?;
//! let settings = RenderSettings { width: 320, height: 180, spp: 16, seed: 1 };
//! let out = render(&scene, &Integrator::Path(PathTracer::default()), &settings, &|_| {})?;
//! println!("{:.3e} samples/s", out.stats.samples_per_second());
//! # Ok::<(), droplet::Error>(())
//! ```

use std::time::Instant;

use rand::Rng;
use rayon::prelude::*;

use super::camera::Camera;
use super::film::{Film, PixelRect};
use super::scene::RenderScene;
use crate::error::{Range, Result};
use crate::random::sample_stream;
use crate::sampling::spectral::{HERO_WAVELENGTHS, HeroSet, VisibleWavelengths};
use crate::volume::medium::Ray;
use crate::volume::optics::Optics;
use crate::volume::scene::Scene;

/// The largest f64 below 1.
const ONE_BELOW: f64 = 1.0 - f64::EPSILON / 2.0;

/// The most samples per pixel.
pub const MAX_SPP: u32 = 1 << 24;

/// The valid samples per pixel, [1, [`MAX_SPP`]].
pub const SPP: Range = Range::closed(1.0, MAX_SPP as f64);

pub use crate::volume::integrator::Integrator;

/// The image size, the samples per pixel and the seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RenderSettings {
    /// Width, pixels (≥ 1).
    pub width: u32,
    /// Height, pixels (≥ 1).
    pub height: u32,
    /// Samples per pixel, [1, [`MAX_SPP`]].
    pub spp: u32,
    /// The seed of every sample's stream.
    pub seed: u64,
}

/// What a render cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderStats {
    /// Samples taken (pixels × spp), each one camera ray with four wavelengths.
    pub samples: u64,
    /// Wall-clock time of the render (not of building the scene), seconds.
    pub seconds: f64,
    /// Threads of the rayon pool it ran in.
    pub threads: usize,
}

impl RenderStats {
    /// Samples per second of wall-clock time.
    pub fn samples_per_second(&self) -> f64 {
        self.samples as f64 / self.seconds.max(1e-12)
    }
}

/// A rendered image and what it cost.
#[derive(Debug, Clone)]
pub struct Rendered {
    /// The film.
    pub film: Film,
    /// The camera it was rendered through (for finding directions in the image).
    pub camera: Camera,
    /// Timing.
    pub stats: RenderStats,
}

/// Renders `scene` with `integrator` at `settings`, in the current rayon pool (install a
/// pool of T threads around the call to use T; the film does not depend on it).
/// `progress` is called with the number of samples just finished, once per row.
///
/// Errors: a zero or too large image (named `width` or `height`), spp outside [`SPP`]
/// (named `spp`), an invalid integrator option.
pub fn render(
    scene: &RenderScene,
    integrator: &Integrator,
    settings: &RenderSettings,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Rendered> {
    let RenderSettings {
        width,
        height,
        spp,
        seed,
    } = *settings;
    SPP.check("spp", f64::from(spp))?;
    integrator.validate()?;
    let camera = scene.view.camera(width, height)?;
    let mut film = Film::new(width, height)?;
    let job = Job {
        scene,
        integrator,
        camera: &camera,
        wavelengths: &VisibleWavelengths::colour_matching()?,
        spp,
        seed,
    };
    let start = Instant::now();
    let rows: Vec<Film> = (0..height)
        .into_par_iter()
        .map(|py| {
            let tile = job.row(&film, py);
            progress(u64::from(width) * u64::from(spp));
            tile
        })
        .collect::<Result<_>>()?;
    for row in &rows {
        film.merge(row)?;
    }
    let stats = RenderStats {
        samples: u64::from(width) * u64::from(height) * u64::from(spp),
        seconds: start.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    };
    Ok(Rendered {
        film,
        camera,
        stats,
    })
}

/// The exposure that maps the `percentile`-th percentile (in (0, 100]) of the pixels'
/// **largest linear-sRGB channel** to 1: [`Film::auto_exposure`] for coloured images.
///
/// Exposing by luminance lets saturated pixels leave the gamut (the orange of a rainbow at
/// Y = 0.9 has R ≈ 1.3), and [`ToneMap`](super::film::ToneMap)'s gamut mapping then bleaches
/// them toward white; by the largest channel, all but the brightest (100 − p) % of pixels
/// keep their colour. Nearest rank as in [`Film::auto_exposure`]; 1 if no pixel is bright.
pub fn channel_exposure(film: &Film, percentile: f64) -> Result<f64> {
    Range::open_closed(0.0, 100.0).check("percentile", percentile)?;
    let mut m: Vec<f64> = film
        .to_linear_srgb()
        .iter()
        .map(|c| c[0].max(c[1]).max(c[2]))
        .collect();
    m.sort_by(f64::total_cmp);
    let n = m.len();
    let rank = ((percentile / 100.0 * n as f64).ceil() as usize).clamp(1, n);
    let usable = |v: f64| v > 0.0 && (1.0 / v).is_finite();
    Ok(Some(m[rank - 1])
        .filter(|&v| usable(v))
        .or_else(|| m.iter().rev().copied().find(|&v| usable(v)))
        .map_or(1.0, |v| 1.0 / v))
}

/// What every row of a render shares.
struct Job<'a> {
    scene: &'a RenderScene,
    integrator: &'a Integrator,
    camera: &'a Camera,
    wavelengths: &'a VisibleWavelengths,
    spp: u32,
    seed: u64,
}

impl Job<'_> {
    /// Row `py` of `image` as a film tile.
    fn row(&self, image: &Film, py: u32) -> Result<Film> {
        let (camera, spp) = (self.camera, self.spp);
        let width = camera.width();
        let mut tile = image.tile(PixelRect::rows(width, py, py + 1))?;
        let density = &*self.scene.density;
        let spectral = &*self.scene.optics;
        let inv_spp = 1.0 / f64::from(spp);
        for px in 0..width {
            let pixel = u64::from(py) * u64::from(width) + u64::from(px);
            for s in 0..spp {
                let mut rng = sample_stream(self.seed, pixel * u64::from(spp) + u64::from(s));
                let v = (f64::from(s) + rng.random::<f64>()) * inv_spp;
                let k = f64::from(rng.random_range(0..HERO_WAVELENGTHS as u32));
                let u = ((k + v) / HERO_WAVELENGTHS as f64).min(ONE_BELOW);
                let set = HeroSet::sample(self.wavelengths, u);
                let lanes: [&Optics; HERO_WAVELENGTHS] =
                    std::array::from_fn(|j| spectral.select(set.wavelength_nm[j], rng.random()));
                let (origin, direction) = camera.ray(px, py, [rng.random(), rng.random()]);
                let medium = Scene::new(density, lanes, self.scene.lights);
                let l = self
                    .integrator
                    .radiance(&medium, Ray { origin, direction }, &mut rng);
                tile.add_hero(px, py, &set, l)?;
            }
        }
        Ok(tile)
    }
}
