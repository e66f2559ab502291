//! Sampling: the inverse-CDF distribution over random tables (property tests with a fixed
//! seed), the phase sampler's exactness (weight = 1, pdf and eval against the table, the
//! frames at the poles), the unbiasedness of the importance and the naive uniform estimators
//! against quadrature on a Mie table (a = 500 µm, 550 nm, the sun's disc), Henyey–Greenstein,
//! and bad input.
//!
//! Quadratures, stated once:
//! * the pdf of [`PiecewiseLinear1D`] is linear on each segment, so the trapezoid rule on
//!   the two halves of each segment (ends and the rounded midpoint) integrates it exactly:
//!   the check is to rounding;
//! * the θ density 2π p(θ) sin θ / M of the phase sampler is smooth on each grid segment:
//!   16-point Gauss–Legendre per segment (error < 10⁻¹⁵ on segments up to π wide);
//! * ∫ f h dΩ for the unbiasedness tests is on the table's own interpolant, pieces between
//!   grid nodes, each by 24-point Gauss–Legendre after θ = a + (b − a)(1 − cos πs)/2, which
//!   makes the √ edge of a cone's azimuthal width smooth; checked against 12 points and a
//!   constant p (whose cone integral is (1 − cos α)/2 exactly).

use std::f64::consts::PI;
use std::sync::OnceLock;

use droplet::quadrature::gauss_legendre;
use droplet::sampling::DirectionSampler;
use droplet::sampling::inverse_cdf::{ONE_MINUS_EPSILON, PiecewiseLinear1D};
use droplet::sampling::phase_sampler::PhaseSampler;
use droplet::sampling::sphere::{
    Frame, HenyeyGreenstein, Isotropic, PhaseFunction, UniformSphere, scattering_angle,
};
use droplet::table::{self, DropletTable, TableColumn};
use droplet::{Error, Result};
use glam::DVec3;
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{RngSeed, TestCaseError, TestRunner};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

const EPS: f64 = f64::EPSILON;

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(2026),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

// ---------------------------------------------------------------------------------------
// Random tables
// ---------------------------------------------------------------------------------------

/// A grid and the function values on it.
type Table = (Vec<f64>, Vec<f64>);

/// A function value: 0 with probability 0.35 (so runs of zeros occur), else 10^U(−10, 0),
/// a dynamic range of 10¹⁰.
fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        35 => Just(0.0),
        65 => (-10.0f64..0.0).prop_map(|e| 10f64.powf(e)),
    ]
}

/// A grid of n points from x₀ ∈ [−10, 10] with increments 10^U(−6, 0).
fn grid(n: usize) -> impl Strategy<Value = Vec<f64>> {
    (-10.0f64..10.0, prop::collection::vec(-6.0f64..0.0, n - 1)).prop_map(|(x0, e)| {
        let mut x = vec![x0];
        for e in e {
            let last = x[x.len() - 1];
            x.push(last + 10f64.powf(e));
        }
        x
    })
}

/// A general table: 2 to 80 points, zeros, runs of zeros, 10¹⁰ dynamic range.
fn general_table() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (2usize..80)
        .prop_flat_map(|n| (grid(n), prop::collection::vec(value(), n)))
        .prop_filter("some f > 0", |(_, f)| f.iter().any(|&v| v > 0.0))
}

/// One non-zero segment: f > 0 only at the first or the last point (so one segment is a
/// triangle and every other is zero), or n = 2.
fn single_segment_table() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (2usize..12, any::<bool>(), -10.0f64..3.0).prop_flat_map(|(n, first, e)| {
        grid(n).prop_map(move |x| {
            let mut f = vec![0.0; n];
            f[if first { 0 } else { n - 1 }] = 10f64.powf(e);
            (x, f)
        })
    })
}

/// A θ grid on [0, π] (first exactly 0, last exactly π) of n points with spacings 10^U(−5, 0)
/// before scaling.
fn theta_grid(n: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-5.0f64..0.0, n - 1)
        .prop_map(move |e| {
            let w: Vec<f64> = e.iter().map(|e| 10f64.powf(*e)).collect();
            let total: f64 = w.iter().sum();
            let mut t = vec![0.0];
            let mut acc = 0.0;
            for wk in &w[..w.len() - 1] {
                acc += wk;
                t.push(PI * acc / total);
            }
            t.push(PI);
            t
        })
        .prop_filter("strictly ascending", |t| t.windows(2).all(|w| w[1] > w[0]))
}

/// A phase table with a forward spike 10⁻⁴ rad wide: p falls linearly over k points from
/// 10^U(3, 8) at θ = 0 to a background 10^U(−3, 0) (or 0) at 10⁻⁴ rad, then a coarse grid.
fn spike_table() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (
        2usize..8,
        3.0f64..8.0,
        prop_oneof![Just(None), (-3.0f64..0.0).prop_map(Some)],
        2usize..20,
    )
        .prop_map(|(k, peak, bg, coarse)| {
            let width = 1e-4;
            let bg = bg.map_or(0.0, |e| 10f64.powf(e));
            let peak = 10f64.powf(peak);
            let mut t: Vec<f64> = (0..=k).map(|j| width * j as f64 / k as f64).collect();
            let mut p: Vec<f64> = (0..=k)
                .map(|j| peak * (1.0 - j as f64 / k as f64) + bg * (j as f64 / k as f64))
                .collect();
            for j in 1..=coarse {
                t.push(width + (PI - width) * j as f64 / coarse as f64);
                p.push(bg * (1.0 + j as f64));
            }
            let last = t.len() - 1;
            t[last] = PI;
            (t, p)
        })
}

/// A random phase table on [0, π]: general values, zeros and runs of zeros.
fn phase_table() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (2usize..60)
        .prop_flat_map(|n| (theta_grid(n), prop::collection::vec(value(), n)))
        .prop_filter("some p > 0 off the pole", |(t, p)| {
            (0..t.len() - 1).any(|i| p[i] + p[i + 1] > 0.0)
        })
}

/// A column with p normalised by its own interpolant's integral, as `table::build` does.
fn column(theta: &[f64], p: &[f64]) -> TableColumn {
    let mut c = TableColumn {
        q_ext: 2.0,
        q_sca: 2.0,
        ..TableColumn::phase_only(550.0, theta.to_vec(), p.to_vec(), 1.0)
    };
    let norm = c.integral();
    for v in &mut c.phase_per_sr {
        *v /= norm;
    }
    c
}

/// Uniform numbers every check uses besides the random ones: the ends, values that round,
/// and out-of-range input (clamped, never a panic).
const EDGE_U: [f64; 13] = [
    0.0,
    5e-324,
    1e-300,
    1e-17,
    0.25,
    0.5,
    1.0 - 1e-16,
    ONE_MINUS_EPSILON,
    1.0,
    -0.0,
    -1.0,
    f64::NAN,
    f64::INFINITY,
];

// ---------------------------------------------------------------------------------------
// The 1D distribution
// ---------------------------------------------------------------------------------------

/// What one table's checks measured.
#[derive(Debug, Default, Clone, Copy)]
struct Stats1D {
    /// max |∫ pdf dx − 1| (trapezoids on half segments, exact for the linear pdf).
    integral_error: f64,
    /// max |eval/pdf − integral| / integral.
    eval_pdf_error: f64,
    /// max |invert(sample(u)) − u| / (ε (1 + pdf(x) (|x| + h))).
    invert_ratio: f64,
    samples: usize,
}

impl Stats1D {
    fn max(self, o: Self) -> Self {
        Self {
            integral_error: self.integral_error.max(o.integral_error),
            eval_pdf_error: self.eval_pdf_error.max(o.eval_pdf_error),
            invert_ratio: self.invert_ratio.max(o.invert_ratio),
            samples: self.samples + o.samples,
        }
    }
}

/// The tolerance of invert(sample(u)) = u in units of ε (1 + pdf(x)(|x| + h)): the u of a
/// few roundings, plus the rounding of x itself (|x| ε) and of the segment arithmetic (h ε)
/// carried into u by the density.
const INVERT_TOLERANCE: f64 = 16.0;

fn check_1d(x: &[f64], f: &[f64], us: &[f64]) -> std::result::Result<Stats1D, TestCaseError> {
    let d = PiecewiseLinear1D::new(x, f).map_err(|e| TestCaseError::fail(e.to_string()))?;
    let n = x.len();
    let mut st = Stats1D::default();
    // The normalisation against an independent trapezoid sum.
    let total: f64 = (0..n - 1)
        .map(|i| 0.5 * (x[i + 1] - x[i]) * (f[i] + f[i + 1]))
        .sum();
    prop_assert!((d.integral() - total).abs() <= 1e-14 * total);
    // ∫ pdf dx = 1: the trapezoid rule on [xᵢ, m] and [m, xᵢ₊₁] with m the (rounded)
    // midpoint, exact for the linear pdf and reading it inside every segment.
    let mut quad = 0.0;
    for i in 0..n - 1 {
        let (a, b) = (x[i], x[i + 1]);
        let m = 0.5 * (a + b);
        let pm = d.pdf(m);
        quad += 0.5 * (m - a) * (d.pdf(a) + pm) + 0.5 * (b - m) * (pm + d.pdf(b));
    }
    st.integral_error = (quad - 1.0).abs();
    prop_assert!(st.integral_error < 1e-12, "∫ pdf = {quad}");
    // pdf ≥ 0 everywhere, > 0 wherever f > 0; eval is f; eval/pdf = the integral.
    let mut points: Vec<f64> = x.to_vec();
    for i in 0..n - 1 {
        for s in [0.25, 0.5, 0.75] {
            points.push(x[i] + s * (x[i + 1] - x[i]));
        }
    }
    for (i, &xi) in x.iter().enumerate() {
        prop_assert_eq!(d.eval(xi), f[i]);
    }
    for &p in &points {
        let (fv, pv) = (d.eval(p), d.pdf(p));
        prop_assert!(pv >= 0.0 && pv.is_finite());
        if fv > 0.0 {
            prop_assert!(pv > 0.0, "pdf({p}) = 0 where f = {fv}");
            let r = (fv / pv - d.integral()).abs() / d.integral();
            st.eval_pdf_error = st.eval_pdf_error.max(r);
        }
    }
    prop_assert!(st.eval_pdf_error <= 2.0 * EPS);
    for outside in [x[0] - 1.0, x[n - 1] + 1.0, f64::NAN] {
        prop_assert_eq!(d.pdf(outside), 0.0);
    }
    // Sampling.
    for &u in us.iter().chain(EDGE_U.iter()) {
        let (xs, pdf) = d.sample(u);
        prop_assert!(xs.is_finite() && xs >= x[0] && xs <= x[n - 1], "x = {xs}");
        prop_assert!(
            pdf > 0.0 && pdf.is_finite(),
            "pdf {pdf} at {xs} for u = {u}"
        );
        prop_assert_eq!(pdf, d.pdf(xs));
        prop_assert!(d.eval(xs) > 0.0, "sampled a zero of f");
        let (xb, pb) = d.sample_bisection(u);
        prop_assert!(xb == xs && pb == pdf, "guide table and bisection differ");
        if (0.0..1.0).contains(&u) {
            let i = x.partition_point(|&v| v <= xs).saturating_sub(1).min(n - 2);
            let h = x[i + 1] - x[i];
            let scale = EPS * (1.0 + pdf * (xs.abs() + h));
            let r = (d.invert(xs) - u).abs() / scale;
            st.invert_ratio = st.invert_ratio.max(r);
            prop_assert!(
                r <= INVERT_TOLERANCE,
                "invert(sample({u})) = {} (ratio {r})",
                d.invert(xs)
            );
        }
        st.samples += 1;
    }
    Ok(st)
}

proptest! {
    #![proptest_config(config(400))]

    /// pdf ≥ 0, > 0 wherever f > 0, ∫ pdf = 1, eval/pdf = ∫ f, samples never NaN and never
    /// at pdf = 0, guide table = bisection, invert(sample(u)) = u; general tables.
    #[test]
    fn distribution_over_random_tables(
        (x, f) in general_table(),
        us in prop::collection::vec(0.0f64..1.0, 64),
    ) {
        check_1d(&x, &f, &us)?;
    }

    /// The same on tables with a single non-zero segment.
    #[test]
    fn distribution_with_one_nonzero_segment(
        (x, f) in single_segment_table(),
        us in prop::collection::vec(0.0f64..1.0, 64),
    ) {
        check_1d(&x, &f, &us)?;
    }

    /// The same on phase-like tables with a forward spike 10⁻⁴ rad wide.
    #[test]
    fn distribution_with_forward_spike(
        (t, p) in spike_table(),
        us in prop::collection::vec(0.0f64..1.0, 64),
    ) {
        check_1d(&t, &p, &us)?;
    }
}

/// The largest errors over 300 tables of each kind, printed for the record (same checks).
#[test]
fn distribution_measured_errors() {
    let mut runner = TestRunner::new(config(1));
    let us: Vec<f64> = {
        let mut rng = Pcg64Mcg::seed_from_u64(11);
        (0..200).map(|_| rng.random()).collect()
    };
    let kinds: [(&str, BoxedStrategy<Table>); 3] = [
        ("general", general_table().boxed()),
        ("one segment", single_segment_table().boxed()),
        ("forward spike", spike_table().boxed()),
    ];
    for (name, s) in kinds {
        let mut all = Stats1D::default();
        for _ in 0..300 {
            let (x, f) = s.new_tree(&mut runner).unwrap().current();
            all = all.max(check_1d(&x, &f, &us).unwrap());
        }
        eprintln!(
            "{name}: {} samples; max |∫pdf − 1| = {:.2e}; max |eval/pdf − ∫f|/∫f = {:.2e}; \
             max |invert(sample(u)) − u| = {:.2} ε(1 + pdf(|x| + h))",
            all.samples, all.integral_error, all.eval_pdf_error, all.invert_ratio
        );
    }
}

/// The estimator E[x] over samples of a fixed table matches ∫ x f dx / ∫ f dx (exact for
/// the piecewise-linear f) within 4 standard errors.
#[test]
fn distribution_mean_is_unbiased() {
    let x = [0.0, 0.1, 0.5, 0.5001, 2.0, 3.0, 7.0];
    let f = [1.0, 0.0, 0.0, 40.0, 1e-3, 1e-10, 2.0];
    let d = PiecewiseLinear1D::new(&x, &f).unwrap();
    // ∫ x (a + b x) dx per segment, exactly.
    let mut first_moment = 0.0;
    for i in 0..x.len() - 1 {
        let (x0, x1) = (x[i], x[i + 1]);
        let b = (f[i + 1] - f[i]) / (x1 - x0);
        let a = f[i] - b * x0;
        first_moment += a * (x1 * x1 - x0 * x0) / 2.0 + b * (x1.powi(3) - x0.powi(3)) / 3.0;
    }
    let exact = first_moment / d.integral();
    let mut rng = Pcg64Mcg::seed_from_u64(7);
    let n = 1_000_000;
    let (mut s1, mut s2) = (0.0, 0.0);
    for _ in 0..n {
        let (xs, _) = d.sample(rng.random());
        prop_assert_free(xs > 0.1 && xs < 0.5, "sampled the zero segment");
        s1 += xs;
        s2 += xs * xs;
    }
    let mean = s1 / n as f64;
    let se = ((s2 / n as f64 - mean * mean) / n as f64).sqrt();
    let z = (mean - exact) / se;
    eprintln!("E[x]: {mean:.6} vs {exact:.6}, z = {z:.2}");
    assert!(z.abs() < 4.0);
}

fn prop_assert_free(bad: bool, what: &str) {
    assert!(!bad, "{what}");
}

// ---------------------------------------------------------------------------------------
// The phase sampler
// ---------------------------------------------------------------------------------------

#[derive(Debug, Default, Clone, Copy)]
struct StatsPhase {
    /// |M − column.integral()| (the table's own closed form; reported, not asserted).
    normalisation_vs_table: f64,
    /// |M − Q|/Q, Q the GL-16-per-segment integral of the column's interpolant.
    normalisation_vs_quadrature: f64,
    /// |∫ q dθ − 1| (GL-16 per segment).
    integral_error: f64,
    /// max |weight − M| / M.
    weight_error: f64,
    /// max |invert(sample(u)) − u| / (ε (1 + q(θ)(θ + h))).
    invert_ratio: f64,
    /// max |pdf(wi, wo) − sample.pdf| / tolerance ([`pdf_tolerance`]).
    pdf_ratio: f64,
    /// max |angle(wi, wo) − θ|.
    angle_error: f64,
}

impl StatsPhase {
    fn max(self, o: Self) -> Self {
        Self {
            normalisation_vs_table: self.normalisation_vs_table.max(o.normalisation_vs_table),
            normalisation_vs_quadrature: self
                .normalisation_vs_quadrature
                .max(o.normalisation_vs_quadrature),
            integral_error: self.integral_error.max(o.integral_error),
            weight_error: self.weight_error.max(o.weight_error),
            invert_ratio: self.invert_ratio.max(o.invert_ratio),
            pdf_ratio: self.pdf_ratio.max(o.pdf_ratio),
            angle_error: self.angle_error.max(o.angle_error),
        }
    }
}

fn gl(n: usize) -> &'static (Vec<f64>, Vec<f64>) {
    static GL: OnceLock<Vec<(Vec<f64>, Vec<f64>)>> = OnceLock::new();
    &GL.get_or_init(|| (1..=32).map(|k| gauss_legendre(k).unwrap()).collect())[n - 1]
}

/// ∫ₐᵇ g by an n-point Gauss–Legendre rule.
fn gauss(a: f64, b: f64, n: usize, g: impl Fn(f64) -> f64) -> f64 {
    let (nodes, weights) = gl(n);
    let (m, r) = (0.5 * (a + b), 0.5 * (b - a));
    nodes
        .iter()
        .zip(weights)
        .map(|(z, w)| w * g(m + r * z))
        .sum::<f64>()
        * r
}

/// ∫ p dΩ of a column's interpolant by GL-16 on each segment (compensated sum), independent of
/// both the table's and the sampler's closed forms. The nodes are offsets δ ∈ [0, h] from
/// the segment's start, with sin(θᵢ + δ) = sin θᵢ cos δ + cos θᵢ sin δ: a rounded absolute
/// node θ would cost up to 10⁻¹¹ relative near π, where sin θ is small.
fn interpolant_integral(col: &TableColumn) -> f64 {
    let (t, p) = (&col.theta_rad, &col.phase_per_sr);
    let (mut total, mut carry) = (0.0, 0.0);
    for i in 0..t.len() - 1 {
        let h = t[i + 1] - t[i];
        let (s0, c0) = t[i].sin_cos();
        let v = gauss(0.0, h, 16, |d| {
            let s = d / h;
            let (sd, cd) = d.sin_cos();
            2.0 * PI * (p[i] * (1.0 - s) + p[i + 1] * s) * (s0 * cd + c0 * sd)
        });
        let y = v - carry;
        let next = total + y;
        carry = (next - total) - y;
        total = next;
    }
    total
}

/// Directions to test frames with: the poles, near the poles, −0.0, and generic ones.
fn incident_directions() -> Vec<DVec3> {
    vec![
        DVec3::Z,
        DVec3::NEG_Z,
        DVec3::new(1e-9, -1e-9, 1.0).normalize(),
        DVec3::new(-3e-8, 2e-8, -1.0).normalize(),
        DVec3::new(1e-300, 0.0, -1.0),
        DVec3::new(1.0, 0.0, -0.0),
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(0.3, -0.5, 0.8).normalize(),
        DVec3::new(-0.6, 0.0, -0.8),
    ]
}

/// Tolerance of |pdf(wi, wo) − sample.pdf|: the relative rounding of p and M, plus the slope
/// of p times the angle error of a rounded direction (a few ε absolute), over M.
fn pdf_tolerance(s: &PhaseSampler, col: &TableColumn, theta: f64, pdf: f64) -> f64 {
    let t = &col.theta_rad;
    let i = t.partition_point(|&v| v <= theta).clamp(1, t.len() - 1) - 1;
    let slope = ((col.phase_per_sr[i + 1] - col.phase_per_sr[i]) / (t[i + 1] - t[i])).abs();
    1e-12 * pdf + slope * 16.0 * EPS / s.normalisation()
}

fn check_phase(
    theta: &[f64],
    p: &[f64],
    us: &[f64],
    wi: DVec3,
) -> std::result::Result<StatsPhase, TestCaseError> {
    let col = column(theta, p);
    let s = PhaseSampler::new(&col).map_err(|e| TestCaseError::fail(e.to_string()))?;
    let n = theta.len();
    let m = s.normalisation();
    let mut st = StatsPhase {
        normalisation_vs_table: (m - col.integral()).abs(),
        ..StatsPhase::default()
    };
    // M against an independent quadrature of the column's interpolant.
    let quad = interpolant_integral(&col);
    st.normalisation_vs_quadrature = (m - quad).abs() / quad;
    prop_assert!(
        st.normalisation_vs_quadrature < 1e-13,
        "M = {m}, quadrature {quad}"
    );
    let mut total = 0.0;
    for i in 0..n - 1 {
        total += gauss(theta[i], theta[i + 1], 16, |t| s.theta_pdf(t));
    }
    st.integral_error = (total - 1.0).abs();
    prop_assert!(st.integral_error < 1e-12, "∫ q dθ = {total}");
    // The sampler's p is the table's, bit for bit, on and off the grid.
    for i in 0..n - 1 {
        for f in [0.0, 0.3, 0.5] {
            let t = theta[i] + f * (theta[i + 1] - theta[i]);
            prop_assert_eq!(s.phase(t), col.phase(t));
        }
    }
    prop_assert_eq!(s.phase(PI), col.phase(PI));
    let frame = Frame::from_unit(wi);
    for (k, &u) in us.iter().chain(EDGE_U.iter()).enumerate() {
        let (t, q) = s.sample_theta(u);
        prop_assert!(t.is_finite() && (0.0..=PI).contains(&t), "θ = {t}");
        prop_assert!(q > 0.0 && q.is_finite(), "q({t}) = {q} for u = {u}");
        prop_assert_eq!(q, s.theta_pdf(t));
        if (0.0..1.0).contains(&u) {
            let i = theta.partition_point(|&v| v <= t).clamp(1, n - 1) - 1;
            let h = theta[i + 1] - theta[i];
            let r = (s.invert_theta(t) - u).abs() / (EPS * (1.0 + q * (t + h)));
            st.invert_ratio = st.invert_ratio.max(r);
            prop_assert!(
                r <= 64.0,
                "invert_theta(sample_theta({u})) = {}",
                s.invert_theta(t)
            );
        }
        let u2 = us[(k * 7 + 3) % us.len()];
        let d = s.sample(wi, [u, u2]).unwrap();
        prop_assert!(d.wo.is_finite() && (d.wo.length() - 1.0).abs() < 4.0 * EPS);
        prop_assert!(d.pdf > 0.0 && d.pdf.is_finite());
        prop_assert_eq!(d.value, col.phase(t));
        let w = (d.weight - m).abs() / m;
        st.weight_error = st.weight_error.max(w);
        prop_assert!(w <= 2.0 * EPS);
        let angle = scattering_angle(wi, d.wo);
        st.angle_error = st.angle_error.max((angle - t).abs());
        prop_assert!((angle - t).abs() < 16.0 * EPS, "angle {angle} vs θ {t}");
        let back = s.pdf(wi, d.wo);
        let tol = pdf_tolerance(&s, &col, t, d.pdf);
        prop_assert!((back - d.pdf).abs() <= tol, "pdf {back} vs {}", d.pdf);
        st.pdf_ratio = st.pdf_ratio.max((back - d.pdf).abs() / tol);
        prop_assert_eq!(s.eval(wi, d.wo), col.phase(angle));
        // The local coordinates of wo are (sin θ cos φ, sin θ sin φ, cos θ).
        let local = frame.to_local(d.wo);
        prop_assert!((local.z - t.cos()).abs() < 4.0 * EPS);
    }
    Ok(st)
}

proptest! {
    #![proptest_config(config(200))]

    /// Random phase tables: M = ∫ p dΩ, ∫ q dθ = 1, weight = M (= 1 normalised), sampled θ
    /// valid with q > 0, invert(sample) = u, pdf(wi, wo) = sample.pdf, eval = table phase.
    #[test]
    fn phase_sampler_over_random_tables(
        (t, p) in phase_table(),
        us in prop::collection::vec(0.0f64..1.0, 32),
        k in 0usize..9,
    ) {
        check_phase(&t, &p, &us, incident_directions()[k])?;
    }

    /// The same with a forward spike 10⁻⁴ rad wide.
    #[test]
    fn phase_sampler_with_forward_spike(
        (t, p) in spike_table(),
        us in prop::collection::vec(0.0f64..1.0, 32),
        k in 0usize..9,
    ) {
        check_phase(&t, &p, &us, incident_directions()[k])?;
    }
}

/// The largest errors over 300 random and 300 spike tables, printed for the record.
#[test]
fn phase_sampler_measured_errors() {
    let mut runner = TestRunner::new(config(1));
    let mut rng = Pcg64Mcg::seed_from_u64(12);
    let us: Vec<f64> = (0..100).map(|_| rng.random()).collect();
    let kinds: [(&str, BoxedStrategy<Table>); 2] = [
        ("random", phase_table().boxed()),
        ("forward spike", spike_table().boxed()),
    ];
    let dirs = incident_directions();
    for (name, s) in kinds {
        let mut all = StatsPhase::default();
        for j in 0..300 {
            let (t, p) = s.new_tree(&mut runner).unwrap().current();
            all = all.max(check_phase(&t, &p, &us, dirs[j % dirs.len()]).unwrap());
        }
        eprintln!(
            "{name} phase tables: max |M − Q|/Q = {:.2e}; max |M − table integral| = {:.2e}; \
             max |∫q dθ − 1| = {:.2e}; \
             max |weight − M|/M = {:.2e}; max |invert(sample(u)) − u| = {:.2} ε(1 + q(θ + h)); \
             max |pdf(wi, wo) − pdf|/tolerance = {:.2e}; max |angle(wi, wo) − θ| = {:.2e}",
            all.normalisation_vs_quadrature,
            all.normalisation_vs_table,
            all.integral_error,
            all.weight_error,
            all.invert_ratio,
            all.pdf_ratio,
            all.angle_error
        );
    }
}

/// Duff et al. frames are orthonormal and right-handed to rounding at and near the poles.
#[test]
fn frames_are_orthonormal_at_the_poles() {
    let mut worst: f64 = 0.0;
    let mut dirs = incident_directions();
    let mut rng = Pcg64Mcg::seed_from_u64(3);
    for _ in 0..10_000 {
        // Near ±z: |x|, |y| down to 1e-300.
        let e = |r: &mut Pcg64Mcg| {
            let m: f64 = r.random_range(-300.0..-1.0);
            let s = if r.random::<bool>() { 1.0 } else { -1.0 };
            s * 10f64.powf(m)
        };
        let z = if rng.random::<bool>() { 1.0 } else { -1.0 };
        dirs.push(DVec3::new(e(&mut rng), e(&mut rng), z).normalize());
    }
    for n in dirs {
        let f = Frame::from_unit(n);
        let errs = [
            f.s.dot(f.t).abs(),
            f.s.dot(f.n).abs(),
            f.t.dot(f.n).abs(),
            (f.s.length() - 1.0).abs(),
            (f.t.length() - 1.0).abs(),
            (f.s.cross(f.t) - f.n).length(),
        ];
        assert!(
            errs.iter().all(|e| e.is_finite()),
            "NaN in the frame of {n}"
        );
        worst = worst.max(errs.iter().cloned().fold(0.0, f64::max));
    }
    eprintln!("frames: worst orthonormality / handedness error {worst:.2e}");
    assert!(worst < 4.0 * EPS);
}

// ---------------------------------------------------------------------------------------
// The Mie table and unbiasedness
// ---------------------------------------------------------------------------------------

/// a = 500 µm, water (IAPWS, 20 °C), 550 nm, averaged over the sun's disc, tolerance 10⁻³:
/// built once (~0.5 s in release) and shared.
fn mie_table() -> &'static DropletTable {
    static T: OnceLock<DropletTable> = OnceLock::new();
    T.get_or_init(|| {
        table::mie_water_table(500.0, &[550.0], 1e-3, droplet::table::SunProfile::Uniform).unwrap()
    })
}

fn mie_column() -> &'static TableColumn {
    &mie_table().columns[0]
}

fn mie_sampler() -> &'static PhaseSampler {
    static S: OnceLock<PhaseSampler> = OnceLock::new();
    S.get_or_init(|| PhaseSampler::new(mie_column()).unwrap())
}

/// The table's grid nodes strictly inside (a, b), with a and b: the pieces to integrate on.
fn pieces(col: &TableColumn, a: f64, b: f64) -> Vec<f64> {
    let mut v = vec![a];
    v.extend(col.theta_rad.iter().copied().filter(|&t| t > a && t < b));
    v.push(b);
    v
}

/// ∫ₐᵇ g on the table's pieces, each by n-point Gauss–Legendre after
/// θ = a + (b − a)(1 − cos πs)/2.
fn integrate_pieces(col: &TableColumn, a: f64, b: f64, n: usize, g: impl Fn(f64) -> f64) -> f64 {
    pieces(col, a, b)
        .windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            gauss(0.0, 1.0, n, |s| {
                let t = a + (b - a) * (1.0 - (PI * s).cos()) / 2.0;
                g(t) * (b - a) * PI * (PI * s).sin() / 2.0
            })
        })
        .sum()
}

/// ∫ p h dΩ for h = the indicator of the cone of half-angle α around the direction at angle
/// c from wi: ∫ p(θ) sin θ Φ(θ) dθ over [c − α, c + α], Φ = 2 acos((cos α − cos θ cos c) /
/// (sin θ sin c)) the azimuthal width inside the cone.
fn cone_integral(col: &TableColumn, p: &dyn Fn(f64) -> f64, c: f64, alpha: f64, n: usize) -> f64 {
    let phi = |t: f64| {
        let x = (alpha.cos() - t.cos() * c.cos()) / (t.sin() * c.sin());
        2.0 * x.clamp(-1.0, 1.0).acos()
    };
    integrate_pieces(col, c - alpha, c + alpha, n, |t| p(t) * t.sin() * phi(t))
}

/// ∫ p h dΩ for h(cos θ) over [a, b] in θ.
fn symmetric_integral(
    col: &TableColumn,
    p: &dyn Fn(f64) -> f64,
    a: f64,
    b: f64,
    n: usize,
    h: &dyn Fn(f64) -> f64,
) -> f64 {
    integrate_pieces(col, a, b, n, |t| p(t) * h(t.cos()) * 2.0 * PI * t.sin())
}

/// Mean and standard error of h(wo) · weight over n samples.
fn estimate(
    sampler: &dyn DirectionSampler,
    wi: DVec3,
    h: &dyn Fn(DVec3) -> f64,
    n: usize,
    seed: u64,
) -> (f64, f64) {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let (mut s1, mut s2) = (0.0, 0.0);
    for _ in 0..n {
        let d = sampler.sample(wi, [rng.random(), rng.random()]).unwrap();
        let y = h(d.wo) * d.weight;
        s1 += y;
        s2 += y * y;
    }
    let mean = s1 / n as f64;
    (
        mean,
        ((s2 / n as f64 - mean * mean).max(0.0) / n as f64).sqrt(),
    )
}

fn assert_unbiased(what: &str, (mean, se): (f64, f64), exact: f64) {
    let z = (mean - exact) / se;
    eprintln!("{what}: estimate {mean:.6e} ± {se:.2e} vs quadrature {exact:.6e} (z = {z:+.2})");
    assert!(z.abs() < 4.0, "{what}: z = {z}");
}

/// The primary bow: the largest p of the table between 135° and 142°.
fn bow_angle(col: &TableColumn) -> f64 {
    let (lo, hi) = (135f64.to_radians(), 142f64.to_radians());
    let mut best = (0.0, 0.0);
    for (t, p) in col.theta_rad.iter().zip(&col.phase_per_sr) {
        if *t > lo && *t < hi && *p > best.1 {
            best = (*t, *p);
        }
    }
    best.0
}

fn wi_generic() -> DVec3 {
    DVec3::new(0.3, -0.5, 0.8).normalize()
}

/// The Mie table: weight = M (the interpolant's ∫ p dΩ) to rounding at 10⁵ samples, M = 1
/// to the table's own normalisation, pdf(wi, wo) = sample.pdf, eval = the table's p.
#[test]
fn mie_table_weights_are_one() {
    let col = mie_column();
    let s = mie_sampler();
    let wi = wi_generic();
    let mut rng = Pcg64Mcg::seed_from_u64(21);
    let (mut worst_w, mut worst_wm, mut worst_pdf, mut worst_eval) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for _ in 0..100_000 {
        let d = s.sample(wi, [rng.random(), rng.random()]).unwrap();
        worst_w = worst_w.max((d.weight - 1.0).abs());
        worst_wm = worst_wm.max((d.weight - s.normalisation()).abs() / s.normalisation());
        let theta = scattering_angle(wi, d.wo);
        let back = s.pdf(wi, d.wo);
        assert!((back - d.pdf).abs() <= pdf_tolerance(s, col, theta, d.pdf));
        worst_pdf = worst_pdf.max((back - d.pdf).abs() / d.pdf);
        assert_eq!(s.eval(wi, d.wo), col.phase(theta));
        worst_eval = worst_eval.max((d.value - col.phase(theta)).abs() / d.value);
    }
    let quad = interpolant_integral(col);
    eprintln!(
        "Mie 500 µm, {} points: M − 1 = {:.2e}, quadrature Q − 1 = {:.2e}, table integral − 1 = \
         {:.2e}; max |weight − M|/M = {worst_wm:.2e}, max |weight − 1| = {worst_w:.2e}; \
         max |pdf(wi, wo) − pdf|/pdf = {worst_pdf:.2e}; max |value − p(angle(wi, wo))|/value = \
         {worst_eval:.2e}",
        col.theta_rad.len(),
        s.normalisation() - 1.0,
        quad - 1.0,
        col.integral() - 1.0,
    );
    // weight = M at every sample, to rounding; M is the true ∫ p dΩ of the interpolant
    // (against quadrature), and `table::build` normalises the table with its own closed-form
    // integral, so weight = f/pdf = 1 to rounding for the sampled wavelength.
    assert!(worst_wm <= 2.0 * EPS);
    assert!((s.normalisation() - quad).abs() < 1e-13);
    assert!(worst_w < 1e-13, "max |weight − 1| = {worst_w:e}");
}

/// The quadrature itself: a constant p gives the cone's solid angle exactly, and 12 vs 24
/// points agree on the Mie table.
#[test]
fn cone_quadrature_is_accurate() {
    let col = mie_column();
    let iso = |_t: f64| 1.0 / (4.0 * PI);
    let alpha = 2f64.to_radians();
    let c = bow_angle(col);
    let got = cone_integral(col, &iso, c, alpha, 24);
    let exact = (1.0 - alpha.cos()) / 2.0;
    let p = |t: f64| col.phase(t);
    let (a24, a12) = (
        cone_integral(col, &p, c, alpha, 24),
        cone_integral(col, &p, c, alpha, 12),
    );
    eprintln!(
        "cone quadrature: constant p {:.2e} relative; Mie 12 vs 24 points {:.2e} relative",
        (got - exact).abs() / exact,
        (a12 - a24).abs() / a24
    );
    assert!((got - exact).abs() < 1e-12 * exact);
    assert!((a12 - a24).abs() < 1e-9 * a24);
}

/// A cone of half-angle 2° around the primary bow (Θ ≈ 138°): the importance and the naive
/// estimators agree with quadrature within 4 standard errors.
///
/// Only ~10⁻⁴ of the phase function's samples land in the cone, so plain sampling would need
/// ~10⁹ samples to see a 1 % error of the pdf there. Instead the random numbers are confined
/// to the window that maps onto the cone's θ band [c − α, c + α] and azimuth range
/// |φ| ≤ asin(sin α / sin c) (u₁ between the sampler's CDF at the band's ends, by
/// `invert_theta` or 1 − cos θ = 2u₁ for the uniform sampler; u₂ within ±φ_max/(2π) around 0):
/// the estimate is (window probability) × mean of h · weight. ~78 % of the window is inside
/// the cone, so 10⁶ samples give a relative standard error of 3.5·10⁻⁴ (importance) and
/// 1.1·10⁻³ (uniform, whose weight 4π p varies), and a pdf 1 % off in the cone (weights 1 %
/// off, or draws not following the claimed density) is 9–28 σ away; the test requires
/// the standard error to be below 1 %/4.
#[test]
fn bow_cone_is_unbiased() {
    let col = mie_column();
    let wi = wi_generic();
    let c = bow_angle(col);
    assert!(
        (c.to_degrees() - 138.0).abs() < 2.0,
        "bow at {}°",
        c.to_degrees()
    );
    let alpha = 2f64.to_radians();
    let frame = Frame::from_unit(wi);
    let centre = wi * c.cos() + frame.s * c.sin();
    let h = move |wo: DVec3| f64::from(scattering_angle(centre, wo) < alpha);
    let exact = cone_integral(col, &|t| col.phase(t), c, alpha, 24);
    eprintln!("bow at {:.3}°", c.to_degrees());
    let phi_max = (alpha.sin() / c.sin()).asin();
    let s = mie_sampler();
    let band = [s.invert_theta(c - alpha), s.invert_theta(c + alpha)];
    let (mean, se) = estimate_in_window(s, wi, &h, band, phi_max, 1_000_000, 31);
    assert!(
        se < 2.5e-3 * mean,
        "{se} vs {mean}: a 1 % error would be < 4 σ"
    );
    assert_unbiased(
        "bow cone, importance (10⁶ in the window)",
        (mean, se),
        exact,
    );
    let cdf = |t: f64| (1.0 - t.cos()) / 2.0;
    let band = [cdf(c - alpha), cdf(c + alpha)];
    let uniform = UniformSphere::new(col);
    let (mean, se) = estimate_in_window(&uniform, wi, &h, band, phi_max, 1_000_000, 32);
    assert!(
        se < 2.5e-3 * mean,
        "{se} vs {mean}: a 1 % error would be < 4 σ"
    );
    assert_unbiased("bow cone, uniform (10⁶ in the window)", (mean, se), exact);
}

/// Mean and standard error of ∫ h · weight over the samples whose u₁ ∈ `band` and
/// φ = 2π u₂ ∈ [−φ_max, φ_max]: P(window) × the mean over n samples drawn in it.
fn estimate_in_window(
    sampler: &dyn DirectionSampler,
    wi: DVec3,
    h: &dyn Fn(DVec3) -> f64,
    band: [f64; 2],
    phi_max: f64,
    n: usize,
    seed: u64,
) -> (f64, f64) {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let width = phi_max / PI;
    let prob = (band[1] - band[0]) * width;
    let (mut s1, mut s2) = (0.0, 0.0);
    for _ in 0..n {
        let u1 = band[0] + (band[1] - band[0]) * rng.random::<f64>();
        let u2 = (width * (rng.random::<f64>() - 0.5)).rem_euclid(1.0);
        let d = sampler.sample(wi, [u1, u2]).unwrap();
        let y = h(d.wo) * d.weight * prob;
        s1 += y;
        s2 += y * y;
    }
    let mean = s1 / n as f64;
    (
        mean,
        ((s2 / n as f64 - mean * mean).max(0.0) / n as f64).sqrt(),
    )
}

/// A cone of 1° around the forward direction (the diffraction peak).
#[test]
fn forward_cone_is_unbiased() {
    let col = mie_column();
    let wi = DVec3::new(-0.6, 0.0, -0.8);
    let alpha = 1f64.to_radians();
    let h = move |wo: DVec3| f64::from(scattering_angle(wi, wo) < alpha);
    let exact = symmetric_integral(col, &|t| col.phase(t), 0.0, alpha, 24, &|_| 1.0);
    assert_unbiased(
        "forward 1° cone, importance (10⁶)",
        estimate(mie_sampler(), wi, &h, 1_000_000, 41),
        exact,
    );
    assert_unbiased(
        "forward 1° cone, uniform (4·10⁶)",
        estimate(&UniformSphere::new(col), wi, &h, 4_000_000, 42),
        exact,
    );
}

/// A smooth polynomial h = 0.3 + μ² − 0.5 μ³ + 0.2 μ⁵ in μ = cos θ over the sphere.
#[test]
fn polynomial_is_unbiased() {
    let col = mie_column();
    let wi = DVec3::Z;
    let poly = |mu: f64| 0.3 + mu * mu - 0.5 * mu.powi(3) + 0.2 * mu.powi(5);
    let h = move |wo: DVec3| poly(wi.dot(wo));
    let exact = symmetric_integral(col, &|t| col.phase(t), 0.0, PI, 24, &poly);
    assert_unbiased(
        "polynomial, importance (10⁶)",
        estimate(mie_sampler(), wi, &h, 1_000_000, 51),
        exact,
    );
    assert_unbiased(
        "polynomial, uniform (4·10⁶)",
        estimate(&UniformSphere::new(col), wi, &h, 4_000_000, 52),
        exact,
    );
}

/// `for_table` gives one sampler per column, each exactly normalised.
#[test]
fn one_sampler_per_column() {
    let t = mie_table();
    let all = PhaseSampler::for_table(t).unwrap();
    assert_eq!(all.len(), t.columns.len());
    for (s, c) in all.iter().zip(&t.columns) {
        assert_eq!(s.wavelength_nm(), c.wavelength_nm);
        assert_eq!(s, mie_sampler());
    }
}

// ---------------------------------------------------------------------------------------
// Henyey–Greenstein and the uniform sphere
// ---------------------------------------------------------------------------------------

/// ∫ p dΩ = 1 and ⟨cos θ⟩ = g by quadrature in m = 1 − cos θ (pieces log-spaced toward the
/// peak); sampled ⟨cos θ⟩ = g and ⟨cos² θ⟩ = (1 + 2g²)/3 within 4 SE; weight = 1; pdf(wi, wo)
/// = sample.pdf; g > 0 scatters forward.
#[test]
fn henyey_greenstein_is_exact() {
    let wi = wi_generic();
    for (k, g) in [-0.9, -0.5, 0.0, 0.3, 0.9, 0.999].into_iter().enumerate() {
        let hg = HenyeyGreenstein::new(g).unwrap();
        let mut edges = vec![0.0];
        edges.extend((-14..0).map(|e| 10f64.powi(e)));
        edges.extend((-14..0).rev().map(|e| 2.0 - 10f64.powi(e)));
        edges.push(2.0);
        let (mut norm, mut mean) = (0.0, 0.0);
        for w in edges.windows(2) {
            norm += gauss(w[0], w[1], 32, |m| 2.0 * PI * hg.phase_one_minus_cos(m));
            mean += gauss(w[0], w[1], 32, |m| {
                2.0 * PI * hg.phase_one_minus_cos(m) * (1.0 - m)
            });
        }
        assert!((norm - 1.0).abs() < 1e-12, "g = {g}: ∫ p dΩ = {norm}");
        assert!((mean - g).abs() < 1e-12, "g = {g}: ⟨cos θ⟩ = {mean}");
        let mut rng = Pcg64Mcg::seed_from_u64(60 + k as u64);
        let n = 200_000;
        let (mut s1, mut s2, mut q1, mut q2) = (0.0, 0.0, 0.0, 0.0);
        let mut worst_pdf: f64 = 0.0;
        for _ in 0..n {
            let d = hg.sample(wi, [rng.random(), rng.random()]).unwrap();
            assert_eq!(d.weight, 1.0);
            assert_eq!(d.pdf, d.value);
            let back = hg.pdf(wi, d.wo);
            worst_pdf = worst_pdf.max((back - d.pdf).abs() / d.pdf);
            let mu = wi.dot(d.wo);
            s1 += mu;
            s2 += mu * mu;
            q1 += mu * mu;
            q2 += mu.powi(4);
        }
        let nf = n as f64;
        let (m1, m2) = (s1 / nf, q1 / nf);
        let se1 = ((s2 / nf - m1 * m1) / nf).sqrt();
        let se2 = ((q2 / nf - m2 * m2) / nf).sqrt();
        let (z1, z2) = ((m1 - g) / se1, (m2 - (1.0 + 2.0 * g * g) / 3.0) / se2);
        eprintln!(
            "HG g = {g}: ∫p − 1 = {:.1e}, ⟨μ⟩ − g = {:.1e} (quadrature); sampled z(⟨μ⟩) = {z1:+.2}, \
             z(⟨μ²⟩) = {z2:+.2}; max |pdf(wi, wo) − pdf|/pdf = {worst_pdf:.1e}",
            norm - 1.0,
            mean - g
        );
        assert!(z1.abs() < 4.0 && z2.abs() < 4.0);
        assert!(worst_pdf < 1e-9);
        if g > 0.0 {
            assert!(m1 > 0.0, "g > 0 must scatter forward");
        }
        for j in 0..=1000 {
            let u = j as f64 / 1000.0;
            let m = hg.sample_one_minus_cos(u);
            assert!((hg.invert_one_minus_cos(m) - u).abs() < 1e-12);
        }
    }
}

/// The naive sampler estimates ⟨cos θ⟩ = g of HG without bias, and ∫ 1 dΩ = 1 of the isotropic
/// function with zero variance.
#[test]
fn uniform_sphere_is_unbiased() {
    let wi = DVec3::new(0.0, 0.0, -1.0);
    let hg = HenyeyGreenstein::new(0.6).unwrap();
    let u = UniformSphere::new(hg);
    assert_eq!(u.pdf(wi, DVec3::X), 1.0 / (4.0 * PI));
    assert_unbiased(
        "HG g = 0.6 ⟨μ⟩, uniform (10⁶)",
        estimate(&u, wi, &|wo| wi.dot(wo), 1_000_000, 71),
        0.6,
    );
    let iso = UniformSphere::new(Isotropic);
    let mut rng = Pcg64Mcg::seed_from_u64(72);
    for _ in 0..1000 {
        let d = iso.sample(wi, [rng.random(), rng.random()]).unwrap();
        assert!((d.weight - 1.0).abs() < 4.0 * EPS);
        assert!((d.wo.length() - 1.0).abs() < 4.0 * EPS);
        assert_eq!(iso.phase_function().phase(0.3), 1.0 / (4.0 * PI));
    }
}

// ---------------------------------------------------------------------------------------
// Bad input
// ---------------------------------------------------------------------------------------

fn message(r: Result<PiecewiseLinear1D>) -> String {
    match r {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted bad input"),
    }
}

#[test]
fn bad_input_is_an_error() {
    let x = [0.0, 1.0, 2.0];
    let cases: [(&[f64], &[f64], &str); 10] = [
        (&x, &[1.0, 1.0], "3 points but 2 values"),
        (&[0.0], &[1.0], "at least 2 points"),
        (&[], &[], "at least 2 points"),
        (
            &[0.0, 1.0, 1.0],
            &[1.0; 3],
            "x[2] = 1 is not above x[1] = 1",
        ),
        (
            &[0.0, 2.0, 1.0],
            &[1.0; 3],
            "x[2] = 1 is not above x[1] = 2",
        ),
        (&[0.0, f64::NAN, 1.0], &[1.0; 3], "x[1] = NaN"),
        (
            &x,
            &[1.0, -1.0, 1.0],
            "f[1] = -1 is outside the valid range [0, inf)",
        ),
        (&x, &[1.0, f64::NAN, 1.0], "f[1] = NaN"),
        (&x, &[0.0, 0.0, 0.0], "zero everywhere"),
        (&[0.0, 1e300, 2e300], &[1e300; 3], "overflows"),
    ];
    for (x, f, want) in cases {
        let m = message(PiecewiseLinear1D::new(x, f));
        assert!(m.contains(want), "{m:?} lacks {want:?}");
    }
    assert!(message(PiecewiseLinear1D::new(&x, &[1.0, f64::INFINITY, 1.0])).contains("f[1] = inf"));

    // Henyey–Greenstein: g ∈ (−1, 1).
    for g in [1.0, -1.0, 1.5, f64::NAN] {
        match HenyeyGreenstein::new(g) {
            Err(Error::OutOfRange { name: "g", .. }) => {}
            other => panic!("g = {g}: {other:?}"),
        }
    }
    assert_eq!(
        HenyeyGreenstein::new(1.0).unwrap_err().to_string(),
        "g = 1 is outside the valid range (-1, 1)"
    );

    // Phase sampler: a column that fails validation, and one that is zero everywhere.
    let pi = PI;
    let mut col = column(&[0.0, 1.0, pi], &[1.0, 1.0, 1.0]);
    col.theta_rad[2] = 3.0;
    assert!(PhaseSampler::new(&col).is_err());
    let mut zero = column(&[0.0, 1.0, pi], &[1.0, 1.0, 1.0]);
    zero.phase_per_sr = vec![0.0; 3];
    let e = PhaseSampler::new(&zero).unwrap_err().to_string();
    assert!(e.contains("zero everywhere"), "{e}");
    let mut neg = zero.clone();
    neg.phase_per_sr[1] = -1.0;
    assert!(PhaseSampler::new(&neg).is_err());
    let empty = DropletTable {
        model: "mie".into(),
        radius_um: 1.0,
        distribution: "mono".into(),
        tolerance: 1e-3,
        sun: Default::default(),
        interpolation: Default::default(),
        provenance: None,
        columns: vec![],
    };
    assert!(PhaseSampler::for_table(&empty).is_err());
}

/// A direction that is zero or not finite: no sample, pdf and eval 0, no panic; uniform
/// numbers outside [0, 1) are clamped.
#[test]
fn bad_directions_and_numbers_do_not_panic() {
    let col = column(&[0.0, 1.0, PI], &[1.0, 2.0, 0.0]);
    let s = PhaseSampler::new(&col).unwrap();
    let hg = HenyeyGreenstein::new(0.5).unwrap();
    let uni = UniformSphere::new(&col);
    let samplers: [&dyn DirectionSampler; 3] = [&s, &hg, &uni];
    for sampler in samplers {
        for bad in [DVec3::ZERO, DVec3::NAN, DVec3::new(f64::INFINITY, 0.0, 0.0)] {
            assert!(sampler.sample(bad, [0.5, 0.5]).is_none());
            assert_eq!(sampler.pdf(bad, DVec3::Z), 0.0);
            assert_eq!(sampler.eval(DVec3::Z, bad), 0.0);
        }
        // A non-unit wi is normalised.
        let d = sampler
            .sample(DVec3::new(0.0, 0.0, 5.0), [0.5, 0.5])
            .unwrap();
        assert!((d.wo.length() - 1.0).abs() < 4.0 * EPS);
        for u in EDGE_U {
            for v in EDGE_U {
                let d = sampler.sample(DVec3::Y, [u, v]).unwrap();
                assert!(d.wo.is_finite() && d.pdf > 0.0 && d.weight.is_finite());
            }
        }
    }
}
