//! How many radii a size average needs: [`size_average_converged`] doubles the number of
//! radii until the phase function changes by less than a tolerance ([`phase_change`], a
//! relative L1 change over solid angle).

use num_complex::Complex64;

use super::distribution::{MAX_RADII, SizeAveraged, SizeDistribution, size_average};
use crate::error::{Error, Range, Result};
use crate::scatter::model::{ScatteringModel, check_angles};

/// Settings of [`size_average_converged`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Convergence {
    /// Stop when [`phase_change`] between n and 2n radii is below this, in (0, 1].
    pub rel_tol: f64,
    /// The first radius count.
    pub start_radii: usize,
    /// The largest count tried; not converged by then is [`Error::NotConverged`].
    pub max_radii: usize,
}

impl Default for Convergence {
    /// 10⁻³, from 16 radii up to 2¹⁵.
    fn default() -> Self {
        Self {
            rel_tol: 1e-3,
            start_radii: 16,
            max_radii: 1 << 15,
        }
    }
}

/// What [`size_average_converged`] found.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Converged {
    /// The average at the count that met the tolerance.
    pub average: SizeAveraged,
    /// That count (Mono: 1).
    pub radii: usize,
    /// Every count tried with its [`phase_change`] from the previous one (None for the
    /// first).
    pub history: Vec<(usize, Option<f64>)>,
}

/// The relative L1 change between two phase functions on the same angles, over solid angle:
///
/// δ = Σⱼ |pⱼ − qⱼ| ΔΩⱼ / Σⱼ pⱼ ΔΩⱼ,
///
/// with ΔΩⱼ = 2π (cos θⱼ₋½ − cos θⱼ₊½) the solid angle of the band around θⱼ, the band edges
/// halfway between neighbouring angles and half a step beyond the first and last (clipped
/// to [0, π]); one angle is a band of weight 1. It is relative to `p` over the given angles
/// only, so a window such as 130–145° is judged on its own light. The angles must be
/// strictly increasing; 0/0 (both zero) is 0.
pub fn phase_change(theta_rad: &[f64], p: &[f64], q: &[f64]) -> Result<f64> {
    check_angles(theta_rad)?;
    let n = theta_rad.len();
    if n == 0 || p.len() != n || q.len() != n {
        return Err(Error::InvalidInput {
            name: "theta_rad",
            reason: format!(
                "need one or more angles and one value per angle, got {n} angles and {} and {} values",
                p.len(),
                q.len()
            ),
        });
    }
    if theta_rad.windows(2).any(|w| w[1] <= w[0]) {
        return Err(Error::InvalidInput {
            name: "theta_rad",
            reason: "angles must be strictly increasing for the solid-angle weights".into(),
        });
    }
    let pi = std::f64::consts::PI;
    let edge = |j: usize| -> f64 {
        // Edge below angle j (j = n: above the last).
        if j == 0 {
            (theta_rad[0] - 0.5 * (theta_rad[1] - theta_rad[0])).max(0.0)
        } else if j == n {
            (theta_rad[n - 1] + 0.5 * (theta_rad[n - 1] - theta_rad[n - 2])).min(pi)
        } else {
            0.5 * (theta_rad[j - 1] + theta_rad[j])
        }
    };
    let (mut num, mut den) = (0.0, 0.0);
    for j in 0..n {
        let d_omega = if n == 1 {
            1.0
        } else {
            2.0 * pi * (edge(j).cos() - edge(j + 1).cos())
        };
        num += (p[j] - q[j]).abs() * d_omega;
        den += p[j].abs() * d_omega;
    }
    Ok(if num == 0.0 { 0.0 } else { num / den })
}

/// [`size_average`] with the number of radii doubled from `conv.start_radii` until the phase
/// function changes by less than `conv.rel_tol` ([`phase_change`] of the finer against the
/// coarser, on `theta_rad`, which must be strictly increasing). Returns the finer average
/// and its count. Mono returns at once with one radius. The model must give Q_sca (for the
/// phase function).
pub fn size_average_converged(
    model: &dyn ScatteringModel,
    dist: &SizeDistribution,
    wavelength_nm: f64,
    m: Complex64,
    theta_rad: &[f64],
    conv: &Convergence,
) -> Result<Converged> {
    Range::open_closed(0.0, 1.0).check("rel_tol", conv.rel_tol)?;
    if !(1..=conv.max_radii).contains(&conv.start_radii) || conv.max_radii > MAX_RADII {
        return Err(Error::InvalidInput {
            name: "start_radii",
            reason: format!(
                "need 1 ≤ start_radii ≤ max_radii ≤ {MAX_RADII}, got {} and {}",
                conv.start_radii, conv.max_radii
            ),
        });
    }
    // Checks the angles before any work.
    phase_change(
        theta_rad,
        &vec![0.0; theta_rad.len()],
        &vec![0.0; theta_rad.len()],
    )?;
    let phase = |avg: &SizeAveraged| -> Result<Vec<f64>> {
        avg.phase_per_sr.clone().ok_or_else(|| Error::InvalidInput {
            name: "model",
            reason: format!(
                "{} gives no Q_sca, so no phase function to converge",
                avg.model
            ),
        })
    };
    let mut n = conv.start_radii;
    let first = size_average(model, dist, wavelength_nm, m, theta_rad, n)?;
    let mut prev_p = phase(&first)?;
    let mut history = vec![(first.radii, None)];
    if matches!(dist, SizeDistribution::Mono { .. }) {
        return Ok(Converged {
            radii: 1,
            average: first,
            history,
        });
    }
    while n * 2 <= conv.max_radii {
        n *= 2;
        let next = size_average(model, dist, wavelength_nm, m, theta_rad, n)?;
        let next_p = phase(&next)?;
        let change = phase_change(theta_rad, &next_p, &prev_p)?;
        history.push((n, Some(change)));
        if change < conv.rel_tol {
            return Ok(Converged {
                radii: n,
                average: next,
                history,
            });
        }
        prev_p = next_p;
    }
    Err(Error::NotConverged {
        what: "size_average_converged (phase function over radii)",
        iterations: history.len(),
    })
}
