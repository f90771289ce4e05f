//! Scenarios in space (docs/scenario-format.md, "Scenarios in space"; docs/model.md §10):
//! three coordinates make a scenario in space, mixed coordinates and bad values are refused
//! with their file, line and key, a run logs its height and its spheres, the plane inside space
//! is the plane, and sweeps run over scenarios in space.

use crate::common;

use hsim::runlog::{self, Parameters};
use hsim::runner::{run_ensemble, run_scenario, Ensemble, RunOptions};
use hsim::scenario::{self, Dimension};
use std::path::Path;

/// A short run in space past the first lifted sphere of docs/model.md §10.6, with a fast
/// descent so that it meets it within the horizon.
const BASE: &str = "\
name = \"space\"
t_final = 30.0
[vehicle]
start = [-0.5, 0.5, 0.5]
[controller]
k = 0.02
[signal]
target = [3.0, 0.0, 0.0]
[[obstacles]]
center = [0.0, 0.428571428571, 0.428571428571]
radius = 0.1
";

/// The unicycle in space (docs/model.md §10.7) on the course of [`BASE`], its gains and
/// attitude written out.
const UNICYCLE: &str = "\
name = \"unicycle3\"
t_final = 20.0
[vehicle]
kind = \"unicycle\"
heading = 0.1
pitch = 0.05
start = [-0.5, 0.5, 0.5]
[controller]
speed = 0.05
[signal]
target = [3.0, 0.0, 0.0]
[[obstacles]]
center = [0.0, 0.428571428571, 0.428571428571]
radius = 0.1
";

fn expect(text: &str, line: usize, key: &str, needle: &str) {
    common::expect_refused("space.toml", text, line, key, needle);
}

#[test]
fn three_coordinates_make_a_scenario_in_space() {
    let sc = scenario::parse(Path::new("space.toml"), BASE).unwrap();
    let space = sc.space().expect("a scenario in space");
    assert!(sc.plane().is_none());
    assert_eq!(space.controller.start()[2], 0.5);
    assert_eq!(
        space.controller.point_mass().unwrap().law.params().a_z,
        0.01,
        "a_z defaults to a"
    );
    assert_eq!(space.controller.setting().obstacles.len(), 1);
    let table: toml::Table = toml::from_str(BASE).unwrap();
    assert_eq!(
        scenario::space::dimension(&table).unwrap(),
        Dimension::Space
    );
    // The resolved scenario records a_z with the plane's gains.
    let json: serde_json::Value = serde_json::from_str(&sc.resolved_json().unwrap()).unwrap();
    assert_eq!(json["controller"]["a_z"], 0.01);
    assert_eq!(json["controller"]["k"], 0.02);
}

#[test]
fn mixed_dimensions_name_the_later_key_and_its_line() {
    let two = BASE.replace("target = [3.0, 0.0, 0.0]", "target = [3.0, 0.0]");
    expect(
        &two,
        8,
        "signal.target",
        "has 2 coordinates but vehicle.start has 3",
    );
    let flat = BASE.replace(
        "center = [0.0, 0.428571428571, 0.428571428571]",
        "center = [0.0, 0.43]",
    );
    expect(&flat, 10, "obstacles[0].center", "has 2 coordinates");
    let tube = format!("{BASE}[perturbation]\ncenter = [0.6, 0.0]\n");
    expect(&tube, 13, "perturbation.center", "has 2 coordinates");
}

#[test]
fn bad_input_in_space_names_its_file_line_and_key() {
    let inside = BASE.replace("start = [-0.5, 0.5, 0.5]", "start = [0.0, 0.45, 0.45]");
    expect(
        &inside,
        4,
        "vehicle.start",
        "lies inside or on obstacles[0]",
    );
    let near = BASE.replace(
        "start = [-0.5, 0.5, 0.5]",
        "start = [0.0, 0.428571428571, 0.6]",
    );
    expect(&near, 4, "vehicle.start", "within the sensor radius c0");
    let source = BASE.replace(
        "target = [3.0, 0.0, 0.0]",
        "target = [0.0, 0.428571428571, 0.46]",
    );
    expect(
        &source,
        8,
        "signal.target",
        "lies inside or on obstacles[0]",
    );
    // delta below sqrt(2) b, and at or above (c0 + b) / sqrt(3/2) with range sensing.
    let low = format!("{BASE}[barrier]\ndelta = 0.14\n");
    expect(&low, 13, "barrier.delta", "must be >= sqrt(2)");
    let high = format!("{BASE}[barrier]\ndelta = 0.17\n");
    expect(
        &high,
        13,
        "barrier.delta",
        "must be < c0 + the smallest obstacle radius",
    );
    let a_z = BASE.replace("k = 0.02", "k = 0.02\na_z = -0.01");
    expect(&a_z, 7, "controller.a_z", ">= 0");
    let des = BASE.replace("k = 0.02", "kind = \"des\"");
    expect(&des, 6, "controller.kind", "hybrid_esc and smooth_esc");
    // The unicycle's gains are its own; the point mass has no attitude.
    let unicycle = BASE.replace("start = [", "kind = \"unicycle\"\nstart = [");
    expect(
        &unicycle,
        7,
        "controller.k",
        "does not apply to vehicle kind = \"unicycle\"",
    );
    let slow = UNICYCLE.replace("speed = 0.05", "speed = 0.0");
    expect(&slow, 9, "controller.speed", "> 0");
    let pitch = UNICYCLE.replace("pitch = 0.05", "pitch = nan");
    expect(&pitch, 6, "vehicle.pitch", "finite");
    let heading = BASE.replace("start = [", "heading = 0.3\nstart = [");
    expect(
        &heading,
        4,
        "vehicle.heading",
        "applies to vehicle kind = \"unicycle\"",
    );
    let width = BASE.replace(
        "target = [3.0, 0.0, 0.0]",
        "target = [3.0, 0.0, 0.0]\nwidth = 2.0",
    );
    expect(&width, 9, "signal.width", "gaussian");
    let dither = format!("{BASE}[dither]\nphase_noise = 0.1\n");
    expect(&dither, 12, "dither", "unknown field");
    let twice = format!(
        "{BASE}[[obstacles]]\ncenter = [0.0, 0.428571428571, 0.428571428571]\nradius = 0.1\n"
    );
    expect(&twice, 12, "obstacles[1]", "same sphere as obstacles[0]");
    // In the plane, a_z belongs to space.
    let plane = "t_final = 1.0\n[controller]\na_z = 0.01\n";
    common::expect_refused("plane.toml", plane, 3, "controller.a_z", "in space");
    let plane = "t_final = 1.0\n[vehicle]\nkind = \"unicycle\"\n[controller]\na_pitch = 0.5\n";
    common::expect_refused("plane.toml", plane, 6, "controller.a_pitch", "in space");
}

#[test]
fn a_run_in_space_logs_its_height_and_its_spheres() {
    let dir = common::tmpdir("space", "log");
    let sc = scenario::parse(&dir.join("space.toml"), BASE).unwrap();
    let opts = RunOptions {
        trajectory: true,
        ..RunOptions::logged(&dir)
    };
    let r = run_scenario(&sc, opts).unwrap();
    // The library's own run, without a log: the same outcome to the bit.
    let ctrl = sc.space().unwrap().controller.point_mass().unwrap();
    let (want, _) = controllers::run(ctrl, &sc.sim, &sc.outcome, &mut ()).unwrap();
    assert_eq!(r.outcome, want);
    let log = runlog::read_trajectory(r.log.as_ref().unwrap()).unwrap();
    let Parameters::Space(p) = &log.parameters else {
        panic!("the log's parameters are not in space");
    };
    assert_eq!(p.vehicle.start, [-0.5, 0.5, 0.5]);
    let traj = log.trajectory.as_ref().unwrap();
    assert_eq!(
        traj,
        r.trajectory.as_ref().unwrap(),
        "the log holds what the run sent"
    );
    assert_eq!(traj.z[0], 0.5);
    let names: Vec<&str> = traj.extra.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["xi_x", "xi_y", "xi_z"]);
    // The height moves under the vertical dither and descent, and stays off the plane.
    let (lo, hi) = traj
        .z
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), z| (a.min(*z), b.max(*z)));
    let last = *traj.z.last().unwrap();
    assert!(
        lo > 0.0 && hi < 0.6 && last < 0.45,
        "z in [{lo}, {hi}], last {last}"
    );
    // Every /state sample read back has the height the trajectory has.
    let full = runlog::read(r.log.as_ref().unwrap()).unwrap();
    assert_eq!(full.states.len(), traj.t.len());
    assert!(full.states.iter().zip(&traj.z).all(|(s, z)| s.z == *z));
    for topic in ["/world", "/vehicle", "/field", "/trajectory"] {
        assert_eq!(full.topics.get(topic).copied(), Some(1), "{topic}");
    }
    // The figure draws both projections.
    let svg = dir.join("space.svg");
    hsim::plot::draw_logs(&[full], &svg, &common::plot_options()).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("path from above (x-y)") && text.contains("path from the side (x-z)"));
}

/// The thesis's two obstacles in the plane, and the same in space at z = 0 with the vertical
/// channel off (a_z = 0).
fn plane_and_space(t_final: f64) -> (String, String) {
    let plane = format!(
        "t_final = {t_final}\n[vehicle]\nstart = [-0.3, 0.46]\n[controller]\nk = 0.02\n\
         [signal]\ntarget = [3.0, 0.0]\n\
         [[obstacles]]\ncenter = [0.0, 0.428571428571]\nradius = 0.1\n\
         [[obstacles]]\ncenter = [1.75, 0.178571428571]\nradius = 0.1\n"
    );
    let space = plane
        .replace("[-0.3, 0.46]", "[-0.3, 0.46, 0.0]")
        .replace("k = 0.02", "k = 0.02\na_z = 0.0")
        .replace("[3.0, 0.0]", "[3.0, 0.0, 0.0]")
        .replace("0.428571428571]", "0.428571428571, 0.0]")
        .replace("0.178571428571]", "0.178571428571, 0.0]");
    (plane, space)
}

#[test]
fn the_plane_inside_space_is_the_plane() {
    let (plane, space) = plane_and_space(40.0);
    let a = scenario::parse(Path::new("plane.toml"), &plane).unwrap();
    let b = scenario::parse(Path::new("space.toml"), &space).unwrap();
    assert!(a.plane().is_some() && b.space().is_some());
    let opts = RunOptions {
        trajectory: true,
        ..RunOptions::QUIET
    };
    let (ra, rb) = (
        run_scenario(&a, opts).unwrap(),
        run_scenario(&b, opts).unwrap(),
    );
    assert!(ra.outcome.jumps.total() > 0, "{:?}", ra.outcome);
    assert_eq!(ra.outcome, rb.outcome);
    let (ta, tb) = (ra.trajectory.unwrap(), rb.trajectory.unwrap());
    assert_eq!((&ta.t, &ta.x, &ta.y, &ta.q), (&tb.t, &tb.x, &tb.y, &tb.q));
    assert_eq!(ta.jumps, tb.jumps);
    assert!(tb.z.iter().all(|z| *z == 0.0));
}

#[test]
fn sweeps_run_over_scenarios_in_space() {
    let dir = common::tmpdir("space", "sweep");
    let base = common::write(&dir, "space.toml", BASE);
    let sweep = format!(
        "base = \"{}\"\n[set]\nt_final = 10.0\n[[axis]]\nkey = \"perturbation.epsilon\"\n\
         values = [0.0, 0.2]\n[[axis]]\nkey = \"vehicle.start\"\n\
         values = [[-0.5, 0.5, 0.5], [-0.5, 0.5, 0.4]]\n",
        base.display()
    );
    let path = common::write(&dir, "sweep.toml", &sweep);
    let out = dir.join("out");
    common::run_sweep(&path, &common::sweep_options(&out, 2)).unwrap();
    let rows = common::rows_without_wall(&out.join("summary.csv"));
    assert_eq!(rows.len(), 4);
    // Each row is the run of its scenario on its own.
    let sc = scenario::parse(&base, BASE).unwrap();
    let set = |k: &str, v: toml::Value, s: &scenario::Scenario| s.with_key(k, v).unwrap();
    let short = set("t_final", toml::Value::Float(10.0), &sc);
    let runs: Vec<_> = [0.0, 0.2]
        .iter()
        .map(|e| set("perturbation.epsilon", toml::Value::Float(*e), &short))
        .collect();
    let refs: Vec<&scenario::Scenario> = runs.iter().collect();
    let reports = run_ensemble(&refs, Ensemble::QUIET, |_, r| r.unwrap());
    for r in &reports {
        let d = format!("{}", r.outcome.final_distance);
        assert!(
            rows.iter().any(|row| row.contains(&d)),
            "no row has {d}: {rows:?}"
        );
    }
    // A point of two coordinates in a sweep over a scenario in space is refused with its key.
    let mixed = sweep.replace("[-0.5, 0.5, 0.4]", "[-0.5, 0.4]");
    let path = common::write(&dir, "mixed.toml", &mixed);
    let e = common::run_sweep(&path, &common::sweep_options(&dir.join("m"), 1)).unwrap_err();
    let m = e.to_string();
    assert!(
        m.contains("vehicle.start") && m.contains("has 2 coordinates"),
        "{m}"
    );
}

#[test]
fn lockstep_batches_in_space_give_each_run_on_its_own() {
    let sc = scenario::parse(Path::new("space.toml"), BASE).unwrap();
    let short = sc.with_key("t_final", toml::Value::Float(10.0)).unwrap();
    let runs: Vec<_> = [0.0, 0.05, 0.1, 0.2, 0.4]
        .iter()
        .map(|e| {
            let e = toml::Value::Float(*e);
            short.with_key("perturbation.epsilon", e).unwrap()
        })
        .collect();
    let refs: Vec<&scenario::Scenario> = runs.iter().collect();
    let outcomes = |scalar: bool| {
        let opts = Ensemble {
            scalar,
            ..Ensemble::QUIET
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        pool.install(|| run_ensemble(&refs, opts, |_, r| r.unwrap().outcome))
    };
    let (batched, single) = (outcomes(false), outcomes(true));
    assert_eq!(batched, single);
    assert!(batched.iter().all(|o| o.steps > 0));
}

/// The spread of `v`: its largest value less its least.
fn spread(v: &[f64]) -> f64 {
    let (lo, hi) = (v.iter()).fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(*x), b.max(*x)));
    hi - lo
}

#[test]
fn the_unicycle_in_space_logs_its_attitude() {
    let dir = common::tmpdir("space", "unicycle");
    let sc = scenario::parse(&dir.join("unicycle3.toml"), UNICYCLE).unwrap();
    let ctrl = sc
        .space()
        .unwrap()
        .controller
        .unicycle()
        .expect("the unicycle");
    assert_eq!(ctrl.law.params().speed, 0.05);
    // The resolved scenario records the attitude and every gain.
    let json: serde_json::Value = serde_json::from_str(&sc.resolved_json().unwrap()).unwrap();
    assert_eq!(json["vehicle"]["heading"], 0.1);
    assert_eq!(json["vehicle"]["pitch"], 0.05);
    assert_eq!(json["controller"]["a_pitch"], 1.0);
    assert_eq!(json["controller"]["omega"], 2000.0);
    let opts = RunOptions {
        trajectory: true,
        ..RunOptions::logged(&dir)
    };
    let r = run_scenario(&sc, opts).unwrap();
    let (want, _) = controllers::run(ctrl, &sc.sim, &sc.outcome, &mut ()).unwrap();
    assert_eq!(r.outcome, want, "the logged run is the library's");
    let traj = r.trajectory.as_ref().unwrap();
    let names: Vec<&str> = traj.extra.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["pitch", "nu"]);
    let pitch = &traj.extra[0].1;
    assert_eq!((traj.heading[0], pitch[0], traj.z[0]), (0.1, 0.05, 0.5));
    // The dithers swing both angles by about a radian; the vehicle leaves its start's height.
    assert!(spread(&traj.heading) > 1.0 && spread(pitch) > 1.0);
    assert!(spread(&traj.z) > 0.05, "z spread {}", spread(&traj.z));
    // The speed is constant: the path is 0.05 m/s times the time, at most.
    let n = traj.t.len() - 1;
    let moved = ((traj.x[n] - traj.x[0]).powi(2) + (traj.y[n] - traj.y[0]).powi(2)).sqrt();
    assert!(moved <= 0.05 * traj.t[n] + 1e-9, "moved {moved}");
    let log = runlog::read(r.log.as_ref().unwrap()).unwrap();
    let Parameters::Space(p) = &log.parameters else {
        panic!("the log's parameters are not in space");
    };
    assert_eq!(p.vehicle.pitch, Some(0.05));
    assert!(log.states.iter().zip(&traj.z).all(|(s, z)| s.z == *z));
}

#[test]
fn lockstep_batches_of_the_unicycle_in_space_give_each_run_on_its_own() {
    let sc = scenario::parse(Path::new("unicycle3.toml"), UNICYCLE).unwrap();
    let short = sc.with_key("t_final", toml::Value::Float(5.0)).unwrap();
    let runs: Vec<_> = [0.0, 0.1, 0.2, 0.3, 0.4]
        .iter()
        .map(|p| {
            short
                .with_key("vehicle.pitch", toml::Value::Float(*p))
                .unwrap()
        })
        .collect();
    let refs: Vec<&scenario::Scenario> = runs.iter().collect();
    let outcomes = |scalar: bool| {
        let opts = Ensemble {
            scalar,
            ..Ensemble::QUIET
        };
        run_ensemble(&refs, opts, |_, r| r.unwrap().outcome)
    };
    let (batched, single) = (outcomes(false), outcomes(true));
    assert_eq!(batched, single);
    let distances: Vec<f64> = batched.iter().map(|o| o.final_distance).collect();
    assert!(distances.windows(2).all(|w| w[0] != w[1]), "{distances:?}");
}

#[test]
fn a_sweep_in_space_draws_its_runs_in_one_view() {
    let dir = common::tmpdir("space", "ensemble");
    let base = common::write(&dir, "space.toml", BASE);
    let sweep = format!(
        "base = \"{}\"\n[set]\nt_final = 8.0\n[[axis]]\nkey = \"vehicle.start\"\n\
         values = [[-0.5, 0.5, 0.5], [-0.5, 0.5, 0.3], [-0.5, 0.5, 0.7]]\n",
        base.display()
    );
    let path = common::write(&dir, "sweep.toml", &sweep);
    let out = dir.join("out");
    let view = dir.join("all.mcap");
    let opts = hsim::sweep::SweepOptions {
        mcap_ensemble: Some(view.clone()),
        ..common::sweep_options(&out, 2)
    };
    common::run_sweep(&path, &opts).unwrap();
    let bytes = std::fs::read(&view).unwrap();
    let mut paths = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let u = <foxglove::messages::SceneUpdate as prost::Message>::decode(&m.data[..]).unwrap();
        let e = &u.entities[0];
        if m.channel.topic == "/world" {
            // The source and the sphere, as spheres; no discs.
            assert_eq!((e.spheres.len(), e.cylinders.len()), (2, 0));
            let s = e.spheres[1]
                .pose
                .as_ref()
                .unwrap()
                .position
                .as_ref()
                .unwrap();
            assert_eq!([s.x, s.y, s.z], [0.0, 0.428571428571, 0.428571428571]);
        } else {
            let line = &e.lines[0];
            paths.push(
                line.points
                    .iter()
                    .map(|p| [p.x, p.y, p.z])
                    .collect::<Vec<_>>(),
            );
        }
    }
    // Each path starts where its run does (the dither adds a to y at t = 0), at its height.
    let starts: Vec<[f64; 3]> = paths.iter().map(|p| p[0]).collect();
    assert_eq!(
        starts,
        [[-0.5, 0.51, 0.5], [-0.5, 0.51, 0.3], [-0.5, 0.51, 0.7]]
    );
    assert!(paths
        .iter()
        .all(|p| p.len() > 100 && p.iter().any(|q| q[2] != p[0][2])));
    let layout = std::fs::read_to_string(dir.join("all.layout.json")).unwrap();
    let layout: serde_json::Value = serde_json::from_str(&layout).unwrap();
    let camera = &layout["configById"]["3D!hsimensemble"]["cameraState"];
    assert_eq!(camera["perspective"], true);
}
