//! The renderer and its scenes, end to end: the rainbow's bows are where physics puts them,
//! with their colours in the right order and the dark band between them; the fogbow is pale;
//! the image does not depend on the number of threads; the paper's estimator runs; bad input
//! is an error. Every test renders a few thousand to a few tens of thousands of samples from
//! tables of a few wavelengths (shared between tests), so each takes seconds at most.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use droplet::Error;
use droplet::render::Film;
use droplet::render::renderer::{Integrator, RenderSettings, render};
use droplet::render::scene::{
    CloudScene, ColumnLookup, FogbowScene, RainbowScene, RenderScene, TableSettings, View,
};
use droplet::spectrum::solar::AstmG173;
use droplet::spectrum::xyz::xyz_of;
use droplet::table::DropletTable;
use droplet::volume::{PathTracer, Weighting};
use glam::DVec3;

/// Seven columns, 400–700 nm every 50 nm: enough for the bows' order of colours (the
/// primary's spread of ≈ 1.5° across the visible is resolved), few enough to build fast.
fn test_spectrum() -> TableSettings {
    TableSettings {
        wavelengths_nm: (0..7).map(|i| 400.0 + 50.0 * f64::from(i)).collect(),
        ..TableSettings::default()
    }
}

fn rain_table() -> &'static DropletTable {
    static T: OnceLock<DropletTable> = OnceLock::new();
    T.get_or_init(|| {
        RainbowScene::default()
            .drops
            .table(&test_spectrum(), &|| {})
            .unwrap()
    })
}

fn fog_table() -> &'static DropletTable {
    static T: OnceLock<DropletTable> = OnceLock::new();
    T.get_or_init(|| {
        FogbowScene::default()
            .drops
            .table(&test_spectrum(), &|| {})
            .unwrap()
    })
}

fn cloud_table() -> &'static DropletTable {
    static T: OnceLock<DropletTable> = OnceLock::new();
    T.get_or_init(|| {
        let spectrum = TableSettings {
            wavelengths_nm: vec![450.0, 550.0, 650.0],
            ..TableSettings::default()
        };
        CloudScene::default()
            .drops
            .table(&spectrum, &|| {})
            .unwrap()
    })
}

fn rainbow() -> RenderScene {
    RainbowScene::default().with_table(rain_table()).unwrap()
}

fn fogbow() -> RenderScene {
    FogbowScene::default().with_table(fog_table()).unwrap()
}

/// A cloud at a quarter of the default resolution (16³): the grid generation is then
/// negligible next to the render.
fn cloud() -> RenderScene {
    let mut c = CloudScene::default();
    c.cloud.resolution = [16, 16, 16];
    c.with_table(cloud_table()).unwrap()
}

/// A vertical strip of the sky straight above the antisolar point: pixels whose rays make
/// angles φ from 16° to 56° with the antisolar direction, 0.25° a row (height 160 px over a
/// 40° field), 4 columns wide. The strip's centre is φ = 36°, i.e. 26° above the horizon
/// for the default sun at 10°.
fn strip(scene: &mut RenderScene) -> (u32, u32) {
    let a = scene.lights.sun.unwrap().direction(); // toward the antisolar point
    let centre = 36.0f64.to_radians();
    // Rotate a upward (toward +z) by φ in its vertical plane.
    let horizontal = DVec3::new(a.x, a.y, 0.0).normalize();
    let e = a.z.asin(); // −10°
    let look = horizontal * (e + centre).cos() + DVec3::Z * (e + centre).sin();
    scene.view = View {
        position: scene.view.position,
        look_at: scene.view.position + look,
        up: DVec3::Z,
        vfov_deg: 40.0,
    };
    (4, 160)
}

/// The film's profile against φ, the angle from the antisolar point, in 0.5° bins from 16°
/// to 56°: summed XYZ and the pixel count of each bin.
fn profile(scene: &RenderScene, film: &Film) -> Vec<(f64, [f64; 3])> {
    let camera = scene.view.camera(film.width(), film.height()).unwrap();
    let a = scene.lights.sun.unwrap().direction();
    let bins = 80;
    let mut sum = vec![([0.0; 3], 0u32); bins];
    for py in 0..film.height() {
        for px in 0..film.width() {
            let (_, d) = camera.ray(px, py, [0.5, 0.5]);
            let phi = d.angle_between(a).to_degrees();
            let b = ((phi - 16.0) / 0.5).floor();
            if (0.0..bins as f64).contains(&b) {
                let xyz = film.xyz(px, py).unwrap();
                let s = &mut sum[b as usize];
                for (acc, v) in s.0.iter_mut().zip(xyz) {
                    *acc += v;
                }
                s.1 += 1;
            }
        }
    }
    sum.iter()
        .enumerate()
        .filter(|(_, s)| s.1 > 0)
        .map(|(b, s)| (16.25 + 0.5 * b as f64, s.0.map(|v| v / f64::from(s.1))))
        .collect()
}

fn mean_y(p: &[(f64, [f64; 3])], lo: f64, hi: f64) -> f64 {
    let v: Vec<f64> = p
        .iter()
        .filter(|(phi, _)| (lo..hi).contains(phi))
        .map(|(_, x)| x[1])
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

/// The bin of largest Y with φ in [lo, hi).
fn peak(p: &[(f64, [f64; 3])], lo: f64, hi: f64) -> f64 {
    p.iter()
        .filter(|(phi, _)| (lo..hi).contains(phi))
        .max_by(|a, b| a.1[1].total_cmp(&b.1[1]))
        .unwrap()
        .0
}

/// Redness: the chromaticity x of the mean XYZ over φ in [lo, hi) (x grows toward red).
fn red_x(p: &[(f64, [f64; 3])], lo: f64, hi: f64) -> f64 {
    let mut s = [0.0; 3];
    for (_, x) in p.iter().filter(|(phi, _)| (lo..hi).contains(phi)) {
        for c in 0..3 {
            s[c] += x[c];
        }
    }
    chromaticity(s)[0]
}

/// CIE xy of an XYZ (black: the origin).
fn chromaticity(xyz: [f64; 3]) -> [f64; 2] {
    droplet::spectrum::xyz::chromaticity(xyz).unwrap_or([0.0; 2])
}

fn single(scene: &RenderScene) -> Integrator {
    Integrator::Single(scene.single_scatter())
}

fn settings(width: u32, height: u32, spp: u32) -> RenderSettings {
    RenderSettings {
        width,
        height,
        spp,
        seed: 7,
    }
}

/// The rainbow by single scattering: the luminance peaks of the bows, the dark band, and the
/// order of the colours.
///
/// Where physics puts them, for water (n ≈ 1.334 at 550 nm): the geometric (Descartes)
/// primary bow 42.0–42.4° from the antisolar point (red, outermost) down to 40.6° (violet),
/// the secondary 50.3° (red, innermost) to 53.4° (violet). For a 0.5 mm drop Airy theory moves
/// each maximum a few tenths of a degree inside the geometric angle (toward larger θ for the
/// primary, smaller φ here; the opposite for the secondary), and the sun's disc blurs by
/// 0.27°. The luminance peaks, weighted by ȳ toward 550 nm, are therefore expected at
/// φ ≈ 41.5° and ≈ 52°. Tolerances: ±1° around 41.75° and 51.75° (twice the 0.5° bin, plus
/// the spread of the peak across the seven columns), wide enough for the binning and
/// noise, narrow enough to tell 42° from 38° (a fogbow) or from 51°.
#[test]
fn rainbow_bows_are_where_physics_puts_them() {
    let mut scene = rainbow();
    let (w, h) = strip(&mut scene);
    let out = render(&scene, &single(&scene), &settings(w, h, 16), &|_| {}).unwrap();
    assert_eq!(out.film.invalid_lanes(), 0);
    let p = profile(&scene, &out.film);
    let primary = peak(&p, 36.0, 47.0);
    let secondary = peak(&p, 47.0, 56.0);
    assert!(
        (primary - 41.75).abs() <= 1.0,
        "primary bow at {primary}°, expected 41.75 ± 1°"
    );
    assert!(
        (secondary - 51.75).abs() <= 1.0,
        "secondary bow at {secondary}°, expected 51.75 ± 1°"
    );
    // Alexander's dark band, 44–49°: only external reflection (p ≈ 0.001 sr⁻¹) against
    // 0.01–0.02 sr⁻¹ inside the primary bow (reflection plus the bow's inner tail), so
    // a tenth of the inside's scattered light, plus the sky seen through the rain (2·10⁻³
    // × 0.85): measured Y 1.97·10⁻³ against 5.8·10⁻³ inside (30–38°). Asserted below half
    // the inside, and below the secondary's peak (4.8·10⁻³).
    let inside = mean_y(&p, 30.0, 38.0);
    let band = mean_y(&p, 44.0, 49.0);
    let secondary_y = mean_y(&p, secondary - 0.5, secondary + 0.5);
    assert!(
        band < 0.5 * inside,
        "dark band Y {band:.3e} not below half the inside's {inside:.3e}"
    );
    assert!(
        band < secondary_y,
        "band {band:.3e} vs secondary {secondary_y:.3e}"
    );
    // Colours: red outside on the primary (x larger just outside the peak than just inside),
    // reversed on the secondary. Measured x: primary 0.46 outside, 0.29 inside; secondary
    // 0.39 inside, 0.30 outside. Asserted with a margin of 0.01.
    let (po, pi) = (
        red_x(&p, primary + 0.25, primary + 1.25),
        red_x(&p, primary - 1.25, primary - 0.25),
    );
    assert!(
        po > pi + 0.01,
        "primary: x outside {po:.3} vs inside {pi:.3}"
    );
    let (so, si) = (
        red_x(&p, secondary + 0.25, secondary + 1.75),
        red_x(&p, secondary - 1.75, secondary - 0.25),
    );
    assert!(
        si > so + 0.01,
        "secondary: x inside {si:.3} vs outside {so:.3}"
    );
}

/// The chroma of a bow: the largest distance in the CIE xy plane from the sun's white among
/// the 0.5° bins of the profile whose luminance is at least a fifth of the brightest bin's.
fn chroma(scene: &RenderScene, film: &Film) -> f64 {
    let white = chromaticity(xyz_of(&AstmG173::Extraterrestrial, 380.0, 780.0, 1.0).unwrap());
    let p = profile(scene, film);
    let y_max = p.iter().map(|b| b.1[1]).fold(0.0, f64::max);
    p.iter()
        .filter(|b| b.1[1] >= 0.2 * y_max)
        .map(|b| {
            let c = chromaticity(b.1);
            (c[0] - white[0]).hypot(c[1] - white[1])
        })
        .fold(0.0, f64::max)
}

/// The fogbow is much paler than the rainbow: its 15 µm drops diffract each colour's bow over
/// several degrees and the colours overlap. Measured with the strip camera of the rainbow
/// test (seed 7): the rainbow's most saturated bright bin lies 0.18 from white in xy (its
/// red edge, x ≈ 0.50), the fogbow's 0.066 (its yellowish outer edge; bin noise ≈ 0.01).
/// Asserted: the fogbow's chroma below half the rainbow's. And it is broad: 5.5° above half
/// its height against the primary's 1.5°; asserted more than twice.
#[test]
fn fogbow_is_much_paler_than_the_rainbow() {
    let mut rain = rainbow();
    let mut fog = fogbow();
    let (w, h) = strip(&mut rain);
    strip(&mut fog);
    let s = settings(w, h, 16);
    let r = render(&rain, &single(&rain), &s, &|_| {}).unwrap();
    let f = render(&fog, &single(&fog), &s, &|_| {}).unwrap();
    let (cr, cf) = (chroma(&rain, &r.film), chroma(&fog, &f.film));
    assert!(cr > 0.05, "the rainbow should be saturated: chroma {cr:.3}");
    assert!(cf < 0.5 * cr, "fogbow chroma {cf:.3} vs rainbow {cr:.3}");
    // Broad: the width of the part above half the peak (over the band's darkest bin).
    let width = |scene: &RenderScene, film: &Film, lo: f64, hi: f64| {
        let p = profile(scene, film);
        let inband: Vec<_> = p.iter().filter(|b| (lo..hi).contains(&b.0)).collect();
        let bg = inband.iter().map(|b| b.1[1]).fold(f64::INFINITY, f64::min);
        let top = inband.iter().map(|b| b.1[1]).fold(0.0, f64::max);
        inband
            .iter()
            .filter(|b| b.1[1] - bg > 0.5 * (top - bg))
            .count() as f64
            * 0.5
    };
    let (wr, wf) = (
        width(&rain, &r.film, 38.0, 46.0),
        width(&fog, &f.film, 30.0, 46.0),
    );
    assert!(wf > 2.0 * wr, "fogbow {wf}° wide vs the primary's {wr}°");
}

/// The same seed gives the same film, bit for bit, on 1 and 2 threads, for both integrators
/// (the cloud: delta and ratio tracking in a grid; the fog: jittered marching).
#[test]
fn same_seed_same_film_for_any_thread_count() {
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let c = cloud();
    let f = fogbow();
    let path = Integrator::Path(PathTracer::default());
    let s = settings(24, 14, 4);
    let run = |scene: &RenderScene, integrator: &Integrator, threads| {
        pool(threads).install(|| render(scene, integrator, &s, &|_| {}).unwrap())
    };
    let one = run(&c, &path, 1);
    let two = run(&c, &path, 2);
    assert_eq!(one.stats.threads, 1);
    assert_eq!(two.stats.threads, 2);
    assert_eq!(one.film, two.film);
    assert!(one.film.total_samples() == 24 * 14 * 4);
    let one = run(&f, &single(&f), 1);
    let two = run(&f, &single(&f), 2);
    assert_eq!(one.film, two.film);
    // Another seed, another film.
    let other = render(&f, &single(&f), &RenderSettings { seed: 8, ..s }, &|_| {}).unwrap();
    assert_ne!(other.film, one.film);
}

/// Rain of no drops: every camera ray sees the sky, so each pixel's XYZ estimates the sky's
/// radiance times the sun's white, Y = L (1 − 3.1·10⁻⁶) (the film's normalisation over the
/// sampled 380–780 nm). With the renderer's wavelength density and 4 × 16 stratified
/// wavelengths a pixel, X, Y and Z have relative errors of about 0.004 (renderer docs):
/// asserted within 2 % in Y and 0.005 in xy, for both integrators.
#[test]
fn an_empty_scene_renders_the_sky() {
    let mut s = RainbowScene::default();
    s.drops.number_density_per_m3 = 0.0;
    let scene = s.with_table(rain_table()).unwrap();
    let sky = scene.lights.environment.unwrap().radiance;
    let white = chromaticity(xyz_of(&AstmG173::Extraterrestrial, 380.0, 780.0, 1.0).unwrap());
    for integrator in [single(&scene), Integrator::Path(PathTracer::default())] {
        let out = render(&scene, &integrator, &settings(8, 5, 16), &|_| {}).unwrap();
        for py in 0..5 {
            for px in 0..8 {
                let xyz = out.film.xyz(px, py).unwrap();
                assert!(
                    (xyz[1] / sky - (1.0 - 3.1e-6)).abs() < 0.02,
                    "{}: Y {} vs sky {sky}",
                    integrator.name(),
                    xyz[1]
                );
                let c = chromaticity(xyz);
                assert!(
                    (c[0] - white[0]).hypot(c[1] - white[1]) < 0.005,
                    "{c:?} vs {white:?}"
                );
            }
        }
    }
}

/// The paper's estimator renders: the cloud under the paper's planar light (its estimator
/// counts only paths that reach a light), K = 16 events, its (1/(4π))^s weight, a bias of
/// 0.3 toward the light. The image is finite, not black, and darker than the unbiased one
/// under the same light (every event scales a path by 1/(4π)).
#[test]
fn the_papers_estimator_runs() {
    let scene = cloud().with_planar_light().unwrap();
    assert!(scene.lights.sun.is_none() && scene.lights.planar.is_some());
    let s = settings(16, 9, 4);
    let paper = PathTracer::paper(16, Weighting::PaperEvents, 0.3).unwrap();
    let out = render(&scene, &Integrator::Path(paper), &s, &|_| {}).unwrap();
    assert_eq!(out.film.invalid_lanes(), 0);
    let y: Vec<f64> = out.film.to_xyz().iter().map(|c| c[1]).collect();
    assert!(y.iter().all(|v| v.is_finite() && *v >= 0.0));
    assert!(y.iter().any(|&v| v > 0.0));
    // Darker than the unbiased path tracer under the same light, same seed and pixels. The
    // pixels that see the planar light past the cloud (no event) are equal in both; where
    // the cloud scatters, the paper scales the light by (4π)^−s ≤ 1/(4π) ≈ 0.08 and cuts it
    // at 16 events, and its uncorrected bias (weight 1 on lobe directions, b = 0.3) can at
    // most add a factor ~1/(1 − b) ≈ 1.4 of paths reaching the light: well below half.
    let unbiased = render(
        &scene,
        &Integrator::Path(PathTracer::default()),
        &s,
        &|_| {},
    )
    .unwrap();
    let yu: Vec<f64> = unbiased.film.to_xyz().iter().map(|c| c[1]).collect();
    let (mut sp, mut su, mut differ) = (0.0, 0.0, 0);
    for (p, u) in y.iter().zip(&yu) {
        if p != u {
            sp += p;
            su += u;
            differ += 1;
        }
    }
    println!(
        "{differ} of {} pixels differ: paper ΣY = {sp:.4e}, unbiased ΣY = {su:.4e}",
        y.len()
    );
    assert!(
        differ > 0 && sp < 0.5 * su,
        "paper ΣY {sp} not below half the unbiased {su}"
    );
    // Its single-scattering counterpart: marching without jitter.
    let march = render(
        &scene,
        &Integrator::Single(scene.papers_single_scatter()),
        &s,
        &|_| {},
    )
    .unwrap();
    assert_eq!(march.film.invalid_lanes(), 0);
}

/// The scenes' truncated forward peak: what is cut, f = (1 − σ_t'/σ_t)/ω, is the
/// diffraction half of the scattering at every column (0.42–0.52 for the cloud's 10 µm drops
/// within 5°, measured 0.45–0.47), and σ_s p is unchanged outside the cap.
#[test]
fn truncation_cuts_the_diffraction_half_and_keeps_the_rest() {
    use droplet::volume::Phase;
    let mut c = CloudScene::default();
    c.drops.forward_peak_deg = None;
    let exact = c
        .drops
        .spectral_optics(cloud_table(), ColumnLookup::Nearest)
        .unwrap();
    c.drops.forward_peak_deg = Some(5.0);
    let cut = c
        .drops
        .spectral_optics(cloud_table(), ColumnLookup::Nearest)
        .unwrap();
    for (o, t) in exact.optics().iter().zip(cut.optics()) {
        let f = (1.0 - t.sigma_t / o.sigma_t) / o.albedo;
        assert!((0.42..0.52).contains(&f), "f = {f}");
        let (Phase::Table(p), Phase::Table(q)) = (&o.phase, &t.phase) else {
            panic!("table phase functions expected")
        };
        for deg in [5.0f64, 10.0, 45.0, 98.0, 140.0, 179.0] {
            let th = deg.to_radians();
            let before = o.sigma_t * o.albedo * p.phase(th);
            let after = t.sigma_t * t.albedo * q.phase(th);
            assert!(
                (after / before - 1.0).abs() < 1e-9,
                "{deg}°: {after} vs {before}"
            );
        }
    }
    // Out of range: the volume layer accepts (0, 10°].
    c.drops.forward_peak_deg = Some(20.0);
    assert!(
        c.drops
            .spectral_optics(cloud_table(), ColumnLookup::Nearest)
            .is_err()
    );
}

#[test]
fn bad_settings_are_errors_naming_them() {
    let scene = fogbow();
    let name = |s: RenderSettings| match render(&scene, &single(&scene), &s, &|_| {}) {
        Err(Error::OutOfRange { name, .. } | Error::InvalidInput { name, .. }) => name,
        other => panic!("unexpected {other:?}"),
    };
    assert_eq!(name(settings(0, 4, 1)), "width");
    assert_eq!(name(settings(4, 0, 1)), "height");
    assert_eq!(name(settings(4, 4, 0)), "spp");
    assert_eq!(name(settings(1 << 14, 1 << 13, 1)), "width");
    let bad = Integrator::Single(droplet::volume::SingleScatter::Marching {
        step: 0.0,
        jitter: true,
    });
    assert!(render(&scene, &bad, &settings(2, 2, 1), &|_| {}).is_err());
}

// The command line.

fn droplet(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_droplet"))
        .args(args)
        .output()
        .expect("run droplet")
}

fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("render-{test}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Exit code 2, a message on stderr containing `needle`, and no file written.
fn rejects(args: &[&str], needle: &str, dir: &Path) {
    let out = droplet(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
    assert_eq!(
        std::fs::read_dir(dir).unwrap().count(),
        0,
        "{args:?} left a file"
    );
}

#[test]
fn cli_bad_input_is_exit_code_2_before_any_work() {
    let dir = scratch("bad");
    let png = dir.join("out.png");
    let png = png.to_str().unwrap();
    let base = |extra: &[&'static str]| -> Vec<String> {
        let mut v = vec!["render".to_string(), "--out".into(), png.into()];
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let run = |extra: &[&'static str], needle: &str| {
        let args = base(extra);
        let args: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        rejects(&args, needle, &dir);
    };
    run(&["--scene", "sunset"], "valid: rainbow, fogbow, cloud");
    run(
        &["--scene", "rainbow", "--integrator", "photon"],
        "valid: single, path",
    );
    run(
        &["--scene", "rainbow", "--estimator", "biased"],
        "valid: unbiased, paper",
    );
    run(&["--scene", "rainbow", "--width", "0"], "--width");
    run(&["--scene", "rainbow", "--height", "0"], "--height");
    run(&["--scene", "rainbow", "--spp", "0"], "--spp");
    run(&["--scene", "rainbow", "--spp", "1.5"], "--spp");
    run(&["--scene", "rainbow", "--threads", "0"], "--threads");
    run(&["--scene", "rainbow", "--tolerance", "2"], "--tolerance");
    run(
        &["--scene", "rainbow", "--wavelengths-nm", "300:800:10"],
        "--wavelengths-nm",
    );
    run(
        &[
            "--scene",
            "rainbow",
            "--integrator",
            "path",
            "--march-step",
            "5",
        ],
        "--march-step",
    );
    // An output directory that does not exist, for the PNG and for the PFM.
    let missing = dir.join("no/such/dir/out.png");
    rejects(
        &[
            "render",
            "--scene",
            "fogbow",
            "--out",
            missing.to_str().unwrap(),
        ],
        "does not exist",
        &dir,
    );
    let pfm = dir.join("nowhere/out.pfm");
    rejects(
        &[
            "render",
            "--scene",
            "fogbow",
            "--out",
            png,
            "--pfm",
            pfm.to_str().unwrap(),
        ],
        "does not exist",
        &dir,
    );
    // A directory as the output.
    rejects(
        &[
            "render",
            "--scene",
            "fogbow",
            "--out",
            dir.to_str().unwrap(),
        ],
        "is a directory",
        &dir,
    );
}

#[test]
fn cli_renders_a_png_and_a_pfm() {
    let dir = scratch("ok");
    let (png, pfm) = (dir.join("fog.png"), dir.join("fog.pfm"));
    let out = droplet(&[
        "render",
        "--scene",
        "fogbow",
        "--integrator",
        "single",
        "--wavelengths-nm",
        "450,550,650",
        "--width",
        "12",
        "--height",
        "7",
        "--spp",
        "2",
        "--threads",
        "2",
        "--out",
        png.to_str().unwrap(),
        "--pfm",
        pfm.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let last = text.lines().last().unwrap();
    assert!(
        last.contains("samples/s") && last.contains("168 samples"),
        "{last}"
    );
    let img = droplet::render::read_pfm(&pfm).unwrap();
    assert_eq!((img.width, img.height), (12, 7));
    assert!(img.samples.iter().all(|v| v.is_finite()));
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    // The paper's estimator through the CLI: planar light, a note on stderr.
    let out = droplet(&[
        "render",
        "--scene",
        "fogbow",
        "--estimator",
        "paper",
        "--wavelengths-nm",
        "450,550,650",
        "--width",
        "8",
        "--height",
        "5",
        "--spp",
        "2",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("planar light"));
}
