//! `idtool analyze SYSTEM.toml`: poles, margins, crossovers, disturbance rejection, ADS-33
//! bandwidth and phase delay of one SISO transfer function or state-space channel, as a table or
//! one JSON object, with optional Bode and Nichols SVGs. The file's schema and the closed-loop
//! stability test are `idtool_lti::system_file`, the numerics `idtool_lti`'s `margins` and `hq`;
//! this file reads the file and presents the results.
//!
//! The system is read twice over: as a broken loop L for the margins and for DRB/DRP
//! (S = 1/(1 + L)), and as a response T for bandwidth, phase delay and the −3 dB bandwidth.

use crate::common::{lib_ctx, num, opt, print_json, read_toml, write_atomic};
use idtool_lti::hq::{self, ResponseType};
use idtool_lti::margins::{self, NicholsZone};
use idtool_lti::response::ModelResponse;
use idtool_lti::system_file::{self, System, SystemFile};
use idtool_lti::{Complex64, FrequencyResponse};
use serde_json::{Value, json};
use std::path::PathBuf;

/// Arguments of `idtool analyze`.
#[derive(clap::Args)]
#[command(
    after_help = "SYSTEM.toml holds either a transfer function\n  num = [..], den = [..] (descending powers of s), optional delay_s = .. (s)\nor a state-space model\n  a, b, c, d = [[..], ..] (rows; d optional, zeros), optional states/inputs/outputs names,\n  input/output to pick one channel of a MIMO model, optional delay_s (input delay, s);\nand optionally [frequency] min_rad_s, max_rad_s, points_per_decade.\n\nExample:\n  idtool analyze models/systems/python_control_sys4.toml --bode /tmp/sys4.svg"
)]
pub struct Args {
    /// The system file (TOML).
    pub system: PathBuf,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write a Bode plot of the system (SVG) with its margins marked.
    #[arg(long, value_name = "FILE.svg")]
    pub bode: Option<PathBuf>,
    /// Write a Nichols chart of the system (SVG) with the ±6 dB / ±45° zone and margins marked.
    #[arg(long, value_name = "FILE.svg")]
    pub nichols: Option<PathBuf>,
}

fn pair(z: &Complex64) -> Value {
    json!([num(z.re), num(z.im)])
}

/// Runs `idtool analyze`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let path = args.system.as_path();
    let file: SystemFile = read_toml(path)?;
    let system = file.system().map_err(lib_ctx(path.display()))?;
    let grid = file.grid_settings().map_err(lib_ctx(path.display()))?;
    let (model, kind, delay_s) = match &system {
        System::Tf(tf) => (ModelResponse::from_tf(tf, Some(grid)).map_err(lib_ctx(path.display()))?, "tf", tf.delay_s()),
        System::Ss { ss, delay_s } => (ModelResponse::from_ss(ss, *delay_s, Some(grid)).map_err(lib_ctx(path.display()))?, "ss", *delay_s),
    };
    let poles = model.poles().unwrap_or(&[]).to_vec();
    let stable = poles.iter().all(|p| p.re < 0.0);
    let m = margins::stability_margins(&model);
    let nichols = margins::nichols_margin(&model, &NicholsZone::default());
    let dr = hq::disturbance_rejection(&model);
    let bw = hq::bandwidth(&model);
    let bw3 = hq::bandwidth_db(&model, 3.0);
    let zeta_min = hq::minimum_damping(&model);
    // `closed_loop_stable`: from the rational closed loop's poles, or for a loop with a delay from
    // the Nyquist count (`closed_loop_stability.method` says which); null only when undecided.
    let cl_stability = system_file::closed_loop_stable(&system).ok();
    let cl_stable = cl_stability.map(|s| s.stable);
    let omega = model.grid();
    let (lo, hi) = (omega[0], omega[omega.len() - 1]);

    let mut infinite = Vec::new();
    if m.phase_crossovers.is_empty() {
        infinite.extend(["gain_margin", "gain_margin_db"]);
    }
    if m.gain_crossovers.is_empty() {
        infinite.extend(["phase_margin_deg", "delay_margin_s"]);
    }
    let title = file.description.clone().unwrap_or_else(|| path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default());

    let marks = idtool_plot::Marks {
        gain_crossover_rad_s: m.gain_crossover_rad_s,
        phase_crossover_rad_s: m.phase_crossover_rad_s,
        gain_margin_db: m.gain_margin_db,
        phase_margin_deg: m.phase_margin_deg,
        vlines: vec![(m.stability_margin_rad_s, "ω_sm".into())],
        magnitude_label: None,
    };
    if args.bode.is_some() || args.nichols.is_some() {
        let trace = idtool_plot::BodeTrace {
            label: title.clone(),
            omega: omega.to_vec(),
            response: omega.iter().map(|w| model.response_at(*w)).collect(),
            coherence: None,
            kind: idtool_plot::TraceKind::Model,
        };
        if let Some(p) = &args.bode {
            let svg = idtool_plot::bode_svg(&title, std::slice::from_ref(&trace), &marks)?;
            write_atomic(p, svg.as_bytes())?;
        }
        if let Some(p) = &args.nichols {
            let svg = idtool_plot::nichols_svg(&title, std::slice::from_ref(&trace), &marks)?;
            write_atomic(p, svg.as_bytes())?;
        }
    }

    if args.json {
        let damping: Vec<Value> =
            idtool_lti::tf::damp(&poles).iter().map(|d| json!({"pole": pair(&d.pole), "omega_n_rad_s": num(d.omega_n), "zeta": num(d.zeta)})).collect();
        print_json(&json!({
            "system": kind,
            "description": file.description,
            "delay_s": num(delay_s),
            "frequency_range_rad_s": [num(lo), num(hi)],
            "poles": poles.iter().map(pair).collect::<Vec<_>>(),
            "zeros": model.zeros().iter().map(pair).collect::<Vec<_>>(),
            "damping": damping,
            "stable": stable,
            "closed_loop_stable": cl_stable,
            "closed_loop_stability": cl_stability.map(|s| json!({
                "stable": s.stable,
                "unstable_poles": if s.unstable_poles == usize::MAX { Value::Null } else { json!(s.unstable_poles) },
                "method": s.method.name(),
            })),
            "gain_margin": opt(m.gain_margin),
            "gain_margin_db": opt(m.gain_margin_db),
            "phase_crossover_rad_s": opt(m.phase_crossover_rad_s),
            "phase_margin_deg": opt(m.phase_margin_deg),
            "gain_crossover_rad_s": opt(m.gain_crossover_rad_s),
            "delay_margin_s": opt(m.delay_margin_s),
            "delay_margin_rad_s": opt(m.delay_margin_rad_s),
            "stability_margin": num(m.stability_margin),
            "stability_margin_rad_s": num(m.stability_margin_rad_s),
            "all_gain_crossovers_rad_s": m.gain_crossovers.iter().map(|g| num(g.omega_rad_s)).collect::<Vec<_>>(),
            "all_phase_margins_deg": m.gain_crossovers.iter().map(|g| num(g.phase_margin_deg)).collect::<Vec<_>>(),
            "all_phase_crossovers_rad_s": m.phase_crossovers.iter().map(|p| num(p.omega_rad_s)).collect::<Vec<_>>(),
            "all_gain_margins": m.phase_crossovers.iter().map(|p| num(p.gain_margin)).collect::<Vec<_>>(),
            "nichols_distance": num(nichols.distance),
            "nichols_distance_rad_s": num(nichols.omega_rad_s),
            "drb_rad_s": opt(dr.drb_rad_s),
            "drp_db": num(dr.drp_db),
            "drp_rad_s": num(dr.drp_rad_s),
            "w180_rad_s": opt(bw.w180_rad_s),
            "gain_w180_db": opt(bw.gain_w180_db),
            "bandwidth_gain_rad_s": opt(bw.bandwidth_gain_rad_s),
            "bandwidth_phase_rad_s": opt(bw.bandwidth_phase_rad_s),
            "bandwidth_rate_rad_s": opt(bw.ads33(ResponseType::Rate)),
            "bandwidth_attitude_rad_s": opt(bw.ads33(ResponseType::Attitude)),
            "phase_delay_s": opt(bw.phase_delay_s),
            "phase_delay_fit_s": opt(bw.phase_delay_fit_s),
            "bandwidth_3db_rad_s": opt(bw3),
            "min_damping_ratio": opt(zeta_min),
            "infinite": infinite,
        }));
        return Ok(());
    }

    let f = |x: Option<f64>, unit: &str| match x {
        Some(v) => format!("{v:.6} {unit}").trim_end().to_string(),
        None => "—".to_string(),
    };
    let inf_or = |x: Option<f64>, unit: &str, is_inf: bool| if is_inf { "∞".to_string() } else { f(x, unit) };
    let list = |v: Vec<f64>| if v.is_empty() { "none".to_string() } else { v.iter().map(|w| format!("{w:.6}")).collect::<Vec<_>>().join(", ") };
    println!("{title} ({kind}{}), ω in [{lo:.4e}, {hi:.4e}] rad/s", if delay_s > 0.0 { format!(", delay {delay_s} s") } else { String::new() });
    println!();
    let stability = if stable {
        "stable"
    } else if poles.iter().any(|p| p.re > 0.0) {
        "unstable"
    } else {
        "marginally stable: poles on the imaginary axis"
    };
    println!("poles ({}, {stability}):", poles.len());
    for d in idtool_lti::tf::damp(&poles) {
        println!("  {:>14.6} {:>+14.6}j   ωn {:>12.6} rad/s   ζ {:>9.6}", d.pole.re, d.pole.im, d.omega_n, d.zeta);
    }
    if let Some(cl) = cl_stability {
        let how = match cl.method {
            system_file::StabilityMethod::Poles => "",
            system_file::StabilityMethod::Nyquist => " (Nyquist count, delay exact)",
        };
        println!("closed loop 1/(1+L): {}{how}", if cl.stable { "stable" } else { "unstable" });
    }
    println!();
    println!("broken loop L");
    println!(
        "  gain margin            {} ({}) at {}",
        inf_or(m.gain_margin, "", m.phase_crossovers.is_empty()),
        inf_or(m.gain_margin_db, "dB", m.phase_crossovers.is_empty()),
        f(m.phase_crossover_rad_s, "rad/s")
    );
    println!("  phase margin           {} at {}", inf_or(m.phase_margin_deg, "deg", m.gain_crossovers.is_empty()), f(m.gain_crossover_rad_s, "rad/s"));
    println!("  delay margin           {}", inf_or(m.delay_margin_s, "s", m.gain_crossovers.is_empty()));
    println!("  stability margin       {:.6} at {:.6} rad/s (min |1+L|)", m.stability_margin, m.stability_margin_rad_s);
    println!("  Nichols distance       {:.6} at {:.6} rad/s (0 on the ±6 dB/±45° diamond, < 0 inside)", nichols.distance, nichols.omega_rad_s);
    println!("  gain crossovers        {} rad/s", list(m.gain_crossovers.iter().map(|g| g.omega_rad_s).collect()));
    println!("  phase margins          {} deg", list(m.gain_crossovers.iter().map(|g| g.phase_margin_deg).collect()));
    println!("  phase crossovers       {} rad/s", list(m.phase_crossovers.iter().map(|p| p.omega_rad_s).collect()));
    println!("  gain margins           {}", list(m.phase_crossovers.iter().map(|p| p.gain_margin).collect()));
    println!("  DRB (|S| = −3 dB)      {}", f(dr.drb_rad_s, "rad/s"));
    println!("  DRP (max |S|)          {:.6} dB at {:.6} rad/s", dr.drp_db, dr.drp_rad_s);
    println!();
    println!("response T (ADS-33)");
    println!("  ω180                   {}", f(bw.w180_rad_s, "rad/s"));
    println!("  ω_BW,gain              {}", f(bw.bandwidth_gain_rad_s, "rad/s"));
    println!("  ω_BW,phase             {}", f(bw.bandwidth_phase_rad_s, "rad/s"));
    println!("  ω_BW rate / attitude   {} / {}", f(bw.ads33(ResponseType::Rate), "rad/s"), f(bw.ads33(ResponseType::Attitude), "rad/s"));
    println!("  phase delay τp         {} (least-squares fit {})", f(bw.phase_delay_s, "s"), f(bw.phase_delay_fit_s, "s"));
    println!("  −3 dB bandwidth        {}", f(bw3, "rad/s"));
    println!("  minimum damping ratio  {}", f(zeta_min, ""));
    Ok(())
}
