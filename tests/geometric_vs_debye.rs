//! Geometric optics order by order against the Debye term of the same order (formula sheet
//! §2.7): a = 1 mm, λ = 550 nm, n = 1.334683 (x = 11 424). The Debye term's |S_p|²/x² is
//! averaged over ±0.5° (2001 points, sin θ weights) to remove the interference of the two
//! geometric branches, then divided by the geometric Σ ε²𝒟 at the centre.
//!
//! The sheet measured: p = 0 at 60°, 90°, 120°: 1.0000 (⊥), 1.0000–1.0008 (∥); p = 1 at 20°,
//! 40°, 60°: 1.0001–1.0006, 1.0001–1.0004; p = 2 at 150°, 160°, 170°: 0.992–1.011,
//! 1.004–1.068; p = 3 at 100°, 120°: 1.000, 0.989 (⊥), 1.014, 1.021 (∥); and at 110°, next
//! to the ∥ Brewster zero of p = 3, ∥ 888 (geometric optics → 0, the wave result does not).
//! Measured here (`-- --nocapture`): the same to the sheet's digits, e.g. p = 2 at 160°
//! 1.0114 ⊥ and 1.0681 ∥, p = 3 at 120° 0.9886 and 1.0211, and 887.5 at 110° ∥.

use droplet::scatter::debye::Debye;
use droplet::scatter::geometric::{Geometric, GeometricTerms};
use droplet::scatter::model::{Droplet, ScatteringModel};
use num_complex::Complex64;

fn ratio(drop: &Droplet, p: u32, deg: f64) -> (f64, f64) {
    let n = 2001;
    let theta: Vec<f64> = (0..n)
        .map(|i| (deg - 0.5 + i as f64 / (n - 1) as f64).to_radians())
        .collect();
    let w: Vec<f64> = theta.iter().map(|t| t.sin()).collect();
    let sw: f64 = w.iter().sum();
    let i = Debye::new(p).unwrap().intensities(drop, &theta).unwrap();
    let avg = |v: &[f64]| v.iter().zip(&w).map(|(a, b)| a * b).sum::<f64>() / sw;
    let g = Geometric::new(p.max(1), GeometricTerms::NONE).unwrap();
    let (gp, gq) = g.order_intensity(drop, p, deg.to_radians()).unwrap();
    (avg(&i.perp) / gp, avg(&i.par) / gq)
}

/// Within 2 % where the sheet found agreement within 2 %; for p = 2 ∥, where the sheet's own
/// ratios reach 1.068 (the ∥ amplitude varies fastest there, near its Brewster zero inside
/// the bow), within the sheet's range plus 1 %.
#[test]
fn geometric_matches_debye_terms_away_from_caustics() {
    let drop = Droplet::new(1000.0, 550.0, Complex64::new(1.334683, 0.0)).unwrap();
    assert!((drop.x() - 11424.0).abs() < 1.0);
    type Case<'a> = (u32, &'a [f64], f64, (f64, f64));
    let cases: &[Case] = &[
        (0, &[60.0, 90.0, 120.0], 0.02, (0.98, 1.02)),
        (1, &[20.0, 40.0, 60.0], 0.02, (0.98, 1.02)),
        (2, &[150.0, 160.0, 170.0], 0.02, (0.994, 1.078)),
        (3, &[100.0, 120.0], 0.02, (0.98, 1.031)),
    ];
    for &(p, angles, tol_perp, (lo_par, hi_par)) in cases {
        for &deg in angles {
            let (rp, rq) = ratio(&drop, p, deg);
            println!("p = {p}, {deg}°: Debye/geometric ⊥ {rp:.4}, ∥ {rq:.4}");
            assert!((rp - 1.0).abs() < tol_perp, "p = {p} {deg}°: ⊥ ratio {rp}");
            assert!(rq > lo_par && rq < hi_par, "p = {p} {deg}°: ∥ ratio {rq}");
        }
    }
}

/// The known failure: at 110°, p = 3, parallel polarisation, geometric optics sits near the
/// Fresnel zero (Brewster) and the Debye term does not: the sheet's ratio is 888. Asserted:
/// above 100, while ⊥ there still agrees within 2 %.
#[test]
fn geometric_fails_at_the_brewster_zero() {
    let drop = Droplet::new(1000.0, 550.0, Complex64::new(1.334683, 0.0)).unwrap();
    let (rp, rq) = ratio(&drop, 3, 110.0);
    println!("p = 3, 110°: ⊥ {rp:.4}, ∥ {rq:.1}");
    assert!((rp - 1.0).abs() < 0.02, "⊥ {rp}");
    assert!(rq > 100.0, "∥ Debye/geometric = {rq}");
}
