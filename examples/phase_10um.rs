//! The phase function of one 10 µm water drop at 550 nm by Lorenz–Mie theory, printed at a
//! few angles, with two checks a user can trust: the phase function integrates to 1 over the
//! sphere (Gauss–Legendre in cos θ, exact for the Mie series' polynomial degree), and its
//! mean cosine matches the g that Mie theory gives from the coefficients.
//!
//! Run: `cargo run --release --example phase_10um`

use droplet::quadrature::gauss_legendre;
use droplet::scatter::mie::Mie;
use droplet::water::{IndexModel, Water};
use num_complex::Complex64;

fn main() -> droplet::Result<()> {
    let (radius_um, wavelength_nm) = (10.0, 550.0);
    let m = Water::new(IndexModel::Iapws, 20.0)?.index(wavelength_nm)?;
    let x = droplet::size_parameter(radius_um, wavelength_nm);
    let mut mie = Mie::new();
    let solution = mie.solve(x, m)?;
    let q = solution.efficiencies();
    println!(
        "a = {radius_um} µm, λ = {wavelength_nm} nm, m = {:.6} + {:.3e} i, x = {x:.3}",
        m.re, m.im
    );
    println!(
        "Q_ext = {:.6}, Q_sca = {:.6}, g = {:.6}",
        q.q_ext, q.q_sca, q.g
    );

    let shown_deg = [0.0, 1.0, 5.0, 30.0, 90.0, 138.0, 145.0, 180.0];
    let theta: Vec<f64> = shown_deg.iter().map(|d: &f64| d.to_radians()).collect();
    let p = phase(&solution, &theta, q.q_sca)?;
    println!("{:>8}  {:>12}", "θ (°)", "p (1/sr)");
    for (d, v) in shown_deg.iter().zip(&p) {
        println!("{d:>8.1}  {v:>12.5e}");
    }

    // ∫ p dΩ = 2π ∫ p dμ: |S|² of an N-term series has degree 2N in μ, so N + 1 nodes are exact.
    let nodes = solution.terms() + 1;
    let (mu, w) = gauss_legendre(nodes)?;
    let theta: Vec<f64> = mu.iter().map(|m| m.acos()).collect();
    let p = phase(&solution, &theta, q.q_sca)?;
    let two_pi = 2.0 * std::f64::consts::PI;
    let norm: f64 = two_pi * p.iter().zip(&w).map(|(p, w)| p * w).sum::<f64>();
    let g: f64 = two_pi
        * p.iter()
            .zip(&w)
            .zip(&mu)
            .map(|((p, w), m)| p * w * m)
            .sum::<f64>();
    println!(
        "∫ p dΩ = {norm:.15} ({nodes} Gauss nodes); ⟨cos θ⟩ = {g:.12} against Mie's g = {:.12}",
        q.g
    );
    // Both are exact up to rounding in sums of ~10³ terms.
    assert!((norm - 1.0).abs() < 1e-11, "normalisation {norm}");
    assert!((g - q.g).abs() < 1e-11, "asymmetry {g} against {}", q.g);
    Ok(())
}

fn phase(
    solution: &droplet::scatter::mie::MieSolution<'_>,
    theta: &[f64],
    q_sca: f64,
) -> droplet::Result<Vec<f64>> {
    let mut s1 = vec![Complex64::default(); theta.len()];
    let mut s2 = s1.clone();
    solution.amplitudes(theta, &mut s1, &mut s2)?;
    Ok(solution.phase_function(&s1, &s2, q_sca))
}
