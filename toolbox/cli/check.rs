//! `idtool check DIAGRAM.toml --specs SET.toml`: grades a closed loop (a block-diagram file)
//! against a spec set — each binding's value(s), Level, normalised score and role as a table or
//! JSON, and one spec chart SVG per binding with `-o DIR`. Numerics are `idtool_specs`'; this
//! file loads the files, checks them, and writes the outputs (all or nothing).

use crate::common::{input, num, print_json};
use idtool_lti::diagram::file::from_file;
use idtool_specs::set::Options;
use idtool_specs::{Library, SpecSet, charts};
use serde_json::json;
use std::path::{Path, PathBuf};

/// Arguments of `idtool check`.
#[derive(clap::Args)]
#[command(
    after_help = "DIAGRAM.toml is a block-diagram file (models/README.md); SET.toml binds specs of the library\n(specs/*.toml, one per spec, boundaries as tagged vertices) to its signals (specs/README.md).\nThe score n is 1 on the Level 1/2 line and 2 on the Level 2/3 line; n < 1 is Level 1.\nBoundaries tagged V2, P→ or K are unverified: the table marks such specs with '*'.\n\nExample:\n  idtool check specs/diagrams/evtol-hover-inner.toml --specs specs/sets/evtol-inner.toml -o /tmp/check"
)]
pub struct Args {
    /// The closed loop: a block-diagram file (TOML).
    pub diagram: PathBuf,
    /// The spec set (TOML) binding specs to the diagram's signals.
    #[arg(long, value_name = "SET.toml")]
    pub specs: PathBuf,
    /// The spec library folder (default: the `specs` folder beside the set's `sets` folder).
    #[arg(long, value_name = "DIR")]
    pub library: Option<PathBuf>,
    /// Design margin (CONDUIT): Level 1 boundaries moved this many percent into Level 1.
    #[arg(long, value_name = "PCT", default_value_t = 0.0)]
    pub margin: f64,
    /// Write one spec chart SVG per binding into this folder.
    #[arg(short = 'o', long = "out", value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

fn default_library(set: &Path) -> PathBuf {
    let dir = set.parent().unwrap_or(Path::new("."));
    if dir.file_name().is_some_and(|n| n == "sets") { dir.parent().unwrap_or(Path::new(".")).to_path_buf() } else { PathBuf::from("specs") }
}

fn fmt(x: f64) -> String {
    if !x.is_finite() {
        return if x > 0.0 { "∞".into() } else { format!("{x}") };
    }
    let a = x.abs();
    if a != 0.0 && !(1e-3..1e4).contains(&a) { format!("{x:.3e}") } else { format!("{x:.4}") }
}

/// Runs the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !(args.margin.is_finite() && (0.0..100.0).contains(&args.margin)) {
        return Err(input(format!("--margin {}: expected a percentage in [0, 100)", args.margin)));
    }
    let lib_dir = args.library.clone().unwrap_or_else(|| default_library(&args.specs));
    let lib = Library::from_dir(&lib_dir).map_err(|e| input(e.to_string()))?;
    let text = std::fs::read_to_string(&args.specs).map_err(|e| input(format!("{}: {e}", args.specs.display())))?;
    let set = SpecSet::parse(&text, &args.specs.display().to_string()).map_err(|e| input(e.to_string()))?;
    let diagram = from_file(&args.diagram, &crate::plant::vehicle_plant).map_err(|e| input(e.to_string()))?;
    let outcomes = set.grade(&lib, &diagram, Options { margin: args.margin / 100.0 }).map_err(|e| input(e.to_string()))?;
    let specs = set.resolve(&lib, &diagram).map_err(|e| input(e.to_string()))?;
    // Charts first, in memory: nothing is written unless everything succeeded.
    let mut files = Vec::new();
    if let Some(dir) = &args.out {
        for (k, (o, spec)) in outcomes.iter().zip(&specs).enumerate() {
            let graded = spec.clone();
            let graded = idtool_specs::Spec { chart: graded.chart.with_margin(args.margin / 100.0), ..graded };
            let svg = charts::spec_chart_svg(&graded, o).map_err(|e| anyhow::anyhow!("{}: chart: {e}", o.spec))?;
            let label: String = o.label.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
            files.push((dir.join(format!("{k:02}-{}-{label}.svg", o.spec)), svg));
        }
    }
    let rows: Vec<serde_json::Value> = outcomes
        .iter()
        .zip(&specs)
        .map(|(o, spec)| {
            let x = &spec.chart.x;
            let y = spec.chart.y.as_ref();
            json!({
                "spec": o.spec, "label": o.label, "role": o.role.name(), "level": o.level, "score": num(o.score),
                "x_axis": { "name": x.name, "unit": x.unit }, "y_axis": y.map(|a| json!({ "name": a.name, "unit": a.unit })),
                "unverified": o.unverified, "status": spec.status, "source": spec.source,
                "points": o.points.iter().map(|p| json!({
                    "label": p.label, "x": num(p.x), "y": p.y.map(num), "level": p.grade.level, "score": num(p.grade.score), "note": p.note,
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    let result = json!({
        "diagram": args.diagram.display().to_string(), "set": set.name, "froude_n": set.froude_n, "margin_pct": args.margin,
        "charts": files.iter().map(|(p, _)| p.display().to_string()).collect::<Vec<_>>(),
        "specs": rows,
    });
    if let Some(dir) = &args.out {
        // The results file `idtool report` reads: the --json object plus its command and version.
        let mut saved = result.clone();
        saved["command"] = json!("check");
        saved["format_version"] = json!(crate::report::FORMAT_VERSION);
        files.push((dir.join("check.json"), serde_json::to_string_pretty(&saved)?));
    }
    let owned: Vec<(PathBuf, Vec<u8>)> = files.iter().map(|(p, s)| (p.clone(), s.clone().into_bytes())).collect();
    crate::common::write_all_atomic(&owned)?;
    if args.json {
        print_json(&result);
        return Ok(());
    }
    println!("{} against {} ({}; Froude N = {}, design margin {} %)", args.diagram.display(), set.name, set.description, set.froude_n, args.margin);
    println!("{:<12} {:<9} {:<12} {:>26}  {:>5} {:>9}  role", "spec", "axis", "point", "value", "Level", "score");
    for (o, spec) in outcomes.iter().zip(&specs) {
        let star = if o.unverified.is_empty() { "" } else { "*" };
        for (i, p) in o.points.iter().enumerate() {
            let value = match (p.y, spec.chart.y.as_ref()) {
                (Some(y), Some(ya)) => format!("{} {}, {} {}", fmt(p.x), spec.chart.x.unit, fmt(y), ya.unit),
                _ => format!("{} {}", fmt(p.x), spec.chart.x.unit),
            };
            let name = if i == 0 { format!("{}{star}", o.spec) } else { String::new() };
            let worst = if o.points.len() > 1 && i == o.worst { " (worst)" } else { "" };
            println!(
                "{:<12} {:<9} {:<12} {:>26}  {:>5} {:>9.3}  {}{worst}",
                name,
                if i == 0 { o.label.as_str() } else { "" },
                p.label,
                value,
                p.grade.level,
                p.grade.score,
                o.role.name()
            );
        }
    }
    let worst_hard = outcomes.iter().filter(|o| o.role == idtool_specs::Role::Hard).map(|o| o.level).max().unwrap_or(1);
    let worst_soft = outcomes.iter().filter(|o| o.role == idtool_specs::Role::Soft).map(|o| o.level).max().unwrap_or(1);
    println!("worst Level: hard {worst_hard}, soft {worst_soft}; * unverified boundary vertices (V2, P→ or K) — see the spec files");
    for (p, _) in &files {
        println!("wrote {}", p.display());
    }
    Ok(())
}
