//! [`GeometricInterference`]: the rays of [`super`] added coherently with their phases
//! (van de Hulst 1957, §12.3).

use std::f64::consts::PI;

use num_complex::Complex64;
use rayon::prelude::*;

use super::rays::{Fresnel, Optics, RayPoint, rainbow_angle_rad};
use super::{
    Geometric, GeometricTerms, ascending, check_drop, diffraction_amplitude, efficiencies_common,
};
use crate::error::{Range, Result};
use crate::scatter::model::{
    Droplet, Intensities, ModelEfficiencies, ScatteringModel, check_angles,
};

/// Ray optics with interference, a [`ScatteringModel`] (name `geometric-interference`).
///
/// Each branch j of each order p ≤ P contributes the complex amplitude (Bohren & Huffman
/// convention, e^{−iωt}, scattered field e^{ikr}/(−ikr) S)
///
/// ```text
/// S_j = −i x ε_j √(𝒟_j T_j) e^{iΦ_j} (−i)^{N_j},   Φ_j = 2x (p n cos θₜ − cos θᵢ),
/// ```
///
/// * Φ is the optical path of the ray relative to a ray scattered at the centre of the
///   drop (phase k z at the entry point z = −a cos θᵢ, n k 2a cos θₜ per chord, −k û·Q at
///   the exit point Q, û·Q = a cos θᵢ): van de Hulst's σ = 2x(sin τ − pn sin τ′) in his
///   glancing angles τ = π/2 − θᵢ, τ′ = π/2 − θₜ, i.e. σ = 2x(cos θᵢ − pn cos θₜ), with the
///   sign of the e^{−iωt} convention, Φ = −σ (§12.3; formula sheet §2.4). The p = 0 ray
///   has no chord: Φ = −2x cos θᵢ, and its reflection phase is the sign of ε₀ = r.
/// * The −i turns the ray's far field √(dσ/dΩ) e^{iΦ}/r into S (S = −ikr E e^{−ikr}).
/// * N_j counts the focal lines the ray crosses, each a phase −π/2 (the Gouy shift in
///   e^{−iωt}; from 2-D stationary phase of the exit wavefront). Derived here:
///   in the plane of incidence the neighbouring rays cross once per chord except the chord
///   where β′_k = 1 − 2k dθₜ/dθᵢ changes sign, plus once after exit if 0 < D′ < 1, which
///   sums to N_m = p for D′ > 0 and p − 1 for D′ < 0 (p ≥ 1; N_m = 0 for p = 0). The
///   sagittal focal line is the axis: N_s is the number of sign changes of the ray's
///   distance from the axis along its path (entry, the p vertices β_k = θᵢ + k(π − 2θₜ),
///   then −sin D at infinity). For p = 2 the branch θᵢ > θᵢ,R gets one −π/2 more than the
///   other, the rule the formula sheet §2.4 found against Debye (its +π/2 is the complex
///   conjugate convention).
/// * ε carries its sign (r < 0 for ⊥ at the outer surface); the ⊥ and ∥ bases are
///   ŝ = e_⊥ and p̂ = ŝ × k̂ = e_θ for every ray in the scattering plane, so rays exiting
///   on either side of the axis add without extra signs.
/// * T_j = exp(−4kx p cos θₜ) is the chord absorption, applied as √T to the amplitude.
///
/// Diffraction ([`diffraction_amplitude`], real) is added coherently to both S₁ and S₂ at
/// every angle if enabled: near forward it interferes with p = 1 as it should (against Mie
/// at x = 1000, m = 1.333, 0.2–5°, the log-rms ratio is 0.50 coherent and 0.90 with the
/// diffraction added incoherently); at large angles the Fraunhofer tail is weak (< 1% of
/// the intensity for x ≥ 1000) but its ripple is not in the sphere's true pattern (see
/// [`diffraction_intensity`](super::diffraction_intensity); at 10–20° it costs 0.12 against
/// 0.10 without diffraction).
///
/// Near a caustic of order p (within [`Geometric::caustic_window_rad`] of its rainbow, of 0
/// or of π) the stationary-phase amplitude is invalid; that order is then added
/// incoherently as its window-averaged intensity, so every value is finite. Far from
/// caustics, averaged over many fringes, the intensity equals [`Geometric`]'s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GeometricInterference {
    geometric: Geometric,
}

impl GeometricInterference {
    /// Orders 0..=`max_order` and the given terms.
    pub fn new(max_order: u32, terms: GeometricTerms) -> Result<Self> {
        Ok(Self {
            geometric: Geometric::new(max_order, terms)?,
        })
    }

    /// The incoherent model with the same settings.
    pub fn incoherent(&self) -> Geometric {
        self.geometric
    }

    /// The coherent sum (S₁, S₂)/x of the branches of order p at Θ (so that |S/x|² is in
    /// the |S|²/x² units of the intensities), or `None` within the caustic window of that
    /// order, where the stationary-phase amplitude does not hold. No diffraction.
    pub fn order_amplitudes(
        &self,
        drop: &Droplet,
        p: u32,
        theta_rad: f64,
    ) -> Result<Option<(Complex64, Complex64)>> {
        let g = &self.geometric;
        let o = g.optics(drop, p)?;
        Range::closed(0.0, PI).check("theta_rad", theta_rad)?;
        let w = g.caustic_window_rad(drop, p)?;
        let near_rainbow = rainbow_angle_rad(o.n, p)
            .map(|tr| (theta_rad - tr).abs() < w)
            .unwrap_or(false);
        if near_rainbow || theta_rad < w || theta_rad > PI - w {
            return Ok(None);
        }
        let x = drop.x();
        let kx2 = 0.5 * o.kx4;
        let sin_theta = theta_rad.sin();
        let mut s1 = Complex64::new(0.0, 0.0);
        let mut s2 = Complex64::new(0.0, 0.0);
        o.for_each_branch(theta_rad, |ti| {
            let dd = o.d_deviation(ti);
            let den = sin_theta * dd.abs();
            if den <= 0.0 {
                return;
            }
            let div = (ti.sin() * ti.cos().max(0.0) / den).sqrt();
            let fr = Fresnel::at(o.n, ti);
            let tt = o.theta_t(ti);
            let ct = tt.cos();
            let pf = f64::from(p);
            let amp_t = if p == 0 { 1.0 } else { (-kx2 * pf * ct).exp() };
            let phase = 2.0 * x * (pf * o.n * ct - ti.cos());
            let nf = focal_lines(&o, ti, dd);
            // −i · (−i)^N = (−i)^{N+1}.
            let quarter = Complex64::new(0.0, -1.0).powu(nf + 1);
            let c = Complex64::from_polar(div * amp_t, phase) * quarter;
            s1 += c * fr.eps(p, true);
            s2 += c * fr.eps(p, false);
        });
        Ok(Some((s1, s2)))
    }
}

/// The amplitude (S₁, S₂)/x of one branch at `r` of order `o.p`, reaching an angle of sine
/// `sin_theta` (the formula of [`GeometricInterference`]); zero where its spreading
/// vanishes.
fn branch_amplitude(o: &Optics, x: f64, r: &RayPoint, sin_theta: f64) -> (Complex64, Complex64) {
    let p = o.p;
    let den = sin_theta * r.dd.abs();
    if den <= 0.0 {
        return (Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
    }
    let div = (r.s * r.c / den).sqrt();
    let fr = Fresnel::from_cosines(o.n, r.c, r.nct);
    let ct = r.nct / o.n;
    let pf = f64::from(p);
    let amp_t = if p == 0 {
        1.0
    } else {
        (-0.5 * o.kx4 * pf * ct).exp()
    };
    let phase = 2.0 * x * (pf * o.n * ct - r.c);
    let nf = focal_lines(o, r.ti, r.dd);
    // −i · (−i)^N = (−i)^{N+1}.
    let quarter = Complex64::new(0.0, -1.0).powu(nf + 1);
    let c = Complex64::from_polar(div * amp_t, phase) * quarter;
    (c * fr.eps(p, true), c * fr.eps(p, false))
}

/// N = N_m + N_s focal lines crossed by the ray of order p at θᵢ (see
/// [`GeometricInterference`]).
fn focal_lines(o: &Optics, ti: f64, dd: f64) -> u32 {
    let p = o.p;
    let n_m = if p == 0 {
        0
    } else if dd > 0.0 {
        p
    } else {
        p - 1
    };
    let tt = o.theta_t(ti);
    let step = PI - 2.0 * tt;
    let mut n_s = 0;
    let mut prev = ti.sin().signum();
    let next_sign = |s: f64, prev: &mut f64, n: &mut u32| {
        if s != 0.0 {
            if *prev != 0.0 && s != *prev {
                *n += 1;
            }
            *prev = s;
        }
    };
    for k in 1..=p {
        let beta = ti + f64::from(k) * step;
        next_sign(beta.sin().signum(), &mut prev, &mut n_s);
    }
    let d = o.deviation(ti);
    next_sign((-d.sin()).signum(), &mut prev, &mut n_s);
    n_m + n_s
}

impl ScatteringModel for GeometricInterference {
    fn name(&self) -> String {
        "geometric-interference".into()
    }

    /// One continuation sweep per order for the amplitudes away from caustics, the
    /// window averages of [`Geometric::order_intensities`] near them: the values of the
    /// per-angle evaluation (`intensities_per_angle`, the tests' oracle).
    fn intensities(&self, drop: &Droplet, theta_rad: &[f64]) -> Result<Intensities> {
        check_angles(theta_rad)?;
        check_drop(drop)?;
        let g = &self.geometric;
        let x = drop.x();
        let nt = theta_rad.len();
        let orders: Vec<OrderPart> = (0..=g.max_order)
            .into_par_iter()
            .map(|p| self.order_part(drop, p, theta_rad))
            .collect::<Result<_>>()?;
        let mut perp = vec![0.0; nt];
        let mut par = vec![0.0; nt];
        for (j, &t) in theta_rad.iter().enumerate() {
            let mut s1 = Complex64::new(0.0, 0.0);
            let mut s2 = Complex64::new(0.0, 0.0);
            let mut inc = (0.0, 0.0);
            for o in &orders {
                if o.windowed[j] {
                    inc.0 += o.inc_perp[j];
                    inc.1 += o.inc_par[j];
                } else {
                    s1 += o.s1[j];
                    s2 += o.s2[j];
                }
            }
            if g.diffraction {
                let d = diffraction_amplitude(x, t) / x;
                s1 += d;
                s2 += d;
            }
            perp[j] = s1.norm_sqr() + inc.0;
            par[j] = s2.norm_sqr() + inc.1;
        }
        Ok(Intensities { perp, par })
    }

    fn efficiencies(&self, drop: &Droplet) -> Result<ModelEfficiencies> {
        efficiencies_common(&self.geometric, drop)
    }
}

/// One order's share of [`GeometricInterference`]'s intensities at every angle.
struct OrderPart {
    windowed: Vec<bool>,
    s1: Vec<Complex64>,
    s2: Vec<Complex64>,
    inc_perp: Vec<f64>,
    inc_par: Vec<f64>,
}

impl GeometricInterference {
    /// Order p at every angle: its coherent amplitude by one sweep where no caustic window
    /// holds the angle, its window-averaged intensity where one does.
    fn order_part(&self, drop: &Droplet, p: u32, theta_rad: &[f64]) -> Result<OrderPart> {
        let g = &self.geometric;
        let o = g.optics(drop, p)?;
        let w = g.caustic_window_rad(drop, p)?;
        let rainbow = rainbow_angle_rad(o.n, p).ok();
        let nt = theta_rad.len();
        let windowed: Vec<bool> = theta_rad
            .iter()
            .map(|&t| Geometric::in_window(t, w, rainbow))
            .collect();
        let idx = ascending(theta_rad);
        let points: Vec<usize> = idx.iter().copied().filter(|&j| !windowed[j]).collect();
        let mut s1 = vec![Complex64::new(0.0, 0.0); nt];
        let mut s2 = vec![Complex64::new(0.0, 0.0); nt];
        let x = drop.x();
        o.sweep(theta_rad, &points, |j, r| {
            let (a, b) = branch_amplitude(&o, x, r, theta_rad[j].sin());
            s1[j] += a;
            s2[j] += b;
        });
        let (mut inc_perp, mut inc_par) = (vec![0.0; nt], vec![0.0; nt]);
        if windowed.iter().any(|&b| b) {
            let (a, b) = g.order_intensities(drop, p, theta_rad)?;
            for j in (0..nt).filter(|&j| windowed[j]) {
                inc_perp[j] = a[j];
                inc_par[j] = b[j];
            }
        }
        Ok(OrderPart {
            windowed,
            s1,
            s2,
            inc_perp,
            inc_par,
        })
    }

    /// The per-angle evaluation the sweep replaced: the oracle of the tests.
    #[cfg(test)]
    fn intensities_per_angle(&self, drop: &Droplet, theta_rad: &[f64]) -> Result<Intensities> {
        let g = &self.geometric;
        let x = drop.x();
        let vals: Result<Vec<(f64, f64)>> = theta_rad
            .par_iter()
            .map(|&t| {
                let mut s1 = Complex64::new(0.0, 0.0);
                let mut s2 = Complex64::new(0.0, 0.0);
                let mut inc = (0.0, 0.0);
                for p in 0..=g.max_order {
                    match self.order_amplitudes(drop, p, t)? {
                        Some((a, b)) => {
                            s1 += a;
                            s2 += b;
                        }
                        None => {
                            let (a, b) = g.order_intensity(drop, p, t)?;
                            inc.0 += a;
                            inc.1 += b;
                        }
                    }
                }
                if g.diffraction {
                    let d = diffraction_amplitude(x, t) / x;
                    s1 += d;
                    s2 += d;
                }
                Ok((s1.norm_sqr() + inc.0, s2.norm_sqr() + inc.1))
            })
            .collect();
        Ok(Intensities::from_pairs(&vals?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sweep against the per-angle evaluation: every angle of a 0.1° grid plus the
    /// rainbow angle, shuffled, for three drops. The interference terms cancel to a small
    /// fraction of each branch near dark fringes, so agreement is measured against the sum
    /// of the branches' moduli squared (the scale each intensity is built from): 1e-9 of it.
    #[test]
    fn sweep_matches_the_per_angle_oracle() {
        let mut theta: Vec<f64> = (0..=1800).map(|i| PI * i as f64 / 1800.0).collect();
        theta.push(rainbow_angle_rad(1.333, 2).unwrap());
        theta.sort_by_key(|t| ((t * 1e6) as u64).wrapping_mul(2654435761) % 1000003);
        for (radius, m) in [
            (10.0, Complex64::new(1.333, 0.0)),
            (100.0, Complex64::new(1.333, 1e-5)),
            (500.0, Complex64::new(1.3335, 2e-9)),
        ] {
            let drop = Droplet::new(radius, 550.0, m).unwrap();
            let model = GeometricInterference::default();
            let fast = model.intensities(&drop, &theta).unwrap();
            let slow = model.intensities_per_angle(&drop, &theta).unwrap();
            let scale = model.incoherent().intensities(&drop, &theta).unwrap();
            for (j, t) in theta.iter().enumerate() {
                for (a, b, s) in [
                    (fast.perp[j], slow.perp[j], scale.perp[j]),
                    (fast.par[j], slow.par[j], scale.par[j]),
                ] {
                    assert!(
                        (a - b).abs() <= 1e-9 * s.max(a.abs()),
                        "a {radius} θ {}°: {a} against {b} (scale {s})",
                        t.to_degrees()
                    );
                }
            }
        }
    }
}
