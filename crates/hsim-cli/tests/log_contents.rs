//! What a run's log holds (docs/log-format.md): its jumps, samples, topics and parameters as the
//! run had them, a moving obstacle where its motion puts it, and the same bytes for the same
//! seed.

use crate::common;

use common::{files_in, scenarios, tmpdir, write, SHORT};
use hsim::runner::{run_scenario, RunOptions};
use hsim::{runlog, scenario, Error};
use std::path::PathBuf;

fn dir(tag: &str) -> PathBuf {
    tmpdir("log-contents", tag)
}

#[test]
fn a_log_reads_back_what_the_run_did() {
    let d = dir("log");
    let sc = scenario::parse(&d.join("short.toml"), SHORT).unwrap();
    let rep = run_scenario(&sc, RunOptions::logged(&d)).unwrap();
    assert_eq!(files_in(&d), vec!["short.mcap".to_string()]);
    let log = runlog::read(rep.log.as_ref().unwrap()).unwrap();
    let o = &rep.outcome;
    assert_eq!(log.events.len() as u64, o.jumps.total());
    assert!(o.jumps.d1a >= 1, "{o:?}");
    assert_eq!(log.outcome["status"], o.status.as_str());
    assert_eq!(log.outcome["steps"], o.steps.to_string());
    assert_eq!(
        log.parameters.plane().unwrap().obstacles,
        sc.plane().unwrap().setting.obstacles
    );
    assert_eq!(log.name(), "short");
    let topics: Vec<&str> = log.topics.keys().map(String::as_str).collect();
    assert_eq!(
        topics,
        [
            "/events",
            "/field",
            "/state",
            "/tf",
            "/trajectory",
            "/vehicle",
            "/world"
        ]
    );
    // 100 samples per simulated second, plus the two samples of every jump, plus the ends.
    let states = log.topics["/state"];
    assert!(
        (3001..=3001 + 2 * o.jumps.total() + 1).contains(&states),
        "{states}"
    );
    assert_eq!(log.topics["/tf"], states);
    let first = log.states.first().unwrap();
    let last = log.states.last().unwrap();
    assert_eq!((first.t, first.j), (0.0, 0));
    assert_eq!((last.t, last.j), (30.0, o.jumps.total()));
    // Repeated times at jumps, hybrid time never decreasing.
    assert!(log
        .states
        .windows(2)
        .all(|w| w[1].t >= w[0].t && w[1].j >= w[0].j));
    // A file that is not a log is refused, not read as an empty one.
    let not = runlog::read(&write(&d, "x.mcap", "not an mcap file")).unwrap_err();
    assert!(matches!(not, Error::NotALog { .. }), "{not}");
}

/// A moving obstacle is redrawn on /world at every sample, where its motion puts it then, and
/// its motion reads back from the log's parameters.
#[test]
fn a_moving_obstacle_moves_on_world() {
    use prost::Message;
    let d = dir("moving");
    let text = r#"
name = "orbiting"
t_final = 5.0
[vehicle]
start = [-0.5, 0.5]
[[obstacles]]
radius = 0.1
motion = { kind = "orbit", center = [1.0, 0.0], radius = 0.5, rate = 0.4, phase = 1.0 }
[[obstacles]]
center = [2.0, 1.0]
[log]
rate = 10.0
"#;
    let sc = scenario::parse(&d.join("orbiting.toml"), text).unwrap();
    let rep = run_scenario(&sc, RunOptions::logged(&d)).unwrap();
    let path = rep.log.unwrap();
    let log = runlog::read(&path).unwrap();
    assert_eq!(
        log.parameters.plane().unwrap().obstacles,
        sc.plane().unwrap().setting.obstacles
    );
    assert!(
        sc.plane().unwrap().setting.obstacles[0].moves()
            && !sc.plane().unwrap().setting.obstacles[1].moves()
    );
    let bytes = std::fs::read(&path).unwrap();
    let mut worlds = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/world" {
            let u = foxglove::messages::SceneUpdate::decode(&m.data[..]).unwrap();
            worlds.push((m.log_time, u));
        }
    }
    // One at t = 0 and one per later sample time: 10 per second for 5 s.
    assert_eq!(worlds.len(), 51, "{}", worlds.len());
    for (ns, u) in &worlds {
        let t = *ns as f64 * 1e-9;
        let discs = &u.entities[0].cylinders;
        let at = |k: usize| {
            let p = discs[k].pose.as_ref().unwrap().position.as_ref().unwrap();
            controllers::Vec2::new(p.x, p.y)
        };
        assert!(
            (at(0) - sc.plane().unwrap().setting.obstacles[0].position(t)).norm() < 1e-9,
            "t = {t}"
        );
        assert_eq!(at(1), controllers::Vec2::new(2.0, 1.0));
    }
    let first = worlds[0].1.entities[0].cylinders[0];
    assert_ne!(first, worlds[50].1.entities[0].cylinders[0]);
}

/// The shipped TurtleBot scenario, logged: between any two logged samples the vehicle moved no
/// faster than 0.22 m/s (its turn rate is checked in the controllers' tests); the log's /events
/// hold the logic's
/// jumps only, not the controller's 20 samples a second; and the same seed gives the same log.
#[test]
fn a_logged_turtlebot_run_keeps_its_limits() {
    let d = dir("turtlebot");
    let mut text = std::fs::read_to_string(scenarios().join("nh_turtlebot.toml")).unwrap();
    text = text.replace("t_final = 1500.0", "t_final = 200.0");
    text = text.replace("j_noise = 0.0 ", "j_noise = 0.01 ");
    let sc = scenario::parse(&d.join("nh_turtlebot.toml"), &text).unwrap();
    let rep = run_scenario(&sc, RunOptions::logged(&d)).unwrap();
    let log = runlog::read(rep.log.as_ref().unwrap()).unwrap();
    assert_eq!(log.events.len() as u64, rep.outcome.jumps.total());
    assert!(rep.outcome.jumps.d1a >= 1, "{:?}", rep.outcome.jumps);
    let mut fastest = 0.0f64;
    for w in log.states.windows(2) {
        let dt = w[1].t - w[0].t;
        if dt > 1e-6 {
            fastest = fastest.max(((w[1].x - w[0].x).hypot(w[1].y - w[0].y)) / dt);
        }
    }
    assert!(
        fastest <= 0.22 * (1.0 + 1e-9) && fastest > 0.1,
        "{fastest} m/s"
    );
    // Reproducible by seed: the same scenario again, the same bytes.
    let again = dir("turtlebot-again");
    let rep2 = run_scenario(&sc, RunOptions::logged(&again)).unwrap();
    let bytes = |p: &Option<PathBuf>| std::fs::read(p.as_ref().unwrap()).unwrap();
    assert!(
        bytes(&rep.log) == bytes(&rep2.log),
        "same seed, different logs"
    );
}
