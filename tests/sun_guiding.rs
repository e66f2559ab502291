//! Sun-guided sampling (`PathTracer::sun_guiding`): unbiased for any ε on a slab with a long
//! reference, and refused where it cannot apply.

use std::process::Command;

use droplet::volume::Phase;
use droplet::volume::estimate::VOV_LIMIT;
use droplet::volume::path::PathTracer;
use droplet::volume::slab::{Illumination, Integrator, SlabSpec};

fn spec(eps: f64, n: u64, seed: u64) -> SlabSpec {
    let mut s = SlabSpec {
        albedo: 0.8,
        optical_depth: 1.0,
        phase: Phase::hg(0.7).unwrap(),
        mu0: 0.5,
        view_mu: 0.9,
        ..SlabSpec::default()
    };
    s.integrator = Integrator::Path(PathTracer {
        sun_guiding: eps,
        ..PathTracer::default()
    });
    s.samples = n;
    s.seed = seed;
    s
}

/// ω = 0.8, τ = 1, HG 0.7: the reference is the unguided estimator at 10⁶ paths (seed 99),
/// each guided run 10⁵ paths (seed 3); every difference within 3σ of both errors combined,
/// and every VOV under 0.1, so the σ can be trusted. Measured with the CLI (2·10⁶ reference):
/// up 0.016838 ± 0.23 %, ε = 0 / 0.1 / 0.5 0.016851 / 0.016896 / 0.016999 (± 0.8–1.1 %);
/// down 0.080516 ± 0.10 %, 0.081031 / 0.080597 / 0.080903 (± 0.4–0.5 %): guiding even lowers
/// the error here.
#[test]
fn unbiased_for_any_guiding() {
    for up in [true, false] {
        let reference = spec(0.0, 1_000_000, 99)
            .radiance_only(up, None, &|_| {})
            .unwrap();
        for eps in [0.0, 0.1, 0.5] {
            let e = spec(eps, 100_000, 3)
                .radiance_only(up, None, &|_| {})
                .unwrap();
            let se = e.stderr[0].hypot(reference.stderr[0]);
            println!(
                "up {up} ε {eps}: {} ± {} (VOV {}), reference {} ± {}",
                e.mean[0], e.stderr[0], e.vov[0], reference.mean[0], reference.stderr[0]
            );
            assert!((e.mean[0] - reference.mean[0]).abs() <= 3.0 * se);
            assert!(e.vov[0] < VOV_LIMIT);
        }
    }
}

#[test]
fn bad_guiding_is_an_error_naming_it() {
    for eps in [f64::NAN, 1.0, -0.1] {
        let e = spec(eps, 1000, 1).validate().unwrap_err().to_string();
        assert!(e.contains("sun_guiding"), "{e}");
    }
    let mut s = spec(0.2, 1000, 1);
    s.illumination = Illumination::Diffuse;
    let e = s.validate().unwrap_err().to_string();
    assert!(e.contains("sun_guiding"), "{e}");
}

#[test]
fn cli_refuses_bad_guiding_with_exit_2() {
    let base = [
        "slab",
        "--albedo",
        "0.5",
        "--optical-depth",
        "1",
        "--samples",
        "100",
    ];
    for extra in [
        &["--sun-guiding", "1"][..],
        &["--sun-guiding", "nan"],
        &["--sun-guiding", "-0.5"],
        &["--sun-guiding", "0.2", "--light", "planar"],
        &["--sun-guiding", "0.2", "--integrator", "single"],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_droplet"))
            .args(base)
            .args(extra)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains("--sun-guiding"), "{extra:?}: {err}");
    }
    for extra in [
        &["--integrator", "single", "--sun-guiding", "0.2"][..],
        &["--sun-guiding", "1"],
        &["--estimator", "paper", "--sun-guiding", "0.1"],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_droplet"))
            .args(["render", "--scene", "rainbow", "--out"])
            .arg(std::env::temp_dir().join("droplet_sun_guiding_refused.png"))
            .args(extra)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "render {extra:?}: {err}");
        assert!(err.contains("--sun-guiding"), "render {extra:?}: {err}");
    }
    let ok = Command::new(env!("CARGO_BIN_EXE_droplet"))
        .args(base)
        .args(["--sun-guiding", "0.3", "--json"])
        .output()
        .unwrap();
    assert!(ok.status.success());
    let v: serde_json::Value = serde_json::from_slice(&ok.stdout).unwrap();
    assert!(v["vov"]["radiance_up"].is_number() && v["stderr"]["radiance_up"].is_number());
}
