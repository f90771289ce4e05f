//! Sweeps run in-process (docs/sweeps.md): a grid runs every point once whatever the thread
//! count, shards merge into the single machine's summary, and a limit search brackets the
//! largest converging value, in lockstep as in scalar runs.

use crate::common;

use common::{grid, plot_options, rows_without_wall, run_sweep, scenarios, sweep_options};
use common::{tmpdir, write};
use hsim::sweep::{self, LimitResult, SweepOptions};
use hsim::Error;
use std::path::PathBuf;

fn dir(tag: &str) -> PathBuf {
    tmpdir("sweep-runs", tag)
}

#[test]
fn a_grid_runs_every_point_once_whatever_the_thread_count() {
    let d = dir("grid");
    let g = grid(&d, 80.0, 0.05, 2);
    let plan = run_sweep(
        &g,
        &SweepOptions {
            dry_run: true,
            ..sweep_options(&d, 1)
        },
    )
    .unwrap();
    assert!(plan.starts_with("grid: 8 runs (8 in this shard)"), "{plan}");
    let mut outs = Vec::new();
    for t in [1, 2] {
        let out = d.join(format!("out{t}"));
        run_sweep(&g, &sweep_options(&out, t)).unwrap();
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
    // `hsim plot` of the folder: two axes (epsilon, and the zip of start and q0), so two heat
    // maps of 2 x 4 cells, one per run.
    let svg = d.join("grid.svg");
    let o = plot_options();
    hsim::plot::plot(&[d.join("out1")], &svg, &o, &d).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("status (green") && text.contains("vehicle.start, controller.q0"));
    // The status map's cells are all green (every run converged).
    assert_eq!(text.matches("fill=\"#2CA02C\"").count(), 8, "{text}");
}

#[test]
fn shards_merge_into_the_single_machine_summary() {
    let d = dir("shards");
    let g = grid(&d, 80.0, 0.05, 3);
    let single = d.join("single");
    run_sweep(&g, &sweep_options(&single, 2)).unwrap();
    let dirs: Vec<PathBuf> = (0..3)
        .map(|i| {
            let out = d.join(format!("shard{i}"));
            run_sweep(
                &g,
                &SweepOptions {
                    shard: Some(format!("{i}/3")),
                    ..sweep_options(&out, 2)
                },
            )
            .unwrap();
            out
        })
        .collect();
    let merged = d.join("merged");
    let merge = |dirs: &[PathBuf]| sweep::merge(&g, dirs, &merged, &mut Vec::new());
    let missing = merge(&dirs[..2]).unwrap_err();
    assert!(
        matches!(&missing, Error::Merge { reason, .. } if reason.contains("4 of 12 runs are missing")),
        "{missing}"
    );
    let twice = merge(&[
        dirs[0].clone(),
        dirs[0].clone(),
        dirs[1].clone(),
        dirs[2].clone(),
    ])
    .unwrap_err();
    assert!(
        matches!(&twice, Error::Merge { reason, .. } if reason.contains("more than once")),
        "{twice}"
    );
    merge(&dirs).unwrap();
    assert_eq!(
        rows_without_wall(&merged.join("summary.csv")),
        rows_without_wall(&single.join("summary.csv"))
    );
}

#[test]
fn a_limit_search_brackets_the_largest_converging_value() {
    let d = dir("limit");
    let text = format!(
        "base = \"{}\"\n[set]\nt_final = 60.0\n\"controller.k\" = 0.05\n[limit]\nkey = \"perturbation.epsilon\"\nlow = 0.0\nhigh = 2.0\ntolerance = 0.05\nscan = 4\n",
        scenarios().join("pm_one_obstacle.toml").display()
    );
    let p = write(&d, "limit.toml", &text);
    let out = d.join("out");
    let printed = run_sweep(&p, &sweep_options(&out, 2)).unwrap();
    assert!(
        printed.contains("limit at point 0 (): bracketed"),
        "{printed}"
    );
    let limits = std::fs::read_to_string(out.join("limits.jsonl")).unwrap();
    let v: sweep::LimitRow = serde_json::from_str(limits.lines().next().unwrap()).unwrap();
    assert_eq!(v.result, LimitResult::Bracketed, "{v:?}");
    let (lo, hi) = (v.lower.unwrap(), v.upper.unwrap());
    assert!(lo < hi && hi - lo <= 0.05 + 1e-12, "{v:?}");
    assert_eq!(v.monotone, Some(true));
    // The summary holds every run of the search, and the bracket agrees with it: the lower end
    // converged, the upper end did not.
    let rows = sweep::read_rows(&out.join("summary.jsonl")).unwrap();
    assert_eq!(rows.len(), v.runs);
    let at = |x: f64| {
        rows.iter()
            .find(|r| r.values[0].parse::<f64>().unwrap() == x)
            .unwrap()
            .success
    };
    assert!(at(lo) && !at(hi));
    // `hsim plot` of the folder draws the limit with its bracket.
    let svg = d.join("limit.svg");
    let o = plot_options();
    hsim::plot::plot(std::slice::from_ref(&out), &svg, &o, &d).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("limit of perturbation.epsilon") && text.contains("bar: the bracket"));
}

#[test]
fn a_limit_search_in_lockstep_is_the_scalar_search() {
    let d = dir("lockstep_limit");
    let text = format!(
        r#"
name = "lockstep_limit"
base = "{base}"
[set]
t_final = 60.0
"controller.k" = 0.05
[[axis]]
key = "vehicle.start"
values = [[-0.5, 0.1], [-0.5, 0.2], [-0.5, 0.0]]
[limit]
key = "perturbation.epsilon"
low = 0.0
high = 2.0
tolerance = 0.05
scan = 4
"#,
        base = scenarios().join("pm_one_obstacle.toml").display()
    );
    let s = write(&d, "limit.toml", &text);
    let mut limits = Vec::new();
    let mut rows = Vec::new();
    for (tag, scalar) in [("lockstep", false), ("scalar", true)] {
        let out = d.join(tag);
        let printed = run_sweep(
            &s,
            &SweepOptions {
                scalar,
                ..sweep_options(&out, 2)
            },
        )
        .unwrap();
        assert!(printed.contains("limit at point 0"), "{printed}");
        limits.push(std::fs::read_to_string(out.join("limits.csv")).unwrap());
        rows.push(rows_without_wall(&out.join("summary.csv")));
    }
    assert_eq!(limits[0], limits[1]);
    assert_eq!(rows[0], rows[1]);
    // Three points, each a scan of 4 and a bisection of at least 3 steps.
    assert!(rows[0].len() >= 3 * 7, "{}", rows[0].len());
}
