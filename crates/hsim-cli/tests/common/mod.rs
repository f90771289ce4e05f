//! Helpers shared by the tests of the `hsim` library and binary.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

/// Starts the `hsim` binary with `args`, its standard output discarded and its standard error
/// piped.
pub fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_hsim"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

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

/// Runs the `hsim` binary with `args`, asserts that it succeeded (showing its standard error if
/// not), and returns its standard output.
pub fn hsim_ok(args: &[&str]) -> String {
    let o = hsim(args);
    assert!(
        o.status.success(),
        "hsim {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

/// Runs the `hsim` binary with `args` (which print JSON values, one a line or pretty-printed),
/// asserts that it succeeded, and returns the values it printed.
pub fn hsim_json(args: &[&str]) -> Vec<serde_json::Value> {
    let out = hsim_ok(args);
    serde_json::Deserializer::from_str(&out)
        .into_iter()
        .collect::<Result<_, _>>()
        .unwrap_or_else(|e| panic!("{e}: {out}"))
}

/// Runs the `hsim` binary with `args`, asserts that it refused them with exit code 2, and
/// returns its standard error.
pub fn hsim_refused(args: &[&str]) -> String {
    let o = hsim(args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "hsim {args:?}: {err}");
    err
}

/// The (line, key, message) of a scenario the loader must refuse, read as `file`.
pub fn refused_scenario(file: &str, text: &str) -> (usize, String, String) {
    match hsim::scenario::parse(Path::new(file), text) {
        Err(hsim::Error::Invalid { at, message }) => {
            assert_eq!(at.file, Path::new(file));
            (at.line, at.key, message)
        }
        Err(e) => panic!("not a scenario error: {e}"),
        Ok(_) => panic!("accepted:\n{text}"),
    }
}

/// The scenario `text`, read as `file`, is refused at `line` and `key` with a message that
/// contains `needle`.
pub fn expect_refused(file: &str, text: &str, line: usize, key: &str, needle: &str) {
    let (l, k, m) = refused_scenario(file, text);
    assert_eq!((l, k.as_str()), (line, key), "{text}\n{m}");
    assert!(m.contains(needle), "{needle:?} not in {m:?}");
}

/// `hsim plot`'s defaults: no wedges, the run names as title, the automatic time range, the
/// field drawn.
pub fn plot_options() -> hsim::plot::PlotOptions {
    hsim::plot::PlotOptions {
        wedges: false,
        title: None,
        t_range: hsim::plot::TimeRange::Auto,
        no_field: false,
    }
}

/// Options of a sweep into `out` on `threads` threads, without dry run, resume or shard.
pub fn sweep_options(out: &Path, threads: usize) -> hsim::sweep::SweepOptions {
    hsim::sweep::SweepOptions {
        out: out.to_path_buf(),
        dry_run: false,
        resume: false,
        shard: None,
        threads: Some(threads),
        scalar: false,
        mcap_ensemble: None,
    }
}

/// Runs the sweep `path` in-process, asserts that it completed, and returns what it printed.
pub fn run_sweep(path: &Path, o: &hsim::sweep::SweepOptions) -> Result<String, hsim::Error> {
    let mut out = Vec::new();
    let stop = std::sync::atomic::AtomicBool::new(false);
    let end = hsim::sweep::sweep(path, o, &stop, &mut out)?;
    assert_eq!(end, hsim::sweep::SweepEnd::Complete);
    Ok(String::from_utf8(out).unwrap())
}
