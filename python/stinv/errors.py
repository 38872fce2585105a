"""The exceptions raised by stinv.

Every error of the Rust core becomes one of these classes (they are defined in the extension
module ``stinv._core`` and re-exported here and at the package top level)::

    StinvError(Exception)
    ├── ParameterError(StinvError, ValueError)      invalid or unknown Table 1 parameters
    ├── TrajectoryError(StinvError, ValueError)     non-finite values, tf <= t0, unknown kind
    ├── OptionError(StinvError, ValueError)         solver options, method / variant names, windows
    ├── ConfigError(StinvError, ValueError)         unreadable or invalid TOML configuration
    ├── HyperbolicityError(StinvError)              zero dynamics not hyperbolic, split failures
    ├── ConvergenceError(StinvError, RuntimeError)  the iteration did not converge
    │   ├── DivergenceError                         ... it diverged
    │   └── IterationCapError                       ... it reached the iteration cap
    └── IntegrationError(StinvError, RuntimeError)  a numerical integration failed

The classes carry the data of the Rust error as attributes (``None`` where unknown):
``ParameterError.name`` / ``.value``, ``OptionError.name`` / ``.value``,
``HyperbolicityError.eigenvalue`` / ``.at``, ``ConvergenceError.iteration`` / ``.change``
(plus ``DivergenceError.reason``, ``IterationCapError.iterations`` / ``.tol``),
``ConfigError.path``.

Examples
--------
>>> import stinv
>>> try:
...     stinv.Parameters(m=-1.0)
... except stinv.ParameterError as e:
...     print(e.name, e.value)
m -1.0
>>> issubclass(stinv.ParameterError, ValueError)
True
"""

from __future__ import annotations

from ._core import (
    ConfigError,
    ConvergenceError,
    DivergenceError,
    HyperbolicityError,
    IntegrationError,
    IterationCapError,
    OptionError,
    ParameterError,
    StinvError,
    TrajectoryError,
)

__all__ = [
    "StinvError",
    "ParameterError",
    "TrajectoryError",
    "OptionError",
    "ConfigError",
    "HyperbolicityError",
    "ConvergenceError",
    "DivergenceError",
    "IterationCapError",
    "IntegrationError",
]


def _option_error(name: str, value: object, message: str) -> OptionError:
    """An :class:`OptionError` raised from Python, with the same attributes as Rust's."""
    err = OptionError(message)
    err.name = name
    err.value = value
    return err
