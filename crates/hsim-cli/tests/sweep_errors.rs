//! A sweep file's errors name the sweep file, the line of the axis or setting, its key and the
//! value that is out of range; a missing base names the base.

use crate::common;

use common::{run_sweep, scenarios, sweep_options, tmpdir, write};
use hsim::Error;
use std::path::{Path, PathBuf};

fn dir(tag: &str) -> PathBuf {
    tmpdir("sweep-errors", tag)
}

/// The sweep error of `text`: its file, line and key, and its message.
fn sweep_error(d: &Path, text: &str) -> (PathBuf, usize, String, String) {
    let p = write(d, "bad.toml", text);
    let e = run_sweep(&p, &sweep_options(&d.join("out"), 1)).unwrap_err();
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
    let e = run_sweep(&p, &sweep_options(&d.join("out"), 1)).unwrap_err();
    assert!(
        matches!(&e, Error::Read { path, .. } if path.ends_with("nope.toml")),
        "{e}"
    );
}
