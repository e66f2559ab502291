//! The volume integrators against `validation/references/transport.json` and against
//! identities that hold exactly.
//!
//! * Closed forms to the file's printed digits (no Monte Carlo): the single-scattering check
//!   value, Chandrasekhar's H(1) by both of droplet's methods, R(μ₀ = 1) and the spherical
//!   albedo of the semi-infinite isotropic medium.
//! * Single scattering in a slab (free-flight and the paper's ray marching), reflected and
//!   transmitted, isotropic and Henyey–Greenstein, against the closed form.
//! * van de Hulst (1980) Table 12: all 11 values, L = R μ₀ E⊥/π (T μ₀ E⊥/π).
//! * The semi-infinite isotropic medium (Chandrasekhar 1950) at ω = 0.9, 0.99, 0.999:
//!   R(μ₀ = 1) and the radiance at μ = 0.5, ω μ₀ H(μ)H(μ₀)/(4π(μ + μ₀)), under the sun; the
//!   spherical albedo and the radiance (1 − H(μ)√(1 − ω))/π under the paper's diffuse
//!   planar light.
//! * The white furnace (isotropic, HG g = 0.9): a conservative slab in a uniform
//!   environment of radiance 1 returns 1.
//! * Energy: R + T + A = 1, exactly per photon without Russian roulette, within 3σ with it.
//! * The path tracer cut at one event is single scattering.
//! * The paper's estimator options, on the scene of `volume::study` (semi-infinite,
//!   ω = 0.99, diffuse planar light, μ = 0.5): the unbiased ones agree, the biased ones are
//!   *measured* rows that pass when the bias is there.
//!
//! Tolerances: a closed form against a printed value, half a unit in its last printed digit
//! (read from the JSON text, so `0.28616` carries five decimals) plus 10⁻¹⁵; a Monte Carlo
//! estimate, 3 standard errors of its stated sample count (fixed seeds) plus the
//! reference's own error (its printed rounding, or 2·10⁻⁸ relative for the H-function,
//! whose two independent evaluations agree to 10⁻⁸).

use std::collections::HashMap;
use std::f64::consts::PI;

use glam::DVec3;
use rand::Rng;
use serde_json::Value;

use super::{Check, Context, Progress, Section, array, malformed, num, numbers, read_json, text};
use crate::error::Result;
use crate::sampling::DirectionSampler;
use crate::volume::estimate::estimate;
use crate::volume::reference::{
    HFunction, SemiInfinite, h_function_integral, single_reflected_radiance,
    single_transmitted_radiance,
};
use crate::volume::slab::{Illumination, Integrator, SlabResult, SlabSpec};
use crate::volume::{
    Environment, Homogeneous, Lights, Optics, PathTracer, Phase, Ray, Scene, SingleScatter,
};

mod papers;

use papers::papers_options;

/// The reference file, relative to the crate root.
pub const FILE: &str = "validation/references/transport.json";

const ISOTROPIC: f64 = 1.0 / (4.0 * PI);

/// Relative accuracy credited to droplet's H-function (its two methods agree to 1e-8 in H,
/// and L carries two factors of H).
const H_REL: f64 = 2e-8;

/// Decimal places of every number literal in a JSON text, keyed by the value's bits (the
/// fewest where one value is printed several ways).
pub fn literal_decimals(text: &str) -> HashMap<u64, u32> {
    let mut out: HashMap<u64, u32> = HashMap::new();
    let bytes = text.as_bytes();
    let (mut i, mut in_string) = (0, false);
    while i < bytes.len() {
        let c = bytes[i];
        if in_string {
            match c {
                b'\\' => i += 1,
                b'"' => in_string = false,
                _ => {}
            }
            i += 1;
            continue;
        }
        if c == b'"' {
            in_string = true;
            i += 1;
            continue;
        }
        if c == b'-' || c.is_ascii_digit() {
            let start = i;
            while i < bytes.len()
                && matches!(bytes[i], b'-' | b'+' | b'.' | b'e' | b'E' | b'0'..=b'9')
            {
                i += 1;
            }
            let literal = &text[start..i];
            let Ok(value) = literal.parse::<f64>() else {
                continue;
            };
            let (mantissa, exponent) = match literal.split_once(['e', 'E']) {
                Some((m, e)) => (m, e.parse::<i32>().unwrap_or(0)),
                None => (literal, 0),
            };
            let places = mantissa.split_once('.').map_or(0, |(_, d)| d.len()) as i32 - exponent;
            let places = places.max(0) as u32;
            out.entry(value.to_bits())
                .and_modify(|p| *p = (*p).min(places))
                .or_insert(places);
        } else {
            i += 1;
        }
    }
    out
}

/// The reference file, with the printed digits of its numbers.
struct Reference {
    json: Value,
    decimals: HashMap<u64, u32>,
}

impl Reference {
    /// Half a unit in the last printed digit of `printed`, as it appears in the file.
    fn half_unit(&self, printed: f64) -> Result<f64> {
        let places = self
            .decimals
            .get(&printed.to_bits())
            .ok_or_else(|| malformed(format!("{FILE}: {printed} is not printed in the file")))?;
        Ok(0.5 * 10f64.powi(-(*places as i32)))
    }

    fn source(&self, section: &str) -> String {
        let s = self.json[section]["source"].as_str().unwrap_or("");
        format!("{FILE} \"{section}\": {s}")
    }
}

/// A closed form against a printed value, to its printed digits.
fn printed(r: &Reference, name: String, got: f64, printed: f64, source: String) -> Result<Check> {
    let half = r.half_unit(printed)?;
    Ok(
        Check::within(Section::Transport, name, printed, got, half + 1e-15)
            .source(source)
            .note(format!(
                "closed form (no Monte Carlo) to the printed digits: half a unit {half:.0e} + 1e-15"
            )),
    )
}

/// A Monte Carlo estimate against an exact reference: 3σ + `extra` (`why_extra` says what
/// it is).
fn mc(
    name: impl Into<String>,
    reference: f64,
    (value, se): (f64, f64),
    samples: u64,
    extra: f64,
    why_extra: &str,
) -> Check {
    Check::within(Section::Transport, name, reference, value, 3.0 * se + extra).note(format!(
        "3σ (σ = {se:.2e} from {samples} samples, fixed seed) + {why_extra}"
    ))
}

fn slab(
    albedo: f64,
    tau: f64,
    phase: Phase,
    (mu0, mu, phi): (f64, f64, f64),
    integrator: Integrator,
    samples: u64,
    seed: u64,
) -> SlabSpec {
    SlabSpec {
        azimuth_rad: phi,
        integrator,
        samples,
        seed,
        albedo,
        optical_depth: tau,
        phase,
        mu0,
        view_mu: mu,
        ..SlabSpec::default()
    }
}

fn up(r: &SlabResult) -> (f64, f64) {
    (r.radiance_up, r.stderr.radiance_up)
}

fn down(r: &SlabResult) -> (f64, f64) {
    (r.radiance_down, r.stderr.radiance_down)
}

/// The once-scattered radiances (up, down) of a slab experiment by droplet's closed forms,
/// with p(Θ) the phase function's own value at the geometry's scattering angle.
fn single_closed_form(s: &SlabSpec) -> Result<(f64, f64)> {
    let sun = s.sun_direction();
    let p_up = s.phase.eval(sun, s.outgoing(true));
    let p_down = s.phase.eval(sun, s.outgoing(false));
    let (w, tau, mu0, mu) = (s.albedo, s.optical_depth, s.mu0, s.view_mu);
    Ok((
        single_reflected_radiance(w, tau, mu0, mu, p_up)?,
        single_transmitted_radiance(w, tau, mu0, mu, p_down)?,
    ))
}

/// Runs the section: reads [`FILE`] under the root.
pub fn run(ctx: &Context, progress: Progress<'_>) -> Result<Vec<Check>> {
    let (text_json, json) = read_json(&ctx.path(FILE))?;
    let r = Reference {
        decimals: literal_decimals(&text_json),
        json,
    };
    let mut out = Vec::new();
    progress(Section::Transport, "closed forms against printed values");
    closed_forms(&r, &mut out)?;
    progress(Section::Transport, "single scattering in a slab");
    single_scattering(ctx, &r, &mut out)?;
    progress(Section::Transport, "van de Hulst Table 12");
    van_de_hulst(ctx, &r, &mut out)?;
    progress(Section::Transport, "semi-infinite medium");
    semi_infinite(ctx, &r, &mut out)?;
    progress(Section::Transport, "white furnace");
    white_furnace(ctx, &r, &mut out)?;
    progress(Section::Transport, "energy conservation");
    energy(ctx, &mut out)?;
    progress(Section::Transport, "path tracer cut at one event");
    cut_at_one(ctx, &mut out)?;
    progress(Section::Transport, "the paper's estimator options");
    papers_options(ctx, &r, &mut out)?;
    Ok(out)
}

fn closed_forms(r: &Reference, out: &mut Vec<Check>) -> Result<()> {
    let c = &r.json["single_scattering_slab"]["check"];
    if text(c, "phase")? != "isotropic" {
        return Err(malformed(format!(
            "{FILE}: single_scattering_slab.check is not isotropic"
        )));
    }
    let (omega, tau, mu0, mu) = (
        num(c, "omega")?,
        num(c, "tau")?,
        num(c, "mu0")?,
        num(c, "mu")?,
    );
    out.push(printed(
        r,
        format!(
            "single-scattering check value, reflected L/E⊥ (ω {omega}, τ {tau}, μ₀ {mu0}, μ {mu})"
        ),
        single_reflected_radiance(omega, tau, mu0, mu, ISOTROPIC)?,
        num(c, "reflected_radiance")?,
        r.source("single_scattering_slab"),
    )?);
    let source = r.source("semi_infinite_isotropic");
    for case in array(&r.json["semi_infinite_isotropic"], "cases")? {
        let omega = num(case, "omega")?;
        let medium = SemiInfinite::new(omega)?;
        if let Some(h1) = case.get("H_at_1").and_then(Value::as_f64) {
            out.push(printed(
                r,
                format!("H(1), ω = {omega}, H-equation"),
                HFunction::new(omega)?.eval(1.0)?,
                h1,
                source.clone(),
            )?);
            out.push(printed(
                r,
                format!("H(1), ω = {omega}, explicit integral"),
                h_function_integral(omega, 1.0)?,
                h1,
                source.clone(),
            )?);
        }
        if let Some(rn) = case.get("R_normal_incidence").and_then(Value::as_f64) {
            out.push(printed(
                r,
                format!("R(μ₀ = 1) = 1 − H(1)√(1 − ω), ω = {omega}"),
                medium.reflectance(1.0)?,
                rn,
                source.clone(),
            )?);
        }
        if let Some(a) = case.get("spherical_albedo").and_then(Value::as_f64) {
            out.push(printed(
                r,
                format!("spherical albedo 1 − 2√(1 − ω) ∫H μ dμ, ω = {omega}"),
                medium.spherical_albedo(),
                a,
                source.clone(),
            )?);
        }
    }
    Ok(())
}

fn single_scattering(ctx: &Context, r: &Reference, out: &mut Vec<Check>) -> Result<()> {
    let c = &r.json["single_scattering_slab"]["check"];
    let (omega, tau, mu0, mu) = (
        num(c, "omega")?,
        num(c, "tau")?,
        num(c, "mu0")?,
        num(c, "mu")?,
    );
    let hg = Phase::hg(0.7)?;
    // (ω, τ, phase, (μ₀, μ, φ), integrator): the check value's slab, then HG cases with the
    // sun behind and in front, and the transmitted limit μ = μ₀.
    let free = SingleScatter::FreeFlight;
    let march = SingleScatter::Marching {
        step: 0.01,
        jitter: true,
    };
    let cases = [
        (omega, tau, Phase::Isotropic, (mu0, mu, 0.0), free),
        (omega, tau, Phase::Isotropic, (mu0, mu, 0.0), march),
        (0.9, 1.0, hg.clone(), (0.8, 0.4, PI), free),
        (0.9, 1.0, hg.clone(), (0.8, 0.4, 0.0), march),
        (0.95, 0.5, hg, (0.5, 0.5, 1.0), free),
    ];
    let source = r.source("single_scattering_slab");
    for (k, (w, t, phase, geometry, integrator)) in cases.into_iter().enumerate() {
        // Marching (hundreds of steps per ray, each with its own march to the sun) has a
        // hundred times less variance than free flight and costs a hundred times more.
        let n = ctx.samples(match integrator {
            SingleScatter::FreeFlight => 100_000,
            SingleScatter::Marching { .. } => 10_000,
        });
        let s = slab(
            w,
            t,
            phase,
            geometry,
            Integrator::Single(integrator),
            n,
            100 + k as u64,
        );
        let res = s.run(&|_| {})?;
        let (cf_up, cf_down) = single_closed_form(&s)?;
        let how = match integrator {
            SingleScatter::FreeFlight => "free flight".to_string(),
            SingleScatter::Marching { step, .. } => format!("paper's marching, step {step}"),
        };
        let what = format!(
            "single scattering ({how}), ω {w}, τ {t}, {}, μ₀ {}, μ {}, φ {:.3}",
            s.phase.name(),
            s.mu0,
            s.view_mu,
            s.azimuth_rad
        );
        for (side, cf, est) in [
            ("reflected", cf_up, up(&res)),
            ("transmitted", cf_down, down(&res)),
        ] {
            out.push(
                mc(
                    format!("{what}: {side}"),
                    cf,
                    est,
                    n,
                    1e-12 * cf,
                    "1e-12 relative (closed form's rounding)",
                )
                .source(source.clone()),
            );
        }
    }
    Ok(())
}

fn van_de_hulst(ctx: &Context, r: &Reference, out: &mut Vec<Check>) -> Result<()> {
    let v = &r.json["van_de_hulst_1980_table_12"];
    let (w, tau, mu) = (num(v, "omega")?, num(v, "tau")?, num(v, "mu")?);
    let n = ctx.samples(200_000);
    let source = r.source("van_de_hulst_1980_table_12");
    let mut seed = 200;
    for (side, key) in [("top", "R"), ("bottom", "T")] {
        let mu0s = numbers(&v[side], "mu0")?;
        let vals = numbers(&v[side], key)?;
        if mu0s.len() != vals.len() {
            return Err(malformed(format!("{FILE}: van de Hulst {side}: lengths")));
        }
        for (&m0, &val) in mu0s.iter().zip(&vals) {
            seed += 1;
            let s = slab(
                w,
                tau,
                Phase::Isotropic,
                (m0, mu, 0.0),
                Integrator::Path(PathTracer::default()),
                n,
                seed,
            );
            let res = s.run(&|_| {})?;
            let est = if side == "top" { up(&res) } else { down(&res) };
            let half = r.half_unit(val)?;
            out.push(
                mc(
                    format!(
                        "van de Hulst Table 12 {side}: {key} = {val} at μ₀ = {m0} (L = {key} μ₀/π)"
                    ),
                    val * m0 / PI,
                    est,
                    n,
                    half * m0 / PI,
                    &format!("{half:.0e} μ₀/π (the table's printed rounding)"),
                )
                .source(source.clone()),
            );
        }
    }
    Ok(())
}

fn semi_infinite(ctx: &Context, r: &Reference, out: &mut Vec<Check>) -> Result<()> {
    let source = r.source("semi_infinite_isotropic");
    let view_mu = 0.5;
    for (k, case) in array(&r.json["semi_infinite_isotropic"], "cases")?
        .iter()
        .enumerate()
    {
        let w = num(case, "omega")?;
        if w == 1.0 {
            // R = 1 exactly (checked above); a conservative half-space has paths of no mean
            // length, so there is nothing finite to simulate.
            continue;
        }
        let medium = SemiInfinite::new(w)?;
        let n = ctx.samples(if w > 0.995 { 60_000 } else { 100_000 });
        let mut s = slab(
            w,
            f64::INFINITY,
            Phase::Isotropic,
            (1.0, view_mu, 0.0),
            Integrator::Path(PathTracer::default()),
            n,
            300 + k as u64,
        );
        // A check against the reference's printed value at `key`, if it gives one.
        let printed = |key: &str, what: &str, result: &SlabResult| -> Result<Option<Check>> {
            let Some(v) = case.get(key).and_then(Value::as_f64) else {
                return Ok(None);
            };
            let half = r.half_unit(v)?;
            let got = (result.reflectance, result.stderr.reflectance);
            let tolerance = format!("{half:.0e} (printed rounding)");
            let what = format!("semi-infinite {what}, ω = {w}");
            Ok(Some(
                mc(what, v, got, n, half, &tolerance).source(source.clone()),
            ))
        };
        // A check against the closed form in Chandrasekhar's H.
        let closed = |what: String, l: f64, result: &SlabResult| {
            let tolerance = "2e-8 relative (H-function)";
            mc(what, l, up(result), n, H_REL * l, tolerance).source(source.clone())
        };
        let sun = s.run(&|_| {})?;
        out.extend(printed("R_normal_incidence", "R(μ₀ = 1)", &sun)?);
        let l = medium.radiance(1.0, view_mu)?;
        out.push(closed(
            format!(
                "semi-infinite L(μ = {view_mu}; μ₀ = 1) = ω μ₀ H(μ)H(μ₀)/(4π(μ + μ₀)), ω = {w}"
            ),
            l,
            &sun,
        ));
        s.illumination = Illumination::Diffuse;
        s.seed += 50;
        let diffuse = s.run(&|_| {})?;
        let albedo = "spherical albedo (diffuse light)";
        out.extend(printed("spherical_albedo", albedo, &diffuse)?);
        let ld = medium.diffuse_radiance(view_mu)? / PI;
        out.push(closed(
            format!(
                "semi-infinite L(μ = {view_mu}) under diffuse light 1/π = (1 − H(μ)√(1 − ω))/π, ω = {w}"
            ),
            ld,
            &diffuse,
        ));
    }
    Ok(())
}

fn white_furnace(ctx: &Context, r: &Reference, out: &mut Vec<Check>) -> Result<()> {
    let expected = num(&r.json["white_furnace"], "expected_radiance_ratio")?;
    let source = r.source("white_furnace");
    let slab = Homogeneous::slab(0.0, 5.0, 1.0)?;
    let lights = Lights {
        environment: Some(Environment { radiance: 1.0 }),
        ..Lights::default()
    };
    let n = ctx.samples(20_000);
    let aim = DVec3::new(0.0, 0.0, 2.5);
    for (k, phase) in [Phase::Isotropic, Phase::hg(0.9)?].into_iter().enumerate() {
        let optics = Optics::new(1.0, 1.0, phase.clone())?;
        let scene = Scene::new(&slab, [&optics], lights);
        let tracer = PathTracer::default();
        let e = estimate::<1, _>(n, 400 + k as u64, &|_| {}, |rng| {
            // Camera rays into the middle of the slab from a spread of directions.
            let dir =
                DVec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, -1.0).normalize();
            match Ray::new(aim - 10.0 * dir, dir) {
                Ok(ray) => tracer.radiance(&scene, ray, rng),
                Err(_) => [f64::NAN],
            }
        });
        out.push(
            mc(
                format!("white furnace, ω = 1, τ = 5, {}: L/L_env = 1", phase.name()),
                expected,
                (e.mean[0], e.stderr[0]),
                n,
                1e-9,
                "1e-9 (each path returns its weight f/q = 1 to rounding)",
            )
            .source(source.clone()),
        );
    }
    Ok(())
}

fn energy(ctx: &Context, out: &mut Vec<Check>) -> Result<()> {
    let n = ctx.samples(40_000);
    for (k, (w, tau, phase)) in [(0.8, 2.0, Phase::Isotropic), (0.99, 1.0, Phase::hg(0.9)?)]
        .into_iter()
        .enumerate()
    {
        let name = phase.name();
        let mut s = slab(
            w,
            tau,
            phase,
            (0.6, 0.5, 0.0),
            Integrator::Path(PathTracer {
                russian_roulette: false,
                ..PathTracer::default()
            }),
            n,
            500 + k as u64,
        );
        let res = s.run(&|_| {})?;
        let sum = res.reflectance + res.transmittance + res.absorbed + res.lost;
        out.push(
            Check::within(
                Section::Transport,
                format!("energy without roulette: R + T + A + lost = 1, ω {w}, τ {tau}, {name}"),
                1.0,
                sum,
                1e-9,
            )
            .source("identity: every photon's tallies sum to its unit power")
            .note("1e-9: exact per photon, so only rounding of the mean"),
        );
        s.integrator = Integrator::Path(PathTracer::default());
        let res = s.run(&|_| {})?;
        let sum = res.reflectance + res.transmittance + res.absorbed;
        // The standard error of a sum is at most the sum of the standard errors.
        let se = res.stderr.reflectance + res.stderr.transmittance + res.stderr.absorbed;
        out.push(
            mc(
                format!("energy with Russian roulette: R + T + A = 1, ω {w}, τ {tau}, {name}"),
                1.0,
                (sum, se),
                n,
                0.0,
                "0 (σ bounded by the sum of the three standard errors)",
            )
            .source("identity: roulette is unbiased, so E[R + T + A] = 1"),
        );
    }
    Ok(())
}

fn cut_at_one(ctx: &Context, out: &mut Vec<Check>) -> Result<()> {
    let n = ctx.samples(100_000);
    for (k, phase) in [Phase::Isotropic, Phase::hg(0.8)?].into_iter().enumerate() {
        let s = slab(
            0.9,
            1.5,
            phase,
            (0.7, 0.6, 2.5),
            Integrator::Path(PathTracer {
                max_events: Some(1),
                ..PathTracer::default()
            }),
            n,
            600 + k as u64,
        );
        let res = s.run(&|_| {})?;
        let (cf_up, cf_down) = single_closed_form(&s)?;
        for (side, cf, est) in [
            ("reflected", cf_up, up(&res)),
            ("transmitted", cf_down, down(&res)),
        ] {
            out.push(
                mc(
                    format!(
                        "path tracer cut at K = 1 = single scattering, ω 0.9, τ 1.5, {}, μ₀ 0.7, μ 0.6, φ 2.5: {side}",
                        s.phase.name()
                    ),
                    cf,
                    est,
                    n,
                    1e-12 * cf,
                    "1e-12 relative (closed form's rounding)",
                )
                .source("single-scattering closed form (transport.json single_scattering_slab), the same quantity the single-scatter integrator estimates"),
            );
        }
    }
    Ok(())
}
