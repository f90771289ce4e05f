//! How big a sweep may be: points are computed one at a time and a shard computes only its
//! own, so `max_runs` may be raised far; what cannot fit in memory, or a search that could not
//! end, is refused before anything is allocated or run; a sweep's size is checked before it is
//! expanded.

use crate::common;

use common::{hsim, scenarios, tmpdir, write};
use hsim::{sweep, Error};
use std::path::{Path, PathBuf};

/// A grid of `n` x `n` points over two ranges of the two-obstacle base, `max_runs` raised to it.
fn square(d: &Path, n: u64) -> PathBuf {
    let text = format!(
        "base = \"{}\"\nmax_runs = {}\n[[axis]]\nkey = \"perturbation.epsilon\"\nlinspace = [0.0, 0.1, {n}]\n[[axis]]\nkey = \"controller.k\"\nlogspace = [0.001, 0.01, {n}]\n",
        scenarios().join("pm_two_obstacles.toml").display(),
        n * n
    );
    write(d, "square.toml", &text)
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn a_sweep_too_big_for_memory_is_refused_before_it_is_expanded() {
    let d = tmpdir("size", "refused");
    // 1e10 points: their summary rows alone would take terabytes.
    let g = square(&d, 100_000);
    let out = d.join("out");
    let g_arg = g.to_str().unwrap();
    let out_arg = out.to_str().unwrap();
    for extra in [&[][..], &["--dry-run"][..]] {
        let mut args = vec!["sweep", g_arg, "--out", out_arg];
        args.extend_from_slice(extra);
        let o = hsim(&args);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("square.toml:2: key `max_runs`: 10000000000 grid points"),
            "{err}"
        );
        assert!(err.contains("shards (--shard i/N)"), "{err}");
        assert!(!out.exists(), "nothing written");
    }
    // Merging it would hold every row at once: refused the same way.
    let e = sweep::merge(&g, &[], &out, &mut Vec::new()).unwrap_err();
    assert!(
        matches!(&e, Error::Invalid { at, .. } if at.key == "max_runs"),
        "{e}"
    );
}

#[test]
fn a_shard_computes_only_its_own_points() {
    let d = tmpdir("size", "shard");
    // 1e8 points; shard 0 of 10000 holds 10000 of them, and only those are built and checked.
    let g = square(&d, 10_000);
    let o = hsim(&[
        "sweep",
        g.to_str().unwrap(),
        "--shard",
        "0/10000",
        "--dry-run",
    ]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(
        out.starts_with("square: 100000000 runs (10000 in this shard)"),
        "{out}"
    );
    // Point 10000 is the second value of the first axis with the first of the second.
    assert!(
        out.contains(
            " point 10000: perturbation.epsilon=0.000010001000100010001;controller.k=0.0010000000000000002\n"
        ),
        "{out}"
    );
    assert!(out.contains("  ... 9995 more"), "{out}");
}

#[test]
fn run_ids_and_points_of_a_shard_are_those_of_the_whole_grid() {
    // The ids of shard 1 of 3 of the shipped CI grid, as every earlier hsim gave them.
    let g = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sweeps/ci_grid.toml");
    let o = hsim(&["sweep", g.to_str().unwrap(), "--shard", "1/3", "--dry-run"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let expected = "ci_grid: 8 runs (3 in this shard)
  run ba903d204ade53e6 point 1: perturbation.epsilon=0.0;vehicle.start=[-0.4, 0.47];controller.q0=2
  run 40496f19d93bc616 point 4: perturbation.epsilon=0.05;vehicle.start=[-0.4, 0.45];controller.q0=1
  run c81710457bc3bb78 point 7: perturbation.epsilon=0.05;vehicle.start=[-0.35, 0.42];controller.q0=2
";
    assert_eq!(text(&o.stdout), expected);
}

#[test]
fn a_limit_search_that_could_not_end_is_refused() {
    let d = tmpdir("size", "limit");
    let limit = |low: &str, high: &str, tolerance: &str| {
        let text = format!(
            "base = \"{}\"\n[limit]\nkey = \"perturbation.epsilon\"\nlow = {low}\nhigh = {high}\ntolerance = {tolerance}\n",
            scenarios().join("pm_one_obstacle.toml").display()
        );
        match sweep::Sweep::load(&write(&d, "limit.toml", &text)) {
            Err(Error::Invalid { at, message }) => (at.line, at.key, message),
            Err(e) => panic!("not a sweep error: {e}"),
            Ok(_) => panic!("accepted: {text}"),
        }
    };
    // Bisection cannot split [0, 2000] below the spacing of doubles near 2000: it never ended.
    let (line, key, message) = limit("0.0", "2000.0", "1e-300");
    assert_eq!((line, key.as_str()), (6, "limit.tolerance"), "{message}");
    assert!(
        message.contains("finer than doubles can split"),
        "{message}"
    );
    // The sum of two ends near the largest double is not a number.
    let (line, key, message) = limit("0.0", "1.7e308", "1e300");
    assert_eq!((line, key.as_str()), (2, "limit"), "{message}");
    assert!(message.contains("must lie within"), "{message}");
}

#[test]
fn sweeps_are_bounded_before_they_are_expanded() {
    let d = tmpdir("size", "bounded");
    let base = scenarios().join("pm_two_obstacles.toml");
    let load = |text: String| sweep::Sweep::load(&write(&d, "s.toml", &text));
    let huge = format!(
        "base = \"{}\"\n[[axis]]\nkey = \"perturbation.epsilon\"\nlinspace = [0, 1, 100000000]\n",
        base.display()
    );
    let four = format!(
        "base = \"{}\"\n[[axis]]\nkey = \"perturbation.epsilon\"\nlinspace = [0, 1, 3, 7]\n",
        base.display()
    );
    let e = load(four).unwrap_err();
    assert!(
        e.to_string().contains("a range is [start, stop, count]"),
        "{e}"
    );
    let e = load(huge).unwrap_err();
    assert!(
        e.to_string()
            .contains("s.toml:2: key `axis[0]`: 100000000 values"),
        "{e}"
    );
    let grid = |max: &str| {
        format!("base = \"{}\"\n{max}[[axis]]\nkey = \"perturbation.epsilon\"\nvalues = [0.0, 0.01, 0.02, 0.03]\n[[axis]]\nkey = \"controller.k\"\nvalues = [0.002, 0.004, 0.006, 0.008]\n", base.display())
    };
    let e = load(grid("max_runs = 10\n")).unwrap_err();
    assert!(
        e.to_string()
            .contains("16 grid points, more than max_runs = 10"),
        "{e}"
    );
    assert_eq!(load(grid("max_runs = 20\n")).unwrap().points().len(), 16);
}
