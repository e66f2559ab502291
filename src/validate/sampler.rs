//! The inverse-CDF phase sampler of a real Mie table, by the chi-square harness of
//! [`sampling::chi2`](crate::sampling::chi2), and two controls that show the harness can
//! fail.
//!
//! The table: monodisperse water drops of 100 µm (IAPWS, 20 °C) at 450, 550 and 650 nm,
//! tolerance 10⁻³, no sun's disc, so the forward peak (~0.2° wide) and the bows' ripple are
//! the sampler's to reproduce. Per wavelength, 10⁶ directions (10⁵ in quick mode) are drawn
//! for an oblique incident direction and histogrammed in θ (log-spaced cells down to 10⁻⁵
//! rad), the expected counts are the sampler's pdf integrated over each cell by adaptive
//! cubature (cells expecting < 5 pooled), and Pearson's p-value must reach α = 0.01 with
//! Šidák's correction over the three wavelengths, α' = 1 − 0.99^{1/3}. Separately
//! eval = pdf must hold everywhere the harness looks (weight f/pdf = 1), to 10⁻⁹: a sampling
//! test alone cannot see eval (Mitsuba's chi-square missed a sign error in its tabulated
//! phase function, mitsuba3 issue 134).
//!
//! The controls (measured rows): Henyey–Greenstein drawn with g = 0.91 but claiming
//! g = 0.9 must fail the chi-square test; a sampler whose eval uses −cos θ (the issue 134
//! error) must pass the chi-square test and fail eval = pdf.

use glam::DVec3;

use super::{Check, Context, Progress, Section};
use crate::error::Result;
use crate::sampling::chi2::{Chi2Config, Chi2Report, WeightCheck};
use crate::sampling::phase_sampler::PhaseSampler;
use crate::sampling::sphere::HenyeyGreenstein;
use crate::sampling::{DirectionSample, DirectionSampler};

/// The drop radius of the table, µm.
pub const RADIUS_UM: f64 = 100.0;
/// Its wavelengths, nm.
pub const WAVELENGTHS_NM: [f64; 3] = [450.0, 550.0, 650.0];
/// The family significance level.
pub const ALPHA: f64 = 0.01;
/// The eval = pdf bound.
pub const EVAL_PDF_TOL: f64 = 1e-9;

/// Henyey–Greenstein drawn with one g and claiming another: a wrong sampler.
struct MisSampled {
    draw: HenyeyGreenstein,
    claim: HenyeyGreenstein,
}

impl DirectionSampler for MisSampled {
    fn sample(&self, wi: DVec3, u: [f64; 2]) -> Option<DirectionSample> {
        let s = self.draw.sample(wi, u)?;
        let pdf = self.claim.pdf(wi, s.wo);
        Some(DirectionSample {
            wo: s.wo,
            pdf,
            value: pdf,
            weight: 1.0,
        })
    }
    fn pdf(&self, wi: DVec3, wo: DVec3) -> f64 {
        self.claim.pdf(wi, wo)
    }
    fn eval(&self, wi: DVec3, wo: DVec3) -> f64 {
        self.claim.eval(wi, wo)
    }
}

/// Henyey–Greenstein sampled exactly, but evaluated at −cos θ.
struct FlippedEval(HenyeyGreenstein);

impl DirectionSampler for FlippedEval {
    fn sample(&self, wi: DVec3, u: [f64; 2]) -> Option<DirectionSample> {
        let s = self.0.sample(wi, u)?;
        let value = self.eval(wi, s.wo);
        Some(DirectionSample {
            value,
            weight: value / s.pdf,
            ..s
        })
    }
    fn pdf(&self, wi: DVec3, wo: DVec3) -> f64 {
        self.0.pdf(wi, wo)
    }
    fn eval(&self, wi: DVec3, wo: DVec3) -> f64 {
        self.0.eval(-wi, wo)
    }
}

fn config(samples: usize, seed: u64, tests: usize) -> Chi2Config {
    Chi2Config {
        samples,
        seed,
        sidak_tests: tests,
        alpha: ALPHA,
        // The samplers are azimuthally symmetric: one φ cell puts all the power in θ.
        phi_bins: 1,
        weight_check: WeightCheck::Equals(1.0),
        ..Chi2Config::new(DVec3::new(0.3, -0.5, 0.8).normalize())
    }
}

/// The p-value row: passes when p ≥ α' and the harness's other requirements hold (cell
/// masses sum to 1, sample() consistent with pdf() and eval(), no invalid draws).
fn chi2_row(name: String, r: &Chi2Report, note: String) -> Check {
    let others = r.mass_ok && r.sample_consistent && r.invalid_samples == 0 && r.none_samples == 0;
    let mut c =
        Check::condition(Section::Sampler, name, r.p_value, r.sampling_pass && others).note(note);
    c.reference = r.alpha_corrected;
    c.difference = r.p_value - r.alpha_corrected;
    c
}

/// Runs the section (builds the table, ~1 s).
pub fn run(ctx: &Context, progress: Progress<'_>) -> Result<Vec<Check>> {
    progress(
        Section::Sampler,
        "building the 100 µm Mie table (450, 550, 650 nm)",
    );
    let table = crate::table::mie_water_table(
        RADIUS_UM,
        &WAVELENGTHS_NM,
        1e-3,
        crate::table::SunProfile::Point,
    )?;
    let samplers = PhaseSampler::for_table(&table)?;
    let samples = if ctx.quick { 100_000 } else { 1_000_000 };
    let k = samplers.len();
    let mut out = Vec::new();
    let source = format!(
        "the sampler's own pdf, integrated over each θ cell by adaptive Gauss–Kronrod \
         cubature; table: Mie, {RADIUS_UM} µm water drops (IAPWS 20 °C), tolerance 1e-3"
    );
    for (i, s) in samplers.iter().enumerate() {
        let nm = s.wavelength_nm();
        progress(Section::Sampler, &format!("chi-square at {nm} nm"));
        let r = config(samples, 800 + i as u64, k).run(s)?;
        out.push(
            chi2_row(
                format!("chi-square of the inverse-CDF sampler, {nm} nm: p ≥ α'"),
                &r,
                format!(
                    "χ² = {:.1} on {} dof ({} cells after pooling below 5), {samples} samples; \
                     reference is α' = 1 − (1 − {ALPHA})^(1/{k}) (Šidák over the {k} wavelengths)",
                    r.statistic, r.dof, r.test_cells
                ),
            )
            .source(source.clone()),
        );
        let mut e = Check::within(
            Section::Sampler,
            format!("eval = pdf, {nm} nm: max |eval/pdf − 1|"),
            0.0,
            r.eval_pdf_max_rel_diff,
            EVAL_PDF_TOL,
        )
        .source("the sampler's weight f/pdf = 1 by construction (exact inverse CDF)")
        .note(format!(
            "at {} points (quadrature nodes, poles, samples); 1e-9 allows rounding only",
            r.eval_pdf_points
        ));
        e.pass &= r.eval_pdf_pass;
        out.push(e);
    }
    progress(
        Section::Sampler,
        "controls: the harness rejects wrong samplers",
    );
    let hg = HenyeyGreenstein::new(0.9)?;
    let wrong = MisSampled {
        draw: HenyeyGreenstein::new(0.91)?,
        claim: hg,
    };
    let r = config(samples, 850, 1).run(&wrong)?;
    let mut c = chi2_row(
        "measured: HG drawn with g = 0.91, claiming g = 0.9, is rejected (p < α)".into(),
        &r,
        format!(
            "control: passes when the chi-square test fails (p = {:.1e} < α = {ALPHA}), i.e. \
             the test has the power to see a 0.01 error in g with {samples} samples",
            r.p_value
        ),
    );
    c.pass = !r.sampling_pass;
    out.push(c.source("Henyey–Greenstein pdf, g = 0.9"));
    let r = config(samples, 851, 1).run(&FlippedEval(hg))?;
    let mut c = Check::condition(
        Section::Sampler,
        "measured: eval at −cos θ (mitsuba3 issue 134) passes chi-square and fails eval = pdf",
        r.eval_pdf_max_rel_diff,
        r.sampling_pass && !r.eval_pdf_pass,
    )
    .source("Henyey–Greenstein, g = 0.9")
    .note(format!(
        "control: passes when sampling passes (p = {:.3} ≥ α) and eval = pdf fails (max \
         |eval/pdf − 1| = value shown ≫ 1e-9): a sampling test alone cannot see eval",
        r.p_value
    ));
    c.reference = 0.0;
    c.tolerance = EVAL_PDF_TOL;
    c.difference = r.eval_pdf_max_rel_diff;
    out.push(c);
    Ok(out)
}
