//! End-to-end tests of `idtool trim | linearize | simulate | sweep` on the rolling-flying vehicles
//! (models/wrfv-set1.toml, wrfv-set2.toml, wrfv-ch4.toml, srfv.toml): the digest's rolling trim
//! and eigenvalues, logs, bad files and impossible operating points with exit code 2.

use crate::util::idtool;

fn json(args: &[&str]) -> serde_json::Value {
    let out = idtool().args(args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn wrfv_rolling_trim_json() {
    // ch3 digest §11: Set 1 at 1 m/s, α = −45° (the file's trim.alpha_deg).
    let v = json(&["trim", "--model", "models/wrfv-set1.toml", "--speed", "1", "--json"]);
    assert_eq!(v["status"], "Converged");
    let val = |n: &str| v["values"][n]["value"].as_f64().unwrap();
    assert!((val("F_z") - 0.14371).abs() < 1e-5);
    assert!((val("M_x") + 0.03691).abs() < 1e-5);
    assert!((val("F_N") - 6.225).abs() < 1e-3);
    assert!((val("alpha") + 45.0).abs() < 1e-9);
    assert_eq!(v["values"]["M_x"]["unit"], "N*m");
    for f in ["models/wrfv-set2.toml", "models/wrfv-ch4.toml", "models/srfv.toml"] {
        assert_eq!(json(&["trim", "--model", f, "--json"])["status"], "Converged", "{f}");
    }
}

#[test]
fn wrfv_linearisation_poles() {
    // Pitch mode −0.270 ± 3.495j, speed −0.015, heading 0, unstable yaw rate +0.339.
    let v = json(&["linearize", "--model", "models/wrfv-set1.toml", "--speed", "1", "--condense", "rotor", "--json"]);
    assert_eq!(v["states"], serde_json::json!(["sigma", "sigma_dot", "alpha", "alpha_dot", "v"]));
    assert_eq!(v["inputs"], serde_json::json!(["F_z", "M_x", "M_y", "M_z"]));
    let poles: Vec<(f64, f64)> = v["poles"].as_array().unwrap().iter().map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap())).collect();
    let near = |re: f64, im: f64| poles.iter().any(|(a, b)| (a - re).abs() < 1e-3 && (b.abs() - im).abs() < 1e-3);
    assert!(near(-0.2697, 3.4954) && near(-0.0150, 0.0) && near(0.3385, 0.0) && near(0.0, 0.0), "{poles:?}");
    let full = json(&["linearize", "--model", "models/srfv.toml", "--json"]);
    assert_eq!(full["states"].as_array().unwrap().len(), 16);
}

#[test]
fn wrfv_simulate_writes_the_log() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("mx.csv");
    std::fs::write(&input, "t,M_x\n0,0\n0.5,0\n0.51,0.01\n1.5,0.01\n1.51,0\n5,0\n").unwrap();
    let out = dir.path().join("log.csv");
    let o = out.to_str().unwrap();
    idtool().args(["simulate", "--model", "models/wrfv-set1.toml", "--input-file", input.to_str().unwrap(), "-o", o]).assert().success();
    let text = std::fs::read_to_string(&out).unwrap();
    let header = text.lines().find(|l| !l.starts_with('#')).unwrap();
    for c in ["alpha", "theta1", "v_odom", "sigma_dot_odom", "F_N1", "omega_x", "f_z", "M_x"] {
        assert!(header.split(',').any(|h| h == c), "no column {c} in {header}");
    }
    // A 1 s, 0.01 N·m pitch-moment pulse at rest: α rises towards M_x/(m_B g |h|) = 0.154 rad and,
    // lightly damped, overshoots, but never beyond twice the static value.
    let names: Vec<&str> = header.split(',').collect();
    let ia = names.iter().position(|h| *h == "alpha").unwrap();
    let rows: Vec<Vec<f64>> = text.lines().filter(|l| !l.starts_with('#')).skip(1).map(|l| l.split(',').map(|f| f.parse().unwrap()).collect()).collect();
    let max_alpha = rows.iter().map(|r| r[ia].abs()).fold(0.0, f64::max);
    assert!(max_alpha > 0.2 && max_alpha < 2.0 * 0.01 / (1.1 * 9.81 * 0.006), "alpha peak {max_alpha}");
}

#[test]
fn bad_model_files_exit_2_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(crate::util::repo().join("models/wrfv-set1.toml")).unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, text.replace("mass_kg = 1.1 ", "mass_kg = -1.1 ")).unwrap();
    let out = idtool().args(["trim", "--model", bad.to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.toml") && err.contains("body.mass_kg"), "{err}");
    let text = std::fs::read_to_string(crate::util::repo().join("models/srfv.toml")).unwrap();
    std::fs::write(&bad, text.replace("radius_m = 0.25", "radius_m = -0.25")).unwrap();
    let out = idtool().args(["trim", "--model", bad.to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("shell.radius_m"));
}

#[test]
fn impossible_operating_points_exit_2() {
    // Reversing with the thrust tilted forward needs negative thrust.
    let out = idtool().args(["trim", "--model", "models/wrfv-set1.toml", "--speed=-1"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("only push"), "{}", String::from_utf8_lossy(&out.stderr));
    // The SRFV has only its rest trim.
    let out = idtool().args(["trim", "--model", "models/srfv.toml", "--speed", "1"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn srfv_sweep_writes_a_log() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep.csv");
    idtool()
        .args(["sweep", "--model", "models/srfv.toml", "--input", "M_Ry", "--amplitude", "1e-4", "--unit", "N*m", "--wmin", "3", "--wmax", "20", "--repeats", "1", "-o", out.to_str().unwrap()])
        .assert()
        .success();
    assert!(std::fs::read_to_string(&out).unwrap().contains("beta2"));
}
