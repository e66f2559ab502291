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

use std::f64::consts::PI;

use glam::DVec3;
use rand::RngCore;
use rayon::prelude::*;
use serde::Serialize;
use statrs::distribution::{ChiSquared, ContinuousCDF};

use super::{DirectionSample, DirectionSampler};
use crate::error::{Error, Range, Result};

/// The largest θ × φ grid accepted (memory is a few histograms of this many cells).
pub const MAX_CELLS: usize = 1 << 20;

/// How far |wi| (and a sampled |wo|) may be from 1.
pub const UNIT_TOLERANCE: f64 = 1e-6;

/// Samples drawn per parallel task (the result does not depend on it).
const CHUNK: usize = 1 << 14;

/// The θ cell edges, θ ∈ [0, π] the scattering angle (cos θ = wi · wo).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum ThetaBins {
    /// `n` equal cells in θ.
    Uniform(usize),
    /// `n` equal cells in cos θ (equal solid angle): θ_k = 2 asin √(k/n). Poor near θ = 0.
    UniformCos(usize),
    /// One cell [0, `theta_min`], `n_log` − 1 log-spaced cells from `theta_min` to
    /// `theta_split`, then `n_uniform` equal cells from `theta_split` to π (radians).
    ForwardLog {
        /// Upper edge of the first cell, rad (0 < theta_min < theta_split).
        theta_min: f64,
        /// Where the log-spaced cells end and the uniform ones begin, rad (< π).
        theta_split: f64,
        /// Cells in [0, theta_split] (≥ 2).
        n_log: usize,
        /// Cells in [theta_split, π] (≥ 1).
        n_uniform: usize,
    },
    /// Caller-given edges in rad: strictly increasing, from 0 to π (each end to 10⁻⁹; they
    /// are then set exactly), e.g. a table's own grid with 0 and π added.
    Edges(Vec<f64>),
}

impl Default for ThetaBins {
    /// [0, 10⁻⁵], 39 log cells to 0.1 rad, 60 uniform cells to π: 100 cells.
    fn default() -> Self {
        ThetaBins::ForwardLog {
            theta_min: 1e-5,
            theta_split: 0.1,
            n_log: 40,
            n_uniform: 60,
        }
    }
}

impl ThetaBins {
    /// The edges, validated: `len + 1` values from exactly 0 to exactly π.
    pub fn edges(&self) -> Result<Vec<f64>> {
        let check_n = |name: &'static str, n: usize, min: usize| {
            if n < min || n > MAX_CELLS {
                Err(Error::OutOfRange {
                    name,
                    value: n as f64,
                    range: Range::closed(min as f64, MAX_CELLS as f64),
                })
            } else {
                Ok(n)
            }
        };
        let edges = match self {
            ThetaBins::Uniform(n) => {
                let n = check_n("theta_bins", *n, 1)?;
                (0..=n).map(|k| PI * k as f64 / n as f64).collect()
            }
            ThetaBins::UniformCos(n) => {
                let n = check_n("theta_bins", *n, 1)?;
                (0..=n)
                    .map(|k| 2.0 * (k as f64 / n as f64).sqrt().min(1.0).asin())
                    .collect()
            }
            ThetaBins::ForwardLog {
                theta_min,
                theta_split,
                n_log,
                n_uniform,
            } => {
                let n_log = check_n("n_log", *n_log, 2)?;
                let n_uniform = check_n("n_uniform", *n_uniform, 1)?;
                let split = Range {
                    min: 0.0,
                    max: PI,
                    min_inclusive: false,
                    max_inclusive: false,
                }
                .check("theta_split", *theta_split)?;
                let tmin = Range {
                    min: 0.0,
                    max: split,
                    min_inclusive: false,
                    max_inclusive: false,
                }
                .check("theta_min", *theta_min)?;
                let ratio = (split / tmin).ln() / (n_log - 1) as f64;
                let mut e = Vec::with_capacity(n_log + n_uniform + 1);
                e.push(0.0);
                e.extend((0..n_log - 1).map(|j| tmin * (ratio * j as f64).exp()));
                e.push(split);
                let h = (PI - split) / n_uniform as f64;
                e.extend((1..n_uniform).map(|k| split + h * k as f64));
                e.push(PI);
                e
            }
            ThetaBins::Edges(v) => {
                if v.len() < 2 || v.len() > MAX_CELLS + 1 {
                    return Err(Error::InvalidInput {
                        name: "theta_edges",
                        reason: format!(
                            "{} edges given; need between 2 and {}",
                            v.len(),
                            MAX_CELLS + 1
                        ),
                    });
                }
                if let Some(bad) = v.iter().position(|x| !x.is_finite()) {
                    return Err(Error::InvalidInput {
                        name: "theta_edges",
                        reason: format!("edge {bad} is {}", v[bad]),
                    });
                }
                if v[0].abs() > 1e-9 || (v[v.len() - 1] - PI).abs() > 1e-9 {
                    return Err(Error::InvalidInput {
                        name: "theta_edges",
                        reason: format!(
                            "edges must run from 0 to π rad, got {} to {}",
                            v[0],
                            v[v.len() - 1]
                        ),
                    });
                }
                let mut e = v.clone();
                e[0] = 0.0;
                *e.last_mut().expect("len >= 2") = PI;
                e
            }
        };
        if let Some(k) = edges
            .windows(2)
            .position(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return Err(Error::InvalidInput {
                name: "theta_edges",
                reason: format!(
                    "edges must increase strictly; edge {} = {} is followed by {}",
                    k,
                    edges[k],
                    edges[k + 1]
                ),
            });
        }
        Ok(edges)
    }
}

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

/// The Šidák-corrected level 1 − (1 − α)^{1/k}, computed without cancellation.
pub fn sidak_alpha(alpha: f64, k: usize) -> Result<f64> {
    Range {
        min: 0.0,
        max: 1.0,
        min_inclusive: false,
        max_inclusive: false,
    }
    .check("alpha", alpha)?;
    if k == 0 {
        return Err(Error::OutOfRange {
            name: "sidak_tests",
            value: 0.0,
            range: Range::closed(1.0, usize::MAX as f64),
        });
    }
    Ok(-((-alpha).ln_1p() / k as f64).exp_m1())
}

/// P(χ²_dof ≥ x), by the regularised upper incomplete gamma function Q(dof/2, x/2); 1 for
/// x ≤ 0, 0 for x = +∞ or NaN, and for dof = 0 (no freedom) 1 if x ≤ 0 else 0.
pub fn chi2_upper_tail(x: f64, dof: usize) -> f64 {
    if x.is_nan() {
        return 0.0;
    }
    if x <= 0.0 {
        return 1.0;
    }
    if dof == 0 || x == f64::INFINITY {
        return 0.0;
    }
    ChiSquared::new(dof as f64).map_or(0.0, |d| d.sf(x))
}

/// Pearson's statistic after pooling (see the module docs for the rule).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pearson {
    /// X² (+∞ if a sample is in a cell of zero expectation).
    pub statistic: f64,
    /// test_cells − 1.
    pub dof: usize,
    /// Cells after pooling.
    pub test_cells: usize,
    /// Input cells that went into pools.
    pub pooled_cells: usize,
    /// Pools among the test cells.
    pub pools: usize,
    /// Input cells of zero expectation.
    pub empty_cells: usize,
    /// Observations in those.
    pub samples_in_empty_cells: u64,
}

/// Pools cells of expected count below `min_expected` and computes Pearson's X².
///
/// `expected` must be finite and ≥ 0 and as long as `observed`. With fewer than two test
/// cells there is nothing to test: the statistic is NaN (and its p-value 0), unless a sample
/// fell in a cell of zero expectation (+∞).
pub fn pearson_pooled(observed: &[u64], expected: &[f64], min_expected: f64) -> Result<Pearson> {
    if observed.len() != expected.len() {
        return Err(Error::InvalidInput {
            name: "expected",
            reason: format!(
                "{} expected counts for {} observed",
                expected.len(),
                observed.len()
            ),
        });
    }
    if let Some(i) = expected.iter().position(|e| !(e.is_finite() && *e >= 0.0)) {
        return Err(Error::InvalidInput {
            name: "expected",
            reason: format!("cell {i} has expected count {}", expected[i]),
        });
    }
    if !(min_expected.is_finite() && min_expected > 0.0) {
        return Err(Error::OutOfRange {
            name: "min_expected",
            value: min_expected,
            range: Range::open_closed(0.0, f64::MAX),
        });
    }
    let mut empty_cells = 0;
    let mut samples_in_empty_cells = 0;
    let mut tested: Vec<(f64, u64)> = Vec::new();
    let mut small: Vec<usize> = Vec::new();
    for (i, (&o, &e)) in observed.iter().zip(expected).enumerate() {
        if e == 0.0 {
            empty_cells += 1;
            samples_in_empty_cells += o;
        } else if e >= min_expected {
            tested.push((e, o));
        } else {
            small.push(i);
        }
    }
    small.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]).then(a.cmp(&b)));
    let mut pools: Vec<(f64, u64)> = Vec::new();
    let (mut pe, mut po, mut open) = (0.0, 0u64, false);
    for &i in &small {
        pe += expected[i];
        po += observed[i];
        open = true;
        if pe >= min_expected {
            pools.push((pe, po));
            (pe, po, open) = (0.0, 0, false);
        }
    }
    if open {
        if let Some(last) = pools.last_mut() {
            last.0 += pe;
            last.1 += po;
        } else if let Some(smallest) = tested.iter_mut().min_by(|a, b| a.0.total_cmp(&b.0)) {
            smallest.0 += pe;
            smallest.1 += po;
        } else {
            pools.push((pe, po));
        }
    }
    let n_pools = pools.len();
    tested.extend(pools);
    let test_cells = tested.len();
    let base = Pearson {
        statistic: f64::INFINITY,
        dof: test_cells.saturating_sub(1),
        test_cells,
        pooled_cells: small.len(),
        pools: n_pools,
        empty_cells,
        samples_in_empty_cells,
    };
    if samples_in_empty_cells > 0 {
        return Ok(base);
    }
    if test_cells < 2 {
        return Ok(Pearson {
            statistic: f64::NAN,
            ..base
        });
    }
    let statistic = tested
        .iter()
        .map(|&(e, o)| {
            let d = o as f64 - e;
            d * d / e
        })
        .sum();
    Ok(Pearson { statistic, ..base })
}

pub use crate::random::{sample_stream, unit_f64};

pub use super::sphere::Frame;

/// The cell of (θ, φ), index θ-cell × n_phi + φ-cell.
fn cell_index(edges: &[f64], n_phi: usize, theta: f64, phi: f64) -> usize {
    let n_theta = edges.len() - 1;
    let i = edges.partition_point(|&e| e <= theta).clamp(1, n_theta) - 1;
    let j = ((phi / (2.0 * PI) * n_phi as f64) as usize).min(n_phi - 1);
    i * n_phi + j
}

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

// Gauss–Kronrod 7–15 on [−1, 1] (the Kronrod extension of the 7-point Gauss rule): the
// non-negative Kronrod abscissae, their weights, and the Gauss weights of the abscissae
// XGK[1], XGK[3], XGK[5], XGK[7] = 0. Exactness is checked in the unit tests below.
const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
const WGK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
const WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// The 15 nodes on [−1, 1] with their Kronrod and Gauss (0 off the Gauss nodes) weights.
struct Rule {
    x: [f64; 15],
    wk: [f64; 15],
    wg: [f64; 15],
}

const RULE: Rule = {
    let mut x = [0.0; 15];
    let mut wk = [0.0; 15];
    let mut wg = [0.0; 15];
    let mut i = 0;
    while i < 7 {
        x[i] = -XGK[i];
        x[14 - i] = XGK[i];
        wk[i] = WGK[i];
        wk[14 - i] = WGK[i];
        if i % 2 == 1 {
            wg[i] = WG[i / 2];
            wg[14 - i] = WG[i / 2];
        }
        i += 1;
    }
    wk[7] = WGK[7];
    wg[7] = WG[3];
    Rule { x, wk, wg }
};

/// One rectangle [θ0, θ1] × [φ0, φ1] with its integrals of (pdf, eval) · sin θ and their
/// error estimates, per component, in θ and in φ.
#[derive(Debug, Clone, Copy)]
struct Region {
    theta: (f64, f64),
    phi: (f64, f64),
    value: [f64; 2],
    err_theta: [f64; 2],
    err_phi: [f64; 2],
}

impl Region {
    fn err(&self, c: usize) -> f64 {
        self.err_theta[c] + self.err_phi[c]
    }
}

fn gk_region<S: DirectionSampler + ?Sized>(
    sampler: &S,
    frame: &Frame,
    theta: (f64, f64),
    phi: (f64, f64),
    ratio: &mut RatioStats,
) -> Region {
    let (tc, th) = (0.5 * (theta.0 + theta.1), 0.5 * (theta.1 - theta.0));
    let (pc, ph) = (0.5 * (phi.0 + phi.1), 0.5 * (phi.1 - phi.0));
    let mut sp = [0.0; 15];
    let mut cp = [0.0; 15];
    for j in 0..15 {
        (sp[j], cp[j]) = (pc + ph * RULE.x[j]).sin_cos();
    }
    // kk: Kronrod ⊗ Kronrod; gk: Gauss in θ ⊗ Kronrod in φ; kg: Kronrod in θ ⊗ Gauss in φ.
    let (mut kk, mut gk, mut kg) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    for i in 0..15 {
        let (st, ct) = (tc + th * RULE.x[i]).sin_cos();
        let st = st.max(0.0);
        let (mut row_k, mut row_g) = ([0.0; 2], [0.0; 2]);
        for j in 0..15 {
            let wo = frame.to_world(DVec3::new(st * cp[j], st * sp[j], ct));
            let (p, f) = ratio.visit(sampler.pdf(frame.n, wo), sampler.eval(frame.n, wo));
            for (c, v) in [p, f].into_iter().enumerate() {
                row_k[c] += RULE.wk[j] * v;
                row_g[c] += RULE.wg[j] * v;
            }
        }
        for c in 0..2 {
            kk[c] += RULE.wk[i] * st * row_k[c];
            gk[c] += RULE.wg[i] * st * row_k[c];
            kg[c] += RULE.wk[i] * st * row_g[c];
        }
    }
    let scale = th * ph;
    let mut r = Region {
        theta,
        phi,
        value: [0.0; 2],
        err_theta: [0.0; 2],
        err_phi: [0.0; 2],
    };
    for c in 0..2 {
        r.value[c] = kk[c] * scale;
        r.err_theta[c] = ((kk[c] - gk[c]) * scale).abs();
        r.err_phi[c] = ((kk[c] - kg[c]) * scale).abs();
    }
    r
}

struct CellIntegral {
    value: [f64; 2],
    err: f64,
    converged: bool,
    ratio: RatioStats,
}

/// Adaptive cubature of (pdf, eval) over one cell until both meet the tolerance (the pdf's
/// convergence is what is reported) or `max_regions` are used.
fn integrate_cell<S: DirectionSampler + ?Sized>(
    sampler: &S,
    frame: &Frame,
    theta: (f64, f64),
    phi: (f64, f64),
    cfg: &Chi2Config,
) -> CellIntegral {
    let mut ratio = RatioStats::default();
    let mut regions = vec![gk_region(sampler, frame, theta, phi, &mut ratio)];
    loop {
        let mut value = [0.0; 2];
        let mut err = [0.0; 2];
        for r in &regions {
            for c in 0..2 {
                value[c] += r.value[c];
                err[c] += r.err(c);
            }
        }
        let target = value.map(|v| (cfg.quad_rel_tol * v.abs()).max(cfg.quad_abs_tol));
        let ok = |c: usize| err[c] <= target[c];
        if (ok(0) && ok(1)) || regions.len() >= cfg.max_regions {
            return CellIntegral {
                value,
                err: err[0],
                converged: ok(0),
                ratio,
            };
        }
        // Normalised error of a region; split the worst in its worse dimension.
        let norm = |e: [f64; 2]| {
            (0..2)
                .map(|c| {
                    if target[c] > 0.0 {
                        e[c] / target[c]
                    } else if e[c] > 0.0 {
                        f64::INFINITY
                    } else {
                        0.0
                    }
                })
                .fold(0.0, f64::max)
        };
        let worst = (0..regions.len())
            .max_by(|&a, &b| {
                let ea = norm([regions[a].err(0), regions[a].err(1)]);
                let eb = norm([regions[b].err(0), regions[b].err(1)]);
                ea.total_cmp(&eb)
            })
            .expect("at least one region");
        let r = regions.swap_remove(worst);
        let (halves_t, halves_p) = if norm(r.err_theta) >= norm(r.err_phi) {
            let m = 0.5 * (r.theta.0 + r.theta.1);
            ([(r.theta.0, m), (m, r.theta.1)], [r.phi, r.phi])
        } else {
            let m = 0.5 * (r.phi.0 + r.phi.1);
            ([r.theta, r.theta], [(r.phi.0, m), (m, r.phi.1)])
        };
        for k in 0..2 {
            regions.push(gk_region(
                sampler,
                frame,
                halves_t[k],
                halves_p[k],
                &mut ratio,
            ));
        }
    }
}

struct Probabilities {
    mass: Vec<f64>,
    eval_mass: Vec<f64>,
    error: f64,
    unconverged: usize,
    ratio: RatioStats,
}

fn cell_probabilities<S: DirectionSampler + ?Sized>(
    sampler: &S,
    frame: &Frame,
    edges: &[f64],
    n_phi: usize,
    cfg: &Chi2Config,
) -> Probabilities {
    let dphi = 2.0 * PI / n_phi as f64;
    let cells: Vec<CellIntegral> = (0..(edges.len() - 1) * n_phi)
        .into_par_iter()
        .map(|c| {
            let (i, j) = (c / n_phi, c % n_phi);
            let phi1 = if j + 1 == n_phi {
                2.0 * PI
            } else {
                dphi * (j + 1) as f64
            };
            integrate_cell(
                sampler,
                frame,
                (edges[i], edges[i + 1]),
                (dphi * j as f64, phi1),
                cfg,
            )
        })
        .collect();
    let mut ratio = RatioStats::default();
    for c in &cells {
        ratio.merge(&c.ratio);
    }
    Probabilities {
        mass: cells.iter().map(|c| c.value[0]).collect(),
        eval_mass: cells.iter().map(|c| c.value[1]).collect(),
        error: cells.iter().map(|c| c.err).sum(),
        unconverged: cells.iter().filter(|c| !c.converged).count(),
        ratio,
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
    use super::*;

    fn gk(f: impl Fn(f64) -> f64) -> (f64, f64) {
        let k = (0..15).map(|i| RULE.wk[i] * f(RULE.x[i])).sum();
        let g = (0..15).map(|i| RULE.wg[i] * f(RULE.x[i])).sum();
        (k, g)
    }

    #[test]
    fn gauss_kronrod_rule_is_exact_to_its_degree() {
        // ∫_{-1}^{1} x^d dx = 2/(d+1) for even d, 0 for odd d. Kronrod-15: degree 22;
        // Gauss-7: degree 13.
        for d in 0..=23 {
            let exact = if d % 2 == 0 {
                2.0 / (d + 1) as f64
            } else {
                0.0
            };
            let (k, g) = gk(|x| x.powi(d));
            if d <= 22 {
                assert!((k - exact).abs() < 1e-15, "K15 degree {d}: {k} vs {exact}");
            }
            if d <= 13 {
                assert!((g - exact).abs() < 1e-15, "G7 degree {d}: {g} vs {exact}");
            }
        }
        // Not exact beyond: the error estimate is not vacuous.
        assert!((gk(|x| x.powi(24)).0 - 2.0 / 25.0).abs() > 1e-12);
        assert!((gk(|x| x.powi(14)).1 - 2.0 / 15.0).abs() > 1e-6);
    }

    #[test]
    fn upper_tail_keeps_small_p_values() {
        // dof 2: Q = exp(−x/2); dof 4: exp(−x/2)(1 + x/2).
        for x in [0.5, 3.0, 40.0, 200.0, 1000.0] {
            let q2 = (-x / 2.0f64).exp();
            assert!(rel_diff(chi2_upper_tail(x, 2), q2) < 1e-10, "x {x}");
            let q4 = q2 * (1.0 + x / 2.0);
            assert!(rel_diff(chi2_upper_tail(x, 4), q4) < 1e-10, "x {x}");
        }
        assert_eq!(chi2_upper_tail(0.0, 10), 1.0);
        assert_eq!(chi2_upper_tail(f64::INFINITY, 10), 0.0);
        assert_eq!(chi2_upper_tail(f64::NAN, 10), 0.0);
        // Near the mean for many dof: Q(1999/2, 1999/2) ≈ 0.5 (median ≈ dof − 2/3).
        let p = chi2_upper_tail(1999.0, 1999);
        assert!((p - 0.4957).abs() < 1e-3, "{p}");
    }

    #[test]
    fn sidak_matches_its_formula() {
        let a = sidak_alpha(0.01, 5).unwrap();
        assert!((a - (1.0 - 0.99f64.powf(0.2))).abs() < 1e-15);
        assert_eq!(sidak_alpha(0.01, 1).unwrap(), 0.01);
        assert!(sidak_alpha(0.0, 1).is_err() && sidak_alpha(0.01, 0).is_err());
    }

    #[test]
    fn pooling_follows_the_stated_rule() {
        // Cells 0 and 3 stand alone; 1 (E 1), 4 (E 2), 2 (E 3) pool in that order: 1 + 2 +
        // 3 = 6 ≥ 5 closes a pool; 5 (E 4) is left over and joins it. Cell 6 is empty.
        let e = [10.0, 1.0, 3.0, 20.0, 2.0, 4.0, 0.0];
        let o = [12, 0, 4, 18, 2, 5, 0];
        let p = pearson_pooled(&o, &e, 5.0).unwrap();
        assert_eq!(
            (p.test_cells, p.pools, p.pooled_cells, p.empty_cells),
            (3, 1, 4, 1)
        );
        let x2 = 4.0 / 10.0 + 4.0 / 20.0 + (11.0f64 - 10.0).powi(2) / 10.0;
        assert!((p.statistic - x2).abs() < 1e-12 && p.dof == 2);
        // A sample in an empty cell fails outright.
        let o2 = [12, 0, 4, 18, 2, 5, 1];
        assert_eq!(
            pearson_pooled(&o2, &e, 5.0).unwrap().statistic,
            f64::INFINITY
        );
        // A leftover pool with no closed pool joins the smallest tested cell.
        let p = pearson_pooled(&[3, 1, 9], &[10.0, 1.0, 8.0], 5.0).unwrap();
        assert_eq!((p.test_cells, p.pools), (2, 0));
        assert!((p.statistic - (49.0 / 10.0 + 1.0 / 9.0)).abs() < 1e-12);
        // Too few samples for two cells is no test, not a pass.
        let p = pearson_pooled(&[1, 1], &[1.0, 1.0], 5.0).unwrap();
        assert!(p.statistic.is_nan() && chi2_upper_tail(p.statistic, p.dof) == 0.0);
    }

    #[test]
    fn edges_are_valid_and_cover_the_sphere() {
        for bins in [
            ThetaBins::default(),
            ThetaBins::Uniform(7),
            ThetaBins::UniformCos(9),
            ThetaBins::Edges(vec![0.0, 1e-3, 1.0, PI]),
        ] {
            let e = bins.edges().unwrap();
            assert_eq!((e[0], *e.last().unwrap()), (0.0, PI), "{bins:?}");
            assert!(e.windows(2).all(|w| w[1] > w[0]));
        }
        assert_eq!(ThetaBins::default().edges().unwrap().len(), 101);
        let c = ThetaBins::UniformCos(4).edges().unwrap();
        assert!((c[2] - PI / 2.0).abs() < 1e-15);
        assert!(ThetaBins::Uniform(0).edges().is_err());
        assert!(ThetaBins::Edges(vec![0.0, 2.0, 1.0, PI]).edges().is_err());
        assert!(ThetaBins::Edges(vec![0.1, PI]).edges().is_err());
        assert!(ThetaBins::Edges(vec![0.0, f64::NAN, PI]).edges().is_err());
    }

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
