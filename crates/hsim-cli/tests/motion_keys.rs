//! The keys of an obstacle's `motion` (docs/scenario-format.md, `[[obstacles]]`): a bad value
//! ends `hsim run` with exit code 2 and names the key the file holds, with its line.

use crate::common;

use common::{hsim, tmpdir, write};

/// `hsim run --no-log` on a scenario whose only obstacle is `entry` (its lines follow the
/// `[[obstacles]]` header, line 2): (exit code, stderr).
fn run(tag: &str, t_final: f64, entry: &str) -> (Option<i32>, String) {
    let dir = tmpdir("motion-keys", tag);
    let text = format!("t_final = {t_final}\n[[obstacles]]\n{entry}\n");
    let path = write(&dir, "bad.toml", &text);
    let out = hsim(&["run", "--no-log", path.to_str().unwrap()]);
    let _ = std::fs::remove_dir_all(&dir);
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Each (entry, line, key, words of the message) is refused with exit code 2 at that line and
/// key.
fn refused(tag: &str, t_final: f64, cases: &[(&str, usize, &str, &str)]) {
    for (i, (entry, line, key, needle)) in cases.iter().enumerate() {
        let (code, err) = run(&format!("{tag}{i}"), t_final, entry);
        let at = format!("bad.toml:{line}: key `{key}`:");
        assert_eq!(code, Some(2), "{entry}\n{err}");
        assert!(err.contains(&at), "{entry}\nwant {at:?} in\n{err}");
        assert!(err.contains(needle), "{entry}\nwant {needle:?} in\n{err}");
    }
}

const ORBIT: &str = "obstacles[0].motion";

#[test]
fn a_bad_orbit_or_path_value_names_its_own_key() {
    let orbit = |keys: &str| format!("motion = {{ kind = \"orbit\", {keys} }}");
    let path = |keys: &str| format!("motion = {{ kind = \"path\", {keys} }}");
    let cases = [
        (
            orbit("center = [2.0, 2.0], radius = 0.4, rate = nan"),
            "rate",
            "finite",
        ),
        (
            orbit("center = [2.0, 2.0], radius = 0.4, rate = inf"),
            "rate",
            "finite",
        ),
        (
            orbit("center = [2.0, 2.0], radius = 0.4, rate = 1e400"),
            "rate",
            "overflow",
        ),
        (
            orbit("center = [2.0, 2.0], radius = 0.4, rate = 1.0, phase = nan"),
            "phase",
            "finite",
        ),
        (
            orbit("center = [2.0, 2.0], radius = 0.4, rate = 1.0, phase = -inf"),
            "phase",
            "finite",
        ),
        (
            orbit("center = [2.0, 2.0], radius = inf, rate = 1.0"),
            "radius",
            "> 0",
        ),
        (
            orbit("center = [2.0, 2.0], radius = nan, rate = 1.0"),
            "radius",
            "> 0",
        ),
        (
            orbit("center = [2.0, 2.0], radius = 1e999, rate = 1.0"),
            "radius",
            "overflow",
        ),
        (
            orbit("center = [2.0, nan], radius = 0.4, rate = 1.0"),
            "center",
            "finite",
        ),
        (
            orbit("center = [1e400, 2.0], radius = 0.4, rate = 1.0"),
            "center",
            "overflow",
        ),
        (
            path("waypoints = [[1.0, 2.0], [inf, 2.0]], speed = 1.0"),
            "waypoints[1]",
            "finite",
        ),
        (
            path("waypoints = [[1.0, 2.0], [2.0, 2.0], [1e400, 2.0]], speed = 1.0"),
            "waypoints[2]",
            "overflow",
        ),
        (
            path("waypoints = [[nan, 2.0], [2.0, 2.0]], speed = 1.0"),
            "waypoints[0]",
            "finite",
        ),
        (
            path("waypoints = [[1.0, 2.0], [2.0, 2.0]], speed = nan"),
            "speed",
            ">= 0",
        ),
        (
            path("waypoints = [[1.0, 2.0], [2.0, 2.0]], speed = inf"),
            "speed",
            ">= 0",
        ),
        (
            path("waypoints = [[1.0, 2.0], [2.0, 2.0]], speed = 1e400"),
            "speed",
            "overflow",
        ),
        (
            path("waypoints = [[1.0, 2.0], [2.0, 2.0]], speed = 1.0, start = inf"),
            "start",
            "finite",
        ),
        (
            path("waypoints = [[1.0, 2.0], [2.0, 2.0]], speed = 1.0, start = nan"),
            "start",
            "finite",
        ),
    ];
    let cases: Vec<(String, String, &str)> = cases
        .iter()
        .map(|(e, k, n)| (e.clone(), format!("{ORBIT}.{k}"), *n))
        .collect();
    let cases: Vec<(&str, usize, &str, &str)> = cases
        .iter()
        .map(|(e, k, n)| (e.as_str(), 3, k.as_str(), *n))
        .collect();
    refused("value", 10.0, &cases);
}

#[test]
fn a_linear_motion_names_its_own_keys() {
    let c = "center = [1.0, 2.0]";
    refused(
        "linear",
        10.0,
        &[
            (
                &format!("motion = {{ kind = \"linear\", velocity = [nan, 0.0] }}\n{c}"),
                3,
                "obstacles[0].motion.velocity",
                "finite",
            ),
            (
                &format!("motion = {{ kind = \"linear\", velocity = [0.0, 1.0], at = inf }}\n{c}"),
                3,
                "obstacles[0].motion.at",
                "finite",
            ),
            (
                "motion = { kind = \"linear\", velocity = [0.0, 1.0] }\ncenter = [-inf, 2.0]",
                4,
                "obstacles[0].center",
                "finite",
            ),
        ],
    );
}

#[test]
fn a_static_motion_takes_no_keys() {
    refused(
        "static",
        10.0,
        &[
            (
                "center = [1.0, 2.0]\nmotion = { kind = \"static\", velocity = [1.0, 0.0] }",
                4,
                "obstacles[0].motion.velocity",
                "unknown field `velocity`",
            ),
            (
                "center = [1.0, 2.0]\nmotion = { kind = \"static\", foo = 1 }",
                4,
                "obstacles[0].motion.foo",
                "unknown field `foo`",
            ),
        ],
    );
    // Without other keys it is the obstacle standing still.
    let (code, err) = run(
        "static-ok",
        0.01,
        "center = [1.0, 2.0]\nmotion = { kind = \"static\" }",
    );
    assert_eq!(code, Some(0), "{err}");
}

#[test]
fn a_centre_that_leaves_the_computable_plane_is_refused() {
    let c = "center = [1.0, 2.0]";
    refused(
        "far",
        10.0,
        &[
            // Standing, or circling, beyond 1e9 m.
            ("center = [1e300, 2.0]", 3, "obstacles[0].center", "1e9"),
            (
                "motion = { kind = \"orbit\", center = [2.0, 2.0], radius = 1e300, rate = 1.0 }",
                3,
                "obstacles[0].motion.radius",
                "1e9",
            ),
            (
                "motion = { kind = \"orbit\", center = [-2e9, 2.0], radius = 0.4, rate = 1.0 }",
                3,
                "obstacles[0].motion.center",
                "1e9",
            ),
            (
                "motion = { kind = \"path\", waypoints = [[1.0, 2.0], [1e300, 2.0]], speed = 1.0 }",
                3,
                "obstacles[0].motion.waypoints[1]",
                "1e9",
            ),
            // Far away at t = 0 (-inf: the product overflows), or by the end of the run.
            (
                &format!(
                    "motion = {{ kind = \"linear\", velocity = [1e300, 0.0], at = 1e10 }}\n{c}"
                ),
                3,
                "obstacles[0].motion",
                "t = 0",
            ),
            (
                &format!(
                    "motion = {{ kind = \"linear\", velocity = [1.0, 0.0], at = 1e308 }}\n{c}"
                ),
                3,
                "obstacles[0].motion",
                "t = 0",
            ),
            (
                &format!("motion = {{ kind = \"linear\", velocity = [0.0, 2e8] }}\n{c}"),
                3,
                "obstacles[0].motion",
                "t = 10",
            ),
            // Angles and arc lengths that overflow within the run.
            (
                "motion = { kind = \"orbit\", center = [2.0, 2.0], radius = 0.4, rate = 1e308 }",
                3,
                "obstacles[0].motion.rate",
                "t = 10",
            ),
            (
                "motion = { kind = \"path\", waypoints = [[1.0, 2.0], [2.0, 2.0]], speed = 1e308 }",
                3,
                "obstacles[0].motion.speed",
                "t = 10",
            ),
        ],
    );
}
