//! The validation suite as a library: every check of droplet against the published and
//! peer references in `validation/`, as one list of [`Check`]s with their tolerances, which
//! `droplet validate` prints and writes to `validation/REPORT.md`.
//!
//! The sections, one file each:
//!
//! * [`mie`]: the published Lorenz–Mie cases (`validation/references/mie_published.json`)
//!   to their stated tolerance or their printed digits, with the conventions converted at
//!   the boundary and the known disagreements of the references named.
//! * [`transport`]: the volume integrators against the closed forms and published tables
//!   of `validation/references/transport.json` (single scattering, van de Hulst's slab,
//!   Chandrasekhar's semi-infinite medium), the white furnace, energy conservation, and the
//!   paper's estimator options measured.
//! * [`sampler`]: the chi-square test of the inverse-CDF phase sampler on a small Mie table
//!   and its eval = pdf check.
//! * [`peers`]: miepython and scattnlay (`validation/peers/mie_peers.json`) and Mitsuba 3
//!   (`validation/peers/mitsuba/`), where their outputs are present; an absent file is a
//!   skipped check, not a failure.
//!
//! # What counts as right (DESIGN.md)
//!
//! * A printed reference value is met to the larger of its stated tolerance and half a
//!   unit in its last printed digit.
//! * A Monte Carlo estimate is met within 3 standard errors of its stated sample count
//!   (fixed seeds, so a run is reproducible), plus the reference's own rounding where it is
//!   printed to few digits. With n such checks an exact estimator still fails one by chance
//!   with probability 1 − 0.9973ⁿ; the report says how many there are.
//! * Where the suite shows that an estimator is biased (the paper's options), the check is
//!   a *measured* row: it passes when the estimate departs from the exact answer by more
//!   than the stated threshold, i.e. when the bias the report states is there.
//!
//! Every [`Check`] carries its reference, the value droplet computed, the difference, the
//! tolerance and, in `note`, why that tolerance.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;
use serde_json::Value;

use crate::error::{Error, Result};

pub mod mie;
pub mod peers;
pub mod sampler;
pub mod transport;

/// The part of the suite a check belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Section {
    /// Published Lorenz–Mie cases.
    Mie,
    /// Light transport: closed forms, published tables, identities.
    Transport,
    /// The importance sampler's chi-square test.
    Sampler,
    /// Peer codes: miepython, scattnlay, Mitsuba 3.
    Peers,
}

impl Section {
    /// Every section, in the order they run.
    pub const ALL: [Section; 4] = [
        Section::Mie,
        Section::Transport,
        Section::Sampler,
        Section::Peers,
    ];

    /// The short name (`mie`, `transport`, `sampler`, `peers`).
    pub fn name(self) -> &'static str {
        match self {
            Section::Mie => "mie",
            Section::Transport => "transport",
            Section::Sampler => "sampler",
            Section::Peers => "peers",
        }
    }

    /// The heading in the report.
    pub fn title(self) -> &'static str {
        match self {
            Section::Mie => "Lorenz–Mie: published cases",
            Section::Transport => "Light transport: closed forms, published tables, identities",
            Section::Sampler => "Importance sampler: chi-square and eval = pdf",
            Section::Peers => "Peer codes: miepython, scattnlay, Mitsuba 3",
        }
    }
}

/// One comparison: droplet's value against a reference, with its tolerance and why.
///
/// `difference` is value − reference. An agreement check passes when
/// |difference| ≤ tolerance; a measured departure (name starting `measured:`) passes when
/// the departure the note states is there. A skipped check (`skipped`) has `pass` true and
/// its reason in `note`. Numbers that do not apply are NaN (null in JSON, — in tables).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    /// The section.
    pub section: Section,
    /// What is checked.
    pub name: String,
    /// The reference value.
    pub reference: f64,
    /// droplet's value.
    pub value: f64,
    /// value − reference.
    pub difference: f64,
    /// The allowed |difference| (for a measured departure: the threshold it must exceed).
    pub tolerance: f64,
    /// Whether the check passed (true for a skipped check).
    pub pass: bool,
    /// Not run (a peer output is absent, or a case is outside the solver's domain).
    pub skipped: bool,
    /// Where the reference comes from.
    pub source: String,
    /// Why this tolerance; what is known about a disagreement; why it was skipped.
    pub note: String,
}

impl Check {
    fn base(section: Section, name: impl Into<String>) -> Self {
        Self {
            section,
            name: name.into(),
            reference: f64::NAN,
            value: f64::NAN,
            difference: f64::NAN,
            tolerance: f64::NAN,
            pass: false,
            skipped: false,
            source: String::new(),
            note: String::new(),
        }
    }

    /// Agreement: passes when |value − reference| ≤ tolerance (false for any NaN).
    pub fn within(
        section: Section,
        name: impl Into<String>,
        reference: f64,
        value: f64,
        tolerance: f64,
    ) -> Self {
        Self::compared(section, name.into(), reference, value, tolerance, |d| {
            d.abs() <= tolerance
        })
    }

    /// A measured departure: passes when |value − reference| > threshold, i.e. when the
    /// estimate is shown to differ from the exact answer. The name is prefixed `measured:`.
    pub fn departs(
        section: Section,
        name: impl Into<String>,
        reference: f64,
        value: f64,
        threshold: f64,
    ) -> Self {
        let name = format!("measured: {}", name.into());
        Self::compared(section, name, reference, value, threshold, |d| {
            d.abs() > threshold
        })
    }

    /// A comparison of `value` with `reference`: the difference value − reference, the
    /// tolerance (or threshold) beside it, and `pass` of the difference as the outcome.
    fn compared(
        section: Section,
        name: String,
        reference: f64,
        value: f64,
        tolerance: f64,
        pass: impl FnOnce(f64) -> bool,
    ) -> Self {
        let difference = value - reference;
        Self {
            reference,
            value,
            difference,
            tolerance,
            pass: pass(difference),
            ..Self::base(section, name)
        }
    }

    /// A condition with no single reference number (`value` is what was measured).
    pub fn condition(section: Section, name: impl Into<String>, value: f64, pass: bool) -> Self {
        Self {
            value,
            pass,
            ..Self::base(section, name)
        }
    }

    /// Not run, with the reason.
    pub fn skipped(section: Section, name: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            pass: true,
            skipped: true,
            note: reason.into(),
            ..Self::base(section, name)
        }
    }

    /// Sets where the reference comes from.
    pub fn source(mut self, source: impl Into<String>) -> Self {
        self.source = source.into();
        self
    }

    /// Sets the note (why this tolerance).
    pub fn note(mut self, note: impl Into<String>) -> Self {
        self.note = note.into();
        self
    }

    /// Overrides the outcome (for a known, explained disagreement, or a composite test).
    pub fn with_pass(mut self, pass: bool) -> Self {
        self.pass = pass;
        self
    }

    /// `pass`, `FAIL` or `skipped`.
    pub fn status(&self) -> &'static str {
        if self.skipped {
            "skipped"
        } else if self.pass {
            "pass"
        } else {
            "FAIL"
        }
    }
}

/// How much to run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Options {
    /// A quarter of the Monte Carlo samples (the tolerances, 3 standard errors, widen by 2×
    /// accordingly) and a tenth of the chi-square samples.
    pub quick: bool,
    /// The sections to run, in order.
    pub sections: Vec<Section>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            quick: false,
            sections: Section::ALL.to_vec(),
        }
    }
}

/// What a section needs: where the data are, and how much to run.
#[derive(Debug, Clone)]
pub struct Context {
    /// The crate root (the directory holding `validation/`).
    pub root: PathBuf,
    /// Quick mode.
    pub quick: bool,
}

impl Context {
    /// A path under the root.
    pub fn path(&self, relative: &str) -> PathBuf {
        self.root.join(relative)
    }

    /// Monte Carlo samples for a check that uses `full` in a full run.
    pub fn samples(&self, full: u64) -> u64 {
        if self.quick {
            (full / 4).max(1000)
        } else {
            full
        }
    }
}

/// Told of each step as it starts: the section and what is being checked.
pub type Progress<'a> = &'a (dyn Fn(Section, &str) + Sync);

/// Pass, fail and skip counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Counts {
    /// Checks run that passed.
    pub passed: usize,
    /// Checks that failed.
    pub failed: usize,
    /// Checks not run.
    pub skipped: usize,
}

/// Everything one run checked.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The checks, section by section.
    pub checks: Vec<Check>,
    /// Wall time of the run, seconds.
    pub seconds: f64,
    /// Whether it ran in quick mode.
    pub quick: bool,
    /// Worker threads available to the Monte Carlo (rayon).
    pub threads: usize,
    /// The counts.
    pub counts: Counts,
    /// Whether every check passed.
    pub pass: bool,
}

/// Runs the sections of `options` against the data under `root` (the crate root, holding
/// `validation/`). An error means the suite could not run (no `validation/references`, a
/// malformed reference file); a disagreement is a failed [`Check`], never an error.
pub fn run(root: &Path, options: &Options, progress: Progress<'_>) -> Result<Report> {
    let start = Instant::now();
    let references = root.join("validation/references");
    if !references.is_dir() {
        return Err(Error::Io {
            path: references.display().to_string(),
            reason: "no such directory: the root must be droplet's crate root, which holds \
                     validation/references"
                .into(),
        });
    }
    let ctx = Context {
        root: root.to_path_buf(),
        quick: options.quick,
    };
    let mut checks = Vec::new();
    for &section in &options.sections {
        let mut more = match section {
            Section::Mie => mie::run(&ctx, progress)?,
            Section::Transport => transport::run(&ctx, progress)?,
            Section::Sampler => sampler::run(&ctx, progress)?,
            Section::Peers => peers::run(&ctx, progress)?,
        };
        checks.append(&mut more);
    }
    let mut counts = Counts::default();
    for c in &checks {
        if c.skipped {
            counts.skipped += 1;
        } else if c.pass {
            counts.passed += 1;
        } else {
            counts.failed += 1;
        }
    }
    Ok(Report {
        pass: counts.failed == 0,
        checks,
        seconds: start.elapsed().as_secs_f64(),
        quick: options.quick,
        threads: rayon::current_num_threads(),
        counts,
    })
}

impl Report {
    /// The failed checks.
    pub fn failures(&self) -> impl Iterator<Item = &Check> {
        self.checks.iter().filter(|c| !c.pass)
    }

    /// The checks of one section.
    pub fn section(&self, section: Section) -> impl Iterator<Item = &Check> {
        self.checks.iter().filter(move |c| c.section == section)
    }

    fn sections(&self) -> Vec<Section> {
        let mut s: Vec<Section> = Vec::new();
        for c in &self.checks {
            if !s.contains(&c.section) {
                s.push(c.section);
            }
        }
        s
    }

    fn summary_line(&self) -> String {
        let c = self.counts;
        format!(
            "{} checks: {} passed, {} failed, {} skipped; {:.1} s on {} thread{}{}",
            self.checks.len(),
            c.passed,
            c.failed,
            c.skipped,
            self.seconds,
            self.threads,
            if self.threads == 1 { "" } else { "s" },
            if self.quick { " (quick mode)" } else { "" }
        )
    }

    /// A plain-text table per section (check, reference, value, difference, tolerance,
    /// pass), the notes of failed checks under their row, and a summary line.
    pub fn to_table(&self) -> String {
        let mut out = String::new();
        for section in self.sections() {
            let rows: Vec<&Check> = self.section(section).collect();
            let _ = writeln!(out, "== {} ({}) ==", section.title(), section.name());
            let cells: Vec<[String; 6]> = rows.iter().map(|c| cells(c)).collect();
            let header = [
                "check",
                "reference",
                "value",
                "difference",
                "tolerance",
                "pass",
            ];
            let mut width = header.map(|h| h.chars().count());
            for r in &cells {
                for (w, c) in width.iter_mut().zip(r) {
                    *w = (*w).max(c.chars().count());
                }
            }
            let line = |cols: [&str; 6]| -> String {
                let mut s = String::new();
                for (k, (c, w)) in cols.iter().zip(width).enumerate() {
                    let pad = w.saturating_sub(c.chars().count());
                    if k == 0 {
                        s.push_str(c);
                        s.push_str(&" ".repeat(pad));
                    } else {
                        s.push_str("  ");
                        s.push_str(&" ".repeat(pad));
                        s.push_str(c);
                    }
                }
                s.trim_end().to_string() + "\n"
            };
            out += &line(header);
            for (c, r) in rows.iter().zip(&cells) {
                out += &line([&r[0], &r[1], &r[2], &r[3], &r[4], &r[5]]);
                if !c.pass && !c.note.is_empty() {
                    let _ = writeln!(out, "    ↳ {}", c.note);
                }
            }
            out.push('\n');
        }
        let _ = writeln!(
            out,
            "{}: {}",
            if self.pass { "PASS" } else { "FAIL" },
            self.summary_line()
        );
        out
    }

    /// The report as Markdown: how to read it, then one table per section with the note of
    /// every row and the sources listed once under the table.
    pub fn to_markdown(&self) -> String {
        let mut out = String::new();
        out += "# Validation report\n\n";
        let _ = writeln!(
            out,
            "Written by `droplet validate` (`cargo run --release -- validate`). **{}**: {}.\n",
            if self.pass { "PASS" } else { "FAIL" },
            self.summary_line()
        );
        out += "How to read it: *difference* is droplet's value minus the reference. A check \
                passes when |difference| ≤ *tolerance*. A printed reference is met to the \
                larger of its stated tolerance and half a unit in its last printed digit. A \
                Monte Carlo estimate is met within 3 standard errors of the stated sample \
                count (fixed seeds, so every run gives the same numbers), plus the \
                reference's own rounding. Rows named *measured:* show a bias the suite \
                expects (the original paper's estimator options): they pass when the estimate \
                departs from the exact answer by more than the stated threshold. Each row's \
                note says why its tolerance is what it is; sources are listed under each \
                table.\n\n";
        let mc = self
            .checks
            .iter()
            .filter(|c| !c.skipped && (c.note.contains("3σ") || c.note.contains("3 combined σ")))
            .count();
        if mc > 0 {
            let _ = writeln!(
                out,
                "There are {mc} checks at 3 standard errors. If every estimator were exact and \
                 its errors Gaussian, each would still fail by chance with probability \
                 0.27 %, so one or more of them with probability 1 − 0.9973^{mc} = {:.0} %; \
                 a failure at 3–4σ calls for a rerun with more samples before it is read as a \
                 bug.\n",
                100.0 * (1.0 - 0.9973f64.powi(mc as i32))
            );
        }
        let fails: Vec<&Check> = self.failures().collect();
        if !fails.is_empty() {
            out += "## Failures\n\n";
            for c in &fails {
                let _ = writeln!(
                    out,
                    "* {} / {}: value {}, reference {}, difference {}, tolerance {}. {}",
                    c.section.name(),
                    c.name,
                    fmt_value(c.value, c.tolerance, c.difference),
                    fmt_value(c.reference, c.tolerance, c.difference),
                    fmt_small(c.difference),
                    fmt_small(c.tolerance),
                    c.note
                );
            }
            out.push('\n');
        }
        for section in self.sections() {
            let rows: Vec<&Check> = self.section(section).collect();
            let (mut p, mut f, mut s) = (0, 0, 0);
            for c in &rows {
                match c.status() {
                    "pass" => p += 1,
                    "FAIL" => f += 1,
                    _ => s += 1,
                }
            }
            let _ = writeln!(
                out,
                "## {}\n\n{} checks: {p} passed, {f} failed, {s} skipped.\n",
                section.title(),
                rows.len()
            );
            let mut sources: Vec<&str> = Vec::new();
            out +=
                "| check | reference | value | difference | tolerance | pass | note | source |\n";
            out += "| --- | ---: | ---: | ---: | ---: | --- | --- | --- |\n";
            for c in &rows {
                let r = cells(c);
                let src = if c.source.is_empty() {
                    String::new()
                } else {
                    let k = match sources.iter().position(|s| *s == c.source) {
                        Some(k) => k,
                        None => {
                            sources.push(&c.source);
                            sources.len() - 1
                        }
                    };
                    format!("[{}]", k + 1)
                };
                let status = if c.pass || c.skipped {
                    r[5].clone()
                } else {
                    "**FAIL**".into()
                };
                let _ = writeln!(
                    out,
                    "| {} | {} | {} | {} | {} | {} | {} | {} |",
                    md(&r[0]),
                    r[1],
                    r[2],
                    r[3],
                    r[4],
                    status,
                    md(&c.note),
                    src
                );
            }
            if !sources.is_empty() {
                out += "\nSources:\n\n";
                for (k, s) in sources.iter().enumerate() {
                    let _ = writeln!(out, "{}. {}", k + 1, md(s));
                }
            }
            out.push('\n');
        }
        out
    }
}

/// The six table cells of a check.
fn cells(c: &Check) -> [String; 6] {
    [
        c.name.clone(),
        fmt_value(c.reference, c.tolerance, c.difference),
        fmt_value(c.value, c.tolerance, c.difference),
        fmt_small(c.difference),
        fmt_small(c.tolerance),
        c.status().to_string(),
    ]
}

/// Escapes a cell for a Markdown table.
fn md(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// A value shown to a tenth of the leading digit of the larger of the tolerance and the
/// difference (between 3 and 12 significant digits), so agreement is visible without noise
/// digits and a large departure without false precision; 6 digits when neither is known;
/// — for NaN.
pub fn fmt_value(v: f64, tolerance: f64, difference: f64) -> String {
    if v.is_nan() {
        return "—".into();
    }
    if v == 0.0 {
        // −0 and +0 alike (a value exact by symmetry may carry the sign of its rounding).
        return "0".into();
    }
    if v.is_infinite() {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor() as i32;
    let scale = [tolerance, difference.abs()]
        .into_iter()
        .filter(|t| t.is_finite() && *t > 0.0)
        .fold(0.0, f64::max);
    let sig = if scale > 0.0 {
        let resolution = (scale / 10.0).log10().floor() as i32;
        (mag - resolution + 1).clamp(3, 12) as usize
    } else if v.fract() == 0.0 && v.abs() < 1e15 {
        // A count.
        return format!("{v}");
    } else {
        6
    };
    if (-3..6).contains(&mag) {
        let decimals = (sig as i32 - 1 - mag).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.prec$e}", prec = sig - 1)
    }
}

/// A difference or tolerance: two decimals in scientific form, 0 as 0, — for NaN.
pub fn fmt_small(v: f64) -> String {
    if v.is_nan() {
        "—".into()
    } else if v == 0.0 {
        "0".into()
    } else if v.is_infinite() {
        format!("{v}")
    } else {
        format!("{v:.2e}")
    }
}

/// Reads and parses a JSON file; the text is returned too (for printed digits).
pub fn read_json(path: &Path) -> Result<(String, Value)> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    let value = serde_json::from_str(&text).map_err(|e| Error::Io {
        path: path.display().to_string(),
        reason: format!("not valid JSON: {e}"),
    })?;
    Ok((text, value))
}

/// A malformed reference file.
pub(crate) fn malformed(what: impl Into<String>) -> Error {
    Error::InvalidInput {
        name: "reference file",
        reason: what.into(),
    }
}

/// The complex number of a JSON pair `[re, im]`; `file` (with its `: `, or empty) opens the
/// error.
pub(crate) fn complex_pair(v: &Value, file: &str) -> Result<num_complex::Complex64> {
    match (
        v.get(0).and_then(Value::as_f64),
        v.get(1).and_then(Value::as_f64),
    ) {
        (Some(re), Some(im)) => Ok(num_complex::Complex64::new(re, im)),
        _ => Err(malformed(format!("{file}{v} is not a [re, im] pair"))),
    }
}

/// The number at `key` of a JSON object.
pub(crate) fn num(v: &Value, key: &str) -> Result<f64> {
    v.get(key)
        .and_then(Value::as_f64)
        .ok_or_else(|| malformed(format!("missing number '{key}'")))
}

/// The string at `key` of a JSON object.
pub(crate) fn text<'a>(v: &'a Value, key: &str) -> Result<&'a str> {
    v.get(key)
        .and_then(Value::as_str)
        .ok_or_else(|| malformed(format!("missing string '{key}'")))
}

/// The array at `key` of a JSON object.
pub(crate) fn array<'a>(v: &'a Value, key: &str) -> Result<&'a Vec<Value>> {
    v.get(key)
        .and_then(Value::as_array)
        .ok_or_else(|| malformed(format!("missing array '{key}'")))
}

/// The numbers of the array at `key`.
pub(crate) fn numbers(v: &Value, key: &str) -> Result<Vec<f64>> {
    array(v, key)?
        .iter()
        .map(|x| {
            x.as_f64()
                .ok_or_else(|| malformed(format!("'{key}' holds a non-number")))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_show_digits_down_to_the_tolerance() {
        assert_eq!(fmt_value(0.0910494945, 3e-4, 1e-5), "0.09105");
        assert_eq!(
            fmt_value(2.3513823571578834, 2.35e-10, 1e-15),
            "2.35138235716"
        );
        assert_eq!(fmt_value(f64::NAN, 1.0, 0.0), "—");
        assert_eq!(fmt_value(2576000.0, 1e3, 10.0), "2.5760e6");
        // A departure far beyond the tolerance is shown to the departure's digits.
        assert_eq!(fmt_value(6858.0, 1e-9, 6858.0), "6858");
        assert_eq!(fmt_value(0.0033445, f64::NAN, f64::NAN), "0.00334450");
        assert_eq!(fmt_value(168.0, f64::NAN, f64::NAN), "168");
        assert_eq!(fmt_small(-1.234e-5), "-1.23e-5");
    }

    #[test]
    fn checks_pass_and_fail_as_stated() {
        let s = Section::Transport;
        assert!(Check::within(s, "a", 1.0, 1.1, 0.2).pass);
        assert!(!Check::within(s, "a", 1.0, 1.3, 0.2).pass);
        assert!(!Check::within(s, "a", 1.0, f64::NAN, 0.2).pass);
        let d = Check::departs(s, "cut", 1.0, 0.5, 0.1);
        assert!(d.pass && d.name.starts_with("measured: "));
        assert!(!Check::departs(s, "cut", 1.0, 0.95, 0.1).pass);
        let k = Check::skipped(s, "peer", "no peer output");
        assert!(k.pass && k.skipped && k.status() == "skipped");
    }
}
