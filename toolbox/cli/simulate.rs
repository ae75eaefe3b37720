//! `idtool simulate`: flies a vehicle model from trim with inputs read from a CSV file and writes
//! the log. The input file has a time column `t` (s) and one column per mixer input (`theta0`,
//! `theta1s`, `theta1c`, `theta0d` or `V0` … `V0d`), optionally a `# units: t=s, theta1s=deg`
//! first line (deg is converted to rad); inputs the file lacks stay at trim. Values are
//! perturbations about trim unless `--absolute` is given; between samples they are interpolated
//! linearly.

use crate::common::{input, num, print_json, progress, read_text, write_atomic};
use crate::trim::{load_model, trim_model};
use idtool_vehicles::registry::{FlightPlan, StabilizerSettings};
use std::path::PathBuf;

/// Arguments of `idtool simulate`.
#[derive(clap::Args)]
#[command(after_help = "Example:\n  idtool simulate --model models/nasa-quad-vp.toml --input-file models/inputs/roll-doublet.csv -o roll_doublet.csv")]
pub struct Args {
    /// Vehicle model file.
    #[arg(long)]
    pub model: PathBuf,
    /// Input CSV (`t` and mixer-input columns).
    #[arg(long)]
    pub input_file: PathBuf,
    /// Output log (CSV).
    #[arg(short = 'o', long)]
    pub output: PathBuf,
    /// Length of the run (s); default: the last time in the input file.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Input values are absolute (not perturbations about trim).
    #[arg(long)]
    pub absolute: bool,
    /// Wrap the low-gain stabiliser around the bare airframe (see `idtool sweep --help`).
    #[arg(long)]
    pub stabilize: bool,
    /// Print a JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
}

/// A numeric CSV: `(names, units, columns)`; the first column must be `t`.
fn read_inputs(path: &std::path::Path) -> anyhow::Result<(Vec<String>, Vec<String>, Vec<Vec<f64>>)> {
    let text = read_text(path)?;
    let bad = |line: usize, msg: String| input(format!("{}:{line}: {msg}", path.display()));
    let mut units_line: Option<String> = None;
    let mut header: Option<Vec<String>> = None;
    let mut cols: Vec<Vec<f64>> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        if let Some(rest) = line.strip_prefix('#') {
            if let Some(u) = rest.trim().strip_prefix("units:") {
                units_line = Some(u.to_string());
            }
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(|f| f.trim().trim_matches('"')).collect();
        match &header {
            None => {
                if fields.first() != Some(&"t") {
                    return Err(bad(i + 1, format!("the first column must be 't' (s), found '{}'", fields[0])));
                }
                cols = vec![Vec::new(); fields.len()];
                header = Some(fields.iter().map(|s| s.to_string()).collect());
            }
            Some(h) => {
                if fields.len() != h.len() {
                    return Err(bad(i + 1, format!("{} fields, the header has {}", fields.len(), h.len())));
                }
                for (j, f) in fields.iter().enumerate() {
                    let v: f64 = f.parse().map_err(|_| bad(i + 1, format!("column '{}': '{f}' is not a number", h[j])))?;
                    if !v.is_finite() {
                        return Err(bad(i + 1, format!("column '{}': value is not finite", h[j])));
                    }
                    cols[j].push(v);
                }
            }
        }
    }
    let names = header.ok_or_else(|| input(format!("{}: no header row", path.display())))?;
    let mut units = vec![String::new(); names.len()];
    if let Some(u) = units_line {
        for item in u.split(',') {
            if let Some((n, unit)) = item.split_once('=') {
                if let Some(j) = names.iter().position(|x| x == n.trim()) {
                    units[j] = unit.trim().to_string();
                }
            }
        }
    }
    if cols[0].len() < 2 {
        return Err(input(format!("{}: needs at least two rows of data", path.display())));
    }
    if cols[0].windows(2).any(|w| w[1] <= w[0]) {
        return Err(input(format!("{}: column 't' must be strictly increasing", path.display())));
    }
    Ok((names, units, cols))
}

/// Runs `idtool simulate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let model = load_model(&args.model)?;
    let aircraft = model.aircraft();
    let (names, units, cols) = read_inputs(&args.input_file)?;
    let point = trim_model(&model, &args.model, 0.0)?;
    let known = aircraft.excitation_inputs();
    // Trim inputs of the flown vehicle, in the order of `known`, to turn absolute values into
    // perturbations.
    let trim_u: Vec<f64> = known.iter().map(|(n, u)| {
        let v = point.value(n).unwrap_or(0.0);
        if u == "rad" { v.to_radians() } else { v }
    }).collect();
    let t0 = cols[0][0];
    let time: Vec<f64> = cols[0].iter().map(|t| t - t0).collect();
    let mut excitation = Vec::new();
    for j in 1..names.len() {
        let (k, (_, si)) = known.iter().enumerate().find(|(_, (n, _))| *n == names[j]).ok_or_else(|| {
            input(format!("{}: column '{}' is not an input of {} ({})", args.input_file.display(), names[j], aircraft.name(), known.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>().join(", ")))
        })?;
        let scale = match (units[j].as_str(), si.as_str()) {
            ("deg", "rad") => std::f64::consts::PI / 180.0,
            ("", _) => 1.0,
            (a, b) if a == b => 1.0,
            (a, b) => return Err(input(format!("{}: column '{}' is in '{a}', expected {b} (or deg for angles)", args.input_file.display(), names[j]))),
        };
        let offset = if args.absolute { trim_u[k] } else { 0.0 };
        excitation.push((names[j].clone(), cols[j].iter().map(|v| v * scale - offset).collect()));
    }
    let duration = args.duration.unwrap_or(*time.last().unwrap());
    if !(duration > 0.0 && duration.is_finite()) {
        return Err(input(format!("--duration {duration}: expected a positive time in s")));
    }
    let plan = FlightPlan { time, excitation, duration, stabilize: args.stabilize.then(StabilizerSettings::default), step: None, log_rate_hz: None };
    let bar = progress(1000, "simulate");
    let mut report = |f: f64| bar.set_position((f * 1000.0) as u64);
    let flight = aircraft.fly(&point, &plan, Some(&mut report)).map_err(|e| input(format!("{}: {e}", args.model.display())))?;
    bar.finish_and_clear();
    write_atomic(&args.output, idtool_sim::to_csv(&flight.log).as_bytes())?;
    let t_end = flight.log.time.last().copied().unwrap_or(0.0);
    if !flight.stop.is_finished() {
        return Err(anyhow::anyhow!("the simulation stopped early: {} (log up to t = {t_end:.3} s written to {})", flight.stop, args.output.display()));
    }
    if args.json {
        print_json(&serde_json::json!({
            "output": args.output.display().to_string(), "duration_s": num(duration), "samples": flight.log.len(),
            "wall_time_s": num(flight.wall_time), "stop": flight.stop.to_string(),
        }));
    } else {
        println!("{}: {:.1} s flown in {:.2} s, {} samples → {}", aircraft.name(), duration, flight.wall_time, flight.log.len(), args.output.display());
    }
    Ok(())
}
