//! The θ cells of the χ² test: [`ThetaBins`] and the cell of a direction.

use std::f64::consts::PI;

use serde::Serialize;

use super::MAX_CELLS;
use crate::error::{Error, Range, Result};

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

/// The cell of (θ, φ), index θ-cell × n_phi + φ-cell.
pub(super) fn cell_index(edges: &[f64], n_phi: usize, theta: f64, phi: f64) -> usize {
    let n_theta = edges.len() - 1;
    let i = edges.partition_point(|&e| e <= theta).clamp(1, n_theta) - 1;
    let j = ((phi / (2.0 * PI) * n_phi as f64) as usize).min(n_phi - 1);
    i * n_phi + j
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
