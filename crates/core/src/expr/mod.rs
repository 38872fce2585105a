//! Plants as text: a small expression language, compiled once to a flat tape and evaluated
//! generically over the scalar, so that the same tape gives values (`f64`) and exact
//! derivatives (dual numbers, forward-mode AD).
//!
//! # The language
//!
//! * numbers (`2`, `0.5`, `1e-3`), named variables and parameters (`theta`, `m_p`, `q1`),
//!   the constant `pi` (a variable or parameter of that name takes precedence);
//! * `+ - * /`, powers `^` or `**` (right-associative, binding tighter than unary minus:
//!   `-x**2 = -(x**2)`, and `2**-1 = 0.5`), parentheses;
//! * functions `sin cos tan exp log sqrt sinh cosh tanh atan2 abs`, and the spellings sympy
//!   prints (`Abs`, `ln`, `asin acos atan`, `sign`).
//!
//! Parameters are folded into the tape as constants when it is compiled, and so is every
//! subexpression of constants; repeated subexpressions (`cos(theta)` in every entry of a
//! mass matrix) are computed once per evaluation (the tape is hash-consed). An integer power
//! becomes a product chain (`x**2 = x*x`), exact on dual numbers too.
//!
//! # Example
//!
//! ```
//! use stinv::expr::TapeBuilder;
//! use num_dual::Dual64;
//! use std::collections::BTreeMap;
//!
//! let params = BTreeMap::from([("l".to_string(), 0.5)]);
//! let mut b = TapeBuilder::new(&["theta".to_string()], &params);
//! b.add("l * sin(theta)**2")?;
//! let tape = b.finish();
//! let mut out = [0.0];
//! tape.eval(&[1.0f64], &mut out);
//! assert!((out[0] - 0.5 * 1.0f64.sin().powi(2)).abs() < 1e-15);
//! // The exact derivative l * 2 sin cos through the same tape.
//! let mut d = [Dual64::from(0.0)];
//! tape.eval(&[Dual64::from(1.0).derivative()], &mut d);
//! assert!((d[0].eps - 0.5 * (2.0f64).sin()).abs() < 1e-15);
//! # Ok::<(), stinv::expr::ExprError>(())
//! ```

mod parse;
mod tape;

pub use tape::{Tape, TapeBuilder};

/// The longest excerpt of an expression an error message shows (characters); the error's
/// `expr` field keeps the whole text.
pub const EXCERPT_CHARS: usize = 60;

/// At most [`EXCERPT_CHARS`] characters of `text` around the character `position`, with `...`
/// where it is cut and the full length, so that a message about a 900,000-character expression
/// stays one line.
pub fn excerpt(text: &str, position: usize) -> String {
    let len = text.chars().count();
    if len <= EXCERPT_CHARS {
        return text.to_string();
    }
    let half = EXCERPT_CHARS / 2;
    let start = position.saturating_sub(half).min(len - EXCERPT_CHARS);
    let body: String = text.chars().skip(start).take(EXCERPT_CHARS).collect();
    let head = if start > 0 { "..." } else { "" };
    let tail = if start + EXCERPT_CHARS < len {
        "..."
    } else {
        ""
    };
    format!("{head}{body}{tail} ({len} characters)")
}

/// Errors of compiling an expression. Every variant names the expression and the (0-based,
/// in characters) position of the offending token; the message shows an excerpt of a long
/// expression around that position ([`excerpt`]), the `expr` field the whole text.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExprError {
    /// The text is not an expression of the language.
    #[error("cannot parse expression '{}' at position {position}: {message}", excerpt(expr, *position))]
    Syntax {
        /// The expression.
        expr: String,
        /// Where (character index).
        position: usize,
        /// What was expected or found.
        message: String,
    },
    /// A name that is neither a variable, a parameter, nor `pi`.
    #[error(
        "unknown symbol '{}' in expression '{}' at position {position} (known: {})",
        excerpt(name, 0), excerpt(expr, *position), excerpt(known, 0)
    )]
    UnknownSymbol {
        /// The expression.
        expr: String,
        /// The name.
        name: String,
        /// Where.
        position: usize,
        /// The variables and parameters, comma separated.
        known: String,
    },
    /// A function the language does not have, or called with the wrong number of arguments.
    #[error("unknown function '{}' in expression '{}' at position {position}: {message}", excerpt(name, 0), excerpt(expr, *position))]
    UnknownFunction {
        /// The expression.
        expr: String,
        /// The name.
        name: String,
        /// Where.
        position: usize,
        /// The functions known, or the arity expected.
        message: String,
    },
    /// A number in the text or a parameter that is not finite (or a constant subexpression
    /// that evaluates to a non-finite value, such as `log(0)`).
    #[error("non-finite value {value} in expression '{}' at position {position}", excerpt(expr, *position))]
    NonFinite {
        /// The expression.
        expr: String,
        /// The value.
        value: f64,
        /// Where.
        position: usize,
    },
    /// A function that is not differentiable where its argument vanishes (`abs`, `sign`), of
    /// an argument that is not constant, in a tape that must be smooth (a plant's model: the
    /// stable inverse needs its Jacobians, and a kink crossed along the motion gave a converged
    /// inverse that does not track, or an output linear at rest but not along the move).
    #[error(
        "'{name}' at position {position} in expression '{}' is not smooth where its argument crosses 0; a plant's model must be smooth for its stable inverse (use a smooth approximation, e.g. tanh(v/eps) for sign(v), sqrt(v^2 + eps^2) for abs(v))",
        excerpt(expr, *position)
    )]
    NonSmooth {
        /// The expression.
        expr: String,
        /// The function (`abs`, `Abs`, `sign`).
        name: String,
        /// Where.
        position: usize,
    },
}
