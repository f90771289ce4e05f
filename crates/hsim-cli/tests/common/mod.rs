//! Helpers shared by the tests of the `hsim` library and binary.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the `hsim` binary with `args` and returns its output.
pub fn hsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hsim"))
        .args(args)
        .output()
        .expect("run hsim")
}

/// A fresh, empty temporary folder for one test (`suite` and `tag` keep tests apart).
pub fn tmpdir(suite: &str, tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hsim-{suite}-test-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes `text` to `dir/file`.
pub fn write(dir: &Path, file: &str, text: &str) -> PathBuf {
    let p = dir.join(file);
    std::fs::write(&p, text).unwrap();
    p
}

/// The names in `dir`, sorted (empty if it does not exist).
pub fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|r| {
            r.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// The shipped scenarios folder.
pub fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .canonicalize()
        .unwrap()
}

/// A short two-obstacle run: the vehicle starts just before the first obstacle so jumps happen
/// within the horizon.
pub const SHORT: &str = r#"
name = "short"
t_final = 30.0
[vehicle]
start = [-0.3, 0.46]
[[obstacles]]
center = [0.0, 0.428571]
[[obstacles]]
center = [1.75, 0.178571]
[controller]
k = 0.02
"#;

/// A grid sweep of `n_eps` x 4 short two-obstacle runs, written to `dir/grid.toml`.
pub fn grid(dir: &Path, t_final: f64, k: f64, n_eps: usize) -> PathBuf {
    let text = format!(
        r#"
name = "grid"
base = "{base}"
[set]
t_final = {t_final}
"controller.k" = {k}
[[axis]]
key = "perturbation.epsilon"
linspace = [0.0, 0.05, {n_eps}]
[[axis]]
zip = ["vehicle.start", "controller.q0"]
values = [[[-0.4, 0.45], 1], [[-0.4, 0.47], 2], [[-0.45, 0.5], 1], [[-0.35, 0.42], 2]]
"#,
        base = scenarios().join("pm_two_obstacles.toml").display()
    );
    write(dir, "grid.toml", &text)
}

/// Summary rows without the wall time, for comparison.
pub fn rows_without_wall(csv: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let wall = header.iter().position(|h| *h == "wall_seconds").unwrap();
    // wall_seconds is numeric and never quoted; count it from the end to stay clear of quoted
    // fields with commas.
    let from_end = header.len() - wall;
    lines
        .map(|l| {
            let mut parts: Vec<&str> = l.split(',').collect();
            let i = parts.len() - from_end;
            parts.remove(i);
            parts.join(",")
        })
        .collect()
}
