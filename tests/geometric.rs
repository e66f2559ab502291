//! Geometric optics of a sphere (src/scatter/geometric.rs) against the formula sheet
//! (shared physics/formula_sheet.md §2, §3.3, §3.5, §4.4), its own energy identities and
//! Lorenz–Mie. Each tolerance says where it comes from.

use std::f64::consts::PI;

use droplet::scatter::geometric::{
    Geometric, GeometricInterference, GeometricTerms, MAX_ORDER, branches, deviation_rad,
    diffraction_amplitude, diffraction_encircled_energy, diffraction_intensity, fold_rad,
    fresnel_r, order_amplitude_factor, rainbow_angle_rad, rainbow_h, rainbow_incidence_rad,
};
use droplet::scatter::model::{Droplet, MieModel, ScatteringModel};
use droplet::water::daimon_n;
use num_complex::Complex64;

/// A drop of size parameter x at 550 nm with index m.
fn drop_x(x: f64, m: Complex64) -> Droplet {
    let wl = 550.0;
    Droplet::new(x * wl * 1e-3 / (2.0 * PI), wl, m).unwrap()
}

fn real(n: f64) -> Complex64 {
    Complex64::new(n, 0.0)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Formula sheet §2.2 table (Daimon 20 °C), all nine wavelengths: Θ_R and θᵢ,R for p = 2
/// and 3. The sheet prints 4 decimals (±0.5e-4° rounding) and IAPWS/Daimon differ by
/// ≤ 0.0015° — we use Daimon as the sheet did, so 1e-3° is a loose bound on rounding alone.
#[test]
fn rainbow_angles_match_the_formula_sheet_table() {
    // λ, p=2 θᵢ,R, p=2 Θ_R, p=3 θᵢ,R, p=3 Θ_R (degrees).
    let table = [
        (380.0, 58.6787, 139.7221, 71.4378, 125.8557),
        (400.0, 58.7981, 139.4326, 71.5037, 126.3802),
        (450.0, 59.0269, 138.8733, 71.6302, 127.3920),
        (500.0, 59.1900, 138.4707, 71.7205, 128.1192),
        (550.0, 59.3127, 138.1661, 71.7885, 128.6690),
        (600.0, 59.4091, 137.9253, 71.8420, 129.1031),
        (650.0, 59.4880, 137.7276, 71.8857, 129.4594),
        (700.0, 59.5548, 137.5595, 71.9228, 129.7621),
        (780.0, 59.6454, 137.3308, 71.9732, 130.1738),
    ];
    for (wl, ti2, th2, ti3, th3) in table {
        let n = daimon_n(wl, 20.0).unwrap();
        for (p, ti, th) in [(2, ti2, th2), (3, ti3, th3)] {
            let got_th = rainbow_angle_rad(n, p).unwrap().to_degrees();
            let got_ti = rainbow_incidence_rad(n, p).unwrap().to_degrees();
            assert!(
                (got_th - th).abs() < 1e-3,
                "{wl} nm p={p}: Θ_R {got_th} vs {th}"
            );
            assert!(
                (got_ti - ti).abs() < 1e-3,
                "{wl} nm p={p}: θᵢ,R {got_ti} vs {ti}"
            );
        }
    }
    // §3.1: h = 4.8521 (p = 2) and 27.6612 (p = 3) at 550 nm, 4 decimals printed.
    let n = daimon_n(550.0, 20.0).unwrap();
    assert!((rainbow_h(n, 2).unwrap() - 4.8521).abs() < 1e-4);
    assert!((rainbow_h(n, 3).unwrap() - 27.6612).abs() < 1e-4);
}

/// §2.6: the lit side is D ≥ D_min: Θ > Θ_R (inside the primary) for p = 2, Θ < Θ_R for
/// p = 3. 0.01° either side, point values (no caustic window).
#[test]
fn each_bow_is_lit_on_its_own_side() {
    let n = daimon_n(550.0, 20.0).unwrap();
    let drop = Droplet::new(500.0, 550.0, real(n)).unwrap();
    let g = Geometric::new(3, GeometricTerms::NONE).unwrap();
    let d = 0.01f64.to_radians();
    let tr2 = rainbow_angle_rad(n, 2).unwrap();
    let tr3 = rainbow_angle_rad(n, 3).unwrap();
    let i2_in = g.order_intensity_point(&drop, 2, tr2 + d).unwrap();
    let i2_out = g.order_intensity_point(&drop, 2, tr2 - d).unwrap();
    let i3_lit = g.order_intensity_point(&drop, 3, tr3 - d).unwrap();
    let i3_dark = g.order_intensity_point(&drop, 3, tr3 + d).unwrap();
    assert!(i2_in.0 > 1.0 && i2_in.1 > 0.0, "{i2_in:?}");
    assert_eq!(i2_out, (0.0, 0.0));
    assert!(i3_lit.0 > 0.1 && i3_lit.1 > 0.0, "{i3_lit:?}");
    assert_eq!(i3_dark, (0.0, 0.0));
    // Two branches on the lit side, none on the dark side.
    assert_eq!(branches(n, 2, tr2 + d).unwrap().len(), 2);
    assert_eq!(branches(n, 2, tr2 - d).unwrap().len(), 0);
    assert_eq!(branches(n, 3, tr3 - d).unwrap().len(), 2);
}

/// §2.3: Σ_p ε_p² = 1 per polarisation and θᵢ. With P = 2000 the missing tail is
/// (1 − R)R^P, < 1e-13 for θᵢ ≤ 89° (R⊥(89°) = 0.92); adding it back closes the sum to
/// 1e-12 up to 89.99°, where R is within 1e-3 of 1. Partial sums at θᵢ = 59.3127° as printed.
#[test]
fn fresnel_factors_sum_to_one() {
    let n = 1.334683;
    let big_p = 2000;
    for i in 0..=200 {
        let ti_deg = if i <= 178 {
            0.5 * i as f64
        } else {
            89.0 + 0.99 * (i - 178) as f64 / 22.0
        };
        let ti = ti_deg.to_radians();
        let (mut s1, mut s2) = (0.0, 0.0);
        for p in 0..=big_p {
            let (e1, e2) = order_amplitude_factor(n, p, ti).unwrap();
            s1 += e1 * e1;
            s2 += e2 * e2;
        }
        let (r1, r2) = fresnel_r(n, ti).unwrap();
        let tail = |r: f64| (1.0 - r * r) * (r * r).powi(big_p as i32);
        if ti_deg <= 89.0 {
            assert!(
                (s1 - 1.0).abs() < 1e-12 && (s2 - 1.0).abs() < 1e-12,
                "{ti_deg}°"
            );
        }
        assert!((s1 + tail(r1) - 1.0).abs() < 1e-12, "{ti_deg}° perp {s1}");
        assert!((s2 + tail(r2) - 1.0).abs() < 1e-12, "{ti_deg}° par {s2}");
    }
    let ti = 59.3127f64.to_radians();
    let partial = |pmax: u32, perp: bool| -> f64 {
        (0..=pmax)
            .map(|p| {
                let e = order_amplitude_factor(n, p, ti).unwrap();
                if perp { e.0 * e.0 } else { e.1 * e.1 }
            })
            .sum()
    };
    // The sheet prints 0.998783 for ⊥ to p = 3; the closed form 1 − (1 − R)R³ gives
    // 0.9987807 at n = 1.334683 (the sheet's last digit is 2.3e-6 off), so 5e-6 here and the
    // closed form to 1e-15.
    let (r1, _) = fresnel_r(n, ti).unwrap();
    let rr = r1 * r1;
    assert!((partial(3, true) - (1.0 - (1.0 - rr) * rr.powi(3))).abs() < 1e-15);
    assert!((partial(3, true) - 0.998783).abs() < 5e-6);
    assert!((partial(3, false) - 0.99999996).abs() < 1e-8);
    assert!((partial(10, true) - 0.99999999975).abs() < 1e-11);
    // §2.3 closed forms at the rainbow ray: R⊥ = ((1 − p)/(1 + p))², ε² = 0.087791, 0.035156.
    let n550 = daimon_n(550.0, 20.0).unwrap();
    for (p, eps2) in [(2, 0.087791), (3, 0.035156)] {
        let tr = rainbow_incidence_rad(n550, p).unwrap();
        let (r, _) = fresnel_r(n550, tr).unwrap();
        let pf = f64::from(p);
        assert!((r - (1.0 - pf) / (1.0 + pf)).abs() < 1e-12);
        let e = order_amplitude_factor(n550, p, tr).unwrap().0;
        assert!((e * e - eps2).abs() < 1e-6);
    }
}

/// §2.4: ∫ I dΩ = π per polarisation over all orders (no absorption), integrated in θᵢ space
/// (no caustic): Σ_{p≤2000} plus the closed-form tail equals π to 1e-12 relative, the sum
/// alone to 1e-10 (measured tail 5e-11 · π); with diffraction's π, Q_ext = 2 to 1e-6
/// (measured |Q − 2| = 1.6e-11).
#[test]
fn scattered_energy_is_one_projected_area_per_polarisation() {
    let drop = drop_x(1e4, real(1.333));
    let g = Geometric::new(MAX_ORDER, GeometricTerms::DIFFRACTION_ONLY).unwrap();
    let (mut e1, mut e2) = (0.0, 0.0);
    for p in 0..=MAX_ORDER {
        let (a, b) = g.order_energy(&drop, p).unwrap();
        e1 += a;
        e2 += b;
    }
    let tail = g.truncated_fraction(&drop).unwrap();
    assert!(tail > 0.0 && tail < 1e-10, "tail {tail}");
    assert!(rel(e1, PI) < 1e-10 && rel(e2, PI) < 1e-10, "{e1} {e2}");
    assert!(rel(0.5 * (e1 + e2) + tail * PI, PI) < 1e-12);
    let q = g.efficiencies(&drop).unwrap();
    let q_ext = q.q_ext.unwrap();
    assert!((q_ext - 2.0).abs() < 1e-6, "q_ext {q_ext}");
    assert!((q.q_sca.unwrap() - (0.5 * (e1 + e2) / PI + 1.0)).abs() < 1e-12);
    assert_eq!(q.q_abs, Some(0.0));
    // §2.3 energy fractions per order, unpolarised, n = 1.3347, 4 decimals printed.
    let d2 = drop_x(1e4, real(1.3347));
    for (p, frac) in [
        (0, 0.0667),
        (1, 0.8832),
        (2, 0.0407),
        (3, 0.0062),
        (4, 0.0017),
    ] {
        let (a, b) = g.order_energy(&d2, p).unwrap();
        assert!(((a + b) / (2.0 * PI) - frac).abs() < 0.6e-4, "p {p}");
    }
}

/// The same energies through the caustic-safe window API: 90 windows of 2° over [0, π]
/// (the rainbows of p = 2..12 and the glory crossings of high orders fall inside windows) sum
/// per order to the θᵢ-space energy to 1e-11 relative (the quadrature is 1e-13 per panel),
/// so nothing is lost or double counted at a caustic. With P = 100 the orders above carry
/// 1.3e-7 (measured), so Q = 2 to 1e-6 with diffraction's analytic π.
#[test]
fn window_averages_conserve_energy_through_caustics() {
    let drop = drop_x(1e4, real(1.333));
    let g = Geometric::new(100, GeometricTerms::NONE).unwrap();
    let edges: Vec<f64> = (0..=90).map(|j| (2.0 * j as f64).to_radians()).collect();
    let solid = |j: usize| 2.0 * PI * (edges[j].cos() - edges[j + 1].cos());
    for p in [0, 1, 2, 3, 4, 5, 6, 12] {
        let (mut w1, mut w2) = (0.0, 0.0);
        for j in 0..90 {
            let (a, b) = g
                .order_intensity_averaged(&drop, p, edges[j], edges[j + 1])
                .unwrap();
            assert!(a.is_finite() && b.is_finite());
            w1 += a * solid(j);
            w2 += b * solid(j);
        }
        let (e1, e2) = g.order_energy(&drop, p).unwrap();
        assert!(
            rel(w1, e1) < 1e-11 && rel(w2, e2) < 1e-11,
            "p {p}: {w1} {e1}"
        );
    }
    // All orders at once (one sweep per order).
    let b = g.bucket_intensities(&drop, &edges).unwrap();
    let tot: f64 = (0..90)
        .map(|j| 0.5 * (b.perp[j] + b.par[j]) * solid(j))
        .sum();
    let tail = g.truncated_fraction(&drop).unwrap();
    assert!(tail < 1e-6, "P = 100 tail {tail}");
    assert!(rel(tot, PI * (1.0 - tail)) < 1e-11, "{tot}");
    let q = tot / PI + diffraction_encircled_energy(drop.x(), f64::INFINITY) / PI;
    assert!((q - 2.0).abs() < 1e-6, "Q {q}");
    // Diffraction's windows sum to its encircled energy at π: 1 − J₀² − J₁² at v = πx, i.e.
    // 1 − 2/(π² x) = 1 − 2.0e-5 at x = 1e4 (the pattern's tail beyond the paraxial π).
    let gd = Geometric::new(0, GeometricTerms::DIFFRACTION_ONLY).unwrap();
    let g0 = Geometric::new(0, GeometricTerms::NONE).unwrap();
    let (bd, b0) = (
        gd.bucket_intensities(&drop, &edges).unwrap(),
        g0.bucket_intensities(&drop, &edges).unwrap(),
    );
    let diff: f64 = (0..90).map(|j| (bd.perp[j] - b0.perp[j]) * solid(j)).sum();
    let enc = diffraction_encircled_energy(drop.x(), PI);
    assert!(rel(diff, enc) < 1e-12 && (enc / PI - 1.0).abs() < 3e-5);
}

/// Fraunhofer diffraction: x²/4 at θ = 0; 2πθ-weighted integral equals Rayleigh's
/// encircled energy π(1 − J₀² − J₁²) (Simpson with 40 points per fringe: 1e-9), which tends
/// to π; the amplitude is real with S(0) = x²/2 (Q_ext = 4 Re S(0)/x² = 2).
#[test]
fn diffraction_carries_one_projected_area() {
    let x = 1000.0;
    assert!(rel(diffraction_intensity(x, 0.0), x * x / 4.0) < 1e-15);
    assert!(rel(diffraction_amplitude(x, 0.0), x * x / 2.0) < 1e-15);
    let tmax = 0.2; // v = 200: 64 fringes
    let n = 20_000;
    let h = tmax / n as f64;
    let f = |t: f64| 2.0 * PI * t * diffraction_intensity(x, t);
    let mut s = f(0.0) + f(tmax);
    for i in 1..n {
        s += if i % 2 == 1 { 4.0 } else { 2.0 } * f(i as f64 * h);
    }
    s *= h / 3.0;
    let enc = diffraction_encircled_energy(x, tmax);
    assert!(rel(s, enc) < 1e-9, "{s} vs {enc}");
    // 1 − J₀² − J₁² ≈ 1 − 2/(πv): at v = 200, 3.2e-3 short of π.
    assert!((enc / PI - 1.0).abs() < 4e-3 && enc < PI);
    assert!(rel(diffraction_encircled_energy(x, f64::INFINITY), PI) < 1e-15);
    // Beyond Amos' range the Hankel form takes over, finite.
    assert!(diffraction_intensity(1e12, 0.5).is_finite());
}

/// §4.4 (x = 1000, m = 1.333; the Debye p-term values are |S_p|²/x²): the incoherent
/// geometric p = 0 ⊥ and p = 1 ⊥, one branch each, within 2% (§2.7 finds 1.0000–1.0006 at
/// x = 11 424; at x = 1000 the largest measured deviation is 0.76%, p = 0 at 30°). p = 1 at
/// 90° is past its geometric edge (82.8°): 0 against Debye's 7.08e-5. p = 3 ⊥ (one branch):
/// 30° within 2%; 90° within 7% — measured +5.7%, larger than the §2.7 residuals at
/// x = 11 424 averaged over ±0.5°, consistent with a weak wave (≈ 3e-7 in |S|²/x²)
/// interfering with the single ray at this x.
#[test]
fn single_branch_orders_match_debye_terms() {
    let drop = drop_x(1000.0, real(1.333));
    let g = Geometric::new(3, GeometricTerms::NONE).unwrap();
    let perp = |p: u32, deg: f64| g.order_intensity(&drop, p, f64::to_radians(deg)).unwrap().0;
    for (deg, want) in [
        (30.0, 7.910e-2),
        (90.0, 1.3247e-2),
        (137.0, 6.302e-3),
        (138.0, 6.240e-3),
        (139.0, 6.181e-3),
        (140.0, 6.123e-3),
        (141.0, 6.067e-3),
        (150.0, 5.647e-3),
        (180.0, 5.093e-3),
    ] {
        let got = perp(0, deg);
        assert!(rel(got, want) < 0.02, "p=0 {deg}°: {got} vs {want}");
    }
    assert!(rel(perp(1, 30.0), 1.0376) < 0.02);
    assert_eq!(perp(1, 90.0), 0.0);
    assert!(rel(perp(3, 30.0), 7.55e-5) < 0.02);
    assert!(rel(perp(3, 90.0), 3.55e-4) < 0.07);
    // §4.4 "p = 0 at 90° is r⊥²(45°)/4 = 0.01325".
    let (r, _) = fresnel_r(1.333, 45f64.to_radians()).unwrap();
    assert!(rel(perp(0, 90.0), r * r / 4.0) < 1e-12);
}

/// p = 2 has two branches, which interfere (supernumeraries), so single Debye values at
/// x = 1000 are not the incoherent sum. (a) At ≥ 2 Airy units (0.97° each) from the bow,
/// the Debye value lies inside the two-branch envelope [(A₁ − A₂)², (A₁ + A₂)²], with a
/// margin of 2% for ⊥ (the single-branch accuracy above) and 7% for ∥ (§2.7 measures
/// Debye/geometric up to 1.068 for p = 2 ∥ even at x = 11 424; at 150° ∥ Debye is 2.8% above
/// the envelope); at 139° (1.1 units) it is not (∥ 0.0299 < 0.0315), the ray amplitudes
/// being invalid that close.
/// (b) The interference model's coherent p = 2 sum matches Debye to 6% of the local mean
/// (incoherent) intensity at ≥ 2 Airy units from the bow (measured ≤ 5.4%, 150° ∥) and
/// 15% at 139° (measured 11.6% ⊥); the ⊥ minimum at 150° (Debye 4.0e-4) is reproduced as a
/// minimum (1.1e-4, against 0.071 for the incoherent sum).
#[test]
fn primary_bow_terms_match_debye_with_interference() {
    let drop = drop_x(1000.0, real(1.333));
    let n = 1.333;
    let gi = GeometricInterference::new(3, GeometricTerms::NONE).unwrap();
    let g = gi.incoherent();
    // (Θ, ⊥ Debye, ∥ Debye)
    let table = [
        (139.0, 0.68367, 2.9872e-2),
        (140.0, 4.1614e-2, 5.5325e-2),
        (141.0, 0.39897, 2.0752e-2),
        (150.0, 4.03e-4, 9.418e-2),
    ];
    for (deg, d_perp, d_par) in table {
        let t = f64::to_radians(deg);
        // (a) envelope from the individual branches.
        let bs = branches(n, 2, t).unwrap();
        assert_eq!(bs.len(), 2);
        let amp = |b: &droplet::scatter::geometric::Branch, perp: bool| {
            let (e1, e2) = order_amplitude_factor(n, 2, b.theta_i_rad).unwrap();
            let e = if perp { e1 } else { e2 };
            let div = b.theta_i_rad.sin() * b.theta_i_rad.cos() / (t.sin() * b.d_deviation.abs());
            e.abs() * div.sqrt()
        };
        for (perp, want) in [(true, d_perp), (false, d_par)] {
            let (a1, a2) = (amp(&bs[0], perp), amp(&bs[1], perp));
            let (lo, hi) = ((a1 - a2).powi(2), (a1 + a2).powi(2));
            let m = if perp { 0.02 } else { 0.07 };
            let inside = want >= (1.0 - m) * lo && want <= (1.0 + m) * hi;
            if deg >= 140.0 {
                assert!(inside, "{deg}° perp={perp}: {want} outside [{lo}, {hi}]");
            }
            // The incoherent sum is A₁² + A₂².
            let inc = g.order_intensity(&drop, 2, t).unwrap();
            let inc = if perp { inc.0 } else { inc.1 };
            assert!(rel(inc, a1 * a1 + a2 * a2) < 1e-12);
        }
        // (b) the coherent sum, its error measured against the local mean (incoherent)
        // intensity, since the table has minima as well as maxima.
        let (s1, s2) = gi.order_amplitudes(&drop, 2, t).unwrap().unwrap();
        let (c1, c2) = (s1.norm_sqr(), s2.norm_sqr());
        let inc = g.order_intensity(&drop, 2, t).unwrap();
        let tol = if deg == 139.0 { 0.15 } else { 0.06 };
        let (e1, e2) = ((c1 - d_perp).abs() / inc.0, (c2 - d_par).abs() / inc.1);
        println!(
            "{deg}°: coherent ⊥ {c1:.5} (Debye {d_perp}) err {e1:.4}, ∥ {c2:.5} (Debye {d_par}) err {e2:.4}"
        );
        assert!(e1 < tol && e2 < tol, "{deg}°: {e1} {e2}");
        if deg == 150.0 {
            assert!(c1 < 1e-3 && c1 < 0.02 * inc.0, "150° ⊥ minimum: {c1}");
        }
    }
}

/// Maxima of the coherent p = 2 intensity in [lo, hi] degrees, beyond the caustic window.
fn p2_maxima(drop: &Droplet, lo: f64, hi: f64, perp: bool) -> Vec<f64> {
    let gi = GeometricInterference::new(2, GeometricTerms::NONE).unwrap();
    let n = 8000;
    let th: Vec<f64> = (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect();
    let v: Vec<Option<f64>> = th
        .iter()
        .map(|t| {
            gi.order_amplitudes(drop, 2, t.to_radians())
                .unwrap()
                .map(|(a, b)| if perp { a.norm_sqr() } else { b.norm_sqr() })
        })
        .collect();
    (1..n - 1)
        .filter(|&i| match (v[i - 1], v[i], v[i + 1]) {
            (Some(a), Some(b), Some(c)) => b > a && b >= c,
            _ => false,
        })
        .map(|i| th[i])
        .collect()
}

/// §3.3/§3.5: the supernumerary maxima (2nd and 3rd peaks) of the interference model
/// against Debye p = 2 (and the spacing against Airy). Young's two-ray phase difference
/// reproduces the Airy phase (2/3)w^{3/2} beyond the first peak, so the positions agree to
/// within the grid (0.001°) plus the stationary-phase error; tolerance 0.05° (measured
/// ≤ 0.04°, ∥ at 1 mm). The ∥ supernumeraries, where Airy is wrong by > 0.7° (§3.5,
/// a = 100 µm: Airy 141.05 vs Debye 140.23), are right here because ε∥ varies along each
/// branch (the Brewster zero).
#[test]
fn supernumerary_positions_match_debye() {
    let n = daimon_n(550.0, 20.0).unwrap();
    // (a µm, ⊥ Debye max2, max3, ∥ Debye max2, max3) from §3.5.
    let cases = [
        (100.0, 141.02, 142.39, Some((140.23, 141.76))),
        (250.0, 139.723, 140.473, None),
        (1000.0, 138.787, 139.084, Some((138.787, 138.955))),
    ];
    for (a, m2, m3, par) in cases {
        let drop = Droplet::new(a, 550.0, real(n)).unwrap();
        let mx = p2_maxima(&drop, 138.0, 144.0, true);
        // The first Airy peak lies inside the caustic window: the first maximum found is
        // the first supernumerary.
        assert!((mx[0] - m2).abs() < 0.05, "a {a} ⊥ max2 {} vs {m2}", mx[0]);
        assert!((mx[1] - m3).abs() < 0.05, "a {a} ⊥ max3 {} vs {m3}", mx[1]);
        if let Some((p2, p3)) = par {
            let mp = p2_maxima(&drop, 138.0, 144.0, false);
            assert!((mp[0] - p2).abs() < 0.05, "a {a} ∥ {} vs {p2}", mp[0]);
            assert!((mp[1] - p3).abs() < 0.05, "a {a} ∥ {} vs {p3}", mp[1]);
        }
        if a == 100.0 {
            // Spacing max2 → max3: Debye 1.37°, Airy 1.395° (§3.3 a = 100 µm); 3% bound.
            let s = mx[1] - mx[0];
            assert!(
                rel(s, 1.37) < 0.03 && rel(s, 142.444 - 141.049) < 0.03,
                "{s}"
            );
        }
    }
    // Laven's case (x = 1000, n = 1.333): Debye ⊥ 141.048, 142.544; ∥ 140.188, 141.856.
    let drop = Droplet::new(1000.0 * 0.65 / (2.0 * PI), 650.0, real(1.333)).unwrap();
    let mx = p2_maxima(&drop, 138.0, 144.0, true);
    assert!((mx[0] - 141.048).abs() < 0.05 && (mx[1] - 142.544).abs() < 0.05);
    let mp = p2_maxima(&drop, 138.0, 144.0, false);
    assert!((mp[0] - 140.188).abs() < 0.05 && (mp[1] - 141.856).abs() < 0.05);
}

/// §2.3 and §2.7: the known failure of ray optics at the Brewster zero of ε∥ for p = 3.
/// The zero is at θᵢ = arctan n, i.e. Θ = 114.7° at 550 nm (sheet prints 114.7); near it the
/// geometric ∥ intensity vanishes like (θᵢ − θ_B)⁴, so at 110° it is < 1e-3 of ⊥, while the
/// Debye p = 3 ∥ term there is 888 times the geometric value (§2.7, x = 11 424) — geometric
/// optics is wrong by orders of magnitude there, and the p = 2 zero sits only 0.78° inside
/// the primary bow (§2.3).
#[test]
fn parallel_brewster_zero_is_where_geometric_optics_fails() {
    let n = daimon_n(550.0, 20.0).unwrap();
    let tb = n.atan();
    let th3 = fold_rad(deviation_rad(n, 3, tb).unwrap()).to_degrees();
    assert!((th3 - 114.7).abs() < 0.05, "p = 3 Brewster Θ {th3}");
    let (_, e_par) = order_amplitude_factor(n, 3, tb).unwrap();
    assert!(e_par.abs() < 1e-15);
    let th2 = fold_rad(deviation_rad(n, 2, tb).unwrap()).to_degrees();
    let tr2 = rainbow_angle_rad(n, 2).unwrap().to_degrees();
    assert!(
        (th2 - tr2 - 0.78).abs() < 0.01,
        "p = 2 Brewster offset {}",
        th2 - tr2
    );
    let drop = Droplet::new(1000.0, 550.0, real(n)).unwrap();
    let g = Geometric::new(3, GeometricTerms::NONE).unwrap();
    let (i_perp, i_par) = g.order_intensity(&drop, 3, 110f64.to_radians()).unwrap();
    assert!(i_par / i_perp < 1e-3, "∥/⊥ at 110° = {}", i_par / i_perp);
    assert!(i_par > 0.0);
}

/// Far from caustics the fringes average out: the solid-angle mean of the interference model
/// over 145–150° (x = 1e4; p = 0 and the two p = 2 branches; ≈ 100 fringes, 4001 points,
/// ≥ 25 per fringe) equals the incoherent window average within 1% (an unfinished fringe
/// leaves ≈ 1/100).
#[test]
fn interference_averages_to_the_incoherent_model() {
    let drop = drop_x(1e4, real(1.333));
    let gi = GeometricInterference::new(3, GeometricTerms::NONE).unwrap();
    let g = gi.incoherent();
    let (lo, hi) = (145f64.to_radians(), 150f64.to_radians());
    let n = 4001;
    let th: Vec<f64> = (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect();
    let v = gi.intensities(&drop, &th).unwrap();
    // Simpson in Θ with weight sin Θ.
    let h = (hi - lo) / (n - 1) as f64;
    let simpson = |f: &dyn Fn(usize) -> f64| {
        let mut s = f(0) + f(n - 1);
        for i in 1..n - 1 {
            s += if i % 2 == 1 { 4.0 } else { 2.0 } * f(i);
        }
        s * h / 3.0 / (lo.cos() - hi.cos())
    };
    let m1 = simpson(&|i| v.perp[i] * th[i].sin());
    let m2 = simpson(&|i| v.par[i] * th[i].sin());
    let mut want = (0.0, 0.0);
    for p in 0..=3 {
        let (a, b) = g.order_intensity_averaged(&drop, p, lo, hi).unwrap();
        want = (want.0 + a, want.1 + b);
    }
    assert!(rel(m1, want.0) < 0.01, "⊥ {m1} vs {}", want.0);
    assert!(rel(m2, want.1) < 0.01, "∥ {m2} vs {}", want.1);
}

/// Against Lorenz–Mie at x = 1000, m = 1.333 (10–20°, 1000 angles): the interference model
/// follows Mie's p = 0 / p = 1 / diffraction ripple — log-rms of its ratio to Mie measured
/// 0.12, against 0.38 for the incoherent model (bounds 0.2 and 0.3). Near forward
/// (0.2–5°) coherent diffraction matters: log-rms 0.50 coherent, 0.90 with diffraction added
/// incoherently (bound: coherent < 0.75 × incoherent).
#[test]
fn interference_follows_mie_ripple() {
    let drop = drop_x(1000.0, real(1.333));
    let logrms = |a: &[f64], b: &[f64]| {
        (a.iter()
            .zip(b)
            .map(|(a, b)| (a / b).ln().powi(2))
            .sum::<f64>()
            / a.len() as f64)
            .sqrt()
    };
    let grid = |lo: f64, hi: f64| -> Vec<f64> {
        (0..1000)
            .map(|i| (lo + (hi - lo) * i as f64 / 999.0f64).to_radians())
            .collect()
    };
    let th = grid(10.0, 20.0);
    let mie = MieModel.intensities(&drop, &th).unwrap();
    let coh = GeometricInterference::new(10, GeometricTerms::DIFFRACTION_ONLY)
        .unwrap()
        .intensities(&drop, &th)
        .unwrap();
    let inc = Geometric::new(10, GeometricTerms::DIFFRACTION_ONLY)
        .unwrap()
        .intensities(&drop, &th)
        .unwrap();
    let (lc, li) = (logrms(&coh.perp, &mie.perp), logrms(&inc.perp, &mie.perp));
    assert!(lc < 0.2 && li > 0.3, "coherent {lc}, incoherent {li}");
    let th = grid(0.2, 5.0);
    let mie = MieModel.intensities(&drop, &th).unwrap();
    let coh = GeometricInterference::new(10, GeometricTerms::DIFFRACTION_ONLY)
        .unwrap()
        .intensities(&drop, &th)
        .unwrap();
    let rays = GeometricInterference::new(10, GeometricTerms::NONE)
        .unwrap()
        .intensities(&drop, &th)
        .unwrap();
    let x = drop.x();
    let inc_d: Vec<f64> = rays
        .perp
        .iter()
        .zip(&th)
        .map(|(r, t)| r + diffraction_intensity(x, *t))
        .collect();
    let (lc, ld) = (logrms(&coh.perp, &mie.perp), logrms(&inc_d, &mie.perp));
    assert!(lc < 0.75 * ld, "coherent {lc}, incoherent diffraction {ld}");
}

/// No NaN or ∞ anywhere: both models at Θ = 0, π, exactly at the rainbow angles of
/// p = 2..6, on a 0.1° grid (P = 10 and 20), for small, rainbow-size and huge drops, with and without
/// absorption. Exactly at a caustic the point API is +∞ (documented), the model finite.
#[test]
fn every_intensity_is_finite() {
    let n = 1.333;
    let mut th: Vec<f64> = (0..=1800).map(|i| (0.1 * i as f64).to_radians()).collect();
    for p in 2..=6 {
        th.push(rainbow_angle_rad(n, p).unwrap());
    }
    th.extend([0.0, PI, 1e-12, PI - 1e-12]);
    let models: [&dyn ScatteringModel; 4] = [
        &Geometric::default(),
        &Geometric::new(20, GeometricTerms::ABSORPTION_ONLY).unwrap(),
        &GeometricInterference::default(),
        &GeometricInterference::new(20, GeometricTerms::ABSORPTION_ONLY).unwrap(),
    ];
    for x in [10.0, 1000.0, 1e5] {
        for m in [real(n), Complex64::new(n, 1e-4)] {
            let drop = drop_x(x, m);
            for model in models {
                let v = model.intensities(&drop, &th).unwrap();
                for (i, (a, b)) in v.perp.iter().zip(&v.par).enumerate() {
                    assert!(
                        a.is_finite() && b.is_finite() && *a >= 0.0 && *b >= 0.0,
                        "{} x {x} m {m} Θ {}: {a} {b}",
                        model.name(),
                        th[i].to_degrees()
                    );
                }
                let q = model.efficiencies(&drop).unwrap();
                assert!(q.q_ext.unwrap().is_finite() && q.g.unwrap().is_finite());
            }
        }
    }
    let drop = drop_x(1000.0, real(n));
    let g = Geometric::default();
    let tr = rainbow_angle_rad(n, 2).unwrap();
    let point = g.order_intensity_point(&drop, 2, tr).unwrap();
    assert!(point.0.is_infinite() && !point.0.is_nan());
    let safe = g.order_intensity(&drop, 2, tr).unwrap();
    assert!(safe.0.is_finite() && safe.0 > 0.0);
    assert_eq!(g.name(), "geometric");
    assert_eq!(
        GeometricInterference::default().name(),
        "geometric-interference"
    );
}

/// Absorption (m = 1.333 + 1e-4 i, x = 1000: 4kx = 0.4 per unit cos θₜ): q_abs from the
/// closed form over all internal paths equals 1 − Σ_{p≤2000} E_p/π to 1e-9 (the tail is
/// far smaller with absorption), q_sca + q_abs = q_ext, and without the absorption flag the
/// same drop absorbs nothing.
#[test]
fn absorption_bookkeeping() {
    let drop = drop_x(1000.0, Complex64::new(1.333, 1e-4));
    let g = Geometric::new(MAX_ORDER, GeometricTerms::ALL).unwrap();
    let q = g.efficiencies(&drop).unwrap();
    let (mut e1, mut e2) = (0.0, 0.0);
    for p in 0..=MAX_ORDER {
        let (a, b) = g.order_energy(&drop, p).unwrap();
        e1 += a;
        e2 += b;
    }
    let q_abs = q.q_abs.unwrap();
    assert!(q_abs > 0.1 && q_abs < 0.5, "{q_abs}");
    assert!((q_abs - (1.0 - 0.5 * (e1 + e2) / PI)).abs() < 1e-9);
    assert!((q.q_sca.unwrap() + q_abs - q.q_ext.unwrap()).abs() < 1e-15);
    assert!((q.q_ext.unwrap() - 2.0).abs() < 1e-9);
    let q0 = Geometric::new(10, GeometricTerms::DIFFRACTION_ONLY)
        .unwrap()
        .efficiencies(&drop)
        .unwrap();
    assert_eq!(q0.q_abs, Some(0.0));
}

/// Bad input is an error naming the parameter, never a panic.
#[test]
fn bad_input_is_an_error() {
    let drop = drop_x(1000.0, real(1.333));
    assert!(Geometric::new(MAX_ORDER + 1, GeometricTerms::ALL).is_err());
    assert!(GeometricInterference::new(u32::MAX, GeometricTerms::ALL).is_err());
    let g = Geometric::default();
    let e = g.order_intensity(&drop, MAX_ORDER + 1, 1.0).unwrap_err();
    assert!(e.to_string().contains("p = 2001"), "{e}");
    assert!(g.order_intensity(&drop, 2, -0.1).is_err());
    assert!(g.order_intensity(&drop, 2, f64::NAN).is_err());
    assert!(g.order_intensity_averaged(&drop, 2, 1.0, 1.0).is_err());
    assert!(g.bucket_intensities(&drop, &[0.0]).is_err());
    assert!(g.bucket_intensities(&drop, &[0.0, 2.0, 1.0]).is_err());
    assert!(g.intensities(&drop, &[4.0]).is_err());
    let bubble = drop_x(1000.0, real(0.75));
    let e = g.intensities(&bubble, &[1.0]).unwrap_err();
    assert!(e.to_string().contains("m_re"), "{e}");
    assert!(g.efficiencies(&bubble).is_err());
    assert!(rainbow_angle_rad(1.333, 1).is_err());
    assert!(rainbow_incidence_rad(2.5, 2).is_err());
    assert!(fresnel_r(1.333, 2.0).is_err());
    assert!(branches(1.333, 2, 4.0).is_err());
    assert!(deviation_rad(1.0, 2, 0.1).is_err());
}

/// Against Lorenz–Mie for large drops (x = 10⁴, 3·10⁴; k = 0, 1e-5, 1e-4; P = 200 with
/// diffraction). The ray picture's efficiencies are its x → ∞ limit: q_abs within 1%
/// (measured ≤ 0.23%), g within 1e-3 (measured ≤ 6.7e-4, k = 0), q_ext = 2 against Mie's
/// 2 + O(x^{−2/3}) edge term (measured +4.9e-3 at x = 10⁴; bound 0.01).
#[test]
fn efficiencies_match_mie_for_large_drops() {
    for (x, k) in [(1e4, 0.0), (1e4, 1e-5), (1e4, 1e-4), (3e4, 1e-5)] {
        let d = drop_x(x, Complex64::new(1.333, k));
        let m = MieModel.efficiencies(&d).unwrap();
        let g = Geometric::new(200, GeometricTerms::ALL)
            .unwrap()
            .efficiencies(&d)
            .unwrap();
        let (ma, ga) = (m.q_abs.unwrap(), g.q_abs.unwrap());
        if k > 0.0 {
            assert!(rel(ga, ma) < 0.01, "x {x} k {k}: q_abs {ga} vs Mie {ma}");
        } else {
            assert_eq!(ga, 0.0);
        }
        assert!(
            (g.g.unwrap() - m.g.unwrap()).abs() < 1e-3,
            "x {x} k {k}: g {:?} vs {:?}",
            g.g,
            m.g
        );
        assert!((g.q_ext.unwrap() - 2.0).abs() < 1e-7);
        assert!((m.q_ext.unwrap() - g.q_ext.unwrap()).abs() < 0.01);
    }
}

/// The continuation sweep ([`Geometric::order_intensities`], which `intensities` uses) gives
/// [`Geometric::order_intensity`]'s values, the per-angle bracketed root search kept as the
/// oracle: every order 0..=12, drops from x = 60 to 6000 with and without absorption and an
/// index near the p = 2 limit, 2001 angles with both ends, a shuffled copy. Both find each
/// root to the last bits of θᵢ and integrate windows to 10⁻¹³ relative, so 1e-9 relative
/// leaves four orders of magnitude for what the two differ by (where the two roots differ by
/// an ulp, the intensity moves by ulp × d ln I/dθᵢ, ≲ 1e-12 outside the caustic windows).
#[test]
fn sweep_matches_the_per_angle_oracle() {
    let mut theta: Vec<f64> = (0..=2000).map(|i| PI * i as f64 / 2000.0).collect();
    theta.push(rainbow_angle_rad(1.333, 2).unwrap());
    let mut shuffled = theta.clone();
    // A fixed permutation (a multiplicative hash of each angle), so the sweep must sort.
    shuffled.sort_by_key(|t| ((t * 1e6) as u64).wrapping_mul(2654435761) % 1000003);
    for (x, m) in [
        (60.0, Complex64::new(1.333, 0.0)),
        (1000.0, Complex64::new(1.333, 1e-5)),
        (6000.0, Complex64::new(1.3335, 2e-9)),
        (3000.0, Complex64::new(1.95, 1e-4)),
    ] {
        let drop = drop_x(x, m);
        let g = Geometric::default();
        for p in 0..=12 {
            for angles in [&theta, &shuffled] {
                let (perp, par) = g.order_intensities(&drop, p, angles).unwrap();
                for (j, &t) in angles.iter().enumerate() {
                    let (a, b) = g.order_intensity(&drop, p, t).unwrap();
                    let close = |u: f64, v: f64| (u - v).abs() <= 1e-9 * u.abs().max(v.abs());
                    assert!(
                        close(perp[j], a) && close(par[j], b),
                        "x {x} m {m} p {p} θ {}°: sweep ({}, {}) oracle ({a}, {b})",
                        t.to_degrees(),
                        perp[j],
                        par[j]
                    );
                }
            }
        }
    }
}

/// The size sum with the ray branches found once ([`ScatteringModel::size_sum`] of
/// Geometric) equals the per-radius sum it replaces (`size_sum_by_radius`, the default every
/// model has): a 500 µm rain drop distribution at 16 radii with water's absorption at 550 nm
/// (the Taylor path of the chord absorption), without absorption, and with an absorption
/// strong enough (4kx·P > 1) for the exact path; with and without angles; P = 3 and 10.
/// Both add the same terms in a different order, so 1e-9 relative is loose by six orders.
#[test]
fn size_sum_matches_the_per_radius_sum() {
    use droplet::scatter::distribution::SizeDistribution;
    use droplet::scatter::size_sum::{SizeJob, size_sum_by_radius};
    let theta: Vec<f64> = (0..=1800).map(|i| PI * i as f64 / 1800.0).collect();
    let quad = SizeDistribution::parse("lognormal:0.1", 500.0)
        .unwrap()
        .quadrature(16)
        .unwrap();
    let (radii, weights) = (quad.radii_um(), quad.weights());
    for (m, orders) in [
        (Complex64::new(1.3335, 1.96e-9), 10),
        (Complex64::new(1.3335, 0.0), 3),
        (Complex64::new(1.3335, 1e-4), 10),
    ] {
        let g = Geometric::new(orders, GeometricTerms::ALL).unwrap();
        for angles in [Some(&theta[..]), None] {
            let job = SizeJob {
                radii_um: radii,
                weights,
                wavelength_nm: 550.0,
                m,
                theta_rad: angles,
            };
            let fast = g.size_sum(&job).unwrap();
            let slow = size_sum_by_radius(&g, &job).unwrap();
            let close = |u: f64, v: f64| (u - v).abs() <= 1e-9 * u.abs().max(v.abs());
            for (j, t) in theta.iter().enumerate().take(fast.perp.len()) {
                assert!(
                    close(fast.perp[j], slow.perp[j]) && close(fast.par[j], slow.par[j]),
                    "m {m} P {orders} θ {}°: ({}, {}) against ({}, {})",
                    t.to_degrees(),
                    fast.perp[j],
                    fast.par[j],
                    slow.perp[j],
                    slow.par[j]
                );
            }
            assert_eq!(fast.perp.len(), slow.perp.len());
            assert!(close(fast.a2, slow.a2));
            for (a, b) in [
                (fast.ext, slow.ext),
                (fast.sca, slow.sca),
                (fast.abs, slow.abs),
                (fast.sca_g, slow.sca_g),
            ] {
                assert!(close(a.unwrap(), b.unwrap()), "{a:?} {b:?}");
            }
        }
    }
}
