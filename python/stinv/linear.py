"""Linear plants: continuous ``x' = A x + B u`` or discrete ``x[k+1] = A x[k] + B u[k]``, with
``y = C x + D u``, of any relative degree, from matrices, a transfer function or a
python-control model.

The inversion is the Rust core's (:mod:`stinv` never calls Python per evaluation):

* continuous time: the exact stable inverse, whose window is the transition itself (the tails
  along the linear manifolds are exact); the arrays cover the transition padded until the
  pre-actuation and the settling have decayed to ``tail_tol``;
* discrete time: the bounded inverse sequence by recursion, stable zero modes forward from the
  rest before the move, unstable ones backward from the rest after it, so that
  ``y[k] = y_d(k dt)`` for every ``k``; :meth:`DiscreteInverse.compare` feeds it and the
  practitioners' baselines (ZPETC, ZMETC, NPZ-ignore, the causal inverse) through the plant.

python-control is optional: a ``control.StateSpace`` or ``control.TransferFunction`` is read by
its attributes (``A B C D dt``, or ``num den dt``), so stinv never imports ``control``.

Examples
--------
>>> import stinv
>>> g = stinv.LinearSystem.from_tf([-1, 1], [1, 6, 11, 6])      # (1 - s)/((s+1)(s+2)(s+3))
>>> g.relative_degree, [round(float(z.real), 9) for z in g.zeros()]
(2, [1.0])
>>> r = stinv.stable_inverse(g, stinv.SepticTrajectory(1.0, 2.0, 0.0, 1.0))
>>> round(float(r.u_d[-1]), 9)                                   # 1 / G(0)
6.0
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from . import _core
from ._samples import LazySamples
from .errors import ParameterError, _option_error


def _param_error(name: str, value: object, message: str) -> ParameterError:
    """A :class:`ParameterError` naming the model's field, like the core's."""
    err = ParameterError(message)
    err.name = name
    err.value = value
    return err

__all__ = [
    "LinearSystem",
    "LinearInverse",
    "DiscreteInverse",
    "LinearDesiredState",
    "FeedforwardResult",
    "as_linear_system",
    "LinearZeros",
    "linear_zeros",
]


def _vector(name: str, v: Any, n: int | None = None) -> list[float]:
    a = np.asarray(v, dtype=float)
    if a.ndim == 2 and 1 in a.shape:
        a = a.reshape(-1)
    if a.ndim == 0:
        a = a.reshape(1)
    if a.ndim != 1:
        raise _param_error(name, None, f"{name} must be a vector (one column or one row), got shape {a.shape}")
    if n is not None and a.size != n:
        raise _param_error(name, None, f"{name} has {a.size} entries, expected {n}")
    return [float(x) for x in a]


def _dt(dt: Any) -> float | None:
    """python-control's conventions: None, 0 or False continuous; True unspecified discrete."""
    if dt is None or dt is False:
        return None
    if dt is True:
        raise _param_error("dt", True, "a discrete model with an unspecified sample time (dt=True): give dt in seconds")
    if isinstance(dt, (str, bytes)):
        raise TypeError(f"dt must be a real number or None, got {dt!r}")
    try:
        value = float(dt)
    except (TypeError, ValueError):
        raise TypeError(f"dt must be a real number or None, got {dt!r}") from None
    if value == 0.0:
        return None
    if not (math.isfinite(value) and value > 0.0):
        raise _param_error("dt", value, f"dt = {value} must be finite and positive (None for continuous time)")
    return value


class LinearSystem:
    """A linear SISO plant, checked and in normal form.

    Parameters
    ----------
    A : array_like, (n, n)
    B : array_like, (n,) or (n, 1)
    C : array_like, (n,) or (1, n)
    D : float, optional
        Direct feedthrough; ``D != 0`` gives relative degree 0.
    dt : float, optional
        Sample time of a discrete plant; ``None`` (default) for continuous time.

    Raises
    ------
    ParameterError
        For mismatched sizes, non-finite entries, an input that never reaches the output, or
        an invalid ``dt`` (the message names the matrix and entry).

    Examples
    --------
    >>> import stinv
    >>> s = stinv.LinearSystem([[0, 1], [-2, -3]], [0, 1], [1, -0.5])
    >>> s.relative_degree, s.zeros()
    (1, array([2.+0.j]))
    """

    def __init__(self, A: Any, B: Any, C: Any, D: Any = 0.0, dt: float | None = None) -> None:
        a = np.asarray(A, dtype=float)
        if a.ndim != 2 or a.shape[0] != a.shape[1]:
            raise _param_error("A", None, f"A must be a square matrix, got shape {a.shape}")
        n = a.shape[0]
        d = np.asarray(D, dtype=float)
        if d.size != 1:
            raise _param_error("D", None, f"D must be a scalar (one input, one output), got shape {d.shape}")
        self._handle = _core.linear_system(
            [[float(x) for x in row] for row in a], _vector("B", B, n), _vector("C", C, n), float(d.reshape(-1)[0]), _dt(dt)
        )

    @classmethod
    def from_tf(
        cls,
        num: Sequence[float],
        den: Sequence[float],
        dt: float | None = None,
        *,
        delay: float | None = None,
        pade_order: int | None = None,
    ) -> LinearSystem:
        """The plant ``G = num / den`` (coefficients highest power first, in ``s`` or ``z``),
        realised in controllable canonical form (as ``scipy.signal.tf2ss``) and balanced
        internally, so raw SI coefficients spanning fifteen decades are fine.

        ``delay`` (s) puts a pure delay in series: in continuous time its Padé approximation
        of order ``pade_order`` (default 2; it adds ``pade_order`` right-half-plane zeros near
        ``2 pade_order / delay``, which the stable inverse pre-actuates for), in discrete time
        exactly ``delay / dt`` samples (a whole number). Leading zeros of a discrete ``num``
        are a delay too.

        Raises
        ------
        ParameterError
            For an improper or zero transfer function, a zero denominator, non-finite
            coefficients, a delay that is not positive (or not whole samples).
        """
        self = cls.__new__(cls)
        self._handle = _core.linear_from_tf(
            _vector("num", num),
            _vector("den", den),
            _dt(dt),
            None if delay is None else float(delay),
            None if pade_order is None else int(pade_order),
        )
        return self

    def __reduce__(self):
        # The realisation reproduces the plant exactly (from_tf's companion form included).
        return (LinearSystem, (self.A, self.B.reshape(-1), self.C.reshape(-1), self.D, self.dt))

    def _config_section(self) -> dict[str, Any]:
        """The ``[system]`` table of this plant (its realisation ``A, B, C, D``)."""
        sec: dict[str, Any] = {
            "kind": "linear",
            "A": self.A.tolist(),
            "B": self.B.reshape(-1).tolist(),
            "C": self.C.reshape(-1).tolist(),
            "D": float(self.D),
        }
        if self.dt is not None:
            sec["dt"] = float(self.dt)
        return sec

    @property
    def A(self) -> np.ndarray:
        """``A``, ``(n, n)``."""
        return np.asarray(self._handle.A)

    @property
    def B(self) -> np.ndarray:
        """``B``, ``(n,)``."""
        return np.asarray(self._handle.B)

    @property
    def C(self) -> np.ndarray:
        """``C``, ``(n,)``."""
        return np.asarray(self._handle.C)

    @property
    def D(self) -> float:
        """``D``."""
        return float(self._handle.D)

    @property
    def dt(self) -> float | None:
        """The sample time (``None``: continuous)."""
        return self._handle.dt

    @property
    def is_discrete(self) -> bool:
        """Whether the plant is discrete."""
        return self._handle.dt is not None

    @property
    def n_states(self) -> int:
        """The state dimension ``n``."""
        return len(self._handle.B)

    @property
    def relative_degree(self) -> int:
        """The relative degree (the delay ``d`` in discrete time), from the Markov parameters."""
        return int(self._handle.relative_degree)

    @property
    def gain(self) -> float:
        """``C A^(r-1) B`` (``D`` for relative degree 0)."""
        return float(self._handle.gain)

    @property
    def state_names(self) -> tuple[str, ...]:
        """``x0, x1, ..``."""
        return tuple(f"x{i}" for i in range(self.n_states))

    def zeros(self) -> np.ndarray:
        """The transmission zeros (the zero-dynamics eigenvalues), sorted by real part."""
        return np.asarray(self._handle.zeros())

    def poles(self) -> np.ndarray:
        """The poles (eigenvalues of ``A``), sorted by real part."""
        return np.asarray(self._handle.poles())

    def dc_gain(self) -> float:
        """The static gain ``G(0)`` (``G(1)`` in discrete time)."""
        return float(self._handle.dc_gain())

    def __repr__(self) -> str:
        return repr(self._handle).replace("<stinv ", "<")


def as_linear_system(obj: Any) -> LinearSystem | None:
    """``obj`` as a :class:`LinearSystem`, or ``None`` if it is not a linear model.

    Accepts a :class:`LinearSystem`, or by duck typing a python-control ``StateSpace``
    (``.A .B .C .D .dt``) or ``TransferFunction`` (``.num .den .dt``, SISO).
    """
    if isinstance(obj, LinearSystem):
        return obj
    if all(hasattr(obj, k) for k in ("A", "B", "C", "D")):
        return LinearSystem(obj.A, obj.B, obj.C, np.asarray(obj.D, dtype=float).reshape(-1)[0] if np.size(obj.D) == 1 else obj.D, getattr(obj, "dt", None))
    if hasattr(obj, "num") and hasattr(obj, "den"):
        num = getattr(obj, "num_list", None) or obj.num
        den = getattr(obj, "den_list", None) or obj.den

        def siso(p: Any, name: str) -> list[float]:
            while isinstance(p, (list, tuple)) and len(p) == 1:
                p = p[0]
            if isinstance(p, (list, tuple)) and p and isinstance(p[0], (list, tuple, np.ndarray)):
                raise _param_error(name, None, f"a SISO transfer function is needed; {name} has {len(p)} channels")
            return _vector(name, p)

        return LinearSystem.from_tf(siso(num, "num"), siso(den, "den"), getattr(obj, "dt", None))
    return None


class LinearZeros(NamedTuple):
    """What :func:`stinv.zero_dynamics` reports for a linear plant."""

    zeros: np.ndarray
    """The transmission zeros (the zero-dynamics eigenvalues), sorted by real part."""
    poles: np.ndarray
    """The poles, sorted by real part."""
    relative_degree: int
    """The relative degree (the delay in discrete time)."""
    gain: float
    """``C A^(r-1) B`` (``D`` for relative degree 0)."""
    n_stable: int
    """Zeros with ``Re < 0`` (``|z| < 1`` in discrete time)."""
    n_unstable: int
    """The others: the pre-actuation of the stable inverse comes from these."""
    dt: float | None
    """The sample time (``None``: continuous)."""


def linear_zeros(system: LinearSystem) -> LinearZeros:
    """The zeros, poles and relative degree of a linear plant.

    Examples
    --------
    >>> import stinv
    >>> z = stinv.zero_dynamics(stinv.LinearSystem.from_tf([-1, 1], [1, 6, 11, 6]))
    >>> z.relative_degree, z.n_stable, z.n_unstable, z.gain
    (2, 0, 1, -1.0)
    """
    zeros = system.zeros()
    stable = np.abs(zeros) < 1.0 if system.is_discrete else zeros.real < 0.0
    return LinearZeros(
        zeros, system.poles(), system.relative_degree, system.gain, int(stable.sum()), int((~stable).sum()), system.dt
    )


class LinearDesiredState(NamedTuple):
    """The inverse of a linear plant at some time(s)."""

    t: Any
    """Time (s)."""
    y_d: Any
    """Desired output."""
    x: np.ndarray
    """Desired plant state (``n`` components)."""
    w: np.ndarray
    """Internal state (the normal form's ``eta``)."""
    u_d: Any
    """Nominal input."""


class SystemInverse(LazySamples):
    """The stable inverse of a plant other than the robot: a continuous :class:`LinearSystem`
    (:class:`LinearInverse`) or a :class:`stinv.MechanicalSystem`.

    Attributes
    ----------
    t, y_d, u_d : numpy.ndarray
        Samples over :attr:`output_window` (the transition padded until the tails decayed to
        ``tail_tol``), every ``dt``; taken from the Rust solution, all arrays in one pass, when
        one of them (or ``u_max``) is first read.
    x : numpy.ndarray
        Desired plant states, ``(len(t), n)``, columns :attr:`state_names`.
    w : numpy.ndarray
        Internal states (``eta``), ``(len(t), n - r)``.
    t_start, t_end : float
        The window of the sweeps: for a linear plant the transition (the tails outside are
        exact), for a mechanical plant sized from the zero dynamics (linearised tails outside).
    output_window : tuple of float
        Where the arrays are sampled.
    iterations, converged, termination, replay_max_error, note, u_max, rhs_evals, steps
        As :class:`stinv.StableInverse`.
    method : str
        The solver that ran: ``"spectral"`` or ``"exact"`` (``method="auto"`` resolved).
    """

    _ARRAYS = ("t", "y_d", "x", "w", "u_d")
    t: np.ndarray
    y_d: np.ndarray
    x: np.ndarray
    w: np.ndarray
    u_d: np.ndarray
    u_max: float

    def __init__(self, handle: Any, system: Any, trajectory: Any, dt: float) -> None:
        self._handle = handle
        self.system = system
        self.trajectory = trajectory
        self.dt = dt
        # The arrays (and u_max) are sampled when first read (LazySamples); dt is checked now.
        self._check_samples(handle, dt)
        self.state_names: tuple[str, ...] = tuple(handle.state_names)
        self.internal_names: tuple[str, ...] = tuple(handle.internal_names)
        self.t_start: float = handle.t_start
        self.t_end: float = handle.t_end
        self.output_window: tuple[float, float] = tuple(handle.output_window)  # type: ignore[assignment]
        self.iterations: int = handle.iterations
        self.converged: bool = handle.converged
        self.termination: str = handle.termination
        self.replay_max_error: float | None = handle.replay_max_error
        self.note: str | None = handle.note
        self.method: str = handle.method
        self.integrator: str = handle.integrator
        self.rhs_evals: int = handle.rhs_evals
        self.steps: int = handle.steps

    def __getstate__(self) -> dict[str, Any]:
        # The arrays and inputs pickle; the Rust solution is recomputed on the first evaluate().
        options = dict(self._handle.options) if self._handle is not None else self._options
        state = super().__getstate__()
        state["_options"] = options
        return state

    def _ensure_handle(self) -> Any:
        if self._handle is None:
            from .inversion import stable_inverse

            opts = dict(self._options)
            method = opts.pop("method", self.method)
            self._handle = stable_inverse(self.system, self.trajectory, method=method, dt=self.dt, **opts)._handle
        return self._handle

    def evaluate(self, t: Any) -> LinearDesiredState:
        """The inverse at any time(s): the sweeps inside the window, the exact tails outside."""
        arr = np.asarray(t, dtype=float)
        d = self._ensure_handle().evaluate(np.ascontiguousarray(arr.reshape(-1)))
        if arr.ndim == 0:
            return LinearDesiredState(float(d["t"][0]), float(d["y_d"][0]), d["x"][0], d["w"][0], float(d["u_d"][0]))
        s = arr.shape
        return LinearDesiredState(
            d["t"].reshape(s),
            d["y_d"].reshape(s),
            d["x"].reshape(s + (d["x"].shape[1],)),
            d["w"].reshape(s + (d["w"].shape[1],)),
            d["u_d"].reshape(s),
        )

    def __repr__(self) -> str:
        a, b = self.output_window
        return (
            f"<{type(self).__name__} window=[{self.t_start:g}, {self.t_end:g}] output=[{a:.4g}, {b:.4g}] "
            f"iterations={self.iterations} u_max={self.u_max:.4g} samples={len(self.t)}>"
        )


class LinearInverse(SystemInverse):
    """The stable inverse of a continuous :class:`LinearSystem` (see :class:`SystemInverse`)."""


class FeedforwardResult(NamedTuple):
    """A feedforward input of a discrete plant fed through the plant from rest."""

    name: str
    """``"stable-inversion"``, ``"zpetc"``, ``"zmetc"``, ``"npz-ignore"`` or ``"causal"``."""
    t: np.ndarray
    """Sample times."""
    u: np.ndarray
    """The inputs (until divergence for a diverging baseline)."""
    y: np.ndarray
    """The plant's output."""
    max_error: float
    """``max |y - y_d|``."""
    rms_error: float
    """The rms of ``y - y_d``."""
    u_max: float
    """``max |u|``."""
    diverged_at: float | None
    """When ``|u|`` passed 100 times the static input (the causal inverse), else ``None``."""
    note: str | None = None
    """Set when the plant is unstable (poles outside the unit circle): fed open loop from rest,
    any input error grows, and the errors measure that growth."""


class DiscreteInverse:
    """The bounded inverse of a discrete :class:`LinearSystem`, on the sample grid ``t = k dt``.

    Attributes
    ----------
    k : numpy.ndarray
        Sample indices of the arrays: the computed range extended until the tails decayed to
        ``tail_tol``.
    t, y_d, u_d : numpy.ndarray
        ``k dt``, ``y_d(k dt)`` and the inverse sequence.
    x, w : numpy.ndarray
        Desired plant and internal states.
    """

    def __init__(self, handle: Any, system: LinearSystem, trajectory: Any, options: dict[str, Any] | None = None) -> None:
        self._handle = handle
        self._options = dict(options or {})
        self.system = system
        self.trajectory = trajectory
        self.dt: float = handle.dt
        first, last = handle.range
        d = handle.samples(first, last)
        self.k = np.asarray(d["k"])
        for name in ("t", "y_d", "u_d", "x", "w"):
            setattr(self, name, d[name])
        self.state_names = system.state_names

    def inputs_at(self, k: Any) -> np.ndarray:
        """``u_d[k]`` at any integer sample indices (exact tails outside the computed range)."""
        arr = np.asarray(k)
        if not np.issubdtype(arr.dtype, np.integer):
            raise TypeError(f"sample indices must be integers, got dtype {arr.dtype}")
        return np.asarray(self._handle.inputs_at(np.ascontiguousarray(arr.reshape(-1), dtype=np.int64))).reshape(arr.shape)

    def compare(self) -> list[FeedforwardResult]:
        """The stable inverse and the baselines (ZPETC, ZMETC, NPZ-ignore, causal) over the
        arrays' samples, each fed through the plant from rest: the comparison practitioners
        make."""
        first, last = int(self.k[0]), int(self.k[-1])
        out = []
        for r in self._handle.compare(first, last):
            n = len(r["u"])
            out.append(
                FeedforwardResult(
                    r["name"], self.t[:n], r["u"], r["y"], r["max_error"], r["rms_error"], r["u_max"], r["diverged_at"], r.get("note")
                )
            )
        return out

    def __reduce__(self):
        # The recursion is exact and cheap: a pickle holds its inputs and recomputes it (the
        # Rust handle does not pickle).
        return (_discrete_inverse, (self.system, self.trajectory, self._options))

    def __repr__(self) -> str:
        return f"<DiscreteInverse dt={self.dt:g} samples={len(self.k)} k=[{self.k[0]}, {self.k[-1]}]>"


def stable_inverse_linear(
    system: LinearSystem, trajectory: Any, method: str, dt: float | None, progress: Any, **options: Any
) -> LinearInverse | DiscreteInverse:
    """The inverse of a linear plant (called by :func:`stinv.stable_inverse`)."""
    if method not in _core.METHODS:
        raise _option_error("method", method, f"unknown inversion method {method!r} (expected one of {', '.join(_core.METHODS)})")
    if system.is_discrete:
        # The recursion is exact and immediate: ``method`` and ``progress`` have nothing to do.
        allowed = {"tail_tol", "hyperbolicity_tol", "max_tail_samples"}
        unknown = sorted(set(options) - allowed)
        if unknown:
            raise _option_error(unknown[0], None, f"option {unknown[0]!r} does not apply to a discrete plant (options: {', '.join(sorted(allowed))})")
        if dt is not None:
            raise _option_error("dt", dt, "a discrete plant is sampled at its own dt; do not pass dt")
        cap = options.get("max_tail_samples")
        if cap is not None and (isinstance(cap, bool) or not isinstance(cap, (int, np.integer)) or cap < 0):
            # (a negative count surfaced as an OverflowError of the conversion)
            raise _option_error("max_tail_samples", cap, f"invalid max_tail_samples = {cap!r}: must be an integer >= 0")
        handle = _core.invert_discrete(system._handle, trajectory._arg(), **options)
        return DiscreteInverse(handle, system, trajectory, options)
    step = 1e-3 if dt is None else dt
    handle = _core.invert_linear(system._handle, trajectory._arg(), method, options, progress)
    return LinearInverse(handle, system, trajectory, step)


def _discrete_inverse(system: LinearSystem, trajectory: Any, options: dict[str, Any]) -> DiscreteInverse:
    """Unpickle a :class:`DiscreteInverse`: the same inverse, recomputed from its inputs."""
    return stable_inverse_linear(system, trajectory, "auto", None, None, **options)  # type: ignore[return-value]
