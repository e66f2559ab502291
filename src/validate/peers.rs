//! droplet against the outputs of peer codes recorded under `validation/peers/` (the
//! scripts there run them by hand; this needs no Python). A file that is absent is a
//! skipped check, not a failure; a file that is present but unreadable fails.
//!
//! * `mie_peers.json` (miepython 3.3.0, scattnlay 2.4; 84 cases × 20 angles): Q_ext, Q_sca
//!   and g to 10⁻⁹ relative; |S₁|², |S₂|² to max(10⁻⁷, 10⁻⁹ x) relative wherever
//!   |S|² > 10⁻¹² x². scattnlay departs at a few points (x = 300 and 1000 backscatter,
//!   S₂(90°) at x = 0.1); there the departure must be confirmed as scattnlay's, by miepython
//!   (same file) and by droplet's plain BHMIE transcription
//!   ([`scatter::mie::reference`](crate::scatter::mie::reference)) both agreeing with
//!   droplet within the bound, and must stay below 10⁻⁵. (`tests/mie_peers.rs` uses scatrs,
//!   a dev-dependency, as the second witness.)
//! * `mitsuba/slab_results.json`: Mitsuba 3 rendering droplet's exported `tabphase` table
//!   (single scattering, 10 geometries) against the closed form with the table's p, within
//!   3 standard errors of Mitsuba's 16 runs; where p(Θ) and p(π − Θ) differ by more than 6
//!   standard errors the opposite direction convention must be rejected (> 3σ), and the
//!   file Mitsuba read must be the one droplet writes.
//! * `mitsuba/volpath_results.json`: Mitsuba 3 `volpath` with multiple scattering in a slab;
//!   droplet's [`SlabSpec`] is run on the same geometry (one run serves both faces and
//!   both of Mitsuba's roulette settings), and the two must agree within 3 combined
//!   standard errors. The tabulated phase function is the one Mitsuba rendered:
//!   `rain_550nm.txt` as `tabphase` reads it ([`as_mitsuba_reads`]), not rain.json's own
//!   p, whose forward peak (~0.3° wide with the sun's disc) Mitsuba's 16384 nodes spread
//!   over their first interval (0.9°). With that peak, multiple scattering under a
//!   collimated sun is heavy-tailed for any next-event estimator (the light diffracted
//!   forward is reached only by rare paths turning back toward the sun), so these cases get
//!   4·10⁶ samples even in quick mode. Not compared: Mitsuba's diagnostic cases (a float32
//!   film known to bias the sum) and the cases where its Russian roulette makes the
//!   estimator's variance infinite (its standard error is then no error bar; the `_no_rr`
//!   twin is compared instead).
//!
//! Direction conventions: Mitsuba's `tabphase` values run from cos θ = −1 (backward) to 1
//! (forward) in droplet's cos θ = d_in · d_out, because Mitsuba's wi points away from the
//! scattering point (the export flips it; `table::io::mitsuba_values`). Both Mitsuba files
//! give the sun's propagation as (√(1 − μ₀²), 0, −μ₀) and the observed light's as
//! (√(1 − μ²) cos φ, √(1 − μ²) sin φ, ±μ) (+ top, − bottom), droplet's slab convention
//! (φ = 0 in `volpath_results.json`).

use std::f64::consts::PI;
use std::path::Path;
use std::sync::Arc;

use num_complex::Complex64;
use serde_json::Value;

use super::{
    Check, Context, Progress, Section, array, complex_pair, malformed, num, read_json, text,
};
use crate::error::Result;
use crate::sampling::phase_sampler::PhaseSampler;
use crate::scatter::mie::Mie;
use crate::scatter::mie::reference::ReferenceMie;
use crate::table::TableColumn;
use crate::table::io::{mitsuba_values, read_json as read_table, read_mitsuba_values};
use crate::volume::slab::{Integrator, SlabResult, SlabSpec};
use crate::volume::{PathTracer, Phase, SingleScatter};

/// miepython and scattnlay, relative to the crate root.
pub const MIE_PEERS: &str = "validation/peers/mie_peers.json";
/// The Mitsuba folder, relative to the crate root.
pub const MITSUBA: &str = "validation/peers/mitsuba";

/// Runs the section.
pub fn run(ctx: &Context, progress: Progress<'_>) -> Result<Vec<Check>> {
    let mut out = Vec::new();
    progress(Section::Peers, "miepython and scattnlay");
    guarded(
        &ctx.path(MIE_PEERS),
        "miepython and scattnlay",
        &mut out,
        mie_peers,
    );
    let folder = ctx.path(MITSUBA);
    progress(Section::Peers, "Mitsuba 3 tabphase, single scattering");
    let column = load_column(&folder);
    guarded(
        &folder.join("slab_results.json"),
        "Mitsuba 3 tabphase slab",
        &mut out,
        |doc, out| mitsuba_slab(&folder, doc, column_ref(&column)?, out),
    );
    progress(Section::Peers, "Mitsuba 3 volpath, multiple scattering");
    guarded(
        &folder.join("volpath_results.json"),
        "Mitsuba 3 volpath",
        &mut out,
        |doc, out| mitsuba_volpath(ctx, doc, &column, progress, out),
    );
    Ok(out)
}

/// Runs `f` on the JSON at `path`: a skipped check if the file is absent, a failed one if
/// it cannot be read or does not hold what `f` needs.
fn guarded(
    path: &Path,
    what: &str,
    out: &mut Vec<Check>,
    f: impl FnOnce(&Value, &mut Vec<Check>) -> Result<()>,
) {
    let shown = path.display().to_string();
    if !path.exists() {
        out.push(
            Check::skipped(
                Section::Peers,
                what,
                format!("skipped (no peer output): {shown} is absent"),
            )
            .source(shown),
        );
        return;
    }
    let result = read_json(path).and_then(|(_, doc)| f(&doc, out));
    if let Err(e) = result {
        out.push(
            Check::condition(
                Section::Peers,
                format!("{what}: the peer output is readable"),
                f64::NAN,
                false,
            )
            .source(shown)
            .note(format!("{e}")),
        );
    }
}

/// A check on a worst case: passes when `worst` ≤ `tolerance`; shown as the difference.
fn worst(name: String, worst: f64, tolerance: f64) -> Check {
    let mut c = Check::condition(Section::Peers, name, f64::NAN, worst <= tolerance);
    c.difference = worst;
    c.tolerance = tolerance;
    c
}

fn rel(a: f64, b: f64) -> f64 {
    if a == b { 0.0 } else { (a - b).abs() / b.abs() }
}

fn pair(v: &Value) -> Result<Complex64> {
    complex_pair(v, "")
}

fn mie_peers(doc: &Value, out: &mut Vec<Check>) -> Result<()> {
    let angles = super::numbers(doc, "angles_deg")?;
    let theta: Vec<f64> = angles.iter().map(|d| d.to_radians()).collect();
    let peers = ["miepython", "scattnlay"];
    let mut compared = [0usize; 2];
    let mut values = [0usize; 2];
    let mut worst_q = [0.0f64; 2];
    let mut worst_s = [0.0f64; 2];
    let mut beyond: [Vec<String>; 2] = [Vec::new(), Vec::new()];
    let (mut confirmed, mut worst_confirmed) = (0usize, 0.0f64);
    let mut ws = Mie::new();
    for case in array(doc, "cases")? {
        let x = num(case, "x")?;
        let m = Complex64::new(num(case, "m_re")?, num(case, "m_im")?);
        let sol = ws.solve(x, m)?;
        let q = sol.efficiencies();
        let mut s1 = vec![Complex64::new(0.0, 0.0); theta.len()];
        let mut s2 = s1.clone();
        sol.amplitudes(&theta, &mut s1, &mut s2)?;
        let terms = sol.terms();
        let mut bhmie: Option<ReferenceMie> = None;
        let tol = (1e-7f64).max(1e-9 * x);
        for (p, peer) in peers.iter().enumerate() {
            let r = &case[*peer];
            if r.is_null() {
                continue;
            }
            compared[p] += 1;
            for (name, ours) in [("q_ext", q.q_ext), ("q_sca", q.q_sca), ("g", q.g)] {
                let d = rel(ours, num(r, name)?);
                worst_q[p] = worst_q[p].max(d);
            }
            for (key, ours) in [("s1", &s1), ("s2", &s2)] {
                for (k, v) in array(r, key)?.iter().enumerate() {
                    let theirs = pair(v)?.norm_sqr();
                    if theirs <= 1e-12 * x * x {
                        continue;
                    }
                    values[p] += 1;
                    let d = rel(ours[k].norm_sqr(), theirs);
                    if d <= tol {
                        worst_s[p] = worst_s[p].max(d / tol);
                        continue;
                    }
                    let at = format!("x = {x}, m = {m}, |{key}|² at {}°: {d:.1e}", angles[k]);
                    if *peer == "scattnlay" {
                        // Confirm droplet by miepython (same file) and by plain BHMIE.
                        let mp = pair(&case["miepython"][key][k])
                            .map(|c| c.norm_sqr())
                            .unwrap_or(f64::NAN);
                        let b = match &bhmie {
                            Some(b) => b,
                            None => bhmie.insert(ReferenceMie::solve(x, m, Some(terms))?),
                        };
                        let (b1, b2) = b.amplitudes(theta[k].cos());
                        let bh = if key == "s1" { b1 } else { b2 }.norm_sqr();
                        let ours = ours[k].norm_sqr();
                        if rel(ours, mp) <= tol && rel(ours, bh) <= tol && d <= 1e-5 {
                            confirmed += 1;
                            worst_confirmed = worst_confirmed.max(d);
                            continue;
                        }
                    }
                    worst_s[p] = worst_s[p].max(d / tol);
                    beyond[p].push(at);
                }
            }
        }
    }
    let source = |p: usize| {
        format!(
            "{} via {MIE_PEERS} (validation/peers/mie_peers.py; conventions converted to Bohren & Huffman there)",
            peers[p]
        )
    };
    for p in 0..2 {
        let name = peers[p];
        out.push(
            worst(
                format!(
                    "{name}: Q_ext, Q_sca, g in {} cases: worst relative difference",
                    compared[p]
                ),
                worst_q[p],
                1e-9,
            )
            .source(source(p))
            .note("1e-9 relative: both codes are exact to rounding here"),
        );
        let mut c = worst(
            format!(
                "{name}: |S₁|², |S₂|² ({} values{}): worst relative difference ÷ its tolerance",
                values[p],
                if p == 1 { ", confirmed departures aside" } else { "" }
            ),
            worst_s[p],
            1.0,
        )
        .source(source(p))
        .note("tolerance max(1e-7, 1e-9 x) relative wherever |S|² > 1e-12 x² (the size-dependent bound also used against scatrs); shown as a fraction of it".to_string());
        if !beyond[p].is_empty() {
            c.pass = false;
            c.note = format!("{}; beyond it: {}", c.note, beyond[p].join("; "));
        }
        out.push(c);
    }
    out.push(
        worst(
            format!(
                "scattnlay departures confirmed as scattnlay's ({confirmed} values): worst relative departure"
            ),
            worst_confirmed,
            1e-5,
        )
        .source(source(1))
        .note(
            "at each, miepython and droplet's plain BHMIE both agree with droplet within max(1e-7, 1e-9 x); \
             scattnlay's departure is bounded by 1e-5 (validation/README.md)",
        ),
    );
    let total = compared[0] + compared[1];
    out.push(
        Check::condition(
            Section::Peers,
            format!("peer results compared: {total} (at least 150)"),
            total as f64,
            total >= 150,
        )
        .source(source(0)),
    );
    Ok(())
}

/// rain.json's one column (the table Mitsuba's tabphase values were written from).
fn load_column(folder: &Path) -> Result<TableColumn> {
    let table = read_table(&folder.join("rain.json"))?;
    if table.columns.len() != 1 {
        return Err(malformed(format!(
            "{}/rain.json has {} wavelengths, not 1",
            folder.display(),
            table.columns.len()
        )));
    }
    Ok(table.columns[0].clone())
}

fn column_ref(c: &Result<TableColumn>) -> Result<&TableColumn> {
    c.as_ref().map_err(|e| e.clone())
}

/// Mean and standard error of the recorded passes (`run_values`), else the recorded ones.
fn mean_se(c: &Value, mean_key: &str, se_key: &str) -> Result<(f64, f64, usize)> {
    if let Some(runs) = c.get("run_values").and_then(Value::as_array) {
        let v: Vec<f64> = runs.iter().filter_map(Value::as_f64).collect();
        if v.len() >= 2 && v.len() == runs.len() {
            let n = v.len() as f64;
            let mean = v.iter().sum::<f64>() / n;
            let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
            return Ok((mean, (var / n).sqrt(), v.len()));
        }
    }
    Ok((num(c, mean_key)?, num(c, se_key)?, 0))
}

/// Θ between the sun's propagation (sin θ₀, 0, −μ₀) and the observed light's
/// (s cos φ, s sin φ, ±μ).
fn scattering_angle(top: bool, mu0: f64, mu: f64, phi: f64) -> f64 {
    let (s0, s) = ((1.0 - mu0 * mu0).sqrt(), (1.0 - mu * mu).sqrt());
    let wz = if top { mu } else { -mu };
    (s0 * s * phi.cos() - mu0 * wz).clamp(-1.0, 1.0).acos()
}

/// L/E⊥ = ω p(Θ) × this, once scattered.
fn slab_factor(top: bool, mu0: f64, mu: f64, tau: f64) -> f64 {
    if top {
        mu0 / (mu0 + mu) * (1.0 - (-tau * (1.0 / mu0 + 1.0 / mu)).exp())
    } else if (mu - mu0).abs() < 1e-12 {
        tau / mu0 * (-tau / mu0).exp()
    } else {
        mu0 / (mu0 - mu) * ((-tau / mu0).exp() - (-tau / mu).exp())
    }
}

fn mitsuba_slab(folder: &Path, doc: &Value, col: &TableColumn, out: &mut Vec<Check>) -> Result<()> {
    let source = "Mitsuba 3 (validation/peers/mitsuba_slab.py → mitsuba/slab_results.json), \
                  closed form of transport.json single_scattering_slab with rain.json's p(Θ)";
    // The file Mitsuba read is the one droplet writes.
    let on_disk = read_mitsuba_values(&folder.join("rain_550nm.txt"))?;
    let written = mitsuba_values(col, on_disk.len())?;
    let differ = on_disk.iter().zip(&written).filter(|(a, b)| a != b).count();
    out.push(
        Check::condition(
            Section::Peers,
            format!(
                "Mitsuba read droplet's export: rain_550nm.txt = mitsuba_values(rain.json), {} values differing",
                differ
            ),
            differ as f64,
            differ == 0 && on_disk.len() == written.len(),
        )
        .source("droplet::table::io::mitsuba_values of rain.json's column")
        .note("exact equality: regenerate both with mitsuba_slab.py --regenerate if this fails"),
    );
    let integrator = &doc["integrator"];
    let conditions = integrator["type"].as_str() == Some("volpath")
        && integrator["max_depth"].as_i64() == Some(2)
        && doc["max_depth_check"]["1"].as_f64() == Some(0.0)
        && doc["max_depth_check"]["3"].as_f64() > doc["max_depth_check"]["2"].as_f64();
    out.push(
        Check::condition(
            Section::Peers,
            "Mitsuba slab run conditions: volpath, max_depth 2 (max_depth 1 empty, 3 above 2)",
            f64::NAN,
            conditions,
        )
        .source(source),
    );
    let (mut asymmetric, mut tab_cases) = (0, 0);
    for c in array(doc, "cases")? {
        let what = text(c, "what")?;
        let top = match text(c, "geometry")? {
            "reflected" => true,
            "transmitted" => false,
            g => return Err(malformed(format!("{what}: geometry '{g}'"))),
        };
        let (mu0, mu, phi) = (num(c, "mu0")?, num(c, "mu")?, num(c, "phi")?);
        let (tau, omega) = (num(c, "tau")?, num(c, "omega")?);
        let theta = scattering_angle(top, mu0, mu, phi);
        let (mean, se, runs) = mean_se(c, "mitsuba_mean", "mitsuba_stderr")?;
        let factor = omega * slab_factor(top, mu0, mu, tau);
        let isotropic = c["phase"].as_str() == Some("isotropic");
        let (cf, cf_opposite) = if isotropic {
            (factor / (4.0 * PI), factor / (4.0 * PI))
        } else {
            tab_cases += 1;
            (factor * col.phase(theta), factor * col.phase(PI - theta))
        };
        let deg = theta.to_degrees();
        out.push(
            Check::within(
                Section::Peers,
                format!("Mitsuba tabphase slab, {what} (Θ = {deg:.2}°) vs closed form"),
                cf,
                mean,
                3.0 * se,
            )
            .source(source)
            .note(format!(
                "3σ (σ = {se:.2e}: std of Mitsuba's {runs} runs / √runs); z = {:+.2}",
                (mean - cf) / se
            )),
        );
        if !isotropic && (cf - cf_opposite).abs() > 6.0 * se {
            asymmetric += 1;
            out.push(
                Check::departs(
                    Section::Peers,
                    format!("opposite convention p(π − Θ) rejected, {what} (Θ = {deg:.2}°)"),
                    cf_opposite,
                    mean,
                    3.0 * se,
                )
                .source(source)
                .note(format!(
                    "passes when Mitsuba is more than 3σ from the closed form with p(π − Θ) \
                     (z = {:+.0}): a sign error in the export would fit it instead",
                    (mean - cf_opposite) / se
                )),
            );
        }
    }
    out.push(
        Check::condition(
            Section::Peers,
            format!(
                "Mitsuba slab: {tab_cases} tabphase cases, {asymmetric} that tell p(Θ) from p(π − Θ) (need 9 and 6)"
            ),
            asymmetric as f64,
            tab_cases >= 9 && asymmetric >= 6,
        )
        .source(source),
    );
    Ok(())
}

/// The phase function Mitsuba's `tabphase` renders from `values` (nodes at
/// cos θ = −1 + 2j/(n − 1), backward first, p linear in cos θ between them, normalised by
/// the trapezoid integral), as a droplet column linear in θ: the node angles, with the 200
/// intervals at either end, where cos θ is curved in θ, split into 32. Its integral is
/// 1 − 1.5·10⁻⁴ before it is renormalised.
///
/// It differs from rain.json's own p mainly in the forward peak: the sun-averaged peak of
/// 500 µm drops is ~0.3° wide, Mitsuba's first node interval 0.9°.
pub fn as_mitsuba_reads(values: &[f64], like: &TableColumn) -> Result<TableColumn> {
    let n = values.len();
    if n < 2 {
        return Err(malformed("a tabphase file needs at least 2 values"));
    }
    let d = 2.0 / (n - 1) as f64;
    let integral: f64 = values.windows(2).map(|p| 0.5 * (p[0] + p[1]) * d).sum();
    let read = |c: f64| -> f64 {
        let s = ((c + 1.0) / d).clamp(0.0, (n - 1) as f64);
        let j = (s.floor() as usize).min(n - 2);
        let t = s - j as f64;
        (values[j] * (1.0 - t) + values[j + 1] * t) / integral / (2.0 * PI)
    };
    let mut nodes: Vec<f64> = (0..n)
        .rev()
        .map(|j| (-1.0 + d * j as f64).clamp(-1.0, 1.0).acos())
        .collect();
    nodes[0] = 0.0;
    nodes[n - 1] = PI;
    let mut theta = Vec::with_capacity(n + 2 * 200 * 32);
    for k in 0..n - 1 {
        let sub = if k < 200 || k + 200 >= n - 1 { 32 } else { 1 };
        for i in 0..sub {
            theta.push(nodes[k] + (nodes[k + 1] - nodes[k]) * i as f64 / sub as f64);
        }
    }
    theta.push(PI);
    let phase_per_sr: Vec<f64> = theta.iter().map(|t| read(t.cos())).collect();
    let mut col = TableColumn {
        theta_rad: theta,
        phase_per_sr,
        perp_per_sr: None,
        par_per_sr: None,
        refinement: None,
        ..like.clone()
    };
    let norm = col.integral();
    for v in &mut col.phase_per_sr {
        *v /= norm;
    }
    col.g = col.mean_cos();
    Ok(col)
}

fn mitsuba_volpath(
    ctx: &Context,
    doc: &Value,
    column: &Result<TableColumn>,
    progress: Progress<'_>,
    out: &mut Vec<Check>,
) -> Result<()> {
    let source =
        "Mitsuba 3 volpath (validation/peers/mitsuba_volpath.py → mitsuba/volpath_results.json)";
    let mut table_phase: Option<Phase> = None;
    // droplet's runs, by everything but the side (one run gives both faces) and Mitsuba's
    // roulette (droplet's estimator is the same unbiased one for both).
    let mut runs: Vec<(String, SlabResult, u64, &'static str)> = Vec::new();
    for (k, c) in array(doc, "cases")?.iter().enumerate() {
        let name = text(c, "name")?;
        let label = format!("Mitsuba volpath {name}");
        if let Some(d) = c.get("diagnostic").and_then(Value::as_str) {
            out.push(
                Check::skipped(
                    Section::Peers,
                    label,
                    format!("not compared: a diagnostic of Mitsuba itself ({d})"),
                )
                .source(source),
            );
            continue;
        }
        if c["estimator_variance"].as_str() == Some("infinite") {
            out.push(
                Check::skipped(
                    Section::Peers,
                    label,
                    "not compared: Mitsuba's Russian roulette makes its estimator's variance \
                     infinite here (ω² > 0.95 in a semi-infinite medium), so its standard \
                     error is no error bar; the roulette-free twin (_no_rr) is compared",
                )
                .source(source),
            );
            continue;
        }
        let (omega, tau, mu0, mu) = (
            num(c, "omega")?,
            num(c, "tau")?,
            num(c, "mu0")?,
            num(c, "mu")?,
        );
        let top = match text(c, "side")? {
            "top" => true,
            "bottom" => false,
            s => return Err(malformed(format!("{name}: side '{s}'"))),
        };
        let phase_name = text(c, "phase")?;
        let tabulated = phase_name.starts_with("table:");
        let phase = match phase_name {
            "isotropic" => Phase::Isotropic,
            p if p.starts_with("hg:") => {
                let g: f64 = p[3..]
                    .parse()
                    .map_err(|_| malformed(format!("{name}: phase '{p}'")))?;
                Phase::hg(g)?
            }
            "table:rain_550nm" => match &table_phase {
                Some(p) => p.clone(),
                None => {
                    let values = read_mitsuba_values(&ctx.path(MITSUBA).join("rain_550nm.txt"))?;
                    let col = as_mitsuba_reads(&values, column_ref(column)?)?;
                    let p = Phase::Table(Arc::new(PhaseSampler::new(&col)?));
                    table_phase = Some(p.clone());
                    p
                }
            },
            p => return Err(malformed(format!("{name}: phase '{p}'"))),
        };
        let max_depth = c["max_depth"].as_i64().unwrap_or(-1);
        let single = match max_depth {
            2 => true,
            -1 => false,
            d if d > 2 => false,
            d => return Err(malformed(format!("{name}: max_depth {d}"))),
        };
        let key = format!("{omega} {tau} {phase_name} {mu0} {mu} {single}");
        let index = match runs.iter().position(|(k, ..)| *k == key) {
            Some(i) => i,
            None => {
                progress(Section::Peers, &format!("Mitsuba volpath {name}"));
                let (integrator, how) = if single {
                    (
                        Integrator::Single(SingleScatter::FreeFlight),
                        "single scattering (free flight), as Mitsuba's max_depth 2",
                    )
                } else {
                    (
                        Integrator::Path(PathTracer::default()),
                        "path tracer, unbiased",
                    )
                };
                // Enough samples for droplet's error to sit near Mitsuba's, within the
                // suite's budget. Multiple scattering with the rain table is heavy-tailed
                // (next-event estimation toward a collimated sun through the forward peak:
                // ~0.7 per sample on top, ~6 at the bottom, against ~1e-3 for HG): the
                // light diffracted forward is carried by rare paths, and below ~10⁶
                // samples a run often holds none of them, its mean low and its standard
                // error no error bar. It gets 4·10⁶, also in quick mode.
                let n = match (single, tabulated, tau > 100.0) {
                    (true, ..) => ctx.samples(100_000),
                    (false, true, _) => 4_000_000,
                    (false, false, true) => ctx.samples(100_000),
                    (false, false, false) if matches!(phase, Phase::Isotropic) => {
                        ctx.samples(200_000)
                    }
                    _ => ctx.samples(400_000),
                };
                let spec = SlabSpec {
                    integrator,
                    samples: n,
                    seed: 900 + k as u64,
                    albedo: omega,
                    optical_depth: tau,
                    phase,
                    mu0,
                    view_mu: mu,
                    ..SlabSpec::default()
                };
                runs.push((key, spec.run(&|_| {})?, n, how));
                runs.len() - 1
            }
        };
        let (_, r, n, how) = &runs[index];
        let (d, dse) = if top {
            (r.radiance_up, r.stderr.radiance_up)
        } else {
            (r.radiance_down, r.stderr.radiance_down)
        };
        let (m, mse, passes) = mean_se(c, "mitsuba_radiance", "mitsuba_stderr")?;
        let se = dse.hypot(mse);
        let cut = if max_depth > 2 {
            format!(
                "; Mitsuba's cut after {} scatterings changes its expectation by less than \
                 ω^{} = {:.0e} of the value",
                max_depth - 1,
                max_depth - 1,
                omega.powi((max_depth - 1) as i32)
            )
        } else {
            String::new()
        };
        let phase_note = match (tabulated, single) {
            (false, _) => "",
            (true, true) => {
                "; p is rain_550nm.txt as Mitsuba reads it (linear in cos θ over its nodes)"
            }
            (true, false) => {
                "; p is rain_550nm.txt as Mitsuba reads it (linear in cos θ over its nodes: \
                 rain.json's ~0.3° forward peak spread over the first node interval, 0.9°); \
                 heavy-tailed (variance per sample ~0.7 top, ~6 bottom: the forward-diffracted \
                 light is reached by rare paths), and with rain.json's own sharper peak \
                 droplet's variance is ~10× larger still"
            }
        };
        let against = match c["reference"].as_f64() {
            Some(v) => format!(
                "; the reference {v:.6} ({}) is {:+.1}σ from droplet, {:+.1}σ from Mitsuba",
                c["reference_source"]
                    .as_str()
                    .unwrap_or("")
                    .split([';', ','])
                    .next()
                    .unwrap_or(""),
                (d - v) / dse,
                (m - v) / mse
            ),
            None => String::new(),
        };
        out.push(
            Check::within(
                Section::Peers,
                format!(
                    "{label} (ω {omega}, τ {tau}, {phase_name}, μ₀ {mu0}, μ {mu}, {}): droplet vs Mitsuba",
                    if top { "top" } else { "bottom" }
                ),
                m,
                d,
                3.0 * se,
            )
            .source(source)
            .note(format!(
                "3 combined σ: droplet ± {dse:.2e} ({n} samples, {how}), Mitsuba ± {mse:.2e} \
                 (std of {passes} passes / √passes); z = {:+.2}{cut}{phase_note}{against}",
                (d - m) / se
            )),
        );
    }
    Ok(())
}
