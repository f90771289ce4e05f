//! Command-line options and pages that are not a scenario: the worker thread count, the man
//! pages and help, refused or printed the same way as everything else (exit 2 naming the option,
//! 141 into a closed pipe).

use crate::common;

use common::{files_in, grid, hsim, tmpdir, write, SHORT};
use std::process::{Command, Stdio};

/// A count far beyond any machine's cores is refused at once, naming --threads, before a thread
/// starts or a file is written, by run and by sweep alike; the bound itself is taken.
#[test]
fn a_thread_count_far_beyond_the_machine_is_refused() {
    let d = tmpdir("options", "threads");
    let sc = write(&d, "short.toml", SHORT);
    let sweep = grid(&d, 1.0, 0.02, 1);
    let out = d.join("out");
    let max = hsim::progress::max_threads();
    for n in [max + 1, 100_000, usize::MAX] {
        let n = n.to_string();
        for (command, file) in [("run", &sc), ("sweep", &sweep)] {
            let file = file.to_str().unwrap();
            let o = hsim(&[
                command,
                file,
                "--threads",
                &n,
                "--out",
                out.to_str().unwrap(),
            ]);
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{command} --threads {n}: {err}");
            assert!(err.contains("--threads") && err.contains(&n), "{err}");
            assert!(
                !out.exists(),
                "{command} --threads {n}: {:?}",
                files_in(&out)
            );
        }
    }
    let o = hsim(&[
        "run",
        sc.to_str().unwrap(),
        "--no-log",
        "--threads",
        &max.to_string(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Every page the man page lists (hsim-run(1), ...) is one `hsim man` prints.
#[test]
fn every_listed_man_page_can_be_printed() {
    let o = hsim(&["man"]);
    assert_eq!(o.status.code(), Some(0));
    let page = String::from_utf8(o.stdout).unwrap();
    let listed: Vec<String> = page
        .lines()
        .filter_map(|l| {
            l.strip_prefix("hsim\\-")?
                .strip_suffix("(1)")
                .map(String::from)
        })
        .collect();
    assert!(listed.len() >= 8, "{listed:?}");
    for name in &listed {
        let o = hsim(&["man", name]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "hsim man {name}: {err}");
        let sub = String::from_utf8(o.stdout).unwrap();
        assert!(sub.contains(&format!(".TH hsim-{name} 1")), "{name}: {sub}");
    }
    let o = hsim(&["man", "run"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("\\-\\-speed"));
    // A page that is not listed: exit 2, the pages there are named.
    let o = hsim(&["man", "frobnicate"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("frobnicate") && err.contains("sweep"), "{err}");
}

/// Help and version into a pipe nobody reads end like any other output there: code 141, no
/// panic.
#[test]
fn help_into_a_closed_pipe_exits_141() {
    for args in [
        &["--help"][..],
        &["run", "--help"],
        &["help", "sweep"],
        &["--version"],
    ] {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let o = Command::new(env!("CARGO_BIN_EXE_hsim"))
            .args(args)
            .stdout(writer)
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(141), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    // Into a reader, unchanged: the help on standard output, code 0; a usage error on standard
    // error, code 2.
    let o = hsim(&["--help"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout).contains("Usage: hsim"));
    let o = hsim(&["run", "--frobnicate"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--frobnicate"));
}
