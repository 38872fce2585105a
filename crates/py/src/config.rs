//! Options and configurations: the solver's options, a discrete plant's, the closed loop's
//! integrator, and TOML configurations (text, file or a dict shaped like the file) read by the
//! core. Conversions and delegation only.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use stinv::config::ConfigError;
use stinv::inversion;
use stinv::Config;

use crate::convert;
use crate::error::Result;

/// The number of samples of the grid `a, a + dt, .., b`, checked as the results check it
/// (`OptionError` naming `dt` for a bad or too fine one): called before a solve, so that a `dt`
/// too fine for the transition is refused before seconds of solving.
#[pyfunction]
pub fn check_grid(a: f64, b: f64, dt: f64) -> Result<usize> {
    Ok(inversion::check_grid(a, b, dt)?)
}

/// The default inversion options with `method` and the overrides, validated, as a dict.
#[pyfunction]
#[pyo3(signature = (method="auto", options=None))]
pub fn inversion_options<'py>(
    py: Python<'py>,
    method: &str,
    options: Option<&Bound<'py, PyDict>>,
) -> Result<Bound<'py, PyAny>> {
    let opts = convert::inversion_options(method, options)?;
    convert::to_py(py, &opts)
}

/// The options of a discrete plant's inverse from a configuration's solver options (a dict of
/// `[solver]` keys over the defaults) and the plant's `dt`, as the command line reads them
/// ([`stinv::scenario::discrete_options`]).
#[pyfunction]
#[pyo3(signature = (solver, dt))]
pub fn discrete_options<'py>(
    py: Python<'py>,
    solver: Option<&Bound<'py, PyDict>>,
    dt: f64,
) -> Result<Bound<'py, PyAny>> {
    let overrides = solver.map(|d| d.copy()).transpose()?;
    if let Some(d) = &overrides {
        // The method has nothing to do for a discrete plant (and may be any name here).
        if d.contains("method")? {
            d.del_item("method")?;
        }
    }
    let solver = convert::inversion_options("auto", overrides.as_ref())?;
    let opts = stinv::scenario::discrete_options(&solver, dt)?;
    convert::to_py(py, &opts)
}

/// The closed-loop integrator's name, checked (`OptionError` naming `integrator` otherwise).
#[pyfunction]
pub fn sim_integrator(name: &str) -> Result<&'static str> {
    Ok(name.parse::<stinv::simulate::SimIntegrator>()?.name())
}

/// A configuration as a dict, with its trajectory resolved (every field given).
fn config_dict<'py>(py: Python<'py>, cfg: &Config) -> Result<Bound<'py, PyAny>> {
    let d = convert::to_py(py, cfg)?;
    if cfg.system.mimo_outputs().is_some() {
        // Several outputs: one trajectory per output, in their order.
        d.set_item("trajectory", convert::to_py(py, &cfg.references()?)?)?;
    } else {
        d.set_item("trajectory", convert::to_py(py, &cfg.trajectory()?)?)?;
    }
    Ok(d)
}

/// A TOML configuration (text) as a dict (see [`config_dict`]).
#[pyfunction]
pub fn config_from_toml<'py>(py: Python<'py>, text: &str) -> Result<Bound<'py, PyAny>> {
    config_dict(py, &Config::from_toml_str(text)?)
}

/// A TOML configuration file as a dict (see [`config_dict`]).
#[pyfunction]
pub fn config_from_file<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
) -> Result<Bound<'py, PyAny>> {
    config_dict(py, &Config::from_file(&path)?)
}

/// A configuration from a JSON value shaped like the TOML file; `section` names the part the
/// user wrote, for the message of a parse error.
fn config_from_json(value: serde_json::Value, section: Option<&str>) -> Result<Config> {
    serde_json::from_value(value).map_err(|e| {
        ConfigError::Parse {
            path: None,
            message: match section {
                Some(name) => format!("[{name}] {e}"),
                None => e.to_string(),
            },
        }
        .into()
    })
}

/// A configuration from a dict shaped like the TOML file (`variant`, `parameters`,
/// `trajectory`, `solver`, `controller`, `plant`, `simulation`), validated.
pub fn config_from_dict(config: Option<&Bound<'_, PyDict>>) -> Result<Config> {
    let Some(config) = config else {
        return Ok(Config::default());
    };
    let cfg = config_from_json(convert::to_json("config", config.as_any())?, None)?;
    cfg.validate()?;
    Ok(cfg)
}

/// The configuration of a `[system]` table (a dict shaped like the TOML section, any kind)
/// and, optionally, the parameter overrides of its `[plant]` table, checked: everything else
/// is the defaults.
pub fn config_of_table(
    system: &Bound<'_, PyAny>,
    plant: Option<&Bound<'_, PyAny>>,
) -> Result<Config> {
    let mut value = serde_json::Map::new();
    value.insert("system".into(), convert::to_json("system", system)?);
    if let Some(plant) = plant.filter(|p| !p.is_none()) {
        let mut section = serde_json::Map::new();
        section.insert("parameters".into(), convert::to_json("plant", plant)?);
        value.insert("plant".into(), serde_json::Value::Object(section));
    }
    let cfg = config_from_json(serde_json::Value::Object(value), Some("system"))?;
    cfg.validate_settings()?;
    Ok(cfg)
}

/// A section of the configuration (`solver`, `controller`, `simulation`) from a dict shaped
/// like its TOML table; `None` is the defaults.
pub fn section<T: serde::de::DeserializeOwned + Default>(
    name: &str,
    value: Option<&Bound<'_, PyAny>>,
) -> Result<T> {
    let Some(value) = value.filter(|v| !v.is_none()) else {
        return Ok(T::default());
    };
    let json = convert::to_json(name, value)?;
    Ok(
        serde_json::from_value(json).map_err(|e| ConfigError::Parse {
            path: None,
            message: format!("[{name}] {e}"),
        })?,
    )
}
