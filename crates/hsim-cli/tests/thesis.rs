//! Regression guard for the thesis reproduction: every study of scenarios/thesis/ against the
//! expectations committed beside them (written by scripts/reproduction/reproduce.sh from the same run as
//! docs/reproduction.md), run in-process through the library. Release mode: about 30 runs of
//! 10^7 steps.

use hsim::runner::{run_scenario, RunOptions};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

#[test]
fn every_thesis_study_keeps_its_outcome() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/thesis");
    let expectations: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("expectations.json")).unwrap())
            .unwrap();
    let expectations = expectations.as_object().unwrap();
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert_eq!(
        files.len(),
        expectations.len(),
        "every study has expectations, and only they"
    );
    let failures: Vec<String> = files
        .par_iter()
        .flat_map(|f| {
            let sc = hsim::scenario::load(f).unwrap_or_else(|e| panic!("{e}"));
            let o = run_scenario(&sc, RunOptions::QUIET).unwrap().outcome;
            let e = &expectations[&sc.name];
            let num = |k: &str| e[k].as_f64().unwrap();
            let mut bad = Vec::new();
            if o.status.as_str() != e["status"] {
                bad.push(format!(
                    "{}: status {} expected {}",
                    sc.name,
                    o.status.as_str(),
                    e["status"]
                ));
            }
            if (o.final_distance - num("final_distance")).abs() > num("final_distance_tolerance") {
                bad.push(format!(
                    "{}: final distance {} expected {}",
                    sc.name, o.final_distance, e["final_distance"]
                ));
            }
            match (o.min_clearance, e["min_clearance"].as_f64()) {
                (Some(a), Some(b)) if (a - b).abs() <= num("min_clearance_tolerance") => {}
                (None, None) => {}
                (a, b) => bad.push(format!("{}: min clearance {a:?} expected {b:?}", sc.name)),
            }
            bad
        })
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
