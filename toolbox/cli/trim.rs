//! `idtool trim`: trims a vehicle model (hover, or level flight at `--speed`) and reports the
//! controls, rotor speeds, thrust, torque, current, voltage, power and figure of merit per rotor.

use crate::common::{input, num, print_json, read_text};
use idtool_vehicles::registry::{Model, TrimPoint, TrimRequest};
use std::path::{Path, PathBuf};

/// Arguments of `idtool trim`.
#[derive(clap::Args)]
#[command(after_help = "Example:\n  idtool trim --model models/nasa-quad-vp.toml")]
pub struct Args {
    /// Vehicle model file (TOML with a `kind` key).
    #[arg(long)]
    pub model: PathBuf,
    /// Level forward speed, north (m/s); 0 trims hover.
    #[arg(long, default_value_t = 0.0)]
    pub speed: f64,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Loads a model file: parse and range errors are bad input naming the file.
pub fn load_model(path: &Path) -> anyhow::Result<Model> {
    let text = read_text(path)?;
    Model::from_toml_str(&text).map_err(|e| input(format!("{}: {e}", path.display())))
}

/// Trims `model`, turning an unconverged or infeasible trim into a bad-input error.
pub fn trim_model(model: &Model, path: &Path, speed: f64) -> anyhow::Result<TrimPoint> {
    if !speed.is_finite() {
        return Err(input(format!("--speed {speed}: expected a finite speed in m/s")));
    }
    let point = model.aircraft().trim(&TrimRequest { speed }).map_err(|e| input(format!("{}: trim: {e}", path.display())))?;
    if !point.status.is_converged() {
        return Err(input(format!(
            "{}: no trim at {speed} m/s: solver ended {:?} after {} iterations with largest residual {:.3e} (the vehicle cannot balance its weight and drag there)",
            path.display(),
            point.status,
            point.iterations,
            point.max_residual
        )));
    }
    Ok(point)
}

/// The trim as JSON: status and every named value `{ name: { value, unit } }`.
pub fn trim_json(name: &str, point: &TrimPoint) -> serde_json::Value {
    let mut values = serde_json::Map::new();
    for v in &point.values {
        values.insert(v.name.clone(), serde_json::json!({ "value": num(v.value), "unit": v.unit, "description": v.description }));
    }
    serde_json::json!({
        "model": name,
        "status": format!("{:?}", point.status),
        "iterations": point.iterations,
        "max_residual": num(point.max_residual),
        "values": values,
    })
}

/// Runs `idtool trim`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let model = load_model(&args.model)?;
    let point = trim_model(&model, &args.model, args.speed)?;
    let name = model.aircraft().name().to_string();
    if args.json {
        print_json(&trim_json(&name, &point));
        return Ok(());
    }
    println!("{name}: trim at {} m/s, {:?} in {} iterations (largest residual {:.2e})", args.speed, point.status, point.iterations, point.max_residual);
    for v in &point.values {
        println!("  {:<16} {:>14.6} {:<8} {}", v.name, v.value, v.unit, v.description);
    }
    Ok(())
}
