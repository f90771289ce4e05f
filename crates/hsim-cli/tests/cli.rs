//! End-to-end behaviour of the `hsim` binary: outputs, user errors and determinism.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;

fn hsim(args: &[&str]) -> Output {
    common::hsim(args)
}

fn tmpdir(tag: &str) -> PathBuf {
    common::tmpdir("cli", tag)
}

/// A short two-obstacle run: the vehicle starts just before the first obstacle so jumps happen
/// within the horizon.
const SHORT: &str = r#"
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

fn write(dir: &Path, file: &str, text: &str) -> PathBuf {
    let p = dir.join(file);
    std::fs::write(&p, text).unwrap();
    p
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|r| {
            r.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn run_writes_a_log_and_prints_the_outcome() {
    let d = tmpdir("run");
    let sc = write(&d, "short.toml", SHORT);
    let out = d.join("out");
    let o = hsim(&[
        "run",
        sc.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(files_in(&out), vec!["short.mcap".to_string()]);
    let line = String::from_utf8(o.stdout).unwrap();
    let v: serde_json::Value = serde_json::from_str(line.trim()).unwrap();
    assert_eq!(v["name"], "short");
    assert!(v["outcome"]["jumps"]["d1a"].as_u64().unwrap() >= 1, "{v}");
    assert_eq!(v["outcome"]["termination"], "t_final");
    // The file is a complete MCAP: it starts and ends with the magic.
    let bytes = std::fs::read(out.join("short.mcap")).unwrap();
    assert_eq!(&bytes[..8], b"\x89MCAP0\r\n");
    assert_eq!(&bytes[bytes.len() - 8..], b"\x89MCAP0\r\n");
}

#[test]
fn same_scenarios_same_bytes_whatever_the_thread_count() {
    let d = tmpdir("det");
    let a = write(&d, "a.toml", SHORT);
    let b = write(
        &d,
        "b.toml",
        &SHORT
            .replace("name = \"short\"", "name = \"other\"")
            .replace("k = 0.02", "k = 0.03"),
    );
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let out = d.join(format!("out{threads}"));
        let o = hsim(&[
            "run",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            threads,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        outputs.push((
            std::fs::read(out.join("short.mcap")).unwrap(),
            std::fs::read(out.join("other.mcap")).unwrap(),
        ));
    }
    assert!(
        outputs[0].0 == outputs[1].0,
        "short.mcap differs between 1 and 2 threads"
    );
    assert!(
        outputs[0].1 == outputs[1].1,
        "other.mcap differs between 1 and 2 threads"
    );
    assert!(outputs[0].0 != outputs[0].1);
}

fn expect_user_error(text: &str, line: usize, key: &str) {
    let d = tmpdir(&format!("err-{line}-{}", key.replace(['.', '[', ']'], "_")));
    let sc = write(&d, "bad.toml", text);
    let out = d.join("out");
    let o = hsim(&["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "exit code for:\n{text}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!("bad.toml:{line}")),
        "line {line} not in: {err}"
    );
    assert!(err.contains(&format!("`{key}`")), "key {key} not in: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        files_in(&out).is_empty(),
        "output written for a bad scenario"
    );
}

#[test]
fn user_errors_name_file_line_and_key_and_write_nothing() {
    expect_user_error(
        "t_final = 10.0\n[controller]\nomega = 0.0\n",
        3,
        "controller.omega",
    );
    expect_user_error(
        "t_final = 10.0\n[[obstacles]]\ncenter = [1.0, 0.0]\nradius = -0.1\n",
        4,
        "obstacles[0].radius",
    );
    expect_user_error("t_final = 10.0\n[sensor]\neta = 1.5\n", 3, "sensor.eta");
    expect_user_error(
        "t_final = 10.0\n[hysteresis]\nmu = 0.9\n",
        3,
        "hysteresis.mu",
    );
    expect_user_error(
        "t_final = 10.0\n[hysteresis]\nmu = 1.05\nlambda = 0.09\n",
        4,
        "hysteresis.lambda",
    );
    expect_user_error(
        "t_final = 10.0\n[integrator]\nstep = 0.0\n",
        3,
        "integrator.step",
    );
    expect_user_error(
        "t_final = 10.0\n[signal]\ntraget = [3.0, 0.0]\n",
        3,
        "signal.traget",
    );
    expect_user_error(
        "t_final = 10.0\n[signal]\ntarget = \"far\"\n",
        3,
        "signal.target",
    );
}

#[test]
fn toml_syntax_error_is_a_user_error() {
    let d = tmpdir("syntax");
    let sc = write(&d, "broken.toml", "t_final = 10.0\n[controller\n");
    let o = hsim(&[
        "run",
        sc.to_str().unwrap(),
        "--out",
        d.join("out").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("broken.toml:2"), "{err}");
}

#[test]
fn one_bad_file_stops_every_run_before_anything_is_written() {
    let d = tmpdir("mixed");
    let good = write(&d, "good.toml", SHORT);
    let bad = write(&d, "bad.toml", "t_final = -1.0\n");
    let out = d.join("out");
    let o = hsim(&[
        "run",
        good.to_str().unwrap(),
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(files_in(&out).is_empty());
}

#[test]
fn missing_file_and_unwritable_output_are_user_errors() {
    let d = tmpdir("io");
    let o = hsim(&["run", d.join("nope.toml").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope.toml"));

    let sc = write(&d, "short.toml", SHORT);
    let blocker = write(&d, "not_a_dir", "");
    let o = hsim(&[
        "run",
        sc.to_str().unwrap(),
        "--out",
        blocker.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("not_a_dir") && !err.contains("panicked"),
        "{err}"
    );
}

#[test]
fn duplicate_run_names_are_rejected() {
    let d = tmpdir("dup");
    let a = write(&d, "a.toml", SHORT);
    let b = write(&d, "b.toml", SHORT);
    let o = hsim(&[
        "run",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        d.join("out").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("short"));
}

#[test]
fn shipped_scenarios_are_valid() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            // Validate only: --no-log with t_final cut short by a copy with a tiny horizon.
            let text = std::fs::read_to_string(&p).unwrap();
            let short: String = text
                .lines()
                .map(|l| {
                    if l.starts_with("t_final") {
                        "t_final = 0.5".to_string()
                    } else {
                        l.to_string()
                    }
                })
                .collect::<Vec<_>>()
                .join("\n");
            let d = tmpdir(&format!("shipped-{n}"));
            let f = write(&d, p.file_name().unwrap().to_str().unwrap(), &short);
            let o = hsim(&["run", f.to_str().unwrap(), "--no-log"]);
            assert!(
                o.status.success(),
                "{}: {}",
                p.display(),
                String::from_utf8_lossy(&o.stderr)
            );
            n += 1;
        }
    }
    assert!(n >= 3, "found {n} scenarios");
}

#[test]
fn a_closed_stdout_pipe_is_not_a_panic() {
    use std::io::Read;
    let d = tmpdir("pipe");
    let sc = write(&d, "short.toml", SHORT);
    let mut child = Command::new(env!("CARGO_BIN_EXE_hsim"))
        .args(["run", sc.to_str().unwrap(), "--no-log"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Close the reading end before hsim prints its outcome.
    drop(child.stdout.take());
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    assert!(!err.contains("panicked"), "{err}");
    assert!(matches!(status.code(), Some(0) | Some(141)), "{status:?}");
}

#[test]
fn inspect_reads_back_the_outcome_and_the_jumps() {
    let d = tmpdir("inspect");
    let sc = write(&d, "short.toml", SHORT);
    let out = d.join("out");
    let o = hsim(&[
        "run",
        sc.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success());
    let run: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let log = out.join("short.mcap");
    let o = hsim(&["inspect", log.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["outcome"]["status"], run["outcome"]["status"]);
    let jumps = run["outcome"]["jumps"].as_object().unwrap();
    let total: u64 = jumps.values().map(|x| x.as_u64().unwrap()).sum();
    assert_eq!(v["outcome"]["jumps"], total.to_string());
    assert_eq!(v["events"].as_array().unwrap().len() as u64, total);
    assert!(v["scenario_toml"]
        .as_str()
        .unwrap()
        .contains("name = \"short\""));
    assert_eq!(v["scenario"]["name"], "short");
    let text = hsim(&["inspect", log.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&text.stdout).contains("D1a at t ="));
    // Not a log: a user error.
    let o = hsim(&["inspect", sc.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn plot_draws_a_deterministic_svg_from_logs_and_scenarios() {
    let d = tmpdir("plot");
    let a = write(&d, "short.toml", SHORT);
    let b = write(
        &d,
        "other.toml",
        &SHORT
            .replace("name = \"short\"", "name = \"other\"")
            .replace("k = 0.02", "k = 0.03"),
    );
    let out = d.join("out");
    assert!(
        hsim(&["run", a.to_str().unwrap(), "--out", out.to_str().unwrap()])
            .status
            .success()
    );
    let f1 = d.join("one.svg");
    let f2 = d.join("two.svg");
    for f in [&f1, &f2] {
        // From a log and from a scenario (run first), in one figure.
        let o = hsim(&[
            "plot",
            out.join("short.mcap").to_str().unwrap(),
            b.to_str().unwrap(),
            "-o",
            f.to_str().unwrap(),
            "--wedges",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let svg = std::fs::read_to_string(&f1).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("short") && svg.contains("other"));
    assert!(svg.contains("path in the plane") && svg.contains("sensor radius c"));
    assert!(
        svg.matches("<polyline").count() >= 8,
        "paths and panels drawn"
    );
    assert_eq!(
        std::fs::read(&f1).unwrap(),
        std::fs::read(&f2).unwrap(),
        "SVG not deterministic"
    );
    let o = hsim(&[
        "plot",
        d.join("missing.mcap").to_str().unwrap(),
        "-o",
        f1.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
}
