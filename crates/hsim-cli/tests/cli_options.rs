//! Command-line options that are not a scenario: the worker thread count, refused the same way
//! as everything else (exit 2 naming the option).

mod common;

use common::{files_in, grid, hsim, tmpdir, write, SHORT};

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
