//! A rainbow rendered to PNG through the library, exposed as `droplet render` exposes it:
//! the rain curtain of the default rainbow scene, single scattering, four hero wavelengths
//! per sample, written to `target/examples/rainbow_example.png`.
//!
//! Run: `cargo run --release --example render_png`

use droplet::render::film::{DEFAULT_PERCENTILE, ToneMap};
use droplet::render::renderer::{Integrator, RenderSettings, channel_exposure, render};
use droplet::render::scene::RainbowScene;
use droplet::spectrum::srgb::GamutMapping;

fn main() -> droplet::Result<()> {
    let scene = RainbowScene::default().build(&|| {})?;
    let integrator = Integrator::Single(scene.single_scatter());
    let settings = RenderSettings {
        width: 160,
        height: 90,
        spp: 8,
        seed: 1,
    };
    let out = render(&scene, &integrator, &settings, &|_| {})?;
    // The CLI's exposure: the 99.5th-percentile channel of the linear sRGB image maps to 1,
    // and out-of-gamut colours are desaturated toward their luminance.
    let exposure = channel_exposure(&out.film, DEFAULT_PERCENTILE)?;
    let tone = ToneMap::new(exposure, GamutMapping::Desaturate)?;
    let path = std::path::Path::new("target/examples/rainbow_example.png");
    std::fs::create_dir_all("target/examples").map_err(|e| droplet::Error::Io {
        path: "target/examples".into(),
        reason: e.to_string(),
    })?;
    out.film.write_png(path, &tone)?;
    println!(
        "wrote {} ({}×{}, {} spp, exposure {:.3e}, {:.2e} samples/s)",
        path.display(),
        settings.width,
        settings.height,
        settings.spp,
        exposure,
        out.stats.samples_per_second()
    );
    Ok(())
}
