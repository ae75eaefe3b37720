//! `idtool export`: every format reads back to the tuned gains at float32 precision; the PX4
//! and ArduPilot files parse with the readers users have (tests/firmware_files_check.py:
//! pymavlink's mavparm and a QGC-format check; skipped with a printed reason when python3 or
//! pymavlink is absent); bad input exits 2 and writes nothing.

use crate::util::{idtool, repo};
use std::collections::BTreeMap;

const GAINS: &str = "models/controllers/evtol-vp-emf.gains.toml";

fn gains() -> BTreeMap<String, f64> {
    let text = std::fs::read_to_string(repo().join(GAINS)).unwrap();
    let v: toml::Value = toml::from_str(&text).unwrap();
    v["values"].as_table().unwrap().iter().map(|(k, v)| (k.clone(), v.as_float().unwrap())).collect()
}

fn export(format: &str, file: &std::path::Path, extra: &[&str]) -> serde_json::Value {
    let out = idtool().args(["export", GAINS, "--format", format, "-o"]).arg(file).args(extra).arg("--json").output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn python_check(args: &[&std::ffi::OsStr]) -> Option<serde_json::Value> {
    let probe = std::process::Command::new("python3").args(["-c", "import pymavlink"]).output();
    match probe {
        Ok(o) if o.status.success() => {}
        _ => {
            println!("skipped: python3 with pymavlink is not installed (pip install pymavlink==2.4.50)");
            return None;
        }
    }
    let out = std::process::Command::new("python3").arg(repo().join("tests/firmware_files_check.py")).args(args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    Some(serde_json::from_slice(&out.stdout).unwrap())
}

#[test]
fn emf_formats_read_back_to_the_tuned_gains() {
    let dir = tempfile::tempdir().unwrap();
    let g = gains();
    let json = export("json", &dir.path().join("gains.json"), &[]);
    let record: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("export.json")).unwrap()).unwrap();
    assert_eq!(record["command"], "export");
    assert_eq!(record["format_version"], 1);
    let params = json["table"]["parameters"].as_array().unwrap();
    assert_eq!(params.len(), g.len());
    for p in params {
        let name = p["name"].as_str().unwrap();
        assert_eq!(p["value"].as_f64().unwrap() as f32, g[name] as f32, "{name}");
    }
    let c = export("c", &dir.path().join("gains.h"), &["--min-rate"]);
    // The 100 Hz export keeps every Level; the lowest such rate is below it and above twice
    // the roll crossover (5 rad/s ≈ 1.6 Hz).
    assert!(c["lost_level1"].as_array().unwrap().is_empty(), "{}", c["lost_level1"]);
    let min = c["min_rate_hz"].as_f64().unwrap();
    assert!(min > 1.6 && min < 100.0, "{min}");
    let header = std::fs::read_to_string(dir.path().join("gains.h")).unwrap();
    for (name, v) in &g {
        let id = name.replace('.', "_").to_uppercase();
        let line = header.lines().find(|l| l.starts_with(&format!("static const float {id} = "))).unwrap_or_else(|| panic!("{id} in the header"));
        let value: f32 = line.split('=').nth(1).unwrap().trim().trim_end_matches(';').trim_end_matches('f').parse().unwrap();
        assert_eq!(value, *v as f32, "{name}");
    }
    assert!(header.contains("ROLL_ATTITUDE_PI_NUM[2]") && header.contains("IDTOOL_DESIGN_HASH"));
}

#[test]
fn px4_and_ardupilot_files_parse_with_the_users_readers() {
    let dir = tempfile::tempdir().unwrap();
    let params = dir.path().join("evtol.params");
    let parm = dir.path().join("evtol.parm");
    let px4 = export("px4", &params, &["--firmware", "1.14"]);
    let ap = export("ardupilot", &parm, &["--firmware", "4.6"]);
    assert!(dir.path().join("evtol.airframe").is_file());
    let table = |j: &serde_json::Value| -> BTreeMap<String, f64> {
        j["table"]["parameters"].as_array().unwrap().iter().map(|p| (p["name"].as_str().unwrap().to_string(), p["value"].as_f64().unwrap())).collect()
    };
    let (tp, ta) = (table(&px4), table(&ap));
    assert!(tp.contains_key("MC_ROLLRATE_P") && tp.contains_key("MC_ROLL_P") && tp.contains_key("MPC_Z_VEL_P_ACC"));
    assert!(ta.contains_key("ATC_RAT_RLL_P") && ta.contains_key("ATC_ANG_RLL_P") && ta.contains_key("PSC_VELZ_P"));
    let Some(read) = python_check(&[std::ffi::OsStr::new("--qgc"), params.as_os_str(), std::ffi::OsStr::new("--parm"), parm.as_os_str()]) else { return };
    for (key, t) in [("qgc", &tp), ("parm", &ta)] {
        let r = read[key].as_object().unwrap();
        assert_eq!(r.len(), t.len(), "{key}");
        for (name, v) in t {
            assert_eq!(r[name].as_f64().unwrap() as f32, *v as f32, "{key} {name}");
        }
    }
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let other = dir.path().join("smc.toml");
    std::fs::write(&other, "controller = \"models/controllers/wrfv-smc-sim.toml\"\nkind = \"smc\"\n[values]\n\"k\" = 1.0\n").unwrap();
    let foreign = dir.path().join("foreign.toml");
    std::fs::write(&foreign, std::fs::read_to_string(repo().join(GAINS)).unwrap().replace("\"roll.kd\"", "\"roll.kdd\"")).unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec![other.display().to_string(), "--format".into(), "c".into()], "kind: expected \"emf\""),
        (vec![foreign.display().to_string(), "--format".into(), "c".into()], "roll.kdd"),
        (vec![GAINS.into(), "--format".into(), "px4".into(), "--rate".into(), "1".into()], "twice the crossover"),
        (vec![GAINS.into(), "--format".into(), "px4".into(), "--firmware".into(), "9.9".into()], "unknown px4 version"),
        (vec![GAINS.into(), "--format".into(), "betaflight".into()], "--format betaflight"),
    ];
    for (args, expect) in cases {
        let out_file = dir.path().join("out.params");
        let out = idtool().arg("export").args(&args).arg("-o").arg(&out_file).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(expect), "{args:?}: {err}");
        assert!(!out_file.exists() && !dir.path().join("export.json").exists(), "{args:?} wrote output");
    }
}
