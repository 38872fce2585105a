//! Closed loops of square plants with several inputs and outputs (issue 23):
//!
//! ```text
//! u = u_d(t) + K (x_d(t) - x),      K of m rows and n columns,
//! ```
//!
//! the feedforward `(x_d, u_d)` from the exact stable inverse of the plant (a mechanical one,
//! [`MimoMechanicalPlant`], or a continuous linear one, [`MimoPlant`]), the plant integrated
//! from a given initial state (by default the inverse's own state at the start) with the
//! project's Dormand-Prince 5(4) or RODAS4 ([`SimIntegrator`]), on dynamically sized vectors.
//! The gains are given, or the LQR design at rest ([`mimo_lqr_at_rest`]: `Q` of `n x n`, `R`
//! of `m x m`). The metrics are per output (`max |y_i - y_d,i|`, the RMS) and per input
//! (`max |u_j|`).
//!
//! The single-input closed loop ([`simulate`](super::simulate)) is a separate, statically
//! sized code path; nothing here touches it.

use std::cell::{Cell, RefCell};

use nalgebra::{DMatrix, DVector, Dyn};
use num_dual::Dual64;
use serde::Serialize;

use super::{SimIntegrator, SimOptions, SimulationError};
use crate::integrate::{
    dopri5, fd_jacobian_masked, rodas4, Control, DenseStep, Options, RodasStep, Stats, StepRecord,
};
use crate::inversion::uniform_grid;
use crate::inversion::vector::VectorInverse;
use crate::plants::linear::mimo::{MimoInverse, MimoPlant, MimoSamples};
use crate::plants::mimo_mechanical::MimoMechanicalPlant;
use crate::reference::{integration_breakpoints, Reference};
use crate::system::{constant_jets, SystemError, VectorNormalForm};

/// A square plant with `m` inputs and `m` outputs as the MIMO closed loop integrates it:
/// `x' = f(x, u)`, `y = h(x, u)`.
pub trait MimoDynamics {
    /// The number of states `n`.
    fn states(&self) -> usize;

    /// The number of inputs (and outputs) `m`.
    fn inputs(&self) -> usize;

    /// `x' = f(x, u)`.
    ///
    /// # Errors
    /// Where the plant cannot be evaluated (a singular mass matrix, say).
    fn derivative(&self, x: &DVector<f64>, u: &DVector<f64>) -> Result<DVector<f64>, SystemError>;

    /// The outputs `y = h(x, u)`.
    fn outputs(&self, x: &DVector<f64>, u: &DVector<f64>) -> DVector<f64>;

    /// The exact Jacobians `(A, B)` (`n x n`, `n x m`) of `f` at the rest where the outputs
    /// are held at `c`.
    ///
    /// # Errors
    /// Where there is no rest or the plant cannot be evaluated there.
    fn rest_linearisation(&self, c: &[f64]) -> Result<(DMatrix<f64>, DMatrix<f64>), SystemError>;

    /// The state names.
    fn state_names(&self) -> Vec<String>;
}

impl MimoDynamics for MimoMechanicalPlant {
    fn states(&self) -> usize {
        self.state_dim()
    }

    fn inputs(&self) -> usize {
        VectorNormalForm::outputs(self)
    }

    fn derivative(&self, x: &DVector<f64>, u: &DVector<f64>) -> Result<DVector<f64>, SystemError> {
        self.rhs(x, u)
    }

    fn outputs(&self, x: &DVector<f64>, _u: &DVector<f64>) -> DVector<f64> {
        self.output(x)
    }

    fn rest_linearisation(&self, c: &[f64]) -> Result<(DMatrix<f64>, DMatrix<f64>), SystemError> {
        let w = self.equilibrium(c)?;
        let jets = constant_jets(c, &self.relative_degrees());
        let (_, u) = self.internal(&w, &jets)?;
        let x = self.full_state(&w, &jets);
        let (n, m) = (x.len(), u.len());
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, m);
        // One dual-number pass per column of [A, B].
        for j in 0..n + m {
            let xd = DVector::from_fn(n, |i, _| Dual64::new(x[i], if i == j { 1.0 } else { 0.0 }));
            let ud = DVector::from_fn(m, |i, _| {
                Dual64::new(u[i], if n + i == j { 1.0 } else { 0.0 })
            });
            let dx = self.rhs(&xd, &ud)?;
            for i in 0..n {
                if j < n {
                    a[(i, j)] = dx[i].eps;
                } else {
                    b[(i, j - n)] = dx[i].eps;
                }
            }
        }
        Ok((a, b))
    }

    fn state_names(&self) -> Vec<String> {
        VectorNormalForm::state_names(self)
    }
}

impl MimoDynamics for MimoPlant {
    fn states(&self) -> usize {
        self.n()
    }

    fn inputs(&self) -> usize {
        self.m()
    }

    /// `A x + B u` (the continuous plant; the scenario layer refuses a discrete one).
    fn derivative(&self, x: &DVector<f64>, u: &DVector<f64>) -> Result<DVector<f64>, SystemError> {
        let ss = self.state_space();
        Ok(ss.a() * x + ss.b() * u)
    }

    fn outputs(&self, x: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        let ss = self.state_space();
        ss.c() * x + ss.d() * u
    }

    fn rest_linearisation(&self, _c: &[f64]) -> Result<(DMatrix<f64>, DMatrix<f64>), SystemError> {
        let ss = self.state_space();
        Ok((ss.a().clone(), ss.b().clone()))
    }

    fn state_names(&self) -> Vec<String> {
        (0..self.n()).map(|i| format!("x{i}")).collect()
    }
}

/// A feedforward of the MIMO closed loop: the desired state, input and outputs at any time.
pub trait MimoFeedforward {
    /// `(x_d(t), u_d(t), y_d(t))`.
    ///
    /// # Errors
    /// Where the feedforward cannot be evaluated.
    fn desired(&self, t: f64) -> Result<MimoDesired, SimulationError>;

    /// Times where the desired outputs are not smooth (the integration restarts there).
    fn breakpoints(&self) -> Vec<f64>;
}

/// The feedforward at one time.
#[derive(Debug, Clone, PartialEq)]
pub struct MimoDesired {
    /// `x_d` (`n`).
    pub x: DVector<f64>,
    /// `u_d` (`m`).
    pub u: DVector<f64>,
    /// `y_d` (`m`).
    pub y: DVector<f64>,
}

impl MimoDesired {
    fn from_samples(s: &MimoSamples) -> Self {
        Self {
            x: s.x.row(0).transpose(),
            u: s.u.row(0).transpose(),
            y: s.y.row(0).transpose(),
        }
    }
}

/// The breakpoints of references of the orders `degrees` (sorted, deduplicated).
fn union_breakpoints<R: Reference>(refs: &[R], degrees: &[usize]) -> Vec<f64> {
    let mut b: Vec<f64> = refs
        .iter()
        .zip(degrees)
        .flat_map(|(r, &d)| integration_breakpoints(r, d))
        .filter(|t| t.is_finite())
        .collect();
    b.sort_by(f64::total_cmp);
    b.dedup();
    b
}

impl<S: VectorNormalForm, R: Reference> MimoFeedforward for VectorInverse<S, R> {
    fn desired(&self, t: f64) -> Result<MimoDesired, SimulationError> {
        Ok(MimoDesired::from_samples(&self.sample_at(&[t])?))
    }

    fn breakpoints(&self) -> Vec<f64> {
        union_breakpoints(self.references(), &self.system().relative_degrees())
    }
}

impl<R: Reference + Clone> MimoFeedforward for MimoInverse<R> {
    fn desired(&self, t: f64) -> Result<MimoDesired, SimulationError> {
        let s = self.sample_at(&[t]).map_err(|e| SimulationError::Design {
            reason: format!("the linear inverse cannot be evaluated at t = {t}: {e}"),
        })?;
        Ok(MimoDesired::from_samples(&s))
    }

    fn breakpoints(&self) -> Vec<f64> {
        union_breakpoints(self.references(), self.plant().relative_degrees())
    }
}

/// The state-weight matrix `Q` of [`mimo_lqr_at_rest`]: empty (the identity), a diagonal, or a
/// full `n x n` matrix.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Weight {
    /// `diag(values)` (empty: the identity).
    Diagonal(Vec<f64>),
    /// The matrix, as rows.
    Matrix(Vec<Vec<f64>>),
}

impl Weight {
    /// The `size x size` matrix; `what` names it in an error (`"Q"`, `"R"`).
    ///
    /// # Errors
    /// [`SimulationError::MatrixShape`] for a diagonal of another length or a matrix of
    /// another shape, naming its rows and columns against `size`.
    pub fn matrix(&self, what: &'static str, size: usize) -> Result<DMatrix<f64>, SimulationError> {
        match self {
            Weight::Diagonal(d) if d.is_empty() => Ok(DMatrix::identity(size, size)),
            Weight::Diagonal(d) => {
                if d.len() != size {
                    return Err(SimulationError::MatrixShape {
                        what,
                        rows: 1,
                        columns: d.len(),
                        want_rows: size,
                        want_columns: size,
                        note: "a list is the diagonal",
                    });
                }
                Ok(DMatrix::from_diagonal(&DVector::from_column_slice(d)))
            }
            Weight::Matrix(rows) => matrix_of(what, rows, size, size),
        }
    }
}

/// `rows` as a `want_rows x want_columns` matrix.
///
/// # Errors
/// [`SimulationError::MatrixShape`] naming the first row of another length, or the count of
/// rows.
pub fn matrix_of(
    what: &'static str,
    rows: &[Vec<f64>],
    want_rows: usize,
    want_columns: usize,
) -> Result<DMatrix<f64>, SimulationError> {
    if rows.len() != want_rows {
        return Err(SimulationError::MatrixShape {
            what,
            rows: rows.len(),
            columns: rows.first().map_or(0, Vec::len),
            want_rows,
            want_columns,
            note: "",
        });
    }
    if let Some(bad) = rows.iter().find(|r| r.len() != want_columns) {
        return Err(SimulationError::MatrixShape {
            what,
            rows: rows.len(),
            columns: bad.len(),
            want_rows,
            want_columns,
            note: "",
        });
    }
    if let Some(v) = rows.iter().flatten().find(|v| !v.is_finite()) {
        return Err(SimulationError::InvalidOption {
            name: what,
            value: *v,
            reason: "every entry must be finite",
        });
    }
    Ok(DMatrix::from_fn(want_rows, want_columns, |i, j| rows[i][j]))
}

/// The LQR gains `K` (`m x n`) at the rest where the outputs are held at `c`: the design
/// minimising `int (dx' Q dx + du' R du) dt` for the plant's exact linearisation there
/// ([`lqr_matrix`](crate::linalg::lqr_matrix)), so that `u = u_d + K (x_d - x)` stabilises
/// the tracking error locally.
///
/// # Errors
/// [`SimulationError::MatrixShape`] for a `Q` or `R` of the wrong shape;
/// [`SimulationError::Design`] where the Riccati equation has no stabilising solution (or `R`
/// is not positive definite); [`SimulationError::System`] where there is no rest.
pub fn mimo_lqr_at_rest<P: MimoDynamics + ?Sized>(
    plant: &P,
    c: &[f64],
    q: &Weight,
    r: &Weight,
) -> Result<DMatrix<f64>, SimulationError> {
    let (n, m) = (plant.states(), plant.inputs());
    let qm = q.matrix("Q", n)?;
    let rm = r.matrix("R", m)?;
    let (a, b) = plant.rest_linearisation(c)?;
    let (k, _) =
        crate::linalg::lqr_matrix(&a, &b, &qm, &rm).map_err(|e| SimulationError::Design {
            reason: e.to_string(),
        })?;
    Ok(k)
}

/// Tracking metrics of a MIMO run, one entry per output or per input.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MimoMetrics {
    /// `max |y_i - y_d,i|` of each output, at every step end and on the output grid.
    pub max_abs_error: Vec<f64>,
    /// The RMS of `y_i - y_d,i` over time (three-point Gauss-Legendre on every step).
    pub rms_error: Vec<f64>,
    /// `|y_i - y_d,i|` at the last time.
    pub final_abs_error: Vec<f64>,
    /// `max |u_j|` of each input, at every step end and on the output grid.
    pub u_max: Vec<f64>,
    /// Whether the run diverged (a state beyond the divergence bound).
    pub diverged: bool,
    /// When it diverged.
    pub diverged_at: Option<f64>,
}

/// The result of [`simulate_mimo`]: the record on the output grid (row `k` of each matrix is
/// the time `t[k]`) and the metrics.
#[derive(Debug, Clone, PartialEq)]
pub struct MimoSimResult {
    /// Output times.
    pub t: Vec<f64>,
    /// The outputs `y` (`N x m`).
    pub y: DMatrix<f64>,
    /// The desired outputs `y_d` (`N x m`).
    pub yd: DMatrix<f64>,
    /// The inputs `u` (`N x m`).
    pub u: DMatrix<f64>,
    /// The plant states (`N x n`).
    pub x: DMatrix<f64>,
    /// The desired states `x_d` (`N x n`).
    pub xd: DMatrix<f64>,
    /// The gains used (`m x n`).
    pub gains: DMatrix<f64>,
    /// The plant's state names.
    pub state_names: Vec<String>,
    /// The metrics.
    pub metrics: MimoMetrics,
    /// The integrator's work (RODAS4's includes the finite-difference Jacobians' evaluations).
    pub stats: Stats,
    /// The integrator used.
    pub integrator: SimIntegrator,
    /// `(rtol, atol)`.
    pub tolerances: (f64, f64),
}

/// Simulate `plant` under `u = u_d(t) + K (x_d(t) - x)` with the feedforward `ff` and the gains
/// `k` (`m x n`; zeros: the feedforward alone) over `[t_start, t_end]` of `opts`, from
/// `opts.x0` or else the feedforward's state `x_d(t_start)`, restarting at the feedforward's
/// breakpoints.
///
/// # Errors
/// [`SimulationError::MatrixShape`] for gains of the wrong shape (rows against `m`, columns
/// against `n`); [`SimulationError::StateLength`] for an `x0` of the wrong length;
/// [`SimulationError::InvalidOption`] as [`SimOptions::validate`]; the feedforward's or the
/// plant's error where either cannot be evaluated along the run;
/// [`SimulationError::Integrate`] for a failed integration. A diverging run is not an error:
/// it stops and reports `diverged`.
pub fn simulate_mimo<P, F>(
    plant: &P,
    ff: &F,
    k: &DMatrix<f64>,
    opts: &SimOptions,
) -> Result<MimoSimResult, SimulationError>
where
    P: MimoDynamics + ?Sized,
    F: MimoFeedforward + ?Sized,
{
    opts.validate()?;
    let (n, m) = (plant.states(), plant.inputs());
    if k.nrows() != m || k.ncols() != n {
        return Err(SimulationError::MatrixShape {
            what: "K",
            rows: k.nrows(),
            columns: k.ncols(),
            want_rows: m,
            want_columns: n,
            note: "one row per input, one column per state",
        });
    }
    if let Some(v) = k.iter().find(|v| !v.is_finite()) {
        return Err(SimulationError::InvalidOption {
            name: "K",
            value: *v,
            reason: "every gain must be finite",
        });
    }
    let x0 = match &opts.x0 {
        Some(v) if v.len() != n => {
            return Err(SimulationError::StateLength {
                got: v.len(),
                states: n,
            })
        }
        Some(v) => DVector::from_column_slice(v),
        None => ff.desired(opts.t_start)?.x,
    };
    let (rtol, atol) = opts.tolerances();
    let int_opts = Options {
        rtol,
        atol,
        max_steps: opts.max_steps,
        dense: false,
        ..Options::default()
    };
    let full_grid = uniform_grid(opts.t_start, opts.t_end, opts.dt).map_err(|e| match e {
        crate::inversion::InversionError::GridTooLarge { points, .. } => {
            SimulationError::GridTooLarge {
                dt: opts.dt,
                t_start: opts.t_start,
                t_end: opts.t_end,
                points,
            }
        }
        _ => SimulationError::InvalidOption {
            name: "dt",
            value: opts.dt,
            reason: "gives an invalid output grid",
        },
    })?;
    let breakpoints = ff.breakpoints();
    // The first failure of the feedforward or the plant along the run (the integrator sees a
    // NaN and stops; this error is returned instead of its).
    let failure: RefCell<Option<SimulationError>> = RefCell::new(None);
    let fail = |e: SimulationError| {
        let mut f = failure.borrow_mut();
        if f.is_none() {
            *f = Some(e);
        }
    };
    // (u, desired) at (t, x).
    let law = |t: f64, x: &DVector<f64>| -> Option<(DVector<f64>, MimoDesired)> {
        match ff.desired(t) {
            Ok(d) => {
                let u = &d.u + k * (&d.x - x);
                Some((u, d))
            }
            Err(e) => {
                fail(e);
                None
            }
        }
    };
    let f = |t: f64, x: &DVector<f64>| -> DVector<f64> {
        let Some((u, _)) = law(t, x) else {
            return DVector::from_element(n, f64::NAN);
        };
        match plant.derivative(x, &u) {
            Ok(dx) => dx,
            Err(e) => {
                fail(SimulationError::System(e));
                DVector::from_element(n, f64::NAN)
            }
        }
    };
    // The errors y - y_d and the input at (t, x).
    let probe = |t: f64, x: &DVector<f64>| -> (DVector<f64>, DVector<f64>) {
        match law(t, x) {
            Some((u, d)) => {
                let e = plant.outputs(x, &u) - &d.y;
                (e.map(|v| if v.is_nan() { f64::INFINITY } else { v }), u)
            }
            None => (
                DVector::from_element(m, f64::INFINITY),
                DVector::from_element(m, f64::INFINITY),
            ),
        }
    };
    let mut grid = Vec::with_capacity(full_grid.len());
    let mut states = Vec::with_capacity(full_grid.len());
    grid.push(opts.t_start);
    states.push(x0.clone());
    let mut next = 1;
    let (e0, u0) = probe(opts.t_start, &x0);
    let mut max_e: Vec<f64> = e0.iter().map(|v| v.abs()).collect();
    let mut u_max: Vec<f64> = u0.iter().map(|v| v.abs()).collect();
    let mut sq = vec![0.0; m];
    let mut on_step = |step: &dyn StepRecord<Dyn>| -> Control {
        let (t_old, h) = (step.t_old(), step.h());
        let t_new = step.t_new();
        while next < full_grid.len() && full_grid[next] <= t_new {
            let tg = full_grid[next];
            grid.push(tg);
            states.push(step.eval(tg));
            next += 1;
        }
        for (theta, weight) in super::run::GL3 {
            let t = t_old + theta * h;
            let (e, _) = probe(t, &step.eval(t));
            for (s, v) in sq.iter_mut().zip(e.iter()) {
                *s += weight * h.abs() * v * v;
            }
        }
        let end = step.eval(t_new);
        let (e, u) = probe(t_new, &end);
        for (a, v) in max_e.iter_mut().zip(e.iter()) {
            *a = a.max(v.abs());
        }
        for (a, v) in u_max.iter_mut().zip(u.iter()) {
            *a = a.max(v.abs());
        }
        let bounded = end.amax() <= opts.divergence_bound;
        if failure.borrow().is_some() || !bounded {
            Control::Stop
        } else {
            Control::Continue
        }
    };
    let sol = match opts.integrator {
        SimIntegrator::Rk45 => dopri5(
            f,
            opts.t_start,
            x0,
            opts.t_end,
            &breakpoints,
            &int_opts,
            |step: &DenseStep<Dyn>| on_step(step),
        ),
        SimIntegrator::Rodas4 => {
            let rhs = RefCell::new(f);
            let eval = |t: f64, x: &DVector<f64>| (rhs.borrow_mut())(t, x);
            let fd_evals = Cell::new(0usize);
            let jac = |t: f64, x: &DVector<f64>, fx: &DVector<f64>| {
                fd_evals.set(fd_evals.get() + n + 1);
                fd_jacobian_masked(eval, t, x, fx, None, 1.0)
            };
            rodas4(
                eval,
                jac,
                opts.t_start,
                x0,
                opts.t_end,
                &breakpoints,
                &int_opts,
                |step: &RodasStep<Dyn>| on_step(step),
            )
            .map(|mut sol| {
                sol.stats.rhs_evals += fd_evals.get();
                sol
            })
        }
    };
    if let Some(e) = failure.borrow_mut().take() {
        return Err(e);
    }
    let sol = sol?;
    let diverged_at = sol.stopped.then_some(sol.t_end);
    if sol.stopped && grid.last().is_some_and(|&g| g < sol.t_end) {
        grid.push(sol.t_end);
        states.push(sol.y_end.clone());
    }
    let t_final = *grid.last().unwrap_or(&opts.t_start);
    let span = (t_final - opts.t_start).max(f64::MIN_POSITIVE);
    let (e_end, _) = probe(sol.t_end, &sol.y_end);
    let rows = grid.len();
    let mut out = MimoSimResult {
        t: grid.clone(),
        y: DMatrix::zeros(rows, m),
        yd: DMatrix::zeros(rows, m),
        u: DMatrix::zeros(rows, m),
        x: DMatrix::zeros(rows, n),
        xd: DMatrix::zeros(rows, n),
        gains: k.clone(),
        state_names: plant.state_names(),
        metrics: MimoMetrics {
            max_abs_error: max_e,
            rms_error: sq.iter().map(|s| (s / span).sqrt()).collect(),
            final_abs_error: e_end.iter().map(|v| v.abs()).collect(),
            u_max,
            diverged: diverged_at.is_some(),
            diverged_at,
        },
        stats: sol.stats,
        integrator: opts.integrator,
        tolerances: (rtol, atol),
    };
    for (row, (&t, x)) in grid.iter().zip(&states).enumerate() {
        let d = ff.desired(t)?;
        let u = &d.u + k * (&d.x - x);
        let y = plant.outputs(x, &u);
        for i in 0..m {
            let e = (y[i] - d.y[i]).abs();
            let me = &mut out.metrics.max_abs_error[i];
            *me = me.max(if e.is_nan() { f64::INFINITY } else { e });
            let mu = &mut out.metrics.u_max[i];
            *mu = mu.max(u[i].abs());
        }
        out.y.set_row(row, &y.transpose());
        out.yd.set_row(row, &d.y.transpose());
        out.u.set_row(row, &u.transpose());
        out.x.set_row(row, &x.transpose());
        out.xd.set_row(row, &d.x.transpose());
    }
    Ok(out)
}
