//! Expressions of (x1, x2, t) for a perturbation shape given in a scenario (docs/model.md §5,
//! (5.4)): parsed once into a postfix program, evaluated on a fixed stack with no allocation.
//!
//! The language: numbers, the variables `x1`, `x2` (also `x`, `y`) and `t`, the constant `pi`;
//! `+ - * / ^` (`^` binds tightest and to the right), unary `-` and `!`; comparisons `< <= > >=
//! == !=` and `&&`, `||`, each giving 1 or 0; functions `abs sqrt exp ln sin cos tan tanh sign
//! floor` of one argument, `min max atan2` of two and `if(c, a, b)` (a where c != 0, else b).
//!
//! This file holds the program and its evaluation; the parser is in [`parse`].

use std::fmt;

mod parse;

/// Deepest evaluation stack an expression may need.
pub const MAX_DEPTH: usize = 32;
/// Longest accepted source text, in bytes.
pub const MAX_LEN: usize = 1000;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Num(f64),
    X1,
    X2,
    T,
    Neg,
    Not,
    /// `^ 2`: a * a, the correctly rounded square that `powf(a, 2)` also gives, at a fraction
    /// of its cost.
    Square,
    Bin(Bin),
    Fun1(Fun1),
    Fun2(Fun2),
    If,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Bin {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
    And,
    Or,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fun1 {
    Abs,
    Sqrt,
    Exp,
    Ln,
    Sin,
    Cos,
    Tan,
    Tanh,
    Sign,
    Floor,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fun2 {
    Min,
    Max,
    Atan2,
}

/// A compiled expression of (x1, x2, t).
#[derive(Clone, PartialEq)]
pub struct Expr {
    source: String,
    program: Vec<Op>,
}

impl fmt::Debug for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Expr({:?})", self.source)
    }
}

impl fmt::Display for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.source)
    }
}

/// Why a text is not an expression, with the byte offset where it went wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExprError {
    /// Byte offset into the source.
    pub at: usize,
    /// What was wrong.
    pub reason: String,
}

impl fmt::Display for ExprError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "at character {}: {}", self.at + 1, self.reason)
    }
}

impl std::error::Error for ExprError {}

impl Expr {
    /// Parses `source`; an error names the character where it failed.
    pub fn parse(source: &str) -> Result<Self, ExprError> {
        if source.len() > MAX_LEN {
            return Err(ExprError {
                at: MAX_LEN,
                reason: format!("longer than {MAX_LEN} bytes"),
            });
        }
        Ok(Self {
            source: source.to_string(),
            program: squares(parse::compile(source)?),
        })
    }

    /// The source text.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The value of an expression that uses none of x1, x2 and t; None where it uses one.
    pub fn constant(&self) -> Option<f64> {
        let variable = |op: &Op| matches!(op, Op::X1 | Op::X2 | Op::T);
        (!self.program.iter().any(variable)).then(|| self.eval(0.0, 0.0, 0.0))
    }

    /// The value at (x1, x2, t).
    pub fn eval(&self, x1: f64, x2: f64, t: f64) -> f64 {
        let mut st = [0.0f64; MAX_DEPTH];
        let mut n = 0usize;
        for op in &self.program {
            match *op {
                Op::Num(v) => push(&mut st, &mut n, v),
                Op::X1 => push(&mut st, &mut n, x1),
                Op::X2 => push(&mut st, &mut n, x2),
                Op::T => push(&mut st, &mut n, t),
                Op::Neg => st[n - 1] = -st[n - 1],
                Op::Square => st[n - 1] *= st[n - 1],
                Op::Not => st[n - 1] = truth(st[n - 1] == 0.0),
                Op::Fun1(f) => st[n - 1] = f.apply(st[n - 1]),
                Op::Bin(b) => {
                    n -= 1;
                    st[n - 1] = b.apply(st[n - 1], st[n]);
                }
                Op::Fun2(f) => {
                    n -= 1;
                    st[n - 1] = f.apply(st[n - 1], st[n]);
                }
                Op::If => {
                    n -= 2;
                    st[n - 1] = if st[n - 1] != 0.0 { st[n] } else { st[n + 1] };
                }
            }
        }
        st[0]
    }
}

/// The program with each `2 ^` (the number 2 raised to by the power) as [`Op::Square`].
fn squares(program: Vec<Op>) -> Vec<Op> {
    let mut out: Vec<Op> = Vec::with_capacity(program.len());
    for op in program {
        match (out.last(), op) {
            (Some(Op::Num(v)), Op::Bin(Bin::Pow)) if *v == 2.0 => {
                out.pop();
                out.push(Op::Square);
            }
            _ => out.push(op),
        }
    }
    out
}

#[inline(always)]
fn push(st: &mut [f64; MAX_DEPTH], n: &mut usize, v: f64) {
    st[*n] = v;
    *n += 1;
}

#[inline(always)]
fn truth(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

impl Bin {
    fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Bin::Add => a + b,
            Bin::Sub => a - b,
            Bin::Mul => a * b,
            Bin::Div => a / b,
            Bin::Pow => a.powf(b),
            Bin::Lt => truth(a < b),
            Bin::Le => truth(a <= b),
            Bin::Gt => truth(a > b),
            Bin::Ge => truth(a >= b),
            Bin::Eq => truth(a == b),
            Bin::Ne => truth(a != b),
            Bin::And => truth(a != 0.0 && b != 0.0),
            Bin::Or => truth(a != 0.0 || b != 0.0),
        }
    }

    /// Binding power (higher binds tighter) and whether the operator is right-associative.
    fn power(self) -> (u8, bool) {
        match self {
            Bin::Or => (1, false),
            Bin::And => (2, false),
            Bin::Lt | Bin::Le | Bin::Gt | Bin::Ge | Bin::Eq | Bin::Ne => (3, false),
            Bin::Add | Bin::Sub => (4, false),
            Bin::Mul | Bin::Div => (5, false),
            Bin::Pow => (7, true),
        }
    }
}

impl Fun1 {
    fn apply(self, a: f64) -> f64 {
        match self {
            Fun1::Abs => a.abs(),
            Fun1::Sqrt => a.sqrt(),
            Fun1::Exp => a.exp(),
            Fun1::Ln => a.ln(),
            Fun1::Sin => a.sin(),
            Fun1::Cos => a.cos(),
            Fun1::Tan => a.tan(),
            Fun1::Tanh => a.tanh(),
            Fun1::Sign => {
                if a > 0.0 {
                    1.0
                } else if a < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
            Fun1::Floor => a.floor(),
        }
    }
}

impl Fun2 {
    fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Fun2::Min => a.min(b),
            Fun2::Max => a.max(b),
            Fun2::Atan2 => a.atan2(b),
        }
    }
}

impl TryFrom<String> for Expr {
    type Error = ExprError;
    fn try_from(s: String) -> Result<Self, ExprError> {
        Expr::parse(&s)
    }
}

impl From<Expr> for String {
    fn from(e: Expr) -> String {
        e.source
    }
}

#[cfg(feature = "serde")]
impl serde::Serialize for Expr {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.source)
    }
}

#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for Expr {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        Expr::parse(&s).map_err(serde::de::Error::custom)
    }
}

/// An expression is written as a string (docs/scenario-format.md).
#[cfg(feature = "schema")]
impl schemars::JsonSchema for Expr {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Expr".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "type": "string",
            "description": "An expression of x1, x2 and t (docs/scenario-format.md)"
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(s: &str, x1: f64, x2: f64, t: f64) -> f64 {
        Expr::parse(s).unwrap().eval(x1, x2, t)
    }

    #[test]
    fn arithmetic_follows_the_usual_precedence() {
        assert_eq!(ev("1 + 2 * 3", 0.0, 0.0, 0.0), 7.0);
        assert_eq!(ev("(1 + 2) * 3", 0.0, 0.0, 0.0), 9.0);
        assert_eq!(ev("2 ^ 3 ^ 2", 0.0, 0.0, 0.0), 512.0);
        assert_eq!(ev("-x1^2", 3.0, 0.0, 0.0), -9.0);
        assert_eq!(ev("10 - 4 - 3", 0.0, 0.0, 0.0), 3.0);
        assert_eq!(ev("8 / 4 / 2", 0.0, 0.0, 0.0), 1.0);
        assert_eq!(ev("1.5e-1 * 2", 0.0, 0.0, 0.0), 0.3);
    }

    #[test]
    fn variables_comparisons_and_functions() {
        // The line-holding shape of docs/model.md §5, (5.3).
        let s2 = "x2 * (abs(x2) <= 0.05)";
        assert_eq!(ev(s2, 0.0, 0.03, 0.0), 0.03);
        assert_eq!(ev(s2, 0.0, 0.06, 0.0), 0.0);
        assert_eq!(ev("if(t > 1 && x < 0, 5, -5)", -1.0, 0.0, 2.0), 5.0);
        assert_eq!(ev("if(t > 1 && x < 0, 5, -5)", 1.0, 0.0, 2.0), -5.0);
        assert_eq!(ev("!(y > 0) || 0", 0.0, -1.0, 0.0), 1.0);
        assert_eq!(ev("max(x1, x2) - min(x1, x2)", 2.0, 5.0, 0.0), 3.0);
        assert!(
            (ev("sin(pi / 2) + cos(0) + atan2(1, 1)", 0.0, 0.0, 0.0) - 2.785398163397448).abs()
                < 1e-12
        );
        assert_eq!(ev("sign(-3) + sign(0) + floor(2.7)", 0.0, 0.0, 0.0), 1.0);
    }

    #[test]
    fn errors_name_the_place() {
        for (text, at) in [
            ("1 +", 3),
            ("x3", 0),
            ("sin 1", 4),
            ("max(1)", 5),
            ("(1", 2),
            ("1 2", 2),
            ("", 0),
            ("1e999", 0),
        ] {
            let e = Expr::parse(text).unwrap_err();
            assert_eq!(e.at, at, "{text}: {e}");
        }
        let deep = format!("{}1{}", "(1+".repeat(40), ")".repeat(40));
        assert!(Expr::parse(&deep).unwrap_err().reason.contains("deeply"));
        assert!(Expr::parse(&"1".repeat(2000)).is_err());
    }

    #[test]
    fn a_constant_is_told_from_an_expression_of_the_variables() {
        assert_eq!(
            Expr::parse("1 / 0").unwrap().constant(),
            Some(f64::INFINITY)
        );
        assert!(Expr::parse("sqrt(-1)")
            .unwrap()
            .constant()
            .unwrap()
            .is_nan());
        assert_eq!(
            Expr::parse("2 * pi").unwrap().constant(),
            Some(std::f64::consts::TAU)
        );
        for s in ["x1 / 0", "y", "sin(t)"] {
            assert_eq!(Expr::parse(s).unwrap().constant(), None, "{s}");
        }
    }
}

#[cfg(test)]
mod square_tests {
    use super::*;

    #[test]
    fn a_square_is_the_power_two_to_the_bit() {
        let e = Expr::parse("(x1 - 3)^2 + x2^2 - 2^2^x1").unwrap();
        assert!(e.program.contains(&Op::Square));
        // 2^(2^x1) keeps its powers: only an exponent that is the number 2 squares.
        assert_eq!(
            e.program
                .iter()
                .filter(|o| **o == Op::Bin(Bin::Pow))
                .count(),
            2
        );
        for (x1, x2) in [
            (0.1f64, -7.3f64),
            (3.0, 1e-3),
            (-1e150, 2.5e-200),
            (1.7, 0.3),
        ] {
            let want = (x1 - 3.0f64).powf(2.0) + x2.powf(2.0) - 2f64.powf(2f64.powf(x1));
            assert_eq!(e.eval(x1, x2, 0.0).to_bits(), want.to_bits(), "{x1}, {x2}");
        }
    }
}
