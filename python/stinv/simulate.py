"""Closed-loop simulation (paper, section 4): the plant (4) under the control law (25) with the
stable inverse, or under one of the paper's comparison controllers.

Controllers (``controller=``):

* ``"stable-inversion"``: law (25), ``u = u_d + a_p [(theta_r - theta_p)_d - (theta_r - theta_p)]
  + a_d [..]'`` with ``u_d`` and the desired state of the stable inverse (Figure 2);
* ``"pd"``: the same PD feedback with the output reference as set point, no feed-forward;
* ``"io-linearization"``: input/output linearisation of the reduced model that neglects the
  platform rotation (relative degree 3), with full-state feedback (Figure 3);
* ``"causal-inversion"``: classical inversion, the reference dynamics integrated forward in
  time (its internal states grow without bound; the run stops and reports divergence).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from . import _core
from .errors import _option_error
from .parameters import Parameters
from .trajectory import Trajectory
from .trajectory import _resolve as _resolve_trajectory
from .linear import LinearSystem
from .system import Robot, as_system

__all__ = ["CONTROLLERS", "Simulation", "simulate"]

#: The controller names.
CONTROLLERS: tuple[str, ...] = _core.CONTROLLERS


class Simulation:
    """The result of :func:`simulate`: time series as numpy arrays and the tracking metrics.

    Attributes
    ----------
    controller : str
        The controller's name.
    t, y, y_d, u : numpy.ndarray
        Times (s), output ``theta_l - theta_p`` and desired output (rad), input (N m), ``(n,)``.
    x : numpy.ndarray
        Plant states ``(psi, psi')``, ``(n, 10)``; ``psi`` and ``dpsi`` are its halves.
    error : numpy.ndarray
        ``y - y_d``.
    max_abs_error, rms_error, final_abs_error : float
        Of ``y - y_d`` over the run (rad).
    u_max : float
        ``max |u|`` (N m).
    max_internal : float
        ``max |eta|_inf`` with ``eta = (x_p, y_p, theta_l - theta_r, theta_p)``.
    max_link_deflection : float or None
        ``max |theta_l - theta_r|`` (rad; the robot only, else ``None``).
    state_names : tuple of str
        The columns of ``x``.
    system : str
        The plant's kind (``"robot"``, ``"mechanical"``, ``"linear"``, ...).
    diverged : bool
        Whether a state passed the divergence bound (the run stops there).
    diverged_at : float or None
        When.
    rhs_evals, steps : int
        Integrator work.
    integrator : str
        ``"rk45"`` or ``"rodas4"``.
    rtol, atol : float
        The tolerances used (the integrator's defaults unless given).
    """

    def __init__(self, raw: Mapping[str, Any]) -> None:
        self.controller: str = raw["controller"]
        self.t: np.ndarray = np.asarray(raw["t"])
        self.y: np.ndarray = np.asarray(raw["y"])
        self.y_d: np.ndarray = np.asarray(raw["y_d"])
        self.u: np.ndarray = np.asarray(raw["u"])
        self.x: np.ndarray = np.asarray(raw["x"])
        m = raw["metrics"]
        self.metrics: dict[str, Any] = dict(m)
        self.max_abs_error: float = m["max_abs_error"]
        self.rms_error: float = m["rms_error"]
        self.final_abs_error: float = m["final_abs_error"]
        self.u_max: float = m["u_max"]
        self.max_internal: float = m["max_internal"]
        self.state_names: tuple[str, ...] = tuple(raw.get("state_names", ()))
        self.system: str = raw.get("system", "robot")
        robot = self.system == "robot" and len(self.x)
        self.max_link_deflection: float | None = (
            float(np.max(np.abs(self.x[:, 2] - self.x[:, 3]))) if robot else (0.0 if self.system == "robot" else None)
        )
        self.diverged: bool = m["diverged"]
        self.diverged_at: float | None = m["diverged_at"]
        self.rhs_evals: int = raw["rhs_evals"]
        self.steps: int = raw["steps"]
        self.integrator: str = raw["integrator"]
        self.rtol: float = raw["rtol"]
        self.atol: float = raw["atol"]

    def _robot_only(self, name: str) -> None:
        if self.system != "robot":
            raise AttributeError(
                f"Simulation.{name} is the robot's coordinates; this run is of a {self.system} plant "
                f"(its states are x, columns {', '.join(self.state_names)})"
            )

    @property
    def psi(self) -> np.ndarray:
        """``psi = (x_p, y_p, theta_l, theta_r, theta_p)``, ``(n, 5)`` (the robot only; an
        ``AttributeError`` for other plants, whose states are :attr:`x`)."""
        self._robot_only("psi")
        return self.x[:, :5]

    @property
    def dpsi(self) -> np.ndarray:
        """``psi'``, ``(n, 5)`` (the robot only)."""
        self._robot_only("dpsi")
        return self.x[:, 5:]

    @property
    def error(self) -> np.ndarray:
        """The tracking error ``y - y_d`` (rad)."""
        return self.y - self.y_d

    def __repr__(self) -> str:
        div = f" diverged_at={self.diverged_at:.4g}" if self.diverged else ""
        return (
            f"<Simulation controller={self.controller!r} t=[{self.t[0]:g}, {self.t[-1]:g}] "
            f"max_abs_error={self.max_abs_error:.3e} u_max={self.u_max:.4g}{div}>"
        )


class MimoSimulation:
    """The result of :func:`simulate` for a plant with several inputs and outputs (issue 23):
    the closed loop ``u = u_d(t) + K (x_d(t) - x)``.

    Attributes
    ----------
    controller : str
        ``"stable-inversion"``.
    feedback : str
        ``"gains"`` (``K`` given) or ``"lqr"`` (designed at rest).
    t : numpy.ndarray
        Times (s), ``(N,)``.
    y, y_d, u : numpy.ndarray
        Outputs, desired outputs and inputs, ``(N, m)``.
    x, x_d : numpy.ndarray
        Plant states and the inverse's desired states, ``(N, n)``.
    gains : numpy.ndarray
        ``K``, ``(m, n)``.
    max_abs_error, rms_error, final_abs_error : numpy.ndarray
        Of ``y_i - y_d,i``, one per output, ``(m,)``.
    u_max : numpy.ndarray
        ``max |u_j|``, one per input, ``(m,)``.
    input_names, output_names, state_names : tuple of str
        The columns of ``u``, ``y`` and ``x``.
    diverged : bool
        Whether a state passed the divergence bound (the run stops there).
    diverged_at : float or None
        When.
    rhs_evals, steps : int
        Integrator work.
    integrator : str
        ``"rk45"`` or ``"rodas4"``.
    rtol, atol : float
        The tolerances used.
    """

    def __init__(self, raw: Mapping[str, Any]) -> None:
        self.controller: str = raw["controller"]
        self.feedback: str = raw["feedback"]
        self.system: str = raw["system"]
        self.t: np.ndarray = np.asarray(raw["t"])
        self.y: np.ndarray = np.asarray(raw["y"])
        self.y_d: np.ndarray = np.asarray(raw["y_d"])
        self.u: np.ndarray = np.asarray(raw["u"])
        self.x: np.ndarray = np.asarray(raw["x"])
        self.x_d: np.ndarray = np.asarray(raw["x_d"])
        self.gains: np.ndarray = np.asarray(raw["gains"])
        m = raw["metrics"]
        self.metrics: dict[str, Any] = dict(m)
        self.max_abs_error: np.ndarray = np.asarray(m["max_abs_error"], dtype=float)
        self.rms_error: np.ndarray = np.asarray(m["rms_error"], dtype=float)
        self.final_abs_error: np.ndarray = np.asarray(m["final_abs_error"], dtype=float)
        self.u_max: np.ndarray = np.asarray(m["u_max"], dtype=float)
        self.diverged: bool = m["diverged"]
        self.diverged_at: float | None = m["diverged_at"]
        self.input_names: tuple[str, ...] = tuple(raw["input_names"])
        self.output_names: tuple[str, ...] = tuple(raw["output_names"])
        self.state_names: tuple[str, ...] = tuple(raw["state_names"])
        self.rhs_evals: int = raw["rhs_evals"]
        self.steps: int = raw["steps"]
        self.integrator: str = raw["integrator"]
        self.rtol: float = raw["rtol"]
        self.atol: float = raw["atol"]

    @property
    def error(self) -> np.ndarray:
        """The tracking errors ``y - y_d``, ``(N, m)``."""
        return self.y - self.y_d

    def __repr__(self) -> str:
        div = f" diverged_at={self.diverged_at:.4g}" if self.diverged else ""
        errs = ", ".join(f"{v:.3e}" for v in self.max_abs_error)
        return (
            f"<MimoSimulation {self.system} m={self.u.shape[1]} t=[{self.t[0]:g}, {self.t[-1]:g}] "
            f"max_abs_error=[{errs}]{div}>"
        )


def _simulation(raw: Mapping[str, Any]) -> Simulation | MimoSimulation:
    """The result object of a run dict: several inputs (``x_d`` present) or one."""
    return MimoSimulation(raw) if "x_d" in raw else Simulation(raw)


def _is_mimo(system: Any) -> bool:
    from .mimo import MimoLinearSystem
    from .mimo_mechanical import MimoMechanicalSystem

    return isinstance(system, (MimoLinearSystem, MimoMechanicalSystem))


def simulate(
    params: Parameters | Mapping[str, Any] | None = None,
    controller: str = "stable-inversion",
    trajectory: Trajectory | None = None,
    method: str = "auto",
    *,
    ap: float | None = None,
    ad: float | None = None,
    poles: Sequence[float] | None = None,
    plant: Parameters | Mapping[str, Any] | None = None,
    t_start: float | None = None,
    t_end: float | None = None,
    x0: Sequence[float] | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    dt: float | None = None,
    integrator: str | None = None,
    solver_options: Mapping[str, Any] | None = None,
    gains: Sequence[float] | Sequence[Sequence[float]] | None = None,
    lqr: Mapping[str, Any] | None = None,
) -> Simulation | MimoSimulation:
    """Simulate the closed loop from ``t_start`` (at rest unless ``x0``) to ``t_end``.

    Runs in Rust with the GIL released.

    Parameters
    ----------
    params : Parameters, mapping, MechanicalSystem, LinearSystem or python-control model, optional
        The model the controller is designed on (the robot: Table 1, printed model, by default).
        For a plant other than the robot the feedback is the LQR design at the start
        equilibrium (identity weights) unless ``gains`` are given, and ``controller`` is
        ``"stable-inversion"``, ``"pd"`` (the feedback alone) or ``"causal-inversion"``.
    controller : str, optional
        One of :data:`CONTROLLERS`.
    trajectory : Trajectory, optional
        The desired output (the paper's by default).
    method : {"auto", "exact", "paper", "spectral"}, optional
        The stable inverse used by ``"stable-inversion"``.
    ap, ad : float, optional
        The PD gains of (25) (default: the paper's 30300 and 1616).
    poles : sequence of float, optional
        Error poles of ``"io-linearization"`` (as many as its relative degree, 3; default
        ``(-5, -5, -5)``).
    plant : Parameters or mapping, optional
        The simulated plant when it differs from ``params`` (model mismatch): a
        :class:`Parameters` as it is, or a mapping of overrides of ``params``.
    t_start, t_end : float, optional
        The run (default: the paper's 0.5 to 3 s).
    x0 : sequence of 10 floats, optional
        Initial plant state ``(psi, psi')``; rest at ``y_d(t_start)`` by default.
    rtol, atol : float, optional
        Integrator tolerances (default: the integrator's, 1e-8 and 1e-10 for ``"rk45"``, 1e-5
        and 1e-7 for ``"rodas4"``).
    dt : float, optional
        Output spacing (default 1e-3 s).
    integrator : {"rk45", "rodas4"}, optional
        ``"rk45"`` (Dormand-Prince 5(4), the paper's; default) or ``"rodas4"`` (the L-stable
        Rosenbrock method: the paper's gains make the loop stiff, and RODAS4 runs it in some
        400 steps instead of 44 000, reproducing ``y`` to about 6e-8 rad and ``u`` to about
        1.3 N m (of 200) at its default tolerances).

    Every default left as ``None`` is the Rust core's own (``stinv simulate`` uses the same).
    solver_options : mapping, optional
        Options of the stable inverse (see :func:`stinv.default_options`).
    gains : sequence of float, optional
        State feedback ``u = u_d + K (x_d - x)``, one gain per state (any plant; for the robot
        instead of the PD law (25)). For a plant with several inputs the matrix ``K`` of ``m``
        rows (one per input) and ``n`` columns.
    lqr : mapping, optional
        The LQR weights of the default feedback, ``{"q": .., "r": ..}`` as ``[controller.lqr]``:
        ``q`` the diagonal of ``Q`` (or, with several inputs, an ``n x n`` matrix), ``r`` a
        number (with several inputs ``R = r I``), a list (the diagonal of ``R``) or an
        ``m x m`` matrix.

    For a plant with several inputs and outputs (:class:`MimoLinearSystem` continuous,
    :class:`MimoMechanicalSystem`, or a python-control ``StateSpace`` with several inputs),
    ``trajectory`` is a list of one trajectory per output, ``controller`` is
    ``"stable-inversion"``, the run starts by default at the inverse's window start in the
    inverse's own state, and the result is a :class:`MimoSimulation`.

    Returns
    -------
    Simulation or MimoSimulation

    Raises
    ------
    OptionError
        For an unknown controller or a bad option (named in the message).
    ParameterError, TrajectoryError, ConvergenceError, IntegrationError
        As :func:`stinv.stable_inverse`.

    Examples
    --------
    >>> import stinv
    >>> si = stinv.simulate(controller="stable-inversion")
    >>> pd = stinv.simulate(controller="pd")
    >>> bool(si.max_abs_error < 1e-2 < pd.max_abs_error)
    True
    >>> stinv.simulate(controller="causal-inversion").diverged
    True
    """
    from .mimo import as_mimo_system

    mimo = params if _is_mimo(params) else as_mimo_system(params) if params is not None else None
    system = mimo if mimo is not None else as_system(params, "params")
    if _is_mimo(system) and getattr(system, "is_discrete", False):
        raise _option_error(
            "params", None, "simulate runs continuous plants; a discrete plant with several inputs is "
            "inverted by stinv.stable_inverse(system, [...])"
        )
    if isinstance(system, LinearSystem) and system.is_discrete:
        raise _option_error(
            "params", None, "simulate runs continuous plants; a discrete plant's inverse is fed through the "
            "plant by stinv.stable_inverse(system, ...).compare()"
        )
    robot = isinstance(system, Robot)
    if _is_mimo(system):
        return _simulate_mimo(
            system, controller, trajectory, method, plant, (ap, ad, poles),
            dict(t_start=t_start, t_end=t_end, x0=x0, rtol=rtol, atol=atol, dt=dt, integrator=integrator),
            solver_options, gains, lqr,
        )
    traj = _resolve_trajectory(trajectory)
    if not isinstance(controller, str):
        raise TypeError(f"controller must be a str, got {controller!r}")
    _core.inversion_options(method)  # an unknown method is an OptionError naming it
    if integrator is not None:
        integrator = _core.sim_integrator(integrator)  # likewise an unknown integrator
    _check_run_arguments(t_start, t_end, rtol, atol, dt)
    given = {"t_start": t_start, "t_end": t_end, "rtol": rtol, "atol": atol, "dt": dt, "integrator": integrator}
    sim: dict[str, Any] = {k: v for k, v in given.items() if v is not None}
    if x0 is not None:
        if isinstance(x0, (str, bytes)):
            raise TypeError(f"x0 must be a sequence of numbers, got the string {x0!r}")
        sim["x0"] = [float(v) for v in x0]
    controller_table: dict[str, Any] = {}
    for name, value in (("ap", ap), ("ad", ad), ("poles", poles)):
        if value is None:
            continue
        if not robot:
            raise _option_error(name, value, f"{name} applies to the robot only (use gains for state feedback)")
        controller_table[name] = [float(p) for p in value] if name == "poles" else value
    if gains is not None:
        if isinstance(gains, (str, bytes)):
            raise TypeError(f"gains must be a sequence of numbers, got the string {gains!r}")
        controller_table["gains"] = [float(g) for g in gains]
    if lqr is not None:
        controller_table["lqr"] = _lqr_table(lqr)
    solver = {"method": method, **dict(solver_options or {})}
    # The system's own plant (built once, when first used), and the simulated plant of a
    # mismatch, built once from the overrides.
    mismatch = None if plant is None else system._mismatch(plant)
    return Simulation(system._system.simulate(traj._arg(), mismatch, solver, controller_table, sim, controller))


def _lqr_table(lqr: Any) -> dict[str, Any]:
    """``lqr`` as the ``[controller.lqr]`` table (numbers, lists or matrices as lists)."""
    if not isinstance(lqr, Mapping):
        raise TypeError(f"lqr must be a mapping with q and r, got {type(lqr).__name__}")
    table: dict[str, Any] = {}
    for key, value in lqr.items():
        if key not in ("q", "r"):
            raise _option_error("lqr", key, f"lqr takes the keys q and r, not {key!r}")
        table[key] = np.asarray(value, dtype=float).tolist()
    return table


def _simulate_mimo(
    system: Any,
    controller: str,
    trajectory: Any,
    method: str,
    plant: Any,
    robot_gains: tuple[Any, Any, Any],
    run: dict[str, Any],
    solver_options: Mapping[str, Any] | None,
    gains: Any,
    lqr: Any,
) -> MimoSimulation:
    """:func:`simulate` for a plant with several inputs and outputs (see there)."""
    m = system.noutputs
    if isinstance(trajectory, Trajectory) or not isinstance(trajectory, Sequence):
        raise _option_error(
            "trajectory", None,
            f"a plant with {m} outputs needs a list of {m} trajectories (one per output), got {type(trajectory).__name__}",
        )
    trajs = list(trajectory)
    for i, tr in enumerate(trajs):
        if not isinstance(tr, Trajectory):
            raise TypeError(f"trajectory {i} must be a stinv trajectory, got {type(tr).__name__}")
    if plant is not None:
        raise _option_error("plant", None, "a plant with several inputs is simulated as modelled (no plant mismatch)")
    for name, value in zip(("ap", "ad", "poles"), robot_gains):
        if value is not None:
            raise _option_error(name, value, f"{name} applies to the robot only (use gains for state feedback)")
    if not isinstance(controller, str):
        raise TypeError(f"controller must be a str, got {controller!r}")
    _core.inversion_options(method)
    if run["integrator"] is not None:
        run["integrator"] = _core.sim_integrator(run["integrator"])
    _check_run_arguments(run["t_start"], run["t_end"], run["rtol"], run["atol"], run["dt"])
    sim: dict[str, Any] = {k: v for k, v in run.items() if v is not None and k != "x0"}
    if run["x0"] is not None:
        if isinstance(run["x0"], (str, bytes)):
            raise TypeError(f"x0 must be a sequence of numbers, got the string {run['x0']!r}")
        sim["x0"] = [float(v) for v in run["x0"]]
    table: dict[str, Any] = {"kind": controller}
    if gains is not None:
        if isinstance(gains, (str, bytes)):
            raise TypeError(f"gains must be a matrix of numbers, got the string {gains!r}")
        table["gains"] = np.atleast_2d(np.asarray(gains, dtype=float)).tolist()
    if lqr is not None:
        table["lqr"] = _lqr_table(lqr)
    solver = {"method": method, **dict(solver_options or {})}
    return MimoSimulation(system._handle.simulate([tr._arg() for tr in trajs], solver, table, sim))


def _check_run_arguments(t_start: Any, t_end: Any, rtol: Any, atol: Any, dt: Any) -> None:
    """Arguments of :func:`simulate` that are options: an :class:`OptionError` naming the
    argument (it was a ConfigError about the ``[simulation]`` table the user never wrote)."""
    for name, value in (("rtol", rtol), ("atol", atol), ("dt", dt), ("t_start", t_start), ("t_end", t_end)):
        if value is None:
            continue
        if isinstance(value, (str, bytes, bool)):
            raise TypeError(f"{name} must be a real number, got {value!r}")
        x = float(value)
        positive = name in ("rtol", "atol", "dt")
        if not math.isfinite(x) or (positive and x <= 0.0):
            rule = "finite and > 0" if positive else "finite"
            raise _option_error(name, value, f"invalid {name} = {value!r}: must be {rule}")
    if t_start is not None and t_end is not None and float(t_end) <= float(t_start):
        raise _option_error("t_end", t_end, f"invalid t_end = {t_end!r}: must be after t_start = {t_start!r}")


def reproduce(out_dir: str = "stinv-out", *, no_figures: bool = False) -> dict[str, Any]:
    """Reproduce the paper as ``stinv reproduce`` does: Table 2, both inversions, the four
    controllers, Figures 2 and 3, written into ``out_dir``; returns the summary.

    Examples
    --------
    >>> import stinv, tempfile
    >>> s = stinv.reproduce(tempfile.mkdtemp(), no_figures=True)
    >>> [row["method"] for row in s["inversions"]]
    ['exact', 'paper']
    """
    if not isinstance(out_dir, (str, os.PathLike)):
        raise TypeError(f"out_dir must be a path (str or os.PathLike), got {out_dir!r}")
    return dict(_core.reproduce(os.fspath(out_dir), None, no_figures))
