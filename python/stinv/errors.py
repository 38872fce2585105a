"""The exceptions raised by stinv.

Every error of the Rust core becomes one of these classes (declared here, raised by the
extension module ``stinv._core``, re-exported at the package top level)::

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
``ConfigError.path``, ``TrajectoryError.index`` (of a bad sample); ``ParameterError`` of an
expression also has ``expression``, ``position`` and ``symbol``.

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

from typing import Any


class StinvError(Exception):
    """Base class of every error raised by stinv."""


class ParameterError(StinvError, ValueError):
    """A parameter or a plant's description is invalid: a Table 1 parameter unknown or out of its
    range, a linear plant's matrices, a mechanical plant's expressions.

    Attributes: ``name`` (the parameter or the entry, e.g. ``mass[0][1]``, or None), ``value``;
    for expressions ``expression``, ``position`` (0-based character) and ``symbol`` (an unknown
    name), else None.
    """

    name: str | None = None
    value: Any = None
    expression: str | None = None
    position: int | None = None
    symbol: str | None = None


class TrajectoryError(StinvError, ValueError):
    """An invalid desired output: a non-finite value, tf <= t0, an unknown kind, bad samples.

    Attributes: ``name`` and ``value`` where they apply, ``index`` of a bad sample.
    """

    name: str | None = None
    value: Any = None
    index: int | None = None


class OptionError(StinvError, ValueError):
    """An invalid option: a solver option out of range, an unknown option, method or model
    variant name, a window that does not contain the transition, or a time outside the solution
    window.

    Attributes: ``name`` (the option) and ``value`` where they apply.
    """

    name: str | None = None
    value: Any = None


class ConfigError(StinvError, ValueError):
    """A configuration file that cannot be read or is invalid (the cause, if more specific, is
    chained as ``__cause__``).

    Attribute: ``path`` (None for text).
    """

    path: str | None = None


class HyperbolicityError(StinvError):
    """The zero dynamics cannot be split into stable and unstable parts, e.g. an eigenvalue on
    (or too near) the imaginary axis: the stable inverse does not exist.

    Attributes: ``eigenvalue`` (complex, for a non-hyperbolic equilibrium) and ``at`` (the
    constant output of the equilibrium) where known.
    """

    eigenvalue: complex | None = None
    at: float | None = None


class ConvergenceError(StinvError, RuntimeError):
    """The iteration for the stable inverse did not converge.

    Attributes: ``iteration`` (the last iteration) and ``change`` (the last change of the stable
    part, possibly inf).
    """

    iteration: int | None = None
    change: float | None = None


class DivergenceError(ConvergenceError):
    """The iteration diverged: the desired output is too aggressive for it.

    Attributes: ``iteration``, ``change`` and ``reason``.
    """

    reason: str | None = None


class IterationCapError(ConvergenceError):
    """The iteration cap was reached before the change fell below the threshold.

    Attributes: ``iteration`` and ``iterations`` (both the iterations done), ``change`` and
    ``tol``.
    """

    iterations: int | None = None
    tol: float | None = None


class IntegrationError(StinvError, RuntimeError):
    """A numerical integration or evaluation failed (non-finite values, step size underflow, too
    many steps)."""


# Shown (and pickled) as ``stinv.ParameterError`` etc., where the package exports them.
for _cls in (
    StinvError,
    ParameterError,
    TrajectoryError,
    OptionError,
    ConfigError,
    HyperbolicityError,
    ConvergenceError,
    DivergenceError,
    IterationCapError,
    IntegrationError,
):
    _cls.__module__ = "stinv"
del _cls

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


def _trajectory_error(name: str, value: object, message: str, index: int | None = None) -> TrajectoryError:
    """A :class:`TrajectoryError` raised from Python, with the same attributes as Rust's."""
    err = TrajectoryError(message)
    err.name = name
    err.value = value
    err.index = index
    return err
