//! The scenario format, the log and sweeps, tested in-process through the `hsim` library.

mod common;

use common::{files_in, grid, rows_without_wall, scenarios, tmpdir, write, SHORT};
use hsim::runner::{run_scenario, RunOptions};
use hsim::sweep::{self, LimitResult, SweepEnd, SweepOptions};
use hsim::{runlog, scenario, Error};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

fn dir(tag: &str) -> PathBuf {
    tmpdir("lib", tag)
}

/// The (line, key, message) of a scenario that must be rejected.
fn rejected(text: &str) -> (usize, String, String) {
    match scenario::parse(Path::new("bad.toml"), text) {
        Err(Error::Invalid { at, message }) => {
            assert_eq!(at.file, Path::new("bad.toml"));
            (at.line, at.key, message)
        }
        Err(e) => panic!("not a scenario error: {e}"),
        Ok(_) => panic!("accepted:\n{text}"),
    }
}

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
fn every_shipped_scenario_is_valid_and_named_after_its_file() {
    for folder in [scenarios(), scenarios().join("thesis")] {
        let files: Vec<PathBuf> = files_in(&folder)
            .into_iter()
            .filter(|f| f.ends_with(".toml"))
            .map(|f| folder.join(f))
            .collect();
        let want = if folder.ends_with("thesis") { 50 } else { 17 };
        assert_eq!(files.len(), want, "{}", folder.display());
        for f in files {
            let sc = scenario::load(&f).unwrap_or_else(|e| panic!("{e}"));
            let stem = f.file_stem().unwrap().to_string_lossy();
            assert_eq!(sc.name, stem, "{}", f.display());
            // The resolved parameters round-trip through the log's JSON record.
            let json = serde_json::to_string(&sc.resolved).unwrap();
            let back: scenario::ScenarioFile = serde_json::from_str(&json).unwrap();
            assert_eq!(back.obstacles, sc.setting.obstacles);
            assert_eq!(back.signal, sc.setting.signal);
            assert_eq!(back.perturbation, sc.setting.perturbation);
        }
    }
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
    assert_eq!(log.parameters.obstacles, sc.setting.obstacles);
    assert_eq!(log.name(), "short");
    let topics: Vec<&str> = log.topics.keys().map(String::as_str).collect();
    assert_eq!(
        topics,
        [
            "/events",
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

/// A log as hsim wrote it before the Foxglove SDK (JSON schemas and messages), built with the
/// mcap crate from a new log's metadata.
fn json_log(path: &Path, from: &runlog::RunLog) {
    use std::collections::BTreeMap;
    let mut w = mcap::Writer::new(std::io::BufWriter::new(
        std::fs::File::create(path).unwrap(),
    ))
    .unwrap();
    let schema = w.add_schema("hsim.State", "jsonschema", b"{}").unwrap();
    let state = w
        .add_channel(schema, "/state", "json", &BTreeMap::new())
        .unwrap();
    let schema = w.add_schema("foxglove.Log", "jsonschema", b"{}").unwrap();
    let events = w
        .add_channel(schema, "/events", "json", &BTreeMap::new())
        .unwrap();
    let meta = |name: &str, m: &BTreeMap<String, String>| mcap::records::Metadata {
        name: name.into(),
        metadata: m.clone(),
    };
    w.write_metadata(&meta("scenario", &from.scenario)).unwrap();
    let mut seq = 0;
    let mut put = |w: &mut mcap::Writer<_>, channel_id, ns: u64, text: String| {
        seq += 1;
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: seq,
            log_time: ns,
            publish_time: ns,
        };
        w.write_to_known_channel(&header, text.as_bytes()).unwrap();
    };
    for (i, t) in [0.0, 0.5, 1.0].into_iter().enumerate() {
        let ns = (t * 1e9) as u64;
        let text = format!(
            r#"{{"timestamp":{{"sec":0,"nsec":{ns}}},"t":{t},"j":{i},"x":{t},"y":0.5,"heading":0.0,"q":1,"p":0,"r":-1,"c":0.1,"J":1.0,"J_q":1.0,"distance":2.5}}"#
        );
        put(&mut w, state, ns, text);
    }
    let text = r#"{"timestamp":{"sec":0,"nsec":500000000},"level":2,"message":"D1a at t = 0.5 s","name":"D1a","file":"short.toml","line":0}"#;
    put(&mut w, events, 500_000_000, text.to_string());
    w.write_metadata(&meta("outcome", &from.outcome)).unwrap();
    w.finish().unwrap();
}

#[test]
fn logs_of_earlier_versions_in_json_still_read_back() {
    let d = dir("jsonlog");
    let sc = scenario::parse(&d.join("short.toml"), SHORT).unwrap();
    let rep = run_scenario(&sc, RunOptions::logged(&d)).unwrap();
    let new = runlog::read(rep.log.as_ref().unwrap()).unwrap();
    let old_path = d.join("old.mcap");
    json_log(&old_path, &new);
    let old = runlog::read(&old_path).unwrap();
    assert_eq!(old.name(), "short");
    assert_eq!(old.parameters.obstacles, sc.setting.obstacles);
    let got: Vec<(f64, u64, f64)> = old.states.iter().map(|s| (s.t, s.j, s.x)).collect();
    assert_eq!(got, [(0.0, 0, 0.0), (0.5, 1, 0.5), (1.0, 2, 1.0)]);
    assert_eq!(old.events.len(), 1);
    assert_eq!((old.events[0].kind.as_str(), old.events[0].t), ("D1a", 0.5));
}

fn opts(out: &Path, threads: usize) -> SweepOptions {
    SweepOptions {
        out: out.to_path_buf(),
        dry_run: false,
        resume: false,
        shard: None,
        threads: Some(threads),
        scalar: false,
    }
}

fn run_sweep(path: &Path, o: &SweepOptions) -> Result<String, Error> {
    let mut out = Vec::new();
    let end = sweep::sweep(path, o, &AtomicBool::new(false), &mut out)?;
    assert_eq!(end, SweepEnd::Complete);
    Ok(String::from_utf8(out).unwrap())
}

#[test]
fn a_grid_runs_every_point_once_whatever_the_thread_count() {
    let d = dir("grid");
    let g = grid(&d, 80.0, 0.05, 2);
    let plan = run_sweep(
        &g,
        &SweepOptions {
            dry_run: true,
            ..opts(&d, 1)
        },
    )
    .unwrap();
    assert!(plan.starts_with("grid: 8 runs (8 in this shard)"), "{plan}");
    let mut outs = Vec::new();
    for t in [1, 2] {
        let out = d.join(format!("out{t}"));
        run_sweep(&g, &opts(&out, t)).unwrap();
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
    run_sweep(&g, &opts(&single, 2)).unwrap();
    let dirs: Vec<PathBuf> = (0..3)
        .map(|i| {
            let out = d.join(format!("shard{i}"));
            run_sweep(
                &g,
                &SweepOptions {
                    shard: Some(format!("{i}/3")),
                    ..opts(&out, 2)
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
    let printed = run_sweep(&p, &opts(&out, 2)).unwrap();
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

/// The sweep error of `text`: its file, line and key, and its message.
fn sweep_error(d: &Path, text: &str) -> (PathBuf, usize, String, String) {
    let p = write(d, "bad.toml", text);
    let e = run_sweep(&p, &opts(&d.join("out"), 1)).unwrap_err();
    let at = e
        .location()
        .unwrap_or_else(|| panic!("no location: {e}"))
        .clone();
    (at.file, at.line, at.key, e.to_string())
}

#[test]
fn sweep_errors_name_the_sweep_file_the_axis_and_the_value() {
    let d = dir("sweep-errors");
    let base = scenarios().join("pm_two_obstacles.toml");
    let b = base.display();
    // An axis value out of range: the axis's line in the sweep file, and the value.
    let (file, line, key, msg) = sweep_error(
        &d,
        &format!("base = \"{b}\"\n\n[[axis]]\nkey = \"sensor.eta\"\nvalues = [0.5, 1.5]\n"),
    );
    assert_eq!(
        (file, line, key.as_str()),
        (d.join("bad.toml"), 3, "sensor.eta"),
        "{msg}"
    );
    assert!(
        msg.contains("sensor.eta=1.5") && msg.contains("(0, 1)"),
        "{msg}"
    );
    // A fixed setting out of range: the line of its [set] entry.
    let (_, line, key, msg) = sweep_error(
        &d,
        &format!("base = \"{b}\"\n[set]\n\"sensor.eta\" = 2.0\n"),
    );
    assert_eq!((line, key.as_str()), (3, "sensor.eta"), "{msg}");
    // An axis without values, an index out of range, a missing base.
    let (_, _, key, _) = sweep_error(
        &d,
        &format!("base = \"{b}\"\n[[axis]]\nkey = \"controller.k\"\n"),
    );
    assert_eq!(key, "axis[0]");
    let (_, _, _, msg) = sweep_error(
        &d,
        &format!("base = \"{b}\"\n[[axis]]\nkey = \"obstacles[7].radius\"\nvalues = [0.1]\n"),
    );
    assert!(msg.contains("index 7 out of range"), "{msg}");
    let p = write(&d, "bad.toml", "base = \"nope.toml\"\n");
    let e = run_sweep(&p, &opts(&d.join("out"), 1)).unwrap_err();
    assert!(
        matches!(&e, Error::Read { path, .. } if path.ends_with("nope.toml")),
        "{e}"
    );
}

#[test]
fn the_map_has_one_scale_on_both_axes() {
    let d = dir("scale");
    // A large disc, so that a pixel is well under 1 % of its size.
    let text = "name = \"disc\"\nt_final = 1.0\n[vehicle]\nstart = [-1.5, 0.0]\n[[obstacles]]\ncenter = [1.5, 0.0]\nradius = 1.0\n[sensor]\nc0 = 0.5\n[barrier]\ndelta = 1.45\n";
    let sc = scenario::parse(&d.join("disc.toml"), text).unwrap();
    let log = run_scenario(&sc, RunOptions::logged(&d))
        .unwrap()
        .log
        .unwrap();
    let svg = d.join("disc.svg");
    let opts = plot_options();
    hsim::plot::plot(&[log], &svg, &opts, &d).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    // The obstacle is the filled polygon of 97 points (a circle); its width and height in pixels
    // are the pixels per metre on x and on y times its diameter.
    let disc = text
        .split("<polygon")
        .skip(1)
        .filter_map(|p| {
            let pts = p.split("points=\"").nth(1)?.split('"').next()?;
            let xy: Vec<(f64, f64)> = pts
                .split_whitespace()
                .filter_map(|q| q.split_once(','))
                .map(|(x, y)| (x.parse().unwrap(), y.parse().unwrap()))
                .collect();
            (xy.len() == 97).then_some(xy)
        })
        .next()
        .expect("the obstacle's disc");
    let span = |f: fn(&(f64, f64)) -> f64| {
        let v: Vec<f64> = disc.iter().map(f).collect();
        v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
    };
    let (w, h) = (span(|p| p.0), span(|p| p.1));
    assert!(w > 100.0, "disc only {w} px wide");
    assert!(
        (w / h - 1.0).abs() <= 0.01,
        "pixels per metre: x {w} / 2 m, y {h} / 2 m"
    );
}

#[test]
fn time_panels_show_the_action_every_jump_and_constants_as_constants() {
    let d = dir("panels");
    // DES past two obstacles settles within a second or two of a 120 s horizon.
    let sc = scenario::load(&scenarios().join("des_quadratic_two_obstacles.toml")).unwrap();
    let path = run_scenario(&sc, RunOptions::logged(&d))
        .unwrap()
        .log
        .unwrap();
    let log = hsim::runlog::read(&path).unwrap();
    let last_jump = log.events.iter().map(|e| e.t).fold(0.0, f64::max);
    let (t0, t1) = hsim::plot::time_window(hsim::plot::TimeRange::Auto, std::slice::from_ref(&log));
    assert_eq!(t0, 0.0);
    assert!(
        t1 > last_jump && t1 < 0.1 * sc.sim.t_final,
        "window ends at {t1}"
    );
    let full = hsim::plot::time_window(hsim::plot::TimeRange::Full, std::slice::from_ref(&log));
    assert_eq!(full.1, log.states.last().unwrap().t);
    let svg = d.join("panels.svg");
    let opts = plot_options();
    hsim::plot::plot(&[path], &svg, &opts, &d).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    // One legend entry per kind of jump, counting every jump of that kind.
    for kind in ["D1a", "D3"] {
        let n = log.events.iter().filter(|e| e.kind == kind).count();
        assert!(n > 0);
        assert!(text.contains(&format!("{kind} jump ({n})")), "{kind}: {n}");
    }
    // c never shrinks here: a constant panel, labelled as such, without decimal noise.
    assert!(text.contains("sensor radius c (constant: 0.1)"));
    assert!(!text.contains("0.0999") && !text.contains("0.1000"));
}

/// `hsim plot`'s defaults: no wedges, the run names as title, the automatic time range.
fn plot_options() -> hsim::plot::PlotOptions {
    hsim::plot::PlotOptions {
        wedges: false,
        title: None,
        t_range: hsim::plot::TimeRange::Auto,
    }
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
    assert_eq!(log.parameters.obstacles, sc.setting.obstacles);
    assert!(sc.setting.obstacles[0].moves() && !sc.setting.obstacles[1].moves());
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
            (at(0) - sc.setting.obstacles[0].position(t)).norm() < 1e-9,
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
                ..opts(&out, 2)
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
