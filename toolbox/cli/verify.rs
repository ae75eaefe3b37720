//! `idtool verify`: time-domain verification (CIFER's VERIFY) of a model that `idtool identify`
//! wrote (its `identify.json`, state-space model or LOES) against logged manoeuvres it was not
//! fitted to — doublets, steps. Numerics in `idtool_ident::verify`; this module loads the files,
//! prints the metrics and draws measured against predicted.

use crate::common::{input, input_ctx, lib_ctx, print_json, read_text, write_atomic};
use crate::identify::load_log;
use idtool_ident::case::IdentifiedModels;
use idtool_ident::verify::{Verification, VerifyModel, VerifySettings, verify};
use idtool_plot::{Line, Panel, time_history_svg};
use std::path::{Path, PathBuf};

/// Arguments of `idtool verify`.
#[derive(clap::Args)]
#[command(
    after_help = "Example:\n  idtool identify models/cases/x8yaw.toml -o /tmp/x8\n  idtool verify --model /tmp/x8/identify.json --columns t,yaw_out,gz ../shared/data/external/x8yaw.csv"
)]
pub struct Args {
    /// The identification result (identify.json from `idtool identify -o DIR`).
    #[arg(long)]
    pub model: PathBuf,
    /// Logs of the verification manoeuvres (each verified on its own).
    #[arg(required = true)]
    pub logs: Vec<PathBuf>,
    /// Column names of headerless CSV logs (time first), comma separated.
    #[arg(long, value_delimiter = ',')]
    pub columns: Option<Vec<String>>,
    /// Weight per output converting its unit to deg, deg/s, ft/s (NAME=FACTOR, repeatable);
    /// default from the channel unit (rad → 57.3, m → 3.28, else 1).
    #[arg(long = "weight", value_name = "NAME=FACTOR")]
    pub weights: Vec<String>,
    /// Do not fit output biases.
    #[arg(long)]
    pub no_bias: bool,
    /// Do not fit input reference shifts.
    #[arg(long)]
    pub no_shift: bool,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Write verify.json and one SVG per log (measured vs predicted) into this folder.
    #[arg(short = 'o', long = "out")]
    pub out: Option<PathBuf>,
}

/// Reads the models of an identify JSON file.
pub fn load_models(path: &Path) -> anyhow::Result<Vec<VerifyModel>> {
    let text = read_text(path)?;
    let models: IdentifiedModels = serde_json::from_str(&text).map_err(input_ctx(path.display()))?;
    check_models(&models).map_err(|m| input(format!("{}: {m}", path.display())))?;
    models.verify_models().map_err(lib_ctx(path.display()))
}

/// The checks a hand-edited identify JSON needs before its matrices are multiplied: each matrix
/// of the size its names say, every number finite, delays ≥ 0 (a negative delay is the model's
/// fault, not the log's), transfer functions with coefficients.
fn check_models(models: &IdentifiedModels) -> Result<(), String> {
    let finite = |field: &str, v: &[f64]| match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(format!("{field}[{i}] = {}: expected a finite number", v[i])),
        None => Ok(()),
    };
    let delays = |field: &str, v: &[f64]| match v.iter().position(|d| !(d.is_finite() && *d >= 0.0)) {
        Some(i) => Err(format!("{field}[{i}] = {} s: expected a delay ≥ 0 s", v[i])),
        None => Ok(()),
    };
    if let Some(ss) = &models.model {
        let m = &ss.model;
        let (n, ni, no) = (m.states.len(), m.inputs.len(), m.outputs.len());
        if n == 0 || ni == 0 || no == 0 {
            return Err("model: states, inputs and outputs must each name at least one signal".into());
        }
        for (name, mat, rows, cols) in [("M", &m.m, n, n), ("F", &m.f, n, n), ("G", &m.g, n, ni), ("H0", &m.h0, no, n), ("H1", &m.h1, no, n)] {
            let found: Vec<usize> = mat.values.iter().map(Vec::len).collect();
            if mat.values.len() != rows || found.iter().any(|&c| c != cols) || mat.rows.len() != rows || mat.cols.len() != cols {
                return Err(format!(
                    "model.{name}: expected {rows} × {cols} (from {} states, {} inputs, {} outputs), found {} rows of {found:?} values with {} row and {} column names",
                    n,
                    ni,
                    no,
                    mat.values.len(),
                    mat.rows.len(),
                    mat.cols.len()
                ));
            }
            for (r, row) in mat.values.iter().enumerate() {
                finite(&format!("model.{name}.values[{r}]"), row)?;
            }
        }
        if m.delays_s.len() != ni {
            return Err(format!("model.delays_s: expected {ni} delays (one per input), found {}", m.delays_s.len()));
        }
        delays("model.delays_s", &m.delays_s)?;
    }
    for (k, l) in models.loes.iter().enumerate() {
        if l.den.iter().all(|c| *c == 0.0) {
            return Err(format!("loes[{k}].den = {:?}: expected at least one non-zero coefficient", l.den));
        }
        finite(&format!("loes[{k}].den"), &l.den)?;
        for (j, p) in l.responses.iter().enumerate() {
            if p.num.is_empty() {
                return Err(format!("loes[{k}].responses[{j}].num: empty, expected the numerator coefficients"));
            }
            finite(&format!("loes[{k}].responses[{j}].num"), &p.num)?;
            delays(&format!("loes[{k}].responses[{j}].delay_s"), &[p.delay_s])?;
        }
    }
    Ok(())
}

/// Verifies `models` on one log file.
pub fn verify_log(models: &[VerifyModel], log: &Path, columns: Option<&[String]>, settings: &VerifySettings) -> anyhow::Result<Verification> {
    let mut channels: Vec<&str> = Vec::new();
    for m in models {
        for c in m.ss.inputs.iter().chain(&m.ss.outputs) {
            if !channels.contains(&c.as_str()) {
                channels.push(c);
            }
        }
    }
    let series = load_log(log, columns, &channels)?;
    verify(models, &series, settings).map_err(lib_ctx(log.display()))
}

/// The measured-against-predicted figure of a verification: every output the models predict
/// (with its J_RMS and TIC), then every input that drove them; the title carries the overall
/// J_RMS and TIC, and a guideline warning when one is exceeded.
pub fn figure(title: &str, v: &Verification) -> anyhow::Result<String> {
    let mut panels: Vec<Panel> = v
        .outputs
        .iter()
        .enumerate()
        .map(|(i, o)| Panel {
            ylabel: o.output.clone(),
            lines: vec![
                Line { label: "measured".into(), y: v.measured[i].clone(), dashed: false },
                Line { label: format!("predicted (J_RMS {:.3}, TIC {:.3})", o.j_rms, o.tic), y: v.predicted[i].clone(), dashed: true },
            ],
        })
        .collect();
    for (name, u) in v.inputs.iter().zip(&v.applied) {
        panels.push(Panel { ylabel: format!("{name} (input)"), lines: vec![Line { label: "applied".into(), y: u.clone(), dashed: false }] });
    }
    let verdict = if v.warnings.is_empty() { "within guidelines" } else { "beyond guidelines" };
    let title = format!("{title}: J_RMS {:.3}, TIC {:.3} ({verdict})", v.j_rms, v.tic);
    Ok(time_history_svg(&title, &v.time, &panels)?)
}

/// Runs `idtool verify`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let models = load_models(&args.model)?;
    let mut weights = Vec::new();
    for w in &args.weights {
        let (n, f) = w.split_once('=').ok_or_else(|| input(format!("--weight {w}: expected NAME=FACTOR")))?;
        let f: f64 = f.parse().map_err(|_| input(format!("--weight {w}: '{f}' is not a number")))?;
        if !(f.is_finite() && f >= 0.0) {
            return Err(input(format!("--weight {w}: the factor must be a finite number ≥ 0")));
        }
        let outputs: Vec<&str> = models.iter().flat_map(|m| m.ss.outputs.iter().map(String::as_str)).collect();
        if !outputs.contains(&n) {
            return Err(input(format!("--weight {w}: '{n}' is not an output of {} (outputs: {})", args.model.display(), outputs.join(", "))));
        }
        weights.push((n.to_string(), f));
    }
    let settings = VerifySettings { fit_biases: !args.no_bias, fit_shifts: !args.no_shift, weights };
    let mut results = Vec::new();
    for log in &args.logs {
        let v = verify_log(&models, log, args.columns.as_deref(), &settings)?;
        results.push((log.clone(), v));
    }
    if let Some(dir) = &args.out {
        for (i, (log, v)) in results.iter().enumerate() {
            // The file name, not the path: the title must fit the figure.
            let name = log.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| log.display().to_string());
            let svg = figure(&format!("VERIFY {name}"), v)?;
            write_atomic(&dir.join(format!("verify_{i}.svg")), svg.as_bytes())?;
        }
        let json = serde_json::json!({ "logs": results.iter().map(|(l, v)| serde_json::json!({ "log": l.display().to_string(), "verification": v })).collect::<Vec<_>>() });
        write_atomic(&dir.join("verify.json"), serde_json::to_string_pretty(&json)?.as_bytes())?;
    }
    if args.json {
        let logs: Vec<serde_json::Value> = results
            .iter()
            .map(|(l, v)| {
                serde_json::json!({
                    "log": l.display().to_string(),
                    "j_rms": v.j_rms,
                    "tic": v.tic,
                    "outputs": v.outputs,
                    "shifts": v.shifts,
                    "warnings": v.warnings,
                })
            })
            .collect();
        print_json(&serde_json::json!({ "logs": logs }));
    } else {
        for (l, v) in &results {
            println!("{}: J_RMS = {:.4}, TIC = {:.4}", l.display(), v.j_rms, v.tic);
            for o in &v.outputs {
                println!("  {:<16} J_RMS {:>8.4}  TIC {:>7.4}  bias {:>10.4}  (weight {:.4})", o.output, o.j_rms, o.tic, o.bias, o.weight);
            }
            for s in &v.shifts {
                println!("  shift {:<10} {:>10.5}", s.input, s.shift);
            }
            for w in &v.warnings {
                println!("warning: {w}");
            }
        }
    }
    Ok(())
}
