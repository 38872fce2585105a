//! Mechanical plants with several inputs and outputs: `M(q) q'' + f(q, q') = B(q) u` with
//! `B(q)` of `n` rows and `m` columns and `y = C q` with `m` rows, given as text like the
//! single-input [`MechanicalSpec`](super::MechanicalSpec), and their normal form
//! ([`VectorNormalForm`]).
//!
//! * Coordinates: `[C; N]` invertible, with `N` the model's own rows (`internal`) or the unit
//!   rows of the coordinates the outputs do not pick (Gaussian elimination of `C` with
//!   complete pivoting picks one coordinate per output), so that `q = E y + P eta`,
//!   `eta = N q`, and the internal state `w = (eta, eta')` of size `2 (n - m)`.
//! * Vector relative degree `(2, .., 2)`: the decoupling matrix `C M^{-1} B` must be
//!   invertible; it is checked at the equilibrium of `y = 0` when the plant is built
//!   ([`MimoMechanicalError::SingularDecoupling`] names its condition number); along the
//!   solution an exactly singular solve is an error, a nearly singular one gives large inputs
//!   (check [`MimoMechanicalPlant::decoupling_condition`] on the desired state).
//! * The reference dynamics and the input by one linear solve, as for one input: with
//!   `q = E y_d + P eta`, the `n` equations `[M P, -B] (eta'', u) = -f - M E y_d''` in the `n`
//!   unknowns `(eta'', u)`.
//! * The equilibria `w*(c)`: Newton's method on `f(E c + P eta, 0) = B u` in `(eta, u)`,
//!   from the least-norm configuration `q = C^+ c` with the least-squares balancing input.
//!
//! # Example: the PVTOL aircraft
//!
//! The planar vertical take-off and landing aircraft of Hauser, Sastry & Meyer (1992) with
//! gravity 1: thrust `u0` along the body axis, rolling moment `u1` coupled into the lateral
//! force by `eps`, outputs the position `(x, z)`. Its zero dynamics at hover are the roll
//! `eps th'' = sin th`: a saddle `+-1/sqrt(eps)`.
//!
//! ```
//! use stinv::plants::mimo_mechanical::MimoMechanicalSpec;
//! use stinv::system::{vector_linearisation, VectorNormalForm};
//!
//! let spec: MimoMechanicalSpec = toml::from_str(r#"
//!     q = ["x", "z", "th"]
//!     mass = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
//!     forces = [0, 1, 0]
//!     input = [["-sin(th)", "eps*cos(th)"], ["cos(th)", "eps*sin(th)"], [0, 1]]
//!     output = ["x", "z"]
//!     parameters = { eps = 0.1 }
//! "#)?;
//! let plant = spec.plant()?;
//! assert_eq!(plant.relative_degrees(), [2, 2]);
//! let (_, a) = vector_linearisation(&plant, &[0.0, 0.0])?;
//! // w = (th, th'): th'' = th / eps at hover.
//! assert!((a[(1, 0)] - 10.0).abs() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector};
use num_dual::Dual64;
use serde::{Deserialize, Serialize};

use super::expression::{
    check_names, compile_tape, eval_at, linear_row, relative_pivot, Entry, ExpressionError,
};
use crate::diagnostic::{Category, Diagnose, Diagnosis, Field};
use crate::expr::Tape;
use crate::linalg::{solve_in_place, solve_rows_in_place, Newton, NewtonError, Scalar};
use crate::system::{Jet, SystemError, VectorNormalForm};

/// Errors of a mechanical plant with several inputs and outputs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MimoMechanicalError {
    /// The text does not compile, or its sizes do not fit.
    #[error(transparent)]
    Spec(#[from] ExpressionError),
    /// More outputs than coordinates, or none.
    #[error("{outputs} outputs for {coordinates} coordinates: a square plant needs 1 to n outputs (and as many inputs)")]
    Outputs {
        /// The number of outputs.
        outputs: usize,
        /// The number of coordinates.
        coordinates: usize,
    },
    /// The input matrix has rows of another length than the number of outputs.
    #[error("input must have {coordinates} rows of {outputs} entries (one column per input, as many inputs as outputs), got rows of lengths {lengths:?}")]
    InputShape {
        /// The number of coordinates.
        coordinates: usize,
        /// The number of outputs.
        outputs: usize,
        /// The rows' lengths.
        lengths: Vec<usize>,
    },
    /// The output rows (with the internal rows, if given) are not independent.
    #[error("the rows of y = C q{} are linearly dependent (smallest relative pivot {pivot:e}): no coordinates q = E y + P eta", if *with_internal { " and of internal" } else { "" })]
    DependentOutputs {
        /// The smallest relative pivot of the elimination.
        pivot: f64,
        /// Whether the model's own internal rows were part of it.
        with_internal: bool,
    },
    /// The decoupling matrix `C M^{-1} B` is singular: some output is not reached by the
    /// inputs in its second derivative (no vector relative degree `(2, .., 2)`).
    #[error("the decoupling matrix C M^-1 B at q = {q:?} is singular (condition number {condition:.3e}): the inputs do not reach every output's second derivative independently (no vector relative degree (2, .., 2))")]
    SingularDecoupling {
        /// Where.
        q: Vec<f64>,
        /// Its condition number (`inf` when exactly singular).
        condition: f64,
    },
    /// A linear solve of the dynamics failed along the solution.
    #[error("the {what} is singular at q = {q:?}")]
    Singular {
        /// `"mass matrix"` or `"matrix [M P, -B] of the normal form"`.
        what: &'static str,
        /// Where.
        q: Vec<f64>,
    },
    /// No equilibrium at the constant outputs.
    #[error("no equilibrium with the outputs held at {c:?}: Newton's method on f(q, 0) = B(q) u stopped at residual {residual:e}")]
    NoEquilibrium {
        /// The outputs.
        c: Vec<f64>,
        /// The last residual.
        residual: f64,
    },
}

impl Diagnose for MimoMechanicalError {
    fn diagnose(&self) -> Diagnosis {
        let d = Diagnosis::new(Category::Parameter, self);
        match self {
            MimoMechanicalError::Spec(e) => e.diagnose(),
            MimoMechanicalError::SingularDecoupling { condition, .. } => {
                d.with("condition", Field::Float(*condition))
            }
            MimoMechanicalError::Singular { .. } => Diagnosis::new(Category::Numerical, self),
            _ => d,
        }
    }
}

/// `[system] kind = "mechanical"` with several inputs and outputs: the plant
/// `M(q) q'' + f(q, q') = B(q) u`, `y = C q`, as numbers and expressions in the coordinates
/// `q`, the rates `dq` and the `parameters` (the fields of
/// [`MechanicalSpec`](super::MechanicalSpec), with `input` a matrix and `output` a list).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MimoMechanicalSpec {
    /// The coordinates' names.
    pub q: Vec<String>,
    /// The rates' names (default: each coordinate's name prefixed with `d`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub dq: Vec<String>,
    /// The mass matrix `M(q)`, as rows.
    pub mass: Vec<Vec<Entry>>,
    /// The forces `f(q, q')`: everything but the inertia term, with `M q'' + f = B u`.
    pub forces: Vec<Entry>,
    /// The input matrix `B(q)`: one row per coordinate, one column per input.
    pub input: Vec<Vec<Entry>>,
    /// The outputs, expressions linear in `q` (as many as inputs).
    pub output: Vec<Entry>,
    /// Parameter values by name.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub parameters: BTreeMap<String, f64>,
    /// The internal coordinates `eta = N q`: `n - m` expressions linear in `q` (default: the
    /// coordinates the outputs do not pick).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub internal: Option<Vec<Entry>>,
    /// The inputs' names (default `u0, u1, ..`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inputs: Option<Vec<String>>,
}

impl MimoMechanicalSpec {
    /// Compile the model and build its normal form, checked at the equilibrium of `y = 0`
    /// (mass matrix regular, decoupling matrix regular).
    ///
    /// # Errors
    /// [`MimoMechanicalError`] naming the entry, size or matrix at fault.
    pub fn plant(&self) -> Result<MimoMechanicalPlant, MimoMechanicalError> {
        MimoMechanicalPlant::new(self)
    }
}

/// A compiled [`MimoMechanicalSpec`]: the plant and its normal form ([`VectorNormalForm`]).
#[derive(Debug, Clone)]
pub struct MimoMechanicalPlant {
    spec: MimoMechanicalSpec,
    n: usize,
    m: usize,
    mass: Tape,
    forces: Tape,
    /// `B(q)`, row-major (`n x m`).
    input: Tape,
    c: DMatrix<f64>,
    /// `N` (`(n - m) x n`).
    complement: DMatrix<f64>,
    /// `E` (`n x m`) and `P` (`n x (n - m)`): `[E P] = [C; N]^{-1}`.
    e: DMatrix<f64>,
    p: DMatrix<f64>,
    input_names: Vec<String>,
}

/// Pick one coordinate per output row of `c` by Gaussian elimination with complete pivoting;
/// the others' unit rows complete `c` to coordinates.
fn default_complement(c: &DMatrix<f64>) -> Result<DMatrix<f64>, MimoMechanicalError> {
    let (m, n) = c.shape();
    let mut a = c.clone();
    let scale = a.amax();
    let mut chosen = vec![false; n];
    let mut smallest = f64::INFINITY;
    for k in 0..m {
        let (mut bi, mut bj, mut best) = (k, 0, -1.0);
        for i in k..m {
            for (j, used) in chosen.iter().enumerate() {
                if !used && a[(i, j)].abs() > best {
                    (bi, bj, best) = (i, j, a[(i, j)].abs());
                }
            }
        }
        smallest = smallest.min(best / scale.max(f64::MIN_POSITIVE));
        if best.is_nan() || best <= 1e-12 * scale {
            return Err(MimoMechanicalError::DependentOutputs {
                pivot: smallest.max(0.0),
                with_internal: false,
            });
        }
        a.swap_rows(k, bi);
        chosen[bj] = true;
        for i in k + 1..m {
            let f = a[(i, bj)] / a[(k, bj)];
            for j in 0..n {
                a[(i, j)] -= f * a[(k, j)];
            }
        }
    }
    let free: Vec<usize> = (0..n).filter(|&j| !chosen[j]).collect();
    Ok(DMatrix::from_fn(free.len(), n, |i, j| {
        if j == free[i] {
            1.0
        } else {
            0.0
        }
    }))
}

impl MimoMechanicalPlant {
    /// Compile `spec` (see [`MimoMechanicalSpec::plant`]).
    ///
    /// # Errors
    /// As [`MimoMechanicalSpec::plant`].
    pub fn new(spec: &MimoMechanicalSpec) -> Result<Self, MimoMechanicalError> {
        let n = spec.q.len();
        let m = spec.output.len();
        let shape = |message: String| ExpressionError::Shape { message };
        if n == 0 {
            return Err(shape("q lists no coordinates".into()).into());
        }
        if m == 0 || m > n {
            return Err(MimoMechanicalError::Outputs {
                outputs: m,
                coordinates: n,
            });
        }
        let mut spec = spec.clone();
        check_names(&spec.q, &mut spec.dq, &spec.parameters)?;
        if spec.mass.len() != n || spec.mass.iter().any(|r| r.len() != n) {
            return Err(shape(format!(
                "mass must be {n} x {n} (q has {n} coordinates), got rows of lengths {:?}",
                spec.mass.iter().map(Vec::len).collect::<Vec<_>>()
            ))
            .into());
        }
        if spec.forces.len() != n {
            return Err(shape(format!(
                "forces has {} entries, q has {n} coordinates",
                spec.forces.len()
            ))
            .into());
        }
        if spec.input.len() != n || spec.input.iter().any(|r| r.len() != m) {
            return Err(MimoMechanicalError::InputShape {
                coordinates: n,
                outputs: m,
                lengths: spec.input.iter().map(Vec::len).collect(),
            });
        }
        let input_names = match &spec.inputs {
            None => (0..m).map(|i| format!("u{i}")).collect(),
            Some(names) if names.len() == m => names.clone(),
            Some(names) => {
                return Err(shape(format!(
                    "inputs names {} inputs, the plant has {m}",
                    names.len()
                ))
                .into())
            }
        };
        let both: Vec<String> = spec.q.iter().chain(&spec.dq).cloned().collect();
        let params = &spec.parameters;
        let mass = compile_tape(
            &spec.q,
            params,
            (0..n * n)
                .map(|k| {
                    (
                        format!("mass[{}][{}]", k / n, k % n),
                        &spec.mass[k / n][k % n],
                    )
                })
                .collect(),
        )?;
        let forces = compile_tape(
            &both,
            params,
            (0..n)
                .map(|i| (format!("forces[{i}]"), &spec.forces[i]))
                .collect(),
        )?;
        let input = compile_tape(
            &spec.q,
            params,
            (0..n * m)
                .map(|k| {
                    (
                        format!("input[{}][{}]", k / m, k % m),
                        &spec.input[k / m][k % m],
                    )
                })
                .collect(),
        )?;
        let row = |field: String, e: &Entry| -> Result<Vec<f64>, ExpressionError> {
            let tape = compile_tape(&spec.q, params, vec![(field.clone(), e)])?;
            linear_row(&tape, n, &field, &e.to_string())
        };
        let mut c = DMatrix::zeros(m, n);
        for (i, e) in spec.output.iter().enumerate() {
            let r = row(format!("output[{i}]"), e)?;
            c.row_mut(i).copy_from_slice(&r);
        }
        let (complement, with_internal) = match &spec.internal {
            None => (default_complement(&c)?, false),
            Some(rows) if rows.len() + m != n => {
                return Err(shape(format!(
                    "internal has {} entries; n - m = {} are needed",
                    rows.len(),
                    n - m
                ))
                .into())
            }
            Some(rows) => {
                let mut nm = DMatrix::zeros(n - m, n);
                for (i, e) in rows.iter().enumerate() {
                    let r = row(format!("internal[{i}]"), e)?;
                    nm.row_mut(i).copy_from_slice(&r);
                }
                (nm, true)
            }
        };
        let t = DMatrix::from_fn(n, n, |i, j| {
            if i < m {
                c[(i, j)]
            } else {
                complement[(i - m, j)]
            }
        });
        let pivot = relative_pivot(&t);
        let inv = match t.clone().try_inverse() {
            Some(inv) if pivot >= 1e-12 => inv,
            _ => {
                return Err(MimoMechanicalError::DependentOutputs {
                    pivot,
                    with_internal,
                })
            }
        };
        let e = inv.columns(0, m).into_owned();
        let p = inv.columns(m, n - m).into_owned();
        let plant = Self {
            spec,
            n,
            m,
            mass,
            forces,
            input,
            c,
            complement,
            e,
            p,
            input_names,
        };
        plant.check_at_rest()?;
        Ok(plant)
    }

    /// Finite entries, a regular mass matrix and a regular decoupling matrix at the equilibrium
    /// of `y = 0`.
    fn check_at_rest(&self) -> Result<(), MimoMechanicalError> {
        let (n, m) = (self.n, self.m);
        let zeros = vec![0.0; 2 * n];
        let mut values = vec![0.0f64; n * n];
        self.mass.eval(&zeros[..n], &mut values);
        let mut f = vec![0.0f64; n];
        self.forces.eval(&zeros, &mut f);
        let mut b = vec![0.0f64; n * m];
        self.input.eval(&zeros[..n], &mut b);
        let entries = values
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                (
                    format!("mass[{}][{}]", k / n, k % n),
                    self.spec.mass[k / n][k % n].to_string(),
                    v,
                )
            })
            .chain(
                f.iter()
                    .enumerate()
                    .map(|(i, &v)| (format!("forces[{i}]"), self.spec.forces[i].to_string(), v)),
            )
            .chain(b.iter().enumerate().map(|(k, &v)| {
                (
                    format!("input[{}][{}]", k / m, k % m),
                    self.spec.input[k / m][k % m].to_string(),
                    v,
                )
            }));
        for (field, expr, value) in entries {
            if !value.is_finite() {
                return Err(ExpressionError::NonFiniteAtRest { field, expr, value }.into());
            }
        }
        let c0 = vec![0.0; m];
        let w = self.equilibrium_of(&c0)?;
        let q = self.configuration(&c0, &w.as_slice()[..n - m]);
        let mass = self.mass_at(&q);
        let pivot = relative_pivot(&mass);
        if pivot.is_nan() || pivot < 1e-13 {
            return Err(ExpressionError::SingularMass {
                q: q.iter().copied().collect(),
                pivot,
            }
            .into());
        }
        self.check_decoupling(&q)
    }

    /// [`MimoMechanicalError::SingularDecoupling`] when `C M^{-1} B` at `q` is singular, its
    /// rows and columns equilibrated (a condition number above `1e12`).
    pub fn check_decoupling(&self, q: &DVector<f64>) -> Result<(), MimoMechanicalError> {
        let condition = self.decoupling_condition(q);
        if condition.is_finite() && condition <= 1e12 {
            Ok(())
        } else {
            Err(MimoMechanicalError::SingularDecoupling {
                q: q.iter().copied().collect(),
                condition,
            })
        }
    }

    /// The condition number of the decoupling matrix `C M^{-1} B` at `q`, rows and columns
    /// scaled to unit largest entry (`inf` when singular).
    pub fn decoupling_condition(&self, q: &DVector<f64>) -> f64 {
        let Some(minv) = self.mass_at(q).try_inverse() else {
            return f64::INFINITY;
        };
        let mut g = &self.c * minv * self.input_at(q);
        for mut r in g.row_iter_mut() {
            let s = r.amax();
            if s > 0.0 {
                r /= s;
            }
        }
        for mut col in g.column_iter_mut() {
            let s = col.amax();
            if s > 0.0 {
                col /= s;
            }
        }
        let sv = g.singular_values();
        let (hi, lo) = (sv.max(), sv.min());
        if lo > 0.0 && hi.is_finite() {
            hi / lo
        } else {
            f64::INFINITY
        }
    }

    /// The number of coordinates `n`.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// The specification as compiled (the rates' default names filled in).
    pub fn spec(&self) -> &MimoMechanicalSpec {
        &self.spec
    }

    /// The output matrix `C` of `y = C q`.
    pub fn output_matrix(&self) -> &DMatrix<f64> {
        &self.c
    }

    /// The rows `N` of the internal coordinates `eta = N q`.
    pub fn complement(&self) -> &DMatrix<f64> {
        &self.complement
    }

    /// `q = E y + P eta`.
    pub fn configuration<T: Scalar>(&self, y: &[T], eta: &[T]) -> DVector<T> {
        let mut q = DVector::from_element(self.n, T::from(0.0));
        self.configuration_into(|k| y[k], y.len(), eta, q.as_mut_slice());
        q
    }

    /// `out += E y + P eta` with `y_k = y(k)`, `k < outputs`, into a slice of length `n`.
    fn configuration_into<T: Scalar>(
        &self,
        y: impl Fn(usize) -> T,
        outputs: usize,
        eta: &[T],
        out: &mut [T],
    ) {
        for (i, v) in out.iter_mut().enumerate() {
            for k in 0..outputs {
                *v += y(k) * self.e[(i, k)];
            }
            for (k, ek) in eta.iter().enumerate() {
                *v += *ek * self.p[(i, k)];
            }
        }
    }

    fn mass_at<T: Scalar>(&self, q: &DVector<T>) -> DMatrix<T> {
        let n = self.n;
        let mut m = DMatrix::from_element(n, n, T::from(0.0));
        eval_at(&self.mass, &[q.as_slice()], m.as_mut_slice());
        m.transpose_mut();
        m
    }

    fn forces_at<T: Scalar>(&self, q: &DVector<T>, dq: &DVector<T>) -> DVector<T> {
        let mut f = DVector::from_element(self.n, T::from(0.0));
        eval_at(
            &self.forces,
            &[q.as_slice(), dq.as_slice()],
            f.as_mut_slice(),
        );
        f
    }

    /// `B(q)`, `n x m`.
    fn input_at<T: Scalar>(&self, q: &DVector<T>) -> DMatrix<T> {
        let (n, m) = (self.n, self.m);
        let mut flat = vec![T::from(0.0); n * m];
        eval_at(&self.input, &[q.as_slice()], &mut flat);
        DMatrix::from_row_slice(n, m, &flat)
    }

    /// The equilibrium `w = (eta, 0)` with the outputs at `c`.
    fn equilibrium_of(&self, c: &[f64]) -> Result<DVector<f64>, MimoMechanicalError> {
        let (n, m) = (self.n, self.m);
        let k = n - m;
        let cd: Vec<Dual64> = c.iter().map(|&v| Dual64::from(v)).collect();
        let residual = |z: &[Dual64]| -> Result<Vec<Dual64>, std::convert::Infallible> {
            let q = self.configuration(&cd, &z[..k]);
            let zero = DVector::from_element(n, Dual64::from(0.0));
            let f = self.forces_at(&q, &zero);
            let b = self.input_at(&q);
            Ok((0..n)
                .map(|i| {
                    let mut r = f[i];
                    for j in 0..m {
                        r -= b[(i, j)] * z[k + j];
                    }
                    r
                })
                .collect())
        };
        let no_root = |residual: f64| MimoMechanicalError::NoEquilibrium {
            c: c.to_vec(),
            residual,
        };
        if c.iter().any(|v| !v.is_finite()) {
            return Err(no_root(f64::NAN));
        }
        // Start from the configuration of least norm with these outputs, q = C^+ c (whatever
        // the internal coordinates: rows mixing in an output must not move the start to
        // another branch), with the input that balances the forces there in the least-squares
        // sense (u = 0 makes the Jacobian in eta vanish whenever B depends on q).
        let q_start = self
            .c
            .clone()
            .svd(true, true)
            .solve(&DVector::from_column_slice(c), 1e-14)
            .unwrap_or_else(|_| DVector::zeros(n));
        let eta_start = &self.complement * &q_start;
        let q0 = self.configuration(c, eta_start.as_slice());
        let f0 = self.forces_at(&q0, &DVector::zeros(n));
        let b0 = self.input_at(&q0);
        let finite = f0.iter().chain(b0.iter()).all(|v| v.is_finite());
        let u0 = if finite {
            b0.svd(true, true)
                .solve(&f0, 1e-14)
                .unwrap_or_else(|_| DVector::zeros(m))
        } else {
            DVector::zeros(m)
        };
        let mut start = vec![0.0; n];
        start[..k].copy_from_slice(eta_start.as_slice());
        for (slot, v) in start[k..].iter_mut().zip(u0.iter()) {
            *slot = if v.is_finite() { *v } else { 0.0 };
        }
        match Newton::default().solve(residual, start) {
            Ok(z) => {
                let mut w = DVector::zeros(2 * k);
                w.rows_mut(0, k).copy_from_slice(&z[..k]);
                Ok(w)
            }
            Err(NewtonError::NoRoot { residual, .. }) => Err(no_root(residual)),
            Err(NewtonError::Residual(e)) => match e {},
        }
    }
}

impl VectorNormalForm for MimoMechanicalPlant {
    fn state_dim(&self) -> usize {
        2 * self.n
    }

    fn outputs(&self) -> usize {
        self.m
    }

    fn relative_degrees(&self) -> Vec<usize> {
        vec![2; self.m]
    }

    fn rhs<T: Scalar>(&self, x: &DVector<T>, u: &DVector<T>) -> Result<DVector<T>, SystemError> {
        let n = self.n;
        let q = x.rows(0, n).into_owned();
        let dq = x.rows(n, n).into_owned();
        let mut mass = self.mass_at(&q);
        let mut acc = self.input_at(&q) * u - self.forces_at(&q, &dq);
        if !solve_in_place(&mut mass, &mut acc) {
            return Err(SystemError::new(MimoMechanicalError::Singular {
                what: "mass matrix",
                q: q.iter().map(|v| v.re()).collect(),
            }));
        }
        let mut dx = DVector::from_element(2 * n, T::from(0.0));
        dx.rows_mut(0, n).copy_from(&dq);
        dx.rows_mut(n, n).copy_from(&acc);
        Ok(dx)
    }

    fn output(&self, x: &DVector<f64>) -> DVector<f64> {
        &self.c * x.rows(0, self.n)
    }

    fn internal<T: Scalar>(
        &self,
        w: &DVector<T>,
        jets: &[Jet],
    ) -> Result<(DVector<T>, DVector<T>), SystemError> {
        let (n, m) = (self.n, self.m);
        let k = n - m;
        let zero = T::from(0.0);
        // One work space: q, dq, E y'' and the right-hand side (n each), M (n x n), B (n x m)
        // and [M P, -B] (n x n), all row-major.
        let mut ws = vec![zero; 4 * n + 2 * n * n + n * m];
        let (q, rest) = ws.split_at_mut(n);
        let (dq, rest) = rest.split_at_mut(n);
        let (ey, rest) = rest.split_at_mut(n);
        let (rhs, rest) = rest.split_at_mut(n);
        let (mass, rest) = rest.split_at_mut(n * n);
        let (b, a) = rest.split_at_mut(n * m);
        // q = E y + P eta, q' = E y' + P eta', and E y''.
        let (eta, deta) = w.as_slice().split_at(k);
        let d = |order: usize| move |c: usize| T::from(jets[c].d(order));
        self.configuration_into(d(0), m, eta, q);
        self.configuration_into(d(1), m, deta, dq);
        self.configuration_into(d(2), m, &[], ey);
        eval_at(&self.mass, &[&*q], mass);
        eval_at(&self.input, &[&*q], b);
        eval_at(&self.forces, &[&*q, &*dq], rhs);
        // M P q_eta'' - B u = -(f + M E y''): the unknowns (eta'', u).
        for i in 0..n {
            let row = &mass[i * n..(i + 1) * n];
            let mut v = rhs[i];
            for (mij, eyj) in row.iter().zip(&*ey) {
                v += *mij * *eyj;
            }
            rhs[i] = -v;
            for c in 0..k {
                let mut mp = zero;
                for (l, mil) in row.iter().enumerate() {
                    mp += *mil * self.p[(l, c)];
                }
                a[i * n + c] = mp;
            }
            for c in 0..m {
                a[i * n + k + c] = -b[i * m + c];
            }
        }
        if !solve_rows_in_place(a, rhs) {
            return Err(SystemError::new(MimoMechanicalError::Singular {
                what: "matrix [M P, -B] of the normal form (the decoupling matrix)",
                q: q.iter().map(|v| v.re()).collect(),
            }));
        }
        let dw = DVector::from_iterator(2 * k, w.iter().skip(k).take(k).chain(&rhs[..k]).copied());
        Ok((dw, DVector::from_column_slice(&rhs[k..])))
    }

    fn full_state(&self, w: &DVector<f64>, jets: &[Jet]) -> DVector<f64> {
        let (n, k) = (self.n, self.n - self.m);
        let y: Vec<f64> = jets.iter().map(|j| j.d(0)).collect();
        let dy: Vec<f64> = jets.iter().map(|j| j.d(1)).collect();
        let mut x = DVector::zeros(2 * n);
        x.rows_mut(0, n)
            .copy_from(&self.configuration(&y, &w.as_slice()[..k]));
        x.rows_mut(n, n)
            .copy_from(&self.configuration(&dy, &w.as_slice()[k..]));
        x
    }

    fn internal_state(&self, x: &DVector<f64>) -> DVector<f64> {
        let (n, k) = (self.n, self.n - self.m);
        let mut w = DVector::zeros(2 * k);
        w.rows_mut(0, k)
            .copy_from(&(&self.complement * x.rows(0, n)));
        w.rows_mut(k, k)
            .copy_from(&(&self.complement * x.rows(n, n)));
        w
    }

    fn equilibrium(&self, c: &[f64]) -> Result<DVector<f64>, SystemError> {
        self.equilibrium_of(c).map_err(SystemError::new)
    }

    fn input_names(&self) -> Vec<String> {
        self.input_names.clone()
    }

    fn output_names(&self) -> Vec<String> {
        self.spec
            .output
            .iter()
            .map(|e| e.to_string().replace(' ', ""))
            .collect()
    }

    fn state_names(&self) -> Vec<String> {
        self.spec.q.iter().chain(&self.spec.dq).cloned().collect()
    }

    fn internal_names(&self) -> Vec<String> {
        let names: Vec<String> = match &self.spec.internal {
            Some(rows) => rows
                .iter()
                .map(|e| e.to_string().replace(' ', ""))
                .collect(),
            None => (0..self.complement.nrows())
                .map(|i| {
                    let j = self.complement.row(i).transpose().iamax();
                    self.spec.q[j].clone()
                })
                .collect(),
        };
        names
            .iter()
            .cloned()
            .chain(names.iter().map(|s| format!("d{s}")))
            .collect()
    }
}
