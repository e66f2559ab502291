//! The render layer's camera and spectral film, end to end: hero-wavelength samples of known
//! spectra give the XYZ the spectrum layer computes, tiles merge bit for bit, and the PFM
//! and PNG files are what they claim to be.

use std::path::{Path, PathBuf};

use droplet::Error;
use droplet::render::{Camera, Film, PixelRect, ToneMap, read_pfm};
use droplet::sampling::spectral::{HeroSet, VisibleWavelengths};
use droplet::spectrum::solar::AstmG173;
use droplet::spectrum::srgb::GamutMapping;
use droplet::spectrum::xyz::{chromaticity, xyz_of};
use glam::DVec3;
use rand::Rng;
use rand_pcg::Pcg64Mcg;

const SUN: AstmG173 = AstmG173::Extraterrestrial;

/// A fresh, empty directory for one test's files.
fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("render_film-{test}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The generator of one pixel's sample stream, from (seed, pixel index) only.
fn stream(seed: u64, pixel: u64) -> Pcg64Mcg {
    Pcg64Mcg::new((u128::from(seed) << 64) | u128::from(pixel))
}

/// What a film fed L = `radiance(λ)` at wavelengths from the visible density should converge
/// to: ∫₃₈₀⁷⁸⁰ cmf S L dλ / ∫₃₆₀⁸³⁰ ȳ S dλ (the sampler's range, the film's normaliser).
fn expected(radiance: impl Fn(f64) -> f64) -> [f64; 3] {
    let n = xyz_of(&SUN, 360.0, 830.0, 1.0).unwrap()[1];
    let sun = |l: f64| SUN.irradiance_w_m2_nm(l).unwrap() * radiance(l);
    xyz_of(&sun, 380.0, 780.0, 1.0).unwrap().map(|v| v / n)
}

/// L = 1 sr⁻¹ at every wavelength, the sun's white: 2¹⁶ hero sets from independent uniform
/// u. Y has zero variance here (the weight table and the sampler's density are the same
/// tabulation of ȳ S, so every sample's Y is the same number to rounding): σ_Y is checked
/// to be at rounding level and Y equal to the spectrum layer's integral to rounding. X and
/// Z are Monte Carlo (relative σ per sample 0.69 and 3.45, from the blue end where x̄/ȳ and
/// z̄/ȳ are large) and are checked within 3 standard errors of the film's own estimate, and
/// the chromaticity within the propagated 3σ plus the sampler's truncation to 380–780 nm.
#[test]
fn white_sunlight_has_unit_luminance_and_the_suns_chromaticity() {
    let visible = VisibleWavelengths::new().unwrap();
    let mut film = Film::new(1, 1).unwrap();
    let mut rng = stream(1, 0);
    let n = 1 << 16;
    for _ in 0..n {
        let set = HeroSet::sample(&visible, rng.random::<f64>());
        film.add_hero(0, 0, &set, [1.0; 4]).unwrap();
    }
    assert_eq!(film.sample_count(0, 0).unwrap(), n);
    assert_eq!(film.invalid_lanes(), 0);
    let xyz = film.xyz(0, 0).unwrap();
    let se = film.standard_error(0, 0).unwrap();
    let want = expected(|_| 1.0);

    // Y: the same value for every sample, 1 less the CMF tails outside 380–780 nm.
    assert!(se[1] < 1e-15, "σ_Y = {}", se[1]);
    assert!(
        (xyz[1] - want[1]).abs() < 1e-11,
        "{} vs {}",
        xyz[1],
        want[1]
    );
    assert!(
        (1.0 - want[1] - 3.07e-6).abs() < 0.01e-6,
        "1 − Y = {}",
        1.0 - want[1]
    );

    // X and Z: Monte Carlo, within 3 standard errors.
    for k in [0, 2] {
        assert!(se[k] > 0.0 && se[k] < 2e-2, "σ = {}", se[k]);
        assert!(
            (xyz[k] - want[k]).abs() < 3.0 * se[k],
            "component {k}: {} vs {} (σ {})",
            xyz[k],
            want[k],
            se[k]
        );
    }

    // Chromaticity against the sun's over the CMFs' whole range (spectrum::xyz).
    let sun_xy = chromaticity(xyz_of(&SUN, 360.0, 830.0, 1.0).unwrap()).unwrap();
    let film_xy = chromaticity(xyz).unwrap();
    let trunc_xy = chromaticity(want).unwrap();
    let sum: f64 = xyz.iter().sum();
    // |∂x/∂X| ≤ (Y + Z)/S², |∂x/∂Z| ≤ X/S², and likewise for y.
    let sigma_x = 3.0 * (se[0] * (xyz[1] + xyz[2]) + se[2] * xyz[0]) / (sum * sum);
    let sigma_y = 3.0 * (se[0] + se[2]) * xyz[1] / (sum * sum);
    for (i, sigma) in [(0, sigma_x), (1, sigma_y)] {
        let bias = (trunc_xy[i] - sun_xy[i]).abs();
        assert!(bias < 1e-4, "truncation moves the chromaticity by {bias}");
        assert!(
            (film_xy[i] - sun_xy[i]).abs() < sigma + bias,
            "xy[{i}]: {} vs {} (3σ {sigma}, bias {bias})",
            film_xy[i],
            sun_xy[i]
        );
    }
}

/// The same with stratified u = (k + ½)/n: a deterministic midpoint rule in the sampler's
/// CDF. Not exact for X and Z (x̄/ȳ and z̄/ȳ grow steeply toward 380 nm, inside the first
/// strata), but at n = 2¹⁴ its error (measured: 1.5·10⁻⁵ and 7·10⁻⁵ relative) is more than
/// 100 times below the standard error of as many independent samples, which the film
/// reports from the samples' spread. Y is exact, as above.
#[test]
fn stratified_white_sunlight_beats_independent_sampling() {
    let visible = VisibleWavelengths::new().unwrap();
    let mut film = Film::new(1, 1).unwrap();
    let n = 1 << 14;
    for k in 0..n {
        let set = HeroSet::sample(&visible, (f64::from(k) + 0.5) / f64::from(n));
        film.add_hero(0, 0, &set, [1.0; 4]).unwrap();
    }
    let xyz = film.xyz(0, 0).unwrap();
    let se = film.standard_error(0, 0).unwrap();
    let want = expected(|_| 1.0);
    assert!((xyz[1] - want[1]).abs() < 1e-11 && se[1] < 1e-15);
    for k in [0, 2] {
        assert!(
            (xyz[k] - want[k]).abs() < 0.01 * se[k],
            "component {k}: {} vs {} (iid σ {})",
            xyz[k],
            want[k],
            se[k]
        );
    }
}

/// A blue-sky spectrum, L ∝ λ⁻⁴: the lane estimator L/p with the visible density converges
/// to the integral the spectrum layer computes. The tolerance adds to 3σ the difference
/// between the film's linear interpolation of cmf·S and the trapezoid rule's (second order
/// in 1 nm, ≲ 10⁻⁶ relative).
#[test]
fn a_rayleigh_sky_converges_to_its_tristimulus_integral() {
    let visible = VisibleWavelengths::new().unwrap();
    let sky = |l: f64| (550.0 / l).powi(4);
    let mut film = Film::new(1, 1).unwrap();
    let mut rng = stream(2, 0);
    for _ in 0..1 << 16 {
        let set = HeroSet::sample(&visible, rng.random::<f64>());
        film.add_hero(0, 0, &set, set.wavelength_nm.map(sky))
            .unwrap();
    }
    let xyz = film.xyz(0, 0).unwrap();
    let se = film.standard_error(0, 0).unwrap();
    let want = expected(sky);
    for k in 0..3 {
        assert!(
            (xyz[k] - want[k]).abs() < 3.0 * se[k] + 1e-6 * want[k],
            "component {k}: {} vs {} (σ {})",
            xyz[k],
            want[k],
            se[k]
        );
    }
    // Bluer than the sun.
    let xy = chromaticity(xyz).unwrap();
    assert!(xy[0] < 0.28 && xy[1] < 0.30, "{xy:?}");
}

/// Feeds pixel (px, py) of `film` the `s`-th..`e`-th samples of its stream.
fn feed(film: &mut Film, visible: &VisibleWavelengths, px: u32, py: u32, s: usize, e: usize) {
    let index = u64::from(py) * u64::from(film.width()) + u64::from(px);
    let mut rng = stream(7, index);
    for k in 0..e {
        let u = rng.random::<f64>();
        let a = rng.random::<f64>();
        if k < s {
            continue;
        }
        let set = HeroSet::sample(visible, u);
        let l = set
            .wavelength_nm
            .map(|l| 1.0 + a * (l / 37.0 + f64::from(px)).sin().abs());
        // One terminated and one invalid lane now and then, to follow the counts too.
        let mut pdf = set.pdf;
        if k % 5 == 0 {
            pdf[3] = 0.0;
        }
        if k % 11 == 0 {
            pdf[2] = f64::NAN;
        }
        film.add(px, py, set.wavelength_nm, pdf, l).unwrap();
    }
}

#[test]
fn tiles_merge_bit_for_bit_and_shared_pixels_to_rounding() {
    let visible = VisibleWavelengths::new().unwrap();
    let (w, h, spp) = (7u32, 5u32, 24usize);
    let mut whole = Film::new(w, h).unwrap();
    for py in 0..h {
        for px in 0..w {
            feed(&mut whole, &visible, px, py, 0, spp);
        }
    }
    assert!(whole.invalid_lanes() > 0);

    // Rows 0–1, and the rest split into two side-by-side tiles.
    let rects = [
        PixelRect::rows(w, 0, 2),
        PixelRect::new(0, 2, 4, 3),
        PixelRect::new(4, 2, 3, 3),
    ];
    let mut merged = Film::new(w, h).unwrap();
    for rect in rects {
        let mut tile = merged.tile(rect).unwrap();
        for py in rect.y0..rect.y0 + rect.height {
            for px in rect.x0..rect.x0 + rect.width {
                feed(&mut tile, &visible, px, py, 0, spp);
            }
        }
        merged.merge(&tile).unwrap();
    }
    assert_eq!(merged, whole);
    for py in 0..h {
        for px in 0..w {
            let (a, b) = (merged.xyz(px, py).unwrap(), whole.xyz(px, py).unwrap());
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
            let (a, b) = (
                merged.standard_error(px, py).unwrap(),
                whole.standard_error(px, py).unwrap(),
            );
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
        }
    }
    assert_eq!(merged.invalid_lanes(), whole.invalid_lanes());
    assert_eq!(merged.total_samples(), u64::from(w * h) * spp as u64);

    // Two films sharing every pixel: the first and second halves of each stream.
    let halves = |split: usize| {
        let mut first = Film::new(w, h).unwrap();
        let mut second = Film::new(w, h).unwrap();
        for py in 0..h {
            for px in 0..w {
                feed(&mut first, &visible, px, py, 0, split);
                feed(&mut second, &visible, px, py, split, spp);
            }
        }
        first.merge(&second).unwrap();
        first
    };
    let shared = halves(spp / 2);
    assert_eq!(
        shared,
        halves(spp / 2),
        "a fixed merge order is deterministic"
    );
    assert_eq!(shared.invalid_lanes(), whole.invalid_lanes());
    for py in 0..h {
        for px in 0..w {
            assert_eq!(shared.sample_count(px, py), whole.sample_count(px, py));
            let (a, b) = (shared.xyz(px, py).unwrap(), whole.xyz(px, py).unwrap());
            for k in 0..3 {
                assert!((a[k] - b[k]).abs() <= 1e-14 * b[k].abs(), "{a:?} vs {b:?}");
            }
        }
    }
}

/// A film with a bright, out-of-gamut blue top-left pixel, a white one and a ramp.
fn test_film(w: u32, h: u32) -> Film {
    let visible = VisibleWavelengths::new().unwrap();
    let mut film = Film::new(w, h).unwrap();
    for py in 0..h {
        for px in 0..w {
            let mut rng = stream(3, u64::from(py * w + px));
            for _ in 0..8 {
                let set = HeroSet::sample(&visible, rng.random::<f64>());
                let level = f64::from(px + py * w) / f64::from(w * h);
                film.add_hero(px, py, &set, [level; 4]).unwrap();
            }
        }
    }
    // 450 nm alone, in every lane: a spectral blue with a negative red.
    let p = 1e-2;
    film.add(0, 0, [450.0; 4], [p; 4], [40.0; 4]).unwrap();
    film
}

#[test]
fn pfm_round_trip_is_exact_and_bottom_up() {
    let dir = scratch("pfm");
    let (w, h) = (6u32, 4u32);
    let film = test_film(w, h);
    let path = dir.join("film.pfm");
    film.write_pfm(&path).unwrap();
    let img = read_pfm(&path).unwrap();
    assert_eq!(
        (img.width, img.height, img.channels, img.scale),
        (w, h, 3, 1.0)
    );
    let linear = film.to_linear_srgb();
    assert!(linear[0][1] < 0.0, "450 nm is outside the sRGB gamut");
    let want: Vec<f32> = linear.iter().flat_map(|c| c.map(|v| v as f32)).collect();
    assert_eq!(
        img.samples.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        want.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    // The file itself: the header, then the bottom row first, so the top-left pixel's red
    // is the first float of the last stored row.
    let bytes = std::fs::read(&path).unwrap();
    let header = format!("PF\n{w} {h}\n-1.0\n");
    assert!(bytes.starts_with(header.as_bytes()));
    assert_eq!(bytes.len(), header.len() + (w * h * 3 * 4) as usize);
    let top_row = header.len() + ((h - 1) * w * 3 * 4) as usize;
    let red = f32::from_le_bytes(bytes[top_row..top_row + 4].try_into().unwrap());
    assert_eq!(red, linear[0][0] as f32);
    assert_eq!(img.rgb(0, 0).unwrap()[0], red);
    // A tile writes only its own pixels.
    let mut tile = film.tile(PixelRect::new(1, 1, 2, 3)).unwrap();
    tile.add(2, 3, [550.0; 4], [0.01; 4], [1.0; 4]).unwrap();
    tile.write_pfm(&dir.join("tile.pfm")).unwrap();
    let t = read_pfm(&dir.join("tile.pfm")).unwrap();
    assert_eq!((t.width, t.height), (2, 3));
    assert!(t.rgb(1, 2).unwrap()[1] > 0.0 && t.rgb(0, 0).unwrap() == [0.0; 3]);
}

#[test]
fn png_is_written_readable_and_the_right_size() {
    let dir = scratch("png");
    let (w, h) = (9u32, 5u32);
    let film = test_film(w, h);
    let tone = ToneMap::auto(&film, 99.5, GamutMapping::Desaturate).unwrap();
    let path = dir.join("film.png");
    film.write_png(&path, &tone).unwrap();
    let file = std::io::BufReader::new(std::fs::File::open(&path).unwrap());
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (w, h));
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    assert!(reader.info().srgb.is_some(), "an sRGB chunk");
    assert_eq!(
        &buf[..info.buffer_size()],
        film.to_srgb8(&tone).unwrap().as_slice()
    );
    // The ramp brightens left to right along the top row (the blue pixel 0 aside).
    let g: Vec<u8> = (1..w as usize).map(|x| buf[3 * x + 1]).collect();
    assert!(g.windows(2).all(|p| p[0] < p[1]), "{g:?}");
    // Only the last pixels of the ramp reach white at the 99.5th percentile.
    assert_eq!(&buf[buf.len() - 3..], &[255, 255, 255]);
    assert!(buf[..buf.len() - 3].chunks(3).any(|p| p != [255, 255, 255]));
}

#[test]
fn bad_sizes_and_unwritable_paths_are_errors() {
    assert!(matches!(
        Film::new(0, 10),
        Err(Error::OutOfRange { name: "width", .. })
    ));
    assert!(matches!(
        Film::new(10, 0),
        Err(Error::OutOfRange { name: "height", .. })
    ));
    let dir = scratch("errors");
    let film = test_film(3, 2);
    let tone = ToneMap::default();

    // A directory that does not exist.
    let missing = dir.join("no-such-dir").join("x.png");
    match film.write_png(&missing, &tone) {
        Err(Error::Io { path, .. }) => assert_eq!(path, missing.display().to_string()),
        other => panic!("expected Error::Io, got {other:?}"),
    }
    let missing = dir.join("no-such-dir").join("x.pfm");
    assert!(matches!(film.write_pfm(&missing), Err(Error::Io { .. })));

    // The destination is a directory: the temporary file is written, the rename fails,
    // and nothing is left behind.
    let occupied = dir.join("occupied");
    std::fs::create_dir(&occupied).unwrap();
    assert!(matches!(
        film.write_png(&occupied, &tone),
        Err(Error::Io { .. })
    ));
    assert!(matches!(film.write_pfm(&occupied), Err(Error::Io { .. })));
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, vec![std::ffi::OsString::from("occupied")]);
    assert!(std::fs::read_dir(&occupied).unwrap().next().is_none());

    // Reading: a missing file and a file that is not a PFM name the path.
    match read_pfm(&dir.join("nothing.pfm")) {
        Err(Error::Io { path, .. }) => assert!(path.ends_with("nothing.pfm")),
        other => panic!("expected Error::Io, got {other:?}"),
    }
    let png = dir.join("a.png");
    film.write_png(&png, &tone).unwrap();
    match read_pfm(&png) {
        Err(Error::Io { path, reason }) => {
            assert!(
                path.ends_with("a.png") && reason.contains("identifier"),
                "{reason}"
            );
        }
        other => panic!("expected Error::Io, got {other:?}"),
    }
}

/// The figures' use of the inverse: the 42° bow around the antisolar point, projected by a
/// camera looking at that point, is a circle of angular radius 42° on the image, every
/// point of it inside a 100° field of view and mapping back to its direction.
#[test]
fn the_antisolar_ring_projects_into_view() {
    let sun = DVec3::new(0.3, 0.9, 0.2).normalize(); // direction toward the sun
    let antisolar = -sun;
    let cam = Camera::new(DVec3::ZERO, antisolar, DVec3::Y, 100.0, 400, 300).unwrap();
    let [cx, cy] = cam.direction_to_pixel(antisolar).unwrap();
    assert!((cx - 200.0).abs() < 1e-9 && (cy - 150.0).abs() < 1e-9);
    let (a, b) = (cam.right(), cam.up());
    for k in 0..36 {
        let phi = f64::from(k) * 10f64.to_radians();
        let (s, c) = 42f64.to_radians().sin_cos();
        let d = c * antisolar + s * (phi.cos() * a + phi.sin() * b);
        let [x, y] = cam.direction_to_pixel(d).unwrap();
        assert!(
            (0.0..400.0).contains(&x) && (0.0..300.0).contains(&y),
            "{x}, {y}"
        );
        let (px, py) = (x.floor() as u32, y.floor() as u32);
        let (_, back) = cam.ray(px, py, [x - f64::from(px), y - f64::from(py)]);
        assert!((back - d).length() < 1e-12);
        assert!((back.angle_between(antisolar) - 42f64.to_radians()).abs() < 1e-12);
    }
}

/// A render's PNG and PFM are one output: both are written, or neither is (here the PFM's
/// directory does not exist, so the PNG must not appear either); the same path twice is
/// refused.
#[test]
fn png_and_pfm_are_all_or_nothing() {
    let dir = scratch("png_pfm");
    let film = test_film(6, 4);
    let tone = ToneMap::new(1.0, GamutMapping::Desaturate).unwrap();
    let png = dir.join("image.png");
    let missing = dir.join("no-such-dir").join("image.pfm");
    assert!(film.write_png_and_pfm(&png, &tone, Some(&missing)).is_err());
    assert!(!png.exists());
    assert!(film.write_png_and_pfm(&png, &tone, Some(&png)).is_err());
    assert!(!png.exists());
    let pfm = dir.join("image.pfm");
    film.write_png_and_pfm(&png, &tone, Some(&pfm)).unwrap();
    assert!(png.exists() && read_pfm(&pfm).is_ok());
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}
