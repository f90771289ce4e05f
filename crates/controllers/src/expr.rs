//! Expressions of (x1, x2, t) for a perturbation shape given in a scenario (docs/model.md §5,
//! (5.4)): parsed once into a postfix program, evaluated on a fixed stack with no allocation.
//!
//! The language: numbers, the variables `x1`, `x2` (also `x`, `y`) and `t`, the constant `pi`;
//! `+ - * / ^` (`^` binds tightest and to the right), unary `-` and `!`; comparisons `< <= > >=
//! == !=` and `&&`, `||`, each giving 1 or 0; functions `abs sqrt exp ln sin cos tan tanh sign
//! floor` of one argument, `min max atan2` of two and `if(c, a, b)` (a where c != 0, else b).

use std::fmt;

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
        let mut p = Parser {
            s: source.as_bytes(),
            i: 0,
            out: Vec::new(),
        };
        p.expr(0)?;
        p.skip_ws();
        if p.i < p.s.len() {
            return Err(p.error("unexpected text after the expression"));
        }
        let depth = max_depth(&p.out);
        if depth > MAX_DEPTH {
            return Err(ExprError {
                at: 0,
                reason: format!(
                    "nested too deeply (needs {depth} stack slots, at most {MAX_DEPTH})"
                ),
            });
        }
        Ok(Self {
            source: source.to_string(),
            program: p.out,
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
    #[inline]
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
    #[inline]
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
    #[inline]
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
    #[inline]
    fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Fun2::Min => a.min(b),
            Fun2::Max => a.max(b),
            Fun2::Atan2 => a.atan2(b),
        }
    }
}

/// Stack slots the program needs at its deepest.
fn max_depth(program: &[Op]) -> usize {
    let (mut n, mut max) = (0usize, 0usize);
    for op in program {
        match op {
            Op::Num(_) | Op::X1 | Op::X2 | Op::T => n += 1,
            Op::Neg | Op::Not | Op::Fun1(_) => {}
            Op::Bin(_) | Op::Fun2(_) => n -= 1,
            Op::If => n -= 2,
        }
        max = max.max(n);
    }
    max
}

/// A precedence-climbing parser that emits postfix code.
struct Parser<'a> {
    s: &'a [u8],
    i: usize,
    out: Vec<Op>,
}

impl Parser<'_> {
    fn error(&self, reason: &str) -> ExprError {
        ExprError {
            at: self.i,
            reason: reason.to_string(),
        }
    }

    fn skip_ws(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }

    fn eat(&mut self, token: &str) -> bool {
        self.skip_ws();
        if self.s[self.i..].starts_with(token.as_bytes()) {
            self.i += token.len();
            true
        } else {
            false
        }
    }

    /// The binary operator at the cursor, if any, without consuming it.
    fn peek_bin(&mut self) -> Option<(Bin, usize)> {
        self.skip_ws();
        const TABLE: [(&str, Bin); 13] = [
            ("<=", Bin::Le),
            (">=", Bin::Ge),
            ("==", Bin::Eq),
            ("!=", Bin::Ne),
            ("&&", Bin::And),
            ("||", Bin::Or),
            ("<", Bin::Lt),
            (">", Bin::Gt),
            ("+", Bin::Add),
            ("-", Bin::Sub),
            ("*", Bin::Mul),
            ("/", Bin::Div),
            ("^", Bin::Pow),
        ];
        let rest = &self.s[self.i..];
        TABLE
            .iter()
            .find(|(t, _)| rest.starts_with(t.as_bytes()))
            .map(|&(t, b)| (b, t.len()))
    }

    /// An expression whose operators all bind at least as tightly as `min`.
    fn expr(&mut self, min: u8) -> Result<(), ExprError> {
        self.unary()?;
        while let Some((op, len)) = self.peek_bin() {
            let (power, right) = op.power();
            if power < min {
                break;
            }
            self.i += len;
            self.expr(if right { power } else { power + 1 })?;
            self.out.push(Op::Bin(op));
        }
        Ok(())
    }

    fn unary(&mut self) -> Result<(), ExprError> {
        if self.eat("-") {
            // Unary minus binds looser than ^: -x^2 is -(x^2).
            self.expr(6)?;
            self.out.push(Op::Neg);
        } else if self.eat("!") {
            self.expr(6)?;
            self.out.push(Op::Not);
        } else {
            self.atom()?;
        }
        Ok(())
    }

    fn atom(&mut self) -> Result<(), ExprError> {
        self.skip_ws();
        let Some(&c) = self.s.get(self.i) else {
            return Err(self.error("expected a number, a variable or a function"));
        };
        if self.eat("(") {
            self.expr(0)?;
            return self.close();
        }
        if c.is_ascii_digit() || c == b'.' {
            return self.number();
        }
        if c.is_ascii_alphabetic() {
            return self.name();
        }
        Err(self.error("expected a number, a variable or a function"))
    }

    fn close(&mut self) -> Result<(), ExprError> {
        if self.eat(")") {
            Ok(())
        } else {
            Err(self.error("expected ')'"))
        }
    }

    fn number(&mut self) -> Result<(), ExprError> {
        let start = self.i;
        let digits = |p: &mut Self| {
            while p.i < p.s.len() && (p.s[p.i].is_ascii_digit() || p.s[p.i] == b'.') {
                p.i += 1;
            }
        };
        digits(self);
        if self.i < self.s.len() && (self.s[self.i] == b'e' || self.s[self.i] == b'E') {
            self.i += 1;
            if self.i < self.s.len() && (self.s[self.i] == b'+' || self.s[self.i] == b'-') {
                self.i += 1;
            }
            digits(self);
        }
        let text = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => {
                self.out.push(Op::Num(v));
                Ok(())
            }
            _ => Err(ExprError {
                at: start,
                reason: format!("'{text}' is not a number"),
            }),
        }
    }

    fn name(&mut self) -> Result<(), ExprError> {
        let start = self.i;
        while self.i < self.s.len()
            && (self.s[self.i].is_ascii_alphanumeric() || self.s[self.i] == b'_')
        {
            self.i += 1;
        }
        let name = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
        let op = match name {
            "x1" | "x" => Some(Op::X1),
            "x2" | "y" => Some(Op::X2),
            "t" => Some(Op::T),
            "pi" => Some(Op::Num(std::f64::consts::PI)),
            _ => None,
        };
        if let Some(op) = op {
            self.out.push(op);
            return Ok(());
        }
        let (arity, op) = function(name).ok_or_else(|| ExprError {
            at: start,
            reason: format!(
                "unknown name '{name}' (variables: x1, x2, t; constant: pi; functions: abs, \
                 sqrt, exp, ln, sin, cos, tan, tanh, sign, floor, min, max, atan2, if)"
            ),
        })?;
        if !self.eat("(") {
            return Err(self.error(&format!("expected '(' after {name}")));
        }
        for k in 0..arity {
            if k > 0 && !self.eat(",") {
                return Err(self.error(&format!("{name} takes {arity} arguments: expected ','")));
            }
            self.expr(0)?;
        }
        self.close()?;
        self.out.push(op);
        Ok(())
    }
}

/// The arity and operation of a named function.
fn function(name: &str) -> Option<(usize, Op)> {
    let f1 = |f| Some((1, Op::Fun1(f)));
    let f2 = |f| Some((2, Op::Fun2(f)));
    match name {
        "abs" => f1(Fun1::Abs),
        "sqrt" => f1(Fun1::Sqrt),
        "exp" => f1(Fun1::Exp),
        "ln" => f1(Fun1::Ln),
        "sin" => f1(Fun1::Sin),
        "cos" => f1(Fun1::Cos),
        "tan" => f1(Fun1::Tan),
        "tanh" => f1(Fun1::Tanh),
        "sign" => f1(Fun1::Sign),
        "floor" => f1(Fun1::Floor),
        "min" => f2(Fun2::Min),
        "max" => f2(Fun2::Max),
        "atan2" => f2(Fun2::Atan2),
        "if" => Some((3, Op::If)),
        _ => None,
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
