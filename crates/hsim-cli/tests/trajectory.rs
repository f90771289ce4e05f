//! The sampled trajectory of a run (`RunOptions::trajectory`, `hsim::runlog::read_trajectory`)
//! and a scenario's key set by its dotted path (`Scenario::with_key`): what the Python package
//! gives its users.

use hsim::log::Trajectory;
use hsim::runlog;
use hsim::runner::{run_scenario, RunOptions};
use hsim::scenario;

use crate::common;

use common::{scenarios, tmpdir, SHORT};

/// The short two-obstacle run (jumps within its horizon), cut to `t_final` simulated seconds.
fn short(t_final: f64) -> scenario::Scenario {
    let sc = scenario::parse(&scenarios().join("short.toml"), SHORT).unwrap();
    sc.with_key("t_final", toml::Value::Float(t_final)).unwrap()
}

#[test]
fn a_runs_trajectory_is_its_log_read_back_with_or_without_the_log() {
    let sc = short(30.0);
    let d = tmpdir("trajectory", "read_back");
    let logged = RunOptions {
        trajectory: true,
        ..RunOptions::logged(&d)
    };
    let with_log = run_scenario(&sc, logged).unwrap();
    let traced = RunOptions {
        trajectory: true,
        ..RunOptions::QUIET
    };
    let without = run_scenario(&sc, traced).unwrap();
    let plain = run_scenario(&sc, RunOptions::QUIET).unwrap();
    assert!(plain.trajectory.is_none());
    assert_eq!(without.outcome, plain.outcome);
    assert_eq!(with_log.outcome, plain.outcome);
    let t = with_log.trajectory.unwrap();
    assert!(t.t.len() > 40 && t.t.len() == t.x.len() && t.x.len() == t.distance.len());
    assert!(!t.jumps.kind.is_empty(), "the run passes an obstacle");
    assert!(!t.extra.is_empty(), "the law's own states are columns too");
    let read = runlog::read_trajectory(&with_log.log.unwrap()).unwrap();
    same(read.trajectory.as_ref().unwrap(), &t);
    same(without.trajectory.as_ref().unwrap(), &t);
}

/// `a` and `b` hold the same columns, compared one by one (a failure names the column).
fn same(a: &Trajectory, b: &Trajectory) {
    assert_eq!(a.t, b.t, "t");
    assert_eq!(a.j, b.j, "j");
    assert_eq!(
        (&a.x, &a.y, &a.heading),
        (&b.x, &b.y, &b.heading),
        "x, y, heading"
    );
    assert_eq!(
        (&a.q, &a.p, &a.r, &a.c),
        (&b.q, &b.p, &b.r, &b.c),
        "q, p, r, c"
    );
    assert_eq!(a.signal, b.signal, "J");
    assert_eq!(a.localization, b.localization, "J_q");
    assert_eq!(a.distance, b.distance, "distance");
    let names = |t: &Trajectory| t.extra.iter().map(|e| e.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(a), names(b));
    for (ea, eb) in a.extra.iter().zip(&b.extra) {
        assert_eq!(ea.1, eb.1, "{}", ea.0);
    }
    assert_eq!(a.jumps, b.jumps);
}

#[test]
fn a_key_set_by_its_dotted_path_is_validated_as_a_file_is() {
    let sc = short(10.0);
    let eps = sc.with_key("perturbation.epsilon", toml::Value::Float(0.1));
    assert_eq!(
        eps.unwrap().plane().unwrap().resolved.perturbation.epsilon,
        0.1
    );
    let e = sc
        .with_key("sensor.eta", toml::Value::Float(1.5))
        .unwrap_err();
    let at = e.location().unwrap();
    assert_eq!(at.key, "sensor.eta");
    assert!(at.file.ends_with("short.toml"), "{e}");
    assert!(sc.with_key("a..b", toml::Value::Integer(1)).is_err());
    let moved = sc
        .with_key(
            "obstacles[1].center",
            toml::Value::try_from([1.5, 0.2]).unwrap(),
        )
        .unwrap();
    assert_eq!(moved.name, sc.name);
}
