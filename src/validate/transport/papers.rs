//! The paper's estimator options on the scene of `volume::study` (semi-infinite, ω = 0.99,
//! diffuse planar light, μ = 0.5): the unbiased options agree with the exact radiance, the
//! biased ones are *measured* rows that pass when their bias is there (see [`super`]).

use std::f64::consts::PI;

use glam::DVec3;

use super::{FILE, ISOTROPIC, Reference, mc, slab, up};
use crate::error::Result;
use crate::validate::{Check, Context, Section, malformed, num, numbers};
use crate::volume::estimate::estimate;
use crate::volume::reference::SemiInfinite;
use crate::volume::slab::{Illumination, Integrator, SlabResult};
use crate::volume::{Homogeneous, Lights, Optics, PathTracer, Phase, Ray, Scene, Sun, Weighting};

pub(super) fn papers_options(ctx: &Context, r: &Reference, out: &mut Vec<Check>) -> Result<()> {
    use crate::volume::study::{OMEGA, VIEW_MU};
    let exact = SemiInfinite::new(OMEGA)?.diffuse_radiance(VIEW_MU)? / PI;
    let source = format!(
        "the scene of volume::study: semi-infinite, isotropic, ω = {OMEGA}, the paper's planar \
         light (radiance 1/π), μ = {VIEW_MU}; exact (1 − H(μ)√(1 − ω))/π from {}",
        r.source("semi_infinite_isotropic")
    );
    let n = ctx.samples(60_000);
    let run = |tracer: PathTracer, seed: u64| -> Result<SlabResult> {
        let mut s = slab(
            OMEGA,
            f64::INFINITY,
            Phase::Isotropic,
            (1.0, VIEW_MU, 0.0),
            Integrator::Path(tracer),
            n,
            seed,
        );
        s.illumination = Illumination::Diffuse;
        s.run(&|_| {})
    };
    // Only paths reaching the light (with roulette) is unbiased where the light can be hit.
    // Under the planar light the default tracer has no light to connect to either, so the
    // two would be the same estimator; a sun with a 5° disc tells them apart.
    let slab_1 = Homogeneous::slab(0.0, 1.0, 1.0)?;
    let optics = Optics::new(1.0, 0.95, Phase::hg(0.5)?)?;
    let lights = Lights {
        sun: Some(Sun::new(
            DVec3::new(0.3, 0.0, -1.0),
            5f64.to_radians(),
            1.0,
        )?),
        ..Lights::default()
    };
    let scene = Scene::new(&slab_1, [&optics], lights);
    let wo = DVec3::new(-0.5, 0.1, 0.8).normalize();
    let ray = Ray::new(DVec3::new(0.0, 0.0, 1.0) + wo, -wo)?;
    let (n_nee, n_hit) = (ctx.samples(100_000), ctx.samples(1_000_000));
    let nee = estimate::<1, _>(n_nee, 710, &|_| {}, |rng| {
        PathTracer::default().radiance(&scene, ray, rng)
    });
    let hit_tracer = PathTracer {
        next_event: false,
        ..PathTracer::default()
    };
    let hit = estimate::<1, _>(n_hit, 711, &|_| {}, |rng| {
        hit_tracer.radiance(&scene, ray, rng)
    });
    let se = nee.stderr[0].hypot(hit.stderr[0]);
    out.push(
        Check::within(
            Section::Transport,
            "paper's option alone: only paths reaching the light (with roulette) = next-event estimation, sun with a 5° disc",
            nee.mean[0],
            hit.mean[0],
            3.0 * se,
        )
        .source("two unbiased estimators of one radiance: slab τ = 1, ω = 0.95, HG g = 0.5, sun disc of 5° radius")
        .note(format!(
            "3 combined σ: next-event estimation ± {:.2e} ({n_nee} samples), paths reaching the \
             disc ± {:.2e} ({n_hit} samples; the disc is a 0.6 % target, hence the noise)",
            nee.stderr[0], hit.stderr[0]
        )),
    );
    // The light bias weighted by the mixture density, where its variance is finite. In the
    // scene above it is not: with b = 0.5 the weight f/q per isotropic event has
    // E[w²] = 1 + ln(5)/4 = 1.40, and ω² · 1.40 > 1 at ω = 0.99, so the second moment of a
    // path diverges with its length and a standard error is no error bar. In van de Hulst's
    // slab (ω = 0.8) ω² · 1.40 = 0.90 < 1.
    let v = &r.json["van_de_hulst_1980_table_12"];
    let (w, tau, mu) = (num(v, "omega")?, num(v, "tau")?, num(v, "mu")?);
    let (mu0s, rs) = (numbers(&v["top"], "mu0")?, numbers(&v["top"], "R")?);
    let (Some(&m0), Some(&r0)) = (mu0s.first(), rs.first()) else {
        return Err(malformed(format!("{FILE}: van de Hulst top is empty")));
    };
    let nv = ctx.samples(200_000);
    let corrected = slab(
        w,
        tau,
        Phase::Isotropic,
        (m0, mu, 0.0),
        Integrator::Path(PathTracer {
            light_bias: 0.5,
            correct_light_bias: true,
            ..PathTracer::default()
        }),
        nv,
        702,
    )
    .run(&|_| {})?;
    let half = r.half_unit(r0)?;
    out.push(
        mc(
            format!(
                "light bias b = 0.5 toward the sun, weighted by the mixture density, is unbiased: van de Hulst top, μ₀ = {m0}"
            ),
            r0 * m0 / PI,
            up(&corrected),
            nv,
            half * m0 / PI,
            &format!(
                "{half:.0e} μ₀/π (printed rounding); checked in this slab because at ω = 0.99 \
                 the mixture weights have infinite variance (ω² E[w²] = 0.98 · 1.40 > 1)"
            ),
        )
        .source(r.source("van_de_hulst_1980_table_12")),
    );
    // Biased by design: measured, each against the exact answer with a 5σ threshold.
    let departs = |name: String, result: &SlabResult| {
        let (v, se) = up(result);
        let check = Check::departs(Section::Transport, name, exact, v, 5.0 * se);
        (check.source(source.clone()), v - exact, se)
    };
    for (k, seed) in [(4u32, 703), (16, 704)] {
        let cut = run(PathTracer::paper(k, Weighting::Unbiased, 0.0)?, seed)?;
        let name = format!("paper's cut after K = {k} events (no roulette) loses energy");
        let (check, d, se) = departs(name, &cut);
        out.push(check.with_pass(d < -5.0 * se).note(format!(
            "measured bias {:+.2} % = {:.1}σ (σ = {se:.2e}, {n} samples); passes when the \
             estimate lies more than 5σ below the exact answer, as a cut must",
            100.0 * d / exact,
            d / se
        )));
    }
    let events = run(
        PathTracer {
            weighting: Weighting::PaperEvents,
            ..PathTracer::default()
        },
        705,
    )?;
    let name = "paper's weight (1/(4π))^s, s = events, on top of f/q";
    let (check, d, se) = departs(name.into(), &events);
    out.push(check.with_pass(d < -5.0 * se).note(format!(
        "measured bias {:+.1} % = {:.0}σ; passes when the estimate lies more than 5σ below \
         the exact answer (each event scales the path by 1/(4π))",
        100.0 * d / exact,
        d / se
    )));
    let uncorrected = run(
        PathTracer {
            light_bias: 0.5,
            correct_light_bias: false,
            ..PathTracer::default()
        },
        706,
    )?;
    let name = "paper's light bias b = 0.5, weighted as if drawn from the phase function";
    let (check, d, se) = departs(name.into(), &uncorrected);
    out.push(check.note(format!(
        "measured bias {:+.2} % = {:.1}σ; passes when it departs from the exact answer by \
         more than 5σ (biased by design)",
        100.0 * d / exact,
        d / se
    )));
    // The events weight at K = 1: exactly 1/(4π) of the same paths.
    let plain1 = run(PathTracer::paper(1, Weighting::Unbiased, 0.0)?, 707)?;
    let events1 = run(PathTracer::paper(1, Weighting::PaperEvents, 0.0)?, 707)?;
    out.push(
        Check::within(
            Section::Transport,
            "paper's weight at K = 1: (1/(4π))^s scales once-scattered light by exactly 1/(4π)",
            ISOTROPIC,
            events1.radiance_up / plain1.radiance_up,
            1e-9 * ISOTROPIC,
        )
        .source("definition of the paper's weight; same seed, same paths")
        .note("1e-9 relative: the same paths, so only rounding"),
    );
    Ok(())
}
