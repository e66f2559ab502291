//! The Debye series (src/scatter/debye.rs) against Lorenz–Mie, against the formula sheet's
//! Debye values (§4.4 single values and §3.5 p = 2 peaks, computed there by an independent
//! Python implementation checked against miepython), and for its own identities: the orders
//! sum to the Mie coefficients, per-wave energy is conserved for a real index, the truncation
//! has converged, nothing is NaN over the domain, and bad input is an error.
//!
//! Each test prints what it measured (`cargo test --release --test debye -- --nocapture`).

use droplet::scatter::debye::{self, Debye, DebyeSeries, MAX_ORDER};
use droplet::scatter::mie::{Mie, default_terms};
use droplet::scatter::model::{Droplet, ScatteringModel};
use droplet::{Error, size_parameter};
use num_complex::Complex64;

fn c(re: f64, im: f64) -> Complex64 {
    Complex64::new(re, im)
}

/// The 20 angles of the amplitude checks, in degrees.
const ANGLES_DEG: [f64; 20] = [
    0.0, 1.0, 2.0, 5.0, 10.0, 20.0, 30.0, 45.0, 60.0, 90.0, 120.0, 130.0, 137.0, 138.0, 140.0,
    150.0, 165.0, 175.0, 179.0, 180.0,
];

fn radians(deg: &[f64]) -> Vec<f64> {
    deg.iter().map(|d| d.to_radians()).collect()
}

/// Σ_{p≤P} S_p + S_remainder, each order summed over the angles separately (not the summed
/// coefficients), against Mie on the same partial waves, at x = 1000: relative 1e-9.
///
/// Why 1e-9: the coefficients agree to ~1e-13 (next test) and the kernel's rounding is
/// ~1e-16 of Σ|terms|, which at the backward angles, where |S| is ~1e-3 of the forward
/// peak, is still ~1e-12 of |S|. 1e-9 leaves three decades of margin and would catch any
/// formula error (a wrong sign or factor in one order changes S at the 1e-2 level).
#[test]
fn orders_plus_remainder_sum_to_mie_amplitudes() {
    let theta = radians(&ANGLES_DEG);
    for m in [c(1.333, 0.0), c(1.333, 1e-3), c(1.5, 0.1)] {
        for p_max in [0, 3, 10] {
            let x = 1000.0;
            // The series' own N, or fewer if Mie's χₙ(x) leaves the floating-point range
            // first (Mie then keeps fewer terms; the dropped waves are ~1e-300).
            let n_debye = DebyeSeries::new(x, m, p_max).unwrap().terms();
            let mut mie = Mie::new().with_terms(n_debye).unwrap();
            let sol = mie.solve(x, m).unwrap();
            let n = sol.terms();
            let series = DebyeSeries::with_terms(x, m, p_max, n).unwrap();
            let mut s1_mie = vec![c(0.0, 0.0); theta.len()];
            let mut s2_mie = s1_mie.clone();
            sol.amplitudes(&theta, &mut s1_mie, &mut s2_mie).unwrap();

            let mut s1 = vec![c(0.0, 0.0); theta.len()];
            let mut s2 = s1.clone();
            let mut add = |a: &[Complex64], b: &[Complex64]| {
                let (t1, t2) = debye::amplitudes(a, b, &theta).unwrap();
                for k in 0..theta.len() {
                    s1[k] += t1[k];
                    s2[k] += t2[k];
                }
            };
            for p in 0..=p_max {
                let (a, b) = series.coefficients(p).unwrap();
                add(&a, &b);
            }
            let (ra, rb) = series.remainder();
            add(&ra, &rb);
            let mut worst: f64 = 0.0;
            for k in 0..theta.len() {
                let e1 = (s1[k] - s1_mie[k]).norm() / s1_mie[k].norm();
                let e2 = (s2[k] - s2_mie[k]).norm() / s2_mie[k].norm();
                worst = worst.max(e1).max(e2);
                assert!(
                    e1 < 1e-9 && e2 < 1e-9,
                    "m = {m}, P = {p_max}, θ = {}°: rel. errors {e1:e}, {e2:e}",
                    ANGLES_DEG[k]
                );
            }
            println!(
                "x = {x}, m = {m}, P = {p_max}, N = {n}: max rel |ΣS_p − S_mie| = {worst:.1e}"
            );
        }
    }
}

/// Σ_{p≤P} a⁽ᵖ⁾ₙ + remainderₙ = aₙ of `Mie::solve` (Wiscombe's N, the Mie default) for
/// every n, over sizes, indices (transparent, weakly and strongly absorbing, Re m < 1, m = 1)
/// and P.
///
/// Tolerance: absolute 1e-12 on coefficients of modulus ≤ 1 for x ≤ 1e4, 3e-12 at x = 2e4.
/// Both solvers accumulate rounding over ~x recurrence steps; against a 60-digit mpmath
/// evaluation (same rounded y = mx) the Mie solver itself is off by ~4e-13 at x = 2e4, and
/// the Debye factors add the upward recurrence of ξₙ(mx), which Mie does not need.
#[test]
fn orders_plus_remainder_sum_to_mie_coefficients() {
    let ms = [
        c(1.333, 0.0),
        c(1.333, 1e-3),
        c(1.5, 0.1),
        c(1.2, 1.0),
        c(2.5, 0.0),
        c(0.75, 0.0),
        c(1.0, 0.0),
    ];
    for x in [0.1, 1.0, 10.0, 100.0, 1000.0, 1e4, 2e4] {
        for m in ms {
            let mut mie = Mie::new();
            let sol = mie.solve(x, m).unwrap();
            let n = sol.terms();
            let tol = if x > 1e4 { 3e-12 } else { 1e-12 };
            let mut worst: f64 = 0.0;
            for p_max in [0, 2, 20] {
                let series = DebyeSeries::with_terms(x, m, p_max, n).unwrap();
                let mut sa = vec![c(0.0, 0.0); n];
                let mut sb = sa.clone();
                for p in 0..=p_max {
                    let (a, b) = series.coefficients(p).unwrap();
                    for k in 0..n {
                        sa[k] += a[k];
                        sb[k] += b[k];
                    }
                }
                let (ra, rb) = series.remainder();
                for k in 0..n {
                    let ea = (sa[k] + ra[k] - sol.a()[k]).norm();
                    let eb = (sb[k] + rb[k] - sol.b()[k]).norm();
                    worst = worst.max(ea).max(eb);
                    assert!(
                        ea < tol && eb < tol,
                        "x = {x}, m = {m}, P = {p_max}, n = {}: |Δa| = {ea:e}, |Δb| = {eb:e}",
                        k + 1
                    );
                }
            }
            if x >= 1000.0 || m == c(1.333, 0.0) {
                println!("x = {x}, m = {m}: max |Σ a_p − a_mie| = {worst:.1e}");
            }
        }
    }
}

/// Half a unit in the last printed digit of a number as printed ("7.08e-5" → 5e-8).
fn half_unit(printed: &str) -> f64 {
    let (mant, exp) = printed.split_once('e').unwrap_or((printed, "0"));
    let exp: i32 = exp.parse().unwrap();
    let decimals = mant.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
    0.5 * 10f64.powi(exp - decimals)
}

/// Formula sheet §4.4, x = 1000, m = 1.333: the |S_p|²/x² values by order, to their printed
/// digits (half a unit in the last digit, plus 1e-12 relative for rounding). The sheet's
/// "~0" entries are not checked.
///
/// One entry is allowed a whole unit: p = 0 ⊥ at 139°, printed 6.181e-3. This code gives
/// 6.1804568e-3, and so does a 50-digit mpmath evaluation straight from Hovenac & Lock's
/// definitions (`high_precision_oracle` below, 6.180456766578e-3), which rounds to 6.180e-3:
/// the sheet's last digit is off by 0.54 of a unit there, while its 27 other entries agree.
#[test]
fn formula_sheet_4_4_values() {
    let x = 1000.0;
    let m = c(1.333, 0.0);
    // (p, polarisation: 1 = ⊥ = |S1|², 2 = ∥, angle°, printed value)
    let cases: &[(u32, u8, f64, &str)] = &[
        (0, 1, 30.0, "7.910e-2"),
        (0, 1, 90.0, "1.3247e-2"),
        (0, 1, 137.0, "6.302e-3"),
        (0, 1, 138.0, "6.240e-3"),
        (0, 1, 139.0, "6.181e-3"),
        (0, 1, 140.0, "6.123e-3"),
        (0, 1, 141.0, "6.067e-3"),
        (0, 1, 150.0, "5.647e-3"),
        (0, 1, 180.0, "5.093e-3"),
        (1, 1, 30.0, "1.0376"),
        (1, 1, 90.0, "7.08e-5"),
        (2, 1, 137.0, "5.2309e-2"),
        (2, 1, 138.0, "0.34745"),
        (2, 1, 139.0, "0.68367"),
        (2, 1, 140.0, "4.1614e-2"),
        (2, 1, 141.0, "0.39897"),
        (2, 1, 150.0, "4.03e-4"),
        (2, 1, 180.0, "7.444e-3"),
        (2, 2, 137.0, "5.471e-3"),
        (2, 2, 138.0, "2.2414e-2"),
        (2, 2, 139.0, "2.9872e-2"),
        (2, 2, 140.0, "5.5325e-2"),
        (2, 2, 141.0, "2.0752e-2"),
        (2, 2, 150.0, "9.418e-2"),
        (2, 2, 180.0, "7.444e-3"),
        (3, 1, 30.0, "7.55e-5"),
        (3, 1, 90.0, "3.55e-4"),
        (3, 1, 137.0, "6.5e-8"),
    ];
    for p in 0..=3 {
        let model = Debye::new(p).unwrap();
        let mine: Vec<_> = cases.iter().filter(|c| c.0 == p).collect();
        let theta: Vec<f64> = mine.iter().map(|c| c.2.to_radians()).collect();
        let (s1, s2) = model.amplitudes(x, m, &theta).unwrap();
        for (k, &&(_, pol, deg, printed)) in mine.iter().enumerate() {
            let got = if pol == 1 { s1[k] } else { s2[k] }.norm_sqr() / (x * x);
            let want: f64 = printed.parse().unwrap();
            let units = if (p, pol, deg) == (0, 1, 139.0) {
                2.0
            } else {
                1.0
            };
            let tol = units * half_unit(printed) + 1e-12 * want;
            println!(
                "p = {p} {} {deg:5}°: {got:.6e} vs {printed} (|Δ| = {:.1e}, allowed {tol:.1e})",
                if pol == 1 { "⊥" } else { "∥" },
                (got - want).abs()
            );
            assert!(
                (got - want).abs() <= tol,
                "p = {p}, pol {pol}, {deg}°: {got:e} vs {printed}"
            );
        }
    }
}

/// Local maxima of a sampled function, in order: (angle°, value), each refined by the
/// parabola through its grid point and the two neighbours.
fn maxima(lo_deg: f64, step_deg: f64, v: &[f64]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for i in 1..v.len() - 1 {
        let (a, b, cc) = (v[i - 1], v[i], v[i + 1]);
        if b > a && b >= cc {
            let denom = a - 2.0 * b + cc;
            let shift = if denom != 0.0 {
                0.5 * (a - cc) / denom
            } else {
                0.0
            };
            out.push((
                lo_deg + (i as f64 + shift) * step_deg,
                b - 0.25 * (a - cc) * shift,
            ));
        }
    }
    out
}

/// The p = 2 intensities ⊥, ∥ on the grid lo, lo + step, …, hi (degrees).
fn p2_grid(x: f64, n: f64, lo: f64, hi: f64, step: f64) -> (Vec<f64>, Vec<f64>) {
    let count = ((hi - lo) / step).round() as usize + 1;
    let theta: Vec<f64> = (0..count)
        .map(|i| (lo + i as f64 * step).to_radians())
        .collect();
    let (s1, s2) = Debye::new(2)
        .unwrap()
        .amplitudes(x, c(n, 0.0), &theta)
        .unwrap();
    let x2 = x * x;
    (
        s1.iter().map(|s| s.norm_sqr() / x2).collect(),
        s2.iter().map(|s| s.norm_sqr() / x2).collect(),
    )
}

/// One row of §3.5: the first three p = 2 maxima (angle°, value) of a polarisation.
struct PeakRow {
    what: &'static str,
    angles: [&'static str; 3],
    values: Option<[&'static str; 3]>,
}

/// Checks the first three maxima in the window against a row: angles to half a unit of
/// their last printed digit plus one grid step; values to 1% (the sheet prints three digits;
/// 1% also absorbs the parabolic peak refinement).
fn check_peaks(found: &[(f64, f64)], row: &PeakRow, step: f64) {
    assert!(
        found.len() >= 3,
        "{}: only {} maxima",
        row.what,
        found.len()
    );
    for k in 0..3 {
        let want: f64 = row.angles[k].parse().unwrap();
        let tol = half_unit(row.angles[k]) + step;
        let (got, val) = found[k];
        let mut line = format!(
            "{} max {}: {got:.4}° vs {} (|Δ| = {:.4}°, allowed {tol})",
            row.what,
            k + 1,
            row.angles[k],
            (got - want).abs()
        );
        assert!((got - want).abs() <= tol, "{line}");
        if let Some(values) = row.values {
            let v: f64 = values[k].parse().unwrap();
            let rel = (val - v).abs() / v;
            line += &format!(", value {val:.4} vs {} ({:.2}%)", values[k], 100.0 * rel);
            assert!(rel <= 0.01, "{line}");
        }
        println!("{line}");
    }
}

/// Formula sheet §3.5: the Debye p = 2 maxima for a = 10 µm … 1 mm at 550 nm,
/// n = 1.334683, both polarisations. Grid steps: 0.005° for the rows printed to 0.01°,
/// 0.001° for those printed to 0.001°, over a window that holds the first three maxima.
#[test]
fn formula_sheet_3_5_rainbow_peaks() {
    let n = 1.334683;
    let rows: &[(f64, f64, f64, f64, PeakRow, PeakRow)] = &[
        (
            10.0,
            137.0,
            160.0,
            0.005,
            PeakRow {
                what: "a = 10 µm ⊥",
                angles: ["142.24", "150.74", "156.71"],
                values: Some(["0.329", "0.167", "0.123"]),
            },
            PeakRow {
                what: "a = 10 µm ∥",
                angles: ["138.06", "139.43", "140.79"],
                values: None,
            },
        ),
        (
            50.0,
            137.0,
            150.0,
            0.005,
            PeakRow {
                what: "a = 50 µm ⊥",
                angles: ["139.57", "142.67", "144.82"],
                values: Some(["0.575", "0.327", "0.252"]),
            },
            PeakRow {
                what: "a = 50 µm ∥",
                angles: ["139.01", "141.44", "143.84"],
                values: None,
            },
        ),
        (
            100.0,
            137.0,
            146.0,
            0.005,
            PeakRow {
                what: "a = 100 µm ⊥",
                angles: ["139.06", "141.02", "142.39"],
                values: Some(["0.732", "0.428", "0.340"]),
            },
            PeakRow {
                what: "a = 100 µm ∥",
                angles: ["140.23", "141.76", "143.00"],
                values: Some(["0.056", "0.071", "0.080"]),
            },
        ),
        (
            250.0,
            137.5,
            141.5,
            0.001,
            PeakRow {
                what: "a = 250 µm ⊥",
                angles: ["138.655", "139.723", "140.473"],
                values: Some(["1.001", "0.599", "0.485"]),
            },
            PeakRow {
                what: "a = 250 µm ∥",
                angles: ["138.67", "139.29", "140.13"],
                values: None,
            },
        ),
        (
            500.0,
            137.8,
            140.2,
            0.001,
            PeakRow {
                what: "a = 500 µm ⊥",
                angles: ["138.475", "139.150", "139.624"],
                values: Some(["1.265", "0.764", "0.623"]),
            },
            PeakRow {
                what: "a = 500 µm ∥",
                angles: ["138.478", "138.952", "139.402"],
                values: None,
            },
        ),
        (
            1000.0,
            137.9,
            139.4,
            0.001,
            PeakRow {
                what: "a = 1000 µm ⊥",
                angles: ["138.361", "138.787", "139.084"],
                values: Some(["1.598", "0.969", "0.794"]),
            },
            PeakRow {
                what: "a = 1000 µm ∥",
                angles: ["138.361", "138.787", "138.955"],
                values: None,
            },
        ),
    ];
    for (a_um, lo, hi, step, perp, par) in rows {
        let x = size_parameter(*a_um, 550.0);
        let (i1, i2) = p2_grid(x, n, *lo, *hi, *step);
        check_peaks(&maxima(*lo, *step, &i1), perp, *step);
        check_peaks(&maxima(*lo, *step, &i2), par, *step);
    }
}

/// §3.5, Laven's case x = 1000, n = 1.333: Debye p = 2 maxima and values, both
/// polarisations. The six printed angles are all multiples of 0.004° (138.900, 141.048,
/// 142.544; 140.188, 141.856, 143.216): the sheet took the largest point of a 0.004° grid.
/// On that same grid the maxima here are exactly those points (checked to 1e-9°), and the
/// values agree to 1% (three printed digits).
#[test]
fn laven_case_rainbow_peaks() {
    let (lo, hi, step) = (137.0, 144.0, 0.004);
    let (i1, i2) = p2_grid(1000.0, 1.333, lo, hi, step);
    let grid_max = |v: &[f64]| -> Vec<(f64, f64)> {
        (1..v.len() - 1)
            .filter(|&k| v[k] > v[k - 1] && v[k] >= v[k + 1])
            .map(|k| (lo + k as f64 * step, v[k]))
            .collect()
    };
    for (v, row) in [
        (
            &i1,
            PeakRow {
                what: "x = 1000 ⊥",
                angles: ["138.900", "141.048", "142.544"],
                values: Some(["0.691", "0.402", "0.318"]),
            },
        ),
        (
            &i2,
            PeakRow {
                what: "x = 1000 ∥",
                angles: ["140.188", "141.856", "143.216"],
                values: Some(["0.058", "0.073", "0.082"]),
            },
        ),
    ] {
        check_peaks(&grid_max(v), &row, 1e-9);
    }
}

/// Energy, per partial wave, for a real index: the interface neither gains nor loses flux,
/// so |R₁₁| = |R₂₂| and |R|² + |T₂₁T₁₂| = 1 — the partial-wave form of the formula sheet's
/// Σ εₚ² = 1 (§2.3). In coefficients: R₂₂ = 1 − 2a⁽⁰⁾, T₂₁T₁₂ = −2a⁽¹⁾, R₁₁ = a⁽²⁾/a⁽¹⁾, so
/// |1 − 2a⁽⁰⁾|² + 2|a⁽¹⁾| = 1 and |a⁽²⁾| = |1 − 2a⁽⁰⁾| |a⁽¹⁾|. Checked for every n ≤ N,
/// absolute 1e-12 (quantities of order 1, computed independently from R₂₂ and from T and
/// R₁₁). With absorption the internal reflection loses energy: |R₁₁| < 1, so every order is
/// weaker than the one before, |a⁽ᵖ⁺¹⁾| < |a⁽ᵖ⁾| for p ≥ 1.
#[test]
fn per_wave_energy_conservation() {
    for x in [0.5, 10.0, 300.0, 3000.0] {
        for nr in [1.01, 1.333, 1.5, 2.5, 0.75] {
            let s = DebyeSeries::new(x, c(nr, 0.0), 2).unwrap();
            let (a0, b0) = s.coefficients(0).unwrap();
            let (a1, b1) = s.coefficients(1).unwrap();
            let (a2, b2) = s.coefficients(2).unwrap();
            let mut worst: f64 = 0.0;
            for k in 0..s.terms() {
                for (c0, c1, c2) in [(a0[k], a1[k], a2[k]), (b0[k], b1[k], b2[k])] {
                    let r = (1.0 - 2.0 * c0).norm();
                    let flux = r * r + 2.0 * c1.norm() - 1.0;
                    let recip = c2.norm() - r * c1.norm();
                    worst = worst.max(flux.abs()).max(recip.abs());
                    assert!(
                        flux.abs() < 1e-12 && recip.abs() < 1e-12,
                        "x = {x}, n = {nr}, wave {}: {flux:e}, {recip:e}",
                        k + 1
                    );
                }
            }
            println!("x = {x}, m = {nr}: max energy defect per wave {worst:.1e}");
        }
    }
    for m in [c(1.333, 1e-4), c(1.333, 1e-2), c(1.5, 0.5)] {
        let s = DebyeSeries::new(200.0, m, 6).unwrap();
        for p in 1..6 {
            let (a, b) = s.coefficients(p).unwrap();
            let (a_next, b_next) = s.coefficients(p + 1).unwrap();
            for k in 0..s.terms() {
                for (now, next) in [(a[k], a_next[k]), (b[k], b_next[k])] {
                    assert!(
                        next.norm() < now.norm() || now.norm() == 0.0,
                        "m = {m}, p = {p}, n = {}: |R11| ≥ 1",
                        k + 1
                    );
                }
            }
        }
    }
}

/// Energy by order: for a large transparent drop each order's scattering efficiency Q_p
/// approaches the geometric-optics fraction of the formula sheet §2.3 (n = 1.3347,
/// unpolarised, fractions of the geometric energy πa²: p = 0 0.0667, p = 1 0.8832,
/// 2 0.0407, 3 0.0062, 4 0.0017, 5 0.0007), p = 0 carrying diffraction (Q = 1) besides.
/// The wave corrections fall like x^{−2/3} (edge and tunnelling waves), so: at x = 16000,
/// p = 1, 2, 3 within 1% and p = 4, 5 within 5% (0.0017 is printed to two digits, half a
/// unit is 3%); and for every p the distance to the geometric value shrinks from x = 1000 to
/// 4000 to 16000. Measured at 16000: 0.06927 (p = 0, less the 1), 0.88335, 0.04083, 0.00620,
/// 0.00177, 0.00071.
#[test]
fn order_efficiencies_approach_geometric_fractions() {
    let m = c(1.3347, 0.0);
    let fractions = [0.0667, 0.8832, 0.0407, 0.0062, 0.0017, 0.0007];
    let mut previous = [f64::INFINITY; 6];
    for x in [1000.0, 4000.0, 16000.0] {
        let s = DebyeSeries::new(x, m, 5).unwrap();
        for (p, f) in fractions.iter().enumerate() {
            let (a, b) = s.coefficients(p as u32).unwrap();
            let q = debye::q_sca_of(x, &a, &b);
            let geometric = if p == 0 { q - 1.0 } else { q };
            let dev = (geometric - f).abs() / f;
            println!("x = {x}, p = {p}: Q_p = {q:.5}, geometric {f}, relative distance {dev:.4}");
            assert!(dev < previous[p], "x = {x}, p = {p}: not converging");
            previous[p] = dev;
            if x == 16000.0 && p >= 1 {
                let tol = if p <= 3 { 0.01 } else { 0.05 };
                assert!(dev < tol, "x = {x}, p = {p}: {q} vs {f}");
            }
        }
    }
}

/// The truncation has converged: each order on its own Nₚ terms against the same order on
/// Nₚ + 200 terms (more than the cap adds), amplitudes at 19 angles 0°…180°; the largest
/// change is below 1e-12 of the order's largest |S| over the angles (the dropped waves are
/// below 1e-14 of the largest wave; an order's |S| at angles where it is ~0 is meaningless
/// relative to itself). And Wiscombe's N, enough for Mie, is not enough for high orders: at
/// x = 1000 the p = 100 term on N terms is off by more than 1e-6 of its peak.
#[test]
fn term_count_has_converged() {
    let theta: Vec<f64> = (0..=18).map(|k| (10.0 * k as f64).to_radians()).collect();
    let rel_change = |x: f64, m: Complex64, p: u32, n_short: usize| {
        let long = DebyeSeries::with_terms(x, m, p, n_short + 200).unwrap();
        let (a, b) = long.coefficients(p).unwrap();
        let (l1, l2) = debye::amplitudes(&a, &b, &theta).unwrap();
        let (s1, s2) = debye::amplitudes(&a[..n_short], &b[..n_short], &theta).unwrap();
        let peak = l1.iter().chain(&l2).map(|s| s.norm()).fold(0.0, f64::max);
        let diff = (0..theta.len())
            .map(|k| (l1[k] - s1[k]).norm().max((l2[k] - s2[k]).norm()))
            .fold(0.0, f64::max);
        diff / peak
    };
    for x in [10.0, 100.0, 1000.0] {
        for m in [c(1.333, 0.0), c(1.333, 1e-3)] {
            for p in [0, 1, 2, 3, 10, 100, 1000] {
                let d = Debye::new(p).unwrap();
                let n = d.terms(x, m).unwrap();
                let change = rel_change(x, m, p, n);
                println!(
                    "x = {x}, m = {m}, p = {p}: N_p = {n} (Wiscombe {}), change {change:.1e}",
                    default_terms(x)
                );
                assert!(change < 1e-12, "x = {x}, m = {m}, p = {p}: {change:e}");
            }
        }
    }
    let short = rel_change(1000.0, c(1.333, 0.0), 100, default_terms(1000.0));
    println!("x = 1000, p = 100 on Wiscombe's N: change {short:.1e}");
    assert!(short > 1e-6);
}

/// No NaN or infinity: x from 0.1 to 2e4, p ≤ 20, Re m > 1 from barely above 1 to 2.5
/// with k from 0 to 3 (and Re m < 1, m = 1), coefficients of every order and the remainder
/// and amplitudes at seven angles. Plus the corners of the domain.
#[test]
fn finite_across_the_domain() {
    let theta = radians(&[0.0, 30.0, 90.0, 138.0, 170.0, 179.9, 180.0]);
    let ms = [
        c(1.001, 0.0),
        c(1.333, 0.0),
        c(1.333, 1e-9),
        c(1.333, 1e-3),
        c(1.5, 0.1),
        c(2.5, 0.0),
        c(1.6, 3.0),
        c(0.75, 0.0),
        c(0.5, 0.05),
        c(1.0, 0.0),
    ];
    let finite = |v: &[Complex64]| v.iter().all(|z| z.re.is_finite() && z.im.is_finite());
    for x in [
        0.1, 0.37, 1.0, 3.3, 10.0, 47.0, 100.0, 555.5, 1000.0, 4321.0, 2e4,
    ] {
        for m in ms {
            let s = DebyeSeries::new(x, m, 20).unwrap();
            let (ra, rb) = s.remainder();
            assert!(finite(&ra) && finite(&rb), "remainder x = {x}, m = {m}");
            for p in 0..=20 {
                let (a, b) = s.coefficients(p).unwrap();
                assert!(finite(&a) && finite(&b), "x = {x}, m = {m}, p = {p}");
                if p <= 3 || p == 20 {
                    let (s1, s2) = debye::amplitudes(&a, &b, &theta).unwrap();
                    assert!(finite(&s1) && finite(&s2), "S: x = {x}, m = {m}, p = {p}");
                }
            }
        }
    }
    for (x, m) in [
        (1e-6, c(1.333, 0.0)),
        (1e-6, c(10.0, 10.0)),
        (1e5, c(1.333, 0.0)),
        (3e4, c(10.0, 10.0)),
        (500.0, c(0.01, 0.0)),
        (500.0, c(1.333, 10.0)),
    ] {
        for p in [0, 1, 2, MAX_ORDER] {
            let (a, b) = Debye::new(p).unwrap().coefficients(x, m).unwrap();
            assert!(finite(&a) && finite(&b), "x = {x}, m = {m}, p = {p}");
        }
    }
}

fn names(e: Error, name: &str) -> bool {
    match e {
        Error::OutOfRange { name: n, .. } | Error::InvalidInput { name: n, .. } => n == name,
        _ => false,
    }
}

/// Bad input is an error naming the parameter, never a panic.
#[test]
fn bad_input_is_an_error() {
    let m = c(1.333, 0.0);
    assert!(names(Debye::new(MAX_ORDER + 1).unwrap_err(), "p"));
    assert!(names(DebyeSeries::new(10.0, m, u32::MAX).unwrap_err(), "p"));
    let d = Debye::new(2).unwrap();
    for x in [0.0, -1.0, f64::NAN, f64::INFINITY, 2e5] {
        assert!(names(d.coefficients(x, m).unwrap_err(), "x"), "x = {x}");
        assert!(names(DebyeSeries::new(x, m, 3).unwrap_err(), "x"));
    }
    for re in [0.0, -1.0, f64::NAN, 11.0] {
        assert!(names(d.coefficients(10.0, c(re, 0.0)).unwrap_err(), "m_re"));
    }
    for im in [-1e-3, f64::NAN, 11.0] {
        assert!(names(
            d.coefficients(10.0, c(1.33, im)).unwrap_err(),
            "m_im"
        ));
    }
    for t in [-0.1, 3.2, f64::NAN] {
        assert!(names(d.amplitudes(10.0, m, &[t]).unwrap_err(), "theta_rad"));
    }
    let s = DebyeSeries::new(10.0, m, 3).unwrap();
    assert!(names(s.coefficients(4).unwrap_err(), "p"));
    assert!(names(
        DebyeSeries::with_terms(10.0, m, 3, 0).unwrap_err(),
        "n_terms"
    ));
    assert!(names(
        DebyeSeries::with_terms(10.0, m, 3, (1 << 20) + 1).unwrap_err(),
        "n_terms"
    ));
    let drop = Droplet::new(10.0, 550.0, m).unwrap();
    assert!(names(
        d.intensities(&drop, &[4.0]).unwrap_err(),
        "theta_rad"
    ));
    let (a, b) = d.coefficients(10.0, m).unwrap();
    assert!(debye::amplitudes(&a, &b[1..], &[0.5]).is_err());
}

/// The `ScatteringModel` face: name, per-polarisation intensities |S_p|²/x², Q_sca of the
/// order, nothing else.
#[test]
fn scattering_model_interface() {
    let wl = 550.0;
    let m = c(1.333, 0.0);
    let drop = Droplet::new(1000.0 * wl * 1e-3 / (2.0 * std::f64::consts::PI), wl, m).unwrap();
    let model = Debye::new(2).unwrap();
    assert_eq!(model.name(), "debye:2");
    assert_eq!(model.p(), 2);
    let i = model.intensities(&drop, &[139f64.to_radians()]).unwrap();
    // §4.4: p = 2 at 139°, 0.68367 ⊥ and 2.9872e-2 ∥ (x = 1000 up to the rounding of x).
    assert!((i.perp[0] - 0.68367).abs() < 1e-5, "{}", i.perp[0]);
    assert!((i.par[0] - 2.9872e-2).abs() < 1e-6, "{}", i.par[0]);
    let q = model.efficiencies(&drop).unwrap();
    let q_sca = q.q_sca.unwrap();
    assert!(q_sca > 0.03 && q_sca < 0.05, "{q_sca}");
    assert!(q.q_ext.is_none() && q.q_abs.is_none() && q.g.is_none());
    let models: Vec<Box<dyn ScatteringModel>> = vec![Box::new(Debye::new(0).unwrap())];
    assert_eq!(models[0].name(), "debye:0");
}

/// A 50-digit mpmath evaluation straight from the Hovenac & Lock definitions of the formula
/// sheet §4.2 (ψ, χ by upward recurrence at 120 digits, H⁽¹'²⁾ = ψ ± iχ, D, R₁₁, R₂₂, T₁₂,
/// T₂₁ as written there, no rescaling), summed over the same N partial waves, as
/// (x, m, N, p, θ°, |S₁,ₚ|²/x², |S₂,ₚ|²/x²). It checks each order separately, including the
/// absorbing branches (|ξ(mx)/ψ(mx)| < 1) that the sum over orders cannot test. Agreement
/// 1e-9 relative: the values span 1e-54 to 3e3, and the f64 sums carry ~1e-12 relative
/// rounding where the order is not near a zero. Left out as rounding-limited: the "~0" shadow
/// values (p = 1, 2 behind the bow at x = 1000), and p = 3 at 180° for m = 1.5 + 0.1i, whose
/// partial-wave terms cancel by 10⁸ (Σ|terms| = 1.4e-17, |S| = 1.3e-25), so that f64 sums
/// reach only ~1e-7 there (measured 2.8e-7 off 1.673539567e-54).
#[test]
fn high_precision_oracle() {
    type Row = (f64, (f64, f64), usize, u32, f64, f64, f64);
    let rows: &[Row] = &[
        (
            1000.0,
            (1.333, 0.0),
            1065,
            0,
            30.0,
            0.0791005615118,
            0.0279162733882,
        ),
        (
            1000.0,
            (1.333, 0.0),
            1065,
            0,
            90.0,
            0.0132473767119,
            0.000701952041465,
        ),
        (
            1000.0,
            (1.333, 0.0),
            1065,
            0,
            139.0,
            0.00618045676658,
            0.00410728239698,
        ),
        (
            1000.0,
            (1.333, 0.0),
            1065,
            0,
            142.544,
            0.00598466846738,
            0.00427102311163,
        ),
        (
            1000.0,
            (1.333, 0.0),
            1065,
            1,
            30.0,
            1.03755532129,
            1.191872329713,
        ),
        (
            1000.0,
            (1.333, 0.0),
            1065,
            1,
            90.0,
            7.083709172143e-5,
            0.0002633879328764,
        ),
        (
            1000.0,
            (1.333, 0.0),
            1065,
            2,
            139.0,
            0.683674539691,
            0.0298719917621,
        ),
        (
            1000.0,
            (1.333, 0.0),
            1065,
            2,
            142.544,
            0.318170392486,
            0.0172575588599,
        ),
        (
            1000.0,
            (1.333, 0.0),
            1065,
            3,
            30.0,
            7.552423564154e-5,
            5.788679057268e-5,
        ),
        (
            1000.0,
            (1.333, 0.0),
            1065,
            3,
            90.0,
            0.0003552012937343,
            2.683603900683e-6,
        ),
        (
            1000.0,
            (1.333, 0.0),
            1065,
            3,
            139.0,
            4.458108513213e-10,
            1.210819041475e-10,
        ),
        (
            100.0,
            (1.5, 0.1),
            130,
            0,
            0.0,
            2736.445448008,
            2736.445448008,
        ),
        (
            100.0,
            (1.5, 0.1),
            130,
            0,
            90.0,
            0.02377555827956,
            0.00224704563932,
        ),
        (
            100.0,
            (1.5, 0.1),
            130,
            0,
            180.0,
            0.01038370830284,
            0.01038370830284,
        ),
        (
            100.0,
            (1.5, 0.1),
            130,
            1,
            30.0,
            2.056500849702e-16,
            2.358348148333e-16,
        ),
        (
            100.0,
            (1.5, 0.1),
            130,
            1,
            90.0,
            1.556710967707e-15,
            5.385234701152e-15,
        ),
        (
            100.0,
            (1.5, 0.1),
            130,
            1,
            180.0,
            2.778099773405e-18,
            2.778099773405e-18,
        ),
        (
            100.0,
            (1.5, 0.1),
            130,
            2,
            90.0,
            8.676723179891e-34,
            7.538708476125e-32,
        ),
        (
            100.0,
            (1.5, 0.1),
            130,
            2,
            180.0,
            2.478923061742e-26,
            2.478923061742e-26,
        ),
        (
            100.0,
            (1.5, 0.1),
            130,
            3,
            30.0,
            4.713541674989e-43,
            1.187841275864e-41,
        ),
        (
            100.0,
            (1.5, 0.1),
            130,
            3,
            90.0,
            2.783014180677e-41,
            3.427174221538e-41,
        ),
        (
            100.0,
            (1.333, 0.001),
            130,
            0,
            139.0,
            0.006180965196094,
            0.004107470304727,
        ),
        (
            100.0,
            (1.333, 0.001),
            130,
            1,
            30.0,
            0.7514827021375,
            0.8621074055448,
        ),
        (
            100.0,
            (1.333, 0.001),
            130,
            2,
            139.0,
            0.1113417316744,
            0.01724235739204,
        ),
        (
            100.0,
            (1.333, 0.001),
            130,
            2,
            180.0,
            0.0581057083913,
            0.0581057083913,
        ),
        (
            100.0,
            (1.333, 0.001),
            130,
            3,
            139.0,
            0.001497463513538,
            0.0004916324279537,
        ),
        (
            100.0,
            (1.333, 0.001),
            130,
            10,
            90.0,
            1.798747020853e-5,
            9.509008875995e-6,
        ),
        (
            100.0,
            (1.333, 0.001),
            130,
            10,
            180.0,
            0.0001449134503713,
            0.0001449134503713,
        ),
        (30.0, (1.33, 0.02), 60, 0, 0.0, 275.738493128, 275.738493128),
        (
            30.0,
            (1.33, 0.02),
            60,
            0,
            145.0,
            0.005795722824171,
            0.004341164854344,
        ),
        (
            30.0,
            (1.33, 0.02),
            60,
            1,
            0.0,
            0.3559800446052,
            0.3559800446052,
        ),
        (
            30.0,
            (1.33, 0.02),
            60,
            1,
            90.0,
            0.002487172688178,
            0.006513629185892,
        ),
        (
            30.0,
            (1.33, 0.02),
            60,
            2,
            90.0,
            1.778793312433e-7,
            1.569228893945e-6,
        ),
        (
            30.0,
            (1.33, 0.02),
            60,
            2,
            145.0,
            0.006815471702637,
            0.002547065721712,
        ),
        (
            30.0,
            (1.33, 0.02),
            60,
            3,
            180.0,
            0.0001298565803068,
            0.0001298565803068,
        ),
        (
            30.0,
            (1.33, 0.02),
            60,
            6,
            90.0,
            1.599412180115e-7,
            1.215654157335e-7,
        ),
        (
            30.0,
            (1.33, 0.02),
            60,
            6,
            145.0,
            3.637445144056e-7,
            4.933183745221e-7,
        ),
    ];
    let mut worst: f64 = 0.0;
    for &(x, (mr, mi), n, p, deg, perp, par) in rows {
        let s = DebyeSeries::with_terms(x, c(mr, mi), p, n).unwrap();
        let (a, b) = s.coefficients(p).unwrap();
        let (s1, s2) = debye::amplitudes(&a, &b, &[deg.to_radians()]).unwrap();
        for (got, want) in [
            (s1[0].norm_sqr() / (x * x), perp),
            (s2[0].norm_sqr() / (x * x), par),
        ] {
            // The oracle prints 12–13 digits: allow that rounding too.
            let rel = (got - want).abs() / want;
            worst = worst.max(rel);
            assert!(
                rel < 1e-9,
                "x = {x}, m = {mr}+{mi}i, p = {p}, {deg}°: {got:e} vs {want:e}"
            );
        }
    }
    println!(
        "high-precision oracle: {} values, max relative difference {worst:.1e}",
        2 * rows.len()
    );
}
