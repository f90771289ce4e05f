//! The parser of expressions (docs/model.md §5, (5.4)): precedence climbing from source text to
//! the postfix program [`super::Expr`] evaluates, with the stack depth the program needs.

use super::{Bin, ExprError, Fun1, Fun2, Op, MAX_DEPTH};

/// The postfix program of `source` (at most [`super::MAX_LEN`] bytes, checked by the caller); an
/// error names the character where it failed.
pub(super) fn compile(source: &str) -> Result<Vec<Op>, ExprError> {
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
            reason: format!("nested too deeply (needs {depth} stack slots, at most {MAX_DEPTH})"),
        });
    }
    Ok(p.out)
}

/// Stack slots the program needs at its deepest.
fn max_depth(program: &[Op]) -> usize {
    let (mut n, mut max) = (0usize, 0usize);
    for op in program {
        match op {
            Op::Num(_) | Op::X1 | Op::X2 | Op::T => n += 1,
            Op::Neg | Op::Not | Op::Fun1(_) | Op::Square => {}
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
