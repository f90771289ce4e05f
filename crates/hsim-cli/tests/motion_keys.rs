//! The keys of an obstacle's `motion` (docs/scenario-format.md, `[[obstacles]]`): a bad value
//! ends `hsim run` with exit code 2 and names the key the file holds, with its line.

mod common;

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
