//! Bad input, unbounded work and foreign or broken logs, one test per class: each ends in a
//! clear error naming file, line and key, or in a whole, honest result; never a panic, an
//! abort or a hang. (Signals are tested on the binary, in cli.rs.)

mod common;

use common::{scenarios, tmpdir, write, SHORT};
use hsim::runner::{run_scenario, RunOptions};
use hsim::{runlog, scenario, sweep, Error};
use std::path::{Path, PathBuf};

fn dir(tag: &str) -> PathBuf {
    tmpdir("hard", tag)
}

/// (line, key, message) of a rejected scenario.
fn rejected(text: &str) -> (usize, String, String) {
    match scenario::parse(Path::new("bad.toml"), text) {
        Err(Error::Invalid { at, message }) => (at.line, at.key, message),
        Err(e) => panic!("not a scenario error: {e}"),
        Ok(_) => panic!("accepted:\n{text}"),
    }
}

fn expect(text: &str, line: usize, key: &str, needle: &str) {
    let (l, k, m) = rejected(text);
    assert_eq!((l, k.as_str()), (line, key), "{text}\n{m}");
    assert!(m.contains(needle), "{needle:?} not in {m:?}");
}

const OBSTACLE: &str = "[[obstacles]]\ncenter = [1.0, 0.0]\n";

#[test]
fn arrays_must_have_their_length() {
    let des = "[controller]\nkind = \"des\"\n";
    for (table, key, value, full) in [
        ("[vehicle]\n", "start", "[1.0, 0.0, 5.0]", "vehicle.start"),
        ("[signal]\n", "target", "[3.0]", "signal.target"),
        (
            "[[obstacles]]\n",
            "center",
            "[1.0, 0.0, 0.0]",
            "obstacles[0].center",
        ),
        (
            "[perturbation]\n",
            "center",
            "[0.6, 0.0, 1.0]",
            "perturbation.center",
        ),
        (
            "[perturbation]\n",
            "half_width",
            "[0.15]",
            "perturbation.half_width",
        ),
        (
            des,
            "nav_center",
            "[0.0, 0.0, 0.0]",
            "controller.nav_center",
        ),
        (
            des,
            "data_points",
            "[[0.0, 1.0], [1.0, 2.0, 3.0]]",
            "controller.data_points",
        ),
    ] {
        let text = format!("t_final = 1.0\n{table}{key} = {value}\n");
        let (_, k, m) = rejected(&text);
        assert_eq!(k, full, "{text}");
        assert!(m.contains("[x, y] of 2 numbers"), "{m}");
    }
}

#[test]
fn geometry_errors_name_the_obstacle_and_the_distance() {
    let inside = format!("t_final = 1.0\n[vehicle]\nstart = [1.05, 0.0]\n{OBSTACLE}");
    expect(
        &inside,
        3,
        "vehicle.start",
        "lies inside or on obstacles[0] (centre [1, 0], radius 0.1): distance to its surface -0.05",
    );
    let on = format!("t_final = 1.0\n[vehicle]\nstart = [0.9, 0.0]\n{OBSTACLE}");
    expect(&on, 3, "vehicle.start", "inside or on obstacles[0]");
    let near = format!("t_final = 1.0\n[vehicle]\nstart = [0.85, 0.0]\n{OBSTACLE}");
    expect(
        &near,
        3,
        "vehicle.start",
        "within the sensor radius c0 of obstacles[0]",
    );
    let source = format!("t_final = 1.0\n[signal]\ntarget = [1.0, 0.05]\n{OBSTACLE}");
    expect(&source, 3, "signal.target", "inside or on obstacles[0]");
    let twice = format!("t_final = 1.0\n{OBSTACLE}{OBSTACLE}");
    expect(&twice, 4, "obstacles[1]", "the same disc as obstacles[0]");
    // Overlapping discs are allowed (docs/scenario-format.md).
    let overlap = format!("t_final = 1.0\n{OBSTACLE}[[obstacles]]\ncenter = [1.05, 0.0]\n");
    scenario::parse(Path::new("ok.toml"), &overlap).unwrap();
}

#[test]
fn delta_must_keep_the_box_inside_the_detection_circle() {
    let with = |delta: f64| format!("t_final = 1.0\n[barrier]\ndelta = {delta}\n{OBSTACLE}");
    expect(
        &with(0.25),
        3,
        "barrier.delta",
        "must be < c0 + the smallest obstacle radius (0.2",
    );
    expect(
        &with(0.1),
        3,
        "barrier.delta",
        "sqrt(2) times the largest obstacle radius",
    );
    scenario::parse(Path::new("ok.toml"), &with(0.19)).unwrap();
    // Without obstacles there is no box to reach.
    scenario::parse(
        Path::new("ok.toml"),
        "t_final = 1.0\n[barrier]\ndelta = 0.25\n",
    )
    .unwrap();
}

#[test]
fn a_step_that_makes_the_integration_meaningless_is_refused() {
    expect(
        "t_final = 10.0\n[integrator]\nstep = 1e6\n",
        3,
        "integrator.step",
        "longer than the horizon",
    );
    expect(
        "t_final = 10.0\n[integrator]\nstep = 0.003\n",
        3,
        "integrator.step",
        "steps per dither period",
    );
    expect(
        "t_final = 10.0\n[integrator]\nsteps_per_period = 2.0\n",
        3,
        "integrator.steps_per_period",
        "at least 4",
    );
}

#[test]
fn names_are_checked_at_load_time() {
    let long = format!("t_final = 1.0\nname = \"{}\"\n", "a".repeat(300));
    expect(&long, 2, "name", "300 characters long; at most 200");
}

#[test]
fn work_without_bounds_is_refused_with_an_estimate() {
    for (text, line, key) in [
        ("t_final = 1e12\n", 1, "t_final"),
        (
            "t_final = 10.0\n[integrator]\nstep = 1e-300\n",
            1,
            "t_final",
        ),
        ("t_final = 10.0\n[controller]\nomega = 1e9\n", 1, "t_final"),
    ] {
        let (l, k, m) = rejected(text);
        assert_eq!((l, k.as_str()), (line, key), "{text}");
        assert!(
            m.contains("integrator steps")
                && m.contains("MB")
                && m.contains("raise integrator.max_steps"),
            "{m}"
        );
    }
    expect(
        "t_final = 1.0\n[controller]\nkind = \"des\"\ngrid_size = 194477\n",
        4,
        "controller.grid_size",
        "at most 100000",
    );
    let many: String = (0..10_001)
        .map(|i| format!("[[obstacles]]\ncenter = [{i}.0, 50.0]\n"))
        .collect();
    expect(
        &format!("t_final = 1.0\n{many}"),
        2,
        "obstacles",
        "at most 10000",
    );
    expect(
        "t_final = 25000.0\n[log]\nrate = 1e9\n",
        3,
        "log.rate",
        "GB",
    );
    // Raising the limit is the user's choice.
    scenario::parse(
        Path::new("ok.toml"),
        "t_final = 1e12\n[integrator]\nmax_steps = 10000000000000000000\n[log]\nrate = 1e-6\n",
    )
    .unwrap();
}

#[test]
fn a_run_that_outgrows_its_step_limit_ends_with_an_honest_status() {
    // A stiff DES (gamma = 1e9): the adaptive step collapses; the cap ends the run.
    let text = "t_final = 10.0\n[controller]\nkind = \"des\"\ngamma = 1e9\n[integrator]\nmax_steps = 20000\n";
    let sc = scenario::parse(Path::new("stiff.toml"), text).unwrap();
    let o = run_scenario(&sc, RunOptions::QUIET).unwrap().outcome;
    assert_eq!(o.termination, hybrid_core::Termination::StepLimit, "{o:?}");
    assert_eq!(o.status, controllers::Status::Error);
    assert_eq!(o.steps, 20000);
}

#[test]
fn sweeps_are_bounded_before_they_are_expanded() {
    let d = dir("sweep");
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

#[test]
fn foreign_and_truncated_logs_are_not_read_as_empty_ones() {
    let d = dir("logs");
    // An MCAP file written by another program: no hsim metadata.
    let foreign = d.join("foreign.mcap");
    let mut w = mcap::Writer::new(std::io::BufWriter::new(
        std::fs::File::create(&foreign).unwrap(),
    ))
    .unwrap();
    w.finish().unwrap();
    drop(w);
    let e = runlog::read(&foreign).unwrap_err();
    assert!(
        matches!(&e, Error::NotALog { reason, .. } if reason == "no `scenario` metadata"),
        "{e}"
    );
    // A log cut short: the record it cuts is named.
    let sc = scenario::parse(&d.join("short.toml"), SHORT).unwrap();
    let log = run_scenario(&sc, RunOptions::logged(&d))
        .unwrap()
        .log
        .unwrap();
    let bytes = std::fs::read(&log).unwrap();
    let cut = write(&d, "cut.mcap", "");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let e = runlog::read(&cut).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("cut.mcap: damaged log: the Chunk record at byte")
            && text.contains("cut short"),
        "{text}"
    );
}

#[test]
fn huge_values_do_not_hang_a_plot() {
    let d = dir("plot");
    let sc = scenario::parse(&d.join("short.toml"), SHORT).unwrap();
    let path = run_scenario(&sc, RunOptions::logged(&d))
        .unwrap()
        .log
        .unwrap();
    let mut log = runlog::read(&path).unwrap();
    let n = log.states.len();
    for s in log.states.iter_mut().skip(n / 2) {
        s.x = 1e306;
        s.distance = f64::INFINITY;
    }
    let svg = d.join("huge.svg");
    hsim::plot::draw_logs(
        &[log],
        &svg,
        &hsim::plot::PlotOptions {
            wedges: false,
            title: None,
            t_range: hsim::plot::TimeRange::Auto,
        },
    )
    .unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("path in the plane") && !text.contains("1e306"));
}

#[test]
fn perturbation_expressions_are_parsed_and_checked_at_load_time() {
    let p = "t_final = 1.0\n[perturbation]\nepsilon = 0.1\nshape = \"expression\"\n";
    // A syntax error names the line, the key and the character.
    expect(
        &format!("{p}s1 = \"0\"\ns2 = \"x2 * (abs(x2) <= 0.05\"\n"),
        6,
        "perturbation.s2",
        "at character 22: expected ')'",
    );
    expect(
        &format!("{p}s1 = \"x3\"\ns2 = \"0\"\n"),
        5,
        "perturbation.s1",
        "unknown name 'x3'",
    );
    // Both are required with the expression shape, and only there.
    // (An absent key is reported at the line of its table.)
    expect(
        &format!("{p}s1 = \"0\"\n"),
        2,
        "perturbation.s2",
        "is required",
    );
    expect(
        "t_final = 1.0\n[perturbation]\ns1 = \"x1\"\n",
        3,
        "perturbation.s1",
        "only with shape",
    );
    // A well-formed one loads, and its value is the line shape's at every point.
    let ok = scenario::parse(
        Path::new("ok.toml"),
        &format!("{p}s1 = \"0\"\ns2 = \"x2 * (abs(x2) <= 0.05)\"\n"),
    )
    .unwrap();
    let e = ok
        .setting
        .perturbation
        .e(0.0, &controllers::Vec2::new(0.3, 0.04));
    assert!((e[1] - 0.004).abs() < 1e-15 && e[0] == 0.0, "{e:?}");
}

#[test]
fn the_old_window_key_still_names_the_shape() {
    let old = "t_final = 1.0\n[perturbation]\nwindow = \"box\"\n";
    let sc = scenario::parse(Path::new("old.toml"), old).unwrap();
    assert_eq!(sc.setting.perturbation.shape, controllers::Shape::Box);
    // Both names at once is one key given twice.
    let both = "t_final = 1.0\n[perturbation]\nwindow = \"box\"\nshape = \"line\"\n";
    expect(both, 2, "perturbation", "duplicate field `shape`");
}
