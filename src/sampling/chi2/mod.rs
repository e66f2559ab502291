//! Chi-square goodness of fit for any [`DirectionSampler`], and the checks that tie its
//! `sample`, `pdf` and `eval` together.
//!
//! A sampler can be wrong in three independent ways, and this harness tests each:
//!
//! 1. **Sampling** (`sample` does not draw with density `pdf`): N directions are drawn, binned
//!    in (θ, φ) cells around `wi`, and compared with N ∫_cell pdf dΩ by Pearson's χ².
//! 2. **Evaluation** (`eval` is not `c · pdf` for an exact importance sampler): the ratio
//!    eval/pdf is checked at every quadrature node, at both poles and at every sample, and
//!    `pdf > 0` is required wherever `eval > 0` (else the estimator f/pdf is biased).
//!    Mitsuba 3's χ² test checks only (1) and so missed a sign error in the `eval` of its
//!    tabulated phase function (mitsuba3 issue 134); a sign-flipped `eval` passes (1) and
//!    fails this check.
//! 3. **Consistency** (the `pdf`, `value` and `weight` that `sample` returns disagree with
//!    `pdf()`, `eval()` and `value / pdf` at the sampled `wo`).
//!
//! # Cells
//!
//! θ is the scattering angle, cos θ = wi · wo, and φ the azimuth of `wo` in the fixed frame
//! [`Frame::from_unit`]`(wi)` (Duff et al. 2017). θ edges are a [`ThetaBins`]; φ has
//! `phi_bins` equal cells on [0, 2π). The default θ grid, [`ThetaBins::default`], has one
//! cell [0, 10⁻⁵ rad], 39 log-spaced cells to 0.1 rad (10 per decade) and 60 uniform cells to
//! π: it resolves a forward peak down to 10⁻⁵ rad (a 1 mm drop's diffraction peak is
//! ~2·10⁻⁴ rad wide) and is still fine for isotropic samplers (the near-forward cells, of
//! tiny solid angle, are pooled). Uniform-in-θ, uniform-in-cos θ (equal solid angle) and
//! caller-given edges (a table's own grid, say) are the alternatives; never bin in cos θ
//! near θ = 0 for a peaked sampler.
//!
//! # Expected counts
//!
//! Each cell's probability ∫_cell pdf dΩ = ∫∫ pdf(θ, φ) sin θ dφ dθ is computed by adaptive
//! cubature: a tensor-product 15-point Gauss–Kronrod rule in (θ, φ), whose embedded 7-point
//! Gauss rule estimates the error per dimension; the region with the largest (relative)
//! error is bisected in its worse dimension until the cell's error estimate is below
//! max(`quad_rel_tol` · |I|, `quad_abs_tol`) (defaults 10⁻⁸ relative, 10⁻¹³ absolute in
//! probability) or `max_regions` regions are used. `eval` is integrated with the same nodes.
//! The total probability is reported and flagged if |Σ − 1| > `mass_tol` (10⁻⁴: a smaller
//! deficit δ is invisible to χ² until δN ~ √N, i.e. N ~ 10⁸).
//!
//! # Pooling and the statistic
//!
//! Cells of zero probability are left out; a sample in one fails the test outright
//! (statistic +∞, p = 0). Cells of expected count ≥ `min_expected` (5) are tested alone. The
//! others are visited in order of increasing expected count (ties by cell index) and added to
//! a running pool, which is closed as one test cell as soon as its expected count reaches
//! `min_expected`. A last pool still below it is merged into the previous pool, or, if there
//! is none, into the tested cell of smallest expectation. Then Pearson's
//! X² = Σ (O − E)² / E over the test cells, dof = cells − 1, p = Q(dof/2, X²/2) (the
//! regularised upper incomplete gamma function, not 1 − cdf, so small p keep their digits),
//! and the sampling passes if p ≥ α' = 1 − (1 − α)^{1/k} (Šidák, k = `sidak_tests`).
//!
//! # Reproducibility
//!
//! Sample i uses its own generator [`sample_stream`]`(seed, i)` (a `Pcg64Mcg`), and its two
//! uniforms are the top 53 bits of two successive `next_u64` calls times 2⁻⁵³. Counts and
//! maxima are reduced exactly, so a report depends on (sampler, config) only, not on the
//! number of threads.
//!
//! # Example
//!
//! ```
//! use droplet::sampling::chi2::{Chi2Config, ThetaBins};
//! use droplet::sampling::{DirectionSample, DirectionSampler};
//! use glam::DVec3;
//! use std::f64::consts::PI;
//!
//! struct Uniform;
//! impl DirectionSampler for Uniform {
//!     fn sample(&self, _wi: DVec3, u: [f64; 2]) -> Option<DirectionSample> {
//!         let z = 1.0 - 2.0 * u[0];
//!         let r = (1.0 - z * z).max(0.0).sqrt();
//!         let (s, c) = (2.0 * PI * u[1]).sin_cos();
//!         let pdf = 1.0 / (4.0 * PI);
//!         Some(DirectionSample { wo: DVec3::new(r * c, r * s, z), pdf, value: pdf, weight: 1.0 })
//!     }
//!     fn pdf(&self, _wi: DVec3, _wo: DVec3) -> f64 { 1.0 / (4.0 * PI) }
//!     fn eval(&self, _wi: DVec3, _wo: DVec3) -> f64 { 1.0 / (4.0 * PI) }
//! }
//!
//! let config = Chi2Config {
//!     samples: 100_000,
//!     theta_bins: ThetaBins::UniformCos(20),
//!     phi_bins: 8,
//!     ..Chi2Config::new(DVec3::Z)
//! };
//! let report = config.run(&Uniform)?;
//! assert!(report.pass, "{report:?}");
//! assert!((report.expected_total - 1.0).abs() < 1e-9);
//! # Ok::<(), droplet::Error>(())
//! ```

use glam::DVec3;
use rand::RngCore;
use rayon::prelude::*;
use serde::Serialize;

mod bins;
mod cubature;
mod statistics;

pub use bins::ThetaBins;
pub use statistics::{Pearson, chi2_upper_tail, pearson_pooled, sidak_alpha};

use super::{DirectionSample, DirectionSampler};
use crate::error::{Error, Range, Result};
use bins::cell_index;
use cubature::cell_probabilities;

/// The largest θ × φ grid accepted (memory is a few histograms of this many cells).
pub const MAX_CELLS: usize = 1 << 20;

/// How far |wi| (and a sampled |wo|) may be from 1.
pub const UNIT_TOLERANCE: f64 = 1e-6;

/// Samples drawn per parallel task (the result does not depend on it).
const CHUNK: usize = 1 << 14;

/// What eval/pdf must be.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum WeightCheck {
    /// An exact importance sampler of a phase function normalised as its pdf:
    /// eval = c · pdf everywhere (c = 1 for ∫ f dΩ = 1), to `eval_pdf_tol` relative.
    Equals(f64),
    /// An exact importance sampler of an unnormalised function: eval/pdf is one constant
    /// (max/min − 1 ≤ `eval_pdf_tol`).
    Constant,
    /// A sampler that is not proportional to its function (uniform-sphere for a phase
    /// function): only pdf > 0 wherever eval > 0 is required.
    SupportOnly,
}

/// What to test, and how hard. Build with [`Chi2Config::new`] and struct update syntax.
#[derive(Debug, Clone, PartialEq)]
pub struct Chi2Config {
    /// The incident propagation direction (unit to [`UNIT_TOLERANCE`]; it is normalised).
    pub wi: DVec3,
    /// Number of samples N (≥ 1).
    pub samples: usize,
    /// Seed of the sample streams.
    pub seed: u64,
    /// The θ cells.
    pub theta_bins: ThetaBins,
    /// Equal φ cells on [0, 2π) (≥ 1; 1 for a test of θ alone).
    pub phi_bins: usize,
    /// Significance level per family, in (0, 1).
    pub alpha: f64,
    /// Number k of tests α is shared among (Šidák): α' = 1 − (1 − α)^{1/k}. ≥ 1.
    pub sidak_tests: usize,
    /// Smallest expected count of a test cell; smaller cells are pooled (> 0).
    pub min_expected: f64,
    /// Relative error target of each cell's probability, in (0, 1).
    pub quad_rel_tol: f64,
    /// Absolute error target of each cell's probability, ≥ 0.
    pub quad_abs_tol: f64,
    /// Most Gauss–Kronrod regions per cell (≥ 1).
    pub max_regions: usize,
    /// Largest accepted |Σ cell probabilities − 1| (> 0).
    pub mass_tol: f64,
    /// The eval/pdf requirement.
    pub weight_check: WeightCheck,
    /// Relative tolerance of the eval/pdf check (> 0).
    pub eval_pdf_tol: f64,
    /// Relative tolerance of sample()'s pdf/value/weight against pdf()/eval() (> 0).
    pub sample_tol: f64,
}

impl Default for Chi2Config {
    fn default() -> Self {
        Self::new(DVec3::Z)
    }
}

impl Chi2Config {
    /// The defaults for incident direction `wi`: N = 10⁶, seed 1, [`ThetaBins::default`] ×
    /// 20 φ cells, α = 0.01 with k = 1, pooling below 5, quadrature to 10⁻⁸ relative /
    /// 10⁻¹³ absolute with ≤ 200 regions per cell, mass to 10⁻⁴, eval = pdf and sample
    /// consistency to 10⁻⁶.
    pub fn new(wi: DVec3) -> Self {
        Self {
            wi,
            samples: 1_000_000,
            seed: 1,
            theta_bins: ThetaBins::default(),
            phi_bins: 20,
            alpha: 0.01,
            sidak_tests: 1,
            min_expected: 5.0,
            quad_rel_tol: 1e-8,
            quad_abs_tol: 1e-13,
            max_regions: 200,
            mass_tol: 1e-4,
            weight_check: WeightCheck::Equals(1.0),
            eval_pdf_tol: 1e-6,
            sample_tol: 1e-6,
        }
    }

    /// The per-test significance level α' = 1 − (1 − α)^{1/k}.
    pub fn alpha_corrected(&self) -> Result<f64> {
        sidak_alpha(self.alpha, self.sidak_tests)
    }

    /// Checks every field; returns the normalised `wi` and the θ edges.
    fn validate(&self) -> Result<(DVec3, Vec<f64>)> {
        let norm = self.wi.length();
        Range::closed(1.0 - UNIT_TOLERANCE, 1.0 + UNIT_TOLERANCE).check("|wi|", norm)?;
        let count = |name: &'static str, n: usize, max: usize| {
            if n == 0 || n > max {
                Err(Error::OutOfRange {
                    name,
                    value: n as f64,
                    range: Range::closed(1.0, max as f64),
                })
            } else {
                Ok(())
            }
        };
        count("samples", self.samples, usize::MAX)?;
        count("phi_bins", self.phi_bins, MAX_CELLS)?;
        count("sidak_tests", self.sidak_tests, usize::MAX)?;
        count("max_regions", self.max_regions, 1 << 20)?;
        let edges = self.theta_bins.edges()?;
        let cells = (edges.len() - 1).saturating_mul(self.phi_bins);
        if cells > MAX_CELLS {
            return Err(Error::OutOfRange {
                name: "theta_bins × phi_bins",
                value: cells as f64,
                range: Range::closed(1.0, MAX_CELLS as f64),
            });
        }
        let open01 = Range {
            min: 0.0,
            max: 1.0,
            min_inclusive: false,
            max_inclusive: false,
        };
        let positive = Range {
            min: 0.0,
            max: f64::MAX,
            min_inclusive: false,
            max_inclusive: true,
        };
        open01.check("alpha", self.alpha)?;
        open01.check("quad_rel_tol", self.quad_rel_tol)?;
        Range::closed(0.0, f64::MAX).check("quad_abs_tol", self.quad_abs_tol)?;
        positive.check("min_expected", self.min_expected)?;
        positive.check("mass_tol", self.mass_tol)?;
        positive.check("eval_pdf_tol", self.eval_pdf_tol)?;
        positive.check("sample_tol", self.sample_tol)?;
        if let WeightCheck::Equals(c) = self.weight_check {
            positive.check("weight_check", c)?;
        }
        Ok((self.wi / norm, edges))
    }

    /// Runs the three tests on `sampler`. An error means the configuration is invalid, never
    /// that the sampler is wrong: that is `pass == false` in the report.
    pub fn run<S: DirectionSampler + ?Sized>(&self, sampler: &S) -> Result<Chi2Report> {
        let (wi, edges) = self.validate()?;
        let alpha_corrected = self.alpha_corrected()?;
        let frame = Frame::from_unit(wi);
        let n_theta = edges.len() - 1;
        let n_phi = self.phi_bins;

        // Expected probabilities, with the eval/pdf check at every node.
        let quad = cell_probabilities(sampler, &frame, &edges, n_phi, self);
        let mut ratio = quad.ratio;
        for wo in [wi, -wi] {
            ratio.visit(sampler.pdf(wi, wo), sampler.eval(wi, wo));
        }

        // The histogram, with the consistency check at every sample.
        let tally = histogram(sampler, &frame, &edges, n_phi, self.samples, self.seed);
        ratio.merge(&tally.ratio);

        let n = self.samples as f64;
        let expected: Vec<f64> = quad.mass.iter().map(|m| m * n).collect();
        let pearson = pearson_pooled(&tally.counts, &expected, self.min_expected)?;
        let expected_total: f64 = quad.mass.iter().sum();
        let eval_total: f64 = quad.eval_mass.iter().sum();
        let mass_ok = (expected_total - 1.0).abs() <= self.mass_tol;
        if pearson.statistic.is_nan() && mass_ok {
            // A normalised pdf and still < 2 cells of min_expected: N is too small.
            return Err(Error::InvalidInput {
                name: "samples",
                reason: format!(
                    "N = {} gives {} cell(s) of expected count ≥ {} after pooling; at least 2 \
                     are needed",
                    self.samples, pearson.test_cells, self.min_expected
                ),
            });
        }
        let p_value = chi2_upper_tail(pearson.statistic, pearson.dof);
        let sampling_pass = p_value >= alpha_corrected;

        let sample_max_rel_diff = tally.pdf_diff.max(tally.value_diff).max(tally.weight_diff);
        let sample_consistent = sample_max_rel_diff <= self.sample_tol;

        let spread = if ratio.points == 0 {
            0.0
        } else if ratio.min > 0.0 {
            ratio.max / ratio.min - 1.0
        } else {
            f64::INFINITY
        };
        let eval_pdf_max_rel_diff = match self.weight_check {
            WeightCheck::Equals(c) if ratio.points > 0 => {
                (ratio.max / c - 1.0).abs().max((1.0 - ratio.min / c).abs())
            }
            _ => spread,
        };
        let support_ok = ratio.eval_without_pdf == 0 && ratio.invalid == 0;
        let eval_pdf_pass = support_ok
            && match self.weight_check {
                WeightCheck::SupportOnly => true,
                _ => eval_pdf_max_rel_diff <= self.eval_pdf_tol,
            };

        let invalid_samples = tally.invalid;
        let pass = sampling_pass
            && mass_ok
            && sample_consistent
            && eval_pdf_pass
            && invalid_samples == 0
            && tally.none == 0;

        Ok(Chi2Report {
            samples: self.samples,
            seed: self.seed,
            alpha: self.alpha,
            sidak_tests: self.sidak_tests,
            alpha_corrected,
            theta_bins: n_theta,
            phi_bins: n_phi,
            statistic: pearson.statistic,
            dof: pearson.dof,
            p_value,
            sampling_pass,
            test_cells: pearson.test_cells,
            pooled_cells: pearson.pooled_cells,
            pools: pearson.pools,
            empty_cells: pearson.empty_cells,
            samples_in_empty_cells: pearson.samples_in_empty_cells,
            expected_total,
            quadrature_error: quad.error,
            unconverged_cells: quad.unconverged,
            mass_ok,
            eval_total,
            none_samples: tally.none,
            invalid_samples,
            sample_pdf_max_rel_diff: tally.pdf_diff,
            sample_value_max_rel_diff: tally.value_diff,
            sample_weight_max_rel_diff: tally.weight_diff,
            sample_max_rel_diff,
            sample_consistent,
            eval_pdf_points: ratio.points,
            eval_pdf_ratio_min: if ratio.points > 0 { ratio.min } else { 0.0 },
            eval_pdf_ratio_max: ratio.max,
            eval_pdf_max_rel_diff,
            eval_without_pdf: ratio.eval_without_pdf,
            invalid_evaluations: ratio.invalid,
            eval_pdf_pass,
            pass,
            observed: tally.counts,
            expected,
        })
    }
}

/// Everything a run measured. Non-finite numbers (an infinite statistic) serialise as null.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Chi2Report {
    /// N.
    pub samples: usize,
    /// The seed.
    pub seed: u64,
    /// α before correction.
    pub alpha: f64,
    /// k of the Šidák correction.
    pub sidak_tests: usize,
    /// α' = 1 − (1 − α)^{1/k}, the level p is compared with.
    pub alpha_corrected: f64,
    /// Number of θ cells.
    pub theta_bins: usize,
    /// Number of φ cells.
    pub phi_bins: usize,
    /// Pearson's X² over the test cells (+∞ if a sample fell in a cell of zero probability).
    pub statistic: f64,
    /// Degrees of freedom, test cells − 1.
    pub dof: usize,
    /// P(χ²_dof ≥ X²).
    pub p_value: f64,
    /// p ≥ α'.
    pub sampling_pass: bool,
    /// Cells of the test after pooling.
    pub test_cells: usize,
    /// Grid cells that went into pools.
    pub pooled_cells: usize,
    /// Pooled test cells.
    pub pools: usize,
    /// Grid cells of zero probability (left out).
    pub empty_cells: usize,
    /// Samples that fell in those.
    pub samples_in_empty_cells: u64,
    /// Σ ∫_cell pdf dΩ, 1 to the quadrature tolerance for a normalised pdf.
    pub expected_total: f64,
    /// Σ of the cells' quadrature error estimates.
    pub quadrature_error: f64,
    /// Cells whose probability did not reach the tolerance within `max_regions`.
    pub unconverged_cells: usize,
    /// |expected_total − 1| ≤ mass_tol.
    pub mass_ok: bool,
    /// ∫ eval dΩ by the same quadrature (1 for a normalised phase function).
    pub eval_total: f64,
    /// Draws for which `sample` returned `None`.
    pub none_samples: u64,
    /// Draws with a non-finite or non-unit wo, a non-positive or non-finite pdf, or a
    /// negative or non-finite value or weight (not binned).
    pub invalid_samples: u64,
    /// Max relative difference of the returned pdf and pdf(wi, wo).
    pub sample_pdf_max_rel_diff: f64,
    /// Max relative difference of the returned value and eval(wi, wo).
    pub sample_value_max_rel_diff: f64,
    /// Max relative difference of the returned weight and value / pdf.
    pub sample_weight_max_rel_diff: f64,
    /// The largest of the three.
    pub sample_max_rel_diff: f64,
    /// sample_max_rel_diff ≤ sample_tol.
    pub sample_consistent: bool,
    /// Points with pdf > 0 where eval/pdf was checked (nodes, poles, samples).
    pub eval_pdf_points: u64,
    /// Smallest eval/pdf seen.
    pub eval_pdf_ratio_min: f64,
    /// Largest eval/pdf seen.
    pub eval_pdf_ratio_max: f64,
    /// max |eval/pdf / c − 1| for [`WeightCheck::Equals`]`(c)`, else max/min − 1.
    pub eval_pdf_max_rel_diff: f64,
    /// Points where eval > 0 but pdf = 0 (a biased estimator).
    pub eval_without_pdf: u64,
    /// Points where pdf() or eval() was negative or not finite.
    pub invalid_evaluations: u64,
    /// The eval/pdf check passed (support, validity and, unless SupportOnly, the ratio).
    pub eval_pdf_pass: bool,
    /// Everything passed: sampling, mass, consistency, eval/pdf, no invalid or `None` draws.
    pub pass: bool,
    /// Observed count per grid cell, index θ-cell × phi_bins + φ-cell.
    #[serde(skip)]
    pub observed: Vec<u64>,
    /// Expected count per grid cell, same order.
    #[serde(skip)]
    pub expected: Vec<f64>,
}

pub use crate::random::{sample_stream, unit_f64};

pub use super::sphere::Frame;

fn rel_diff(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else if a.is_finite() && b.is_finite() {
        (a - b).abs() / a.abs().max(b.abs())
    } else {
        f64::INFINITY
    }
}

/// eval/pdf over a set of points; merged exactly (min, max, sums).
#[derive(Debug, Clone, Copy)]
struct RatioStats {
    min: f64,
    max: f64,
    points: u64,
    eval_without_pdf: u64,
    invalid: u64,
}

impl Default for RatioStats {
    fn default() -> Self {
        Self {
            min: f64::INFINITY,
            max: 0.0,
            points: 0,
            eval_without_pdf: 0,
            invalid: 0,
        }
    }
}

impl RatioStats {
    /// Records one point; returns (pdf, eval) with invalid values replaced by 0.
    fn visit(&mut self, pdf: f64, eval: f64) -> (f64, f64) {
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        if !(ok(pdf) && ok(eval)) {
            self.invalid += 1;
            return (
                if ok(pdf) { pdf } else { 0.0 },
                if ok(eval) { eval } else { 0.0 },
            );
        }
        if pdf > 0.0 {
            let r = eval / pdf;
            if r.is_finite() {
                self.min = self.min.min(r);
                self.max = self.max.max(r);
            } else {
                self.max = f64::INFINITY; // eval/pdf overflows: fails any ratio check
            }
            self.points += 1;
        } else if eval > 0.0 {
            self.eval_without_pdf += 1;
        }
        (pdf, eval)
    }

    fn merge(&mut self, o: &Self) {
        self.min = self.min.min(o.min);
        self.max = self.max.max(o.max);
        self.points += o.points;
        self.eval_without_pdf += o.eval_without_pdf;
        self.invalid += o.invalid;
    }
}

struct Tally {
    counts: Vec<u64>,
    none: u64,
    invalid: u64,
    pdf_diff: f64,
    value_diff: f64,
    weight_diff: f64,
    ratio: RatioStats,
}

impl Tally {
    fn new(cells: usize) -> Self {
        Self {
            counts: vec![0; cells],
            none: 0,
            invalid: 0,
            pdf_diff: 0.0,
            value_diff: 0.0,
            weight_diff: 0.0,
            ratio: RatioStats::default(),
        }
    }

    fn merge(mut self, o: Self) -> Self {
        for (a, b) in self.counts.iter_mut().zip(&o.counts) {
            *a += b;
        }
        self.none += o.none;
        self.invalid += o.invalid;
        self.pdf_diff = self.pdf_diff.max(o.pdf_diff);
        self.value_diff = self.value_diff.max(o.value_diff);
        self.weight_diff = self.weight_diff.max(o.weight_diff);
        self.ratio.merge(&o.ratio);
        self
    }
}

fn valid_sample(s: &DirectionSample) -> bool {
    s.wo.is_finite()
        && (s.wo.length() - 1.0).abs() <= UNIT_TOLERANCE
        && s.pdf.is_finite()
        && s.pdf > 0.0
        && s.value.is_finite()
        && s.value >= 0.0
        && s.weight.is_finite()
        && s.weight >= 0.0
}

fn histogram<S: DirectionSampler + ?Sized>(
    sampler: &S,
    frame: &Frame,
    edges: &[f64],
    n_phi: usize,
    samples: usize,
    seed: u64,
) -> Tally {
    let cells = (edges.len() - 1) * n_phi;
    let wi = frame.n;
    let chunks = samples.div_ceil(CHUNK);
    (0..chunks)
        .into_par_iter()
        .map(|chunk| {
            let mut t = Tally::new(cells);
            let end = ((chunk + 1) * CHUNK).min(samples);
            for index in chunk * CHUNK..end {
                let mut rng = sample_stream(seed, index as u64);
                let u = [unit_f64(rng.next_u64()), unit_f64(rng.next_u64())];
                let Some(s) = sampler.sample(wi, u) else {
                    t.none += 1;
                    continue;
                };
                if !valid_sample(&s) {
                    t.invalid += 1;
                    continue;
                }
                let (theta, phi) = frame.angles(s.wo);
                t.counts[cell_index(edges, n_phi, theta, phi)] += 1;
                let (pdf, eval) = (sampler.pdf(wi, s.wo), sampler.eval(wi, s.wo));
                t.ratio.visit(pdf, eval);
                t.pdf_diff = t.pdf_diff.max(rel_diff(s.pdf, pdf));
                t.value_diff = t.value_diff.max(rel_diff(s.value, eval));
                t.weight_diff = t.weight_diff.max(rel_diff(s.weight, s.value / s.pdf));
            }
            t
        })
        .reduce(|| Tally::new(cells), Tally::merge)
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;

    #[test]
    fn frame_is_orthonormal_and_angles_invert_direction() {
        for n in [
            DVec3::Z,
            -DVec3::Z,
            DVec3::X,
            DVec3::new(1.0, 2.0, -3.0).normalize(),
            DVec3::new(1e-9, 0.0, -1.0).normalize(),
        ] {
            let f = Frame::from_unit(n);
            for (a, b) in [(f.s, f.t), (f.s, f.n), (f.t, f.n)] {
                assert!(a.dot(b).abs() < 1e-14);
            }
            assert!(f.s.cross(f.t).dot(n) > 0.999_999);
            for (th, ph) in [(1e-7, 0.3), (0.5, 6.0), (3.0, 1.0), (PI - 1e-6, 4.0)] {
                let (t2, p2) = f.angles(f.direction(th.sin(), th.cos(), ph));
                assert!((t2 - th).abs() < 1e-14 * th.max(1.0), "{th} {t2}");
                assert!((p2 - ph).abs() < 1e-8, "{ph} {p2}");
            }
        }
    }
}
