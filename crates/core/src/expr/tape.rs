//! The flat tape: nodes in evaluation order, each referring to earlier ones, hash-consed and
//! constant-folded while it is built; evaluated over any [`Scalar`].

use std::collections::{BTreeMap, HashMap};

use super::parse::Parser;
use super::ExprError;
use crate::system::Scalar;

/// A function of one argument.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Fun {
    Sin,
    Cos,
    Tan,
    Exp,
    Ln,
    Sqrt,
    Sinh,
    Cosh,
    Tanh,
    Asin,
    Acos,
    Atan,
    Abs,
    Sign,
}

impl Fun {
    /// Whether the function is smooth wherever it is finite (`abs` and `sign` are not at 0).
    pub(crate) fn is_smooth(self) -> bool {
        !matches!(self, Fun::Abs | Fun::Sign)
    }

    /// The function of a name (the language's and sympy's spellings).
    pub(crate) fn from_name(name: &str) -> Option<Fun> {
        Some(match name {
            "sin" => Fun::Sin,
            "cos" => Fun::Cos,
            "tan" => Fun::Tan,
            "exp" => Fun::Exp,
            "log" | "ln" => Fun::Ln,
            "sqrt" => Fun::Sqrt,
            "sinh" => Fun::Sinh,
            "cosh" => Fun::Cosh,
            "tanh" => Fun::Tanh,
            "asin" => Fun::Asin,
            "acos" => Fun::Acos,
            "atan" => Fun::Atan,
            "abs" | "Abs" => Fun::Abs,
            "sign" => Fun::Sign,
            _ => return None,
        })
    }

    #[inline]
    fn apply<T: Scalar>(self, x: T) -> T {
        match self {
            Fun::Sin => x.sin(),
            Fun::Cos => x.cos(),
            Fun::Tan => x.tan(),
            Fun::Exp => x.exp(),
            Fun::Ln => x.ln(),
            Fun::Sqrt => x.sqrt(),
            Fun::Sinh => x.sinh(),
            Fun::Cosh => x.cosh(),
            Fun::Tanh => x.tanh(),
            Fun::Asin => x.asin(),
            Fun::Acos => x.acos(),
            Fun::Atan => x.atan(),
            // |x| and sign(x) are differentiated away from 0 (the derivative of |x| at 0 is
            // taken as +1, of sign(x) as 0 everywhere).
            Fun::Abs => {
                if x.re() < 0.0 {
                    -x
                } else {
                    x
                }
            }
            Fun::Sign => T::from(if x.re() > 0.0 {
                1.0
            } else if x.re() < 0.0 {
                -1.0
            } else {
                0.0
            }),
        }
    }
}

/// One node of the tape; the `u32`s are indices of earlier nodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Op {
    Const(f64),
    Var(u32),
    Add(u32, u32),
    Sub(u32, u32),
    Mul(u32, u32),
    Div(u32, u32),
    Neg(u32),
    /// `x^n` for an integer constant `n`.
    PowI(u32, i32),
    /// `x^p` for a constant `p`.
    PowF(u32, f64),
    /// `x^y`.
    Pow(u32, u32),
    Atan2(u32, u32),
    Fun(Fun, u32),
    /// `sin x` here and `cos x` in the next node (both wanted: one `sin_cos` call).
    SinCos(u32),
    /// The second value of the node before (written by it).
    Second,
}

impl Op {
    /// A hashable key (constants by their bits).
    fn key(&self) -> (u8, u64, u64) {
        let w = |a: u32| u64::from(a);
        match *self {
            Op::Const(c) => (0, c.to_bits(), 0),
            Op::Var(i) => (1, w(i), 0),
            Op::Add(a, b) => (2, w(a.min(b)), w(a.max(b))),
            Op::Sub(a, b) => (3, w(a), w(b)),
            Op::Mul(a, b) => (4, w(a.min(b)), w(a.max(b))),
            Op::Div(a, b) => (5, w(a), w(b)),
            Op::Neg(a) => (6, w(a), 0),
            Op::PowI(a, n) => (7, w(a), n as u64),
            Op::PowF(a, p) => (8, w(a), p.to_bits()),
            Op::Pow(a, b) => (9, w(a), w(b)),
            Op::Atan2(a, b) => (10, w(a), w(b)),
            Op::Fun(f, a) => (11 + f as u8, w(a), 0),
            Op::SinCos(a) => (100, w(a), 0),
            Op::Second => (101, 0, 0),
        }
    }

    /// The nodes this one reads.
    fn args(&self) -> [Option<u32>; 2] {
        match *self {
            Op::Const(_) | Op::Var(_) | Op::Second => [None, None],
            Op::Neg(a) | Op::PowI(a, _) | Op::PowF(a, _) | Op::Fun(_, a) | Op::SinCos(a) => {
                [Some(a), None]
            }
            Op::Add(a, b)
            | Op::Sub(a, b)
            | Op::Mul(a, b)
            | Op::Div(a, b)
            | Op::Pow(a, b)
            | Op::Atan2(a, b) => [Some(a), Some(b)],
        }
    }

    /// The same op reading nodes `a` (first argument) and `b` (second).
    fn with_args(self, a: u32, b: u32) -> Op {
        match self {
            Op::Const(_) | Op::Var(_) | Op::Second => self,
            Op::SinCos(_) => Op::SinCos(a),
            Op::Add(..) => Op::Add(a, b),
            Op::Sub(..) => Op::Sub(a, b),
            Op::Mul(..) => Op::Mul(a, b),
            Op::Div(..) => Op::Div(a, b),
            Op::Neg(_) => Op::Neg(a),
            Op::PowI(_, n) => Op::PowI(a, n),
            Op::PowF(_, p) => Op::PowF(a, p),
            Op::Pow(..) => Op::Pow(a, b),
            Op::Atan2(..) => Op::Atan2(a, b),
            Op::Fun(f, _) => Op::Fun(f, a),
        }
    }

    fn remap(self, m: &[u32]) -> Op {
        let r = |a: u32| m[a as usize];
        match self {
            Op::Const(_) | Op::Var(_) | Op::Second => self,
            Op::SinCos(a) => Op::SinCos(r(a)),
            Op::Add(a, b) => Op::Add(r(a), r(b)),
            Op::Sub(a, b) => Op::Sub(r(a), r(b)),
            Op::Mul(a, b) => Op::Mul(r(a), r(b)),
            Op::Div(a, b) => Op::Div(r(a), r(b)),
            Op::Neg(a) => Op::Neg(r(a)),
            Op::PowI(a, n) => Op::PowI(r(a), n),
            Op::PowF(a, p) => Op::PowF(r(a), p),
            Op::Pow(a, b) => Op::Pow(r(a), r(b)),
            Op::Atan2(a, b) => Op::Atan2(r(a), r(b)),
            Op::Fun(f, a) => Op::Fun(f, r(a)),
        }
    }
}

/// Evaluate one node given the values of the earlier ones.
#[inline(always)]
fn apply<T: Scalar>(op: Op, v: &[T], vars: &[T]) -> T {
    let g = |a: u32| v[a as usize];
    match op {
        Op::Const(c) => T::from(c),
        Op::Var(i) => vars[i as usize],
        Op::Add(a, b) => g(a) + g(b),
        Op::Sub(a, b) => g(a) - g(b),
        Op::Mul(a, b) => g(a) * g(b),
        Op::Div(a, b) => g(a) / g(b),
        Op::Neg(a) => -g(a),
        Op::PowI(a, n) => match n {
            2 => g(a) * g(a),
            3 => g(a) * g(a) * g(a),
            -1 => g(a).recip(),
            _ => g(a).powi(n),
        },
        Op::PowF(a, p) => {
            let x = g(a);
            if p == 0.5 {
                x.sqrt()
            } else if p > 1.0 && x.re() == 0.0 {
                // x^p and its derivative p x^(p-1) vanish at 0 for p > 1 (num-dual's powf
                // would form inf * 0 there).
                x * T::from(0.0)
            } else {
                x.powf(p)
            }
        }
        Op::Pow(a, b) => g(a).powd(g(b)),
        Op::Atan2(a, b) => g(a).atan2(g(b)),
        Op::Fun(f, a) => f.apply(g(a)),
        // Evaluated by the tape's loop (both values at once); never folded.
        Op::SinCos(a) => g(a).sin(),
        Op::Second => T::from(0.0),
    }
}

/// Builds a [`Tape`]: expressions over the named variables, with the parameters folded in.
#[derive(Debug)]
pub struct TapeBuilder {
    variables: Vec<String>,
    parameters: BTreeMap<String, f64>,
    nodes: Vec<Op>,
    index: HashMap<(u8, u64, u64), u32>,
    outputs: Vec<u32>,
    smooth: bool,
}

impl TapeBuilder {
    /// A builder for expressions in `variables` (evaluated in this order) and `parameters`
    /// (folded in as constants). A variable shadows a parameter of the same name.
    pub fn new(variables: &[String], parameters: &BTreeMap<String, f64>) -> Self {
        Self {
            variables: variables.to_vec(),
            parameters: parameters.clone(),
            nodes: Vec::new(),
            index: HashMap::new(),
            outputs: Vec::new(),
            smooth: false,
        }
    }

    /// Refuse the functions that are not smooth (`abs`, `sign`) of a non-constant argument in
    /// every expression added from now on ([`ExprError::NonSmooth`]): a plant's model.
    pub fn require_smooth(&mut self) {
        self.smooth = true;
    }

    /// Whether non-smooth functions are refused ([`TapeBuilder::require_smooth`]).
    pub(crate) fn smooth_only(&self) -> bool {
        self.smooth
    }

    /// Compile `text` as the next output; returns its index.
    ///
    /// # Errors
    /// [`ExprError`] naming the expression and the position: a syntax error, an unknown
    /// symbol or function, a non-finite number or parameter.
    pub fn add(&mut self, text: &str) -> Result<usize, ExprError> {
        let node = Parser::new(text, self)?.parse()?;
        self.outputs.push(node);
        Ok(self.outputs.len() - 1)
    }

    /// The constant `value` as the next output (a number entry of a model).
    ///
    /// # Errors
    /// [`ExprError::NonFinite`] for a NaN or infinite value.
    pub fn add_constant(&mut self, value: f64) -> Result<usize, ExprError> {
        if !value.is_finite() {
            return Err(ExprError::NonFinite {
                expr: value.to_string(),
                value,
                position: 0,
            });
        }
        let node = self.push(Op::Const(value));
        self.outputs.push(node);
        Ok(self.outputs.len() - 1)
    }

    /// The variable of a name, if any.
    pub(crate) fn variable(&self, name: &str) -> Option<u32> {
        self.variables
            .iter()
            .position(|v| v == name)
            .map(|i| i as u32)
    }

    /// The parameter of a name, if any.
    pub(crate) fn parameter(&self, name: &str) -> Option<f64> {
        self.parameters.get(name).copied()
    }

    /// The variables and parameters, for error messages.
    pub(crate) fn known(&self) -> String {
        let mut names: Vec<&str> = self.variables.iter().map(String::as_str).collect();
        names.extend(self.parameters.keys().map(String::as_str));
        names.join(", ")
    }

    /// The constant value of a node, if it is one.
    pub(crate) fn constant(&self, node: u32) -> Option<f64> {
        match self.nodes[node as usize] {
            Op::Const(c) => Some(c),
            _ => None,
        }
    }

    /// Append `op` (or find the equal node already there); constants are folded.
    pub(crate) fn push(&mut self, op: Op) -> u32 {
        let folded = match op.args() {
            [None, None] => op,
            args => {
                let consts: Option<Vec<f64>> =
                    args.iter().flatten().map(|&a| self.constant(a)).collect();
                match consts {
                    Some(c) => {
                        // The op reading its arguments from a two-value scratch.
                        let values = [c[0], *c.get(1).unwrap_or(&c[0])];
                        Op::Const(apply::<f64>(op.with_args(0, 1), &values, &[]))
                    }
                    None => op,
                }
            }
        };
        let key = folded.key();
        if let Some(&i) = self.index.get(&key) {
            return i;
        }
        let i = self.nodes.len() as u32;
        self.nodes.push(folded);
        self.index.insert(key, i);
        i
    }

    /// The tape: only the nodes the outputs need, in evaluation order.
    pub fn finish(self) -> Tape {
        let mut live = vec![false; self.nodes.len()];
        for &o in &self.outputs {
            live[o as usize] = true;
        }
        for i in (0..self.nodes.len()).rev() {
            if live[i] {
                for a in self.nodes[i].args().into_iter().flatten() {
                    live[a as usize] = true;
                }
            }
        }
        // Pair sin x and cos x of the same x into one sin_cos node (and its second value).
        let mut partner = vec![None; self.nodes.len()];
        for (i, op) in self.nodes.iter().enumerate() {
            if let (true, Op::Fun(Fun::Sin, a)) = (live[i], op) {
                if let Some(&c) = self.index.get(&Op::Fun(Fun::Cos, *a).key()) {
                    if live[c as usize] {
                        partner[i] = Some(c as usize);
                        partner[c as usize] = Some(i);
                    }
                }
            }
        }
        let mut map = vec![u32::MAX; self.nodes.len()];
        let mut nodes = Vec::new();
        for (i, op) in self.nodes.iter().enumerate() {
            if !live[i] || map[i] != u32::MAX {
                continue;
            }
            match (partner[i], op) {
                (Some(other), Op::Fun(f, a)) => {
                    let k = nodes.len() as u32;
                    nodes.push(Op::SinCos(map[*a as usize]));
                    nodes.push(Op::Second);
                    let (sin, cos) = if *f == Fun::Sin {
                        (i, other)
                    } else {
                        (other, i)
                    };
                    map[sin] = k;
                    map[cos] = k + 1;
                }
                _ => {
                    map[i] = nodes.len() as u32;
                    nodes.push(op.remap(&map));
                }
            }
        }
        Tape {
            outputs: self.outputs.iter().map(|&o| map[o as usize]).collect(),
            n_vars: self.variables.len(),
            nodes,
        }
    }
}

/// A compiled set of expressions over `n` variables: evaluate with [`Tape::eval`] on `f64`
/// or on dual numbers (exact derivatives).
#[derive(Debug, Clone, PartialEq)]
pub struct Tape {
    nodes: Vec<Op>,
    outputs: Vec<u32>,
    n_vars: usize,
}

impl Tape {
    /// The number of outputs.
    pub fn len(&self) -> usize {
        self.outputs.len()
    }

    /// Whether there are no outputs.
    pub fn is_empty(&self) -> bool {
        self.outputs.is_empty()
    }

    /// The number of nodes evaluated per call (after folding and sharing).
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// The number of variables.
    pub fn variable_count(&self) -> usize {
        self.n_vars
    }

    /// Evaluate every output at `vars` into `out` (`vars.len()` = the number of variables,
    /// `out.len()` = the number of outputs; shorter slices leave the rest unset).
    #[inline]
    pub fn eval<T: Scalar>(&self, vars: &[T], out: &mut [T]) {
        // Small tapes on the stack (no allocation), large ones in a vector.
        match self.nodes.len() {
            0..=32 => self.eval_in(vars, out, &mut [T::from(0.0); 32]),
            33..=64 => self.eval_in(vars, out, &mut [T::from(0.0); 64]),
            65..=128 => self.eval_in(vars, out, &mut [T::from(0.0); 128]),
            len => self.eval_in(vars, out, &mut vec![T::from(0.0); len]),
        }
    }

    #[inline(always)]
    fn eval_in<T: Scalar>(&self, vars: &[T], out: &mut [T], buf: &mut [T]) {
        assert!(
            vars.len() >= self.n_vars,
            "{} variables given, the tape reads {}",
            vars.len(),
            self.n_vars
        );
        for (i, &op) in self.nodes.iter().enumerate() {
            match op {
                Op::SinCos(a) => {
                    let (sin, cos) = buf[a as usize].sin_cos();
                    buf[i] = sin;
                    buf[i + 1] = cos;
                }
                Op::Second => {}
                _ => buf[i] = apply(op, &buf[..i], vars),
            }
        }
        for (o, &i) in out.iter_mut().zip(&self.outputs) {
            *o = buf[i as usize];
        }
    }
}
