//! The `hsim` binary end to end, as a user meets it: outputs, exit codes, messages on standard
//! error, signals and determinism. What the library does is tested in-process, in the files
//! named after what they test.

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common;

use common::{files_in, grid, hsim, hsim_json, hsim_ok, hsim_refused, rows_without_wall};
use common::{spawn, write, SHORT};

fn tmpdir(tag: &str) -> PathBuf {
    common::tmpdir("cli", tag)
}

#[test]
fn run_writes_a_log_and_prints_the_outcome() {
    let d = tmpdir("run");
    let sc = write(&d, "short.toml", SHORT);
    let out = d.join("out");
    let runs = hsim_json(&[
        "run",
        sc.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(files_in(&out), vec!["short.mcap".to_string()]);
    let [v] = &runs[..] else { panic!("{runs:?}") };
    assert_eq!(v["name"], "short");
    assert!(v["outcome"]["jumps"]["d1a"].as_u64().unwrap() >= 1, "{v}");
    assert_eq!(v["outcome"]["termination"], "t_final");
    // The file is a complete MCAP: it starts and ends with the magic.
    let bytes = std::fs::read(out.join("short.mcap")).unwrap();
    assert_eq!(&bytes[..8], b"\x89MCAP0\r\n");
    assert_eq!(&bytes[bytes.len() - 8..], b"\x89MCAP0\r\n");
}

#[test]
fn same_scenarios_same_bytes_whatever_the_thread_count() {
    let d = tmpdir("det");
    let a = write(&d, "a.toml", SHORT);
    let b = write(
        &d,
        "b.toml",
        &SHORT
            .replace("name = \"short\"", "name = \"other\"")
            .replace("k = 0.02", "k = 0.03"),
    );
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let out = d.join(format!("out{threads}"));
        hsim_ok(&[
            "run",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            threads,
        ]);
        outputs.push((
            std::fs::read(out.join("short.mcap")).unwrap(),
            std::fs::read(out.join("other.mcap")).unwrap(),
        ));
    }
    assert!(
        outputs[0].0 == outputs[1].0,
        "short.mcap differs between 1 and 2 threads"
    );
    assert!(
        outputs[0].1 == outputs[1].1,
        "other.mcap differs between 1 and 2 threads"
    );
    assert!(outputs[0].0 != outputs[0].1);
}

#[test]
fn a_user_error_names_file_line_and_key_exits_2_and_writes_nothing() {
    let d = tmpdir("err");
    let sc = write(&d, "bad.toml", "t_final = 10.0\n[sensor]\neta = 1.5\n");
    let out = d.join("out");
    let err = hsim_refused(&["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(
        err.starts_with("error: ")
            && err.contains("bad.toml:3: key `sensor.eta`: must lie in (0, 1) (got 1.5)"),
        "{err}"
    );
    assert!(
        files_in(&out).is_empty(),
        "output written for a bad scenario"
    );
}

#[test]
fn toml_syntax_error_is_a_user_error() {
    let d = tmpdir("syntax");
    let sc = write(&d, "broken.toml", "t_final = 10.0\n[controller\n");
    let err = hsim_refused(&[
        "run",
        sc.to_str().unwrap(),
        "--out",
        d.join("out").to_str().unwrap(),
    ]);
    assert!(err.contains("broken.toml:2"), "{err}");
}

#[test]
fn one_bad_file_stops_every_run_before_anything_is_written() {
    let d = tmpdir("mixed");
    let good = write(&d, "good.toml", SHORT);
    let bad = write(&d, "bad.toml", "t_final = -1.0\n");
    let out = d.join("out");
    hsim_refused(&[
        "run",
        good.to_str().unwrap(),
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(files_in(&out).is_empty());
}

#[test]
fn missing_file_and_unwritable_output_are_user_errors() {
    let d = tmpdir("io");
    let err = hsim_refused(&["run", d.join("nope.toml").to_str().unwrap()]);
    assert!(err.contains("nope.toml"), "{err}");

    let sc = write(&d, "short.toml", SHORT);
    let blocker = write(&d, "not_a_dir", "");
    let err = hsim_refused(&[
        "run",
        sc.to_str().unwrap(),
        "--out",
        blocker.to_str().unwrap(),
    ]);
    assert!(
        err.contains("not_a_dir") && !err.contains("panicked"),
        "{err}"
    );
}

#[test]
fn duplicate_run_names_are_rejected() {
    let d = tmpdir("dup");
    let a = write(&d, "a.toml", SHORT);
    let b = write(&d, "b.toml", SHORT);
    let err = hsim_refused(&[
        "run",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        d.join("out").to_str().unwrap(),
    ]);
    assert!(err.contains("short"), "{err}");
}

#[test]
fn a_closed_stdout_pipe_is_not_a_panic() {
    use std::io::Read;
    let d = tmpdir("pipe");
    let sc = write(&d, "short.toml", SHORT);
    let mut child = Command::new(env!("CARGO_BIN_EXE_hsim"))
        .args(["run", sc.to_str().unwrap(), "--no-log"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Close the reading end before hsim prints its outcome.
    drop(child.stdout.take());
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    assert!(!err.contains("panicked"), "{err}");
    // The outcome is printed after the run, into the closed pipe: exit quietly, as after SIGPIPE.
    assert_eq!(status.code(), Some(141), "{status:?}");
    assert!(err.is_empty(), "{err}");
}

#[test]
fn inspect_reads_back_the_outcome_and_the_jumps() {
    let d = tmpdir("inspect");
    let sc = write(&d, "short.toml", SHORT);
    let out = d.join("out");
    let runs = hsim_json(&[
        "run",
        sc.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    let log = out.join("short.mcap");
    let inspected = hsim_json(&["inspect", log.to_str().unwrap(), "--json"]);
    let ([run], [v]) = (&runs[..], &inspected[..]) else {
        panic!("{runs:?}\n{inspected:?}")
    };
    assert_eq!(v["outcome"]["status"], run["outcome"]["status"]);
    let jumps = run["outcome"]["jumps"].as_object().unwrap();
    let total: u64 = jumps.values().map(|x| x.as_u64().unwrap()).sum();
    assert_eq!(v["outcome"]["jumps"], total.to_string());
    assert_eq!(v["events"].as_array().unwrap().len() as u64, total);
    assert!(v["scenario_toml"]
        .as_str()
        .unwrap()
        .contains("name = \"short\""));
    assert_eq!(v["scenario"]["name"], "short");
    let text = hsim_ok(&["inspect", log.to_str().unwrap()]);
    assert!(text.contains("D1a at t ="), "{text}");
    // Not a log: a user error that says so.
    let err = hsim_refused(&["inspect", sc.to_str().unwrap()]);
    assert!(err.contains("short.toml: not an hsim log"), "{err}");
}

#[test]
fn plot_draws_a_deterministic_svg_from_logs_and_scenarios() {
    let d = tmpdir("plot");
    let a = write(&d, "short.toml", SHORT);
    let b = write(
        &d,
        "other.toml",
        &SHORT
            .replace("name = \"short\"", "name = \"other\"")
            .replace("k = 0.02", "k = 0.03"),
    );
    let out = d.join("out");
    hsim_ok(&["run", a.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let f1 = d.join("one.svg");
    let f2 = d.join("two.svg");
    for f in [&f1, &f2] {
        // From a log and from a scenario (run first), in one figure.
        hsim_ok(&[
            "plot",
            out.join("short.mcap").to_str().unwrap(),
            b.to_str().unwrap(),
            "-o",
            f.to_str().unwrap(),
            "--wedges",
            "--out",
            out.to_str().unwrap(),
        ]);
    }
    let svg = std::fs::read_to_string(&f1).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("short") && svg.contains("other"));
    assert!(svg.contains("path in the plane") && svg.contains("sensor radius c"));
    assert!(
        svg.matches("<polyline").count() >= 8,
        "paths and panels drawn"
    );
    assert_eq!(
        std::fs::read(&f1).unwrap(),
        std::fs::read(&f2).unwrap(),
        "SVG not deterministic"
    );
    hsim_refused(&[
        "plot",
        d.join("missing.mcap").to_str().unwrap(),
        "-o",
        f1.to_str().unwrap(),
    ]);
}

/// Starts `hsim sweep` of `g` into `out` on one thread.
fn spawn_sweep(g: &std::path::Path, out: &std::path::Path) -> std::process::Child {
    let args = [
        "sweep",
        g.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "1",
    ];
    spawn(&args)
}

/// Sends `signal` to `child` once `ready` holds (or after two minutes).
fn signal_when(child: &std::process::Child, signal: &str, ready: impl Fn() -> bool) {
    let start = Instant::now();
    while !ready() && start.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let kill = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
}

#[test]
fn an_interrupted_run_exits_130_and_leaves_no_file() {
    for signal in ["-INT", "-TERM"] {
        let d = tmpdir(&format!("stop{signal}"));
        let sc = write(
            &d,
            "long.toml",
            &SHORT.replace("t_final = 30.0", "t_final = 5000.0"),
        );
        let out = d.join("out");
        let child = spawn(&["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        // Interrupt once the run has started writing its temporary log.
        signal_when(&child, signal, || !files_in(&out).is_empty());
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(130), "{signal}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("interrupted: runs short stopped"), "{err}");
        assert!(
            files_in(&out).is_empty(),
            "{signal}: {:?} left",
            files_in(&out)
        );
    }
}

#[test]
fn an_interrupted_sweep_keeps_its_rows_and_resumes() {
    let d = tmpdir("resume");
    // Runs of about a second each, so that the interrupt lands in the middle.
    let g = grid(&d, 1500.0, 0.004, 3);
    let out = d.join("out");
    let child = spawn_sweep(&g, &out);
    let jsonl = out.join("summary.jsonl");
    let rows = || {
        std::fs::read_to_string(&jsonl)
            .map(|t| t.lines().count())
            .unwrap_or(0)
    };
    signal_when(&child, "-INT", || rows() >= 2);
    let status = { child }.wait().unwrap();
    assert_eq!(status.code(), Some(130), "interrupted sweep exit code");
    let done = rows_without_wall(&out.join("summary.csv"));
    assert!(
        done.len() >= 2 && done.len() < 12,
        "{} rows after the interrupt",
        done.len()
    );
    // Every row on disk is complete and valid.
    for line in std::fs::read_to_string(&jsonl).unwrap().lines() {
        serde_json::from_str::<serde_json::Value>(line).expect("a complete row");
    }
    hsim_ok(&[
        "sweep",
        g.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--resume",
    ]);
    let resumed = rows_without_wall(&out.join("summary.csv"));
    assert_eq!(resumed.len(), 12);
    for r in &done {
        assert!(
            resumed.contains(r),
            "a row done before the interrupt was not kept: {r}"
        );
    }
    let fresh = d.join("fresh");
    hsim_ok(&[
        "sweep",
        g.to_str().unwrap(),
        "--out",
        fresh.to_str().unwrap(),
    ]);
    assert_eq!(resumed, rows_without_wall(&fresh.join("summary.csv")));
}

#[test]
fn a_bad_shard_is_a_usage_error() {
    let err = hsim_refused(&["sweep", "x.toml", "--shard", "3/3"]);
    assert!(err.contains("--shard: shard 3/3: need 0 <= i < N"), "{err}");
}

#[test]
fn a_sweep_stops_a_run_in_progress_on_sigterm() {
    let d = tmpdir("sweep-term");
    // One grid point of about 2 s of computing: the signal lands inside the run.
    let g = grid(&d, 5000.0, 0.004, 1);
    let out = d.join("out");
    let child = spawn_sweep(&g, &out);
    let csv = out.join("summary.csv");
    signal_when(&child, "-TERM", || csv.exists());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("rerun with --resume"), "{err}");
    // The stopped run left no row; the summary is whole (its header), nothing temporary left.
    let rows = rows_without_wall(&csv);
    assert!(rows.len() < 4, "{rows:?}");
    assert!(
        files_in(&out).iter().all(|f| !f.ends_with(".tmp")),
        "{:?}",
        files_in(&out)
    );
}

#[test]
fn a_stale_temporary_log_of_a_killed_run_is_removed_and_reported() {
    let d = tmpdir("stale");
    let sc = write(&d, "short.toml", SHORT);
    let out = d.join("out");
    std::fs::create_dir_all(&out).unwrap();
    write(&out, ".short.mcap.tmp", "left by a run killed with SIGKILL");
    let o = hsim(&["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains(".short.mcap.tmp, left by an earlier run of short that was killed"),
        "{err}"
    );
    assert_eq!(files_in(&out), vec!["short.mcap".to_string()]);
}

#[test]
fn an_unwritable_standard_error_is_not_a_panic() {
    let d = tmpdir("stderr-full");
    let sc = write(&d, "bad.toml", "t_final = -1.0\n");
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let status = Command::new(env!("CARGO_BIN_EXE_hsim"))
        .args(["run", sc.to_str().unwrap()])
        .stderr(Stdio::from(full))
        .status()
        .unwrap();
    // The error cannot be printed, but the exit code still says what happened (a panic is 101).
    assert_eq!(status.code(), Some(2));
}

#[test]
fn version_names_the_git_revision_it_was_built_from() {
    let out = hsim_ok(&["--version"]);
    let rev = env!("HSIM_GIT_REVISION");
    let want = if rev.is_empty() {
        format!(
            "hsim {} (git revision unknown)\n",
            env!("CARGO_PKG_VERSION")
        )
    } else {
        format!("hsim {} (git {rev})\n", env!("CARGO_PKG_VERSION"))
    };
    assert_eq!(out, want);
}

#[test]
fn completions_and_man_page_cover_every_subcommand() {
    let subcommands = [
        "run",
        "sweep",
        "merge",
        "plot",
        "inspect",
        "bench",
        "completions",
        "man",
    ];
    for shell in ["bash", "zsh", "fish"] {
        let text = hsim_ok(&["completions", shell]);
        for sub in subcommands {
            assert!(text.contains(sub), "{shell} completion lacks {sub}");
        }
        assert!(
            text.contains("t-range"),
            "{shell} completion lacks plot's options"
        );
    }
    let page = hsim_ok(&["man"]);
    assert!(
        page.starts_with(".ie") || page.contains(".TH hsim"),
        "{page}"
    );
    for sub in subcommands {
        assert!(page.contains(sub), "man page lacks {sub}");
    }
    // An unknown shell is a usage error.
    hsim_refused(&["completions", "tcsh"]);
}

#[test]
fn live_view_errors_are_user_errors() {
    let d = tmpdir("live");
    let sc = write(&d, "short.toml", SHORT);
    let out = d.join("out");
    // A port another program holds: exit 2, the port named, no log left.
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port().to_string();
    let args = [
        "run",
        "--live",
        "--port",
        &port,
        "--out",
        out.to_str().unwrap(),
    ];
    let err = hsim_refused(&[&args[..], &[sc.to_str().unwrap()]].concat());
    assert!(
        err.contains(&format!("cannot serve the live view on port {port}")),
        "{err}"
    );
    assert!(files_in(&out).is_empty(), "{:?}", files_in(&out));
    // One live view, one run.
    let other = write(&d, "other.toml", &SHORT.replace("\"short\"", "\"other\""));
    let err = hsim_refused(&[
        "run",
        "--live",
        sc.to_str().unwrap(),
        other.to_str().unwrap(),
    ]);
    assert!(err.contains("--live serves one run"), "{err}");
    // A speed must be a positive number; --speed needs --live.
    for bad in [["--live", "--speed", "0"], ["--live", "--speed", "-3"]] {
        hsim_refused(&[&["run"][..], &bad[..], &[sc.to_str().unwrap()]].concat());
    }
    hsim_refused(&["run", "--speed", "10", sc.to_str().unwrap()]);
}
