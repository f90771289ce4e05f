//! Regression guard for the thesis reproduction: every study of scenarios/thesis/ against the
//! expectations committed beside them (written by scripts/reproduce.sh from the same run as
//! docs/reproduction.md). Release mode: about 30 runs of 10^7 steps.

use std::path::Path;
use std::process::Command;

#[test]
fn every_thesis_study_keeps_its_outcome() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/thesis");
    let expectations: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("expectations.json")).unwrap())
            .unwrap();
    let expectations = expectations.as_object().unwrap();
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(
        files.len(),
        expectations.len(),
        "every study has expectations, and only they"
    );
    let mut args = vec!["run".to_string(), "--no-log".into(), "--json".into()];
    args.extend(files);
    let o = Command::new(env!("CARGO_BIN_EXE_hsim"))
        .args(&args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut failures = Vec::new();
    let mut seen = 0;
    for line in String::from_utf8(o.stdout).unwrap().lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        let name = v["name"].as_str().unwrap();
        let e = &expectations[name];
        seen += 1;
        let out = &v["outcome"];
        if out["status"] != e["status"] {
            failures.push(format!(
                "{name}: status {} expected {}",
                out["status"], e["status"]
            ));
        }
        let fd = out["final_distance"].as_f64().unwrap();
        let want = e["final_distance"].as_f64().unwrap();
        if (fd - want).abs() > e["final_distance_tolerance"].as_f64().unwrap() {
            failures.push(format!("{name}: final distance {fd} expected {want}"));
        }
        match (out["min_clearance"].as_f64(), e["min_clearance"].as_f64()) {
            (Some(a), Some(b))
                if (a - b).abs() <= e["min_clearance_tolerance"].as_f64().unwrap() => {}
            (None, None) => {}
            (a, b) => failures.push(format!("{name}: min clearance {a:?} expected {b:?}")),
        }
    }
    assert_eq!(seen, expectations.len());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
