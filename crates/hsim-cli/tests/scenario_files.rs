//! The files the loader reads: every shipped scenario loads and is named after its file; a file
//! that is not regular or is larger than a scenario may be is refused before it is read.

use crate::common;

use common::{files_in, scenarios, tmpdir, write};
use hsim::scenario;
use std::path::PathBuf;

fn dir(tag: &str) -> PathBuf {
    tmpdir("scenario-files", tag)
}

#[test]
fn every_shipped_scenario_is_valid_and_named_after_its_file() {
    for folder in [scenarios(), scenarios().join("thesis")] {
        let files: Vec<PathBuf> = files_in(&folder)
            .into_iter()
            .filter(|f| f.ends_with(".toml"))
            .map(|f| folder.join(f))
            .collect();
        let want = if folder.ends_with("thesis") { 50 } else { 28 };
        assert_eq!(files.len(), want, "{}", folder.display());
        for f in files {
            let sc = scenario::load(&f).unwrap_or_else(|e| panic!("{e}"));
            let stem = f.file_stem().unwrap().to_string_lossy();
            assert_eq!(sc.name, stem, "{}", f.display());
            // The resolved parameters round-trip through the log's JSON record.
            let json = sc.resolved_json().unwrap();
            let Some(plane) = sc.plane() else {
                let back: scenario::SpaceFile = serde_json::from_str(&json).unwrap();
                let space = &sc.space().unwrap().controller;
                assert_eq!(back.vehicle.start, <[f64; 3]>::from(space.start()));
                assert_eq!(back.obstacles.len(), space.setting().obstacles.len());
                continue;
            };
            let back: scenario::ScenarioFile = serde_json::from_str(&json).unwrap();
            assert_eq!(back.obstacles, plane.setting.obstacles);
            assert_eq!(back.signal, plane.setting.signal);
            assert_eq!(back.perturbation, plane.setting.perturbation);
        }
    }
}

#[test]
fn only_regular_files_of_a_sane_size_are_read() {
    let d = dir("files");
    let big = write(
        &d,
        "big.toml",
        &format!("t_final = 1.0\n# {}\n", "x".repeat(2 << 20)),
    );
    let e = scenario::load(&big).unwrap_err();
    assert!(
        e.to_string()
            .contains("more than a scenario or sweep file may have"),
        "{e}"
    );
    let fifo = d.join("fifo.toml");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    // No writer: opening it would block forever; it is refused instead.
    let e = scenario::load(&fifo).unwrap_err();
    assert!(
        e.to_string().contains("fifo.toml: not a regular file"),
        "{e}"
    );
}
