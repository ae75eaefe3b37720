//! `idtool check`: the shipped inner-loop set graded on the shipped hover diagram — the table,
//! JSON with the same numbers, one spec chart per binding — and bad input (unknown spec, a signal
//! the diagram lacks, an impossible boundary polygon, unknown keys): exit code 2, one line naming
//! the file and field, nothing written.

use crate::util::{idtool, repo};
use serde_json::Value;
use std::path::Path;

const DIAGRAM: &str = "specs/diagrams/evtol-hover-inner.toml";
const SET: &str = "specs/sets/evtol-inner.toml";

#[test]
fn check_grades_the_inner_loop_set_with_table_json_and_charts() {
    let dir = tempfile::tempdir().unwrap();
    let out = idtool().args(["check", DIAGRAM, "--specs", SET, "-o"]).arg(dir.path()).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let table = String::from_utf8(out.stdout).unwrap();
    assert!(table.contains("StbMgG1*") && table.contains("OlpOpG1*") && table.contains("EigLcG1 "), "{table}");
    let json = idtool().args(["check", DIAGRAM, "--specs", SET, "--json"]).output().unwrap();
    assert!(json.status.success());
    let v: Value = serde_json::from_slice(&json.stdout).unwrap();
    let specs = v["specs"].as_array().unwrap();
    assert_eq!(specs.len(), 30);
    let svgs: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|e| e == "svg")).collect();
    assert_eq!(svgs.len(), specs.len());
    // The results file for `idtool report`: the --json object plus its command and version.
    let saved: Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("check.json")).unwrap()).unwrap();
    assert_eq!((saved["command"].as_str(), saved["format_version"].as_u64()), (Some("check"), Some(1)));
    assert_eq!(saved["specs"], v["specs"]);
    // The table shows the JSON's numbers: the roll phase margin and its Level.
    let stb = specs.iter().find(|s| s["spec"] == "StbMgG1" && s["label"] == "roll").unwrap();
    let pm = stb["points"][0]["x"].as_f64().unwrap();
    assert!(table.contains(&format!("{pm:.4} deg")), "{pm}");
    assert_eq!(specs[0]["spec"], "EigLcG1");
    assert_eq!(specs[0]["level"], 1);
    assert!(specs.iter().all(|s| s["score"].is_number()));
    let chart = std::fs::read_to_string(svgs.iter().find(|p| p.to_string_lossy().contains("BnwRoH1")).unwrap()).unwrap();
    assert!(chart.starts_with("<svg") && chart.contains("BnwRoH1") && chart.contains("unverified"));
    // A design margin can only raise scores.
    let m: Value = serde_json::from_slice(&idtool().args(["check", DIAGRAM, "--specs", SET, "--json", "--margin", "20"]).output().unwrap().stdout).unwrap();
    for (a, b) in specs.iter().zip(m["specs"].as_array().unwrap()) {
        assert!(b["score"].as_f64().unwrap() >= a["score"].as_f64().unwrap() - 1e-12, "{}", a["spec"]);
    }
}

fn bad(dir: &Path, set_text: &str, spec: Option<(&str, &str)>, needle: &[&str]) {
    let lib = dir.join("lib");
    std::fs::create_dir_all(lib.join("sets")).unwrap();
    for e in std::fs::read_dir(repo().join("specs")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            std::fs::copy(&p, lib.join(p.file_name().unwrap())).unwrap();
        }
    }
    if let Some((name, text)) = spec {
        std::fs::write(lib.join(name), text).unwrap();
    }
    let set = lib.join("sets/bad.toml");
    std::fs::write(&set, set_text).unwrap();
    let charts = dir.join("charts");
    let out = idtool().args(["check", DIAGRAM, "--specs"]).arg(&set).arg("-o").arg(&charts).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    for n in needle {
        assert!(err.contains(n), "{err} lacks {n}");
    }
    assert!(!charts.exists(), "nothing is written on bad input");
}

#[test]
fn bad_input_is_one_line_exit_2_and_nothing_written() {
    let set = std::fs::read_to_string(repo().join(SET)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    bad(dir.path(), &set.replace("spec = \"DrbRoH1\"", "spec = \"DrbRoH9\""), None, &["bad.toml", "spec", "unknown spec 'DrbRoH9'"]);
    bad(
        dir.path(),
        &set.replace("output = \"theta\"\n[[bind]]\nspec = \"BnwYaH1\"", "output = \"gamma\"\n[[bind]]\nspec = \"BnwYaH1\""),
        None,
        &["bad.toml", "output", "no signal 'gamma'"],
    );
    bad(dir.path(), &set.replace("label = \"all\"", "label = \"all\"\nweight = 2"), None, &["bad.toml", "line", "weight"]);
    let stb = std::fs::read_to_string(repo().join("specs/StbMgG1.toml")).unwrap();
    let bowtie = stb.replacen(
        "{ x = 120.0, y = 6.0, tag = \"P\", source = \"S11\" },\n    { x = 120.0, y = 30.0, tag = \"edge\" },",
        "{ x = 120.0, y = 30.0, tag = \"edge\" },\n    { x = 120.0, y = 6.0, tag = \"P\", source = \"S11\" },",
        1,
    );
    assert_ne!(bowtie, stb);
    bad(dir.path(), &set, Some(("StbMgG1.toml", &bowtie)), &["StbMgG1.toml", "region[0].vertices", "intersects itself"]);
    let unnested = stb.replace("{ x = 30.0, y = 4.5", "{ x = 50.0, y = 4.5").replace("{ x = 30.0, y = 30.0", "{ x = 50.0, y = 30.0");
    bad(dir.path(), &set, Some(("StbMgG1.toml", &unnested)), &["StbMgG1.toml", "region[1]", "not nested"]);
    bad(dir.path(), &set, Some(("StbMgG1.toml", &stb.replace("role = \"hard\"", "role = \"hard\"\nweight = 1"))), &["StbMgG1.toml", "weight"]);
}
