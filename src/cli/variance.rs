//! `droplet variance`: importance against naive sampling, in variance, time and efficiency.

use std::path::PathBuf;

use clap::Args;
use droplet::error::Range;
use droplet::sampling::variance::variance_study;

use super::args::{CliError, SampleArgs, fmt_num, json_line, read_table, table_of, whole};

/// The flags of `droplet variance` (documented on the subcommand).
#[derive(Args, Debug)]
pub struct VarianceArgs {
    /// A table (.json or .csv); without it, a Mie table of a 500 µm drop with the sun's disc,
    /// 380–780 nm every 20 nm, is built first (a few seconds).
    #[arg(long, value_name = "FILE")]
    table: Option<PathBuf>,
    #[command(flatten)]
    run: SampleArgs,
}

#[derive(serde::Serialize)]
struct Output {
    rows: Vec<droplet::sampling::variance::VarianceRow>,
}

pub fn run(a: &VarianceArgs) -> Result<String, CliError> {
    let samples = whole("--samples", &a.run.samples, Range::closed(2.0, 1e9))? as usize;
    let seed = a.run.seed.get()?;
    let lib = |e: droplet::Error| CliError::flag("--table", e);
    let t = match &a.table {
        Some(p) => read_table("--table", p)?,
        None => {
            let wavelengths: Vec<f64> = (0..=20).map(|i| 380.0 + 20.0 * i as f64).collect();
            droplet::table::mie_water_table(
                500.0,
                &wavelengths,
                1e-3,
                droplet::table::SunProfile::Uniform,
            )
            .map_err(lib)?
        }
    };
    let rows = variance_study(&t, samples, seed).map_err(|e| CliError::flag("--samples", e))?;
    let out = Output { rows };
    if a.run.json.on() {
        return json_line(&out);
    }
    let header = [
        "function",
        "sampler",
        "estimate",
        "reference",
        "variance",
        "ns",
        "efficiency",
    ];
    let body = table_of(&header, &out.rows, |r| {
        vec![
            r.function.clone(),
            r.sampler.clone(),
            fmt_num(r.estimate),
            fmt_num(r.reference),
            format!("{:.3e}", r.variance_per_sample),
            format!("{:.1}", r.ns_per_sample),
            format!("{:.3e}", r.efficiency),
        ]
    });
    Ok(format!(
        "variance per sample, time per sample and efficiency 1/(variance × time), {samples} samples per row\n{body}"
    ))
}
