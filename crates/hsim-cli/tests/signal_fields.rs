//! The `[signal]` kinds of docs/scenario-format.md through `hsim run`: each field runs, the
//! expression of the quadratic gives the quadratic's outcome, a grid file is read beside its
//! scenario, and each bad value ends the run with exit code 2, its line and its key.

use crate::common;

use common::{hsim, tmpdir, write};
use std::path::Path;

/// A point mass to (3, 0) in 40 s under `signal` (the lines of the `[signal]` table, line 3
/// onwards).
fn scenario(signal: &str) -> String {
    format!("t_final = 40.0\n[signal]\n{signal}\n[vehicle]\nstart = [2.0, 0.5]\n")
}

/// `hsim run --no-log --json` on `text` saved as `dir/name`: (exit code, stdout, stderr).
fn run_in(dir: &Path, name: &str, text: &str) -> (Option<i32>, String, String) {
    let path = write(dir, name, text);
    let out = hsim(&["run", "--no-log", "--json", path.to_str().unwrap()]);
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The outcome's `key` in a `--json` report.
fn number(json: &str, key: &str) -> f64 {
    let v: serde_json::Value = serde_json::from_str(json).unwrap();
    v["outcome"][key].as_f64().unwrap_or(f64::NAN)
}

#[test]
fn the_expression_of_the_quadratic_gives_the_quadratic() {
    let dir = tmpdir("signal-fields", "expression");
    let (c1, q, e1) = run_in(&dir, "q.toml", &scenario("kind = \"quadratic\""));
    let expr = "kind = \"expression\"\nexpression = \"(x1 - 3)^2 + x2^2\"";
    let (c2, e, e2) = run_in(&dir, "e.toml", &scenario(expr));
    assert_eq!((c1, c2), (Some(0), Some(0)), "{e1}{e2}");
    let (dq, de) = (number(&q, "final_distance"), number(&e, "final_distance"));
    assert!(
        dq.is_finite() && (dq - de).abs() <= 1e-9,
        "{dq} against {de}"
    );
    assert_eq!(number(&q, "steps"), number(&e, "steps"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_field_runs_and_a_grid_file_is_read_beside_its_scenario() {
    let dir = tmpdir("signal-fields", "kinds");
    std::fs::create_dir_all(dir.join("fields")).unwrap();
    // J = |x - (3, 0)|^2 on a 0.25 m grid over [0, 5] x [-2, 2]: bicubic is exact on it.
    let rows: Vec<String> = (0..17)
        .map(|k| {
            let y = -2.0 + 0.25 * k as f64;
            let row: Vec<String> = (0..21)
                .map(|i| format!("{}", (0.25 * i as f64 - 3.0).powi(2) + y * y))
                .collect();
            row.join(", ")
        })
        .collect();
    write(
        &dir.join("fields"),
        "q.csv",
        &format!("# J\n{}\n", rows.join("\n")),
    );
    let grid = "kind = \"grid\"\nfile = \"fields/q.csv\"\nholds = \"signal\"\norigin = [0.0, \
                -2.0]\nspacing = [0.25, 0.25]\ntarget = [3.0, 0.0]";
    let kinds = [
        "kind = \"gaussian\"\namplitude = 9.0\nwidth = 2.0",
        "kind = \"mixture\"\n[[signal.peaks]]\ncenter = [3.0, 0.0]\namplitude = 9.0\nwidth = 2.0",
        "kind = \"plume\"\nrate = 30.0\nwind = { speed = 0.5, direction = 3.14159 }",
        grid,
        "kind = \"quadratic\"\nmotion = { kind = \"linear\", velocity = [0.0, 0.001] }",
    ];
    let (_, q, _) = run_in(&dir, "q.toml", &scenario("kind = \"quadratic\""));
    for (i, signal) in kinds.iter().enumerate() {
        let (code, out, err) = run_in(&dir, &format!("k{i}.toml"), &scenario(signal));
        assert_eq!(code, Some(0), "{signal}\n{err}");
        let d = number(&out, "final_distance");
        assert!(d.is_finite() && d < 1.2, "{signal}: final distance {d}");
        if signal.contains("grid") {
            // The grid holds the quadratic exactly: the run is the quadratic's to rounding.
            let dq = number(&q, "final_distance");
            assert!((d - dq).abs() < 1e-6, "grid {d} against quadratic {dq}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_signal_value_names_its_line_and_key() {
    let dir = tmpdir("signal-fields", "bad");
    write(
        &dir,
        "ragged.csv",
        "1, 2, 3, 4\n1, 2, 3, 4\n1, 2, 3\n1, 2, 3, 4\n",
    );
    let cases = [
        ("kind = \"gaussian\"\nwidth = -1.0", "signal.width", "> 0"),
        (
            "kind = \"quadratic\"\nwidth = 1.0",
            "signal",
            "does not apply",
        ),
        (
            "kind = \"expression\"\nexpression = \"x1 +* 2\"",
            "signal",
            "character",
        ),
        (
            "kind = \"expression\"\nexpression = \"ln(x1 - 2)\"",
            "signal.expression",
            "J = -inf",
        ),
        ("kind = \"mixture\"", "signal", "peaks"),
        (
            "kind = \"mixture\"\n[[signal.peaks]]\ncenter = [1.0, 1.0]\namplitude = 0.0",
            "signal.peaks[0].amplitude",
            "> 0",
        ),
        (
            "kind = \"plume\"\ndiffusivity = 0.0",
            "signal.diffusivity",
            "> 0",
        ),
        (
            "kind = \"plume\"\nwind = { speed = -1.0 }",
            "signal.wind.speed",
            "> 0",
        ),
        (
            "kind = \"grid\"\nfile = \"missing.csv\"\nspacing = [0.1, 0.1]",
            "signal",
            "cannot read",
        ),
        (
            "kind = \"grid\"\nfile = \"ragged.csv\"\nspacing = [0.1, 0.1]",
            "signal",
            "line 3",
        ),
        (
            "kind = \"grid\"\nvalues = [[1.0, 2.0], [1.0, 2.0]]\nspacing = [0.1, 0.1]",
            "signal",
            "at least 4",
        ),
        (
            "kind = \"quadratic\"\ntarget = [1.0, 1.0]\nmotion = { kind = \"orbit\", center = \
             [1.0, 1.0], radius = 1.0, rate = 0.1 }",
            "signal",
            "no `target`",
        ),
    ];
    for (i, (signal, key, needle)) in cases.iter().enumerate() {
        let (code, _, err) = run_in(&dir, &format!("bad{i}.toml"), &scenario(signal));
        assert_eq!(code, Some(2), "{signal}\n{err}");
        assert!(
            err.contains(&format!("key `{key}`")),
            "{signal}: want key {key} in\n{err}"
        );
        assert!(err.contains(needle), "{signal}: want {needle:?} in\n{err}");
        assert!(
            err.contains(&format!("bad{i}.toml:")),
            "{signal}: no line in\n{err}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
