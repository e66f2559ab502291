//! `droplet water`: the refractive index of water per wavelength.

use clap::Args;
use droplet::error::Range;
use droplet::water::Water;

use super::args::{CliError, WaterModelArg, fmt_num, list, table, temperature_c};

/// The flags of `droplet water` (documented on the subcommand).
#[derive(Args, Debug)]
pub struct WaterArgs {
    /// Vacuum wavelengths in nm: a list `400,550,700` or a range `380:780:10` (ends included).
    #[arg(long, allow_hyphen_values = true, value_name = "LIST")]
    wavelengths_nm: String,
    /// Water temperature in °C.
    #[arg(
        long,
        default_value = "20",
        allow_hyphen_values = true,
        value_name = "T"
    )]
    temperature_c: String,
    /// Formula for the real part n.
    #[arg(long, value_enum, default_value = "iapws")]
    model: WaterModelArg,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

const FLAGS: &[(&str, &str)] = &[
    ("wavelength_nm", "--wavelengths-nm"),
    ("temperature_c", "--temperature-c"),
];

#[derive(serde::Serialize)]
struct Row {
    wavelength_nm: f64,
    n: f64,
    k: f64,
}

#[derive(serde::Serialize)]
struct Output {
    model: &'static str,
    temperature_c: f64,
    rows: Vec<Row>,
}

pub fn run(a: &WaterArgs) -> Result<String, CliError> {
    let wl = list(
        "--wavelengths-nm",
        &a.wavelengths_nm,
        Range::open_closed(0.0, f64::MAX),
    )?;
    let t = temperature_c(&a.temperature_c)?;
    let water = Water::new(a.model.model(), t).map_err(|e| CliError::from_library(e, FLAGS))?;
    let rows = wl
        .iter()
        .map(|&w| {
            let m = water
                .index(w)
                .map_err(|e| CliError::from_library(e, FLAGS))?;
            Ok(Row {
                wavelength_nm: w,
                n: m.re,
                k: m.im,
            })
        })
        .collect::<Result<Vec<_>, CliError>>()?;
    let out = Output {
        model: a.model.model().name(),
        temperature_c: t,
        rows,
    };
    if a.json {
        return Ok(serde_json::to_string(&out).map_err(|e| CliError::flag("--json", e))? + "\n");
    }
    let body: Vec<Vec<String>> = out
        .rows
        .iter()
        .map(|r| {
            vec![
                format!("{:.1}", r.wavelength_nm),
                format!("{:.8}", r.n),
                format!("{:.3e}", r.k),
            ]
        })
        .collect();
    Ok(format!(
        "water, model {}, {} °C (k: Hale & Querry 1973)\n{}",
        out.model,
        fmt_num(t),
        table(&["wavelength_nm", "n", "k"], &body)
    ))
}
