//! Averaging a phase function over the sun's disc.
//!
//! Sunlight arrives from a disc of angular radius ρ = 0.2665° (the mean solar semi-diameter,
//! 959.6″ ≈ 0.2665°), not from a point. What a drop sends toward the eye at angle θ from the
//! antisolar direction is then the average of p over the directions of a spherical cap of
//! radius ρ centred at θ. For p that depends on the colatitude θ′ alone this is exact as
//!
//! p̄(θ) = ∫ p(θ′) sin θ′ Φ(θ, θ′) dθ′ / ∫ sin θ′ Φ(θ, θ′) dθ′,
//!
//! Φ the azimuthal extent of the circle of colatitude θ′ inside the cap:
//! Φ = 2 arccos((cos ρ − cos θ cos θ′)/(sin θ sin θ′)), or 2π when the whole circle lies
//! inside (near the forward and backward directions). p between samples is taken linear, and
//! each sample cell is integrated with 4-point Gauss–Legendre, so the square-root edges of Φ
//! are resolved.
//!
//! The disc is uniformly bright ([`SunProfile::Uniform`]) or limb-darkened by the Eddington
//! law of a grey atmosphere ([`SunProfile::Eddington`]): I(μ)/I(1) = (2 + 3μ)/5, μ the
//! cosine of the emergent angle at the sun's surface, μ = √(1 − sin²α/sin²ρ) at angular
//! distance α from the disc's centre (E. A. Milne 1921; D. Mihalas, *Stellar Atmospheres*,
//! 1978, §3-3). It darkens the limb to 40 % of the centre in every colour; the measured solar
//! darkening is stronger in the blue and weaker in the red (Neckel & Labs 1994), which is not
//! modelled. Then Φ becomes the brightness-weighted arc ∫ I(α(φ)) dφ over the arc inside the
//! cap, integrated with 6-point Gauss–Legendre in u after φ = φ_max sin(πu/2), which removes
//! the square root of μ at the arc's ends.

use std::f64::consts::PI;

use crate::error::{Error, Range, Result};
// Gauss–Legendre on [0, 1]: 6 points along an arc, 4 per grid cell.
use crate::quadrature::gauss_legendre::{UNIT_4 as GL4, UNIT_6 as GL6};

/// The sun's mean angular radius in radians (0.2665°).
pub const SUN_RADIUS_RAD: f64 = 0.2665 * PI / 180.0;

/// The sun a table's phase functions are seen under: a point (no average), a uniformly
/// bright disc, or a disc whose brightness falls to the limb. The one identity of the sun
/// that tables, their builders and the CLI carry (a file's `sun_disc` and `limb_darkening`).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum SunProfile {
    /// A point: the phase functions as the model gives them.
    #[default]
    Point,
    /// A uniformly bright disc of radius [`SUN_RADIUS_RAD`].
    #[serde(rename = "disc")]
    Uniform,
    /// A disc limb-darkened by the Eddington grey-atmosphere law, I(μ)/I(1) = (2 + 3μ)/5.
    #[serde(rename = "limb-darkened-disc")]
    Eddington,
}

impl SunProfile {
    /// From the two flags of the CLI and of table files; a limb-darkened point is an error.
    pub fn from_flags(sun_disc: bool, limb_darkening: bool) -> Result<Self> {
        match (sun_disc, limb_darkening) {
            (false, false) => Ok(Self::Point),
            (true, false) => Ok(Self::Uniform),
            (true, true) => Ok(Self::Eddington),
            (false, true) => Err(Error::InvalidInput {
                name: "limb_darkening",
                reason: "darkens the sun's disc, so it needs the disc (sun_disc)".into(),
            }),
        }
    }

    /// Whether the sun is a disc (uniform or darkened), the first flag of
    /// [`from_flags`](Self::from_flags).
    pub fn is_disc(self) -> bool {
        self != Self::Point
    }

    /// Whether the disc is limb-darkened, the second flag.
    pub fn is_limb_darkened(self) -> bool {
        self == Self::Eddington
    }

    /// `p` on the grid `theta` as seen under this sun: unchanged for a point, else its
    /// average over the disc of radius [`SUN_RADIUS_RAD`] ([`sun_disc_average_with`]).
    pub fn average(self, theta: &[f64], p: &[f64]) -> Result<Vec<f64>> {
        match self {
            Self::Point => Ok(p.to_vec()),
            _ => sun_disc_average_with(theta, p, SUN_RADIUS_RAD, self),
        }
    }
}

/// Azimuthal extent of the colatitude circle with sine `st` and cosine `ct` inside the cap
/// of radius ρ (cosine `cos_rho`) centred at the colatitude with sine `sc` and cosine `cc`.
fn extent(sc: f64, cc: f64, st: f64, ct: f64, cos_rho: f64) -> f64 {
    let num = cos_rho - cc * ct;
    if sc * st <= 0.0 {
        return if num <= 0.0 { 2.0 * PI } else { 0.0 };
    }
    let c = num / (sc * st);
    if c <= -1.0 {
        2.0 * PI
    } else if c >= 1.0 {
        0.0
    } else {
        2.0 * c.acos()
    }
}

/// The brightness-weighted arc of the colatitude circle (sine `st`, cosine `ct`) inside the
/// cap of radius ρ centred at the colatitude with sine `sc` and cosine `cc`: the extent Φ
/// itself for a uniform disc, ∫ I(α(φ))/I(1) dφ for a limb-darkened one.
fn arc(
    sc: f64,
    cc: f64,
    st: f64,
    ct: f64,
    cos_rho: f64,
    sin2_rho: f64,
    profile: SunProfile,
) -> f64 {
    let phi = extent(sc, cc, st, ct, cos_rho);
    match profile {
        SunProfile::Point | SunProfile::Uniform => phi,
        SunProfile::Eddington if phi > 0.0 => {
            // Over the half arc 0 ≤ φ ≤ Φ/2, with φ = (Φ/2) sin(πu/2).
            let half = 0.5 * phi;
            let (a, b) = (cc * ct, sc * st);
            let mut sum = 0.0;
            for (u, w) in GL6 {
                let (s, c) = (0.5 * PI * u).sin_cos();
                let cos_alpha = a + b * (half * s).cos();
                let mu2 = 1.0 - (1.0 - cos_alpha * cos_alpha) / sin2_rho;
                let brightness = (2.0 + 3.0 * mu2.max(0.0).sqrt()) / 5.0;
                sum += w * brightness * half * 0.5 * PI * c;
            }
            2.0 * sum
        }
        SunProfile::Eddington => 0.0,
    }
}

/// The disc average p̄ at every sample of `p` given on the grid `theta` (radians in [0, π],
/// strictly ascending, uniform or not; one value of p per angle), for a uniformly bright
/// disc of angular radius `rho` (radians, in (0, π/2]).
pub fn sun_disc_average(theta: &[f64], p: &[f64], rho: f64) -> Result<Vec<f64>> {
    sun_disc_average_with(theta, p, rho, SunProfile::Uniform)
}

/// [`sun_disc_average`] for a disc whose brightness follows `profile` (a
/// [`SunProfile::Point`] is read as a uniform disc of radius `rho` here).
pub fn sun_disc_average_with(
    theta: &[f64],
    p: &[f64],
    rho: f64,
    profile: SunProfile,
) -> Result<Vec<f64>> {
    Range::open_closed(0.0, PI / 2.0).check("rho", rho)?;
    if p.len() != theta.len() {
        return Err(Error::InvalidInput {
            name: "p",
            reason: format!("{} values for {} angles", p.len(), theta.len()),
        });
    }
    let ascending = theta.windows(2).all(|w| w[1] > w[0]);
    if theta.is_empty() || !ascending || !(theta[0] >= 0.0 && theta[theta.len() - 1] <= PI) {
        return Err(Error::InvalidInput {
            name: "theta",
            reason: "the angles must be non-empty, strictly ascending and within [0, π]".into(),
        });
    }
    Ok(disc_average(theta, p, rho, profile))
}

/// The average itself, for valid input.
fn disc_average(theta: &[f64], p: &[f64], rho: f64, profile: SunProfile) -> Vec<f64> {
    let m = theta.len();
    let (cos_rho, sin2_rho) = (rho.cos(), rho.sin().powi(2));
    // Per cell j and Gauss node s: (sin t, cos t, w h sin t), computed once for every centre.
    let nodes: Vec<[(f64, f64, f64); 4]> = theta
        .windows(2)
        .map(|w| {
            let h = w[1] - w[0];
            GL4.map(|(s, wt)| {
                let (st, ct) = (w[0] + s * h).sin_cos();
                (st, ct, wt * h * st)
            })
        })
        .collect();
    let mut out = Vec::with_capacity(m);
    for &centre in theta {
        let (sc, cc) = centre.sin_cos();
        let lo = theta
            .partition_point(|&t| t < centre - rho)
            .saturating_sub(1);
        let hi = (theta.partition_point(|&t| t <= centre + rho) + 1).min(m);
        let (mut num, mut den) = (0.0, 0.0);
        for j in lo..hi.saturating_sub(1) {
            let (p0, dp) = (p[j], p[j + 1] - p[j]);
            for ((st, ct, wsin), (s, _)) in nodes[j].iter().zip(GL4) {
                let weight = wsin * arc(sc, cc, *st, *ct, cos_rho, sin2_rho, profile);
                num += weight * (p0 + s * dp);
                den += weight;
            }
        }
        out.push(if den > 0.0 {
            num / den
        } else {
            p[theta.partition_point(|&t| t < centre).min(m - 1)]
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A linear function of θ far from the poles is unchanged by a symmetric disc to first
    /// order; a constant is unchanged exactly; a narrow oscillation is averaged away.
    #[test]
    fn constants_survive_and_ripple_does_not() {
        let m = 20001;
        let theta: Vec<f64> = (0..m).map(|k| PI * k as f64 / (m - 1) as f64).collect();
        let ones = vec![1.0; m];
        assert!(
            sun_disc_average(&theta, &ones, SUN_RADIUS_RAD)
                .unwrap()
                .iter()
                .all(|v| (v - 1.0).abs() < 1e-12)
        );
        let ripple: Vec<f64> = theta
            .iter()
            .map(|t| 1.0 + 0.5 * (t * 4000.0).sin())
            .collect();
        let s = sun_disc_average(&theta, &ripple, SUN_RADIUS_RAD).unwrap();
        let k = m / 2;
        assert!((s[k] - 1.0).abs() < 0.02, "{}", s[k]);
        // The exact disc average of θ′ about θ = 1 rad is 1 + ρ²/(8 tan θ) to second order.
        let lin: Vec<f64> = theta.clone();
        let a = sun_disc_average(&theta, &lin, SUN_RADIUS_RAD).unwrap();
        let k = theta.partition_point(|&t| t < 1.0);
        let want = theta[k] + SUN_RADIUS_RAD.powi(2) / (8.0 * theta[k].tan());
        assert!((a[k] - want).abs() < 1e-7, "{} vs {want}", a[k]);
    }

    /// The disc average against a second method: the 2-D integral over the disc itself, in
    /// polar angles (α, ψ) about its centre (α = ρ sin(πv/2), 48-point Gauss–Legendre in v,
    /// 256-point trapezoid in ψ), of an analytic p with a ripple (period 0.03°) and a bump,
    /// each point's colatitude by the spherical law of cosines. Both brightness profiles, at
    /// centres from inside the disc's reach of the pole to near π. p is sampled for the
    /// 1-D average at spacing π/300 000 within 1.1ρ of each tested centre and coarsely
    /// elsewhere (linear-interpolation error ~1e-6). Agreement within 1e-5 relative.
    #[test]
    fn disc_average_matches_the_integral_over_the_disc() {
        let rho = SUN_RADIUS_RAD;
        let f =
            |t: f64| 1.0 + 0.5 * (t * 12_000.0).cos() + 4.0 * (-((t - 2.4) / 0.003).powi(2)).exp();
        let h = PI / 300_000.0;
        let centres_deg: [f64; 6] = [0.1, 0.3, 45.0, 137.5, 137.6, 179.9];
        let mut theta: Vec<f64> = (0..=2000).map(|k| PI * k as f64 / 2000.0).collect();
        for c in centres_deg {
            let c = c.to_radians();
            let k0 = ((c - 1.1 * rho) / h).floor().max(0.0) as usize;
            let k1 = (((c + 1.1 * rho) / h).ceil() as usize).min(300_000);
            theta.extend((k0..=k1).map(|k| h * k as f64));
        }
        theta.sort_by(f64::total_cmp);
        theta.dedup();
        let p: Vec<f64> = theta.iter().map(|&t| f(t)).collect();
        let (gv, gw) = crate::quadrature::gauss_legendre(48).unwrap();
        for profile in [SunProfile::Uniform, SunProfile::Eddington] {
            let avg = sun_disc_average_with(&theta, &p, rho, profile).unwrap();
            for c in centres_deg {
                let k = theta.partition_point(|&t| t < c.to_radians());
                let c = theta[k];
                let (mut num, mut den) = (0.0, 0.0);
                for (v, w) in gv.iter().zip(&gw) {
                    let v = 0.5 * (v + 1.0);
                    let alpha = rho * (0.5 * PI * v).sin();
                    let dalpha = rho * 0.5 * PI * (0.5 * PI * v).cos() * 0.5 * w;
                    let mu = (1.0 - (alpha.sin() / rho.sin()).powi(2)).max(0.0).sqrt();
                    let bright = match profile {
                        SunProfile::Point | SunProfile::Uniform => 1.0,
                        SunProfile::Eddington => (2.0 + 3.0 * mu) / 5.0,
                    };
                    for j in 0..256 {
                        let psi = 2.0 * PI * j as f64 / 256.0;
                        let ct = c.cos() * alpha.cos() + c.sin() * alpha.sin() * psi.cos();
                        let weight = bright * alpha.sin() * dalpha;
                        num += weight * f(ct.clamp(-1.0, 1.0).acos());
                        den += weight;
                    }
                }
                let want = num / den;
                let err = (avg[k] - want).abs() / want;
                println!(
                    "{profile:?} at {:.4}°: {:.9} vs {want:.9} ({err:.1e})",
                    c.to_degrees(),
                    avg[k]
                );
                assert!(
                    err < 1e-5,
                    "{profile:?} at {:.4}°: {err:.1e}",
                    c.to_degrees()
                );
            }
        }
        // Limb darkening weights the centre: a bump at the centre averages higher.
        let u = sun_disc_average_with(&theta, &p, rho, SunProfile::Uniform).unwrap();
        let e = sun_disc_average_with(&theta, &p, rho, SunProfile::Eddington).unwrap();
        let k = theta.partition_point(|&t| t < 2.4);
        assert!(e[k] > u[k], "{} vs {}", e[k], u[k]);
    }

    /// Bad input is an error naming the parameter, never a panic.
    #[test]
    fn bad_input_is_an_error() {
        let theta = [0.0, 1.0, 2.0];
        let name = |r: Result<Vec<f64>>| match r {
            Err(Error::InvalidInput { name, .. } | Error::OutOfRange { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        assert_eq!(name(sun_disc_average(&theta, &[1.0, 1.0], 0.01)), "p");
        assert_eq!(
            name(sun_disc_average(&[0.0, 2.0, 1.0], &[1.0; 3], 0.01)),
            "theta"
        );
        assert_eq!(name(sun_disc_average(&[], &[], 0.01)), "theta");
        assert_eq!(
            name(sun_disc_average(&[0.0, 4.0], &[1.0; 2], 0.01)),
            "theta"
        );
        for rho in [0.0, -0.1, f64::NAN, 2.0] {
            assert_eq!(name(sun_disc_average(&theta, &[1.0; 3], rho)), "rho");
        }
    }
}
