//! `hsim sweep` and `hsim merge` end to end: grids, shards, merge, limit search, interrupt and
//! resume.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;

fn hsim(args: &[&str]) -> Output {
    common::hsim(args)
}

fn tmpdir(tag: &str) -> PathBuf {
    common::tmpdir("sweep", tag)
}

fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .canonicalize()
        .unwrap()
}

/// A grid of `n_eps` x 4 short two-obstacle runs, written to `dir`.
fn grid(dir: &Path, t_final: f64, k: f64, n_eps: usize) -> PathBuf {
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
    let p = dir.join("grid.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// Summary rows without the wall time, keyed for comparison.
fn rows_without_wall(csv: &Path) -> Vec<String> {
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

#[test]
fn a_grid_runs_every_point_once_whatever_the_thread_count() {
    let d = tmpdir("grid");
    let g = grid(&d, 80.0, 0.05, 2);
    let o = hsim(&["sweep", g.to_str().unwrap(), "--dry-run"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("8 runs"));
    let mut outs = Vec::new();
    for t in ["1", "2"] {
        let out = d.join(format!("out{t}"));
        let o = hsim(&[
            "sweep",
            g.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            t,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        outs.push(rows_without_wall(&out.join("summary.csv")));
    }
    assert_eq!(outs[0].len(), 8);
    assert_eq!(outs[0], outs[1], "summary depends on the thread count");
    assert!(
        outs[0].iter().all(|r| r.contains(",converged,true,")),
        "{:?}",
        outs[0]
    );
    let mut ids: Vec<&str> = outs[0]
        .iter()
        .map(|r| r.split(',').next().unwrap())
        .collect();
    ids.sort();
    ids.dedup();
    assert_eq!(ids.len(), 8);
}

#[test]
fn shards_merge_into_the_single_machine_summary() {
    let d = tmpdir("shards");
    let g = grid(&d, 80.0, 0.05, 3);
    let single = d.join("single");
    assert!(hsim(&[
        "sweep",
        g.to_str().unwrap(),
        "--out",
        single.to_str().unwrap()
    ])
    .status
    .success());
    let mut dirs = Vec::new();
    for i in 0..3 {
        let out = d.join(format!("shard{i}"));
        let o = hsim(&[
            "sweep",
            g.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--shard",
            &format!("{i}/3"),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        dirs.push(out);
    }
    // A missing shard: merge fails.
    let merged = d.join("merged");
    let o = hsim(&[
        "merge",
        g.to_str().unwrap(),
        dirs[0].to_str().unwrap(),
        dirs[1].to_str().unwrap(),
        "-o",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing"));
    // A shard given twice: merge fails.
    let o = hsim(&[
        "merge",
        g.to_str().unwrap(),
        dirs[0].to_str().unwrap(),
        dirs[0].to_str().unwrap(),
        dirs[1].to_str().unwrap(),
        dirs[2].to_str().unwrap(),
        "-o",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    // All three: the merged summary equals the single-machine one, row for row.
    let mut args = vec!["merge", g.to_str().unwrap()];
    args.extend(dirs.iter().map(|p| p.to_str().unwrap()));
    args.extend(["-o", merged.to_str().unwrap()]);
    let o = hsim(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        rows_without_wall(&merged.join("summary.csv")),
        rows_without_wall(&single.join("summary.csv"))
    );
}

#[test]
fn a_limit_search_brackets_the_largest_converging_value() {
    let d = tmpdir("limit");
    let text = format!(
        r#"
base = "{base}"
[set]
t_final = 60.0
"controller.k" = 0.05
[limit]
key = "perturbation.epsilon"
low = 0.0
high = 2.0
tolerance = 0.05
scan = 4
"#,
        base = scenarios().join("pm_one_obstacle.toml").display()
    );
    let p = d.join("limit.toml");
    std::fs::write(&p, text).unwrap();
    let out = d.join("out");
    let o = hsim(&["sweep", p.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let limits = std::fs::read_to_string(out.join("limits.jsonl")).unwrap();
    let v: serde_json::Value = serde_json::from_str(limits.lines().next().unwrap()).unwrap();
    assert_eq!(v["result"], "bracketed", "{v}");
    let (lo, hi) = (v["lower"].as_f64().unwrap(), v["upper"].as_f64().unwrap());
    assert!(lo < hi && hi - lo <= 0.05 + 1e-12, "{v}");
    assert_eq!(v["monotone"], true);
    // The summary holds every run of the search, and the bracket agrees with it: the lower end
    // converged, the upper end did not.
    let rows = std::fs::read_to_string(out.join("summary.jsonl")).unwrap();
    let rows: Vec<serde_json::Value> = rows
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len() as u64, v["runs"].as_u64().unwrap());
    let at = |x: f64| {
        rows.iter()
            .find(|r| r["values"][0].as_str().unwrap().parse::<f64>().unwrap() == x)
            .unwrap()["success"]
            .as_bool()
            .unwrap()
    };
    assert!(at(lo) && !at(hi));
}

#[test]
fn an_interrupted_sweep_keeps_its_rows_and_resumes() {
    let d = tmpdir("resume");
    // Runs of about a second each, so that the interrupt lands in the middle.
    let g = grid(&d, 1500.0, 0.004, 3);
    let out = d.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_hsim"))
        .args([
            "sweep",
            g.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "1",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let jsonl = out.join("summary.jsonl");
    let start = Instant::now();
    loop {
        let n = std::fs::read_to_string(&jsonl)
            .map(|t| t.lines().count())
            .unwrap_or(0);
        if n >= 2 || start.elapsed() > Duration::from_secs(120) {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "interrupted sweep exit code");
    let done = rows_without_wall(&out.join("summary.csv"));
    assert!(
        done.len() >= 2 && done.len() < 12,
        "{} rows after the interrupt",
        done.len()
    );
    // Every row on disk is complete and valid.
    for line in std::fs::read_to_string(&jsonl).unwrap().lines() {
        serde_json::from_str::<serde_json::Value>(line).expect("a complete row");
    }
    let o = hsim(&[
        "sweep",
        g.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--resume",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let resumed = rows_without_wall(&out.join("summary.csv"));
    assert_eq!(resumed.len(), 12);
    for r in &done {
        assert!(
            resumed.contains(r),
            "a row done before the interrupt was not kept: {r}"
        );
    }
    let fresh = d.join("fresh");
    assert!(hsim(&[
        "sweep",
        g.to_str().unwrap(),
        "--out",
        fresh.to_str().unwrap()
    ])
    .status
    .success());
    assert_eq!(resumed, rows_without_wall(&fresh.join("summary.csv")));
}

#[test]
fn sweep_errors_are_user_errors() {
    let d = tmpdir("errors");
    let base = scenarios().join("pm_two_obstacles.toml");
    for (text, needle) in [
        (
            format!(
                "base = \"{}\"\n[[axis]]\nkey = \"sensor.eta\"\nvalues = [0.5, 1.5]\n",
                base.display()
            ),
            "sensor.eta",
        ),
        (
            format!(
                "base = \"{}\"\n[[axis]]\nkey = \"controller.k\"\n",
                base.display()
            ),
            "values",
        ),
        ("base = \"nope.toml\"\n".to_string(), "nope.toml"),
        (
            format!(
                "base = \"{}\"\n[[axis]]\nkey = \"obstacles[7].radius\"\nvalues = [0.1]\n",
                base.display()
            ),
            "out of range",
        ),
    ] {
        let p = d.join("bad.toml");
        std::fs::write(&p, &text).unwrap();
        let o = hsim(&[
            "sweep",
            p.to_str().unwrap(),
            "--out",
            d.join("out").to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{text}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(needle) && !err.contains("panicked"),
            "{needle} not in {err}"
        );
    }
    let o = hsim(&["sweep", "x.toml", "--shard", "3/3"]);
    assert_eq!(o.status.code(), Some(2));
}
