"""Stable inversion (paper, sections 3-4): the desired state ``(psi_d, psi_d')`` and the nominal
input ``u_d`` that make the plant follow a desired output ``y_d`` exactly, with bounded states.

Two methods solve the two-point boundary value problem (19)-(20) by Picard iteration in the
split coordinates ``(eta, eta') = w* + T (z1, z2)`` of (24):

* ``"auto"`` (default): ``"modal"`` (exponential convolution, no iteration) for continuous linear
  plants, ``"spectral"`` for stiff zero dynamics, else ``"exact"``.
* ``"exact"``: both sweeps over the whole padded window, boundary conditions of (20)
  linearised at the right equilibria. Fed open loop from its own initial state, the plant
  replays ``y_d`` to integration accuracy (``replay_max_error``).
* ``"paper"``: steps 1-6 of the paper exactly as printed (an approximation).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any, NamedTuple, Union

import numpy as np

from . import _core
from ._samples import LazySamples
from .errors import _option_error
from .linear import LinearDesiredState, LinearSystem, discrete_inverse
from .parameters import Parameters
from .mimo import MimoLinearSystem, mimo_inverse
from .mimo_mechanical import MimoMechanicalSystem
from .preview import previewed_inverse, receding_preview
from .trajectory import SequenceTrajectory, Trajectory
from .trajectory import _resolve as _resolve_trajectory
from .system import as_system

__all__ = [
    "StableInverse",
    "SystemInverse",
    "LinearInverse",
    "DesiredState",
    "stable_inverse",
    "METHODS",
    "STATE_NAMES",
    "default_options",
]

#: The inversion methods.
METHODS: tuple[str, ...] = _core.METHODS

#: Names of the ten plant states ``x = (psi, psi')``, ``psi = (x_p, y_p, theta_l, theta_r, theta_p)``.
STATE_NAMES: tuple[str, ...] = _core.ROBOT_STATE_NAMES

#: Names of the eight internal states ``w = (eta, eta')``, ``eta = (x_p, y_p, theta_l - theta_r, theta_p)``.
INTERNAL_NAMES: tuple[str, ...] = _core.ROBOT_INTERNAL_NAMES

ArrayOrFloat = Union[float, np.ndarray]
Progress = Callable[[int, float, int], Any]


class DesiredState(NamedTuple):
    """The stable inverse at some time(s): scalars / 1-D arrays for a scalar time, else with a
    leading axis of the times' shape."""

    t: ArrayOrFloat
    """Time (s)."""
    y_d: ArrayOrFloat
    """Desired output (rad)."""
    x: np.ndarray
    """Full desired state ``(psi_d, psi_d')`` (10 components), equation (21)."""
    psi: np.ndarray
    """Desired coordinates ``psi_d = (x_p, y_p, theta_l, theta_r, theta_p)`` (m, m, rad, rad, rad)."""
    dpsi: np.ndarray
    """Their rates ``psi_d'``."""
    w: np.ndarray
    """Internal state ``w_d = (eta_d, eta_d')`` (8 components)."""
    u_d: ArrayOrFloat
    """Nominal input (N m), equation (22)."""


def default_options(method: str = "auto") -> dict[str, Any]:
    """Every solver option with its default value (for ``**solver_options``).

    Examples
    --------
    >>> import stinv
    >>> opts = stinv.default_options()
    >>> opts["method"], opts["rtol"], opts["tol"], opts["max_iterations"], opts["padding"]
    ('auto', 1e-10, 1e-08, 60, None)
    >>> opts["tail_tol"], opts["max_padding"]
    (1e-06, 100.0)
    """
    return dict(_core.inversion_options(method))


class StableInverse(LazySamples):
    """The result of :func:`stable_inverse` for a continuous plant of any kind (the robot, a
    :class:`stinv.MechanicalSystem`, a ``[system]`` table such as the cart-pole, a continuous
    :class:`stinv.LinearSystem`): the desired state and nominal input on a uniform grid,
    diagnostics, and :meth:`evaluate` at any time. ``SystemInverse`` and ``LinearInverse`` are
    other names of this class (their former classes).

    Attributes
    ----------
    t : numpy.ndarray
        Sample times over :attr:`output_window`, every ``dt`` (s), shape ``(n,)``.
    y_d, dy_d, ddy_d : numpy.ndarray
        Desired output and its first two derivatives, ``(n,)``.
    x : numpy.ndarray
        The desired plant state, ``(n, nstates)``, columns :attr:`state_names` (the robot's
        ``(psi_d, psi_d')``, ``(n, 10)``, equation (21)).
    psi, dpsi : numpy.ndarray
        The robot only: desired coordinates ``psi_d = (x_p, y_p, theta_l, theta_r, theta_p)``
        and their rates, ``(n, 5)`` each (m, rad; m/s, rad/s). An ``AttributeError`` for other
        plants, whose states are :attr:`x`.
    w : numpy.ndarray
        Internal states, ``(n, n_w)``, columns :attr:`internal_names` (the robot's
        ``w_d = (eta_d, eta_d')``, ``(n, 8)``).
    u_d : numpy.ndarray
        Nominal input (N m for the robot), ``(n,)``.
    system
        The system inverted, as :func:`stinv.as_system` returned it.
    kind : str
        Its kind: ``"robot"``, ``"mechanical"``, ``"cart-pole"`` or ``"linear"``.
    parameters : Parameters
        The robot only: its parameters (an ``AttributeError`` for other plants).
    trajectory : Trajectory
        The desired output.
    method : str
        The method that ran: ``"exact"``, ``"paper"``, ``"spectral"`` or ``"modal"`` (``"auto"``
        resolved).
    integrator : str
        The sweeps' integrator: ``"rk45"`` (Dormand-Prince 5(4), the paper's; the default of
        the paper's method), ``"dop853"`` (Dormand-Prince 8(5,3); the default of the exact
        method), or ``"none"`` for the spectral method, which has no sweeps.
    options : dict
        Every solver option used (see :func:`default_options`).
    dt : float
        The sampling interval of the arrays (s).
    iterations : int
        Picard iterations done.
    converged : bool
        Whether the iteration converged.
    termination : str
        ``"converged"``, ``"noise_floor"`` (converged to the sweeps' own error) or ``"iteration_cap"`` (the latter only with
        ``accept_unconverged=True``).
    changes : numpy.ndarray
        ``||z1 - z1_previous||_inf`` after each iteration.
    rhs_evals, steps : int
        Right-hand-side evaluations and accepted steps of all sweeps.
    replay_max_error : float or None
        Maximum ``|y - y_d|`` when the plant is integrated open loop with ``u_d`` from the
        desired state at ``t_start`` (``None`` with ``replay=False``).
    replay_rhs_evals : int
        Right-hand-side evaluations of that replay.
    note : str or None
        What to know about the result (the CLI prints it as ``note``): where ``max_padding``
        capped the automatic window (the tails there have not decayed to ``tail_tol``), sweeps
        run on zero dynamics too stiff for them, a fallback of ``method="auto"``; else None.
    window_note : str or None
        The same as ``note`` (its former name).
    u_max : float
        Maximum ``|u_d|``.
    t_start, t_end : float
        The solution window (s): for a linear plant the transition (the tails outside are
        exact), else sized from the zero dynamics (linearised tails outside).
    output_window : tuple of float
        Where the arrays are sampled: the window, or for a linear plant the transition padded
        until the tails decayed to ``tail_tol``.
    n_stable : int
        Number of stable coordinates of the split.
    T : numpy.ndarray
        The split's matrix (``n_w x n_w``; 8 x 8 for the robot).

    Notes
    -----
    The arrays (and ``u_max``) are sampled from the Rust solution when one of them is first
    read, all in one pass: :func:`stable_inverse` itself costs only the solve.

    A result pickles with its arrays and inputs, without the Rust solution it samples; after
    unpickling, the first :meth:`evaluate` recomputes that solution from the same inputs
    (deterministically, so the values agree with the arrays).
    """

    _ARRAYS = ("t", "y_d", "dy_d", "ddy_d", "x", "w", "u_d")
    _SCALARS = (
        "iterations",
        "converged",
        "termination",
        "rhs_evals",
        "steps",
        "replay_max_error",
        "replay_rhs_evals",
        "note",
        "t_start",
        "t_end",
        "n_stable",
    )
    _ROBOT_ONLY = ("psi", "dpsi", "parameters")

    t: np.ndarray
    y_d: np.ndarray
    dy_d: np.ndarray
    ddy_d: np.ndarray
    x: np.ndarray
    w: np.ndarray
    u_d: np.ndarray
    changes: np.ndarray
    T: np.ndarray
    iterations: int
    converged: bool
    termination: str
    rhs_evals: int
    steps: int
    replay_max_error: float | None
    replay_rhs_evals: int
    note: str | None
    u_max: float
    t_start: float
    t_end: float
    n_stable: int

    def __init__(
        self,
        handle: Any,
        system: Any,
        trajectory: Trajectory,
        dt: float,
        sample_range: tuple[float, float] | None = None,
    ) -> None:
        self._handle = handle
        #: The times the arrays cover (``None``: the output window), on ``t = k dt``.
        self.sample_range = sample_range
        self.system = system
        self.trajectory = trajectory
        held = system._system
        self.kind: str = held.kind
        self.method: str = handle.method
        self.integrator: str = handle.integrator
        self.options: dict[str, Any] = dict(handle.options)
        self.dt = dt
        for name in self._SCALARS:
            setattr(self, name, getattr(handle, name))
        self.changes = np.asarray(handle.changes)
        self.T = np.asarray(handle.T)
        self.state_names: tuple[str, ...] = tuple(held.state_names)
        self.internal_names: tuple[str, ...] = tuple(held.internal_names)
        self.output_window: tuple[float, float] = tuple(handle.output_window)  # type: ignore[assignment]
        # The arrays (and u_max) are sampled when first read (LazySamples); dt is checked now.
        self._check_samples(handle, dt)

    def _robot_only_message(self, name: str) -> str:
        return (
            f"StableInverse.{name} is the robot's; this is the inverse of a {self.kind} plant "
            f"(its states are x, columns {', '.join(self.state_names)})"
        )

    def __getattr__(self, name: str) -> Any:
        # Reached when a property below raised AttributeError: keep its message.
        if name in StableInverse._ROBOT_ONLY and self.__dict__.get("kind", "robot") != "robot":
            raise AttributeError(self._robot_only_message(name))
        return super().__getattr__(name)

    def _robot_only(self, name: str) -> None:
        if self.kind != "robot":
            raise AttributeError(self._robot_only_message(name))

    @property
    def parameters(self) -> Parameters:
        """The robot's parameters (the robot only)."""
        self._robot_only("parameters")
        return self.system.parameters

    @property
    def window_note(self) -> str | None:
        """The same as :attr:`note` (its former name)."""
        return self.note

    @property
    def psi(self) -> np.ndarray:
        """Desired coordinates ``psi_d``, ``(n, 5)`` (the robot only)."""
        self._robot_only("psi")
        return self.x[:, :5]

    @property
    def dpsi(self) -> np.ndarray:
        """Desired rates ``psi_d'``, ``(n, 5)`` (the robot only)."""
        self._robot_only("dpsi")
        return self.x[:, 5:]

    def state(self, name: str) -> np.ndarray:
        """One sampled state by name: a column of :attr:`x` (:attr:`state_names`); for the
        robot also ``theta_lr`` / ``theta_rp`` (``theta_l - theta_r``, ``theta_r - theta_p``)
        and their rates ``dtheta_lr`` / ``dtheta_rp``.

        Examples
        --------
        >>> import stinv
        >>> r = stinv.stable_inverse(dt=0.01)
        >>> r.state("theta_p").shape == r.t.shape
        True
        """
        if self.kind == "robot":
            return _state(self.x, name)
        if name in self.state_names:
            return self.x[..., self.state_names.index(name)]
        raise KeyError(f"unknown state {name!r} (expected one of {', '.join(self.state_names)})")

    def _ensure_handle(self) -> Any:
        if self._handle is None:
            opts = dict(self.options)
            method = opts.pop("method", self.method)
            self._handle = self.system._system.stable_inverse(self.trajectory._arg(), method, opts, None)
        return self._handle

    def evaluate(self, t: ArrayOrFloat) -> Any:
        """The desired state and nominal input at any time(s): the dense solution inside the
        window, the tails outside (not an interpolation of the samples).

        Parameters
        ----------
        t : float or array_like
            Time(s) (s), any shape.

        Returns
        -------
        DesiredState or LinearDesiredState
            For the robot a :class:`DesiredState` (with ``psi`` and ``dpsi``), for other plants
            a :class:`stinv.LinearDesiredState` ``(t, y_d, x, w, u_d)``. For a scalar ``t``:
            floats and 1-D arrays; for an array of shape ``s``: arrays of shape ``s``,
            ``s + (nstates,)``, ....

        Raises
        ------
        OptionError
            For a NaN time.

        Examples
        --------
        >>> import stinv
        >>> r = stinv.stable_inverse(dt=0.01)
        >>> s = r.evaluate(1.5)
        >>> round(s.y_d, 12), s.psi.shape, s.w.shape
        (1.0, (5,), (8,))
        >>> r.evaluate([0.5, 1.0, 2.5]).u_d.shape
        (3,)
        """
        handle = self._ensure_handle()
        arr = np.asarray(t, dtype=float)
        d = handle.evaluate(np.ascontiguousarray(arr.reshape(-1)))
        shape = arr.shape
        nx, nw = d["x"].shape[1], d["w"].shape[1]
        if arr.ndim == 0:
            t_, y, x, w, u = float(d["t"][0]), float(d["y_d"][0]), d["x"][0], d["w"][0], float(d["u_d"][0])
        else:
            t_, y, u = d["t"].reshape(shape), d["y_d"].reshape(shape), d["u_d"].reshape(shape)
            x, w = d["x"].reshape(shape + (nx,)), d["w"].reshape(shape + (nw,))
        if self.kind == "robot":
            return DesiredState(t_, y, x, x[..., :5], x[..., 5:], w, u)
        return LinearDesiredState(t_, y, x, w, u)

    def inputs(self, t: ArrayOrFloat) -> Any:
        """The nominal input ``u_d`` alone at any time(s): what :meth:`evaluate` gives as
        ``u_d``, without the states. For a linear plant solved in closed form, sorted times
        inside the window may be read off the input's affine map (a few multiply-adds per zero
        and time), used only where it agrees with the general evaluation at nine checked times
        to the rounding both carry: they are different sums of the same terms, which for a
        zero slow against the move cancel (the example's zero at ``s = 1`` under a septic over
        1 s: about ``3e-10`` of the peak apart, each as close to the exact inverse).

        Parameters
        ----------
        t : float or array_like
            Time(s) (s), any shape.

        Returns
        -------
        float or numpy.ndarray
            ``u_d`` of the shape of ``t``.

        Raises
        ------
        OptionError
            For a NaN time.

        Examples
        --------
        >>> import numpy as np, stinv
        >>> g = stinv.LinearSystem.from_tf([-1.0, 1.0], [1.0, 6.0, 11.0, 6.0])
        >>> r = stinv.stable_inverse(g, stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0))
        >>> t = np.linspace(-5.0, 8.0, 13001)
        >>> bool(np.allclose(r.inputs(t), r.evaluate(t).u_d, rtol=0.0, atol=1e-8))
        True
        >>> round(float(r.inputs(20.0)), 12)  # at rest after the move: y / G(0) = 6
        6.0
        """
        handle = self._ensure_handle()
        arr = np.asarray(t, dtype=float)
        u = handle.inputs(np.ascontiguousarray(arr.reshape(-1)))
        if arr.ndim == 0:
            return float(u[0])
        return u.reshape(arr.shape)

    def __repr__(self) -> str:
        replay = "n/a" if self.replay_max_error is None else f"{self.replay_max_error:.1e}"
        a, b = self.output_window
        return (
            f"<StableInverse kind={self.kind!r} method={self.method!r} {self.trajectory!r} "
            f"window=[{self.t_start:g}, {self.t_end:g}] output=[{a:.4g}, {b:.4g}] iterations={self.iterations} "
            f"termination={self.termination!r} u_max={self.u_max:.4g} replay_max_error={replay} samples={len(self.t)}>"
        )


#: Another name of :class:`StableInverse`: the former result class of a mechanical plant.
SystemInverse = StableInverse

#: Another name of :class:`StableInverse`: the former result class of a continuous linear plant.
LinearInverse = StableInverse


_DERIVED = {
    "theta_lr": (2, 3),
    "theta_rp": (3, 4),
    "dtheta_lr": (7, 8),
    "dtheta_rp": (8, 9),
}


def _state(x: np.ndarray, name: str) -> np.ndarray:
    if name in STATE_NAMES:
        return x[..., STATE_NAMES.index(name)]
    if name in _DERIVED:
        i, j = _DERIVED[name]
        return x[..., i] - x[..., j]
    raise KeyError(f"unknown state {name!r} (expected one of {', '.join(STATE_NAMES + tuple(_DERIVED))})")


def _sample_range(t: Any) -> tuple[float, float] | None:
    """``t=`` of :func:`stable_inverse`: ``None``, or two finite times ``a <= b``."""
    if t is None:
        return None
    try:
        a, b = (float(v) for v in t)
    except (TypeError, ValueError):
        raise _option_error("t", t, f"t must be a pair of times (a, b), got {t!r}") from None
    if not (math.isfinite(a) and math.isfinite(b) and a <= b):
        raise _option_error("t", t, f"t = ({a}, {b}) must be two finite times with a <= b")
    return (a, b)


def stable_inverse(
    params: Any = None,
    trajectory: Trajectory | None = None,
    method: str = "auto",
    dt: float | None = None,
    progress: Progress | None = None,
    *,
    t: tuple[float, float] | None = None,
    **solver_options: Any,
) -> Any:
    """Compute the stable inverse of a desired output.

    The computation runs in Rust with the GIL released (other Python threads keep running).

    Parameters
    ----------
    params : Robot, Parameters, mapping, MechanicalSystem, LinearSystem or python-control model, optional
        The system, as :func:`stinv.as_system` reads it: the robot (Table 1 with the printed
        model by default, or a mapping of overrides), a :class:`stinv.MechanicalSystem`, a
        mapping with ``"kind"`` shaped like the TOML ``[system]`` table (``{"kind":
        "cart-pole", "parameters": {...}}``, ``"mechanical"``, ``"linear"``, ``"robot"``),
        or a linear plant (:class:`stinv.LinearSystem`, a python-control ``StateSpace`` or
        ``TransferFunction``). The result is a :class:`StableInverse` for every continuous
        plant, a :class:`stinv.DiscreteInverse` for a discrete one.
    trajectory : Trajectory, optional
        The desired output; :class:`PaperTrajectory` ``()`` (the paper's) by default. Any
        kind: :class:`SepticTrajectory`, :class:`PolynomialTrajectory`, or samples
        (:meth:`Trajectory.from_samples`). For a discrete linear plant also a 1-D array of
        raw samples ``y[k]``, ``k = 0 .. n-1``, at its ``dt`` (a :class:`SequenceTrajectory`:
        no spline, held at ``y[0]`` before and ``y[-1]`` after).
    method : {"auto", "exact", "paper", "spectral", "modal"}, optional
        ``"auto"`` (default): the exact stable inverse by the solver that suits the plant,
        ``"modal"`` for a continuous linear plant (the exponential convolution of the reference:
        no iteration, termination ``"linear: exponential convolution"``, no replay), the
        spectral method for zero
        dynamics too stiff for explicit sweeps (``max |lambda| (tf - t0) > 300``), the exact
        method's sweeps otherwise (the result's ``method`` says which ran). ``"exact"``: the
        exact stable inverse by DOP853 sweeps; ``"paper"``: the paper's steps 1-6 as printed;
        ``"spectral"``: the exact stable inverse by piecewise Chebyshev collocation (``"spectral"``: the
        same boundary conditions, iterated with the linearised zero dynamics as preconditioner;
        a fraction of the work for plants whose nonlinearity is mild, such as the cart-pole,
        and a divergence or iteration-cap error where it is not). ``rtol`` sets its resolution relative to the
        solution's size; ``integrator``, ``atol``, ``continuation`` and ``max_steps``
        do not apply to it.
        A plant with several inputs takes ``"auto"`` or its own solver's name:
        ``"collocation"`` (mechanical), ``"modal"`` (linear; ``"recursion"`` in discrete time).
    dt : float, optional
        Sampling interval of the result's arrays (s, default 1e-3); :meth:`StableInverse.evaluate`
        gives any other time. A discrete plant is sampled at its own ``dt``.
    t : (float, float), optional
        The times the result's arrays cover, ``(a, b)``, on the round grid ``k dt`` (default:
        the output window, where ``u_d`` moves; its ends rounded out to multiples of ``dt``).
        Outside the window ``u_d`` and the states follow the tails (rest, or a linear plant's
        exponentials), so ``t=(0, 10)`` gives a whole experiment to feed a controller.
    preview : float, optional
        For a continuous plant: the preview ``T`` in seconds; the result is then a
        :class:`stinv.PreviewedInverse`, whose ``u_d(t)`` uses ``y_d`` on ``(-inf, t + T]``
        only (what a finite preview costs; a discrete plant streams through
        :class:`stinv.PreviewInverse`). A nonlinear plant is solved as a receding horizon:
        block by block (``block`` seconds, default ``min(T, 0.05)``), the exact inverse of
        ``y_d`` known up to the block's start plus ``T``, its unstable part closed there and
        its stable part carried from the previous block (``past="carried"``, the default, as
        an online controller holds it; ``past="recomputed"`` solves each block from rest at
        the window's start instead, at a cost that grows with the block's time).
    progress : callable, optional
        Called after each iteration as ``progress(iteration, change, rhs_evals)`` (with the GIL
        held). An exception it raises stops further calls and is raised by this function once
        the core returns.
    **solver_options
        Any option of :func:`default_options`: ``window`` ``[t_start, t_end]`` or ``padding``
        (default: the transition padded by 1 s), ``rtol``, ``atol``, ``tol`` (iteration
        threshold), ``max_iterations``, ``check_dt``, ``divergence_bound``,
        ``hyperbolicity_tol``, ``replay``, ``replay_rtol``, ``replay_atol``, ``max_steps``,
        ``accept_unconverged``, ``continuation``, ``anderson``, ``integrator``
        (``"auto"``, ``"rk45"`` or ``"dop853"``).

    Returns
    -------
    StableInverse or DiscreteInverse or PreviewedInverse

    Raises
    ------
    DivergenceError, IterationCapError
        (both :class:`ConvergenceError`) when the iteration diverges (the trajectory is too
        aggressive) or does not converge within ``max_iterations``.
    HyperbolicityError
        If the zero dynamics are not hyperbolic.
    ParameterError, TrajectoryError, OptionError
        For invalid inputs (an unknown option or method, a bad value, a window that does not
        contain the transition).
    IntegrationError
        If an integration fails.

    Examples
    --------
    >>> import stinv
    >>> r = stinv.stable_inverse(padding=1.0)          # the paper's window
    >>> r.converged, r.termination, (r.t_start, r.t_end)
    (True, 'converged', (0.0, 3.0))
    >>> r.t.shape, r.psi.shape, r.w.shape, r.u_d.shape
    ((3001,), (3001, 5), (3001, 8), (3001,))
    >>> bool(r.replay_max_error < 1e-6)
    True
    """
    system = as_system(params, "params")
    if isinstance(system, (MimoLinearSystem, MimoMechanicalSystem)):
        # Several inputs and outputs: one trajectory per output, solved exactly by the plant's
        # own solver (a mechanical plant's "collocation", a linear plant's "modal" or, in
        # discrete time, "recursion"), which method= may also name.
        own = getattr(system, "_method", None) or ("modal" if system.dt is None else "recursion")
        if method not in ("auto", own):
            raise _option_error(
                "method", method, f"method = {method!r}: a MIMO plant is inverted by {own}; method= takes 'auto' or {own!r}"
            )
        if progress is not None or "preview" in solver_options:
            raise _option_error("preview" if "preview" in solver_options else "progress", None, "not available for MIMO plants yet")
        return mimo_inverse(system, trajectory, dt, _sample_range(t), solver_options)
    linear = system if isinstance(system, LinearSystem) else None
    discrete = linear is not None and linear.is_discrete
    if discrete and trajectory is not None and not isinstance(trajectory, Trajectory):
        # Raw samples y[k] at the plant's dt: no spline (a continuous plant refuses them).
        trajectory = SequenceTrajectory(trajectory, linear.dt)  # type: ignore[union-attr]
    traj = _resolve_trajectory(trajectory)
    if not isinstance(method, str):
        raise TypeError(f"method must be a str, got {method!r}")
    if method not in METHODS:
        raise _option_error("method", method, f"unknown inversion method {method!r} (expected one of {', '.join(METHODS)})")
    if dt is not None:
        if isinstance(dt, (str, bytes, bool)):
            raise TypeError(f"dt must be a real number, got {dt!r}")
        dt = float(dt)
        if not (math.isfinite(dt) and dt > 0.0):
            raise _option_error("dt", dt, f"invalid dt = {dt}: must be finite and > 0")
    if progress is not None and not callable(progress):
        raise TypeError("progress must be callable or None")
    sample_range = _sample_range(t)
    preview = solver_options.pop("preview", None)
    block = solver_options.pop("block", None)
    past = solver_options.pop("past", None)
    if preview is not None and discrete:
        raise _option_error(
            "preview",
            preview,
            "preview= (offline, in seconds) is for continuous plants; a discrete plant streams through "
            "stinv.PreviewInverse",
        )
    if block is not None and (preview is None or linear is not None):
        raise _option_error(
            "block",
            block,
            "block= (s) is the receding horizon's block of a nonlinear plant with preview=; a linear plant's "
            "preview is exact at every sample",
        )
    if past is not None and (preview is None or linear is not None):
        raise _option_error(
            "past",
            past,
            "past= (carried or recomputed) is the receding horizon's stable part of a nonlinear plant with preview=",
        )
    if discrete and sample_range is not None:
        raise _option_error("t", t, "t= (a sampling range) is for continuous plants: a discrete inverse has one sample per k")
    if discrete:
        # The recursion is exact and immediate: method and progress have nothing to do.
        return discrete_inverse(linear, traj, dt, **solver_options)  # type: ignore[arg-type]
    if dt is not None:
        # The window holds the transition: a dt too fine for the transition is refused now,
        # not after the solve (the window's own check follows it).
        a, b = sample_range if sample_range is not None else (traj.t0, traj.tf)
        _core.check_grid(a, b, dt)
    handle = system._system.stable_inverse(traj._arg(), method, solver_options, progress)
    result = StableInverse(handle, system, traj, 1e-3 if dt is None else dt, sample_range)
    if preview is not None and linear is None:
        return receding_preview(
            system, result, traj, preview, block, 1e-3 if dt is None else dt, method, solver_options, past
        )
    if preview is not None:
        return previewed_inverse(linear, result, traj, preview)
    return result
