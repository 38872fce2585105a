"""The TOML configuration shared with the ``stinv`` command line.

.. code-block:: toml

    variant = "printed"          # or "lagrangian"

    [parameters]                 # Table 1 overrides, by the paper's names
    k3 = 8.0

    [trajectory]                 # the desired output
    kind = "paper"               # or "septic"
    t0 = 1.0
    tf = 2.0
    height = 2.0

    [solver]                     # stable inversion options (see stinv.default_options)
    method = "exact"
    padding = 1.0

Unknown keys anywhere are errors (:class:`ConfigError`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

from . import _core
from .inversion import Progress, StableInverse, stable_inverse
from .parameters import Parameters
from .trajectory import Trajectory, _trajectory_from_fields

__all__ = ["Config", "load_config", "parse_config"]


@dataclass(frozen=True)
class Config:
    """A parsed configuration: every section has the paper's defaults.

    Attributes
    ----------
    parameters : Parameters
        Table 1 with the ``[parameters]`` overrides and the ``variant``.
    trajectory : Trajectory
        The ``[trajectory]`` section.
    solver : dict
        Every solver option (``[solver]`` over the defaults), including ``method``: pass as
        ``stable_inverse(cfg.parameters, cfg.trajectory, **cfg.solver)``, or call
        :meth:`stable_inverse`.
    raw : dict
        The whole configuration with every default filled in, as plain Python values
        (including sections this package does not interpret).
    """

    parameters: Parameters
    trajectory: Trajectory
    solver: dict[str, Any]
    raw: dict[str, Any] = field(repr=False)

    def stable_inverse(self, dt: float = 1e-3, progress: Progress | None = None, **overrides: Any) -> StableInverse:
        """:func:`stinv.stable_inverse` with this configuration (``overrides`` replace solver options).

        Examples
        --------
        >>> import stinv
        >>> cfg = stinv.parse_config("[trajectory]\\nheight = 1.0\\n")
        >>> r = cfg.stable_inverse(dt=0.01)
        >>> r.converged, r.trajectory.height
        (True, 1.0)
        """
        options = {**self.solver, **overrides}
        return stable_inverse(self.parameters, self.trajectory, dt=dt, progress=progress, **options)


def _from_raw(raw: dict[str, Any]) -> Config:
    system = raw.get("system", {})
    overrides = raw.get("parameters") or system.get("parameters") or {}
    variant = raw.get("variant") or system.get("variant") or "printed"
    params = Parameters.from_dict({**Parameters().to_dict(), **overrides}, variant=variant)
    raw = {**raw, "parameters": params.to_dict(), "variant": variant}
    t = raw["trajectory"]
    kind = t["kind"]
    if kind == "polynomial" and t.get("smoothness") == 3:
        kind = "septic"
    traj = _trajectory_from_fields(kind, t["t0"], t["tf"], t["start"], t["height"])
    return Config(parameters=params, trajectory=traj, solver=dict(raw["solver"]), raw=raw)


def parse_config(text: str) -> Config:
    """Parse TOML text.

    Raises
    ------
    ConfigError
        For a syntax error, an unknown key, a wrong type or an invalid value (then the specific
        :class:`ParameterError` or :class:`TrajectoryError` is chained as ``__cause__``).

    Examples
    --------
    >>> import stinv
    >>> cfg = stinv.parse_config('variant = "lagrangian"\\n[parameters]\\nk3 = 9.5\\n')
    >>> cfg.parameters
    Parameters(k3=9.5, variant='lagrangian')
    >>> cfg.trajectory, cfg.solver["method"]
    (PaperTrajectory(t0=1.0, tf=2.0, height=2.0), 'exact')
    >>> stinv.parse_config("[parameters]\\nk4 = 1.0\\n")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    stinv.ConfigError: invalid config: ...k4...
    """
    if not isinstance(text, str):
        raise TypeError(f"config text must be a str, got {type(text).__name__}")
    return _from_raw(_core.config_from_toml(text))


def load_config(path: str | os.PathLike[str]) -> Config:
    """Read and parse a TOML configuration file (see :func:`parse_config`).

    Raises
    ------
    ConfigError
        If the file cannot be read (``e.path`` names it) or is invalid.
    """
    return _from_raw(_core.config_from_file(os.fspath(path)))
