//! `idtool analyze`: margins, bandwidth and poles of the systems in `models/systems/` and of small
//! files written per test, checked against python-control 0.10.2 values and closed forms; bad input
//! gives one line naming the field and exit code 2.

use crate::util::{idtool, repo};
use serde_json::Value;
use std::path::Path;

/// Runs `idtool analyze FILE --json` and parses the object.
fn analyze_json(file: &Path) -> Value {
    let out = idtool().arg("analyze").arg(file).arg("--json").output().unwrap();
    assert!(out.status.success(), "{}: {}", file.display(), String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("one JSON object on stdout")
}

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn f(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} is not a number: {}", v[key]))
}

fn close(got: f64, want: f64, rtol: f64) -> bool {
    (got - want).abs() <= rtol * want.abs()
}

/// Runs analyze on a bad file: exit code 2 and one stderr line that contains `needle`.
fn rejects(dir: &Path, name: &str, text: &str, needle: &str) {
    let p = write(dir, name, text);
    let out = idtool().arg("analyze").arg(&p).arg("--json").output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{name}: expected exit 2, stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{name}: expected one line, got: {err}");
    assert!(err.contains(needle), "{name}: expected '{needle}' in: {err}");
    assert!(out.stdout.is_empty(), "{name}: nothing on stdout");
}

#[test]
fn python_control_reference_loop() {
    // python-control 0.10.2 ct.stability_margins(sys4, returnall=True); see
    // toolbox/lti/tests/reference.rs for the full table.
    let v = analyze_json(&repo().join("models/systems/python_control_sys4.toml"));
    for key in [
        "poles",
        "stable",
        "gain_margin",
        "gain_margin_db",
        "phase_crossover_rad_s",
        "phase_margin_deg",
        "gain_crossover_rad_s",
        "delay_margin_s",
        "stability_margin",
        "stability_margin_rad_s",
        "drb_rad_s",
        "drp_db",
        "w180_rad_s",
        "bandwidth_gain_rad_s",
        "bandwidth_phase_rad_s",
        "phase_delay_s",
        "bandwidth_3db_rad_s",
        "all_gain_crossovers_rad_s",
        "all_phase_crossovers_rad_s",
        "infinite",
    ] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    assert!(close(f(&v, "gain_margin"), 2.271585870321, 1e-8));
    assert!(close(f(&v, "gain_margin_db"), 20.0 * 2.271585870321f64.log10(), 1e-8));
    assert!(close(f(&v, "phase_crossover_rad_s"), 10.00527636655, 1e-8));
    assert!(close(f(&v, "phase_margin_deg"), 97.59397913714, 1e-8));
    assert!(close(f(&v, "gain_crossover_rad_s"), 0.085045154992, 1e-8));
    assert!(close(f(&v, "stability_margin"), 0.559084939016, 1e-8));
    assert!(close(f(&v, "stability_margin_rad_s"), 9.991844224866, 1e-6));
    // The delay margin is set by the third crossover (134.73° at 1.0919 rad/s: 2.154 s), not by
    // the worst phase margin's (97.59° at 0.085 rad/s: 20.0 s).
    assert!(close(f(&v, "delay_margin_s"), 134.732573653741f64.to_radians() / 1.091918891517, 1e-8));
    assert!(close(f(&v, "drp_db"), -20.0 * 0.559084939016f64.log10(), 1e-8));
    assert!(close(f(&v, "drb_rad_s"), 0.09581943147281914, 1e-8));
    let gcs: Vec<f64> = v["all_gain_crossovers_rad_s"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert_eq!(gcs.len(), 3);
    for (g, w) in gcs.iter().zip([0.085045154992, 0.937253347097, 1.091918891517]) {
        assert!(close(*g, w, 1e-8), "{g} vs {w}");
    }
    assert_eq!(v["all_phase_crossovers_rad_s"].as_array().unwrap().len(), 1);
    assert_eq!(v["stable"], Value::Bool(true));
    assert_eq!(v["poles"].as_array().unwrap().len(), 5);
    assert_eq!(v["infinite"], serde_json::json!([]));
}

#[test]
fn infinite_margins_are_null_and_listed() {
    // 1/(s³+2s²+3s+4): gm 2 at √3, no gain crossover (python-control: pm inf).
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "cubic.toml", "num = [1.0]\nden = [1.0, 2.0, 3.0, 4.0]\n");
    let v = analyze_json(&p);
    assert!(close(f(&v, "gain_margin"), 2.0, 1e-10));
    assert!(close(f(&v, "phase_crossover_rad_s"), 3f64.sqrt(), 1e-10));
    assert!(v["phase_margin_deg"].is_null() && v["gain_crossover_rad_s"].is_null() && v["delay_margin_s"].is_null());
    assert_eq!(v["infinite"], serde_json::json!(["phase_margin_deg", "delay_margin_s"]));
    assert!(close(f(&v, "stability_margin"), 0.416976176199, 1e-8));
    // A first-order lag has neither crossover: both margins infinite, and no ω180.
    let p = write(dir.path(), "lag.toml", "num = [0.5]\nden = [2.0, 1.0]\n");
    let v = analyze_json(&p);
    assert_eq!(v["infinite"], serde_json::json!(["gain_margin", "gain_margin_db", "phase_margin_deg", "delay_margin_s"]));
    assert!(v["w180_rad_s"].is_null() && v["phase_delay_s"].is_null());
    // −3 dB bandwidth of 0.5/(2s+1): 1/(1 + 4ω²) = 10^(−0.3), so ω = √(10^0.3 − 1)/2.
    assert!(close(f(&v, "bandwidth_3db_rad_s"), (10f64.powf(0.3) - 1.0).sqrt() / 2.0, 1e-9));
}

#[test]
fn state_space_and_transfer_function_agree() {
    // K/(s(s+1)) written both ways: ω_gc² = (√(1+4K²) − 1)/2, PM = 90° − atan ω_gc.
    let dir = tempfile::tempdir().unwrap();
    let tf = write(dir.path(), "tf.toml", "num = [3.0]\nden = [1.0, 1.0, 0.0]\n[frequency]\nmin_rad_s = 0.01\nmax_rad_s = 100.0\n");
    let ss = write(
        dir.path(),
        "ss.toml",
        "a = [[0.0, 1.0], [0.0, -1.0]]\nb = [[0.0], [3.0]]\nc = [[1.0, 0.0], [0.0, 1.0]]\nstates = [\"theta\", \"q\"]\ninputs = [\"u\"]\noutputs = [\"theta\", \"q\"]\noutput = \"theta\"\n[frequency]\nmin_rad_s = 0.01\nmax_rad_s = 100.0\n",
    );
    let (a, b) = (analyze_json(&tf), analyze_json(&ss));
    let wc = (((1.0f64 + 36.0).sqrt() - 1.0) / 2.0).sqrt();
    for v in [&a, &b] {
        assert!(close(f(v, "gain_crossover_rad_s"), wc, 1e-9));
        assert!(close(f(v, "phase_margin_deg"), 90.0 - wc.atan().to_degrees(), 1e-9));
        assert_eq!(v["stable"], Value::Bool(false), "an integrator is not asymptotically stable");
        assert_eq!(v["closed_loop_stable"], Value::Bool(true));
    }
    for key in ["stability_margin", "drb_rad_s", "drp_db", "bandwidth_phase_rad_s"] {
        assert!(close(f(&a, key), f(&b, key), 1e-8), "{key}: {} vs {}", a[key], b[key]);
    }
    assert_eq!(b["system"], "ss");
}

#[test]
fn delayed_loop_and_state_space_examples() {
    let v = analyze_json(&repo().join("models/systems/rate_loop_delay.toml"));
    assert!(close(f(&v, "delay_s"), 0.04, 1e-15));
    // The delay margin is PM/ω_gc, and adding that delay would put the crossover on −180°.
    let dm = f(&v, "phase_margin_deg").to_radians() / f(&v, "gain_crossover_rad_s");
    assert!(close(f(&v, "delay_margin_s"), dm, 1e-9));
    // Decided for a loop with a delay too, from the Nyquist count (PM > 0 at one crossover: stable).
    assert_eq!(v["closed_loop_stable"], Value::Bool(true));
    assert_eq!(v["closed_loop_stability"]["method"], "nyquist");
    assert_eq!(v["closed_loop_stable"], v["closed_loop_stability"]["stable"]);
    assert!(v["all_phase_crossovers_rad_s"].as_array().unwrap().len() > 1, "a delay makes the phase cross −180° − k·360° repeatedly");
    assert!(f(&v, "phase_delay_s") > 0.02, "the 40 ms delay contributes ≈ 20 ms of ADS-33 phase delay");
    let v = analyze_json(&repo().join("models/systems/short_period_ss.toml"));
    assert_eq!(v["poles"].as_array().unwrap().len(), 4);
    assert!(v["w180_rad_s"].as_f64().is_some() && v["bandwidth_phase_rad_s"].as_f64().is_some());
}

#[test]
fn every_example_system_parses_and_analyses() {
    for entry in std::fs::read_dir(repo().join("models/systems")).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            let v = analyze_json(&p);
            assert!(v["stability_margin"].as_f64().is_some(), "{}", p.display());
            let out = idtool().arg("analyze").arg(&p).output().unwrap();
            assert!(out.status.success() && String::from_utf8_lossy(&out.stdout).contains("phase margin"));
        }
    }
}

#[test]
fn bode_and_nichols_svgs_are_written() {
    let dir = tempfile::tempdir().unwrap();
    let (bode, nichols) = (dir.path().join("b.svg"), dir.path().join("sub/n.svg"));
    idtool().args(["analyze", "models/systems/python_control_sys4.toml", "--bode"]).arg(&bode).arg("--nichols").arg(&nichols).assert().success();
    for p in [&bode, &nichols] {
        let s = std::fs::read_to_string(p).unwrap();
        assert!(s.starts_with("<svg") && s.trim_end().ends_with("</svg>"), "{}", p.display());
    }
}

#[test]
fn help_example_runs_as_written() {
    let out = idtool().args(["analyze", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&out.stdout);
    let example = help.lines().skip_while(|l| !l.starts_with("Example:")).nth(1).expect("an example").trim();
    let args: Vec<&str> = example.split_whitespace().skip(1).collect();
    assert_eq!(args[0], "analyze");
    idtool().args(&args).assert().success();
}

#[test]
fn bad_input_names_the_field_and_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    rejects(d, "unknown.toml", "num = [1.0]\nden = [1.0, 1.0]\ndelay = 0.1\n", "delay");
    rejects(d, "improper.toml", "num = [1.0, 0.0, 0.0]\nden = [1.0, 1.0]\n", "num");
    rejects(d, "nan.toml", "num = [1.0]\nden = [1.0, nan]\n", "den");
    rejects(d, "inf.toml", "num = [inf]\nden = [1.0, 1.0]\n", "num");
    rejects(d, "zero_den.toml", "num = [1.0]\nden = [0.0]\n", "den");
    rejects(d, "neg_delay.toml", "num = [1.0]\nden = [1.0, 1.0]\ndelay_s = -0.1\n", "delay_s");
    rejects(d, "b_rows.toml", "a = [[0.0, 1.0], [-1.0, -1.0]]\nb = [[0.0], [1.0], [2.0]]\nc = [[1.0, 0.0]]\n", "b:");
    rejects(d, "ragged.toml", "a = [[0.0, 1.0], [-1.0]]\nb = [[0.0], [1.0]]\nc = [[1.0, 0.0]]\n", "a: row 2");
    rejects(d, "ss_nan.toml", "a = [[0.0, 1.0], [-1.0, nan]]\nb = [[0.0], [1.0]]\nc = [[1.0, 0.0]]\n", "a: entry [2][2]");
    rejects(d, "both.toml", "num = [1.0]\nden = [1.0, 1.0]\na = [[1.0]]\nb = [[1.0]]\nc = [[1.0]]\n", "not both");
    rejects(d, "none.toml", "[frequency]\nmin_rad_s = 1.0\n", "no system");
    rejects(d, "mimo.toml", "a = [[-1.0]]\nb = [[1.0, 2.0]]\nc = [[1.0]]\n", "input");
    rejects(d, "range.toml", "num = [1.0]\nden = [1.0, 1.0]\n[frequency]\nmin_rad_s = 10.0\nmax_rad_s = 1.0\n", "min_rad_s");
    rejects(d, "freq_key.toml", "num = [1.0]\nden = [1.0, 1.0]\n[frequency]\nmax_rad = 10.0\n", "max_rad");
    let out = idtool().args(["analyze", "models/systems/does_not_exist.toml"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}
