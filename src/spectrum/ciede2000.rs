//! CIE 1976 L*a*b* and the colour differences ΔE*ab (CIE 1976) and ΔE₀₀ (CIEDE2000,
//! CIE 142-2001, after the implementation notes of Sharma, Wu & Dalal 2005).

/// CIE 1976 L*a*b* of `xyz` against the white `white` (CIE 15:2004 §8.2.1):
/// L* = 116 f(Y/Y_n) − 16, a* = 500 (f(X/X_n) − f(Y/Y_n)), b* = 200 (f(Y/Y_n) − f(Z/Z_n)),
/// f(t) = t^{1/3} above (6/29)³ and t/(3 (6/29)²) + 4/29 below.
pub fn xyz_to_lab(xyz: [f64; 3], white: [f64; 3]) -> [f64; 3] {
    let d: f64 = 6.0 / 29.0;
    let f = |t: f64| {
        if t > d * d * d {
            t.cbrt()
        } else {
            t / (3.0 * d * d) + 4.0 / 29.0
        }
    };
    let (fx, fy, fz) = (
        f(xyz[0] / white[0]),
        f(xyz[1] / white[1]),
        f(xyz[2] / white[2]),
    );
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// The CIEDE2000 colour difference ΔE₀₀ between two L*a*b* colours, with k_L = k_C = k_H = 1
/// (CIE 142-2001), following the implementation notes of Sharma, Wu & Dalal (2005)[^1]:
///
/// * G = ½ (1 − √(C̄⁷/(C̄⁷ + 25⁷))) from the mean chroma C̄ of the inputs; a′ = (1 + G) a,
///   C′ = √(a′² + b²), h′ = atan2(b, a′) in [0°, 360°) (0 when a′ = b = 0);
/// * ΔL′ = L₂ − L₁, ΔC′ = C₂′ − C₁′, Δh′ = h₂′ − h₁′ brought into [−180°, 180°] (0 if
///   either chroma is 0), ΔH′ = 2 √(C₁′C₂′) sin(Δh′/2);
/// * h̄′ the mean hue: (h₁′ + h₂′)/2 when |h₁′ − h₂′| ≤ 180°, else shifted by ±180° to the
///   shorter arc (h₁′ + h₂′ when either chroma is 0);
/// * T = 1 − 0.17 cos(h̄′ − 30°) + 0.24 cos 2h̄′ + 0.32 cos(3h̄′ + 6°) − 0.20 cos(4h̄′ − 63°),
///   S_L = 1 + 0.015 (L̄′ − 50)²/√(20 + (L̄′ − 50)²), S_C = 1 + 0.045 C̄′,
///   S_H = 1 + 0.015 C̄′ T, R_T = −sin(2Δθ) R_C with Δθ = 30° exp(−((h̄′ − 275°)/25°)²),
///   R_C = 2 √(C̄′⁷/(C̄′⁷ + 25⁷));
/// * ΔE₀₀ = √((ΔL′/S_L)² + (ΔC′/S_C)² + (ΔH′/S_H)² + R_T (ΔC′/S_C)(ΔH′/S_H)).
///
/// It is symmetric in its arguments and 0 for equal colours. Checked against the 34 test
/// pairs of Sharma et al. (Table 1) in `tests/speed_accuracy_models.rs`.
///
/// [^1]: G. Sharma, W. Wu, E. N. Dalal, "The CIEDE2000 color-difference formula:
///     implementation notes, supplementary test data, and mathematical observations",
///     Color Research & Application 30(1), 21–30 (2005), doi:10.1002/col.20070.
pub fn ciede2000(lab1: [f64; 3], lab2: [f64; 3]) -> f64 {
    let [l1, a1, b1] = lab1;
    let [l2, a2, b2] = lab2;
    let pow7 = |v: f64| v.powi(7);
    let k25 = pow7(25.0);
    let c_mean = 0.5 * (a1.hypot(b1) + a2.hypot(b2));
    let g = 0.5 * (1.0 - (pow7(c_mean) / (pow7(c_mean) + k25)).sqrt());
    let (a1p, a2p) = ((1.0 + g) * a1, (1.0 + g) * a2);
    let (c1p, c2p) = (a1p.hypot(b1), a2p.hypot(b2));
    let hue = |b: f64, a: f64| {
        if a == 0.0 && b == 0.0 {
            0.0
        } else {
            b.atan2(a).to_degrees().rem_euclid(360.0)
        }
    };
    let (h1p, h2p) = (hue(b1, a1p), hue(b2, a2p));
    let dl = l2 - l1;
    let dc = c2p - c1p;
    let chroma_product = c1p * c2p;
    let dh = if chroma_product == 0.0 {
        0.0
    } else {
        let d = h2p - h1p;
        if d > 180.0 {
            d - 360.0
        } else if d < -180.0 {
            d + 360.0
        } else {
            d
        }
    };
    let dh_big = 2.0 * chroma_product.sqrt() * (0.5 * dh).to_radians().sin();
    let l_mean = 0.5 * (l1 + l2);
    let cp_mean = 0.5 * (c1p + c2p);
    let h_mean = if chroma_product == 0.0 {
        h1p + h2p
    } else if (h1p - h2p).abs() <= 180.0 {
        0.5 * (h1p + h2p)
    } else if h1p + h2p < 360.0 {
        0.5 * (h1p + h2p + 360.0)
    } else {
        0.5 * (h1p + h2p - 360.0)
    };
    let cosd = |deg: f64| deg.to_radians().cos();
    let t = 1.0 - 0.17 * cosd(h_mean - 30.0)
        + 0.24 * cosd(2.0 * h_mean)
        + 0.32 * cosd(3.0 * h_mean + 6.0)
        - 0.20 * cosd(4.0 * h_mean - 63.0);
    let d_theta = 30.0 * (-((h_mean - 275.0) / 25.0).powi(2)).exp();
    let r_c = 2.0 * (pow7(cp_mean) / (pow7(cp_mean) + k25)).sqrt();
    let l50 = (l_mean - 50.0).powi(2);
    let s_l = 1.0 + 0.015 * l50 / (20.0 + l50).sqrt();
    let s_c = 1.0 + 0.045 * cp_mean;
    let s_h = 1.0 + 0.015 * cp_mean * t;
    let r_t = -(2.0 * d_theta).to_radians().sin() * r_c;
    let (tl, tc, th) = (dl / s_l, dc / s_c, dh_big / s_h);
    (tl * tl + tc * tc + th * th + r_t * tc * th)
        .max(0.0)
        .sqrt()
}

/// The CIE 1976 difference ΔE*ab, the Euclidean distance in L*a*b*.
pub fn delta_e76(lab1: [f64; 3], lab2: [f64; 3]) -> f64 {
    ((lab1[0] - lab2[0]).powi(2) + (lab1[1] - lab2[1]).powi(2) + (lab1[2] - lab2[2]).powi(2)).sqrt()
}
