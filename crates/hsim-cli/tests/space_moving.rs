//! Moving spheres in scenario files in space (docs/scenario-format.md, "Scenarios in space";
//! docs/model.md §10.9): a `motion` read from a file is the library's [`Sphere::moving`], bad
//! motion keys are refused with their file, line and key, a sweep reaches them, and the log
//! redraws /world with each sphere where its motion puts it.

use crate::common;

use controllers::space::{
    Motion3, PointMass3Esc, PointMass3Params, Setting3, Signal3, SpaceController, Sphere, Vec3,
};
use controllers::Mode;
use hsim::runner::{run_scenario, RunOptions};
use hsim::scenario;
use prost::Message;
use std::path::Path;

/// The point mass from (-0.5, 0, 0) to the source (3, 0, 0) past a sphere that crosses its path
/// sideways at 2 mm/s, at (1, 0, 0) at t = 140 s (the library's test
/// `space_moving::passes_a_sphere_that_crosses_its_path`, to t = 200 s, past its detection).
/// The motion is on line 12.
const CROSSING: &str = "\
name = \"crossing\"
t_final = 200.0
[vehicle]
start = [-0.5, 0.0, 0.0]
[controller]
a_z = 0.01
[signal]
target = [3.0, 0.0, 0.0]
[[obstacles]]
center = [1.0, 0.0, 0.0]
radius = 0.1
motion = { kind = \"linear\", velocity = [0.0, 0.002, 0.0], at = 140.0 }
";

/// The motion of [`CROSSING`].
fn crossing() -> Motion3 {
    Motion3::Linear {
        velocity: Vec3::new(0.0, 0.002, 0.0),
        at: 140.0,
    }
}

/// [`CROSSING`] with its `motion` line replaced by `motion`.
fn with_motion(motion: &str) -> String {
    let line = CROSSING.lines().nth(11).unwrap();
    CROSSING.replace(line, motion)
}

#[test]
fn a_moving_sphere_from_a_file_is_the_librarys() {
    let sc = scenario::parse(Path::new("crossing.toml"), CROSSING).unwrap();
    let want = Sphere::moving(Vec3::new(1.0, 0.0, 0.0), 0.1, crossing());
    let ctrl = sc.space().unwrap().controller.point_mass().unwrap();
    assert_eq!(ctrl.setting.obstacles, [want]);
    // The library's controller built from its own types runs the same to the bit.
    let params = PointMass3Params {
        a_z: 0.01,
        ..Default::default()
    };
    let law = PointMass3Esc::new(params, &sc.sim.integrator).unwrap();
    let signal = Signal3::quadratic(Vec3::new(3.0, 0.0, 0.0));
    let setting = Setting3::new(signal, vec![want]);
    let lib = SpaceController::new(law, setting, Vec3::new(-0.5, 0.0, 0.0), Mode::Below).unwrap();
    let (o, _) = controllers::run(&lib, &sc.sim, &sc.outcome, &mut ()).unwrap();
    let r = run_scenario(&sc, RunOptions::QUIET).unwrap();
    assert_eq!(r.outcome, o);
    // Detected and jumped round within 200 s, as the library's test finds at t = 116 s.
    assert!(o.jumps.d1a >= 1 && o.min_clearance.unwrap() > 0.0, "{o:?}");
    // The same sphere standing still at its t = 0 place is another run.
    let still = CROSSING.replace("center = [1.0, 0.0, 0.0]", "center = [1.0, -0.28, 0.0]");
    let still = still.replace(CROSSING.lines().nth(11).unwrap(), "");
    let s = scenario::parse(Path::new("still.toml"), &still).unwrap();
    assert_ne!(run_scenario(&s, RunOptions::QUIET).unwrap().outcome, o);
    // An orbit places the sphere itself, at its centre's height.
    let orbit = with_motion(
        "motion = { kind = \"orbit\", center = [1.0, 0.5, 0.2], radius = 0.3, rate = 0.01 }",
    )
    .replace("center = [1.0, 0.0, 0.0]\n", "");
    let sc = scenario::parse(Path::new("orbit.toml"), &orbit).unwrap();
    let motion = Motion3::Orbit {
        center: Vec3::new(1.0, 0.5, 0.2),
        radius: 0.3,
        rate: 0.01,
        phase: 0.0,
    };
    let got = sc.space().unwrap().controller.setting().obstacles[0];
    assert_eq!(got, Sphere::moving(Vec3::zeros(), 0.1, motion));
    assert_eq!(got.center, Vec3::new(1.3, 0.5, 0.2));
}

fn expect(text: &str, line: usize, key: &str, needle: &str) {
    common::expect_refused("moving.toml", text, line, key, needle);
}

#[test]
fn bad_motion_keys_name_their_file_line_and_key() {
    let orbit = |r: &str| {
        let m = format!(
            "motion = {{ kind = \"orbit\", center = [1.0, 0.5, 0.0], radius = {r}, rate = 0.1 }}"
        );
        with_motion(&m).replace("center = [1.0, 0.0, 0.0]\n", "")
    };
    // Line 11 once the sphere's `center` is gone.
    expect(&orbit("0.0"), 11, "obstacles[0].motion.radius", "> 0");
    expect(&orbit("-0.5"), 11, "obstacles[0].motion.radius", "> 0");
    let unknown =
        with_motion("motion = { kind = \"linear\", velocity = [0.0, 0.1, 0.0], speed = 1.0 }");
    expect(&unknown, 12, "obstacles[0].motion.speed", "unknown field");
    let path = with_motion(
        "motion = { kind = \"path\", waypoints = [[1.0, 0.0], [1.0, 1.0]], speed = 0.1 }",
    );
    expect(&path, 12, "obstacles[0].motion.kind", "in the plane only");
    // Rising 2e8 m/s: beyond 1e9 m by t_final = 200 s.
    let away = with_motion("motion = { kind = \"linear\", velocity = [0.0, 0.0, 2e8] }");
    expect(&away, 12, "obstacles[0].motion", "1e9");
    // An orbit takes no `center` of its own; a sphere without a motion needs one.
    let both = orbit("0.3").replace("radius = 0.1", "center = [1.0, 0.0, 0.0]\nradius = 0.1");
    expect(&both, 10, "obstacles[0].center", "not given with an orbit");
    let none = CROSSING.replace("center = [1.0, 0.0, 0.0]\n", "");
    // At the sphere's table, whose header is line 9.
    expect(&none, 9, "obstacles[0].center", "missing");
    // A velocity of the plane in space.
    let flat = with_motion("motion = { kind = \"linear\", velocity = [0.0, 0.002] }");
    expect(
        &flat,
        12,
        "obstacles[0].motion.velocity",
        "has 2 coordinates",
    );
    // The binary exits 2 with the file, line and key.
    let dir = common::tmpdir("space-moving", "refused");
    let file = common::write(&dir, "moving.toml", &orbit("0.0"));
    let err = common::hsim_refused(&["run", "--no-log", file.to_str().unwrap()]);
    assert!(
        err.contains("moving.toml:11") && err.contains("obstacles[0].motion.radius"),
        "{err}"
    );
}

#[test]
fn a_sweep_reaches_the_motion_keys() {
    let sc = scenario::parse(Path::new("crossing.toml"), CROSSING).unwrap();
    let fast: toml::Value =
        toml::from_str::<toml::Table>("v = [0.0, 0.004, 0.0]").unwrap()["v"].clone();
    let s = sc.with_key("obstacles[0].motion.velocity", fast).unwrap();
    let got = s.space().unwrap().controller.setting().obstacles[0].motion;
    let want = Motion3::Linear {
        velocity: Vec3::new(0.0, 0.004, 0.0),
        at: 140.0,
    };
    assert_eq!(got, want);
    let e = sc
        .with_key("obstacles[0].motion.at", toml::Value::Float(f64::NAN))
        .unwrap_err();
    assert!(e.to_string().contains("obstacles[0].motion.at"), "{e}");
}

/// The /world messages of the log at `path`: (log time, each sphere's centre).
fn worlds(path: &Path) -> Vec<(u64, Vec<Vec3>)> {
    let bytes = std::fs::read(path).unwrap();
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/world" {
            let u = foxglove::messages::SceneUpdate::decode(&m.data[..]).unwrap();
            let at = |s: &foxglove::messages::SpherePrimitive| {
                let p = s.pose.as_ref().unwrap().position.as_ref().unwrap();
                Vec3::new(p.x, p.y, p.z)
            };
            // After the source's marker, the spheres in the scenario's order.
            out.push((
                m.log_time,
                u.entities[0].spheres[1..].iter().map(at).collect(),
            ));
        }
    }
    out
}

#[test]
fn a_moving_sphere_moves_on_world() {
    let dir = common::tmpdir("space-moving", "log");
    let text = format!(
        "{}[[obstacles]]\ncenter = [2.0, 1.0, 0.5]\nradius = 0.1\n[log]\nrate = 10.0\n",
        CROSSING.replace("t_final = 200.0", "t_final = 5.0")
    );
    let sc = scenario::parse(&dir.join("crossing.toml"), &text).unwrap();
    let r = run_scenario(&sc, RunOptions::logged(&dir)).unwrap();
    let w = worlds(r.log.as_ref().unwrap());
    // One at t = 0 and one per later sample time: 10 per second for 5 s.
    assert_eq!(w.len(), 51);
    let moving = Sphere::moving(Vec3::new(1.0, 0.0, 0.0), 0.1, crossing());
    for (ns, centres) in &w {
        let t = *ns as f64 * 1e-9;
        assert_eq!(centres[0], moving.center_at(t), "t = {t}");
        assert_eq!(centres[1], Vec3::new(2.0, 1.0, 0.5));
    }
    assert!((w[0].1[0] - Vec3::new(1.0, -0.28, 0.0)).norm() < 1e-12);
    assert_ne!(w[0].1[0], w[50].1[0]);
    // The spheres standing still: /world once.
    let still = text.replace(CROSSING.lines().nth(11).unwrap(), "");
    let sc = scenario::parse(&dir.join("still.toml"), &still).unwrap();
    let r = run_scenario(&sc, RunOptions::logged(&dir)).unwrap();
    assert_eq!(worlds(r.log.as_ref().unwrap()).len(), 1);
}
