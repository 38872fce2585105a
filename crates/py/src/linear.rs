//! Linear plants from Python: `LinearSystem` (continuous or discrete), its inverse and the
//! discrete baselines. Conversion and delegation only; the numerics are the core's
//! [`stinv::plants::linear`].

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use std::sync::Arc;
use stinv::inversion::InversionOptions;
use stinv::linalg::split::Eigenvalue;
use stinv::plants::linear::BaselineResult;
use stinv::plants::linear::{
    Baseline, DiscreteInverse, DiscreteOptions, DiscretePlant, Hold, LinearNormalForm, LinearPlant,
    StateSpace,
};
use stinv::reference::Trajectory;

/// One row of a comparison as a dict (see `PyDiscreteInverse::compare`).
fn result_dict(py: Python<'_>, r: BaselineResult) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", &r.name)?;
    d.set_item("u", convert::vector(py, r.u))?;
    d.set_item("y", convert::vector(py, r.y))?;
    d.set_item("max_error", r.max_error)?;
    d.set_item("rms_error", r.rms_error)?;
    d.set_item("u_max", r.u_max)?;
    d.set_item("diverged_at", r.diverged_at)?;
    d.set_item("note", r.note)?;
    Ok(d)
}

use stinv::system::DynSystem;

use crate::convert;
use crate::error::{Attr, Error, Kind, Result};

/// The plant: continuous or discrete.
#[derive(Debug, Clone)]
pub enum Linear {
    /// `x' = A x + B u`.
    Continuous(LinearPlant),
    /// `x[k+1] = A x[k] + B u[k]`.
    Discrete(DiscretePlant),
}

/// A linear SISO plant, checked and in normal form (see `stinv.LinearSystem`).
#[pyclass(module = "stinv._core", name = "LinearSystem", frozen)]
pub struct PyLinearSystem {
    pub(crate) inner: Linear,
    /// The continuous plant as a system chosen at run time, made once (None: discrete).
    system: Option<Arc<dyn DynSystem>>,
}

fn finite_dt(dt: Option<f64>) -> Result<Option<f64>> {
    match dt {
        Some(v) if !(v.is_finite() && v > 0.0) => Err(Error::new(
            Kind::Parameter,
            format!("dt = {v} must be finite and positive (None for continuous time)"),
        )
        .with("name", Attr::Str("dt".into()))
        .with("value", Attr::Float(v))),
        other => Ok(other),
    }
}

fn build(ss: StateSpace, dt: Option<f64>) -> Result<PyLinearSystem> {
    let inner = match finite_dt(dt)? {
        Some(dt) => Linear::Discrete(DiscretePlant::new(ss, dt)?),
        None => Linear::Continuous(LinearPlant::new(ss)?),
    };
    let system = match &inner {
        Linear::Continuous(p) => Some(Arc::new(p.clone()) as Arc<dyn DynSystem>),
        Linear::Discrete(_) => None,
    };
    Ok(PyLinearSystem { inner, system })
}

fn complex_list(v: &[Eigenvalue]) -> Vec<numpy::Complex64> {
    v.iter()
        .map(|e| numpy::Complex64::new(e.re, e.im))
        .collect()
}

/// The plant from matrices: `a` as rows, `b` and `c` as `n` values each.
#[pyfunction]
#[pyo3(signature = (a, b, c, d=0.0, dt=None))]
pub fn linear_system(
    a: Vec<Vec<f64>>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: f64,
    dt: Option<f64>,
) -> Result<PyLinearSystem> {
    build(StateSpace::from_rows(&a, &b, &c, d)?, dt)
}

/// The plant from a transfer function (highest power first), with an optional delay in
/// series (Padé in continuous time, whole samples in discrete time).
#[pyfunction]
#[pyo3(signature = (num, den, dt=None, delay=None, pade_order=None))]
pub fn linear_from_tf(
    num: Vec<f64>,
    den: Vec<f64>,
    dt: Option<f64>,
    delay: Option<f64>,
    pade_order: Option<usize>,
) -> Result<PyLinearSystem> {
    let (num, den) = stinv::plants::linear::delay::delayed(&num, &den, delay, pade_order, dt)?;
    build(StateSpace::from_tf(&num, &den)?, dt)
}

impl PyLinearSystem {
    fn ss(&self) -> &StateSpace {
        match &self.inner {
            Linear::Continuous(p) => p.state_space(),
            Linear::Discrete(p) => p.state_space(),
        }
    }

    fn nf(&self) -> &LinearNormalForm {
        match &self.inner {
            Linear::Continuous(p) => p.normal_form(),
            Linear::Discrete(p) => p.normal_form(),
        }
    }
}

#[pymethods]
impl PyLinearSystem {
    /// `A` (`n x n`).
    #[getter]
    #[pyo3(name = "A")]
    fn a<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        convert::matrix(py, self.ss().a())
    }
    /// `B` (`n`).
    #[getter]
    #[pyo3(name = "B")]
    fn b<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vector(py, self.ss().b().iter().copied().collect())
    }
    /// `C` (`n`).
    #[getter]
    #[pyo3(name = "C")]
    fn c<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vector(py, self.ss().c().iter().copied().collect())
    }
    /// `D`.
    #[getter]
    #[pyo3(name = "D")]
    fn d(&self) -> f64 {
        self.ss().d()
    }
    /// The sample time (None: continuous).
    #[getter]
    fn dt(&self) -> Option<f64> {
        match &self.inner {
            Linear::Continuous(_) => None,
            Linear::Discrete(p) => Some(p.dt()),
        }
    }
    /// The relative degree (the delay in discrete time).
    #[getter]
    fn relative_degree(&self) -> usize {
        self.nf().r
    }
    /// `C A^(r-1) B` (`D` for `r = 0`).
    #[getter]
    fn gain(&self) -> f64 {
        self.nf().g
    }
    /// The continuous plant as a `System` (made once, with the plant); an `OptionError` for
    /// a discrete plant, whose inverse is a sequence (`invert_discrete`).
    #[getter]
    fn system(&self) -> Result<crate::system::PySystem> {
        self.system
            .as_ref()
            .map(|s| crate::system::PySystem::new(Arc::clone(s)))
            .ok_or_else(|| crate::system::not_continuous("system"))
    }
    /// The zeros, sorted by real part.
    fn zeros<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray1<numpy::Complex64>>> {
        let z = self.nf().zeros()?;
        Ok(PyArray1::from_vec(py, complex_list(&z)))
    }
    /// The poles, sorted by real part.
    fn poles<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray1<numpy::Complex64>>> {
        let p = self.ss().poles().map_err(Error::from)?;
        Ok(PyArray1::from_vec(py, complex_list(&p)))
    }
    /// The static gain `G(0)` (`G(1)` in discrete time).
    fn dc_gain(&self) -> Result<f64> {
        Ok(match &self.inner {
            Linear::Continuous(p) => p.dc_gain()?,
            Linear::Discrete(p) => p.dc_gain()?,
        })
    }
    /// The discrete plant of a continuous one sampled at `dt` through the hold `method`
    /// (`"zoh"`): the core's [`LinearPlant::discretize`].
    #[pyo3(signature = (dt, method="zoh"))]
    fn discretize(&self, dt: f64, method: &str) -> Result<PyLinearSystem> {
        let hold = match method {
            "zoh" => Hold::Zoh,
            other => {
                return Err(Error::option(
                    "method",
                    Attr::Str(other.into()),
                    format!("method = '{other}' is not a hold: use \"zoh\" (zero-order hold)"),
                ))
            }
        };
        let Linear::Continuous(p) = &self.inner else {
            return Err(Error::option(
                "dt",
                Attr::Float(dt),
                "the plant is already discrete: only a continuous plant is discretized",
            ));
        };
        Ok(PyLinearSystem {
            inner: Linear::Discrete(p.discretize(dt, hold)?),
            system: None,
        })
    }
    fn __repr__(&self) -> String {
        let n = self.ss().n();
        match &self.inner {
            Linear::Continuous(p) => format!(
                "<stinv LinearSystem: {n} states, relative degree {}>",
                p.normal_form().r
            ),
            Linear::Discrete(p) => format!(
                "<stinv LinearSystem: {n} states, dt = {}, delay {}>",
                p.dt(),
                p.delay()
            ),
        }
    }
}

/// The bounded inverse of a discrete plant (a handle on the core's sequences).
#[pyclass(module = "stinv._core", name = "DiscreteInverse", frozen)]
pub struct PyDiscreteInverse {
    inner: DiscreteInverse<Trajectory>,
}

/// Invert a discrete plant along a trajectory (a dict as the TOML `[trajectory]` table, or
/// `(kind, t0, tf, start, height)`).
#[pyfunction]
#[pyo3(signature = (system, trajectory, tail_tol=1e-12, hyperbolicity_tol=1e-8, max_tail_samples=100_000))]
pub fn invert_discrete(
    py: Python<'_>,
    system: &PyLinearSystem,
    trajectory: &Bound<'_, PyAny>,
    tail_tol: f64,
    hyperbolicity_tol: f64,
    max_tail_samples: u64,
) -> Result<PyDiscreteInverse> {
    let Linear::Discrete(plant) = &system.inner else {
        return Err(Error::new(
            Kind::Option,
            "invert_discrete needs a discrete plant (dt set)",
        ));
    };
    let traj = convert::trajectory_arg(trajectory)?;
    let opts = DiscreteOptions {
        tail_tol,
        hyperbolicity_tol,
        max_tail_samples,
    };
    let inner = py.detach(|| plant.invert(&traj, &opts))?;
    Ok(PyDiscreteInverse { inner })
}

#[pymethods]
impl PyDiscreteInverse {
    /// The default output range `(k_first, k_last)`.
    #[getter]
    fn range(&self) -> (i64, i64) {
        let [a, b] = self.inner.range();
        (a, b)
    }
    /// The samples where the recursions ran `(ka, kb)`.
    #[getter]
    fn computed(&self) -> (i64, i64) {
        let [a, b] = self.inner.computed();
        (a, b)
    }
    /// The sample time.
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.plant().dt()
    }

    /// `t, y_d, u_d, x, w` at the samples `k = first..=last`, as a dict of arrays.
    fn samples<'py>(&self, py: Python<'py>, first: i64, last: i64) -> Result<Bound<'py, PyDict>> {
        let s = py.detach(|| self.inner.sample(first, last))?;
        let n = self.inner.plant().state_space().n();
        let m = self.inner.plant().normal_form().m();
        let count = s.u.len();
        let d = PyDict::new(py);
        d.set_item("k", s.k)?;
        d.set_item("t", convert::vector(py, s.t))?;
        d.set_item("y_d", convert::vector(py, s.y))?;
        d.set_item("u_d", convert::vector(py, s.u))?;
        d.set_item("x", convert::flat_rows(py, s.x, count, n)?)?;
        d.set_item("w", convert::flat_rows(py, s.eta, count, m)?)?;
        Ok(d)
    }

    /// `u_d` at sample indices (any integers: tails outside the computed range).
    fn inputs_at<'py>(
        &self,
        py: Python<'py>,
        k: PyReadonlyArray1<'py, i64>,
    ) -> Bound<'py, PyArray1<f64>> {
        let ks: Vec<i64> = k.as_array().to_vec();
        convert::vector(py, ks.iter().map(|&k| self.inner.at(k).u).collect())
    }

    /// The stable inverse and the baselines (`zpetc`, `zmetc`, `npz-ignore`, `causal`, then
    /// `ptc`) over `k = first..=last`, each fed through the plant from rest (`ptc` from the
    /// continuous inverse's state): a list of dicts with `name`, `u`, `y`, `max_error`,
    /// `rms_error`, `u_max`, `diverged_at`, `note` (set for an unstable plant, and for
    /// `ptc`). A `ptc` that cannot serve the plant (given in discrete time, uncontrollable)
    /// is a dict with only `name` and `unavailable` (the core's reason).
    fn compare<'py>(
        &self,
        py: Python<'py>,
        first: i64,
        last: i64,
    ) -> Result<Vec<Bound<'py, PyDict>>> {
        let (results, ptc) = py.detach(
            || -> std::result::Result<_, stinv::plants::linear::LinearError> {
                let u = self.inner.inputs(first, last)?;
                let mut out = vec![self.inner.track("stable-inversion", first, u)?];
                for kind in Baseline::ALL {
                    out.push(self.inner.baseline(*kind, first, last)?);
                }
                let ptc = self.inner.ptc(first, last, &InversionOptions::default());
                Ok((out, ptc))
            },
        )?;
        let mut out = results
            .into_iter()
            .map(|r| result_dict(py, r))
            .collect::<PyResult<Vec<_>>>()?;
        match ptc {
            Ok(r) => out.push(result_dict(py, r)?),
            Err(e) => {
                let d = PyDict::new(py);
                d.set_item("name", "ptc")?;
                d.set_item("unavailable", e.to_string())?;
                out.push(d);
            }
        }
        Ok(out)
    }

    /// Fujimoto's multirate perfect tracking control over `k = first..=last` (the core's
    /// `DiscreteInverse::ptc`): a dict as one of [`compare`](Self::compare)'s, or the core's
    /// error (a plant given in discrete time, an uncontrollable pair) as an exception.
    fn ptc<'py>(&self, py: Python<'py>, first: i64, last: i64) -> Result<Bound<'py, PyDict>> {
        let r = py.detach(|| self.inner.ptc(first, last, &InversionOptions::default()))?;
        Ok(result_dict(py, r)?)
    }
}
