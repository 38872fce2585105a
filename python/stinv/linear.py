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
>>> r = stinv.stable_inverse(g, stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0))
>>> round(float(r.u_d[-1]), 9)                                   # 1 / G(0)
6.0
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from . import _core
from ._held import HeldSystem
from .errors import ParameterError, _option_error


def _param_error(name: str, value: object, message: str) -> ParameterError:
    """A :class:`ParameterError` naming the model's field, like the core's."""
    err = ParameterError(message)
    err.name = name
    err.value = value
    return err

__all__ = [
    "LinearSystem",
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


class LinearSystem(HeldSystem):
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

    def __new__(cls, A: Any = None, B: Any = None, C: Any = None, D: Any = 0.0, dt: float | None = None) -> Any:
        # More than one input or output: a square MIMO plant (stinv.MimoLinearSystem).
        # (A row B, 1 x n, or a column C, n x 1, stays SISO as before.)
        n = np.shape(A)[0] if np.ndim(A) == 2 else -1
        if (np.ndim(B) == 2 and np.shape(B)[0] == n and np.shape(B)[1] > 1) or (np.ndim(C) == 2 and np.shape(C)[1] == n and np.shape(C)[0] > 1):
            from .mimo import MimoLinearSystem

            return MimoLinearSystem(A, B, C, D, dt)
        return super().__new__(cls)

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
        # A sampled plant pickles as its continuous model and dt (it keeps the model, for
        # DiscreteInverse.ptc); otherwise the realisation reproduces the plant exactly
        # (from_tf's companion form included).
        continuous = getattr(self, "_continuous", None)
        if continuous is not None:
            return (_discretized, (continuous, self.dt))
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
    def nstates(self) -> int:
        """The state dimension ``n`` (python-control's name)."""
        return len(self._handle.B)

    @property
    def n_states(self) -> int:
        """The state dimension ``n``: the former name of :attr:`nstates`, kept as an alias."""
        return self.nstates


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
        return tuple(f"x{i}" for i in range(self.nstates))

    def zeros(self) -> np.ndarray:
        """The transmission zeros (the zero-dynamics eigenvalues), sorted by real part (the
        values of python-control's ``zeros()``, which leaves them unsorted)."""
        return np.asarray(self._handle.zeros())

    def poles(self) -> np.ndarray:
        """The poles (eigenvalues of ``A``), sorted by real part (python-control's
        ``poles()``, sorted)."""
        return np.asarray(self._handle.poles())

    def dcgain(self) -> float:
        """The static gain ``G(0)`` (``G(1)`` in discrete time), python-control's ``dcgain()``.

        Where python-control returns ``inf`` (a pole at ``s = 0``, ``z = 1``), this is a
        :class:`ParameterError` saying so.

        Examples
        --------
        >>> import stinv
        >>> round(stinv.LinearSystem.from_tf([-1, 1], [1, 6, 11, 6]).dcgain(), 12)     # 1/6
        0.166666666667
        """
        return float(self._handle.dc_gain())

    def dc_gain(self) -> float:
        """The static gain: the former name of :meth:`dcgain`, kept as an alias."""
        return self.dcgain()

    def discretize(self, dt: float, method: str = "zoh") -> LinearSystem:
        """The discrete plant seen through a hold and a sampler of period ``dt`` (s):
        python-control's ``sample_system`` / ``c2d``, computed by the Rust core.

        ``method="zoh"`` (the only hold so far): the zero-order hold, exact by the matrix
        exponential of ``[[A, B], [0, 0]] dt``; ``C`` and ``D`` are kept. A zero-order hold
        adds sampling zeros: ``r - 1`` of them for relative degree ``r``, near ``-1`` for
        ``r = 2`` and near ``-3.732`` and ``-0.268`` for ``r = 3`` (Astrom, Hagander and
        Sternby), so the sampled plant of relative degree 3 or more is non-minimum-phase; its
        stable inverse (and :class:`stinv.PreviewInverse`) handles those zeros like any other.

        Raises
        ------
        ParameterError
            For a ``dt`` that is not finite and positive, or so large that ``e^(A dt)``
            overflows.
        OptionError
            For another ``method``, or a plant that is already discrete.

        Examples
        --------
        >>> import stinv
        >>> g = stinv.LinearSystem.from_tf([1], [1, 0, 0, 0])          # 1/s^3
        >>> gd = g.discretize(0.1)
        >>> gd.dt, [round(float(z.real), 6) for z in gd.zeros()]      # -2 -+ sqrt(3)
        (0.1, [-3.732051, -0.267949])
        """
        if isinstance(dt, bool) or not isinstance(dt, (int, float, np.integer, np.floating)):
            raise TypeError(f"dt must be a real number, got {dt!r}")
        if not isinstance(method, str):
            raise TypeError(f"method must be a string, got {method!r}")
        out = LinearSystem.__new__(LinearSystem)
        out._handle = self._handle.discretize(float(dt), method)
        out._continuous = self
        return out

    def _build_system(self) -> Any:
        """The continuous plant as a ``stinv._core.System`` (made with the plant); an
        :class:`OptionError` for a discrete plant, whose inverse is a sequence."""
        return self._handle.system

    def _mismatch(self, plant: Any) -> Any:
        """A linear plant takes no parameter overrides: always an :class:`OptionError`."""
        raise _option_error("plant", None, "a linear plant takes no plant overrides: the simulated plant is the model")

    def __repr__(self) -> str:
        return repr(self._handle).replace("<stinv ", "<")


def as_linear_system(obj: Any) -> LinearSystem | None:
    """``obj`` as a :class:`LinearSystem`, or ``None`` if it is not a linear model.

    Accepts a :class:`LinearSystem`, or by duck typing a python-control ``StateSpace``
    (``.A .B .C .D .dt``) or ``TransferFunction`` (``.num .den .dt``, SISO).
    """
    if isinstance(obj, LinearSystem):
        return obj
    from .mimo import as_mimo_system

    mimo = as_mimo_system(obj)
    if mimo is not None:
        return mimo  # type: ignore[return-value]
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


class FeedforwardResult(NamedTuple):
    """A feedforward input of a discrete plant fed through the plant from rest."""

    name: str
    """``"stable-inversion"``, ``"zpetc"``, ``"zmetc"``, ``"npz-ignore"``, ``"causal"`` or
    ``"ptc"`` (multirate perfect tracking control, :meth:`DiscreteInverse.ptc`)."""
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
    any input error grows, and the errors measure that growth; always set for ``ptc`` (its
    frame and the condition number of ``B_bar``)."""
    unavailable: str | None = None
    """Why this baseline cannot serve the plant (``ptc`` of a plant given in discrete time, or
    of an uncontrollable pair); the arrays are then empty and the numbers NaN."""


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

    def _result(self, r: dict[str, Any]) -> FeedforwardResult:
        if "unavailable" in r:
            empty = np.empty(0)
            nan = float("nan")
            return FeedforwardResult(r["name"], empty, empty, empty, nan, nan, nan, None, None, r["unavailable"])
        n = len(r["u"])
        return FeedforwardResult(
            r["name"], self.t[:n], r["u"], r["y"], r["max_error"], r["rms_error"], r["u_max"], r["diverged_at"], r.get("note")
        )

    def compare(self) -> list[FeedforwardResult]:
        """The stable inverse and the baselines (ZPETC, ZMETC, NPZ-ignore, causal, and
        multirate perfect tracking control) over the arrays' samples, each fed through the
        plant: the comparison practitioners make. The ``ptc`` row is last; for a plant that it
        cannot serve (given in discrete time, or uncontrollable) its ``unavailable`` says why."""
        first, last = int(self.k[0]), int(self.k[-1])
        return [self._result(r) for r in self._handle.compare(first, last)]

    def ptc(self) -> FeedforwardResult:
        """Fujimoto's multirate perfect tracking control over the arrays' samples, for a plant
        sampled from a continuous one (:meth:`LinearSystem.discretize`): the continuous
        stable inverse's state ``x_d`` at every ``n``-th sample (``n`` the order), the input
        ``u_vec[i] = B_bar^-1 (x_d((i+1) T_r) - A_s^n x_d(i T_r))`` held for ``dt``, and the
        continuous plant's output at the samples. The state is exact at the frame instants;
        between them ``y`` deviates from ``y_d``, less as ``dt`` shrinks.

        Raises :class:`stinv.errors.ParameterError` for a plant given in discrete time (no
        continuous model) or an uncontrollable pair (the condition number of ``B_bar``)."""
        first, last = int(self.k[0]), int(self.k[-1])
        return self._result(self._handle.ptc(first, last))

    def __reduce__(self):
        # The recursion is exact and cheap: a pickle holds its inputs and recomputes it (the
        # Rust handle does not pickle).
        return (_discrete_inverse, (self.system, self.trajectory, self._options))

    def __repr__(self) -> str:
        return f"<DiscreteInverse dt={self.dt:g} samples={len(self.k)} k=[{self.k[0]}, {self.k[-1]}]>"


def _discretized(continuous: LinearSystem, dt: float) -> LinearSystem:
    """Unpickle a sampled :class:`LinearSystem`: its continuous model sampled again."""
    return continuous.discretize(dt)


def discrete_inverse(system: LinearSystem, trajectory: Any, dt: float | None, **options: Any) -> DiscreteInverse:
    """The bounded inverse of a discrete plant (called by :func:`stinv.stable_inverse`): the
    recursion is exact and immediate, so there is no method and no progress."""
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


def _discrete_inverse(system: LinearSystem, trajectory: Any, options: dict[str, Any]) -> DiscreteInverse:
    """Unpickle a :class:`DiscreteInverse`: the same inverse, recomputed from its inputs."""
    return discrete_inverse(system, trajectory, None, **options)


def __getattr__(name: str) -> Any:
    # The continuous inverse of every plant is one class, stinv.StableInverse (defined with
    # stable_inverse, which imports this module); its former names here resolve to it.
    if name in ("LinearInverse", "SystemInverse"):
        from .inversion import StableInverse

        return StableInverse
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
