//! `stinv._core.System`: one extension class for every continuous plant, holding the core's
//! type-erased [`DynSystem`]. It is built once, by one of its factories (the robot's
//! parameters, a `[system]` table, or the `system` of a compiled `MechanicalSystem` /
//! continuous `LinearSystem`), and every zero-dynamics analysis, stable inverse and closed loop
//! of it reuses the same plant: nothing here matches on a plant's kind.

use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use stinv::config::Role;
use stinv::scenario::{system_from_config, DynSystem};
use stinv::zero_dynamics::ZeroDynamics;

use crate::error::{self, Attr, Error, Result};
use crate::inverse::PyStableInverse;
use crate::{convert, simulate};

/// A continuous plant of any kind, built once (see the module docs); what
/// `stinv.as_system(obj)` holds for every system object.
#[pyclass(module = "stinv._core", name = "System", frozen)]
pub struct PySystem {
    pub(crate) inner: Arc<dyn DynSystem>,
}

impl PySystem {
    /// The system holding `inner`.
    pub fn new(inner: Arc<dyn DynSystem>) -> Self {
        Self { inner }
    }

    /// The plant held by `obj`, which must be a `System` (`name` is the argument's name).
    fn held(name: &str, obj: &Bound<'_, PyAny>) -> Result<Arc<dyn DynSystem>> {
        obj.cast::<PySystem>()
            .map(|s| Arc::clone(&s.get().inner))
            .map_err(|_| {
                Error::type_error(format!(
                    "{name} must be a stinv._core.System, got {}",
                    obj.get_type()
                        .name()
                        .map_or_else(|_| "an unknown type".to_string(), |n| n.to_string())
                ))
            })
    }
}

#[pymethods]
impl PySystem {
    /// The paper's robot: Table 1 with `parameters` (a dict of overrides by the paper's names)
    /// and the model `variant` (`"printed"` or `"lagrangian"`), validated.
    #[staticmethod]
    #[pyo3(signature = (parameters=None, variant="printed"))]
    fn robot(parameters: Option<&Bound<'_, PyDict>>, variant: &str) -> Result<Self> {
        Ok(Self::new(Arc::new(
            convert::robot(parameters, variant)?.plant(),
        )))
    }

    /// The plant of a `[system]` table (a dict shaped like the TOML section, any continuous
    /// kind), built by the core once; `plant` (a dict of parameter overrides, as the `[plant]`
    /// table's `parameters`) builds the simulated plant of a model mismatch instead.
    #[staticmethod]
    #[pyo3(signature = (table, plant=None))]
    fn table(table: &Bound<'_, PyAny>, plant: Option<&Bound<'_, PyAny>>) -> Result<Self> {
        let cfg = crate::config::config_of_table(table, plant)?;
        if cfg.is_discrete() {
            return Err(Error::option(
                "dt",
                Attr::Str("discrete".into()),
                "a discrete plant is inverted by stinv.LinearSystem(..., dt=...): its inverse is a sequence, not a System",
            ));
        }
        let role = if plant.is_some_and(|p| !p.is_none()) {
            Role::Plant
        } else {
            Role::Model
        };
        Ok(Self::new(system_from_config(&cfg, role)?))
    }

    /// The plant's kind (`"robot"`, `"cart-pole"`, `"linear"`, `"mechanical"`).
    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.kind()
    }
    /// The robot's model variant (None for other plants).
    #[getter]
    fn variant(&self) -> Option<&'static str> {
        self.inner.variant()
    }
    /// The names of the plant states.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.inner.state_names()
    }
    /// The names of the internal states.
    #[getter]
    fn internal_names(&self) -> Vec<String> {
        self.inner.internal_names()
    }
    /// The number of plant states.
    #[getter]
    fn nstates(&self) -> usize {
        self.inner.state_dim()
    }
    /// The number of internal states.
    #[getter]
    fn ninternal(&self) -> usize {
        self.inner.internal_dim()
    }
    /// The relative degree.
    #[getter]
    fn relative_degree(&self) -> usize {
        self.inner.relative_degree()
    }

    /// The right-hand side `x' = f(x, u)` at one state (for checks; the inversion never
    /// calls back into Python). `OptionError` naming `x` for a state of the wrong length.
    fn rhs(&self, x: Vec<f64>, u: f64) -> Result<Vec<f64>> {
        let n = self.inner.state_dim();
        if x.len() != n {
            return Err(Error::option(
                "x",
                Attr::Int(x.len()),
                format!("x has {} entries, the plant has {n} states", x.len()),
            ));
        }
        Ok(self.inner.rhs(&x, u)?)
    }

    /// The linearised zero dynamics at the constant output `at`, as a dict: the core's
    /// summary (`eigenvalues` as `{re, im}` records, stable first, `stable`, `poles`, ...)
    /// and, for the robot, its split `A`, `T`, `T_inv` and `decoupling_spread`.
    #[pyo3(signature = (at=0.0, tol=stinv::linalg::split::DEFAULT_HYPERBOLICITY_TOL))]
    fn zero_dynamics<'py>(&self, py: Python<'py>, at: f64, tol: f64) -> Result<Bound<'py, PyAny>> {
        let Some(robot) = self.inner.robot() else {
            return convert::to_py(py, &self.inner.zero_dynamics(at, tol)?);
        };
        // The robot's capability: the split itself, besides the summary every plant has.
        let zd = ZeroDynamics::new(robot, at, tol)?;
        let summary = zd.summary(
            self.inner.kind(),
            self.inner.variant(),
            self.inner.internal_names(),
        );
        let d = convert::to_py(py, &summary)?;
        d.set_item("A", convert::matrix(py, &zd.a))?;
        d.set_item("T", convert::matrix(py, &zd.split.t))?;
        d.set_item("T_inv", convert::matrix(py, &zd.split.t_inv))?;
        d.set_item(
            "decoupling_spread",
            robot
                .model()
                .relative_degree()
                .map(|r| r.spread)
                .unwrap_or(f64::NAN),
        )?;
        Ok(d)
    }

    /// The stable inverse of `trajectory` (a compiled `Trajectory`, a dict shaped like the
    /// TOML `[trajectory]` table, or `(kind, t0, tf, start, height)`), `options` the solver
    /// options by name over the defaults of `method`; `progress(iteration, change, rhs_evals)`
    /// is called after each iteration with the GIL held. The computation runs with the GIL
    /// released.
    #[pyo3(signature = (trajectory, method="auto", options=None, progress=None))]
    fn stable_inverse(
        &self,
        py: Python<'_>,
        trajectory: &Bound<'_, PyAny>,
        method: &str,
        options: Option<&Bound<'_, PyDict>>,
        progress: Option<Py<PyAny>>,
    ) -> Result<PyStableInverse> {
        crate::inverse::solve(py, &*self.inner, trajectory, method, options, progress)
    }

    /// The closed loop of this system (the model) on `plant` (another `System` of the same
    /// kind, for a model mismatch; `None`: this one), tracking `trajectory` with
    /// `controller`. `solver`, `controller_table` and `simulation` are dicts shaped like the
    /// TOML tables. Returns a dict of arrays (`t, y, y_d, u, x`) and metrics. Runs with the
    /// GIL released.
    #[pyo3(signature = (trajectory, plant=None, solver=None, controller_table=None, simulation=None, controller="stable-inversion"))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        trajectory: &Bound<'py, PyAny>,
        plant: Option<&Bound<'py, PyAny>>,
        solver: Option<&Bound<'py, PyAny>>,
        controller_table: Option<&Bound<'py, PyAny>>,
        simulation: Option<&Bound<'py, PyAny>>,
        controller: &str,
    ) -> Result<Bound<'py, PyDict>> {
        let plant = match plant {
            Some(p) if !p.is_none() => Some(Self::held("plant", p)?),
            _ => None,
        };
        simulate::run_held(
            py,
            Arc::clone(&self.inner),
            plant,
            trajectory,
            solver,
            controller_table,
            simulation,
            controller,
        )
    }

    fn __repr__(&self) -> String {
        match self.inner.variant() {
            Some(v) => format!(
                "<stinv._core.System kind={} variant={v} states={}>",
                self.inner.kind(),
                self.inner.state_dim()
            ),
            None => format!(
                "<stinv._core.System kind={} states={}>",
                self.inner.kind(),
                self.inner.state_dim()
            ),
        }
    }
}

/// The error for a discrete plant asked for its `System` (`name`: what was asked).
pub fn not_continuous(name: &str) -> Error {
    Error::option(
        name,
        error::Attr::Str("discrete".into()),
        format!("{name}: a discrete plant has no System (its inverse is a sequence: stinv.stable_inverse(system, y) with dt set)"),
    )
}
