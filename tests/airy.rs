//! Airy theory against the formula sheet's Airy computations (§3.3, §3.5), which an
//! independent Python implementation produced (it also verified Airy's integral against
//! direct quadrature, §3.1).

use droplet::scatter::airy::{bow_intensity, wavefront_h};
use droplet::scatter::geometric::rainbow_angle_rad;

/// Local extrema of f on a grid of step `step_deg` over [lo, hi] degrees, refined by a
/// parabola through the three grid points: (angle_deg, value, is_max).
fn extrema(f: impl Fn(f64) -> f64, lo: f64, hi: f64, step_deg: f64) -> Vec<(f64, f64, bool)> {
    let n = ((hi - lo) / step_deg).round() as usize;
    let v: Vec<f64> = (0..=n)
        .map(|i| f((lo + i as f64 * step_deg).to_radians()))
        .collect();
    let mut out = Vec::new();
    for i in 1..n {
        let (a, b, c) = (v[i - 1], v[i], v[i + 1]);
        let is_max = b > a && b >= c;
        if is_max || (b < a && b <= c) {
            let denom = a - 2.0 * b + c;
            let shift = if denom != 0.0 {
                0.5 * (a - c) / denom
            } else {
                0.0
            };
            let peak = b - 0.25 * (a - c) * shift;
            out.push((lo + (i as f64 + shift) * step_deg, peak, is_max));
        }
    }
    out
}

const N_550: f64 = 1.334683; // Daimon 20 °C at 550 nm, as printed in the sheet's tables

fn x_of(radius_um: f64, wl_nm: f64) -> f64 {
    droplet::size_parameter(radius_um, wl_nm)
}

/// §3.3: the maxima and minima of Ai²(−w) sit at w = 1.018793, 3.248198, … and 2.338107, …,
/// so Θ_k = Θ_R + w_k h^{1/3} x^{−2/3}. The sheet tabulates them for a = 5 µm … 2 mm at
/// 550 nm. Removing the azimuthal factor 1/sin Θ (multiplying by sin Θ) leaves Ai² alone; its
/// extrema are compared to the 3 printed decimals (±0.0006° for rounding and refinement).
#[test]
fn supernumerary_positions() {
    let rows = [
        (5.0, 144.829, 159.409, 153.457),
        (10.0, 142.363, 151.548, 147.799),
        (50.0, 139.602, 142.743, 141.460),
        (250.0, 138.657, 139.731, 139.293),
        (1000.0, 138.361, 138.787, 138.613),
        (2000.0, 138.289, 138.557, 138.448),
    ];
    for (a, max1, max2, min1) in rows {
        let x = x_of(a, 550.0);
        let f = |t: f64| bow_intensity(x, N_550, 2, t, 1.0).unwrap().0 * t.sin();
        let ex = extrema(f, 138.2, 165.0, 0.0005);
        let maxima: Vec<f64> = ex.iter().filter(|e| e.2).map(|e| e.0).collect();
        let minima: Vec<f64> = ex.iter().filter(|e| !e.2).map(|e| e.0).collect();
        for (got, want) in [(maxima[0], max1), (maxima[1], max2), (minima[0], min1)] {
            assert!((got - want).abs() < 6e-4, "a = {a} µm: {got} vs {want}");
        }
    }
    assert!((rainbow_angle_rad(N_550, 2).unwrap().to_degrees() - 138.166).abs() < 1e-3);
}

/// §3.5, the Airy columns: the maxima of the whole ⊥ intensity (with 1/sin Θ) and their
/// values of |S|²/x², printed to 2–3 decimals in angle and 3 digits in value. Allowed: 0.6 %
/// in value (3 digits); in angle, half a unit of the last printed decimal for the 2-decimal
/// rows, and 2e-3° for the 3-decimal rows: the sheet located these maxima on an angle grid,
/// and its 3-decimal peaks scatter by up to ±1.4e-3° around the parabola-refined maxima, with
/// either sign (138.6592 vs 138.658 here, 138.9226 vs 138.924 in Laven's case), while the
/// pure Ai² extrema of §3.3 agree with ours to 6e-4°.
#[test]
fn airy_peaks_of_the_formula_sheet() {
    let rows: [(f64, [f64; 3], [f64; 3], f64); 4] = [
        (10.0, [142.55, 151.63, 158.10], [0.378, 0.296, 0.311], 0.006),
        (50.0, [139.62, 142.75, 144.96], [0.608, 0.398, 0.346], 0.006),
        (
            250.0,
            [138.658, 139.732, 140.488],
            [1.020, 0.638, 0.534],
            0.002,
        ),
        (
            1000.0,
            [138.361, 138.787, 139.087],
            [1.610, 0.993, 0.824],
            0.002,
        ),
    ];
    for (a, angles, values, tol_deg) in rows {
        let x = x_of(a, 550.0);
        let f = |t: f64| bow_intensity(x, N_550, 2, t, 1.0).unwrap().0;
        let maxima: Vec<(f64, f64, bool)> = extrema(f, 138.2, 165.0, 0.0005)
            .into_iter()
            .filter(|e| e.2)
            .collect();
        for k in 0..3 {
            let (got, val, _) = maxima[k];
            assert!(
                (got - angles[k]).abs() < tol_deg,
                "a = {a}: max {k} at {got} vs {}",
                angles[k]
            );
            assert!(
                (val - values[k]).abs() < 6e-3 * values[k],
                "a = {a}: max {k} value {val} vs {}",
                values[k]
            );
        }
    }
}

/// §3.3 and §3.5, Laven's case (x = 1000, λ = 650 nm, n = 1.333, ⊥): Ai² maxima 138.913,
/// 141.083, 142.612, 143.919 and minima 140.197, 141.900, 143.294; with 1/sin Θ the maxima
/// are 138.924, 141.084, 142.616 with values 0.719, 0.460, 0.392. Laven himself reports a
/// broad maximum near 139° and supernumeraries near 141.1° and 142.6° (philiplaven.com/p8a).
#[test]
fn lavens_case() {
    let (x, n) = (1000.0, 1.333);
    let pure = |t: f64| bow_intensity(x, n, 2, t, 1.0).unwrap().0 * t.sin();
    let ex = extrema(pure, 138.0, 145.0, 0.0005);
    let maxima: Vec<f64> = ex.iter().filter(|e| e.2).map(|e| e.0).collect();
    let minima: Vec<f64> = ex.iter().filter(|e| !e.2).map(|e| e.0).collect();
    for (got, want) in maxima.iter().zip([138.913, 141.083, 142.612, 143.919]) {
        assert!((got - want).abs() < 6e-4, "max {got} vs {want}");
    }
    for (got, want) in minima.iter().zip([140.197, 141.900, 143.294]) {
        assert!((got - want).abs() < 6e-4, "min {got} vs {want}");
    }
    let whole = |t: f64| bow_intensity(x, n, 2, t, 1.0).unwrap().0;
    let peaks: Vec<(f64, f64, bool)> = extrema(whole, 138.0, 145.0, 0.0005)
        .into_iter()
        .filter(|e| e.2)
        .collect();
    for ((got, val, _), (want, want_val)) in
        peaks
            .iter()
            .zip([(138.924, 0.719), (141.084, 0.460), (142.616, 0.392)])
    {
        // Angle tolerance as in `airy_peaks_of_the_formula_sheet` (the sheet's grid).
        assert!(
            (got - want).abs() < 2e-3 && (val - want_val).abs() < 6e-3 * want_val,
            "{got} {val} vs {want} {want_val}"
        );
    }
}

/// The geometric limit (§3.2): away from the bow the Airy envelope, Ai² → 1/(2π√w) on
/// average, gives ε² sin θ_{i,R}/(sin Θ √(h δ)). Checked by averaging over many fringes at
/// x = 1e5, where δ = 2° holds ~ 90 fringes per degree: within 1 %.
#[test]
fn geometric_limit_of_the_envelope() {
    let (x, n) = (1e5, N_550);
    let h = wavefront_h(n, 2).unwrap();
    let tr = rainbow_angle_rad(n, 2).unwrap();
    let ti = ((n * n - 1.0) / 3.0f64).sqrt().acos();
    let (lo, hi) = (tr + 1.5f64.to_radians(), tr + 2.5f64.to_radians());
    let steps = 200_000;
    let mut airy = 0.0;
    let mut geo = 0.0;
    for i in 0..steps {
        let t = lo + (hi - lo) * (i as f64 + 0.5) / steps as f64;
        airy += bow_intensity(x, n, 2, t, 1.0).unwrap().0;
        let e = droplet::scatter::airy::rainbow_fresnel(n, 2).0;
        geo += e * e * ti.sin() / (t.sin() * (h * (t - tr)).sqrt());
    }
    assert!(
        (airy / geo - 1.0).abs() < 0.01,
        "Airy / geometric envelope = {}",
        airy / geo
    );
}

/// Airy against the Debye p = 2 term (exact for the primary bow alone), perpendicular
/// polarisation, 550 nm, n = 1.334683. Formula sheet §3.5 measured: peak positions within
/// 0.01° for a ≥ 250 µm and main-peak intensity within 2 % (Debye/Airy = 0.981 at 250 µm,
/// 0.993 at 1 mm); Airy overestimates the supernumeraries (+2.5 % at 1 mm for the first).
/// Asserted: each of the first three maxima within the sheet's own |Airy − Debye| for it plus
/// 3e-3° (each of the sheet's two values carries its ±1.4e-3° grid error, see
/// `airy_peaks_of_the_formula_sheet`; at 250 µm 0.003°, 0.009°, 0.015°, at 1 mm 0.000°, 0.000°,
/// 0.003°), peak 1 ratio within 2 %, Airy ≥ Debye at the supernumeraries, and Debye's own
/// peak angles and values to the sheet's printed digits.
#[test]
fn airy_agrees_with_debye_for_large_drops_perpendicular() {
    use droplet::scatter::debye::Debye;
    use droplet::scatter::model::{Droplet, ScatteringModel};
    use num_complex::Complex64;
    for (a, debye_peaks, debye_values, sheet_airy) in [
        (
            250.0,
            [138.655, 139.723, 140.473],
            [1.001, 0.599, 0.485],
            [138.658, 139.732, 140.488],
        ),
        (
            1000.0,
            [138.361, 138.787, 139.084],
            [1.598, 0.969, 0.794],
            [138.361, 138.787, 139.087],
        ),
    ] {
        let drop = Droplet::new(a, 550.0, Complex64::new(N_550, 0.0)).unwrap();
        let x = drop.x();
        let (lo, hi, step) = (138.2, 141.0, 0.0005);
        let grid: Vec<f64> = (0..=((hi - lo) / step) as usize)
            .map(|i| (lo + i as f64 * step).to_radians())
            .collect();
        let debye = Debye::new(2)
            .unwrap()
            .intensities(&drop, &grid)
            .unwrap()
            .perp;
        let lookup = |t: f64| debye[((t.to_degrees() - lo) / step).round() as usize];
        let d_peaks: Vec<(f64, f64, bool)> = extrema(lookup, lo, hi - step, step)
            .into_iter()
            .filter(|e| e.2)
            .collect();
        let airy = |t: f64| bow_intensity(x, N_550, 2, t, 1.0).unwrap().0;
        let a_peaks: Vec<(f64, f64, bool)> = extrema(airy, lo, hi - step, step)
            .into_iter()
            .filter(|e| e.2)
            .collect();
        for k in 0..3 {
            assert!(
                (d_peaks[k].0 - debye_peaks[k]).abs() < 2e-3,
                "a={a}: Debye max {k} at {} vs sheet {}",
                d_peaks[k].0,
                debye_peaks[k]
            );
            assert!(
                (d_peaks[k].1 - debye_values[k]).abs() < 6e-3 * debye_values[k],
                "a={a}: Debye value {} vs {}",
                d_peaks[k].1,
                debye_values[k]
            );
            let allowed = (sheet_airy[k] - debye_peaks[k]).abs() + 3e-3;
            assert!(
                (a_peaks[k].0 - d_peaks[k].0).abs() < allowed,
                "a={a}: Airy max {k} at {} vs Debye {}",
                a_peaks[k].0,
                d_peaks[k].0
            );
        }
        let ratio = d_peaks[0].1 / a_peaks[0].1;
        assert!(
            (ratio - 1.0).abs() < 0.02,
            "a={a}: Debye/Airy at peak 1 = {ratio}"
        );
        assert!(
            a_peaks[1].1 >= d_peaks[1].1 && a_peaks[2].1 >= d_peaks[2].1,
            "a={a}: Airy should overestimate the supernumeraries"
        );
    }
}

/// The known failure (formula sheet §3.5): at a = 10 µm, parallel polarisation, the Brewster
/// zero of ε∥ lies within 0.8° of Θ_R and Airy's constant-amplitude wavefront is wrong: Debye's
/// first ∥ maximum is at 138.06°, Airy's at 142.55°. Asserted: more than 1° apart.
#[test]
fn airy_fails_for_small_drops_parallel() {
    use droplet::scatter::debye::Debye;
    use droplet::scatter::model::{Droplet, ScatteringModel};
    use num_complex::Complex64;
    let drop = Droplet::new(10.0, 550.0, Complex64::new(N_550, 0.0)).unwrap();
    let (lo, hi, step) = (137.0, 160.0, 0.005);
    let grid: Vec<f64> = (0..=((hi - lo) / step) as usize)
        .map(|i| (lo + i as f64 * step).to_radians())
        .collect();
    let debye = Debye::new(2)
        .unwrap()
        .intensities(&drop, &grid)
        .unwrap()
        .par;
    let lookup = |t: f64| debye[((t.to_degrees() - lo) / step).round() as usize];
    let d_first = extrema(lookup, lo, hi - step, step)
        .into_iter()
        .find(|e| e.2)
        .unwrap()
        .0;
    let airy = |t: f64| bow_intensity(drop.x(), N_550, 2, t, 1.0).unwrap().1;
    let a_first = extrema(airy, lo, hi - step, step)
        .into_iter()
        .find(|e| e.2)
        .unwrap()
        .0;
    assert!(
        (d_first - 138.06).abs() < 0.02,
        "Debye ∥ first max {d_first}"
    );
    assert!(
        (a_first - d_first).abs() > 1.0,
        "Airy {a_first} vs Debye {d_first}"
    );
}
