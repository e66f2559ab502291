//! The ray-branch solver of [`super`]: deviation, Fresnel factors, the branches θᵢ that
//! reach a scattering angle, and the per-order intensity and its window integral
//! (formula sheet §2.1–§2.5).

use std::f64::consts::{FRAC_PI_2, PI};

use super::{MAX_ORDER, RAY_INDEX, integrate_toward_grazing};
use crate::error::{Error, Range, Result};
use crate::quadrature::adaptive::adaptive_gauss_legendre;

pub(super) fn check_order(p: u32) -> Result<()> {
    if p > MAX_ORDER {
        return Err(Error::OutOfRange {
            name: "p",
            value: f64::from(p),
            range: Range::closed(0.0, f64::from(MAX_ORDER)),
        });
    }
    Ok(())
}

fn check_incidence(theta_i_rad: f64) -> Result<f64> {
    Range::closed(0.0, FRAC_PI_2).check("theta_i_rad", theta_i_rad)
}

/// The scattering angle Θ_R in radians of the order-p rainbow (p = 2 primary, 3 secondary)
/// for a real relative index n in (1, p).
pub fn rainbow_angle_rad(n: f64, p: u32) -> Result<f64> {
    let theta_i = rainbow_incidence_rad(n, p)?;
    let o = Optics::new(n, p, 0.0);
    Ok(fold_rad(o.deviation(theta_i)))
}

/// The incidence angle θᵢ,R in radians of the ray of minimum deviation of order p (the
/// rainbow ray), cos²θᵢ,R = (n² − 1)/(p² − 1) (formula sheet §2.2), for n in (1, p).
///
/// Its refraction angle is θₜ,R = arcsin(sin θᵢ,R / n), with n cos θₜ,R = p cos θᵢ,R.
pub fn rainbow_incidence_rad(n: f64, p: u32) -> Result<f64> {
    if p < 2 {
        return Err(Error::InvalidInput {
            name: "p",
            reason: format!("rainbows need p >= 2, got {p}"),
        });
    }
    check_order(p)?;
    let pf = f64::from(p);
    Range {
        min: 1.0,
        max: pf,
        min_inclusive: false,
        max_inclusive: false,
    }
    .check("n", n)?;
    Ok(((n * n - 1.0) / (pf * pf - 1.0)).sqrt().acos())
}

/// Van de Hulst's h = D''_R / (2 cos²θᵢ,R) = ((p² − 1)²/p²) √(p² − n²)/(n² − 1)^{3/2} of the
/// cubic rainbow wavefront (formula sheet §3.1): 4.8521 for p = 2 and 27.6612 for p = 3 at
/// n = 1.334683. The Airy angular unit of the bow is h^{1/3} x^{−2/3} rad.
pub fn rainbow_h(n: f64, p: u32) -> Result<f64> {
    rainbow_incidence_rad(n, p)?;
    let pf = f64::from(p);
    let p2 = pf * pf;
    Ok((p2 - 1.0).powi(2) / p2 * (p2 - n * n).sqrt() / (n * n - 1.0).powf(1.5))
}

/// The deviation D_p(θᵢ) = 2θᵢ − 2pθₜ + (p − 1)π in radians (formula sheet §2.1), unreduced.
pub fn deviation_rad(n: f64, p: u32, theta_i_rad: f64) -> Result<f64> {
    RAY_INDEX.check("n", n)?;
    check_order(p)?;
    check_incidence(theta_i_rad)?;
    Ok(Optics::new(n, p, 0.0).deviation(theta_i_rad))
}

/// The scattering angle Θ ∈ [0, π] reached by a deviation D (radians): D reduced modulo 2π
/// and folded, Θ = arccos(cos D), computed without the loss of digits of arccos near 0, π.
pub fn fold_rad(deviation_rad: f64) -> f64 {
    let r = deviation_rad.rem_euclid(2.0 * PI);
    if r <= PI { r } else { 2.0 * PI - r }
}

/// The Fresnel amplitude reflection coefficients (r⊥, r∥) of the outer surface, air → drop,
/// at incidence θᵢ (formula sheet §2.3):
///
/// ```text
/// r⊥ = (cos θᵢ − n cos θₜ)/(cos θᵢ + n cos θₜ),   r∥ = (n cos θᵢ − cos θₜ)/(n cos θᵢ + cos θₜ).
/// ```
///
/// ⊥ is TE (S₁), ∥ is TM (S₂), in the convention p̂ = ŝ × k̂ for every wave, so that at
/// normal incidence r∥ = −r⊥ = (n − 1)/(n + 1), matching S₂(π) = −S₁(π) of Bohren & Huffman.
/// At the inner surface the coefficient is −r, and t t′ = 1 − r².
pub fn fresnel_r(n: f64, theta_i_rad: f64) -> Result<(f64, f64)> {
    RAY_INDEX.check("n", n)?;
    check_incidence(theta_i_rad)?;
    let f = Fresnel::at(n, theta_i_rad);
    Ok((f.r_perp, f.r_par))
}

/// Van de Hulst's amplitude factors (ε⊥, ε∥) of order p at incidence θᵢ (formula sheet §2.3):
/// ε₀ = r, ε_p = (1 − r²)(−r)^{p−1} for p ≥ 1; Σ_p ε_p² = 1 for each polarisation.
pub fn order_amplitude_factor(n: f64, p: u32, theta_i_rad: f64) -> Result<(f64, f64)> {
    RAY_INDEX.check("n", n)?;
    check_order(p)?;
    check_incidence(theta_i_rad)?;
    let f = Fresnel::at(n, theta_i_rad);
    Ok((f.eps(p, true), f.eps(p, false)))
}

/// One geometric ray of order p reaching a scattering angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Branch {
    /// Incidence angle θᵢ in radians.
    pub theta_i_rad: f64,
    /// Refraction angle θₜ in radians.
    pub theta_t_rad: f64,
    /// The unreduced deviation D_p(θᵢ) in radians.
    pub deviation_rad: f64,
    /// dD_p/dθᵢ (zero at the rainbow ray).
    pub d_deviation: f64,
}

/// Every branch θᵢ ∈ [0, π/2] of order p whose folded deviation equals Θ.
///
/// D_p is monotone on [0, θᵢ,R] and on [θᵢ,R, π/2] (dD/dθᵢ = 2 − 2p cos θᵢ/(n cos θₜ) is
/// increasing in θᵢ, so it has at most one zero, the rainbow ray, which exists for
/// 2 ≤ p, n < p). On each piece every D = 2πk ± Θ inside its range is one branch, found by
/// Newton's method safeguarded by bisection to the last bits of θᵢ (|Δθᵢ| ≲ 10⁻¹⁵). Order
/// p has about 0.27 p branches per angle at large p. A root on the rainbow ray itself is
/// reported once per piece, i.e. twice.
pub fn branches(n: f64, p: u32, theta_rad: f64) -> Result<Vec<Branch>> {
    RAY_INDEX.check("n", n)?;
    check_order(p)?;
    Range::closed(0.0, PI).check("theta_rad", theta_rad)?;
    let o = Optics::new(n, p, 0.0);
    let mut out = Vec::new();
    o.for_each_branch(theta_rad, |ti| {
        out.push(Branch {
            theta_i_rad: ti,
            theta_t_rad: o.theta_t(ti),
            deviation_rad: o.deviation(ti),
            d_deviation: o.d_deviation(ti),
        })
    });
    Ok(out)
}

/// The 4- and 8-point Gauss–Legendre nodes and weights on [−1, 1], computed once.
fn gauss_legendre_short() -> &'static [(Vec<f64>, Vec<f64>); 2] {
    static RULES: std::sync::OnceLock<[(Vec<f64>, Vec<f64>); 2]> = std::sync::OnceLock::new();
    RULES.get_or_init(|| {
        [4, 8].map(|n| {
            crate::quadrature::gauss_legendre::gauss_legendre(n)
                .expect("4 and 8 are valid Gauss-Legendre orders")
        })
    })
}

/// One incidence angle of an order evaluated: sin θᵢ, cos θᵢ, n cos θₜ, θₜ, D_p and
/// dD_p/dθᵢ.
#[derive(Debug, Clone, Copy)]
pub(super) struct RayPoint {
    pub(super) ti: f64,
    pub(super) s: f64,
    pub(super) c: f64,
    pub(super) nct: f64,
    pub(super) tt: f64,
    pub(super) d: f64,
    pub(super) dd: f64,
}

/// A monotone sub-piece of D_p in θᵢ ∈ [t_start, t_end] between two multiples of π (kπ and
/// (k + 1)π), on which the folded angle runs over [th_min, th_max].
#[derive(Debug, Clone, Copy)]
struct SubPiece {
    /// D grows with θᵢ.
    inc: bool,
    /// k is even: Θ = D − kπ (else (k + 1)π − D).
    even: bool,
    kpi: f64,
    k1pi: f64,
    /// The folded angle at the upper end in D.
    th_b: f64,
    /// Whether that end belongs to this sub-piece (it does not at an interior kπ).
    include_b: bool,
    th_min: f64,
    th_max: f64,
    t_start: f64,
    t_end: f64,
}

impl SubPiece {
    /// θᵢ grows with the folded angle: D grows with both or with neither.
    fn ascending(&self) -> bool {
        self.inc == self.even
    }

    /// The D of this sub-piece whose folded angle is `th`.
    fn deviation_at(&self, th: f64) -> f64 {
        if self.even {
            self.kpi + th
        } else {
            self.k1pi - th
        }
    }
}

/// Fresnel coefficients at one incidence angle.
#[derive(Debug, Clone, Copy)]
pub(super) struct Fresnel {
    pub(super) r_perp: f64,
    pub(super) r_par: f64,
    /// 1 − r⊥², computed without cancellation.
    pub(super) t_perp: f64,
    /// 1 − r∥², computed without cancellation.
    pub(super) t_par: f64,
}

impl Fresnel {
    pub(super) fn at(n: f64, theta_i: f64) -> Self {
        let (s, ci) = theta_i.sin_cos();
        // n cos θₜ = √(n² − sin²θᵢ).
        Self::from_cosines(n, ci.max(0.0), (n * n - s * s).max(0.0).sqrt())
    }

    /// From cos θᵢ and n cos θₜ.
    pub(super) fn from_cosines(n: f64, ci: f64, nct: f64) -> Self {
        let ct = nct / n;
        let dp = ci + nct;
        let dq = n * ci + ct;
        Self {
            r_perp: (ci - nct) / dp,
            r_par: (n * ci - ct) / dq,
            t_perp: 4.0 * ci * nct / (dp * dp),
            t_par: 4.0 * n * ci * ct / (dq * dq),
        }
    }

    pub(super) fn eps(&self, p: u32, perp: bool) -> f64 {
        let (r, t) = if perp {
            (self.r_perp, self.t_perp)
        } else {
            (self.r_par, self.t_par)
        };
        if p == 0 { r } else { t * powi_u(-r, p - 1) }
    }
}

fn powi_u(b: f64, e: u32) -> f64 {
    // e ≤ MAX_ORDER fits i32.
    b.powi(e as i32)
}

/// The ray optics of one order: index, order and absorption per chord.
#[derive(Debug, Clone, Copy)]
pub(super) struct Optics {
    pub(super) n: f64,
    pub(super) p: u32,
    /// 4 k x: the intensity attenuation exponent per unit cos θₜ of one chord (0: none).
    pub(super) kx4: f64,
}

impl Optics {
    pub(super) fn new(n: f64, p: u32, kx4: f64) -> Self {
        Self { n, p, kx4 }
    }

    pub(super) fn theta_t(&self, ti: f64) -> f64 {
        (ti.sin() / self.n).min(1.0).asin()
    }

    pub(super) fn deviation(&self, ti: f64) -> f64 {
        let pf = f64::from(self.p);
        2.0 * ti - 2.0 * pf * self.theta_t(ti) + (pf - 1.0) * PI
    }

    /// cos θᵢ / (n cos θₜ) = dθₜ/dθᵢ.
    pub(super) fn g(&self, ti: f64) -> f64 {
        let (s, c) = ti.sin_cos();
        c.max(0.0) / (self.n * self.n - s * s).sqrt()
    }

    pub(super) fn d_deviation(&self, ti: f64) -> f64 {
        2.0 - 2.0 * f64::from(self.p) * self.g(ti)
    }

    /// The monotone pieces of D_p in θᵢ: split at the rainbow ray if there is one.
    fn pieces(&self) -> ([(f64, f64); 2], usize) {
        let pf = f64::from(self.p);
        if self.p >= 2 && self.n < pf {
            let tr = ((self.n * self.n - 1.0) / (pf * pf - 1.0)).sqrt().acos();
            ([(0.0, tr), (tr, FRAC_PI_2)], 2)
        } else {
            ([(0.0, FRAC_PI_2), (0.0, 0.0)], 1)
        }
    }

    /// The θᵢ in [u, v] (D monotone there) with D(θᵢ) = target, D(u) = du, D(v) = dv.
    fn solve(&self, u: f64, v: f64, du: f64, dv: f64, target: f64) -> f64 {
        if target == du {
            return u;
        }
        if target == dv {
            return v;
        }
        let inc = dv > du;
        let (mut lo, mut hi) = (u, v);
        let mut x = u + (target - du) / (dv - du) * (v - u);
        if !(x > lo && x < hi) {
            x = 0.5 * (lo + hi);
        }
        for _ in 0..200 {
            let g = self.deviation(x) - target;
            if g == 0.0 {
                return x;
            }
            if (g < 0.0) == inc {
                lo = x;
            } else {
                hi = x;
            }
            let dg = self.d_deviation(x);
            let mut xn = x - g / dg;
            if !(xn > lo && xn < hi) {
                xn = 0.5 * (lo + hi);
            }
            if (xn - x).abs() <= 4.0 * f64::EPSILON * x.abs().max(1e-3) || hi - lo <= 1e-16 {
                return xn;
            }
            x = xn;
        }
        x
    }

    /// Calls `f(θᵢ)` for every branch reaching the folded angle Θ.
    pub(super) fn for_each_branch(&self, theta: f64, mut f: impl FnMut(f64)) {
        let (pieces, np) = self.pieces();
        for &(u, v) in &pieces[..np] {
            let (du, dv) = (self.deviation(u), self.deviation(v));
            let (dmin, dmax) = (du.min(dv), du.max(dv));
            let k_lo = ((dmin - PI) / (2.0 * PI)).floor() as i64;
            let k_hi = ((dmax + PI) / (2.0 * PI)).ceil() as i64;
            for k in k_lo..=k_hi {
                let base = 2.0 * PI * k as f64;
                let plus = base + theta;
                if plus >= dmin && plus <= dmax {
                    f(self.solve(u, v, du, dv, plus));
                }
                // Θ = 0 and Θ = π give one D per k, not two.
                if theta > 0.0 && theta < PI {
                    let minus = base - theta;
                    if minus >= dmin && minus <= dmax {
                        f(self.solve(u, v, du, dv, minus));
                    }
                }
            }
        }
    }

    /// D_p, dD_p/dθᵢ and what a branch's intensity needs, at θᵢ: one sine–cosine, one
    /// square root and one arcsine.
    pub(super) fn point(&self, ti: f64) -> RayPoint {
        let (s, c) = ti.sin_cos();
        let c = c.max(0.0);
        let nct = (self.n * self.n - s * s).max(0.0).sqrt();
        let tt = (s / self.n).min(1.0).asin();
        let pf = f64::from(self.p);
        RayPoint {
            ti,
            s,
            c,
            nct,
            tt,
            d: 2.0 * ti - 2.0 * pf * tt + (pf - 1.0) * PI,
            dd: 2.0 - 2.0 * pf * c / nct,
        }
    }

    /// The point `r` moved by a Newton step δ (|δ| ≤ 10⁻⁹): sin, cos and θₜ to second order
    /// in δ (the neglected terms are below 10⁻²⁷), D set to the target it solved for.
    fn shifted(&self, r: &RayPoint, delta: f64, target: f64) -> RayPoint {
        let h = 0.5 * delta * delta;
        let s = r.s + r.c * delta - r.s * h;
        let c = (r.c - r.s * delta - r.c * h).max(0.0);
        let nct = (self.n * self.n - s * s).max(0.0).sqrt();
        RayPoint {
            ti: r.ti + delta,
            s,
            c,
            nct,
            tt: r.tt + delta * r.c / r.nct,
            d: target,
            dd: 2.0 - 2.0 * f64::from(self.p) * c / nct,
        }
    }

    /// d²D_p/dθᵢ² = 2p sin θᵢ (n² − 1)/(n cos θₜ)³ (the derivative of −2p cos θᵢ/(n cos θₜ)).
    fn d2_deviation(&self, r: &RayPoint) -> f64 {
        2.0 * f64::from(self.p) * r.s * (self.n * self.n - 1.0) / (r.nct * r.nct * r.nct)
    }

    /// ε² T sin θᵢ cos θᵢ / |dD/dθᵢ| (perp, par) of the branch at `r`: the intensity times
    /// sin Θ (divide by sin Θ for |S|²/x²); the same formula as [`Self::point_intensity`].
    pub(super) fn branch_flux(&self, r: &RayPoint) -> (f64, f64) {
        let fr = Fresnel::from_cosines(self.n, r.c, r.nct);
        let (a, b) = (fr.eps(self.p, true), fr.eps(self.p, false));
        let t = self.attenuation_nct(r.nct);
        let dd = r.dd.abs();
        let ratio = if dd > 0.0 {
            r.s * r.c / dd
        } else {
            f64::INFINITY
        };
        let f = |e: f64| if e == 0.0 { 0.0 } else { e * e * t * ratio };
        (f(a), f(b))
    }

    /// Calls `f(j, &point)` for every branch of this order that reaches θ[j], for the angles
    /// `idx` lists (ascending in θ, each in [0, π]): the branches of
    /// [`Self::for_each_branch`], each counted once per monotone piece.
    ///
    /// Instead of a bracketed search per angle, each sub-piece of D (monotone, between two
    /// multiples of π, where the folded angle is monotone in θᵢ) is followed across the
    /// angles in the order of increasing θᵢ: the previous root, moved by the second-order
    /// step (ΔD/D′ − D″ΔD²/(2D′³)), starts Newton's method, which the sub-piece's shrinking
    /// bracket safeguards; a root is accepted once the Newton step is ≤ 10⁻⁹ rad (its error
    /// is then of order D″/D′ · 10⁻¹⁸). One evaluation of D per branch is typical.
    pub(super) fn sweep(&self, theta: &[f64], idx: &[usize], mut f: impl FnMut(usize, &RayPoint)) {
        for sp in self.sub_pieces() {
            let r0 = idx.partition_point(|&j| theta[j] < sp.th_min);
            let r1 = idx.partition_point(|&j| theta[j] <= sp.th_max);
            if r1 <= r0 {
                continue;
            }
            let mut prev = self.point(sp.t_start);
            let mut visit = |j: usize, prev: &mut RayPoint| {
                if !sp.include_b && theta[j] == sp.th_b {
                    return;
                }
                let r = self.continue_root(prev, sp.t_end, sp.inc, sp.deviation_at(theta[j]));
                f(j, &r);
                *prev = r;
            };
            if sp.ascending() {
                for &j in &idx[r0..r1] {
                    visit(j, &mut prev);
                }
            } else {
                for &j in idx[r0..r1].iter().rev() {
                    visit(j, &mut prev);
                }
            }
        }
    }

    /// The monotone sub-pieces of D_p: each monotone piece cut at the multiples of π, where
    /// the folded angle is monotone in θᵢ.
    fn sub_pieces(&self) -> Vec<SubPiece> {
        let mut out = Vec::new();
        let (pieces, np) = self.pieces();
        for &(u, v) in &pieces[..np] {
            let (pu, pv) = (self.point(u), self.point(v));
            let inc = pv.d > pu.d;
            let (p_lo, p_hi) = if inc { (pu, pv) } else { (pv, pu) };
            let (dmin, dmax) = (p_lo.d, p_hi.d);
            if dmax <= dmin {
                continue;
            }
            let k0 = (dmin / PI).floor() as i64;
            let k1 = (dmax / PI).ceil() as i64;
            for k in k0..k1 {
                let kpi = k as f64 * PI;
                let k1pi = (k + 1) as f64 * PI;
                let a = kpi.max(dmin);
                let b = k1pi.min(dmax);
                if b <= a {
                    continue;
                }
                let even = k.rem_euclid(2) == 0;
                let fold = |d: f64| (if even { d - kpi } else { k1pi - d }).clamp(0.0, PI);
                // At an interior multiple of π the folded angle is exactly 0 or π; that D
                // belongs to the sub-piece it starts, so each D is visited once.
                let th_a = if a == kpi {
                    if even { 0.0 } else { PI }
                } else {
                    fold(a)
                };
                let th_b = if b == k1pi {
                    if even { PI } else { 0.0 }
                } else {
                    fold(b)
                };
                let (du, dv) = (pu.d, pv.d);
                let ta = if a == dmin {
                    p_lo.ti
                } else {
                    self.solve(u, v, du, dv, a)
                };
                let tb = if b == dmax {
                    p_hi.ti
                } else {
                    self.solve(u, v, du, dv, b)
                };
                out.push(SubPiece {
                    inc,
                    even,
                    kpi,
                    k1pi,
                    th_b,
                    include_b: b == dmax,
                    th_min: th_a.min(th_b),
                    th_max: th_a.max(th_b),
                    t_start: ta.min(tb),
                    t_end: ta.max(tb),
                });
            }
        }
        out
    }

    /// Adds, for each bucket [edges[j], edges[j+1]] of folded Θ (ascending edges in
    /// [0, π]), ∫ ε² T sin θᵢ cos θᵢ dθᵢ over the θᵢ whose rays land in it: what
    /// [`Self::accumulate`] adds, with the edges' roots found by continuation along each
    /// sub-piece and each short segment integrated by one Gauss–Legendre panel
    /// ([`Self::integrate_weight_short`]).
    pub(super) fn sweep_buckets(&self, edges: &[f64], perp: &mut [f64], par: &mut [f64]) {
        let (e_lo, e_hi) = (edges[0], edges[edges.len() - 1]);
        let mut ths: Vec<f64> = Vec::new();
        for sp in self.sub_pieces() {
            let lo = sp.th_min.max(e_lo);
            let hi = sp.th_max.min(e_hi);
            if hi <= lo {
                continue;
            }
            // The folded angles of the segment ends, ascending: lo, the edges inside, hi;
            // segment s lies in bucket j0 − 1 + s.
            let j0 = edges.partition_point(|&e| e <= lo);
            let j1 = edges.partition_point(|&e| e < hi);
            ths.clear();
            ths.push(lo);
            ths.extend_from_slice(&edges[j0..j1]);
            ths.push(hi);
            let nseg = ths.len() - 1;
            let root_at = |th: f64, prev: &RayPoint| {
                if th == sp.th_min || th == sp.th_max {
                    // A sub-piece end: its θᵢ is known.
                    let at_start = (th == sp.th_min) == sp.ascending();
                    self.point(if at_start { sp.t_start } else { sp.t_end })
                } else {
                    self.continue_root(prev, sp.t_end, sp.inc, sp.deviation_at(th))
                }
            };
            let mut prev = self.point(sp.t_start);
            let mut add = |s: usize, t0: f64, t1: f64| {
                let (a, b) = if (t1 - t0) * f64::from(self.p.max(1)) <= 0.02 {
                    self.integrate_weight_short(t0, t1)
                } else {
                    self.integrate_weight(t0, t1)
                };
                perp[j0 - 1 + s] += a;
                par[j0 - 1 + s] += b;
            };
            if sp.ascending() {
                let mut t_prev = root_at(ths[0], &prev);
                prev = t_prev;
                for s in 0..nseg {
                    let r = root_at(ths[s + 1], &prev);
                    add(s, t_prev.ti.min(r.ti), t_prev.ti.max(r.ti));
                    t_prev = r;
                    prev = r;
                }
            } else {
                let mut t_prev = root_at(ths[nseg], &prev);
                prev = t_prev;
                for s in (0..nseg).rev() {
                    let r = root_at(ths[s], &prev);
                    add(s, t_prev.ti.min(r.ti), t_prev.ti.max(r.ti));
                    t_prev = r;
                    prev = r;
                }
            }
        }
    }

    /// The root of D = `target` in [prev.θᵢ, t_end] (D monotone there, increasing if `inc`),
    /// by Newton's method from the second-order continuation of `prev`.
    fn continue_root(&self, prev: &RayPoint, t_end: f64, inc: bool, target: f64) -> RayPoint {
        let (mut lo, mut hi) = (prev.ti, t_end);
        if target == prev.d {
            return *prev;
        }
        let lin = (target - prev.d) / prev.dd;
        let quad = lin - 0.5 * self.d2_deviation(prev) * lin * lin / prev.dd;
        let mut x = if quad > 0.0 && prev.ti + quad < hi {
            prev.ti + quad
        } else if lin > 0.0 && prev.ti + lin < hi {
            prev.ti + lin
        } else {
            0.5 * (lo + hi)
        };
        for _ in 0..200 {
            let r = self.point(x);
            let g = r.d - target;
            if g == 0.0 {
                return r;
            }
            if (g < 0.0) == inc {
                lo = x;
            } else {
                hi = x;
            }
            let step = -g / r.dd;
            if step.abs() <= 1e-9 {
                // x is an end of the bracket, so the clamp keeps the root inside it.
                let xn = (x + step).clamp(lo, hi);
                return self.shifted(&r, xn - x, target);
            }
            let xn = x + step;
            if xn > lo && xn < hi {
                x = xn;
            } else {
                if hi - lo <= 4.0 * f64::EPSILON * hi.abs().max(1e-3) {
                    return self.point(0.5 * (lo + hi));
                }
                x = 0.5 * (lo + hi);
            }
        }
        self.point(x)
    }

    /// exp(−4 k x p cos θₜ) from n cos θₜ.
    fn attenuation_nct(&self, nct: f64) -> f64 {
        if self.kx4 == 0.0 || self.p == 0 {
            1.0
        } else {
            (-self.kx4 * f64::from(self.p) * (nct / self.n)).exp()
        }
    }

    /// ε⊥², ε∥² times the absorption of p chords, at θᵢ.
    fn eps2(&self, ti: f64) -> (f64, f64) {
        let fr = Fresnel::at(self.n, ti);
        let (a, b) = (fr.eps(self.p, true), fr.eps(self.p, false));
        let t = self.attenuation(ti);
        (a * a * t, b * b * t)
    }

    /// exp(−4 k x p cos θₜ).
    pub(super) fn attenuation(&self, ti: f64) -> f64 {
        if self.kx4 == 0.0 || self.p == 0 {
            1.0
        } else {
            let ct = (1.0 - (ti.sin() / self.n).powi(2)).max(0.0).sqrt();
            (-self.kx4 * f64::from(self.p) * ct).exp()
        }
    }

    /// The energy density in θᵢ: ε² T sin θᵢ cos θᵢ (per polarisation); 2π times its
    /// integral over θᵢ is ∫ I dΩ over the angles those rays reach.
    pub(super) fn weight(&self, ti: f64) -> (f64, f64) {
        let (s, c) = ti.sin_cos();
        let c = c.max(0.0);
        let nct = (self.n * self.n - s * s).max(0.0).sqrt();
        let fr = Fresnel::from_cosines(self.n, c, nct);
        let (a, b) = (fr.eps(self.p, true), fr.eps(self.p, false));
        let sc = s * c * self.attenuation_nct(nct);
        (a * a * sc, b * b * sc)
    }

    /// The point intensity (perp, par) at Θ, summed over branches; +∞ at a caustic.
    pub(super) fn point_intensity(&self, theta: f64) -> (f64, f64) {
        let sin_theta = theta.sin();
        let mut acc = (0.0, 0.0);
        self.for_each_branch(theta, |ti| {
            let dd = self.d_deviation(ti).abs();
            let (e1, e2) = self.eps2(ti);
            let ratio = if ti == 0.0 {
                // The central ray at Θ = 0 or π: sin θᵢ / sin Θ → 1/|D'(0)|.
                if dd > 0.0 {
                    1.0 / (dd * dd)
                } else {
                    f64::INFINITY
                }
            } else {
                let den = sin_theta * dd;
                if den > 0.0 {
                    ti.sin() * ti.cos().max(0.0) / den
                } else {
                    f64::INFINITY
                }
            };
            acc.0 += if e1 == 0.0 { 0.0 } else { e1 * ratio };
            acc.1 += if e2 == 0.0 { 0.0 } else { e2 * ratio };
        });
        acc
    }

    /// Adds, for each bucket [edges[j], edges[j+1]] of folded Θ (ascending edges in
    /// [0, π]), ∫ ε² T sin θᵢ cos θᵢ dθᵢ over the θᵢ whose rays land in it.
    pub(super) fn accumulate(&self, edges: &[f64], perp: &mut [f64], par: &mut [f64]) {
        let (pieces, np) = self.pieces();
        let (e_lo, e_hi) = (edges[0], edges[edges.len() - 1]);
        let mut pts: Vec<f64> = Vec::new();
        for &(u, v) in &pieces[..np] {
            let (du, dv) = (self.deviation(u), self.deviation(v));
            let (dmin, dmax) = (du.min(dv), du.max(dv));
            // Sub-pieces between the multiples of π inside (dmin, dmax).
            let k0 = (dmin / PI).floor() as i64;
            let k1 = (dmax / PI).ceil() as i64;
            for k in k0..k1 {
                let a = (k as f64 * PI).max(dmin);
                let b = ((k + 1) as f64 * PI).min(dmax);
                if b <= a {
                    continue;
                }
                // Folded Θ = D − kπ (k even) or (k + 1)π − D (k odd).
                let even = k.rem_euclid(2) == 0;
                let to_d = |th: f64| {
                    if even {
                        k as f64 * PI + th
                    } else {
                        (k + 1) as f64 * PI - th
                    }
                };
                let (th_min, th_max) = if even {
                    (a - k as f64 * PI, b - k as f64 * PI)
                } else {
                    ((k + 1) as f64 * PI - b, (k + 1) as f64 * PI - a)
                };
                let lo = th_min.max(e_lo);
                let hi = th_max.min(e_hi);
                if hi <= lo {
                    continue;
                }
                // θᵢ at the sub-piece ends and at every edge inside.
                pts.clear();
                let ta = self.solve(u, v, du, dv, to_d(lo));
                let tb = self.solve(u, v, du, dv, to_d(hi));
                pts.push(ta);
                pts.push(tb);
                let j0 = edges.partition_point(|&e| e <= lo);
                let j1 = edges.partition_point(|&e| e < hi);
                for &e in &edges[j0..j1] {
                    pts.push(self.solve(u, v, du, dv, to_d(e)));
                }
                pts.sort_by(|a, b| a.total_cmp(b));
                for w in pts.windows(2) {
                    let (t0, t1) = (w[0], w[1]);
                    if t1 <= t0 {
                        continue;
                    }
                    let mid = 0.5 * (t0 + t1);
                    let th_mid = fold_rad(self.deviation(mid));
                    let j = edges.partition_point(|&e| e <= th_mid);
                    if j == 0 || j >= edges.len() {
                        continue;
                    }
                    let (i1, i2) = self.integrate_weight(t0, t1);
                    perp[j - 1] += i1;
                    par[j - 1] += i2;
                }
            }
        }
    }

    /// ∫ weight dθᵢ over a short [a, b] (h = b − a, h·max(p, 1) ≤ 0.02) by one
    /// Gauss–Legendre panel, 4 points if h·max(p, 1) ≤ 0.005, else 8. The weight is
    /// analytic with its nearest complex singularity at least acosh(n) from the real axis,
    /// and R^{p−1} varies on a scale s ≳ 0.1/p (d ln|r|/dθᵢ ≤ 2n/cos θₜ at grazing), so the
    /// n-point rule errs by about (n!)⁴/((2n + 1)((2n)!)²) (h/s)^{2n} of the segment's value:
    /// 2·10⁻⁵ · 0.05⁸ ≈ 10⁻¹⁵ for 4 points, 4·10⁻¹⁰ · 0.2¹⁶ ≈ 10⁻²¹ for 8.
    pub(super) fn integrate_weight_short(&self, a: f64, b: f64) -> (f64, f64) {
        let rules = gauss_legendre_short();
        let (x, w) = if (b - a) * f64::from(self.p.max(1)) <= 0.005 {
            &rules[0]
        } else {
            &rules[1]
        };
        let (c, h) = (0.5 * (a + b), 0.5 * (b - a));
        let mut s = (0.0, 0.0);
        for (xi, wi) in x.iter().zip(w) {
            let v = self.weight(c + h * xi);
            s.0 += wi * v.0;
            s.1 += wi * v.1;
        }
        (s.0 * h, s.1 * h)
    }

    /// ∫ weight dθᵢ over [a, b], adaptive Gauss–Legendre; for p ≥ 4 the interval is first
    /// split geometrically toward grazing incidence, where R^{p−1} concentrates the energy
    /// of high orders in a layer of width ~1/p.
    pub(super) fn integrate_weight(&self, a: f64, b: f64) -> (f64, f64) {
        let f = |t: f64| self.weight(t);
        if self.p < 4 || FRAC_PI_2 - b > 0.25 {
            return adaptive_gauss_legendre(&f, a, b, 1e-18);
        }
        integrate_toward_grazing(&f, a, b, 1e-18)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Formula sheet §2.2, Daimon 20 °C at 550 nm (n = 1.3346833 unrounded; the sheet's
    /// column prints 1.334683): 138.1661° and 128.6690°; higher orders p = 4 41.1195°,
    /// p = 5 44.4924°, p = 6 129.1871°. The sheet prints 4 decimals, so 0.5e-4° plus rounding.
    #[test]
    fn descartes_angles_match_formula_sheet() {
        let n = crate::water::daimon_n(550.0, 20.0).unwrap();
        for (p, want) in [
            (2, 138.1661),
            (3, 128.6690),
            (4, 41.1195),
            (5, 44.4924),
            (6, 129.1871),
        ] {
            let got = rainbow_angle_rad(n, p).unwrap().to_degrees();
            assert!((got - want).abs() < 0.6e-4, "p = {p}: {got} vs {want}");
        }
        assert!(rainbow_angle_rad(0.9, 2).is_err());
    }

    /// The root finder lands every branch on its target to 1e-12 rad in D.
    #[test]
    fn branches_hit_their_angle() {
        for p in [0, 1, 2, 3, 7, 40] {
            for deg in [0.0, 1.0, 45.0, 100.0, 138.0, 179.0, 180.0] {
                let th = f64::to_radians(deg);
                for b in branches(1.333, p, th).unwrap() {
                    let got = fold_rad(b.deviation_rad);
                    assert!((got - th).abs() < 1e-12, "p {p} Θ {deg}: {got}");
                }
            }
        }
    }
}
