//! End-to-end tests of `idtool energetics`: the chapter-2 figures through the binary (JSON
//! optimum, CSV maps, SVG pictures) and its refusals (bad model files, angles of attack outside
//! [0, 90]°, thrust demands beyond the rotors: exit code 2 with a message naming the problem).

use crate::util::idtool;
use std::f64::consts::FRAC_PI_2;

const MODEL: &str = "models/rfv-energetics.toml";

fn json_of(args: &[&str]) -> serde_json::Value {
    let out = idtool().args(["energetics", "--model", MODEL, "--json"]).args(args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("one JSON object on stdout")
}

fn model_text() -> String {
    std::fs::read_to_string(crate::util::repo().join(MODEL)).unwrap()
}

#[test]
fn energetics_json_gives_the_chapter_2_oracles() {
    let j = json_of(&["--velocity", "0,0.5,20", "--alpha", "0:90:15"]);
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    assert!((f(&j["terrain"]["beta"]) - 0.204124).abs() < 5e-7);
    assert!((f(&j["hover"]["thrust_n"]) - 2.33485).abs() < 1e-8);
    // α*(V = 0) = atan β (the golden section's tolerance is 1e-5 rad).
    assert!((f(&j["alpha_star_at_rest_rad"]) - 0.201358).abs() < 2e-5, "{}", j["alpha_star_at_rest_rad"]);
    let opt = j["optimum"].as_array().unwrap();
    assert_eq!(f(&opt[0]["alpha_crit_rad"]), FRAC_PI_2);
    assert_eq!(opt[1]["mode"], "rolling");
    assert!(f(&opt[1]["cot_ratio"]) < 0.1, "{}", opt[1]["cot_ratio"]);
    assert_eq!(opt[2]["mode"], "flying");
    assert!((f(&opt[2]["cot_ratio"]) - 1.0).abs() < 1e-12);
    assert_eq!(f(&j["lift_off_speed_m_s"]), 20.0);
    assert_eq!(j["max_range"]["status"], "converged");
    assert_eq!(j["grid"]["infeasible_points"], 0);
}

#[test]
fn energetics_writes_maps_and_pictures() {
    let dir = tempfile::tempdir().unwrap();
    let out = idtool()
        .args(["energetics", "--model", MODEL, "--velocity", "0:4:2", "--alpha", "0:90:30", "-o"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("maximum range"), "{text}");
    let power = std::fs::read_to_string(dir.path().join("power_map.csv")).unwrap();
    let lines: Vec<&str> = power.lines().collect();
    assert!(lines[0].starts_with("# units:"));
    assert_eq!(lines[1], "v_m_s,0,30,60,90");
    assert_eq!(lines.len(), 2 + 3);
    // V = 0, α = 0: the wheel carries the weight; P_e ≈ 10.1 W with K_m = 0.0061.
    let p00: f64 = lines[2].split(',').nth(1).unwrap().parse().unwrap();
    assert!(p00 > 9.0 && p00 < 11.0, "{p00}");
    let long = std::fs::read_to_string(dir.path().join("operating_points.csv")).unwrap();
    assert_eq!(long.lines().count(), 1 + 3 * 4);
    assert!(std::fs::read_to_string(dir.path().join("optimum.csv")).unwrap().lines().count() == 1 + 3);
    for svg in ["power_map.svg", "range_map.svg", "cot.svg", "cot_ratio.svg"] {
        let s = std::fs::read_to_string(dir.path().join(svg)).unwrap();
        assert!(s.starts_with("<svg"), "{svg}");
    }
    // Atomic writes leave no temporary files behind.
    let names: Vec<String> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
}

#[test]
fn energetics_refuses_angles_of_attack_outside_0_90() {
    let out = idtool().args(["energetics", "--model", MODEL, "--alpha", "0:100:10"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--alpha") && err.contains("outside [0, 90]"), "{err}");
    let out = idtool().args(["energetics", "--model", MODEL, "--velocity", "-1:2:1"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn energetics_refuses_bad_model_files() {
    let dir = tempfile::tempdir().unwrap();
    let typo = dir.path().join("typo.toml");
    std::fs::write(&typo, model_text().replacen("chord_m", "chord_mm", 1)).unwrap();
    let out = idtool().args(["energetics", "--model"]).arg(&typo).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("typo.toml:") && err.contains("chord_mm"), "{err}");

    let range = dir.path().join("range.toml");
    std::fs::write(&range, model_text().replacen("reaction_offset_m = 0.04", "reaction_offset_m = 0.25", 1)).unwrap();
    let out = idtool().args(["energetics", "--model"]).arg(&range).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("range.toml") && err.contains("terrain.reaction_offset_m"), "{err}");
}

#[test]
fn energetics_reports_thrust_beyond_the_rotors() {
    // Rolling at rest needs ω ≈ 225 rad/s: with a 100 rad/s limit nothing of the grid is possible.
    let dir = tempfile::tempdir().unwrap();
    let weak = dir.path().join("weak.toml");
    std::fs::write(&weak, model_text().replacen("max_speed_rad_s = 3000.0", "max_speed_rad_s = 100.0", 1)).unwrap();
    let out = idtool().args(["energetics", "--model"]).arg(&weak).args(["--velocity", "0", "--alpha", "0:90:45"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("beyond the rotors") && err.contains("max_speed_rad_s"), "{err}");
}

#[test]
fn energetics_help_has_a_runnable_example() {
    let out = idtool().args(["energetics", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(help.contains("Example:\n  idtool energetics --model models/rfv-energetics.toml"), "{help}");
}
