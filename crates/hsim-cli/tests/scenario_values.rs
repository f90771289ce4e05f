//! The values a scenario may hold: a value out of its range, an array of the wrong length, a
//! start or source inside an obstacle, a step that makes the integration meaningless, a name
//! that is not a file name, a key of the wrong type or given twice; each is refused at load time
//! naming its file, line and key (docs/scenario-format.md).

use crate::common;

use hsim::scenario;
use std::path::Path;

/// The (line, key, message) of a scenario that must be rejected.
fn rejected(text: &str) -> (usize, String, String) {
    common::refused_scenario("bad.toml", text)
}

/// `text` is rejected at `line` and `key` with a message containing `needle`.
fn expect(text: &str, line: usize, key: &str, needle: &str) {
    common::expect_refused("bad.toml", text, line, key, needle);
}

const OBSTACLE: &str = "[[obstacles]]\ncenter = [1.0, 0.0]\n";

#[test]
fn every_invalid_value_names_its_line_and_key() {
    let cases: &[(&str, usize, &str, &str)] = &[
        (
            "t_final = 10.0\n[controller]\nomega = 0.0\n",
            3,
            "controller.omega",
            "> 0",
        ),
        (
            "t_final = 10.0\n[[obstacles]]\ncenter = [1.0, 0.0]\nradius = -0.1\n",
            4,
            "obstacles[0].radius",
            "> 0",
        ),
        (
            "t_final = 10.0\n[[obstacles]]\nradius = 0.1\nmotion = { kind = \"path\", waypoints = [[1.0, 1.0]], speed = 0.1 }\n",
            4,
            "obstacles[0].motion.waypoints",
            "at least 2 points",
        ),
        (
            "t_final = 10.0\n[[obstacles]]\nmotion = { kind = \"orbit\", center = [1.0, 0.0], radius = 0.0, rate = 0.1 }\n",
            3,
            "obstacles[0].motion.radius",
            "> 0",
        ),
        (
            "t_final = 10.0\n[[obstacles]]\ncenter = [-0.5, 0.9]\nmotion = { kind = \"linear\", velocity = [0.0, 0.25], at = 1.0 }\n",
            1,
            "vehicle.start",
            "at t = 0",
        ),
        (
            "t_final = 10.0\n[dither]\nphase_noise = -1.0\n",
            3,
            "dither.phase_noise",
            ">= 0",
        ),
        (
            "t_final = 10.0\n[controller]\nkind = \"des\"\n[dither]\nphase_noise = 1.0\n",
            5,
            "dither.phase_noise",
            "DES has no dither",
        ),
        (
            "t_final = 10.0\n[dither]\nphase_noise = 1.0\n[sampling]\nrate = 20.0\n",
            3,
            "dither.phase_noise",
            "continuous time",
        ),
        (
            "t_final = 10.0\n[sensor]\neta = 1.5\n",
            3,
            "sensor.eta",
            "(0, 1)",
        ),
        (
            "t_final = 10.0\n[hysteresis]\nmu = 0.9\n",
            3,
            "hysteresis.mu",
            ">= 1",
        ),
        (
            "t_final = 10.0\n[hysteresis]\nmu = 1.05\nlambda = 0.09\n",
            4,
            "hysteresis.lambda",
            "mu - lambda",
        ),
        (
            "t_final = 10.0\n[integrator]\nstep = 0.0\n",
            3,
            "integrator.step",
            "> 0",
        ),
        (
            "t_final = 10.0\n[signal]\ntraget = [3.0, 0.0]\n",
            3,
            "signal.traget",
            "unknown field",
        ),
        (
            "t_final = 10.0\n[signal]\ntarget = \"far\"\n",
            3,
            "signal.target",
            "invalid type",
        ),
        (
            "t_final = 10.0\n[controller]\nomgea = 1.0\n",
            3,
            "controller.omgea",
            "unknown field `omgea`",
        ),
        (
            "t_final = 10.0\n[controller]\nc_g = 0.8\n",
            3,
            "controller.c_g",
            "does not apply",
        ),
        (
            "t_final = 10.0\n[controller]\nk = \"fast\"\n",
            3,
            "controller.k",
            "invalid type",
        ),
        (
            "t_final = 10.0\n[controller]\nq0 = 3\n",
            3,
            "controller.q0",
            "1 or 2",
        ),
        ("t_final = 10.0\nname = \"a/b\"\n", 2, "name", "file name"),
        (
            "t_final = 10.0\n[barrier]\ndelta = 0.1\n[[obstacles]]\ncenter = [1.0, 0.0]\n",
            3,
            "barrier.delta",
            "sqrt(2)",
        ),
    ];
    for (text, line, key, needle) in cases {
        let (l, k, m) = rejected(text);
        assert_eq!((l, k.as_str()), (*line, *key), "{text}: {m}");
        assert!(m.contains(needle), "{needle:?} not in {m:?}");
    }
}

#[test]
fn arrays_must_have_their_length() {
    let des = "[controller]\nkind = \"des\"\n";
    for (table, key, value, full) in [
        (
            "[vehicle]\n",
            "start",
            "[1.0, 0.0, 5.0, 1.0]",
            "vehicle.start",
        ),
        ("[signal]\n", "target", "[3.0]", "signal.target"),
        ("[[obstacles]]\n", "center", "[1.0]", "obstacles[0].center"),
        (
            "[perturbation]\n",
            "center",
            "[0.6, 0.0, 1.0, 2.0]",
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
fn the_old_window_key_still_names_the_shape() {
    let old = "t_final = 1.0\n[perturbation]\nwindow = \"box\"\n";
    let sc = scenario::parse(Path::new("old.toml"), old).unwrap();
    assert_eq!(
        sc.plane().unwrap().setting.perturbation.shape,
        controllers::Shape::Box
    );
    // Both names at once is one key given twice.
    let both = "t_final = 1.0\n[perturbation]\nwindow = \"box\"\nshape = \"line\"\n";
    expect(both, 2, "perturbation", "duplicate field `shape`");
}
