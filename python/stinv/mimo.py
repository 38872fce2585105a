"""Square linear plants with several inputs and outputs: ``x' = A x + B u`` (or
``x[k+1] = A x[k] + B u[k]``), ``y = C x + D u`` with ``m`` inputs and ``m`` outputs, inverted
exactly for one reference per output.

:class:`MimoLinearSystem` holds the plant (``B`` is ``n x m``, ``C`` ``m x n``, ``D`` ``m x m``);
``stinv.LinearSystem(A, B, C, D)`` with more than one input or output makes one, and so does a
python-control MIMO ``StateSpace`` passed where a system is expected. The outputs' relative
degrees ``(r_1, .., r_m)`` come from the Markov parameters, the zeros are the transmission
zeros, and :func:`stinv.stable_inverse` takes one trajectory per output (each with its own
transition times). The inverse is the Rust core's: the zero dynamics' bounded solution by
exponential convolution (continuous time) or by the split recursions (discrete time), with no
iteration.

Examples
--------
>>> import stinv
>>> g = stinv.LinearSystem([[-1, 0, 0], [0, -3, 0], [0, 0, -1]],
...                        [[1, 0], [0, 2], [0, 1]], [[1, 1, 0], [1, 0, 1]])
>>> g.relative_degrees, g.zeros()
((1, 1), array([1.+0.j]))
>>> y1 = stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0)
>>> y2 = stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=0.0)
>>> r = stinv.stable_inverse(g, [y1, y2])
>>> r.u_d.shape[1], [round(float(v), 9) for v in r.u_d[-1]]   # G(0)^-1 (1, 0)
(2, [3.0, -3.0])
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from . import _core
from .errors import _option_error
from .trajectory import Trajectory

__all__ = ["MimoLinearSystem", "MimoInverse", "MimoDesiredState", "as_mimo_system"]


def _matrix(name: str, value: Any, shape: tuple[int | None, int | None]) -> list[list[float]]:
    from .linear import _param_error

    m = np.asarray(value, dtype=float)
    if m.ndim == 0 and name == "D" and float(m) == 0.0:
        return []
    if m.ndim != 2:
        raise _param_error(name, None, f"{name} must be a matrix (2-D), got shape {m.shape}")
    for axis, want in enumerate(shape):
        if want is not None and m.shape[axis] != want:
            raise _param_error(name, None, f"{name} has shape {m.shape}, expected {shape[0] or 'n'} x {shape[1] or 'm'}")
    return [[float(x) for x in row] for row in m]


class MimoLinearSystem:
    """A square linear plant with ``m`` inputs and ``m`` outputs, checked and in normal form.

    Parameters
    ----------
    A : array_like, (n, n)
    B : array_like, (n, m)
    C : array_like, (m, n)
    D : array_like, (m, m), optional
        Direct feedthrough (zero by default); a nonzero row gives that output relative degree 0.
    dt : float, optional
        Sample time of a discrete plant; ``None`` (default) for continuous time.

    Raises
    ------
    ParameterError
        For mismatched sizes (a non-square plant: as many inputs as outputs are needed),
        non-finite entries, an output no input reaches, or a singular decoupling matrix (the
        plant has no vector relative degree; the message gives its condition number).
    """

    def __init__(self, A: Any, B: Any, C: Any, D: Any = 0.0, dt: float | None = None) -> None:
        from .linear import _dt

        a = _matrix("A", A, (None, None))
        b = _matrix("B", B, (len(a), None))
        c = _matrix("C", C, (None, len(a)))
        d = _matrix("D", D, (None, None))
        self._handle = _core.mimo_system(a, b, c, d, _dt(dt))

    def __reduce__(self):
        return (MimoLinearSystem, (self.A, self.B, self.C, self.D, self.dt))

    @property
    def A(self) -> np.ndarray:
        """``A``, ``(n, n)``."""
        return np.asarray(self._handle.a)

    @property
    def B(self) -> np.ndarray:
        """``B``, ``(n, m)``."""
        return np.asarray(self._handle.b)

    @property
    def C(self) -> np.ndarray:
        """``C``, ``(m, n)``."""
        return np.asarray(self._handle.c)

    @property
    def D(self) -> np.ndarray:
        """``D``, ``(m, m)``."""
        return np.asarray(self._handle.d)

    @property
    def dt(self) -> float | None:
        """The sample time (``None``: continuous)."""
        return self._handle.dt

    @property
    def is_discrete(self) -> bool:
        """Whether the plant is discrete."""
        return self._handle.dt is not None

    @property
    def nstates(self) -> int:
        """The state dimension ``n`` (python-control's name)."""
        return int(self.B.shape[0])

    @property
    def ninputs(self) -> int:
        """The number of inputs ``m`` (python-control's name)."""
        return int(self.B.shape[1])

    @property
    def noutputs(self) -> int:
        """The number of outputs ``m`` (python-control's name)."""
        return int(self.C.shape[0])

    @property
    def relative_degrees(self) -> tuple[int, ...]:
        """The vector relative degree ``(r_1, .., r_m)`` (per-output delays in discrete time)."""
        return tuple(int(r) for r in self._handle.relative_degrees)

    @property
    def decoupling(self) -> np.ndarray:
        """The decoupling matrix: row ``i`` the coefficients of ``u`` in ``y_i^(r_i)``."""
        return np.asarray(self._handle.decoupling)

    @property
    def state_names(self) -> tuple[str, ...]:
        """``x0, x1, ..``."""
        return tuple(f"x{i}" for i in range(self.nstates))

    @property
    def input_names(self) -> tuple[str, ...]:
        """``u0, u1, ..``."""
        return tuple(f"u{i}" for i in range(self.ninputs))

    @property
    def output_names(self) -> tuple[str, ...]:
        """``y0, y1, ..``."""
        return tuple(f"y{i}" for i in range(self.noutputs))

    def zeros(self) -> np.ndarray:
        """The transmission zeros (the zero-dynamics eigenvalues), sorted by real part."""
        return np.asarray(self._handle.zeros())

    def poles(self) -> np.ndarray:
        """The poles (eigenvalues of ``A``), sorted by real part."""
        return np.asarray(self._handle.poles())

    def dcgain(self) -> np.ndarray:
        """The static gain matrix ``G(0)`` (``G(1)`` in discrete time), ``(m, m)``; a
        :class:`ParameterError` for a pole at ``s = 0`` (``z = 1``)."""
        return np.asarray(self._handle.dc_gain())

    @property
    def _system(self) -> Any:
        """What the SISO-only functions use: refused by name for a MIMO plant."""
        raise _option_error(
            "system",
            None,
            f"a plant with {self.ninputs} inputs and outputs: stinv.stable_inverse takes it (one trajectory per output); "
            "stinv.PreviewInverse takes a discrete one; zero_dynamics, simulate, sweep and learn take SISO plants only for now (see zeros(), poles())",
        )

    def __repr__(self) -> str:
        kind = "continuous" if self.dt is None else f"dt={self.dt}"
        return f"<MimoLinearSystem n={self.nstates} m={self.ninputs} {kind} r={self.relative_degrees}>"


class MimoDesiredState(NamedTuple):
    """The stable inverse at given times (:meth:`MimoInverse.evaluate`)."""

    t: np.ndarray
    """The times, ``(N,)``."""
    u_d: np.ndarray
    """The inputs, ``(N, m)``."""
    y_d: np.ndarray
    """The desired outputs, ``(N, m)``."""
    x_d: np.ndarray
    """The states, ``(N, n)``."""
    eta: np.ndarray
    """The internal states, ``(N, n - sum r_i)``."""


class MimoInverse:
    """The exact stable inverse of a :class:`MimoLinearSystem` or of a mechanical plant with
    several inputs (:class:`stinv.mimo_mechanical.MimoMechanicalSystem`) (made by
    :func:`stinv.stable_inverse`): arrays ``t``, ``u_d`` and ``y_d`` of shape ``(N, m)``,
    ``x_d`` ``(N, n)``, on the round grid of ``dt`` over the window (or ``t=(a, b)``)."""

    def __init__(self, handle: Any, system: MimoLinearSystem, trajectories: Sequence[Trajectory], dt: float, sample_range: tuple[float, float] | None) -> None:
        self._handle = handle
        self.system = system
        """The plant."""
        self.trajectories = tuple(trajectories)
        """The references, one per output."""
        self.dt = dt
        """The grid spacing of the arrays."""
        s = handle.sample(dt, sample_range)
        self.t: np.ndarray = s["t"]
        """The times, ``(N,)``."""
        self.u_d: np.ndarray = s["u"]
        """The inputs, ``(N, m)``."""
        self.y_d: np.ndarray = s["y"]
        """The desired outputs, ``(N, m)``."""
        self.x_d: np.ndarray = s["x"]
        """The states, ``(N, n)``."""
        self.eta: np.ndarray = s["eta"]
        """The internal states (zero dynamics), ``(N, n - sum r_i)``."""
        self.window: tuple[float, float] = tuple(handle.window)  # type: ignore[assignment]
        """Where ``u_d`` moves: the transitions padded until the tails have decayed to ``tail_tol``."""
        self.u_max: np.ndarray = np.asarray(handle.u_max())
        """The largest ``|u_i|`` of each input over the window."""

    @property
    def input_names(self) -> tuple[str, ...]:
        """The inputs' names."""
        return self.system.input_names

    @property
    def output_names(self) -> tuple[str, ...]:
        """The outputs' names."""
        return self.system.output_names

    @property
    def method(self) -> str:
        """The solver: ``"modal"`` (exponential convolution), ``"recursion"`` (discrete) or
        ``"collocation"`` (a nonlinear plant: Chebyshev collocation and Newton's method)."""
        own = getattr(self.system, "_method", None)
        if own is not None:
            return own
        return "modal" if self.system.dt is None else "recursion"

    def evaluate(self, t: Any) -> MimoDesiredState:
        """The inverse at the times ``t`` (a scalar or an array; a discrete plant's at the nearest
        samples), exact at each (no interpolation)."""
        times = np.atleast_1d(np.asarray(t, dtype=float))
        if times.ndim != 1:
            raise _option_error("t", None, f"t must be a scalar or a 1-D array, got shape {times.shape}")
        s = self._handle.sample_at([float(v) for v in times])
        return MimoDesiredState(s["t"], s["u"], s["y"], s["x"], s["eta"])

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["_handle"] = None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._handle = self.system._handle.invert([tr._arg() for tr in self.trajectories], getattr(self, "_options", None))

    def __repr__(self) -> str:
        a, b = self.window
        return f"<MimoInverse m={self.system.ninputs} window=({a:.4g}, {b:.4g}) samples={len(self.t)}>"


def as_mimo_system(obj: Any) -> MimoLinearSystem | None:
    """``obj`` as a :class:`MimoLinearSystem` if it is one, or a python-control ``StateSpace``
    (``.A .B .C .D .dt``) with more than one input or output; ``None`` otherwise."""
    if isinstance(obj, MimoLinearSystem):
        return obj
    if all(hasattr(obj, k) for k in ("A", "B", "C", "D")):
        b, c = np.atleast_2d(np.asarray(obj.B, dtype=float)), np.atleast_2d(np.asarray(obj.C, dtype=float))
        if b.shape[1] > 1 or c.shape[0] > 1:
            # dt as python-control gives it: 0 or None continuous, a sample time discrete
            # (MimoLinearSystem checks it as LinearSystem does; True, "unspecified", is refused).
            return MimoLinearSystem(obj.A, b, c, np.atleast_2d(np.asarray(obj.D, dtype=float)), getattr(obj, "dt", None))
    return None


def mimo_inverse(system: Any, trajectories: Any, dt: float | None, sample_range: tuple[float, float] | None, options: dict[str, Any]) -> MimoInverse:
    """:func:`stinv.stable_inverse` for a :class:`MimoLinearSystem` (see there)."""
    if isinstance(trajectories, Trajectory) or not isinstance(trajectories, Sequence):
        raise _option_error(
            "trajectory",
            None,
            f"a plant with {system.noutputs} outputs needs a list of {system.noutputs} trajectories (one per output), got {type(trajectories).__name__}",
        )
    trajs = list(trajectories)
    for i, tr in enumerate(trajs):
        if not isinstance(tr, Trajectory):
            raise TypeError(f"trajectory {i} must be a stinv trajectory, got {type(tr).__name__}")
    if dt is not None and (isinstance(dt, (bool, str, bytes)) or not (math.isfinite(float(dt)) and float(dt) > 0.0)):
        raise _option_error("dt", dt, f"invalid dt = {dt!r}: must be a finite number > 0")
    if system.dt is not None:
        if dt is not None and not math.isclose(dt, system.dt, rel_tol=1e-9):
            raise _option_error("dt", dt, f"a discrete plant is sampled at its own dt = {system.dt}, not {dt}")
        dt = system.dt
    elif dt is None:
        dt = 1e-3
    opts = dict(options)
    opts.pop("method", None)
    # The modal convolution has no integrator, iteration or replay: only these options apply
    # (a nonlinear plant's collocation adds its resolution and Newton's iteration cap).
    used = getattr(system, "_inverse_options", {"window", "padding", "tail_tol", "max_padding", "check_dt", "hyperbolicity_tol"})
    for name in opts:
        if name not in used:
            raise _option_error(name, opts[name], f"option {name!r} does not apply to a MIMO plant's inverse; it takes {', '.join(sorted(used))}")
    handle = system._handle.invert([tr._arg() for tr in trajs], opts or None)
    result = MimoInverse(handle, system, trajs, dt, sample_range)
    result._options = opts or None  # type: ignore[attr-defined]
    return result
