//! The library's direction samplers over (cos θ, φ), not θ alone: the chi-square test with φ
//! cells for the table sampler, Henyey–Greenstein and the uniform sphere, and the azimuth and
//! the frame checked directly, sample by sample.
//!
//! A θ-only test cannot see an azimuth drawn over half its range (φ = π u instead of 2π u):
//! every sample keeps its θ. With 8 φ cells that bug empties half the cells and the statistic
//! is of the order of the sample count; the direct test sees it at the first sample with
//! u₂ > 0. The four chi-square cases share α = 0.01 by Šidák (k = 4); seeds are fixed.

use std::f64::consts::PI;
use std::sync::OnceLock;

use droplet::sampling::DirectionSampler;
use droplet::sampling::chi2::{Chi2Config, Chi2Report, WeightCheck};
use droplet::sampling::phase_sampler::PhaseSampler;
use droplet::sampling::sphere::{Frame, HenyeyGreenstein, Isotropic, UniformSphere};
use glam::DVec3;

const CASES: usize = 4;

/// 10 µm water drops at 550 nm (Mie, no sun disc): the table sampler on a real column.
fn mie_sampler() -> &'static PhaseSampler {
    static S: OnceLock<PhaseSampler> = OnceLock::new();
    S.get_or_init(|| {
        let t = droplet::table::mie_water_table(
            10.0,
            &[550.0],
            1e-3,
            droplet::table::SunProfile::Point,
        )
        .unwrap();
        PhaseSampler::new(&t.columns[0]).unwrap()
    })
}

fn oblique() -> DVec3 {
    DVec3::new(0.3, -0.5, 0.8).normalize()
}

fn run<S: DirectionSampler>(name: &str, s: &S, seed: u64, check: WeightCheck) -> Chi2Report {
    let cfg = Chi2Config {
        samples: 400_000,
        seed,
        phi_bins: 8,
        sidak_tests: CASES,
        weight_check: check,
        ..Chi2Config::new(oblique())
    };
    let r = cfg.run(s).unwrap();
    println!(
        "{name}: {} θ × {} φ cells, χ² = {:.1} / {} dof, p = {:.3}",
        r.theta_bins, r.phi_bins, r.statistic, r.dof, r.p_value
    );
    r
}

#[test]
fn samplers_pass_chi_square_over_theta_and_phi() {
    let table = run(
        "Mie 10 µm table",
        mie_sampler(),
        41,
        WeightCheck::Equals(1.0),
    );
    assert!(table.pass, "{table:?}");
    let hg = HenyeyGreenstein::new(0.7).unwrap();
    let r = run("HG g = 0.7", &hg, 42, WeightCheck::Equals(1.0));
    assert!(r.pass, "{r:?}");
    let back = HenyeyGreenstein::new(-0.4).unwrap();
    let r = run("HG g = −0.4", &back, 43, WeightCheck::Equals(1.0));
    assert!(r.pass, "{r:?}");
    let uniform = UniformSphere::new(HenyeyGreenstein::new(0.5).unwrap());
    let r = run("uniform sphere", &uniform, 44, WeightCheck::SupportOnly);
    assert!(r.pass, "{r:?}");
    // Every φ cell of the table sampler holds samples (an azimuth over half the circle
    // leaves half of them empty).
    for phi in 0..8 {
        let n: u64 = table.observed.iter().skip(phi).step_by(8).sum();
        assert!(n > 400_000 / 8 * 9 / 10, "φ cell {phi}: {n} samples");
    }
}

/// The drawn direction's angles in wi's own frame are exactly (θ(u₁), 2π u₂).
fn check_angles<S: DirectionSampler>(name: &str, s: &S, theta_of: impl Fn(f64) -> f64) {
    for wi in [
        DVec3::Z,
        -DVec3::Z,
        oblique(),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(-0.2, 0.9, -0.1).normalize(),
    ] {
        let frame = Frame::from_unit(wi);
        for i in 0..16 {
            for k in 0..64 {
                let u = [(i as f64 + 0.5) / 16.0, (k as f64 + 0.25) / 64.0];
                let wo = s.sample(wi, u).unwrap().wo;
                assert!(
                    (wo.length() - 1.0).abs() < 1e-12,
                    "{name}: |wo| = {}",
                    wo.length()
                );
                let (theta, phi) = frame.angles(wo);
                let want_phi = 2.0 * PI * u[1];
                let dphi = (phi - want_phi).abs();
                assert!(
                    dphi.min(2.0 * PI - dphi) < 1e-9,
                    "{name}: wi {wi}, u {u:?}: φ = {phi}, want {want_phi}"
                );
                let want_theta = theta_of(u[0]);
                assert!(
                    (theta - want_theta).abs() < 1e-9,
                    "{name}: u {u:?}: θ = {theta}, want {want_theta}"
                );
                // The same angle without the frame: the cosine with wi.
                assert!((wo.dot(wi) - want_theta.cos()).abs() < 1e-12, "{name}");
            }
        }
    }
}

#[test]
fn azimuth_is_two_pi_u_in_the_frame_of_wi() {
    let s = mie_sampler();
    check_angles("table", s, |u| s.sample_theta(u).0);
    let hg = HenyeyGreenstein::new(0.7).unwrap();
    check_angles("HG", &hg, |u| {
        let m = hg.sample_one_minus_cos(u);
        (1.0 - m).clamp(-1.0, 1.0).acos()
    });
    check_angles("uniform", &UniformSphere::new(Isotropic), |u| {
        2.0 * u.sqrt().asin()
    });
}

#[test]
fn frames_are_right_handed_and_orthonormal() {
    let mut dirs = vec![DVec3::Z, -DVec3::Z, DVec3::X, -DVec3::Y];
    for i in 0..200 {
        let z = -1.0 + (i as f64 + 0.5) / 100.0;
        let phi = 2.399_963_229_728_653 * i as f64; // the golden angle
        let r = (1.0 - z * z).sqrt();
        dirs.push(DVec3::new(r * phi.cos(), r * phi.sin(), z));
    }
    for n in dirs {
        let f = Frame::from_unit(n);
        for (a, b) in [(f.s, f.t), (f.t, f.n), (f.n, f.s)] {
            assert!(a.dot(b).abs() < 1e-14, "{n}: not orthogonal");
        }
        for v in [f.s, f.t, f.n] {
            assert!((v.length() - 1.0).abs() < 1e-14, "{n}: not unit");
        }
        assert!((f.s.cross(f.t) - f.n).length() < 1e-14, "{n}: s × t ≠ n");
        // direction(θ, φ) goes round n counter-clockwise from s toward t.
        let d = f.direction(1.0, 0.0, 0.5 * PI);
        assert!((d - f.t).length() < 1e-14, "{n}: φ = π/2 is not t");
        let (theta, phi) = f.angles(f.direction(0.6, 0.8, 4.0));
        assert!((theta - 0.6f64.atan2(0.8)).abs() < 1e-13 && (phi - 4.0).abs() < 1e-13);
    }
}

/// Where the drawn θ has q(θ) = 2π p sin θ / M = 0 (θ = 0, or a grid end where p = 0) the
/// table sampler steps inside its segment by the smallest offset that makes q > 0: u = 0
/// draws θ = 0 (sin θ = 0) and must return a θ within a few ulps of 0; on a table with p = 0
/// at θ = 0, where q ∝ θ², the first θ with q above the smallest subnormal (θ² ≳ 5·10⁻³²⁴,
/// θ ≈ 2·10⁻¹⁶², found by doubling: within a factor 2). Each returns q > 0 equal to `theta_pdf` (the sample's density is never 0).
#[test]
fn table_draw_steps_off_zeros_of_its_density() {
    let s = mie_sampler();
    let (t, q) = s.sample_theta(0.0);
    assert!(t > 0.0 && t < 1e-300, "θ = {t}");
    assert!(q > 0.0 && q == s.theta_pdf(t), "q = {q}");
    // p = 0 at θ = 0 (and π), positive between.
    let theta: Vec<f64> = (0..=100).map(|i| f64::from(i) / 100.0 * PI).collect();
    let phase: Vec<f64> = theta.iter().map(|t| t.sin() * (1.0 + t.cos())).collect();
    let col = droplet::table::TableColumn::phase_only(550.0, theta, phase, 1.0);
    let z = PhaseSampler::new(&col).unwrap();
    let (t, q) = z.sample_theta(0.0);
    assert!(t > 1e-162 && t < 1e-161, "θ = {t}");
    assert!(q > 0.0 && q == z.theta_pdf(t), "q = {q}");
}
