//! A bounded property test of the scenario and sweep loaders on shipped files mutated at random
//! (seeded, so every run tries the same cases). Where the mutation says what must happen, that
//! is checked: an invalid value is refused (exit code 2) naming the key it was written at, a
//! valid one is accepted. Every mutant, whatever it is, is accepted or refused with a scenario
//! error naming the file and a line; never a panic, an abort or a hang. Nothing is run.

use crate::common;

use common::{hsim, scenarios, tmpdir, write};
use hsim::{scenario, sweep, Error};
use hybrid_core::SplitMix64;
use std::path::{Path, PathBuf};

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

fn pick(rng: &mut SplitMix64, n: usize) -> usize {
    (rng.next_u64() % n.max(1) as u64) as usize
}

fn mutate(text: &str, rng: &mut SplitMix64) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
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

/// The shipped scenarios (top level).
fn shipped() -> Vec<PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(scenarios())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}

#[test]
fn mutated_scenarios_are_accepted_or_rejected_with_a_line() {
    let mut rng = SplitMix64::new(20261215);
    let files = shipped();
    let path = Path::new("mutated.toml");
    let mut tally = Tally::default();
    for case in 0..3000 {
        let text = std::fs::read_to_string(&files[case % files.len()]).unwrap();
        let bad = mutate(&text, &mut rng);
        let r = std::panic::catch_unwind(|| scenario::parse(path, &bad).map(|_| ()));
        let r = r.unwrap_or_else(|_| panic!("panic for:\n{bad}"));
        tally.count(&bad, &r);
        check(r, path, &bad);
    }
    tally.assert_refuses_some_valid_toml();
}

/// How many mutants were valid TOML, and how many of those the loader refused: a loader that
/// accepted every text that parses would refuse none of them.
#[derive(Default)]
struct Tally {
    toml: usize,
    refused: usize,
}

impl Tally {
    fn count<T>(&mut self, text: &str, r: &Result<T, Error>) {
        if text.parse::<toml::Table>().is_ok() {
            self.toml += 1;
            self.refused += usize::from(r.is_err());
        }
    }

    /// At least a tenth of the mutants that parse as TOML are refused (with the seeds above,
    /// more than half are).
    fn assert_refuses_some_valid_toml(&self) {
        eprintln!("{} of {} TOML mutants refused", self.refused, self.toml);
        assert!(
            self.toml > 100 && self.refused * 10 >= self.toml,
            "{} of {} mutants that parse as TOML were refused",
            self.refused,
            self.toml
        );
    }
}

/// What loading a mutant must give.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Expect<'a> {
    /// Accepted.
    Valid,
    /// Refused, naming exactly this key.
    Key(&'a str),
    /// Refused, naming this key or one inside it.
    Within(&'a str),
}

/// The kinds of TOML value, for telling a value of the wrong type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Number,
    Text,
    Bool,
    Array,
    Table,
    Other,
}

fn kind(v: &toml::Value) -> Kind {
    match v {
        toml::Value::Integer(_) | toml::Value::Float(_) => Kind::Number,
        toml::Value::String(_) => Kind::Text,
        toml::Value::Boolean(_) => Kind::Bool,
        toml::Value::Array(_) => Kind::Array,
        toml::Value::Table(_) => Kind::Table,
        toml::Value::Datetime(_) => Kind::Other,
    }
}

/// A TOML value written as text; None for text TOML cannot hold (an integer beyond i64).
fn value(text: &str) -> Option<toml::Value> {
    let t: toml::Table = toml::from_str(&format!("v = {text}")).ok()?;
    t.get("v").cloned()
}

/// The dotted key written on line `i` of `lines` (the table header in force, `[[name]]`
/// counted, and the key before '='), if the line sets one.
fn key_of_line(lines: &[String], i: usize) -> Option<String> {
    let (k, _) = lines[i].split_once('=')?;
    let k = k.trim().trim_matches('"');
    if lines[i].trim_start().starts_with(['#', '[']) || k.is_empty() || k.contains(' ') {
        return None;
    }
    let headers: Vec<&str> = lines[..i]
        .iter()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| l.starts_with('['))
        .collect();
    let name = |h: &str| h.trim_matches(|c| c == '[' || c == ']').trim().to_string();
    Some(match headers.last() {
        None => k.to_string(),
        Some(h) if h.starts_with("[[") => {
            let n = headers.iter().filter(|l| *l == h).count() - 1;
            format!("{}[{n}].{k}", name(h))
        }
        Some(h) => format!("{}.{k}", name(h)),
    })
}

/// The value at a dotted key of a parsed document.
fn at<'a>(doc: &'a toml::Table, key: &str) -> Option<&'a toml::Value> {
    let mut cur: Option<&toml::Value> = None;
    for seg in hsim::keys::parse(key)? {
        let next = match (seg, cur) {
            (hsim::keys::Seg::Key(k), None) => doc.get(&k),
            (hsim::keys::Seg::Key(k), Some(v)) => v.as_table()?.get(&k),
            (hsim::keys::Seg::Idx(i), Some(v)) => v.as_array()?.get(i),
            (hsim::keys::Seg::Idx(_), None) => None,
        };
        cur = Some(next?);
    }
    cur
}

/// Loads `text`; the mutant `what` must give `expect`. Returns the key named, if refused.
fn expect_load(text: &str, expect: Expect, what: &str) -> Option<String> {
    // Beside the shipped scenarios, so that a grid's relative `file` is found.
    let path = scenarios().join("mutant.toml");
    let path = path.as_path();
    let r = std::panic::catch_unwind(|| scenario::parse(path, text).map(|_| ()))
        .unwrap_or_else(|_| panic!("panic for {what}:\n{text}"));
    match (r, expect) {
        (Ok(()), Expect::Valid) => None,
        (Ok(()), _) => panic!("{what}: accepted, expected {expect:?}:\n{text}"),
        (Err(Error::Invalid { at, message }), _) => {
            assert_eq!(at.file, path);
            let lines = text.lines().count();
            assert!(
                at.line >= 1 && at.line <= lines.max(1),
                "{what}: line {}",
                at.line
            );
            let named = match expect {
                Expect::Valid => false,
                Expect::Key(k) => at.key == k,
                Expect::Within(k) => at.key == k || at.key.starts_with(&format!("{k}.")),
            };
            assert!(
                named,
                "{what}: refused at `{}` ({message}), expected {expect:?}:\n{text}",
                at.key
            );
            Some(at.key)
        }
        (Err(e), _) => panic!("{what}: not a scenario error: {e}"),
    }
}

#[test]
fn a_value_of_another_type_or_not_finite_is_refused_naming_its_key() {
    let mut rng = SplitMix64::new(32);
    let files = shipped();
    let (mut refused, mut tried) = (0, 0);
    for case in 0..3000 {
        let text = std::fs::read_to_string(&files[case % files.len()]).unwrap();
        let doc: toml::Table = toml::from_str(&text).unwrap();
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        let i = pick(&mut rng, lines.len());
        let Some(key) = key_of_line(&lines, i) else {
            continue;
        };
        let Some(old) = at(&doc, &key) else { continue };
        let new = VALUES[pick(&mut rng, VALUES.len())];
        // A number that is not one (NaN), or infinite where only max_step may be; a value of
        // another kind. Anything else may be valid (18446744073709551615 is a float to serde).
        let refuse = match value(new) {
            None => false,
            Some(v) => {
                let not_finite = kind(old) == Kind::Number
                    && matches!(v.as_float(), Some(f) if f.is_nan()
                        || (f.is_infinite() && key != "integrator.max_step"));
                not_finite || kind(&v) != kind(old)
            }
        };
        let expect = match refuse {
            true => Expect::Key(&key),
            false => Expect::Valid,
        };
        let k = lines[i].split_once('=').unwrap().0.to_string();
        lines[i] = format!("{k}= {new}");
        let mutant = lines.join("\n");
        tried += 1;
        if expect == Expect::Valid {
            // No claim either way: only that it is accepted or refused with a line.
            check(
                scenario::parse(Path::new("m.toml"), &mutant).map(|_| ()),
                Path::new("m.toml"),
                &mutant,
            );
            continue;
        }
        refused += 1;
        expect_load(&mutant, expect, &format!("{key} = {new}"));
    }
    assert!(refused > 1000 && tried > 1500, "{refused} of {tried}");
}

/// One change to a scenario: keys set (dotted) to values written as TOML.
struct Mutation {
    what: &'static str,
    set: &'static [(&'static str, &'static str)],
    expect: Expect<'static>,
}

const fn m(
    what: &'static str,
    set: &'static [(&'static str, &'static str)],
    expect: Expect<'static>,
) -> Mutation {
    Mutation { what, set, expect }
}

use Expect::{Key, Valid, Within};

/// The perturbation's expression shape (docs/model.md §5, (5.4)), for every law.
const EXPRESSIONS: &[Mutation] = &[
    m(
        "the line-holding signal as expressions",
        &[(
            "perturbation",
            r#"{ epsilon = 0.1, shape = "expression", s1 = "0", s2 = "x2 * (abs(x2) <= 0.05)" }"#,
        )],
        Valid,
    ),
    m(
        "expressions of t and x1",
        &[(
            "perturbation",
            r#"{ epsilon = 0.1, shape = "expression", s1 = "0.01 * sin(t)", s2 = "if(x1 > 0, -x2, 0)" }"#,
        )],
        Valid,
    ),
    m(
        "finite at the start, not finite later",
        &[(
            "perturbation",
            r#"{ epsilon = 0.1, shape = "expression", s1 = "sqrt(1000 - t)", s2 = "0" }"#,
        )],
        Valid,
    ),
    m(
        "a syntax error",
        &[(
            "perturbation",
            r#"{ epsilon = 0.1, shape = "expression", s1 = "1 +", s2 = "0" }"#,
        )],
        Key("perturbation.s1"),
    ),
    m(
        "an unknown name",
        &[(
            "perturbation",
            r#"{ epsilon = 0.1, shape = "expression", s1 = "0", s2 = "x3" }"#,
        )],
        Key("perturbation.s2"),
    ),
    m(
        "a constant that is infinite",
        &[(
            "perturbation",
            r#"{ epsilon = 0.1, shape = "expression", s1 = "0", s2 = "1/0" }"#,
        )],
        Key("perturbation.s2"),
    ),
    m(
        "a constant that is not a number",
        &[(
            "perturbation",
            r#"{ epsilon = 0.0, shape = "expression", s1 = "0/0", s2 = "0" }"#,
        )],
        Key("perturbation.s1"),
    ),
    m(
        "not finite at the start",
        &[(
            "perturbation",
            r#"{ epsilon = 0.1, shape = "expression", s1 = "ln(x1 - 100)", s2 = "0" }"#,
        )],
        Key("perturbation.s1"),
    ),
    m(
        "a number for an expression",
        &[(
            "perturbation",
            r#"{ epsilon = 0.1, shape = "expression", s1 = 5, s2 = "0" }"#,
        )],
        Key("perturbation.s1"),
    ),
    m(
        "s1 missing",
        &[(
            "perturbation",
            r#"{ epsilon = 0.1, shape = "expression", s2 = "0" }"#,
        )],
        Key("perturbation.s1"),
    ),
    m(
        "an expression without the expression shape",
        &[(
            "perturbation",
            r#"{ epsilon = 0.1, shape = "line", s2 = "0" }"#,
        )],
        Key("perturbation.s2"),
    ),
];

/// Moving obstacles (docs/model.md §2.1): one obstacle that moves, far from every start.
const MOTIONS: &[Mutation] = &[
    m(
        "linear",
        &[(
            "obstacles",
            r#"[{ center = [1.5, -1.0], motion = { kind = "linear", velocity = [0.0, 0.01], at = 5.0 } }]"#,
        )],
        Valid,
    ),
    m(
        "orbit",
        &[(
            "obstacles",
            r#"[{ radius = 0.1, motion = { kind = "orbit", center = [1.5, -1.0], radius = 0.3, rate = 0.01, phase = 1.0 } }]"#,
        )],
        Valid,
    ),
    m(
        "path",
        &[(
            "obstacles",
            r#"[{ motion = { kind = "path", waypoints = [[1.0, -1.0], [2.0, -1.0], [2.0, -1.5]], speed = 0.01, start = 0.5 } }]"#,
        )],
        Valid,
    ),
    m(
        "linear velocity not finite",
        &[(
            "obstacles",
            r#"[{ center = [1.5, -1.0], motion = { kind = "linear", velocity = [nan, 0.01] } }]"#,
        )],
        Key("obstacles[0].motion.velocity"),
    ),
    m(
        "linear at infinite",
        &[(
            "obstacles",
            r#"[{ center = [1.5, -1.0], motion = { kind = "linear", velocity = [0.0, 0.01], at = inf } }]"#,
        )],
        Key("obstacles[0].motion.at"),
    ),
    m(
        "linear velocity of one number",
        &[(
            "obstacles",
            r#"[{ center = [1.5, -1.0], motion = { kind = "linear", velocity = [0.01] } }]"#,
        )],
        Within("obstacles[0].motion"),
    ),
    m(
        "linear with an unknown key",
        &[(
            "obstacles",
            r#"[{ center = [1.5, -1.0], motion = { kind = "linear", velocity = [0.0, 0.01], foo = 1 } }]"#,
        )],
        Within("obstacles[0].motion"),
    ),
    m(
        "an unknown kind",
        &[(
            "obstacles",
            r#"[{ center = [1.5, -1.0], motion = { kind = "warp" } }]"#,
        )],
        Within("obstacles[0].motion"),
    ),
    m(
        "orbit radius negative",
        &[(
            "obstacles",
            r#"[{ motion = { kind = "orbit", center = [1.5, -1.0], radius = -0.3, rate = 0.01 } }]"#,
        )],
        Key("obstacles[0].motion.radius"),
    ),
    m(
        "orbit rate not finite",
        &[(
            "obstacles",
            r#"[{ motion = { kind = "orbit", center = [1.5, -1.0], radius = 0.3, rate = nan } }]"#,
        )],
        Within("obstacles[0]"),
    ),
    m(
        "orbit phase infinite",
        &[(
            "obstacles",
            r#"[{ motion = { kind = "orbit", center = [1.5, -1.0], radius = 0.3, rate = 0.01, phase = inf } }]"#,
        )],
        Within("obstacles[0]"),
    ),
    m(
        "path speed negative",
        &[(
            "obstacles",
            r#"[{ motion = { kind = "path", waypoints = [[1.0, -1.0], [2.0, -1.0]], speed = -0.01 } }]"#,
        )],
        Key("obstacles[0].motion.speed"),
    ),
    m(
        "path of one waypoint",
        &[(
            "obstacles",
            r#"[{ motion = { kind = "path", waypoints = [[1.0, -1.0]], speed = 0.01 } }]"#,
        )],
        Key("obstacles[0].motion.waypoints"),
    ),
    m(
        "path waypoint not finite",
        &[(
            "obstacles",
            r#"[{ motion = { kind = "path", waypoints = [[1.0, -1.0], [nan, -1.0]], speed = 0.01 } }]"#,
        )],
        Within("obstacles[0]"),
    ),
    m(
        "path start not finite",
        &[(
            "obstacles",
            r#"[{ motion = { kind = "path", waypoints = [[1.0, -1.0], [2.0, -1.0]], speed = 0.01, start = nan } }]"#,
        )],
        Within("obstacles[0]"),
    ),
];

/// Sampled-data control (docs/model.md §6.5), for the dithered laws.
const SAMPLING: &[Mutation] = &[
    m("20 Hz", &[("sampling", "{ rate = 20.0 }")], Valid),
    m(
        "50 Hz with noise",
        &[(
            "sampling",
            "{ rate = 50.0, j_noise = 0.01, range_noise = 0.005, seed = 3 }",
        )],
        Valid,
    ),
    m(
        "rate 0",
        &[("sampling", "{ rate = 0.0 }")],
        Key("sampling.rate"),
    ),
    m(
        "rate NaN",
        &[("sampling", "{ rate = nan }")],
        Key("sampling.rate"),
    ),
    m(
        "rate infinite",
        &[("sampling", "{ rate = inf }")],
        Key("sampling.rate"),
    ),
    m(
        "a rate the work bound refuses",
        &[("sampling", "{ rate = 1e5 }")],
        Key("sampling.rate"),
    ),
    m(
        "no rate",
        &[("sampling", "{ j_noise = 0.1 }")],
        Within("sampling"),
    ),
    m(
        "negative noise on J",
        &[("sampling", "{ rate = 20.0, j_noise = -0.1 }")],
        Key("sampling.j_noise"),
    ),
    m(
        "range noise not finite",
        &[("sampling", "{ rate = 20.0, range_noise = nan }")],
        Key("sampling.range_noise"),
    ),
    m(
        "a negative seed",
        &[("sampling", "{ rate = 20.0, seed = -1 }")],
        Key("sampling.seed"),
    ),
    m(
        "an unknown key",
        &[("sampling", "{ rate = 20.0, foo = 1 }")],
        Within("sampling"),
    ),
];

/// DES with momentum (docs/model.md (6.7)), for DES only.
const MOMENTUM: &[Mutation] = &[
    m(
        "heavy ball",
        &[
            ("controller.acceleration", "\"heavy_ball\""),
            ("controller.stiffness", "4.0"),
            ("controller.damping", "2.0"),
        ],
        Valid,
    ),
    m(
        "Nesterov",
        &[
            ("controller.acceleration", "\"nesterov\""),
            ("controller.stiffness", "4.0"),
            ("controller.nesterov_t0", "0.2"),
        ],
        Valid,
    ),
    m(
        "an unknown acceleration",
        &[("controller.acceleration", "\"fast\"")],
        Key("controller.acceleration"),
    ),
    m(
        "stiffness 0",
        &[
            ("controller.acceleration", "\"heavy_ball\""),
            ("controller.stiffness", "0.0"),
        ],
        Key("controller.stiffness"),
    ),
    m(
        "damping negative",
        &[
            ("controller.acceleration", "\"heavy_ball\""),
            ("controller.damping", "-1.0"),
        ],
        Key("controller.damping"),
    ),
    m(
        "Nesterov's t0 not finite",
        &[
            ("controller.acceleration", "\"nesterov\""),
            ("controller.nesterov_t0", "nan"),
        ],
        Key("controller.nesterov_t0"),
    ),
    m(
        "stiffness without an acceleration",
        &[
            ("controller.acceleration", "\"none\""),
            ("controller.stiffness", "4.0"),
        ],
        Key("controller.stiffness"),
    ),
    m(
        "damping with Nesterov",
        &[
            ("controller.acceleration", "\"nesterov\""),
            ("controller.damping", "2.0"),
        ],
        Key("controller.damping"),
    ),
    m(
        "Nesterov's t0 with the heavy ball",
        &[
            ("controller.acceleration", "\"heavy_ball\""),
            ("controller.nesterov_t0", "0.2"),
        ],
        Key("controller.nesterov_t0"),
    ),
    m(
        "sampled data for DES",
        &[("sampling", "{ rate = 20.0 }")],
        Key("controller.kind"),
    ),
];

/// `table` with `mutation` applied, as TOML text.
fn apply(table: &toml::Table, mutation: &Mutation) -> String {
    let mut t = table.clone();
    for (k, v) in mutation.set {
        hsim::keys::set(&mut t, k, value(v).unwrap()).unwrap();
    }
    toml::to_string(&t).unwrap()
}

/// The surfaces a shipped scenario takes: expressions and motions every law, sampling the
/// dithered laws, momentum DES.
fn surfaces(table: &toml::Table) -> Vec<&'static [Mutation]> {
    let des = at(table, "controller.kind").and_then(|v| v.as_str()) == Some("des");
    match des {
        true => vec![EXPRESSIONS, MOTIONS, MOMENTUM],
        false => vec![EXPRESSIONS, MOTIONS, SAMPLING],
    }
}

#[test]
fn every_surface_refuses_what_is_invalid_naming_its_key_and_accepts_the_rest() {
    let mut rng = SplitMix64::new(2026);
    let mut seen = std::collections::BTreeSet::new();
    // The surfaces are the plane's: expressions, motions and sampling do not apply in space.
    let in_plane = |f: &PathBuf| {
        let t: toml::Table = toml::from_str(&std::fs::read_to_string(f).unwrap()).unwrap();
        scenario::space::dimension(&t).unwrap() == scenario::Dimension::Plane
    };
    let files: Vec<PathBuf> = shipped().into_iter().filter(in_plane).collect();
    for case in 0..600 {
        let file = &files[case % files.len()];
        let table: toml::Table = toml::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
        let surfaces = surfaces(&table);
        let surface = surfaces[pick(&mut rng, surfaces.len())];
        let mutation = &surface[pick(&mut rng, surface.len())];
        let name = file.file_name().unwrap().to_string_lossy();
        expect_load(
            &apply(&table, mutation),
            mutation.expect,
            &format!("{name}: {}", mutation.what),
        );
        seen.insert(mutation.what);
    }
    // Every mutation of every surface was tried at least once.
    let all = [EXPRESSIONS, MOTIONS, SAMPLING, MOMENTUM];
    let missed: Vec<_> = all
        .iter()
        .flat_map(|s| s.iter())
        .filter(|m| !seen.contains(m.what))
        .map(|m| m.what)
        .collect();
    assert!(missed.is_empty(), "never tried: {missed:?}");
}

#[test]
fn the_binary_exits_2_naming_the_key_of_an_invalid_mutant() {
    let d = tmpdir("fuzz", "binary");
    let base = |name: &str| -> toml::Table {
        toml::from_str(&std::fs::read_to_string(scenarios().join(name)).unwrap()).unwrap()
    };
    let cases = [
        ("pm_two_obstacles.toml", &EXPRESSIONS[5]),
        ("pm_crossing_obstacle.toml", &MOTIONS[3]),
        ("pm_turtlebot.toml", &SAMPLING[5]),
        ("des_order4.toml", &MOMENTUM[6]),
    ];
    for (file, mutation) in cases {
        let Key(key) = mutation.expect else {
            panic!("{} names no single key", mutation.what)
        };
        let p = write(&d, "mutant.toml", &apply(&base(file), mutation));
        let out = hsim(&["run", "--no-log", p.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{}: {err}", mutation.what);
        assert!(
            err.contains(&format!("key `{key}`")) && err.contains("mutant.toml:"),
            "{}: {err}",
            mutation.what
        );
    }
}

/// Shipped sweeps, on the one-obstacle base.
fn sweep_texts() -> Vec<String> {
    let base = scenarios().join("pm_one_obstacle.toml");
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sweeps");
    [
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
    .collect()
}

#[test]
fn mutated_sweeps_are_accepted_or_rejected_with_a_line() {
    let mut rng = SplitMix64::new(7);
    let d = tmpdir("fuzz", "sweeps");
    let texts = sweep_texts();
    let mut tally = Tally::default();
    for case in 0..300 {
        let bad = mutate(&texts[case % texts.len()], &mut rng);
        let p = write(&d, "s.toml", &bad);
        let r = std::panic::catch_unwind(|| sweep::Sweep::load(&p).map(|_| ()));
        let r = r.unwrap_or_else(|_| panic!("panic for:\n{bad}"));
        tally.count(&bad, &r);
        check(r, &p, &bad);
    }
    tally.assert_refuses_some_valid_toml();
}

#[test]
fn a_sweep_value_of_another_type_or_not_finite_is_refused_naming_its_key() {
    let mut rng = SplitMix64::new(8);
    let d = tmpdir("fuzz", "sweep_keys");
    let texts = sweep_texts();
    let mut refused = 0;
    for case in 0..600 {
        let text = &texts[case % texts.len()];
        let doc: toml::Table = toml::from_str(text).unwrap();
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        let i = pick(&mut rng, lines.len());
        let Some(key) = key_of_line(&lines, i) else {
            continue;
        };
        let Some(old) = at(&doc, &key) else { continue };
        let new = VALUES[pick(&mut rng, VALUES.len())];
        let Some(v) = value(new) else { continue };
        let nan = kind(old) == Kind::Number && v.as_float().is_some_and(f64::is_nan);
        if !(nan || kind(&v) != kind(old)) || key == "base" {
            continue;
        }
        let k = lines[i].split_once('=').unwrap().0.to_string();
        lines[i] = format!("{k}= {new}");
        let p = write(&d, "s.toml", &lines.join("\n"));
        refused += 1;
        let e = match sweep::Sweep::load(&p) {
            Ok(_) => panic!("{key} = {new}: accepted"),
            Err(e) => e,
        };
        let at = e.location().unwrap_or_else(|| panic!("{key} = {new}: {e}"));
        // The key itself; for a [set] entry the scenario's key; for a check of two keys
        // together (low < high) the table that holds them.
        let table = key.rsplit_once('.').map_or("", |(t, _)| t);
        let named =
            at.key == key || key.strip_prefix("set.") == Some(at.key.as_str()) || at.key == table;
        assert!(named && at.file == p && at.line >= 1, "{key} = {new}: {e}");
    }
    assert!(refused > 100, "{refused}");
}
