//! A sweep's rows: a run that diverged is a complete row of the summary, read back by resume,
//! merge and plot like any other.

use crate::common;

use common::{plot_options, rows_without_wall, run_sweep, sweep_options, tmpdir, write};
use hsim::sweep::{self, SweepOptions};
use std::path::{Path, PathBuf};

/// A base whose runs diverge within a few steps once epsilon > 0: the expression pushes x1 up
/// at 1 + x1^2, which leaves the doubles in about 1.6 ms at epsilon = 1000.
const DIVERGING: &str = r#"
t_final = 1.0
[perturbation]
shape = "expression"
s1 = "1 + x1 * x1"
s2 = "0"
"#;

/// A sweep over epsilon of the diverging base, with an optional second axis.
fn diverging_sweep(d: &Path, eps: &str, second: &str) -> PathBuf {
    write(d, "base.toml", DIVERGING);
    let text = format!(
        "name = \"div\"\nbase = \"base.toml\"\n[[axis]]\nkey = \"perturbation.epsilon\"\nvalues = [{eps}]\n{second}"
    );
    write(d, "div.toml", &text)
}

fn opts(out: &Path) -> SweepOptions {
    sweep_options(out, 1)
}

fn run(path: &Path, o: &SweepOptions) {
    run_sweep(path, o).unwrap();
}

fn plot(dir: &Path, scratch: &Path) -> String {
    let svg = scratch.join("sweep.svg");
    hsim::plot::plot(&[dir.to_path_buf()], &svg, &plot_options(), scratch).unwrap();
    std::fs::read_to_string(&svg).unwrap()
}

#[test]
fn a_diverged_run_is_a_complete_row_of_both_summaries() {
    let d = tmpdir("rows", "summaries");
    let out = d.join("out");
    run(&diverging_sweep(&d, "0.0, 1000.0, 2000.0", ""), &opts(&out));
    let jsonl = std::fs::read_to_string(out.join("summary.jsonl")).unwrap();
    let diverged: Vec<&str> = jsonl
        .lines()
        .filter(|l| l.contains("\"status\":\"diverged\""))
        .collect();
    assert_eq!(diverged.len(), 2, "{jsonl}");
    assert!(diverged
        .iter()
        .all(|l| l.contains("\"final_distance\":null")));
    let rows = sweep::read_rows(&out.join("summary.jsonl")).unwrap();
    assert_eq!(rows.len(), 3, "every row reads back: {rows:?}");
    let statuses: Vec<&str> = rows.iter().map(|r| r.status.as_str()).collect();
    assert_eq!(statuses, ["not_converged", "diverged", "diverged"]);
    // In the CSV, no final distance is an empty field, as a missing clearance is.
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(csv.matches(",diverged,false,,").count(), 2, "{csv}");
}

#[test]
fn resume_keeps_diverged_rows_and_does_not_run_them_again() {
    let d = tmpdir("rows", "resume");
    let out = d.join("out");
    let g = diverging_sweep(&d, "0.0, 1000.0, 2000.0", "");
    run(&g, &opts(&out));
    // Mark every row: a run done again would get its own wall time.
    let path = out.join("summary.jsonl");
    let marked = with_wall_seconds(&std::fs::read_to_string(&path).unwrap());
    std::fs::write(&path, marked).unwrap();
    run(
        &g,
        &SweepOptions {
            resume: true,
            ..opts(&out)
        },
    );
    let rows = sweep::read_rows(&path).unwrap();
    assert_eq!(rows.len(), 3);
    assert!(
        rows.iter().all(|r| r.wall_seconds == 1234.5),
        "runs done again: {rows:?}"
    );
}

/// Every row's `wall_seconds` set to 1234.5.
fn with_wall_seconds(jsonl: &str) -> String {
    jsonl
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            v["wall_seconds"] = serde_json::json!(1234.5);
            format!("{v}\n")
        })
        .collect()
}

#[test]
fn shards_with_diverged_runs_merge_into_the_single_machine_summary() {
    let d = tmpdir("rows", "merge");
    let g = diverging_sweep(&d, "0.0, 1000.0, 2000.0", "");
    let single = d.join("single");
    run(&g, &opts(&single));
    let dirs: Vec<PathBuf> = (0..2)
        .map(|i| {
            let out = d.join(format!("shard{i}"));
            let o = SweepOptions {
                shard: Some(format!("{i}/2")),
                ..opts(&out)
            };
            run(&g, &o);
            out
        })
        .collect();
    let merged = d.join("merged");
    sweep::merge(&g, &dirs, &merged, &mut Vec::new()).unwrap();
    assert_eq!(
        rows_without_wall(&merged.join("summary.csv")),
        rows_without_wall(&single.join("summary.csv"))
    );
}

#[test]
fn plot_draws_diverged_runs_as_diverged() {
    let d = tmpdir("rows", "plot");
    // One axis: a dot per run with a distance, a purple cross at the top for a diverged run.
    let some = d.join("some");
    run(
        &diverging_sweep(&d, "0.0, 1000.0, 2000.0", ""),
        &opts(&some),
    );
    let svg = plot(&some, &d);
    assert!(svg.contains("a cross at the top: no final distance, diverged"));
    assert_eq!(svg.matches("stroke=\"#9467BD\"").count(), 4, "two crosses");
    // Every run diverged: still a picture, not "no runs yet".
    let all = d.join("all");
    run(&diverging_sweep(&d, "1000.0, 2000.0", ""), &opts(&all));
    let svg = plot(&all, &d);
    assert_eq!(svg.matches("stroke=\"#9467BD\"").count(), 4, "two crosses");
    // Two axes: purple cells in the status map, grey ones in the distance map.
    let two = d.join("two");
    let second = "[[axis]]\nkey = \"outcome.tolerance\"\nvalues = [0.05, 0.1]\n";
    run(&diverging_sweep(&d, "0.0, 1000.0", second), &opts(&two));
    let svg = plot(&two, &d);
    assert!(svg.contains("purple diverged") && svg.contains("grey: none (diverged)"));
    assert_eq!(svg.matches("fill=\"#9467BD\"").count(), 2, "{svg}");
    assert_eq!(svg.matches("fill=\"#C8C8C8\"").count(), 2, "{svg}");
}
