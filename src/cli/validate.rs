//! `droplet validate`: the whole validation suite, a table on stdout, and the Markdown
//! report written atomically.

use std::io::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use droplet::validate::{self, Options, Section};

use super::args::{CliError, json_line, output_dir_exists};

/// The flags of `droplet validate` (documented on the subcommand).
#[derive(Args, Debug)]
pub struct ValidateArgs {
    /// The crate root, the directory holding validation/ (default: the current directory).
    #[arg(long, default_value = ".", value_name = "DIR")]
    root: PathBuf,
    /// Where to write the Markdown report (default: ROOT/validation/REPORT.md).
    #[arg(long, value_name = "FILE")]
    report: Option<PathBuf>,
    /// A quarter of the Monte Carlo samples and a tenth of the chi-square samples (the
    /// 3-standard-error tolerances widen with them); the report says so.
    #[arg(long)]
    quick: bool,
    /// Print one JSON object (every check, the counts, the time) instead of the table.
    #[arg(long)]
    json: bool,
}

/// The output and the exit code: 0 when every check passes, 1 when any fails.
pub fn run(a: &ValidateArgs) -> Result<(String, i32), CliError> {
    if !a.root.join("validation").is_dir() {
        return Err(CliError::flag(
            "--root",
            format!(
                "{} has no validation/ directory; give droplet's crate root",
                a.root.display()
            ),
        ));
    }
    let report_path = a
        .report
        .clone()
        .unwrap_or_else(|| a.root.join("validation/REPORT.md"));
    output_dir_exists("--report", &report_path)?;
    let options = Options {
        quick: a.quick,
        sections: Section::ALL.to_vec(),
    };
    let start = Instant::now();
    let progress = |section: Section, what: &str| {
        let mut err = std::io::stderr().lock();
        let _ = writeln!(
            err,
            "validate [{:>9}] {what} ({:.1} s)",
            section.name(),
            start.elapsed().as_secs_f64()
        );
    };
    let report =
        validate::run(&a.root, &options, &progress).map_err(|e| CliError::flag("--root", e))?;
    droplet::atomic::write_atomic(&report_path, report.to_markdown().as_bytes())
        .map_err(|e| CliError::flag("--report", e))?;
    eprintln!("validate: report written to {}", report_path.display());
    let code = if report.pass { 0 } else { 1 };
    let text = if a.json {
        json_line(&report)?
    } else {
        report.to_table()
    };
    Ok((text, code))
}
