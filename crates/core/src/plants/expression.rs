//! Mechanical plants given as text: `M(q) q'' + f(q, q') = B(q) u`, `y = c . q`, every entry an
//! expression of the [expression language](crate::expr), compiled once to three tapes (mass,
//! forces, input) and evaluated in Rust on `f64` and on dual numbers (exact Jacobians).
//!
//! The same fields come from a TOML file (`[system] kind = "mechanical"`), from Python
//! (`stinv.MechanicalSystem`, strings or sympy expressions) or from Rust ([`MechanicalSpec`]):
//!
//! ```
//! use stinv::plants::expression::{Entry, MechanicalSpec};
//! use stinv::system::Plant;
//!
//! // The cart-pole: cart position x, rod angle theta from upright.
//! let spec = MechanicalSpec {
//!     q: vec!["x".into(), "theta".into()],
//!     dq: vec!["dx".into(), "dtheta".into()],
//!     mass: vec![
//!         vec![Entry::from("m_c + m_p"), Entry::from("m_p*l*cos(theta)")],
//!         vec![Entry::from("m_p*l*cos(theta)"), Entry::from("m_p*l**2")],
//!     ],
//!     forces: vec![Entry::from("-m_p*l*sin(theta)*dtheta**2"), Entry::from("-m_p*g*l*sin(theta)")],
//!     input: vec![Entry::Number(1.0), Entry::Number(0.0)],
//!     output: Entry::from("x"),
//!     parameters: [("m_c", 1.0), ("m_p", 0.1), ("l", 0.5), ("g", 9.81)]
//!         .map(|(k, v)| (k.to_string(), v)).into(),
//!     internal: None,
//! };
//! let plant = spec.plant()?;
//! // The zero dynamics theta'' = (g / l) sin theta: a saddle at +-sqrt(g / l).
//! let zd = stinv::zero_dynamics::ZeroDynamics::new(&plant, 0.0, 1e-8)?;
//! let top = zd.split.eigenvalues.iter().map(|e| e.re).fold(f64::MIN, f64::max);
//! assert!((top - (9.81f64 / 0.5).sqrt()).abs() < 1e-9);
//! assert_eq!(plant.state_names(), ["x", "theta", "dx", "dtheta"]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::collections::BTreeMap;
use std::convert::Infallible;

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, DimMul, DimSub, Dyn, OMatrix, OVector, U1, U2};
use num_dual::Dual64;
use serde::{Deserialize, Serialize};

use crate::expr::{ExprError, Tape, TapeBuilder};
use crate::plants::{Mechanical, MechanicalError, MechanicalPlant};
use crate::system::Scalar;

/// A mechanical plant given as text, as a normal form ([`MechanicalPlant`]); `D` is the number
/// of coordinates, `Const<n>` (stack-allocated states, the fast choice for small plants) or
/// `Dyn`.
pub type ExpressionPlant<D = Dyn> = MechanicalPlant<ExpressionModel<D>>;

/// The dimension bounds of a mechanical plant's number of coordinates.
pub trait DofDim: Dim + DimSub<U1> + DimMul<U2, Output: DimSub<U2>> {}
impl<D: Dim + DimSub<U1> + DimMul<U2, Output: DimSub<U2>>> DofDim for D {}

/// One entry of a model: a number or an expression.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Entry {
    /// A constant.
    Number(f64),
    /// An expression of the coordinates, rates and parameters.
    Text(String),
}

impl From<&str> for Entry {
    fn from(s: &str) -> Self {
        Entry::Text(s.to_string())
    }
}

impl std::fmt::Display for Entry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Entry::Number(v) => write!(f, "{v}"),
            Entry::Text(s) => f.write_str(s),
        }
    }
}

/// Errors of a mechanical plant given as text.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExpressionError {
    /// An entry does not compile.
    #[error("{field}: {source}")]
    Expr {
        /// Which entry (`mass[0][1]`, `forces[2]`, `output`).
        field: String,
        /// Why.
        source: ExprError,
    },
    /// Sizes or names that do not fit together.
    #[error("invalid mechanical plant: {message}")]
    Shape {
        /// What is wrong.
        message: String,
    },
    /// The output (or an internal coordinate) is not `c . q` with a constant row `c`.
    #[error("the {field} '{output}' is not linear in q ({reason}); a mechanical plant's output and internal coordinates must be c . q with a constant row c")]
    OutputNotLinear {
        /// `output` or `internal[i]`.
        field: String,
        /// The output expression.
        output: String,
        /// Where it fails.
        reason: String,
    },
    /// A parameter value that is not finite.
    #[error("parameter {name} = {value} is not finite")]
    Parameter {
        /// The name.
        name: String,
        /// The value.
        value: f64,
    },
    /// An entry that is infinite or NaN at rest at the origin (`q = 0`, `dq = 0`), where the
    /// search for the equilibrium of `y = 0` starts (`1/x`, `log(x)`, `sqrt(-1 - x^2)`).
    #[error("{field} = '{}' is {value} at rest at q = 0, dq = 0 (where the search for the equilibrium of y = 0 starts); the model must be finite there", crate::expr::excerpt(expr, 0))]
    NonFiniteAtRest {
        /// Which entry (`mass[0][1]`, `forces[2]`, `input[0]`).
        field: String,
        /// Its expression.
        expr: String,
        /// The value there.
        value: f64,
    },
    /// The mass matrix at the equilibrium of `y = 0` is singular.
    #[error("the mass matrix is singular at the equilibrium q = {q:?} (pivot {pivot:e} relative to its largest entry)")]
    SingularMass {
        /// The equilibrium coordinates.
        q: Vec<f64>,
        /// The smallest relative pivot.
        pivot: f64,
    },
    /// The normal form cannot be built (relative degree, equilibrium, coordinates).
    #[error(transparent)]
    Plant(#[from] MechanicalError<Infallible>),
}

/// `[system] kind = "mechanical"`: the plant `M(q) q'' + f(q, q') = B(q) u`, `y = c . q`, as
/// numbers and expressions in the coordinates `q`, the rates `dq` and the `parameters`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MechanicalSpec {
    /// The coordinates' names.
    pub q: Vec<String>,
    /// The rates' names (default: each coordinate's name prefixed with `d`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub dq: Vec<String>,
    /// The mass matrix `M(q)`, as rows (expressions in `q`).
    pub mass: Vec<Vec<Entry>>,
    /// The forces `f(q, q')`: everything but the inertia term, with `M q'' + f = B u`.
    pub forces: Vec<Entry>,
    /// The input direction `B(q)`.
    pub input: Vec<Entry>,
    /// The output `y`, an expression linear in `q` (`"theta_l - theta_p"`).
    pub output: Entry,
    /// Parameter values by name, folded into the expressions.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub parameters: BTreeMap<String, f64>,
    /// The internal coordinates `eta = N q`: `n - 1` expressions linear in `q`, completing the
    /// output to coordinates (default: every coordinate but the one the output weights most).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub internal: Option<Vec<Entry>>,
}

/// A mechanical plant compiled from its specification ([`MechanicalSpec::compile`]),
/// type-erased, with what front ends show of it.
#[derive(Debug, Clone)]
pub struct CompiledMechanical {
    /// The plant.
    pub system: std::sync::Arc<dyn crate::system::DynSystem>,
    /// The specification as compiled (the rates' default names filled in).
    pub spec: MechanicalSpec,
    /// The output row `c` of `y = c . q`.
    pub output_row: Vec<f64>,
    /// The rows `N` of the internal coordinates `eta = N q`, `(n - 1) x n`.
    pub internal_rows: nalgebra::DMatrix<f64>,
}

/// How many times a [`MechanicalSpec`] was compiled into a plant in this process (for tests
/// that check a front end compiles a plant once, not per call).
static COMPILATIONS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// The number of compilations of a [`MechanicalSpec`] into a plant so far in this process.
pub fn compilations() -> usize {
    COMPILATIONS.load(std::sync::atomic::Ordering::Relaxed)
}

impl MechanicalSpec {
    /// Compile the model.
    ///
    /// # Errors
    /// [`ExpressionError`]: an entry that does not compile (naming it, the expression and the
    /// position), sizes that do not fit, an output that is not linear in `q`.
    pub fn model(&self) -> Result<ExpressionModel, ExpressionError> {
        ExpressionModel::new(self)
    }

    /// The number of coordinates.
    pub fn dof(&self) -> usize {
        self.q.len()
    }

    /// Compile the model and build its normal form, checked at the equilibrium of `y = 0`
    /// (mass matrix regular, relative degree 2).
    ///
    /// # Errors
    /// As [`MechanicalSpec::model`]; [`ExpressionError::SingularMass`]; [`ExpressionError::Plant`]
    /// (no relative degree 2, no equilibrium).
    pub fn plant(&self) -> Result<ExpressionPlant, ExpressionError> {
        self.plant_sized::<Dyn>()
    }

    /// The plant as a system chosen at run time, with what front ends show of it: the one
    /// place where the number of coordinates picks a fixed-size instance (2 to 6 coordinates:
    /// states on the stack, no allocation per evaluation) or the dynamically sized one.
    ///
    /// # Errors
    /// As [`MechanicalSpec::plant`].
    pub fn compile(&self) -> Result<CompiledMechanical, ExpressionError> {
        use nalgebra::{U3, U4, U5, U6};
        macro_rules! erase {
            ($plant:expr) => {{
                let plant = $plant;
                let n = plant.complement_rows();
                CompiledMechanical {
                    spec: plant.model().spec().clone(),
                    output_row: plant.c().iter().copied().collect(),
                    internal_rows: nalgebra::DMatrix::from_fn(n.nrows(), n.ncols(), |i, j| {
                        n[(i, j)]
                    }),
                    system: std::sync::Arc::new(plant),
                }
            }};
        }
        Ok(match self.dof() {
            2 => erase!(self.plant_sized::<U2>()?),
            3 => erase!(self.plant_sized::<U3>()?),
            4 => erase!(self.plant_sized::<U4>()?),
            5 => erase!(self.plant_sized::<U5>()?),
            6 => erase!(self.plant_sized::<U6>()?),
            _ => erase!(self.plant()?),
        })
    }

    /// The compiled plant as a system chosen at run time ([`MechanicalSpec::compile`]).
    ///
    /// # Errors
    /// As [`MechanicalSpec::plant`].
    pub fn system(&self) -> Result<std::sync::Arc<dyn crate::system::DynSystem>, ExpressionError> {
        Ok(self.compile()?.system)
    }

    /// [`MechanicalSpec::plant`] with `D` coordinates (`Const<n>` for `n` known at compile
    /// time: no allocation per evaluation).
    ///
    /// # Errors
    /// As [`MechanicalSpec::plant`]; [`ExpressionError::Shape`] when `D` is not the number of
    /// coordinates.
    pub fn plant_sized<D: DofDim>(&self) -> Result<ExpressionPlant<D>, ExpressionError>
    where
        DefaultAllocator: Allocator<D>
            + Allocator<D, D>
            + Allocator<DimDiffOf<D>>
            + Allocator<DimDiffOf<D>, D>
            + Allocator<D, DimDiffOf<D>>
            + Allocator<nalgebra::DimProd<D, U2>>
            + Allocator<nalgebra::DimDiff<nalgebra::DimProd<D, U2>, U2>>,
    {
        COMPILATIONS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let model = ExpressionModel::<D>::new_sized(self)?;
        model.check_finite_at_rest()?;
        let plant = MechanicalPlant::unchecked(model)?;
        let (eta, _) = plant.equilibrium_coordinates(0.0)?;
        let q = plant.configuration(0.0, &eta);
        let m: OMatrix<f64, D, D> = match plant.model().mass(&q) {
            Ok(m) => m,
            Err(e) => match e {},
        };
        let n = m.nrows();
        let pivot = relative_pivot(&nalgebra::DMatrix::from_fn(n, n, |i, j| m[(i, j)]));
        if pivot.is_nan() || pivot < 1e-13 {
            return Err(ExpressionError::SingularMass {
                q: q.iter().copied().collect(),
                pivot,
            });
        }
        plant.check_relative_degree(0.0)?;
        Ok(plant)
    }
}

/// Fill in the rates' default names (`d` and the coordinate's) and check the names of the
/// coordinates, rates and parameters: well-formed, distinct, parameters finite and not
/// shadowed by a coordinate or a rate.
pub(crate) fn check_names(
    q: &[String],
    dq: &mut Vec<String>,
    parameters: &BTreeMap<String, f64>,
) -> Result<(), ExpressionError> {
    let n = q.len();
    let shape = |message: String| ExpressionError::Shape { message };
    if dq.is_empty() {
        *dq = q.iter().map(|s| format!("d{s}")).collect();
    }
    if dq.len() != n {
        return Err(shape(format!(
            "dq has {} names, q has {n} coordinates",
            dq.len()
        )));
    }
    let mut seen = std::collections::BTreeSet::new();
    for name in q.iter().chain(dq.iter()) {
        let ok = name
            .chars()
            .next()
            .is_some_and(|c| c.is_alphabetic() || c == '_')
            && name.chars().all(|c| c.is_alphanumeric() || c == '_');
        if !ok {
            return Err(shape(format!(
                "'{name}' is not a name (letters, digits and _, not starting with a digit)"
            )));
        }
        if !seen.insert(name.as_str()) {
            return Err(shape(format!(
                "the name '{name}' is used twice in q and dq"
            )));
        }
    }
    for (name, &value) in parameters {
        if seen.contains(name.as_str()) {
            let what = if q.contains(name) {
                "coordinate"
            } else {
                "rate"
            };
            return Err(shape(format!(
            "the parameter '{name}' = {value} has the name of a {what}: the {what} would shadow it in every expression; rename one of them"
        )));
        }
        if !value.is_finite() {
            return Err(ExpressionError::Parameter {
                name: name.clone(),
                value,
            });
        }
    }
    Ok(())
}

/// Compile `entries` (each with its field name for errors) over the variables `vars` into one
/// tape, smooth functions only.
pub(crate) fn compile_tape(
    vars: &[String],
    parameters: &BTreeMap<String, f64>,
    entries: Vec<(String, &Entry)>,
) -> Result<Tape, ExpressionError> {
    let mut b = TapeBuilder::new(vars, parameters);
    b.require_smooth();
    for (field, e) in entries {
        let r = match e {
            Entry::Number(v) => b.add_constant(*v),
            Entry::Text(s) => b.add(s),
        };
        r.map_err(|source| ExpressionError::Expr { field, source })?;
    }
    Ok(b.finish())
}

/// The smallest pivot of Gaussian elimination with partial pivoting, relative to the largest
/// entry (0 for a singular matrix, NaN for a non-finite one).
pub(crate) fn relative_pivot(m: &OMatrix<f64, Dyn, Dyn>) -> f64 {
    if m.iter().any(|v| !v.is_finite()) {
        return f64::NAN;
    }
    let scale = m.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if scale == 0.0 {
        return 0.0;
    }
    let lu = m.clone().lu();
    let u = lu.u();
    (0..u.nrows()).fold(f64::INFINITY, |a, i| {
        let p = u[(i, i)].abs() / scale;
        if p.is_nan() {
            f64::NAN
        } else {
            a.min(p)
        }
    })
}

/// `D - 1`.
pub type DimDiffOf<D> = nalgebra::DimDiff<D, U1>;

/// A compiled [`MechanicalSpec`]: implements [`Mechanical`] with `Dof = D` (`Dyn` by default).
#[derive(Debug, Clone, PartialEq)]
pub struct ExpressionModel<D: Dim = Dyn> {
    spec: MechanicalSpec,
    dim: D,
    n: usize,
    mass: Tape,
    forces: Tape,
    input: Tape,
    c: Vec<f64>,
    /// The rows of `N`, row-major, if given.
    complement: Option<Vec<f64>>,
}

impl ExpressionModel {
    /// Compile `spec` (see [`MechanicalSpec::model`]).
    ///
    /// # Errors
    /// As [`MechanicalSpec::model`].
    pub fn new(spec: &MechanicalSpec) -> Result<Self, ExpressionError> {
        Self::new_sized(spec)
    }
}

impl<D: Dim> ExpressionModel<D> {
    /// Compile `spec` with `D` coordinates.
    ///
    /// # Errors
    /// As [`MechanicalSpec::model`]; [`ExpressionError::Shape`] when `D` is a fixed size other
    /// than the number of coordinates.
    pub fn new_sized(spec: &MechanicalSpec) -> Result<Self, ExpressionError> {
        let n = spec.q.len();
        let shape = |message: String| ExpressionError::Shape { message };
        if n == 0 {
            return Err(shape("q lists no coordinates".into()));
        }
        if D::try_to_usize().is_some_and(|fixed| fixed != n) {
            return Err(shape(format!(
                "q has {n} coordinates, the model was asked for {:?}",
                D::try_to_usize()
            )));
        }
        let dim = D::from_usize(n);
        let mut spec = spec.clone();
        check_names(&spec.q, &mut spec.dq, &spec.parameters)?;
        if spec.mass.len() != n || spec.mass.iter().any(|r| r.len() != n) {
            return Err(shape(format!(
                "mass must be {n} x {n} (q has {n} coordinates), got rows of lengths {:?}",
                spec.mass.iter().map(Vec::len).collect::<Vec<_>>()
            )));
        }
        for (name, v) in [("forces", &spec.forces), ("input", &spec.input)] {
            if v.len() != n {
                return Err(shape(format!(
                    "{name} has {} entries, q has {n} coordinates",
                    v.len()
                )));
            }
        }
        let both: Vec<String> = spec.q.iter().chain(&spec.dq).cloned().collect();
        let compile = |vars: &[String], entries: Vec<(String, &Entry)>| {
            compile_tape(vars, &spec.parameters, entries)
        };
        // Mass and input may read q only: compiling them over q alone names a rate as unknown.
        let mass = compile(
            &spec.q,
            (0..n * n)
                .map(|k| {
                    (
                        format!("mass[{}][{}]", k / n, k % n),
                        &spec.mass[k / n][k % n],
                    )
                })
                .collect(),
        )?;
        let forces = compile(
            &both,
            (0..n)
                .map(|i| (format!("forces[{i}]"), &spec.forces[i]))
                .collect(),
        )?;
        let input = compile(
            &spec.q,
            (0..n)
                .map(|i| (format!("input[{i}]"), &spec.input[i]))
                .collect(),
        )?;
        let output = compile(&spec.q, vec![("output".to_string(), &spec.output)])?;
        let c = linear_row(&output, n, "output", &spec.output.to_string())?;
        let complement = match &spec.internal {
            None => None,
            Some(rows) if rows.len() + 1 != n => {
                return Err(shape(format!(
                    "internal has {} entries; n - 1 = {} are needed",
                    rows.len(),
                    n - 1
                )))
            }
            Some(rows) => {
                let mut flat = Vec::with_capacity(n * (n - 1));
                for (i, e) in rows.iter().enumerate() {
                    let field = format!("internal[{i}]");
                    let tape = compile(&spec.q, vec![(field.clone(), e)])?;
                    flat.extend(linear_row(&tape, n, &field, &e.to_string())?);
                }
                Some(flat)
            }
        };
        Ok(Self {
            spec,
            dim,
            n,
            mass,
            forces,
            input,
            c,
            complement,
        })
    }

    /// The specification (with the rates' names filled in).
    pub fn spec(&self) -> &MechanicalSpec {
        &self.spec
    }

    /// [`ExpressionError::NonFiniteAtRest`] for the first entry (mass, forces, input, in this
    /// order) that is not finite at `q = 0`, `dq = 0`.
    fn check_finite_at_rest(&self) -> Result<(), ExpressionError> {
        let n = self.n;
        let zeros = vec![0.0f64; 2 * n];
        let mut mass = vec![0.0f64; n * n];
        self.mass.eval(&zeros[..n], &mut mass);
        let mut forces = vec![0.0f64; n];
        self.forces.eval(&zeros, &mut forces);
        let mut input = vec![0.0f64; n];
        self.input.eval(&zeros[..n], &mut input);
        let entries = mass
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                (
                    format!("mass[{}][{}]", k / n, k % n),
                    &self.spec.mass[k / n][k % n],
                    v,
                )
            })
            .chain(
                forces
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| (format!("forces[{i}]"), &self.spec.forces[i], v)),
            )
            .chain(
                input
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| (format!("input[{i}]"), &self.spec.input[i], v)),
            );
        for (field, entry, value) in entries {
            if !value.is_finite() {
                return Err(ExpressionError::NonFiniteAtRest {
                    field,
                    expr: entry.to_string(),
                    value,
                });
            }
        }
        Ok(())
    }

    /// The number of tape nodes evaluated for the mass matrix, the forces and the input.
    pub fn tape_sizes(&self) -> [usize; 3] {
        [
            self.mass.node_count(),
            self.forces.node_count(),
            self.input.node_count(),
        ]
    }
}

/// The row `c` of a tape over `q`, checked to be `c . q`: the gradient (by dual numbers) is
/// the same at the origin and at three other points, and the value at 0 is 0.
pub(crate) fn linear_row(
    tape: &Tape,
    n: usize,
    field: &str,
    text: &str,
) -> Result<Vec<f64>, ExpressionError> {
    let not_linear = |reason: String| ExpressionError::OutputNotLinear {
        field: field.to_string(),
        output: text.to_string(),
        reason,
    };
    let gradient = |q: &[f64]| -> (f64, Vec<f64>) {
        let mut value = 0.0;
        let g = (0..n)
            .map(|k| {
                let x: Vec<Dual64> = (0..n)
                    .map(|i| {
                        let d = Dual64::from(q[i]);
                        if i == k {
                            d.derivative()
                        } else {
                            d
                        }
                    })
                    .collect();
                let mut out = [Dual64::from(0.0)];
                tape.eval(&x, &mut out);
                value = out[0].re;
                out[0].eps
            })
            .collect();
        (value, g)
    };
    let (y0, c) = gradient(&vec![0.0; n]);
    if c.iter().any(|v| !v.is_finite()) || !y0.is_finite() {
        return Err(not_linear(format!("its gradient at q = 0 is {c:?}")));
    }
    if y0 != 0.0 {
        return Err(not_linear(format!(
            "it is {y0} at q = 0; move a constant offset into the reference"
        )));
    }
    let scale = c.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    // Points with mixed signs, and their mirror images (abs(x) agrees with x on the first
    // orthant and with -x on its mirror).
    for k in 1..=3 {
        let q: Vec<f64> = (0..n)
            .map(|i| 0.7 * ((k * 7 + i * 3) as f64).sin() * k as f64)
            .collect();
        for sign in [1.0, -1.0] {
            let q: Vec<f64> = q
                .iter()
                .enumerate()
                .map(|(i, v)| {
                    if (i + k) % 2 == 0 {
                        sign * v
                    } else {
                        -sign * v.abs()
                    }
                })
                .collect();
            let (y, g) = gradient(&q);
            let lin: f64 = c.iter().zip(&q).map(|(a, b)| a * b).sum();
            let tol = 1e-10 * (1.0 + scale);
            let gap = g
                .iter()
                .zip(&c)
                .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
            let value_ok = (y - lin).abs() <= tol * (1.0 + q.iter().map(|v| v.abs()).sum::<f64>());
            if !(gap <= tol && value_ok) {
                return Err(not_linear(format!(
                    "its gradient is {c:?} at q = 0 but {g:?} at q = {q:?}"
                )));
            }
        }
    }
    Ok(c)
}

/// Evaluate `tape` at the concatenation of `parts` into `out`, with the variables on the stack
/// for small plants.
#[inline(always)]
pub(crate) fn eval_at<T: Scalar>(tape: &Tape, parts: &[&[T]], out: &mut [T]) {
    let len: usize = parts.iter().map(|p| p.len()).sum();
    if parts.len() == 1 {
        tape.eval(parts[0], out);
    } else if len <= 16 {
        let mut vars = [T::from(0.0); 16];
        let mut k = 0;
        for p in parts {
            vars[k..k + p.len()].copy_from_slice(p);
            k += p.len();
        }
        tape.eval(&vars[..len], out);
    } else {
        let vars: Vec<T> = parts.iter().flat_map(|p| p.iter().copied()).collect();
        tape.eval(&vars, out);
    }
}

impl<D: DofDim> Mechanical for ExpressionModel<D> {
    type Dof = D;
    type Error = Infallible;

    fn dof(&self) -> D {
        self.dim
    }

    #[inline]
    fn mass<T: Scalar>(&self, q: &OVector<T, D>) -> Result<OMatrix<T, D, D>, Infallible>
    where
        DefaultAllocator: Allocator<D> + Allocator<D, D>,
    {
        let mut m = OMatrix::<T, D, D>::from_element_generic(self.dim, self.dim, T::from(0.0));
        // The tape's outputs are row-major; nalgebra stores columns: fill the transpose.
        eval_at(&self.mass, &[q.as_slice()], m.as_mut_slice());
        m.transpose_mut();
        Ok(m)
    }

    #[inline]
    fn forces<T: Scalar>(
        &self,
        q: &OVector<T, D>,
        dq: &OVector<T, D>,
    ) -> Result<OVector<T, D>, Infallible>
    where
        DefaultAllocator: Allocator<D>,
    {
        let mut f = OVector::<T, D>::from_element_generic(self.dim, U1, T::from(0.0));
        eval_at(
            &self.forces,
            &[q.as_slice(), dq.as_slice()],
            f.as_mut_slice(),
        );
        Ok(f)
    }

    #[inline]
    fn input<T: Scalar>(&self, q: &OVector<T, D>) -> Result<OVector<T, D>, Infallible>
    where
        DefaultAllocator: Allocator<D>,
    {
        let mut b = OVector::<T, D>::from_element_generic(self.dim, U1, T::from(0.0));
        eval_at(&self.input, &[q.as_slice()], b.as_mut_slice());
        Ok(b)
    }

    fn output(&self) -> OVector<f64, D>
    where
        DefaultAllocator: Allocator<D>,
    {
        OVector::<f64, D>::from_fn_generic(self.dim, U1, |i, _| self.c[i])
    }

    fn coordinate_names(&self) -> Vec<String> {
        self.spec.q.clone()
    }

    fn rate_names(&self) -> Vec<String> {
        self.spec.dq.clone()
    }

    fn complement(&self) -> Option<OMatrix<f64, DimDiffOf<D>, D>>
    where
        DefaultAllocator: Allocator<DimDiffOf<D>, D>,
    {
        let rows = self.complement.as_ref()?;
        let n = self.n;
        Some(OMatrix::<f64, DimDiffOf<D>, D>::from_fn_generic(
            self.dim.sub(U1),
            self.dim,
            |i, j| rows[i * n + j],
        ))
    }

    fn internal_coordinate_names(&self) -> Option<Vec<String>> {
        let rows = self.spec.internal.as_ref()?;
        Some(
            rows.iter()
                .map(|e| e.to_string().replace(' ', ""))
                .collect(),
        )
    }
}
