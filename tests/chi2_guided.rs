//! The direction densities of sun-guided sampling over (cos θ, φ): the chi-square test with φ
//! cells for the peak lobe alone ([`PeakLobe`], a real Mie table's forward peak re-centred on
//! the sun) and for the mixture the path tracer draws from,
//! (1 − ε) p(wi, ·) + ε [½ lobe + ½ sun disc] ([`SunGuide`], `PathTracer::sun_guiding`).
//!
//! The lobe and the disc have edges (θ_c = 1° and the sun's 0.2665° radius around the sun's
//! direction): with wi on that direction both are θ edges of the cells, so the cubature never
//! straddles a jump, and the fine log cells see the peak's shape. With wi 39° away the guided
//! part lies inside one (θ, φ) cell, and the test sees that it is centred on the sun whatever
//! wi is, and its weight ε. Four chi-square tests share α = 0.01 by Šidák (k = 4); seeds are
//! fixed.
//!
//! The mixture here is assembled as `PathTracer::scatter` assembles it (choose the guide with
//! probability ε, density the ε-mixture), from the library's own `SunGuide::sample`/`pdf` and
//! the phase function's `sample`/`pdf`; `scatter` itself is private, and its use of these is
//! tested by tests/sun_guiding.rs (unbiased for any ε).

use std::f64::consts::PI;
use std::sync::{Arc, OnceLock};

use droplet::sampling::chi2::{Chi2Config, Chi2Report, ThetaBins, WeightCheck};
use droplet::sampling::guided::PeakLobe;
use droplet::sampling::phase_sampler::PhaseSampler;
use droplet::sampling::sphere::Frame;
use droplet::sampling::{DirectionSample, DirectionSampler};
use droplet::volume::light::SUN_ANGULAR_RADIUS_DEG;
use droplet::volume::path::{SUN_GUIDE_CONE_RAD, SunGuide};
use droplet::volume::{Homogeneous, Medium, Optics, Phase, Sun};
use glam::DVec3;

const CASES: usize = 4;
const SAMPLES: usize = 400_000;
const PHI_BINS: usize = 8;
/// |Σ cell probabilities − 1| allowed: 10× the cubature's relative target (the harness's own
/// `mass_tol` is 10⁻⁴); a lobe or disc left unnormalised is off by far more.
const MASS_TOL: f64 = 1e-5;

/// A monodisperse Mie table of water drops at 550 nm (no sun disc), built once per radius.
fn mie_sampler(radius_um: f64) -> Arc<PhaseSampler> {
    static S: OnceLock<[Arc<PhaseSampler>; 2]> = OnceLock::new();
    let build = |r: f64| {
        let t =
            droplet::table::mie_water_table(r, &[550.0], 1e-3, droplet::table::SunProfile::Point)
                .unwrap();
        Arc::new(PhaseSampler::new(&t.columns[0]).unwrap())
    };
    let s = S.get_or_init(|| [build(LOBE_RADIUS_UM), build(MIXTURE_RADIUS_UM)]);
    s[usize::from(radius_um != LOBE_RADIUS_UM)].clone()
}

/// The lobe's drops: a diffraction peak ~0.2° wide, well inside the 1° cone.
const LOBE_RADIUS_UM: f64 = 100.0;
/// The mixture's drops: a peak ~1.6° wide, cut by the cone (the guide's cone edge then sits
/// on the peak's flank). The 100 µm function oscillates on a 25 706-point grid and makes the
/// cubature of the whole-sphere mixture ~10 s; 10 µm's 2980 points cost a fraction of that.
const MIXTURE_RADIUS_UM: f64 = 10.0;

/// The direction toward the sun (the guide's axis).
fn toward_sun() -> DVec3 {
    DVec3::new(0.3, -0.5, 0.8).normalize()
}

/// A sun of the real disc seen in the direction `toward`.
fn sun_toward(toward: DVec3) -> Sun {
    Sun::new(-toward, SUN_ANGULAR_RADIUS_DEG.to_radians(), 1.0).unwrap()
}

/// The default θ cells (1 at 10⁻⁵ rad, 10 per decade to 0.1 rad, 60 uniform to π) with the
/// disc's radius and the cone's half-angle added as edges, and any default edge within 10 %
/// of one of them dropped (no sliver cells).
fn edges_with_jumps() -> ThetaBins {
    let jumps = [SUN_ANGULAR_RADIUS_DEG.to_radians(), SUN_GUIDE_CONE_RAD];
    let mut e = vec![0.0, 1e-5];
    for k in 1..40 {
        let t = 1e-5 * 10f64.powf(f64::from(k) / 10.0);
        if jumps.iter().all(|j| (t / j - 1.0).abs() > 0.1) {
            e.push(t);
        }
    }
    e.extend(jumps);
    for k in 1..=60 {
        e.push(0.1 + (PI - 0.1) * f64::from(k) / 60.0);
    }
    e.sort_by(f64::total_cmp);
    ThetaBins::Edges(e)
}

fn run<S: DirectionSampler>(
    name: &str,
    s: &S,
    wi: DVec3,
    seed: u64,
    theta_bins: ThetaBins,
    check: WeightCheck,
    max_regions: usize,
) -> Chi2Report {
    let cfg = Chi2Config {
        samples: SAMPLES,
        seed,
        theta_bins,
        phi_bins: PHI_BINS,
        sidak_tests: CASES,
        weight_check: check,
        max_regions,
        // Cell probabilities to 10⁻⁴ relative or 10⁻⁹ absolute (tighter costs minutes on the
        // Mie tables): at N = 4·10⁵ an error of at most max(10⁻⁴ E, 4·10⁻⁴) in a cell's
        // expected count E (≤ 1.2·10⁵ here), below 4 % of its √E, and it adds at most
        // Σ (10⁻⁴)² E = 0.004 to χ².
        quad_rel_tol: 1e-4,
        quad_abs_tol: 1e-9,
        ..Chi2Config::new(wi)
    };
    let r = cfg.run(s).unwrap();
    println!(
        "{name}: {} θ × {} φ cells, χ² = {:.1} / {} dof, p = {:.3}, Σ mass − 1 = {:.1e}, \
         quadrature error {:.1e}, {} unconverged",
        r.theta_bins,
        r.phi_bins,
        r.statistic,
        r.dof,
        r.p_value,
        r.expected_total - 1.0,
        r.quadrature_error,
        r.unconverged_cells
    );
    r
}

/// The lobe as a direction sampler that ignores wi (its axis is fixed): an exact sampler of
/// its own density.
struct Lobe<'a>(PeakLobe<'a>);

impl DirectionSampler for Lobe<'_> {
    fn sample(&self, _wi: DVec3, u: [f64; 2]) -> Option<DirectionSample> {
        let wo = self.0.sample(u)?;
        let pdf = self.0.pdf(wo);
        Some(DirectionSample {
            wo,
            pdf,
            value: pdf,
            weight: 1.0,
        })
    }
    fn pdf(&self, _wi: DVec3, wo: DVec3) -> f64 {
        self.0.pdf(wo)
    }
    fn eval(&self, _wi: DVec3, wo: DVec3) -> f64 {
        self.0.pdf(wo)
    }
}

/// The path tracer's sun-guided mixture for the hero lane: with probability ε the guide,
/// else the phase function; density (1 − ε) q_phase + ε q_guide, value the phase function.
/// The choice uses u₁ (rescaled), so each branch still gets two uniforms.
struct Mixture<'a> {
    phase: &'a Phase,
    guide: &'a SunGuide<'a, 1>,
    eps: f64,
}

impl DirectionSampler for Mixture<'_> {
    fn sample(&self, wi: DVec3, u: [f64; 2]) -> Option<DirectionSample> {
        let wo = if u[0] < self.eps {
            self.guide.sample([u[0] / self.eps, u[1]])?
        } else {
            let v = (u[0] - self.eps) / (1.0 - self.eps);
            self.phase.sample(wi, [v, u[1]])?.wo
        };
        let pdf = self.pdf(wi, wo);
        let value = self.phase.eval(wi, wo);
        Some(DirectionSample {
            wo,
            pdf,
            value,
            weight: value / pdf,
        })
    }
    fn pdf(&self, wi: DVec3, wo: DVec3) -> f64 {
        (1.0 - self.eps) * self.phase.pdf(wi, wo) + self.eps * self.guide.pdf(0, wo)
    }
    fn eval(&self, wi: DVec3, wo: DVec3) -> f64 {
        self.phase.eval(wi, wo)
    }
}

#[test]
fn peak_lobe_passes_chi_square_over_theta_and_phi() {
    let axis = toward_sun();
    let table = mie_sampler(LOBE_RADIUS_UM);
    let lobe = PeakLobe::cone(axis, &table, SUN_GUIDE_CONE_RAD).unwrap();
    let r = run(
        "peak lobe, 100 µm",
        &Lobe(lobe),
        axis,
        51,
        edges_with_jumps(),
        WeightCheck::Equals(1.0),
        200,
    );
    assert!(r.pass, "{r:?}");
    assert!(
        (r.expected_total - 1.0).abs() < MASS_TOL,
        "{}",
        r.expected_total
    );
    // Nothing outside the cone: every sample within θ_c of the axis (a cell of zero
    // probability holding a sample fails the test above; this names it).
    let frame = Frame::from_unit(axis);
    for i in 0..64 {
        for k in 0..16 {
            let u = [(f64::from(i) + 0.5) / 64.0, (f64::from(k) + 0.5) / 16.0];
            let wo = lobe.sample(u).unwrap();
            let (theta, phi) = frame.angles(wo);
            assert!(theta <= SUN_GUIDE_CONE_RAD * (1.0 + 1e-12), "θ = {theta}");
            // The azimuth is 2π u₂ in the axis's frame, for both halves of the lobe.
            let dphi = (phi - 2.0 * PI * u[1]).abs();
            assert!(dphi.min(2.0 * PI - dphi) < 1e-9, "u {u:?}: φ = {phi}");
        }
    }
    // Every φ cell holds its eighth (an azimuth over half the circle empties half).
    for phi in 0..PHI_BINS {
        let n: u64 = r.observed.iter().skip(phi).step_by(PHI_BINS).sum();
        let want = (SAMPLES / PHI_BINS) as f64;
        // Binomial σ = √(N p (1 − p)) ≈ 187: 5σ.
        assert!((n as f64 - want).abs() < 5.0 * 187.0, "φ cell {phi}: {n}");
    }
}

/// The chi-square of the ε = 0.3 mixture for the 10 µm table at `wi`, the sun seen along
/// `toward`.
fn mixture_case(
    name: &str,
    wi: DVec3,
    toward: DVec3,
    seed: u64,
    theta_bins: ThetaBins,
    max_regions: usize,
) -> Chi2Report {
    let density = Homogeneous::slab(0.0, 1.0, 1.0).unwrap();
    let optics = Optics::new(1.0, 0.9, Phase::Table(mie_sampler(MIXTURE_RADIUS_UM))).unwrap();
    let medium = Medium::new(&density, [&optics]);
    let sun = sun_toward(toward);
    let guide = SunGuide::new(&sun, &medium);
    let mix = Mixture {
        phase: &optics.phase,
        guide: &guide,
        eps: 0.3,
    };
    let r = run(
        name,
        &mix,
        wi,
        seed,
        theta_bins,
        WeightCheck::SupportOnly,
        max_regions,
    );
    assert!(r.pass, "{name}: {r:?}");
    assert!(
        (r.expected_total - 1.0).abs() < MASS_TOL,
        "{name}: {}",
        r.expected_total
    );
    r
}

#[test]
fn sun_guided_mixture_passes_chi_square_over_theta_and_phi() {
    // wi along the sun: the phase function's peak, the lobe and the disc overlap, and their
    // edges are cell edges.
    let wi = toward_sun();
    mixture_case(
        "mixture, wi toward the sun",
        wi,
        wi,
        52,
        edges_with_jumps(),
        200,
    );
    // The sun 0.6832 rad from wi (the centre of the default θ cell 51, the 12th uniform one)
    // at azimuth 22.5° (the centre of the first of 8 φ cells) in wi's frame: the guided part,
    // 1° wide, lies inside that one cell (whose jumps need more regions).
    let (theta_s, phi_s) = (0.1 + (PI - 0.1) * 11.5 / 60.0, PI / 8.0);
    let axis = Frame::from_unit(wi).direction(theta_s.sin(), theta_s.cos(), phi_s);
    let r = mixture_case(
        "mixture, wi 39° from the sun",
        wi,
        axis,
        53,
        ThetaBins::default(),
        2000,
    );
    // The sun's cell holds the guided ε = 0.3 plus the phase function's small share there
    // (binomial σ of the fraction 7·10⁻⁴; ± 0.01 names a misplaced or misweighted guide).
    let share = r.observed[51 * PHI_BINS] as f64 / SAMPLES as f64;
    assert!((share - 0.3).abs() < 0.01, "sun's cell: {share}");
}

/// A delta sun has no disc: the guide is the lobe alone, draw for draw and in density, and
/// zero outside the cone.
#[test]
fn collimated_sun_guide_is_the_lobe() {
    let sun = Sun::collimated(-toward_sun(), 1.0).unwrap();
    let density = Homogeneous::slab(0.0, 1.0, 1.0).unwrap();
    let optics = Optics::new(1.0, 0.9, Phase::Table(mie_sampler(MIXTURE_RADIUS_UM))).unwrap();
    let medium = Medium::new(&density, [&optics]);
    let guide = SunGuide::new(&sun, &medium);
    let table = mie_sampler(MIXTURE_RADIUS_UM);
    let lobe = PeakLobe::cone(toward_sun(), &table, SUN_GUIDE_CONE_RAD).unwrap();
    let f = Frame::from_unit(toward_sun());
    for i in 0..40 {
        for k in 0..8 {
            let u = [(f64::from(i) + 0.5) / 40.0, (f64::from(k) + 0.5) / 8.0];
            let a = guide.sample(u).unwrap();
            let b = lobe.sample(u).unwrap();
            assert!((a - b).length() < 1e-15);
            // The guide's axis is the sun's (normalised through its frame), 1 ulp away.
            assert!((guide.pdf(0, a) / lobe.pdf(a) - 1.0).abs() < 1e-12);
            let off = f.direction(0.1f64.sin(), 0.1f64.cos(), 0.3 * f64::from(k));
            assert_eq!(guide.pdf(0, off), 0.0, "outside the cone");
        }
    }
}

/// A phase function with nothing within θ_c of forward (zero on [0, 3°], a smooth floor
/// beyond) has no peak to guide toward: `PeakLobe::cone` is `None` (a lobe of zero mass
/// would divide by it), and the sun guide falls back to the whole phase function around the
/// sun, finite everywhere.
#[test]
fn cone_without_mass_is_none() {
    let theta: Vec<f64> = (0..=200).map(|i| f64::from(i) / 200.0 * PI).collect();
    let phase: Vec<f64> = theta
        .iter()
        .map(|&t| if t <= 3f64.to_radians() { 0.0 } else { 0.1 })
        .collect();
    let column = droplet::table::TableColumn::phase_only(550.0, theta, phase, 1.0);
    let s = Arc::new(PhaseSampler::new(&column).unwrap());
    assert_eq!(s.invert_theta(SUN_GUIDE_CONE_RAD), 0.0);
    assert!(PeakLobe::cone(toward_sun(), &s, SUN_GUIDE_CONE_RAD).is_none());
    let sun = Sun::collimated(-toward_sun(), 1.0).unwrap();
    let density = Homogeneous::slab(0.0, 1.0, 1.0).unwrap();
    let optics = Optics::new(1.0, 0.9, Phase::Table(s.clone())).unwrap();
    let medium = Medium::new(&density, [&optics]);
    let guide = SunGuide::new(&sun, &medium);
    let wo = guide.sample([0.7, 0.2]).unwrap();
    let p = guide.pdf(0, wo);
    assert!(p.is_finite() && p > 0.0, "{p}");
    assert!((p - optics.phase.pdf(toward_sun(), wo)).abs() <= 1e-12 * p);
}
