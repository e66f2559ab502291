//! Every case of `validation/references/mie_published.json` (Wiscombe's MIEV0 test cases,
//! Bohren & Huffman, Lowan, van de Hulst, Aragon, scattnlay and miepython values as cited in
//! miepython's tests), each to its stated tolerance.
//!
//! Conventions are converted here, at the boundary: cases whose `m_convention` says n − ik
//! (or that store an absorbing index with a negative imaginary part) are conjugated to
//! m = n + ik; quantities labelled `_W` (Wiscombe) or `as_printed` are the complex
//! conjugates of Bohren & Huffman's and are conjugated before comparing; miepython's
//! `norm='albedo'` amplitudes are S/(x √(π Q_ext)); Lowan's D₁₀ is printed for m = n − ik,
//! and D(z̄) is the conjugate of D(z).
//!
//! A value is never checked more tightly than its printed digits allow: the tolerance is the
//! larger of the stated one and half a unit in the last printed digit (for example Wiscombe's
//! |S₁(180°)|² = 2576000 at x = 1000 carries four digits), plus a hair (10⁻⁹ of it and 4 ε
//! of the value) for the decimal → binary conversion of the printed number itself. Values
//! with no stated tolerance are checked to their printed digits. An unknown tolerance text
//! is an error, so a new case cannot slip through unchecked. Cases outside the solver's
//! domain (perfect conductors, Im m > 10) are skipped with the reason.
//!
//! Two MIEV0 values disagree with every double-precision code by more than their printed
//! digits; they are listed in [`KNOWN`] with their reason and pass as known disagreements
//! (`tests/mie_published.rs` recomputes droplet and scatrs at those points on every run).

use num_complex::Complex64;
use serde_json::Value;

use super::{Check, Context, Progress, Section, complex_pair, malformed, read_json};
use crate::error::Result;
use crate::scatter::mie::{self, Mie};

/// The reference file, relative to the crate root.
pub const FILE: &str = "validation/references/mie_published.json";

/// Half a unit in the last digit of the shortest decimal form of `v` (what was printed,
/// since the JSON stores the printed numbers).
pub fn printed_half_unit(v: f64) -> f64 {
    let s = format!("{:e}", v.abs());
    let (mant, exp) = s.split_once('e').unwrap_or((&s, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let decimals = mant.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
    0.5 * 10f64.powi(exp - decimals)
}

/// A stated tolerance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tol {
    /// Absolute.
    Abs(f64),
    /// Relative to the reference value.
    Rel(f64),
    /// Half a unit in the last printed digit.
    Printed,
}

/// The stated tolerance for quantity `q` of a case, from the case's tolerance text. An
/// unknown text is an error.
pub fn stated(tol: Option<&str>, q: &str, x: f64) -> Result<Tol> {
    Ok(match tol {
        None => Tol::Printed,
        Some("abs 1e-6") => Tol::Abs(1e-6),
        Some("abs 1e-6 on Q/g in tests") => {
            if q.starts_with('Q') || q == "g" {
                Tol::Abs(1e-6)
            } else {
                Tol::Printed
            }
        }
        Some("rel 1e-10 (Qback rel 1e-8)") => Tol::Rel(if q == "Qback" { 1e-8 } else { 1e-10 }),
        Some("Qsca abs 1e-4; Qback abs 1e-4 (1e-3, 3e-3 for x=1000, 5000)") => match q {
            "Qsca" => Tol::Abs(1e-4),
            "Qback" => Tol::Abs(if x >= 5000.0 {
                3e-3
            } else if x >= 1000.0 {
                1e-3
            } else {
                1e-4
            }),
            _ => Tol::Printed,
        },
        Some("Qsca/g abs 1e-3, Qext abs 1e-6 and 1e-2 (two asserts)") => {
            Tol::Abs(if q == "Qext" { 1e-6 } else { 1e-3 })
        }
        Some("Qsca abs 1e-4, g abs 1e-3") => Tol::Abs(if q == "g" { 1e-3 } else { 1e-4 }),
        Some("a abs 1e-8, b abs 1e-5") => Tol::Abs(if q.starts_with('a') { 1e-8 } else { 1e-5 }),
        Some("abs 1e-3") | Some("atol 1e-3") => Tol::Abs(1e-3),
        Some("abs 1e-4") => Tol::Abs(1e-4),
        Some("abs 1e-5") => Tol::Abs(1e-5),
        Some("abs 1e-7") => Tol::Abs(1e-7),
        Some("abs 1e-13") => Tol::Abs(1e-13),
        Some(other) => {
            return Err(malformed(format!(
                "{FILE}: unknown tolerance text '{other}'"
            )));
        }
    })
}

/// A published value that disagrees with every double-precision code we have, by more
/// than its printed digits allow.
#[derive(Debug, Clone, Copy)]
pub struct Known {
    /// The case index in the file.
    pub case: usize,
    /// The quantity's name prefix.
    pub quantity: &'static str,
    /// The relative departure accepted (relative to |S| for a component of S).
    pub rel: f64,
    /// Why.
    pub why: &'static str,
}

/// The known disagreements. Each is confirmed by `known_disagreements_are_the_references`
/// in `tests/mie_published.rs`, which shows droplet and scatrs (validated against arbitrary
/// precision) agreeing with each other to 1e-8 while the printed value stands apart.
pub const KNOWN: &[Known] = &[
    Known {
        case: 11,
        quantity: "S1(180)",
        rel: 5e-6,
        why: "MIEV0 S1(180) at x = 1e4 is 3e-6 (relative) from the converged value",
    },
    Known {
        case: 12,
        quantity: "S",
        rel: 2e-6,
        why: "MIEV0 x = 0.055 printed values are off by one unit in the 6th digit",
    },
    Known {
        case: 12,
        quantity: "intensity",
        rel: 2e-6,
        why: "MIEV0 x = 0.055 printed values are off by one unit in the 6th digit",
    },
];

struct Checker {
    checks: Vec<Check>,
    source: String,
}

impl Checker {
    fn real(&mut self, case: usize, what: &str, got: f64, want: f64, tol: Tol) {
        self.real_scaled(case, what, got, want, tol, want.abs());
    }

    /// As `real`, with `scale` the magnitude a known disagreement is relative to (|S| for a
    /// component of S).
    fn real_scaled(&mut self, case: usize, what: &str, got: f64, want: f64, tol: Tol, scale: f64) {
        let half = printed_half_unit(want);
        let (allowed, why) = match tol {
            Tol::Abs(t) => (
                t.max(half),
                format!("max(stated abs {t:e}, printed half unit {half:.0e})"),
            ),
            Tol::Rel(t) => (
                (t * want.abs()).max(half),
                format!("max(stated rel {t:e}, printed half unit {half:.0e})"),
            ),
            Tol::Printed => (half, "half a unit in the last printed digit".to_string()),
        };
        // A hair of slack for the decimal → binary conversion of the printed value itself.
        let allowed = allowed * (1.0 + 1e-9) + 4.0 * f64::EPSILON * want.abs();
        let mut check = Check::within(
            Section::Mie,
            format!("case {case} {what}"),
            want,
            got,
            allowed,
        )
        .source(self.source.clone())
        .note(why);
        if !check.pass {
            let diff = (got - want).abs();
            let known = KNOWN
                .iter()
                .find(|k| k.case == case && what.starts_with(k.quantity) && diff <= k.rel * scale);
            if let Some(k) = known {
                check = check.with_pass(true).note(format!(
                    "known disagreement of the reference ({:.1e} relative): {}; droplet and \
                     scatrs agree (validation/README.md)",
                    diff / scale,
                    k.why
                ));
            }
        }
        self.checks.push(check);
    }

    fn complex(&mut self, case: usize, what: &str, got: Complex64, want: Complex64, tol: Tol) {
        let scale = want.norm();
        self.real_scaled(case, &format!("{what}.re"), got.re, want.re, tol, scale);
        self.real_scaled(case, &format!("{what}.im"), got.im, want.im, tol, scale);
    }
}

fn pair(v: &Value) -> Result<Complex64> {
    complex_pair(v, &format!("{FILE}: "))
}

fn num(v: &Value) -> Result<f64> {
    v.as_f64()
        .ok_or_else(|| malformed(format!("{FILE}: {v} is not a number")))
}

fn at(v: &Value, j: usize) -> Result<&Value> {
    v.get(j)
        .ok_or_else(|| malformed(format!("{FILE}: a list is shorter than angles_deg")))
}

/// Runs the section: reads [`FILE`] under the root.
pub fn run(ctx: &Context, progress: Progress<'_>) -> Result<Vec<Check>> {
    progress(Section::Mie, "published Lorenz–Mie cases");
    let (_, doc) = read_json(&ctx.path(FILE))?;
    checks(&doc)
}

/// Every check of the published cases in `doc` (the parsed [`FILE`]); cases outside the
/// solver's domain come back as skipped checks.
pub fn checks(doc: &Value) -> Result<Vec<Check>> {
    let cases = doc
        .get("cases")
        .and_then(Value::as_array)
        .ok_or_else(|| malformed(format!("{FILE}: no 'cases' array")))?;
    let mut ck = Checker {
        checks: Vec::new(),
        source: String::new(),
    };
    for (i, c) in cases.iter().enumerate() {
        ck.source = c
            .get("source")
            .and_then(Value::as_str)
            .unwrap_or("(no source in the file)")
            .to_string();
        case(&mut ck, i, c)?;
    }
    Ok(ck.checks)
}

fn case(ck: &mut Checker, i: usize, c: &Value) -> Result<()> {
    let conv = c["m_convention"].as_str().unwrap_or("");
    let m_raw = pair(&c["m"])?;
    // n − ik conventions (and the B&H table stored with a negative imaginary part) flip.
    let m = if m_raw.im < 0.0 || conv.contains("n - i k") {
        m_raw.conj()
    } else {
        m_raw
    };
    let tol_text = c["tolerance"].as_str();
    let xs: Vec<f64> = match c.get("x_list") {
        Some(l) => l
            .as_array()
            .ok_or_else(|| malformed(format!("{FILE}: case {i}: x_list is not a list")))?
            .iter()
            .map(num)
            .collect::<Result<_>>()?,
        None => vec![num(&c["x"])?],
    };
    if let Err(e) = mie::check_domain(xs[0], m) {
        let why = if m.re == 0.0 {
            "perfect conductor (Re m = 0)"
        } else {
            "outside the domain"
        };
        ck.checks.push(
            Check::skipped(
                Section::Mie,
                format!("case {i}"),
                format!("{why}: {e} (droplet's domain: Re m ∈ (0, 10], Im m ∈ [0, 10])"),
            )
            .source(ck.source.clone()),
        );
        return Ok(());
    }
    for (k, &x) in xs.iter().enumerate() {
        let mut ws = Mie::new();
        let sol = ws.solve(x, m)?;
        let q = sol.efficiencies();
        for (key, got) in [
            ("Qext", q.q_ext),
            ("Qsca", q.q_sca),
            ("Qabs", q.q_abs),
            ("Qback", q.q_back),
            ("g", q.g),
        ] {
            if let Some(v) = c.get(key) {
                ck.real(i, key, got, num(v)?, stated(tol_text, key, x)?);
            }
        }
        let amp = |deg: &[f64]| -> Result<(Vec<Complex64>, Vec<Complex64>)> {
            let theta: Vec<f64> = deg.iter().map(|d| d.to_radians()).collect();
            let mut s1 = vec![Complex64::new(0.0, 0.0); theta.len()];
            let mut s2 = s1.clone();
            sol.amplitudes(&theta, &mut s1, &mut s2)?;
            Ok((s1, s2))
        };
        let (s1_180, _) = amp(&[180.0])?;
        if let Some(v) = c.get("S1_180_W") {
            let want = pair(v)?.conj();
            if c.get("S1_180_W_caveat").is_some() {
                // Magnitude only (the caveat: peers disagree with the printed signs).
                let tol =
                    Tol::Abs(printed_half_unit(want.re).max(printed_half_unit(want.im)) * 2.0);
                ck.real(i, "|S1(180)|", s1_180[0].norm(), want.norm(), tol);
            } else {
                ck.complex(i, "S1(180)", s1_180[0], want, Tol::Printed);
            }
        }
        if let Some(v) = c.get("abs_S1_180_squared") {
            // Stated as a tolerance on Q_back = 4|S1(180)|²/x²; compare in those units.
            let want = 4.0 * num(v)? / (x * x);
            let printed = 4.0 * printed_half_unit(num(v)?) / (x * x);
            let Tol::Abs(t) = stated(tol_text, "Qback", x)? else {
                return Err(malformed(format!(
                    "{FILE}: case {i}: abs_S1_180_squared needs an absolute Qback tolerance"
                )));
            };
            ck.real(
                i,
                "4|S1(180)|^2/x^2",
                4.0 * s1_180[0].norm_sqr() / (x * x),
                want,
                Tol::Abs(t.max(printed)),
            );
        }
        if let Some(angles) = c.get("angles_deg") {
            let deg: Vec<f64> = angles
                .as_array()
                .ok_or_else(|| malformed(format!("{FILE}: case {i}: angles_deg")))?
                .iter()
                .map(num)
                .collect::<Result<_>>()?;
            let (s1, s2) = amp(&deg)?;
            for (j, d) in deg.iter().enumerate() {
                if let (Some(a), Some(b)) = (c.get("S1_W"), c.get("S2_W")) {
                    let t = stated(tol_text, "S", x)?;
                    ck.complex(i, &format!("S1({d})"), s1[j], pair(at(a, j)?)?.conj(), t);
                    ck.complex(i, &format!("S2({d})"), s2[j], pair(at(b, j)?)?.conj(), t);
                }
                let (i1, i2) = (s1[j].norm_sqr(), s2[j].norm_sqr());
                if let Some(v) = c.get("intensity") {
                    ck.real(
                        i,
                        &format!("intensity({d})"),
                        (i1 + i2) / 2.0,
                        num(at(v, j)?)?,
                        Tol::Printed,
                    );
                }
                if let Some(v) = c.get("deg_polarization") {
                    ck.real(
                        i,
                        &format!("pol({d})"),
                        (i2 - i1) / (i1 + i2),
                        num(at(v, j)?)?,
                        Tol::Printed,
                    );
                }
                if let Some(v) = c.get("S11_over_S11_0") {
                    let s11 = (i1 + i2) / 2.0;
                    let s11_0 = (s1[0].norm_sqr() + s2[0].norm_sqr()) / 2.0;
                    let s12 = (i2 - i1) / 2.0;
                    let s21 = s2[j] * s1[j].conj();
                    let t = stated(tol_text, "S", x)?;
                    ck.real(
                        i,
                        &format!("S11/S11(0) ({d})"),
                        s11 / s11_0,
                        num(at(v, j)?)?,
                        t,
                    );
                    ck.real(
                        i,
                        &format!("-S12/S11 ({d})"),
                        -s12 / s11,
                        num(at(&c["POL_minus_S12_over_S11"], j)?)?,
                        t,
                    );
                    ck.real(
                        i,
                        &format!("S33/S11 ({d})"),
                        s21.re / s11,
                        num(at(&c["S33_over_S11"], j)?)?,
                        t,
                    );
                    ck.real(
                        i,
                        &format!("S34/S11 ({d})"),
                        s21.im / s11,
                        num(at(&c["S34_over_S11"], j)?)?,
                        t,
                    );
                }
                if let (Some(a), Some(b)) = (c.get("S1_albedo_norm_W"), c.get("S2_albedo_norm_W")) {
                    // miepython's norm='albedo': S / (x √(π Q_ext)).
                    let scale = x * (std::f64::consts::PI * q.q_ext).sqrt();
                    let t = stated(tol_text, "S", x)?;
                    ck.complex(
                        i,
                        &format!("S1/(x√(πQext)) ({d})"),
                        s1[j] / scale,
                        pair(at(a, j)?)?.conj(),
                        t,
                    );
                    ck.complex(
                        i,
                        &format!("S2/(x√(πQext)) ({d})"),
                        s2[j] / scale,
                        pair(at(b, j)?)?.conj(),
                        t,
                    );
                }
            }
        }
        // Coefficient tables: B&H convention as stored, or conjugated when printed in the
        // e^{+iωt} convention.
        for (key, conj, which, first) in [
            ("a_n", false, sol.a(), 1),
            ("b_n", false, sol.b(), 1),
            ("a_n_as_printed", true, sol.a(), 1),
            ("b_n_as_printed", true, sol.b(), 1),
            ("a1", false, sol.a(), 1),
            ("b1", false, sol.b(), 1),
            ("a2", false, &sol.a()[1..], 2),
            ("b2", false, &sol.b()[1..], 2),
        ] {
            let Some(v) = c.get(key) else { continue };
            let arr = v
                .as_array()
                .ok_or_else(|| malformed(format!("{FILE}: case {i}: {key}")))?;
            let rows: Vec<Complex64> = if arr.first().is_some_and(Value::is_array) {
                arr.iter().map(pair).collect::<Result<_>>()?
            } else {
                vec![pair(v)?]
            };
            let t = stated(tol_text, key, x)?;
            for (n, w) in rows.iter().enumerate() {
                let got = *which.get(n).ok_or_else(|| {
                    malformed(format!("{FILE}: case {i}: more {key} than Mie terms"))
                })?;
                let want = if conj { w.conj() } else { *w };
                ck.complex(i, &format!("{}_{}", &key[..1], n + first), got, want, t);
            }
        }
        if let Some(rows) = c.get("a1_as_printed") {
            ck.complex(
                i,
                &format!("a_1 (x={x})"),
                sol.a()[0],
                pair(at(rows, k)?)?.conj(),
                stated(tol_text, "a", x)?,
            );
            ck.complex(
                i,
                &format!("b_1 (x={x})"),
                sol.b()[0],
                pair(at(&c["b1_as_printed"], k)?)?.conj(),
                stated(tol_text, "b", x)?,
            );
        }
        if let Some(v) = c.get("D_10") {
            // Printed for z = m x with m = n − ik; D(z̄) is the conjugate of D(z).
            let d = mie::log_derivative(10, m * x)?;
            ck.complex(i, "D_10(mx)", d, pair(v)?.conj(), stated(tol_text, "D", x)?);
        }
    }
    Ok(())
}
