"""The TOML configuration shared with the ``stinv`` command line: every section.

.. code-block:: toml

    [system]                     # the plant (default: the paper's robot)
    kind = "robot"               # or "cart-pole", "linear", "mechanical"
    variant = "printed"          # robot: or "lagrangian"
    parameters = { k3 = 8.0 }    # Table 1 overrides, by the paper's names

    [trajectory]                 # the desired output
    kind = "paper"               # or "septic", "polynomial", "samples"
    t0 = 1.0
    tf = 2.0
    height = 2.0

    [solver]                     # stable inversion options (see stinv.default_options)
    method = "auto"
    padding = 1.0

    [controller]                 # and [plant], [simulation]: see Config.simulate

Unknown keys anywhere are errors (:class:`ConfigError`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

from . import _core
from .inversion import Progress, stable_inverse
from .linear import LinearSystem
from .mechanical import MechanicalSystem, _from_spec
from .parameters import Parameters
from .simulate import Simulation, _simulation
from .system import SystemTable
from .trajectory import Trajectory, _trajectory_from_spec

__all__ = ["Config", "load_config", "parse_config"]


@dataclass(frozen=True)
class Config:
    """A parsed configuration: every section, with the core's defaults filled in.

    Attributes
    ----------
    system : Parameters, MechanicalSystem, LinearSystem or dict
        The ``[system]`` section as the object :func:`stinv.stable_inverse` takes: the robot's
        :class:`Parameters` (``kind = "robot"``, the default), a
        :class:`stinv.MechanicalSystem`, a :class:`stinv.LinearSystem`, or the table itself
        (``kind = "cart-pole"``).
    parameters : Parameters or None
        The robot's parameters (Table 1 with the overrides and the ``variant``); ``None`` for
        other plants.
    trajectory : Trajectory
        The ``[trajectory]`` section (any kind, samples included).
    solver : dict
        Every solver option (``[solver]`` over the defaults), including ``method``.
    controller, plant, simulation : dict
        The ``[controller]``, ``[plant]`` and ``[simulation]`` sections (used by
        :meth:`simulate`).
    raw : dict
        The whole configuration with every default filled in, as plain Python values.
    """

    system: Any
    parameters: Parameters | None
    trajectory: Trajectory
    solver: dict[str, Any]
    controller: dict[str, Any]
    plant: dict[str, Any]
    simulation: dict[str, Any]
    raw: dict[str, Any] = field(repr=False)

    def stable_inverse(self, dt: float | None = None, progress: Progress | None = None, **overrides: Any) -> Any:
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
        if getattr(self.system, "is_discrete", False):
            # A discrete plant is sampled at its own dt and takes only its own options: those
            # of [solver] as the command line reads them (max_padding as a cap in samples),
            # then the overrides. Overrides that do not apply (dt, rtol, ..) are OptionErrors
            # naming them, not dropped.
            own = _core.discrete_options(self.raw.get("solver") or {}, self.system.dt)
            return stable_inverse(self.system, self.trajectory, dt=dt, **{**own, **overrides})
        return stable_inverse(self.system, self.trajectory, dt=1e-3 if dt is None else dt, progress=progress, **options)

    def simulate(self, controller: str | None = None) -> Any:
        """The closed loop of every section (as ``stinv simulate --config``): the
        ``[controller]`` (or ``controller``), ``[plant]`` mismatch and ``[simulation]`` run.

        Examples
        --------
        >>> import stinv
        >>> sim = stinv.parse_config('[controller]\\nkind = "pd"\\n').simulate()
        >>> sim.controller, bool(sim.max_abs_error > 1e-3)
        ('pd', True)
        """
        kind = self.controller.get("kind", "stable-inversion") if controller is None else controller
        if isinstance(self.system, (MechanicalSystem, LinearSystem)) and not getattr(self.system, "is_discrete", False):
            # The system compiled when the configuration was read, used as it is.
            overrides = self.plant.get("parameters") or {}
            plant = self.system._mismatch(overrides) if overrides else None
            return Simulation(
                self.system._system.simulate(
                    self.raw["trajectory"],
                    plant,
                    self.raw["solver"],
                    self.raw.get("controller"),
                    self.raw.get("simulation"),
                    kind,
                )
            )
        return _simulation(_core.simulate(self.raw, kind))


def _system(raw: dict[str, Any]) -> tuple[Any, Parameters | None, dict[str, Any]]:
    """The system object of a resolved configuration, the robot's parameters, and the raw
    configuration as the core reads it back."""
    system = raw.get("system", {})
    kind = system.get("kind", "robot")
    if kind == "robot":
        overrides = raw.get("parameters") or system.get("parameters") or {}
        variant = raw.get("variant") or system.get("variant") or "printed"
        params = Parameters.from_dict({**Parameters().to_dict(), **overrides}, variant=variant)
        return params, params, raw
    if kind == "mechanical":
        return _from_spec(system), None, raw
    if kind == "linear":
        if "num" in system:
            return (
                LinearSystem.from_tf(
                    system["num"], system["den"], system.get("dt"), delay=system.get("delay"), pade_order=system.get("pade_order")
                ),
                None,
                raw,
            )
        return LinearSystem(system["A"], system["B"], system["C"], system.get("D", 0.0), system.get("dt")), None, raw
    return SystemTable(system), None, raw


def _from_raw(raw: dict[str, Any]) -> Config:
    system, params, raw = _system(raw)
    spec = raw["trajectory"]
    # Several outputs: one [[trajectory]] table per output, a list of trajectories.
    traj = [_trajectory_from_spec(t) for t in spec] if isinstance(spec, list) else _trajectory_from_spec(spec)
    return Config(
        system=system,
        parameters=params,
        trajectory=traj,
        solver=dict(raw["solver"]),
        controller=dict(raw.get("controller", {})),
        plant=dict(raw.get("plant", {})),
        simulation=dict(raw.get("simulation", {})),
        raw=raw,
    )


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
    (PaperTrajectory(t0=1.0, tf=2.0, height=2.0), 'auto')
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
