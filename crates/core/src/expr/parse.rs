//! The parser: text to tape nodes, by recursive descent with positions for the errors.
//!
//! ```text
//! expr  := term (('+' | '-') term)*
//! term  := unary (('*' | '/') unary)*
//! unary := ('-' | '+') unary | power
//! power := atom (('^' | '**') unary)?          right-associative
//! atom  := number | name | name '(' expr (',' expr)* ')' | '(' expr ')'
//! ```

use super::tape::{Fun, Op, TapeBuilder};
use super::ExprError;

/// The functions, for error messages.
const FUNCTIONS: &str = "sin, cos, tan, exp, log (ln), sqrt, sinh, cosh, tanh, asin, acos, atan, atan2, abs (Abs), sign";

#[derive(Debug, Clone, PartialEq)]
enum Token {
    Number(f64),
    Name(String),
    Plus,
    Minus,
    Star,
    Slash,
    Power,
    Open,
    Close,
    Comma,
    End,
}

/// The deepest nesting of parentheses, calls, signs and powers accepted (deeper text is a
/// syntax error, not a stack overflow).
pub(crate) const MAX_DEPTH: usize = 200;

/// A recursive-descent parser writing into a [`TapeBuilder`].
pub(crate) struct Parser<'a> {
    text: &'a str,
    tokens: Vec<(Token, usize)>,
    at: usize,
    depth: usize,
    builder: &'a mut TapeBuilder,
}

impl<'a> Parser<'a> {
    /// Tokenise `text`.
    pub(crate) fn new(text: &'a str, builder: &'a mut TapeBuilder) -> Result<Self, ExprError> {
        let tokens = tokenize(text)?;
        Ok(Self {
            text,
            tokens,
            at: 0,
            depth: 0,
            builder,
        })
    }

    /// The whole text as one expression; returns its node.
    pub(crate) fn parse(mut self) -> Result<u32, ExprError> {
        if self.tokens.len() == 1 {
            return Err(self.syntax(0, "the expression is empty".into()));
        }
        let node = self.expr()?;
        match self.peek() {
            Token::End => Ok(node),
            t => {
                let msg = format!("found {} after a complete expression", describe(t));
                Err(self.syntax(self.pos(), msg))
            }
        }
    }

    fn peek(&self) -> &Token {
        &self.tokens[self.at].0
    }

    fn pos(&self) -> usize {
        self.tokens[self.at].1
    }

    fn bump(&mut self) -> (Token, usize) {
        let t = self.tokens[self.at].clone();
        if self.at + 1 < self.tokens.len() {
            self.at += 1;
        }
        t
    }

    fn syntax(&self, position: usize, message: String) -> ExprError {
        ExprError::Syntax {
            expr: self.text.to_string(),
            position,
            message,
        }
    }

    fn finite(&self, node: u32, position: usize) -> Result<u32, ExprError> {
        match self.builder.constant(node) {
            Some(c) if !c.is_finite() => Err(ExprError::NonFinite {
                expr: self.text.to_string(),
                value: c,
                position,
            }),
            _ => Ok(node),
        }
    }

    fn expr(&mut self) -> Result<u32, ExprError> {
        let mut left = self.term()?;
        loop {
            let (op, pos): (fn(u32, u32) -> Op, usize) = match self.peek() {
                Token::Plus => (Op::Add, self.pos()),
                Token::Minus => (Op::Sub, self.pos()),
                _ => return Ok(left),
            };
            self.bump();
            let right = self.term()?;
            left = self.builder.push(op(left, right));
            left = self.finite(left, pos)?;
        }
    }

    fn term(&mut self) -> Result<u32, ExprError> {
        let mut left = self.unary()?;
        loop {
            let (op, pos): (fn(u32, u32) -> Op, usize) = match self.peek() {
                Token::Star => (Op::Mul, self.pos()),
                Token::Slash => (Op::Div, self.pos()),
                _ => return Ok(left),
            };
            self.bump();
            let right = self.unary()?;
            left = self.builder.push(op(left, right));
            left = self.finite(left, pos)?;
        }
    }

    fn unary(&mut self) -> Result<u32, ExprError> {
        // Every recursion (parentheses, calls, signs, powers) passes here.
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(self.syntax(
                self.pos(),
                format!("the expression is nested more than {MAX_DEPTH} levels deep"),
            ));
        }
        let r = self.unary_inner();
        self.depth -= 1;
        r
    }

    fn unary_inner(&mut self) -> Result<u32, ExprError> {
        match self.peek() {
            Token::Minus => {
                self.bump();
                let x = self.unary()?;
                Ok(self.builder.push(Op::Neg(x)))
            }
            Token::Plus => {
                self.bump();
                self.unary()
            }
            _ => self.power(),
        }
    }

    fn power(&mut self) -> Result<u32, ExprError> {
        let base = self.atom()?;
        if *self.peek() != Token::Power {
            return Ok(base);
        }
        let pos = self.pos();
        self.bump();
        let exponent = self.unary()?;
        let op = match self.builder.constant(exponent) {
            Some(p) if p == p.trunc() && p.abs() <= 64.0 => Op::PowI(base, p as i32),
            Some(p) => Op::PowF(base, p),
            None => Op::Pow(base, exponent),
        };
        let node = match op {
            Op::PowI(b, 1) => b,
            _ => self.builder.push(op),
        };
        self.finite(node, pos)
    }

    fn atom(&mut self) -> Result<u32, ExprError> {
        let (token, pos) = self.bump();
        match token {
            Token::Number(v) => Ok(self.builder.push(Op::Const(v))),
            Token::Open => {
                let inner = self.expr()?;
                self.expect_close(pos)?;
                Ok(inner)
            }
            Token::Name(name) => {
                if *self.peek() == Token::Open {
                    self.bump();
                    self.call(&name, pos)
                } else {
                    self.symbol(&name, pos)
                }
            }
            Token::End => Err(self.syntax(
                pos,
                "the expression ends where an operand is expected".into(),
            )),
            t => Err(self.syntax(pos, format!("expected an operand, found {}", describe(&t)))),
        }
    }

    fn expect_close(&mut self, open: usize) -> Result<(), ExprError> {
        match self.peek() {
            Token::Close => {
                self.bump();
                Ok(())
            }
            t => {
                let msg = format!(
                    "expected ')' to close the '(' at position {open}, found {}",
                    describe(t)
                );
                Err(self.syntax(self.pos(), msg))
            }
        }
    }

    fn symbol(&mut self, name: &str, pos: usize) -> Result<u32, ExprError> {
        if let Some(v) = self.builder.variable(name) {
            return Ok(self.builder.push(Op::Var(v)));
        }
        let value = match self.builder.parameter(name) {
            Some(v) => v,
            None if name == "pi" => std::f64::consts::PI,
            None => {
                return Err(ExprError::UnknownSymbol {
                    expr: self.text.to_string(),
                    name: name.to_string(),
                    position: pos,
                    known: self.builder.known(),
                })
            }
        };
        if !value.is_finite() {
            return Err(ExprError::NonFinite {
                expr: self.text.to_string(),
                value,
                position: pos,
            });
        }
        Ok(self.builder.push(Op::Const(value)))
    }

    fn call(&mut self, name: &str, pos: usize) -> Result<u32, ExprError> {
        let open = self.tokens[self.at.saturating_sub(1)].1;
        let mut args = vec![self.expr()?];
        while *self.peek() == Token::Comma {
            self.bump();
            args.push(self.expr()?);
        }
        self.expect_close(open)?;
        let arity = |expected: usize| ExprError::UnknownFunction {
            expr: self.text.to_string(),
            name: name.to_string(),
            position: pos,
            message: format!("it takes {expected} argument(s), {} given", args.len()),
        };
        let node = if name == "atan2" {
            if args.len() != 2 {
                return Err(arity(2));
            }
            self.builder.push(Op::Atan2(args[0], args[1]))
        } else if let Some(f) = Fun::from_name(name) {
            if args.len() != 1 {
                return Err(arity(1));
            }
            if !f.is_smooth()
                && self.builder.smooth_only()
                && self.builder.constant(args[0]).is_none()
            {
                return Err(ExprError::NonSmooth {
                    expr: self.text.to_string(),
                    name: name.to_string(),
                    position: pos,
                });
            }
            self.builder.push(Op::Fun(f, args[0]))
        } else {
            return Err(ExprError::UnknownFunction {
                expr: self.text.to_string(),
                name: name.to_string(),
                position: pos,
                message: format!("the functions are {FUNCTIONS}"),
            });
        };
        self.finite(node, pos)
    }
}

fn describe(t: &Token) -> String {
    match t {
        Token::Number(v) => format!("the number {v}"),
        Token::Name(n) => format!("the name '{n}'"),
        Token::Plus => "'+'".into(),
        Token::Minus => "'-'".into(),
        Token::Star => "'*'".into(),
        Token::Slash => "'/'".into(),
        Token::Power => "a power".into(),
        Token::Open => "'('".into(),
        Token::Close => "')'".into(),
        Token::Comma => "','".into(),
        Token::End => "the end".into(),
    }
}

/// Split the text into tokens with their character positions; the last token is `End`.
fn tokenize(text: &str) -> Result<Vec<(Token, usize)>, ExprError> {
    let chars: Vec<char> = text.chars().collect();
    let syntax = |position: usize, message: String| ExprError::Syntax {
        expr: text.to_string(),
        position,
        message,
    };
    let mut tokens = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let start = i;
        let token = match c {
            ' ' | '\t' | '\n' | '\r' => {
                i += 1;
                continue;
            }
            '+' => Token::Plus,
            '-' => Token::Minus,
            '*' if chars.get(i + 1) == Some(&'*') => {
                i += 1;
                Token::Power
            }
            '*' => Token::Star,
            '/' => Token::Slash,
            '^' => Token::Power,
            '(' => Token::Open,
            ')' => Token::Close,
            ',' => Token::Comma,
            c if c.is_ascii_digit() || c == '.' => {
                while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
                    i += 1;
                }
                if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
                    let mut j = i + 1;
                    if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
                        j += 1;
                    }
                    if j < chars.len() && chars[j].is_ascii_digit() {
                        i = j;
                        while i < chars.len() && chars[i].is_ascii_digit() {
                            i += 1;
                        }
                    }
                }
                let s: String = chars[start..i].iter().collect();
                let v: f64 = s
                    .parse()
                    .map_err(|_| syntax(start, format!("'{s}' is not a number")))?;
                if !v.is_finite() {
                    return Err(ExprError::NonFinite {
                        expr: text.to_string(),
                        value: v,
                        position: start,
                    });
                }
                tokens.push((Token::Number(v), start));
                continue;
            }
            c if c.is_alphabetic() || c == '_' => {
                while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                    i += 1;
                }
                tokens.push((Token::Name(chars[start..i].iter().collect()), start));
                continue;
            }
            c => return Err(syntax(start, format!("unexpected character '{c}'"))),
        };
        tokens.push((token, start));
        i += 1;
    }
    tokens.push((Token::End, chars.len()));
    Ok(tokens)
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use num_dual::Dual64;

    use super::super::{ExprError, TapeBuilder};

    fn eval(text: &str, x: f64) -> f64 {
        let params = BTreeMap::from([("a".to_string(), 2.0)]);
        let mut b = TapeBuilder::new(&["x".to_string()], &params);
        b.add(text).unwrap();
        let t = b.finish();
        let mut out = [0.0];
        t.eval(&[x], &mut out);
        out[0]
    }

    fn err(text: &str) -> ExprError {
        let mut b = TapeBuilder::new(&["x".to_string()], &BTreeMap::new());
        b.add(text).unwrap_err()
    }

    #[test]
    fn precedence_and_associativity_follow_the_usual_rules() {
        assert_eq!(eval("1 + 2 * 3", 0.0), 7.0);
        assert_eq!(eval("-x**2", 3.0), -9.0);
        assert_eq!(eval("-x^2", 3.0), -9.0);
        assert_eq!(eval("2**3**2", 0.0), 512.0);
        assert_eq!(eval("2**-1", 0.0), 0.5);
        assert_eq!(eval("x/2/2", 8.0), 2.0);
        assert_eq!(eval("x - 1 - 1", 3.0), 1.0);
        assert_eq!(eval("(1 + x) * a", 1.0), 4.0);
        assert_eq!(eval("+x", 1.5), 1.5);
        assert_eq!(eval("1e-3 * 2.5E2 + .5", 0.0), 0.75);
        assert_eq!(eval("x**(1/2)", 9.0), 3.0);
        assert_eq!(eval("x**x", 2.0), 4.0);
        assert_eq!(eval("pi", 0.0), std::f64::consts::PI);
    }

    #[test]
    fn functions_agree_with_std() {
        let x: f64 = 0.3;
        for (text, want) in [
            ("sin(x)", x.sin()),
            ("cos(x)", x.cos()),
            ("tan(x)", x.tan()),
            ("exp(x)", x.exp()),
            ("log(x)", x.ln()),
            ("ln(x)", x.ln()),
            ("sqrt(x)", x.sqrt()),
            ("sinh(x)", x.sinh()),
            ("cosh(x)", x.cosh()),
            ("tanh(x)", x.tanh()),
            ("atan2(x, -1)", x.atan2(-1.0)),
            ("abs(-x)", x),
            ("Abs(x - 1)", 0.7),
            ("sign(-x)", -1.0),
            (
                "asin(x) + acos(x) + atan(x)",
                x.asin() + x.acos() + x.atan(),
            ),
        ] {
            assert!((eval(text, x) - want).abs() < 1e-15, "{text}");
        }
    }

    #[test]
    fn dual_numbers_give_the_exact_derivative() {
        let params = BTreeMap::new();
        let mut b = TapeBuilder::new(&["x".to_string(), "y".to_string()], &params);
        b.add("x**3 * sin(y) + atan2(y, x) + sqrt(x) / y").unwrap();
        let t = b.finish();
        let (x, y) = (1.3_f64, 0.7_f64);
        let mut out = [Dual64::from(0.0)];
        t.eval(&[Dual64::from(x).derivative(), Dual64::from(y)], &mut out);
        let want = 3.0 * x * x * y.sin() - y / (x * x + y * y) + 0.5 / (x.sqrt() * y);
        assert!((out[0].eps - want).abs() < 1e-13);
        assert!((out[0].re - (x.powi(3) * y.sin() + y.atan2(x) + x.sqrt() / y)).abs() < 1e-15);
    }

    #[test]
    fn fractional_powers_above_one_are_smooth_at_zero() {
        let mut b = TapeBuilder::new(&["x".to_string()], &BTreeMap::new());
        b.add("x**1.5 + x**(5/2)").unwrap();
        let t = b.finish();
        let mut out = [Dual64::from(0.0)];
        t.eval(&[Dual64::from(0.0).derivative()], &mut out);
        assert_eq!((out[0].re, out[0].eps), (0.0, 0.0));
        t.eval(&[Dual64::from(4.0).derivative()], &mut out);
        assert!((out[0].re - 40.0).abs() < 1e-12 && (out[0].eps - (3.0 + 20.0)).abs() < 1e-12);
    }

    #[test]
    fn shared_subexpressions_and_constants_are_computed_once() {
        let params = BTreeMap::from([("m".to_string(), 2.0), ("l".to_string(), 0.5)]);
        let mut b = TapeBuilder::new(&["q".to_string()], &params);
        b.add("m * l**2 * cos(q)").unwrap();
        b.add("m * l**2 * cos(q) + sin(q)").unwrap();
        let t = b.finish();
        // q, cos q, 0.5 (m l^2 folded), the product, sin q, the sum.
        assert_eq!(t.node_count(), 6);
        let mut out = [0.0; 2];
        t.eval(&[0.2], &mut out);
        assert!((out[1] - (0.5 * 0.2f64.cos() + 0.2f64.sin())).abs() < 1e-15);
    }

    #[test]
    fn errors_name_the_expression_and_the_position() {
        match err("cos(x +)") {
            ExprError::Syntax { expr, position, .. } => {
                assert_eq!(expr, "cos(x +)");
                assert_eq!(position, 7);
            }
            e => panic!("{e}"),
        }
        match err("2 * y") {
            ExprError::UnknownSymbol { name, position, .. } => {
                assert_eq!((name.as_str(), position), ("y", 4));
            }
            e => panic!("{e}"),
        }
        assert!(matches!(
            err("foo(x)"),
            ExprError::UnknownFunction { position: 0, .. }
        ));
        assert!(matches!(err("atan2(x)"), ExprError::UnknownFunction { .. }));
        assert!(matches!(
            err("sin(x, x)"),
            ExprError::UnknownFunction { .. }
        ));
        assert!(matches!(err(""), ExprError::Syntax { .. }));
        assert!(matches!(err("x x"), ExprError::Syntax { position: 2, .. }));
        assert!(matches!(err("(x"), ExprError::Syntax { position: 2, .. }));
        assert!(matches!(
            err("x $ 2"),
            ExprError::Syntax { position: 2, .. }
        ));
        assert!(matches!(err("1e999"), ExprError::NonFinite { .. }));
        assert!(matches!(err("log(0)"), ExprError::NonFinite { .. }));
        assert!(matches!(
            err("1/0"),
            ExprError::NonFinite { position: 1, .. }
        ));
        assert!(matches!(
            err("1.2.3"),
            ExprError::Syntax { position: 0, .. }
        ));
        let text = err("2 * y").to_string();
        assert!(
            text.contains("'y'") && text.contains("'2 * y'") && text.contains("position 4"),
            "{text}"
        );
    }
}
