//! Perturbation expressions (docs/model.md §5, (5.4)) are checked at load time: a constant that
//! is not finite, or an expression that is not finite where the run starts, is refused naming
//! its key, as is a syntax error, an unknown name or a missing or misplaced expression; one that
//! stops being finite later is the run's to report.

use crate::common;

use hsim::{scenario, Error};
use std::path::Path;

fn load(s1: &str, s2: &str) -> Result<scenario::Scenario, Error> {
    let text = format!(
        "t_final = 1.0\n[vehicle]\nstart = [-0.5, 0.5]\n[perturbation]\nepsilon = 0.1\n\
         shape = \"expression\"\ns1 = \"{s1}\"\ns2 = \"{s2}\"\n"
    );
    scenario::parse(Path::new("expr.toml"), &text)
}

fn refused(s1: &str, s2: &str) -> (usize, String, String) {
    match load(s1, s2) {
        Err(Error::Invalid { at, message }) => (at.line, at.key, message),
        Err(e) => panic!("not a scenario error: {e}"),
        Ok(_) => panic!("accepted: s1 = {s1}, s2 = {s2}"),
    }
}

/// The whole scenario `text` is refused at `line` and `key` with a message containing `needle`.
fn expect(text: &str, line: usize, key: &str, needle: &str) {
    common::expect_refused("expr.toml", text, line, key, needle);
}

#[test]
fn a_constant_that_is_not_finite_is_refused_naming_its_key() {
    for (s1, s2, line, key, value) in [
        ("1/0", "0", 7, "perturbation.s1", "inf"),
        ("0", "0/0", 8, "perturbation.s2", "NaN"),
        ("sqrt(-1)", "0", 7, "perturbation.s1", "NaN"),
        ("0", "-ln(0) * 2", 8, "perturbation.s2", "inf"),
    ] {
        let (l, k, m) = refused(s1, s2);
        assert_eq!((l, k.as_str()), (line, key), "{s1}, {s2}: {m}");
        assert!(m.contains(&format!("the constant {value}")), "{m}");
    }
    load("1/2", "-pi").unwrap();
}

#[test]
fn an_expression_that_is_not_finite_at_the_start_is_refused_naming_its_key() {
    for (s1, s2, key) in [
        ("ln(x1)", "0", "perturbation.s1"),
        ("0", "1 / (x2 - 0.5)", "perturbation.s2"),
        ("x1 / 0", "0", "perturbation.s1"),
    ] {
        let (_, k, m) = refused(s1, s2);
        assert_eq!(k, key, "{s1}, {s2}: {m}");
        assert!(m.contains("at vehicle.start [-0.5, 0.5], t = 0"), "{m}");
    }
    // Finite at the start: the run reports what happens later.
    load("sqrt(0.3 - t)", "ln(x1 + 1)").unwrap();
}

#[test]
fn the_library_refuses_a_constant_that_is_not_finite() {
    let p = controllers::Perturbation {
        shape: controllers::Shape::Expression,
        s1: Some(controllers::Expr::parse("1/0").unwrap()),
        s2: Some(controllers::Expr::parse("0").unwrap()),
        ..Default::default()
    };
    assert_eq!(p.validate().unwrap_err().field, "s1");
}

#[test]
fn perturbation_expressions_are_parsed_and_checked_at_load_time() {
    let p = "t_final = 1.0\n[perturbation]\nepsilon = 0.1\nshape = \"expression\"\n";
    // A syntax error names the line, the key and the character.
    expect(
        &format!("{p}s1 = \"0\"\ns2 = \"x2 * (abs(x2) <= 0.05\"\n"),
        6,
        "perturbation.s2",
        "at character 22: expected ')'",
    );
    expect(
        &format!("{p}s1 = \"x3\"\ns2 = \"0\"\n"),
        5,
        "perturbation.s1",
        "unknown name 'x3'",
    );
    // Both are required with the expression shape, and only there.
    // (An absent key is reported at the line of its table.)
    expect(
        &format!("{p}s1 = \"0\"\n"),
        2,
        "perturbation.s2",
        "is required",
    );
    expect(
        "t_final = 1.0\n[perturbation]\ns1 = \"x1\"\n",
        3,
        "perturbation.s1",
        "only with shape",
    );
    // A well-formed one loads, and its value is the line shape's at every point.
    let ok = scenario::parse(
        Path::new("ok.toml"),
        &format!("{p}s1 = \"0\"\ns2 = \"x2 * (abs(x2) <= 0.05)\"\n"),
    )
    .unwrap();
    let e = ok
        .plane()
        .unwrap()
        .setting
        .perturbation
        .e(0.0, &controllers::Vec2::new(0.3, 0.04));
    assert!((e[1] - 0.004).abs() < 1e-15 && e[0] == 0.0, "{e:?}");
}
