//! A bounded property test of the scenario and sweep loaders: shipped files mutated at random
//! (seeded, so every run tries the same cases) are either accepted or rejected with a scenario
//! error naming the file and a line; never a panic, an abort or a hang. Nothing is run.

mod common;

use common::{scenarios, tmpdir, write};
use hsim::{scenario, sweep, Error};
use hybrid_core::SplitMix64;
use std::path::Path;

/// Extreme and malformed values a user might type.
const VALUES: &[&str] = &[
    "0",
    "-1",
    "1e308",
    "-1e308",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "1e12",
    "194477",
    "\"x\"",
    "[]",
    "[1.0, 2.0, 3.0]",
    "[[0.0, 0.0]]",
    "true",
    "{}",
    "18446744073709551615",
    "9",
];

fn mutate(text: &str, rng: &mut SplitMix64) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let pick = |rng: &mut SplitMix64, n: usize| (rng.next_u64() % n.max(1) as u64) as usize;
    for _ in 0..1 + pick(rng, 3) {
        let i = pick(rng, lines.len());
        match pick(rng, 5) {
            // Replace a value.
            0 | 1 => {
                if let Some((k, _)) = lines[i].split_once('=') {
                    lines[i] = format!("{k}= {}", VALUES[pick(rng, VALUES.len())]);
                }
            }
            // Drop a line, or a character of it.
            2 => {
                lines.remove(i);
            }
            3 => {
                let l = &mut lines[i];
                if !l.is_empty() {
                    let at = pick(rng, l.len());
                    if l.is_char_boundary(at) && l.is_char_boundary(at + 1) {
                        l.remove(at);
                    }
                }
            }
            // Repeat a line elsewhere.
            _ => {
                let l = lines[i].clone();
                let at = pick(rng, lines.len());
                lines.insert(at, l);
            }
        }
        if lines.is_empty() {
            break;
        }
    }
    lines.join("\n")
}

fn check(result: Result<(), Error>, file: &Path, text: &str) {
    match result {
        Ok(()) => {}
        Err(Error::Invalid { at, .. }) => {
            assert_eq!(at.file, file, "{text}");
            assert!(at.line >= 1, "no line for:\n{text}");
        }
        Err(Error::SweepRun { source, .. }) => assert!(source.location().is_some(), "{text}"),
        Err(Error::Read { .. }) => {}
        Err(e) => panic!("unexpected error {e} for:\n{text}"),
    }
}

#[test]
fn mutated_scenarios_are_accepted_or_rejected_with_a_line() {
    let mut rng = SplitMix64::new(20261215);
    let files: Vec<_> = std::fs::read_dir(scenarios())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    let path = Path::new("mutated.toml");
    for case in 0..3000 {
        let text = std::fs::read_to_string(&files[case % files.len()]).unwrap();
        let bad = mutate(&text, &mut rng);
        let r = std::panic::catch_unwind(|| scenario::parse(path, &bad).map(|_| ()));
        check(
            r.unwrap_or_else(|_| panic!("panic for:\n{bad}")),
            path,
            &bad,
        );
    }
}

#[test]
fn mutated_sweeps_are_accepted_or_rejected_with_a_line() {
    let mut rng = SplitMix64::new(7);
    let d = tmpdir("fuzz", "sweeps");
    let base = scenarios().join("pm_one_obstacle.toml");
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sweeps");
    let texts: Vec<String> = [
        "ci_grid.toml",
        "ci_limit.toml",
        "pm_eps_limit_one_obstacle.toml",
    ]
    .iter()
    .map(|f| {
        let t = std::fs::read_to_string(dir.join(f)).unwrap();
        let b = t
            .lines()
            .find(|l| l.starts_with("base"))
            .unwrap()
            .to_string();
        t.replace(&b, &format!("base = \"{}\"", base.display()))
    })
    .collect();
    for case in 0..300 {
        let bad = mutate(&texts[case % texts.len()], &mut rng);
        let p = write(&d, "s.toml", &bad);
        let r = std::panic::catch_unwind(|| sweep::Sweep::load(&p).map(|_| ()));
        check(r.unwrap_or_else(|_| panic!("panic for:\n{bad}")), &p, &bad);
    }
}
