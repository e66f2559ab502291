//! The expected counts of the χ² test: each cell's ∫ pdf dΩ and ∫ eval dΩ by adaptive
//! tensor-product Gauss–Kronrod cubature in (θ, φ) ([`crate::quadrature::gauss_kronrod`]),
//! bisecting the region of largest error in its worse dimension.

use std::f64::consts::PI;

use glam::DVec3;
use rayon::prelude::*;

use super::{Chi2Config, Frame, RatioStats};
use crate::quadrature::gauss_kronrod::GK15 as RULE;
use crate::sampling::DirectionSampler;

/// One rectangle [θ0, θ1] × [φ0, φ1] with its integrals of (pdf, eval) · sin θ and their
/// error estimates, per component, in θ and in φ.
#[derive(Debug, Clone, Copy)]
struct Region {
    theta: (f64, f64),
    phi: (f64, f64),
    value: [f64; 2],
    err_theta: [f64; 2],
    err_phi: [f64; 2],
}

impl Region {
    fn err(&self, c: usize) -> f64 {
        self.err_theta[c] + self.err_phi[c]
    }
}

fn gk_region<S: DirectionSampler + ?Sized>(
    sampler: &S,
    frame: &Frame,
    theta: (f64, f64),
    phi: (f64, f64),
    ratio: &mut RatioStats,
) -> Region {
    let (tc, th) = (0.5 * (theta.0 + theta.1), 0.5 * (theta.1 - theta.0));
    let (pc, ph) = (0.5 * (phi.0 + phi.1), 0.5 * (phi.1 - phi.0));
    let mut sp = [0.0; 15];
    let mut cp = [0.0; 15];
    for j in 0..15 {
        (sp[j], cp[j]) = (pc + ph * RULE.x[j]).sin_cos();
    }
    // kk: Kronrod ⊗ Kronrod; gk: Gauss in θ ⊗ Kronrod in φ; kg: Kronrod in θ ⊗ Gauss in φ.
    let (mut kk, mut gk, mut kg) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    for i in 0..15 {
        let (st, ct) = (tc + th * RULE.x[i]).sin_cos();
        let st = st.max(0.0);
        let (mut row_k, mut row_g) = ([0.0; 2], [0.0; 2]);
        for j in 0..15 {
            let wo = frame.to_world(DVec3::new(st * cp[j], st * sp[j], ct));
            let (p, f) = ratio.visit(sampler.pdf(frame.n, wo), sampler.eval(frame.n, wo));
            for (c, v) in [p, f].into_iter().enumerate() {
                row_k[c] += RULE.wk[j] * v;
                row_g[c] += RULE.wg[j] * v;
            }
        }
        for c in 0..2 {
            kk[c] += RULE.wk[i] * st * row_k[c];
            gk[c] += RULE.wg[i] * st * row_k[c];
            kg[c] += RULE.wk[i] * st * row_g[c];
        }
    }
    let scale = th * ph;
    let mut r = Region {
        theta,
        phi,
        value: [0.0; 2],
        err_theta: [0.0; 2],
        err_phi: [0.0; 2],
    };
    for c in 0..2 {
        r.value[c] = kk[c] * scale;
        r.err_theta[c] = ((kk[c] - gk[c]) * scale).abs();
        r.err_phi[c] = ((kk[c] - kg[c]) * scale).abs();
    }
    r
}

struct CellIntegral {
    value: [f64; 2],
    err: f64,
    converged: bool,
    ratio: RatioStats,
}

/// Adaptive cubature of (pdf, eval) over one cell until both meet the tolerance (the pdf's
/// convergence is what is reported) or `max_regions` are used.
fn integrate_cell<S: DirectionSampler + ?Sized>(
    sampler: &S,
    frame: &Frame,
    theta: (f64, f64),
    phi: (f64, f64),
    cfg: &Chi2Config,
) -> CellIntegral {
    let mut ratio = RatioStats::default();
    let mut regions = vec![gk_region(sampler, frame, theta, phi, &mut ratio)];
    loop {
        let mut value = [0.0; 2];
        let mut err = [0.0; 2];
        for r in &regions {
            for c in 0..2 {
                value[c] += r.value[c];
                err[c] += r.err(c);
            }
        }
        let target = value.map(|v| (cfg.quad_rel_tol * v.abs()).max(cfg.quad_abs_tol));
        let ok = |c: usize| err[c] <= target[c];
        if (ok(0) && ok(1)) || regions.len() >= cfg.max_regions {
            return CellIntegral {
                value,
                err: err[0],
                converged: ok(0),
                ratio,
            };
        }
        // Normalised error of a region; split the worst in its worse dimension.
        let norm = |e: [f64; 2]| {
            (0..2)
                .map(|c| {
                    if target[c] > 0.0 {
                        e[c] / target[c]
                    } else if e[c] > 0.0 {
                        f64::INFINITY
                    } else {
                        0.0
                    }
                })
                .fold(0.0, f64::max)
        };
        let worst = (0..regions.len())
            .max_by(|&a, &b| {
                let ea = norm([regions[a].err(0), regions[a].err(1)]);
                let eb = norm([regions[b].err(0), regions[b].err(1)]);
                ea.total_cmp(&eb)
            })
            .expect("at least one region");
        let r = regions.swap_remove(worst);
        let (halves_t, halves_p) = if norm(r.err_theta) >= norm(r.err_phi) {
            let m = 0.5 * (r.theta.0 + r.theta.1);
            ([(r.theta.0, m), (m, r.theta.1)], [r.phi, r.phi])
        } else {
            let m = 0.5 * (r.phi.0 + r.phi.1);
            ([r.theta, r.theta], [(r.phi.0, m), (m, r.phi.1)])
        };
        for k in 0..2 {
            regions.push(gk_region(
                sampler,
                frame,
                halves_t[k],
                halves_p[k],
                &mut ratio,
            ));
        }
    }
}

/// Each cell's ∫ pdf dΩ and ∫ eval dΩ, the summed error estimate, the cells not converged,
/// and eval/pdf at every node.
pub(super) struct Probabilities {
    pub(super) mass: Vec<f64>,
    pub(super) eval_mass: Vec<f64>,
    pub(super) error: f64,
    pub(super) unconverged: usize,
    pub(super) ratio: RatioStats,
}

pub(super) fn cell_probabilities<S: DirectionSampler + ?Sized>(
    sampler: &S,
    frame: &Frame,
    edges: &[f64],
    n_phi: usize,
    cfg: &Chi2Config,
) -> Probabilities {
    let dphi = 2.0 * PI / n_phi as f64;
    let cells: Vec<CellIntegral> = (0..(edges.len() - 1) * n_phi)
        .into_par_iter()
        .map(|c| {
            let (i, j) = (c / n_phi, c % n_phi);
            let phi1 = if j + 1 == n_phi {
                2.0 * PI
            } else {
                dphi * (j + 1) as f64
            };
            integrate_cell(
                sampler,
                frame,
                (edges[i], edges[i + 1]),
                (dphi * j as f64, phi1),
                cfg,
            )
        })
        .collect();
    let mut ratio = RatioStats::default();
    for c in &cells {
        ratio.merge(&c.ratio);
    }
    Probabilities {
        mass: cells.iter().map(|c| c.value[0]).collect(),
        eval_mass: cells.iter().map(|c| c.value[1]).collect(),
        error: cells.iter().map(|c| c.err).sum(),
        unconverged: cells.iter().filter(|c| !c.converged).count(),
        ratio,
    }
}
