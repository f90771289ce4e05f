//! `hsim plot` of a sweep's folder on summaries it cannot draw as they are: rows that do not
//! match the header, swept values spanning more than the largest double, no limit results.
//! Each draws a whole picture or ends with exit code 2 and a clear message, leaving no SVG.

use crate::common;

use common::{tmpdir, write};
use hsim::sweep::{csv_header, LimitResult, LimitRow};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A summary row (JSON) of run `point` with swept `values` and a final distance.
fn row(point: usize, values: &[&str], final_distance: f64) -> String {
    let row = serde_json::json!({
        "run_id": format!("{point:016x}"), "point": point, "values": values,
        "status": "not_converged", "success": false, "final_distance": final_distance,
        "min_clearance": null, "first_arrival": null, "d1a": 0, "d1b": 0, "d2": 0, "d3": 0,
        "t_end": 1.0, "steps": 10, "wall_seconds": 0.0, "error": null
    });
    row.to_string()
}

/// A sweep's folder with the CSV header of `keys` and the JSON `rows`, as `hsim sweep` writes
/// them (the picture reads the keys from the header, the rows from the JSON lines).
fn folder(d: &Path, name: &str, keys: &[&str], rows: &[String]) -> PathBuf {
    let dir = d.join(name);
    std::fs::create_dir_all(&dir).unwrap();
    let keys: Vec<String> = keys.iter().map(|k| k.to_string()).collect();
    write(&dir, "summary.csv", &(csv_header(&keys) + "\n"));
    let jsonl: String = rows.iter().map(|r| format!("{r}\n")).collect();
    write(&dir, "summary.jsonl", &jsonl);
    dir
}

/// `hsim plot DIR -o DIR.svg`, killed (and failed) if it is still drawing after two minutes:
/// a picture takes well under a second.
fn plot(dir: &Path) -> (Output, PathBuf) {
    let svg = dir.with_extension("svg");
    let mut child = Command::new(env!("CARGO_BIN_EXE_hsim"))
        .arg("plot")
        .arg(dir)
        .arg("-o")
        .arg(&svg)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            child.kill().unwrap();
            panic!("hsim plot {} does not end", dir.display());
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    (child.wait_with_output().unwrap(), svg)
}

fn refused(dir: &Path, needle: &str) {
    let (o, svg) = plot(dir);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(needle), "{needle:?} not in {err}");
    assert!(!svg.exists(), "a refused picture leaves no SVG");
}

fn drawn(dir: &Path) -> String {
    let (o, svg) = plot(dir);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    std::fs::read_to_string(svg).unwrap()
}

#[test]
fn rows_with_fewer_values_than_the_header_are_refused() {
    let d = tmpdir("pictures", "short");
    let rows = [row(0, &["0.0", "1.0"], 0.5), row(1, &["0.1"], 0.5)];
    let dir = folder(&d, "grid", &["a", "b"], &rows);
    refused(
        &dir,
        "summary.jsonl:2: run 0000000000000001 has 1 swept values, the header of summary.csv names 2 (a, b)",
    );
    // A limit row with fewer values than the other axes.
    let rows = [row(0, &["0.0", "1.0"], 0.5)];
    let dir = folder(&d, "limit", &["a", "eps"], &rows);
    let limit = r#"{"point":0,"values":[],"result":"bracketed","lower":0.1,"upper":0.2,"monotone":null,"runs":3}"#;
    write(&dir, "limits.jsonl", &format!("{limit}\n"));
    refused(&dir, "limits.jsonl:1: 0 values of the other axes");
}

#[test]
fn swept_values_beyond_the_largest_double_span_are_drawn() {
    let d = tmpdir("pictures", "huge");
    for (name, values) in [
        ("up", ["0.0", "1.7e308"]),
        ("both", ["-1.7e308", "1.7e308"]),
    ] {
        let rows = [row(0, &[values[0]], 0.5), row(1, &[values[1]], 1e300)];
        let svg = drawn(&folder(&d, name, &["k"], &rows));
        assert!(svg.contains("k (in units of 1e9)"), "{svg}");
    }
    // Final distances up to the largest double, on the log scale.
    let rows = [row(0, &["0.0"], 1e-3), row(1, &["1.0"], 1.7e308)];
    let svg = drawn(&folder(&d, "far", &["k"], &rows));
    assert!(
        svg.contains("final distance to the source (m) (in units of 1e9)"),
        "{svg}"
    );
    // A limit search whose results reach the largest doubles.
    let rows = [row(0, &["0.0", "1.0"], 0.5)];
    let dir = folder(&d, "limit", &["k", "eps"], &rows);
    let limits: String = [(0, "0.0"), (1, "1.7e308")]
        .iter()
        .map(|&(point, v)| {
            let l = LimitRow {
                point,
                values: vec![v.to_string()],
                result: LimitResult::Bracketed,
                lower: Some(1.6e308),
                upper: Some(1.7e308),
                monotone: None,
                runs: 10,
            };
            serde_json::to_string(&l).unwrap() + "\n"
        })
        .collect();
    write(&dir, "limits.jsonl", &limits);
    let svg = drawn(&dir);
    assert!(svg.contains("limit of eps (in units of 1e9)"), "{svg}");
}

#[test]
fn an_empty_limits_file_is_nothing_to_draw() {
    let d = tmpdir("pictures", "empty");
    let dir = folder(&d, "limit", &["eps"], &[row(0, &["0.0"], 0.5)]);
    write(&dir, "limits.jsonl", "");
    refused(&dir, "limits.jsonl: no limit results, nothing to draw");
}
