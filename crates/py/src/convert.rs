//! Conversions between Python objects and the core's types. No numerics.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OMatrix};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::{Map, Number, Value};

use stinv::inversion::{InversionOptions, Method};
use stinv::plants::robot::{Parameters, Robot, Variant};
use stinv::reference::{Trajectory, TrajectorySpec};

use crate::error::{Attr, Error, Result};

/// The model variant from its name.
pub fn variant(name: &str) -> Result<Variant> {
    Ok(name.parse::<Variant>()?)
}

/// Table 1 with the overrides of `values` (paper names -> floats), validated.
pub fn parameters(values: Option<&Bound<'_, PyDict>>) -> Result<Parameters> {
    let mut p = Parameters::default();
    if let Some(values) = values {
        for (key, value) in values.iter() {
            let name: String = key.extract().map_err(|_| {
                Error::type_error(format!("parameter names must be str, got {key}"))
            })?;
            let value = value.extract::<f64>().map_err(|_| {
                Error::type_error(format!(
                    "parameter {name} must be a real number, got {value}"
                ))
            })?;
            p.set(&name, value)?;
        }
    }
    p.validate()?;
    Ok(p)
}

/// The robot of the parameters and the variant name.
pub fn robot(values: Option<&Bound<'_, PyDict>>, variant_name: &str) -> Result<Robot> {
    let v = variant(variant_name)?;
    Ok(Robot::new(parameters(values)?, v)?)
}

/// The parameters as a dict `{paper name: value}` in Table 1 order.
pub fn parameters_dict<'py>(py: Python<'py>, p: &Parameters) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, value) in p.entries() {
        d.set_item(name, value)?;
    }
    Ok(d)
}

/// A validated trajectory from its fields.
pub fn trajectory(kind: &str, t0: f64, tf: f64, start: f64, height: f64) -> Result<Trajectory> {
    Ok(Trajectory::try_from(TrajectorySpec {
        kind: Some(kind.to_string()),
        t0: Some(t0),
        tf: Some(tf),
        start: Some(start),
        height: Some(height),
        ..TrajectorySpec::default()
    })?)
}

/// A trajectory from Python: a compiled one (`_core.CompiledTrajectory`, cloned), a dict shaped
/// like the TOML `[trajectory]` table (every kind, samples included), or the tuple
/// `(kind, t0, tf, start, height)`.
pub fn trajectory_arg(v: &Bound<'_, PyAny>) -> Result<Trajectory> {
    if let Ok(compiled) = v.cast::<crate::trajectory::PyTrajectory>() {
        return Ok(compiled.get().inner.clone());
    }
    if let Ok((kind, t0, tf, start, height)) = v.extract::<(String, f64, f64, f64, f64)>() {
        return trajectory(&kind, t0, tf, start, height);
    }
    if !v.is_instance_of::<PyDict>() {
        return Err(Error::type_error(format!(
            "trajectory must be a dict or (kind, t0, tf, start, height), got {}",
            v.get_type().name()?
        )));
    }
    // Non-finite numbers are the trajectory's errors (naming the field and the sample), not
    // the generic conversion's. The samples of a sampled reference (millions, perhaps) are read
    // as they are, not through JSON values; the other fields go through serde, which names
    // unknown keys.
    let d = v
        .cast::<PyDict>()
        .map_err(|e| Error::type_error(e.to_string()))?;
    let mut samples = [None, None];
    let rest = PyDict::new(v.py());
    for (key, item) in d.iter() {
        let name: String = key.extract().unwrap_or_default();
        let bad = |index: Option<usize>, x: f64| {
            let what = match index {
                Some(i) => format!("{name}[{i}]"),
                None => name.clone(),
            };
            let e = Error::new(
                crate::error::Kind::Trajectory,
                format!("trajectory {what} = {x} is not finite"),
            )
            .with("name", Attr::Str(name.clone()))
            .with("value", Attr::Float(x));
            match index {
                Some(i) => e.with("index", Attr::Int(i)),
                None => e,
            }
        };
        let first_bad = |xs: &[f64]| {
            xs.iter()
                .enumerate()
                .find(|(_, x)| !x.is_finite())
                .map(|(i, x)| bad(Some(i), *x))
        };
        if name == "times" || name == "values" {
            let xs = match item.extract::<numpy::PyReadonlyArray1<'_, f64>>() {
                Ok(a) => a.as_array().to_vec(),
                Err(_) => item.extract::<Vec<f64>>().map_err(|_| {
                    Error::new(
                        crate::error::Kind::Trajectory,
                        format!("trajectory {name} must be a 1-D sequence of numbers"),
                    )
                    .with("name", Attr::Str(name.clone()))
                })?,
            };
            if let Some(e) = first_bad(&xs) {
                return Err(e);
            }
            samples[usize::from(name == "values")] = Some(xs);
            continue;
        }
        if let Ok(x) = item.extract::<f64>() {
            if !x.is_finite() {
                return Err(bad(None, x));
            }
        } else if let Ok(xs) = item.extract::<Vec<f64>>() {
            if let Some(e) = first_bad(&xs) {
                return Err(e);
            }
        }
        rest.set_item(key, item)?;
    }
    let value = to_json("trajectory", rest.as_any())?;
    let mut spec: TrajectorySpec = serde_json::from_value(value).map_err(|e| {
        Error::new(
            crate::error::Kind::Trajectory,
            format!("invalid trajectory: {e}"),
        )
    })?;
    let [times, values] = samples;
    spec.times = times;
    spec.values = values;
    // A spline fit (or smoothing) of millions of samples takes seconds: Ctrl-C stops it.
    let pending = std::rc::Rc::new(std::cell::RefCell::new(None::<PyErr>));
    let sink = pending.clone();
    let check = move || {
        Python::attach(|py| match py.check_signals() {
            Ok(()) => false,
            Err(e) => {
                *sink.borrow_mut() = Some(e);
                true
            }
        })
    };
    let result = stinv::reference::with_interrupt(check, || Trajectory::try_from(spec));
    if let Some(e) = pending.borrow_mut().take() {
        return Err(e.into());
    }
    Ok(result?)
}

/// The method from its name.
pub fn method(name: &str) -> Result<Method> {
    name.parse::<Method>().map_err(|_| {
        Error::option(
            "method",
            Attr::Str(name.to_string()),
            format!(
                "unknown method '{name}' (expected {})",
                Method::NAMES.join(", ")
            ),
        )
    })
}

fn internal(e: impl std::fmt::Display) -> Error {
    Error::Python(pyo3::exceptions::PyRuntimeError::new_err(format!(
        "stinv internal error: {e}"
    )))
}

/// A Python value as JSON, for the serde-described option structs. Floats must be finite.
pub fn to_json(name: &str, v: &Bound<'_, PyAny>) -> Result<Value> {
    if v.is_none() {
        return Ok(Value::Null);
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(v.extract::<bool>()?));
    }
    if v.is_instance_of::<PyInt>() {
        if let Ok(i) = v.extract::<i64>() {
            return Ok(Value::Number(Number::from(i)));
        }
        if let Ok(u) = v.extract::<u64>() {
            return Ok(Value::Number(Number::from(u)));
        }
        return Err(Error::option(
            name,
            Attr::Object(v.clone().unbind()),
            format!("invalid solver option {name} = {v}: out of range"),
        ));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::String(v.extract::<String>()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut map = Map::new();
        for (key, item) in d.iter() {
            let k: String = key
                .extract()
                .map_err(|_| Error::type_error(format!("{name}: keys must be str, got {key}")))?;
            let value = to_json(&k, &item)?;
            map.insert(k, value);
        }
        return Ok(Value::Object(map));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for item in v.try_iter()? {
            out.push(to_json(name, &item?)?);
        }
        return Ok(Value::Array(out));
    }
    // Integers of other types (numpy's np.int64 and the like) by their __index__.
    if !v.is_instance_of::<PyFloat>() && v.hasattr("__index__")? {
        if let Ok(index) = v.call_method0("__index__") {
            return to_json(name, &index);
        }
    }
    if v.is_instance_of::<PyFloat>() || v.hasattr("__float__")? {
        if let Ok(x) = v.extract::<f64>() {
            return match Number::from_f64(x) {
                Some(n) => Ok(Value::Number(n)),
                None => Err(Error::option(
                    name,
                    Attr::Float(x),
                    format!("invalid {name} = {x}: must be finite"),
                )),
            };
        }
    }
    if let Ok(xs) = v.extract::<Vec<f64>>() {
        let list = PyList::new(v.py(), xs)?;
        return to_json(name, list.as_any());
    }
    Err(Error::type_error(format!(
        "option {name}: unsupported value {v} of type {}",
        v.get_type().name()?
    )))
}

/// JSON as a Python value.
pub fn from_json<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(from_json(py, item)?)?;
            }
            list.into_any()
        }
        Value::Object(map) => {
            let d = PyDict::new(py);
            for (k, item) in map {
                d.set_item(k, from_json(py, item)?)?;
            }
            d.into_any()
        }
    })
}

/// A serialisable core value as a Python object.
pub fn to_py<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> Result<Bound<'py, PyAny>> {
    let v = serde_json::to_value(value).map_err(internal)?;
    Ok(from_json(py, &v)?)
}

/// The inversion options: the defaults with `method` and the keyword overrides, each checked
/// (unknown names and wrong types name the option), then validated by the core.
pub fn inversion_options(
    method_name: &str,
    overrides: Option<&Bound<'_, PyDict>>,
) -> Result<InversionOptions> {
    let defaults = InversionOptions {
        method: method(method_name)?,
        ..InversionOptions::default()
    };
    let Some(overrides) = overrides else {
        defaults.validate()?;
        return Ok(defaults);
    };
    let mut map: Map<String, Value> = match serde_json::to_value(defaults).map_err(internal)? {
        Value::Object(m) => m,
        other => return Err(internal(format!("options serialise to {other}"))),
    };
    for (key, value) in overrides.iter() {
        let name: String = key
            .extract()
            .map_err(|_| Error::type_error(format!("option names must be str, got {key}")))?;
        if name == "method" {
            let m = method(&value.extract::<String>().map_err(|_| {
                Error::option(
                    "method",
                    Attr::Object(value.clone().unbind()),
                    format!("method must be a str, one of {}", Method::NAMES.join(", ")),
                )
            })?)?;
            map.insert(name, Value::String(m.name().to_string()));
            continue;
        }
        if !map.contains_key(&name) {
            let mut known: Vec<&str> = map.keys().map(String::as_str).collect();
            known.sort_unstable();
            return Err(Error::option(
                &name,
                Attr::Object(value.clone().unbind()),
                format!(
                    "unknown solver option '{name}' (expected one of {})",
                    known.join(", ")
                ),
            ));
        }
        map.insert(name.clone(), to_json(&name, &value)?);
        // Deserialise after each change, so that a wrong type names its option.
        if let Err(e) = serde_json::from_value::<InversionOptions>(Value::Object(map.clone())) {
            let shown = value.repr().map(|r| r.to_string()).unwrap_or_default();
            return Err(Error::option(
                &name,
                Attr::Object(value.clone().unbind()),
                format!("invalid solver option {name} = {shown}: {e}"),
            ));
        }
    }
    let opts: InversionOptions = serde_json::from_value(Value::Object(map)).map_err(internal)?;
    opts.validate()?;
    Ok(opts)
}

/// A matrix as a 2-D array.
pub fn matrix<'py, R: Dim, C: Dim>(
    py: Python<'py>,
    m: &OMatrix<f64, R, C>,
) -> Bound<'py, PyArray2<f64>>
where
    DefaultAllocator: Allocator<R, C>,
{
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// Rows of vectors (all of length `width`) as an `n x width` array.
pub fn rows<'py>(py: Python<'py>, v: &[Vec<f64>], width: usize) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((v.len(), width), |(i, j)| v[i][j]).into_pyarray(py)
}

/// A vector of floats as a 1-D array.
pub fn vector<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    Array1::from_vec(v).into_pyarray(py)
}

/// Row-major values as a `rows x cols` array.
///
/// # Errors
/// An internal error if the length is not `rows x cols`.
pub fn flat_rows<'py>(
    py: Python<'py>,
    v: Vec<f64>,
    rows: usize,
    cols: usize,
) -> Result<Bound<'py, PyArray2<f64>>> {
    Ok(Array2::from_shape_vec((rows, cols), v)
        .map_err(internal)?
        .into_pyarray(py))
}
