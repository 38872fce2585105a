"""Desired output trajectories ``y_d(t)`` with analytic derivatives, evaluated in Rust.

Every kind is rest-to-rest: constant ``start`` before ``t0``, constant ``start + height`` after
``tf``. With ``s = (t - t0) / (tf - t0)``:

* ``"paper"`` (section 4): ``y_d = start + height (s - sin(2 pi s) / (2 pi))``; with ``t0 = 1``,
  ``tf = 2``, ``height = 2`` this is ``2 (t - t0) - sin(2 pi (t - t0)) / pi``. It is C^2.
* ``"septic"``: ``y_d = start + height (35 s^4 - 84 s^5 + 70 s^6 - 20 s^7)``, C^3.
* ``"polynomial"`` (:class:`PolynomialTrajectory`): the rest-to-rest polynomial of degree
  ``2k + 1`` whose first ``k`` derivatives vanish at both ends, C^k (``k = 3`` is the septic).
* ``"samples"`` (:meth:`Trajectory.from_samples`): the odd-degree spline through samples, at
  rest at both ends, optionally after Whittaker-Henderson smoothing of noisy samples.
"""

from __future__ import annotations

import warnings
from typing import Any, NamedTuple, Union

import numpy as np

from . import _core
from .errors import _trajectory_error

__all__ = [
    "Trajectory",
    "PaperTrajectory",
    "SepticTrajectory",
    "PolynomialTrajectory",
    "SampledTrajectory",
    "OutputJet",
    "KINDS",
]

#: The trajectory kinds (from the core).
KINDS: tuple[str, ...] = _core.TRAJECTORY_KINDS

ArrayOrFloat = Union[float, np.ndarray]


class OutputJet(NamedTuple):
    """``y_d`` and its first three derivatives (floats for a scalar time, else arrays)."""

    y: ArrayOrFloat
    """``y_d`` (rad)."""
    dy: ArrayOrFloat
    """``y_d'`` (rad/s)."""
    ddy: ArrayOrFloat
    """``y_d''`` (rad/s^2)."""
    dddy: ArrayOrFloat
    """``y_d'''`` (rad/s^3)."""


def _field(name: str, value: Any) -> float:
    if isinstance(value, (str, bytes, bool)) or value is None:
        raise TypeError(f"trajectory {name} must be a real number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise TypeError(f"trajectory {name} must be a real number, got {value!r}") from None


def _count(name: str, value: Any) -> int:
    """A non-negative integer field (``smoothness``, ``degree``), named when it is not one."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an int, got {value!r}")
    if value < 0:
        raise _trajectory_error(name, int(value), f"trajectory {name} = {value} must be >= 0")
    return int(value)


def _times(t: Any) -> np.ndarray:
    """Times as a float array: real numbers only (a string such as ``"1.5"`` is not a time)."""
    if isinstance(t, (str, bytes)):
        raise TypeError(f"t must be a real number or an array of them, got {t!r}")
    arr = np.asarray(t)
    if arr.dtype.kind not in "iuf":
        raise TypeError(f"t must be a real number or an array of them, got an array of {arr.dtype}")
    return arr.astype(float, copy=False)


def _samples(name: str, values: Any) -> np.ndarray:
    """Sample times or values: one dimension (a 2-D array was flattened and then reported as
    "times must increase")."""
    if isinstance(values, (str, bytes)):
        raise TypeError(f"{name} must be an array of real numbers, got {values!r}")
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1:
        raise _trajectory_error(
            name, arr.shape, f"trajectory {name} must be a 1-D array of samples, got an array of shape {arr.shape}"
        )
    return arr


class Trajectory:
    """A rest-to-rest desired output (immutable, validated on construction).

    Prefer the two named constructors :class:`PaperTrajectory` and :class:`SepticTrajectory`.

    Parameters
    ----------
    kind : {"paper", "septic"}
        Shape of the transition.
    t0, tf : float
        Start and end of the transition (s); ``tf > t0``.
    start : float
        Output before ``t0`` (rad).
    height : float
        Change of the output over the transition (rad).

    Raises
    ------
    TrajectoryError
        For a non-finite value, ``tf <= t0`` or an unknown kind.

    Examples
    --------
    >>> import stinv
    >>> tr = stinv.Trajectory("septic", t0=0.0, tf=1.0, height=0.5)
    >>> tr
    SepticTrajectory(t0=0.0, tf=1.0, start=0.0, height=0.5)
    >>> tr(0.5)
    0.25
    """

    __slots__ = ("_kind", "_t0", "_tf", "_start", "_height", "_extra", "_smoothness", "_handle")
    _kind: str
    _t0: float
    _tf: float
    _start: float
    _height: float
    _extra: tuple[tuple[str, Any], ...]
    _smoothness: int
    _handle: Any

    def __init__(
        self,
        kind: str = "paper",
        t0: float = 1.0,
        tf: float = 2.0,
        start: float = 0.0,
        height: float = 2.0,
    ) -> None:
        if not isinstance(kind, str):
            raise TypeError(f"trajectory kind must be a str, got {kind!r}")
        spec = {"kind": kind, "t0": _field("t0", t0), "tf": _field("tf", tf), "start": _field("start", start)}
        spec["height"] = _field("height", height)
        self._set(spec, kind)

    def _set(self, spec: dict[str, Any], kind: str) -> None:
        """Validate and compile ``spec`` in the core once (a spline is fitted once), and keep
        the compiled handle and its resolved fields (sample arrays as read-only arrays)."""
        handle, resolved = _core.compile_trajectory(spec)
        resolved = dict(resolved)
        a, b = resolved.pop("rest")
        t0, tf = resolved.pop("transition")
        smoothness = resolved.pop("continuity")
        for v in resolved.values():
            if isinstance(v, np.ndarray):
                v.flags.writeable = False
        extra = tuple(
            (k, tuple(v) if isinstance(v, list) else v)
            for k, v in sorted(resolved.items())
            if k not in ("kind", "t0", "tf", "start", "height")
        )
        for slot, value in zip(
            Trajectory.__slots__, (kind, float(t0), float(tf), float(a), float(b - a), extra, smoothness, handle)
        ):
            object.__setattr__(self, slot, value)

    @classmethod
    def from_samples(
        cls, t: Any, y: Any, degree: int = 5, smoothing: float | None = None
    ) -> SampledTrajectory:
        """The reference through samples ``(t_i, y_i)``: the spline of odd ``degree`` (C^(degree-1)
        between the samples), at rest at the first and last value.

        Parameters
        ----------
        t, y : array_like
            Sample times (strictly increasing) and values; at least 2.
        degree : int, optional
            Odd, 3 to 15 (default 5: C^4 inside, enough for relative degree 2 without breakpoints).
        smoothing : float, optional
            Weight ``lambda >= 0`` of the Whittaker-Henderson smoother applied to the samples
            first (third differences, normalised to the mean spacing; the samples extended by
            their rest values at both ends; default: none, the spline interpolates). On a
            uniform grid a component of period ``P`` samples is attenuated by
            ``1 / (1 + lambda (2 sin(pi / P))^6)``: ``lambda = 1e4`` halves a period of about
            29 samples. The inverse differentiates the reference ``r`` times: noisy samples
            need smoothing (see ``examples/noisy_samples.py``).

        Raises
        ------
        TrajectoryError
            For unsorted or non-finite samples, an even or out-of-range degree, a negative
            smoothing weight.

        Examples
        --------
        >>> import numpy as np, stinv
        >>> t = np.linspace(1.0, 2.0, 21)
        >>> tr = stinv.Trajectory.from_samples(t, 0.5 * (1 - np.cos(np.pi * (t - 1))))
        >>> tr.kind, tr.t0, tr.tf, tr.start, round(tr.y_end, 12)
        ('samples', 1.0, 2.0, 0.0, 1.0)
        >>> round(float(tr(1.5)), 6)
        0.5
        """
        return SampledTrajectory(t, y, degree, smoothing)

    def _spec(self) -> dict[str, Any]:
        """The trajectory as the core reads it (the TOML ``[trajectory]`` table)."""
        if self._kind in ("samples", "sequence"):
            spec: dict[str, Any] = {"kind": self._kind}
        else:
            spec = {"kind": self._kind, "t0": self._t0, "tf": self._tf, "start": self._start, "height": self._height}
        for k, v in self._extra:
            spec[k] = list(v) if isinstance(v, tuple) else v.tolist() if isinstance(v, np.ndarray) else v
        return spec

    def _arg(self) -> Any:
        """The trajectory as the core's functions take it: the compiled handle (nothing is
        converted or fitted again)."""
        return self._handle

    # -- fields -------------------------------------------------------------------------------

    @property
    def kind(self) -> str:
        """``"paper"``, ``"septic"``, ``"polynomial"``, ``"samples"`` or ``"sequence"``."""
        return self._kind

    @property
    def smoothness(self) -> int:
        """``k`` of C^k: how many derivatives are continuous everywhere."""
        return self._smoothness

    @property
    def t0(self) -> float:
        """Start of the transition (s)."""
        return self._t0

    @property
    def tf(self) -> float:
        """End of the transition (s)."""
        return self._tf

    @property
    def start(self) -> float:
        """Output before the transition (rad)."""
        return self._start

    @property
    def height(self) -> float:
        """Change of the output over the transition (rad)."""
        return self._height

    @property
    def y_end(self) -> float:
        """Output after the transition (rad)."""
        return self._start + self._height

    @property
    def duration(self) -> float:
        """``tf - t0`` (s)."""
        return self._tf - self._t0

    def _fields(self) -> tuple[Any, ...]:
        # The septic is the polynomial of smoothness 3: equal, whichever way it was written.
        if self._kind in ("septic", "polynomial") and self._smoothness == 3:
            return ("septic", self._t0, self._tf, self._start, self._height)
        extra = tuple((k, (v.dtype.str, v.tobytes()) if isinstance(v, np.ndarray) else v) for k, v in self._extra)
        return (self._kind, self._t0, self._tf, self._start, self._height, extra)

    # -- evaluation ---------------------------------------------------------------------------

    def evaluate(self, t: ArrayOrFloat) -> OutputJet:
        """``y_d`` and its first three derivatives at ``t``.

        Parameters
        ----------
        t : float or array_like
            Time(s) (s). Any shape; infinite times give the rest values.

        Returns
        -------
        OutputJet
            ``(y, dy, ddy, dddy)``: floats for a scalar ``t``, else arrays of ``t``'s shape.

        Raises
        ------
        TrajectoryError
            If a time is NaN.

        Examples
        --------
        >>> import numpy as np, stinv
        >>> tr = stinv.PaperTrajectory()
        >>> y, dy, ddy, dddy = tr.evaluate(1.5)
        >>> round(y, 12), round(dy, 12)
        (1.0, 4.0)
        >>> tr.evaluate(np.array([0.0, 1.25, 3.0])).y.round(6)
        array([0.     , 0.18169, 2.     ])
        """
        arr = _times(t)
        flat = np.ascontiguousarray(arr.reshape(-1))
        jet = self._handle.jet(flat)
        if arr.ndim == 0:
            return OutputJet(*(float(v) for v in jet[0]))
        return OutputJet(*(jet[:, k].reshape(arr.shape) for k in range(4)))

    def __call__(self, t: ArrayOrFloat) -> ArrayOrFloat:
        """``y_d(t)`` only (see :meth:`evaluate`)."""
        return self.evaluate(t).y

    # -- comparison, display, pickling --------------------------------------------------------

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Trajectory):
            return NotImplemented
        return self._fields() == other._fields()

    def __hash__(self) -> int:
        return hash(self._fields())

    def __repr__(self) -> str:
        if self._kind == "sequence":
            extra = dict(self._extra)
            return f"SequenceTrajectory(samples={len(extra['values'])}, dt={extra['dt']!r})"
        if self._kind == "samples":
            extra = dict(self._extra)
            return f"SampledTrajectory(samples={len(extra['times'])}, t=[{self._t0!r}, {self._tf!r}], degree={extra['degree']})"
        if self._kind == "polynomial":
            k = dict(self._extra).get("smoothness", 3)
            return (
                f"PolynomialTrajectory(t0={self._t0!r}, tf={self._tf!r}, start={self._start!r}, "
                f"height={self._height!r}, smoothness={k!r})"
            )
        if self._kind == "paper":
            extra = f", start={self._start!r}" if self._start != 0.0 else ""
            return f"PaperTrajectory(t0={self._t0!r}, tf={self._tf!r}, height={self._height!r}{extra})"
        return f"SepticTrajectory(t0={self._t0!r}, tf={self._tf!r}, start={self._start!r}, height={self._height!r})"

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("trajectories are immutable; build a new one")

    def __reduce__(self):
        return (_trajectory_from_spec, (self._spec(),))

    def __copy__(self) -> Trajectory:
        return self

    def __deepcopy__(self, memo: dict) -> Trajectory:
        return self


class _Unset:
    """The default of a keyword-only ``start`` / ``height`` (to tell it from a value given)."""

    def __repr__(self) -> str:
        return "<default>"


_UNSET: Any = _Unset()


def _start_height(cls: str, legacy: tuple[Any, ...], order: tuple[str, str], start: Any, height: Any) -> tuple[Any, Any]:
    """``start`` and ``height`` of :class:`PaperTrajectory` / :class:`SepticTrajectory`: by
    keyword, or (deprecated) by position in the class's former order ``order``."""
    if len(legacy) > 2:
        raise TypeError(f"{cls}() takes at most 4 positional arguments ({2 + len(legacy)} given)")
    if legacy:
        given = dict(zip(order, legacy))
        for name in given:
            if (start if name == "start" else height) is not _UNSET:
                raise TypeError(f"{cls}() got multiple values for argument {name!r}")
        shown = ", ".join(("t0", "tf") + order[: len(legacy)])
        warnings.warn(
            f"{cls}({shown}) by position is deprecated: pass start= and height= by keyword, "
            f"{cls}(t0, tf, start=..., height=...) (PaperTrajectory took (t0, tf, height, start) "
            f"and SepticTrajectory (t0, tf, start, height); both now take them by keyword alike)",
            DeprecationWarning,
            stacklevel=3,
        )
        start = given.get("start", start)
        height = given.get("height", height)
    return (0.0 if start is _UNSET else start, 2.0 if height is _UNSET else height)


class PaperTrajectory(Trajectory):
    """The paper's desired output (section 4): ``start + height (s - sin(2 pi s) / (2 pi))``.

    Parameters
    ----------
    t0, tf : float
        Start and end of the transition (s). Defaults 1 and 2, the paper's.
    start : float, keyword-only
        Output before ``t0`` (rad). Default 0.
    height : float, keyword-only
        Change of output (rad). Default 2, the paper's.

    ``start`` and ``height`` are keyword-only, as in :class:`SepticTrajectory`: the two took
    them in different positional orders. The former positional form
    ``PaperTrajectory(t0, tf, height, start)`` still works, with a :class:`DeprecationWarning`,
    and keeps its meaning.

    Examples
    --------
    >>> import stinv
    >>> tr = stinv.PaperTrajectory()
    >>> tr
    PaperTrajectory(t0=1.0, tf=2.0, height=2.0)
    >>> tr(0.5), tr(1.5), tr(2.5)
    (0.0, 1.0, 2.0)
    """

    __slots__ = ()

    def __init__(self, t0: float = 1.0, tf: float = 2.0, *legacy: float, start: float = _UNSET, height: float = _UNSET) -> None:
        start, height = _start_height("PaperTrajectory", legacy, ("height", "start"), start, height)
        super().__init__("paper", t0, tf, start, height)


class SepticTrajectory(Trajectory):
    """The septic rest-to-rest polynomial ``start + height (35 s^4 - 84 s^5 + 70 s^6 - 20 s^7)``.

    Its first three derivatives vanish at both ends (C^3).

    Parameters
    ----------
    t0, tf : float
        Start and end of the transition (s). Defaults 1 and 2.
    start : float, keyword-only
        Output before ``t0`` (rad). Default 0.
    height : float, keyword-only
        Change of output (rad). Default 2.

    ``start`` and ``height`` are keyword-only, as in :class:`PaperTrajectory`. The former
    positional form ``SepticTrajectory(t0, tf, start, height)`` still works, with a
    :class:`DeprecationWarning`, and keeps its meaning.

    Examples
    --------
    >>> import stinv
    >>> tr = stinv.SepticTrajectory(t0=0.0, tf=2.0, start=1.0, height=-1.0)
    >>> tr(-1.0), tr(1.0), tr(5.0)
    (1.0, 0.5, 0.0)
    """

    __slots__ = ()

    def __init__(self, t0: float = 1.0, tf: float = 2.0, *legacy: float, start: float = _UNSET, height: float = _UNSET) -> None:
        start, height = _start_height("SepticTrajectory", legacy, ("start", "height"), start, height)
        super().__init__("septic", t0, tf, start, height)


class PolynomialTrajectory(Trajectory):
    """The rest-to-rest polynomial of degree ``2k + 1`` from ``start`` to ``start + height``
    over ``[t0, tf]``, its first ``k = smoothness`` derivatives zero at both ends (C^k).

    A plant of relative degree ``r`` needs ``smoothness >= r`` (``y_d^(r)`` continuous) for an
    inverse without jumps in ``u_d``.

    Examples
    --------
    >>> import stinv
    >>> tr = stinv.PolynomialTrajectory(0.0, 1.0, 0.0, 1.0, smoothness=5)
    >>> tr.smoothness, tr(0.5), tr.evaluate(0.0).dddy
    (5, 0.5, 0.0)
    """

    __slots__ = ()

    def __init__(
        self, t0: float = 1.0, tf: float = 2.0, start: float = 0.0, height: float = 2.0, smoothness: int = 3
    ) -> None:
        k = _count("smoothness", smoothness)
        spec = {"kind": "polynomial", "t0": _field("t0", t0), "tf": _field("tf", tf)}
        spec.update(start=_field("start", start), height=_field("height", height), smoothness=k)
        self._set(spec, "polynomial")


class SampledTrajectory(Trajectory):
    """The reference through samples (see :meth:`Trajectory.from_samples`): ``t0``/``tf`` are
    the first and last sample times, ``start``/``y_end`` the (smoothed) first and last values.
    """

    __slots__ = ()

    def __init__(self, t: Any, y: Any, degree: int = 5, smoothing: float | None = None) -> None:
        tt = _samples("times", t)
        yy = _samples("values", y)
        spec: dict[str, Any] = {
            "kind": "samples",
            "times": tt,
            "values": yy,
            "degree": _count("degree", degree),
        }
        if smoothing is not None:
            spec["smoothing"] = _field("smoothing", smoothing)
        self._set(spec, "samples")

    @property
    def times(self) -> np.ndarray:
        """The sample times."""
        return np.asarray(dict(self._extra)["times"])

    @property
    def values(self) -> np.ndarray:
        """The sample values the spline passes through (smoothed if asked)."""
        return np.asarray(dict(self._extra)["values"])


class SequenceTrajectory(Trajectory):
    """Raw output samples ``y[k]`` at ``t = k dt``, ``k = 0 .. n-1``, for a discrete plant of
    the same ``dt``: no spline, held at ``y[0]`` before and ``y[-1]`` after (between samples,
    the nearest sample). ``stable_inverse(discrete_system, y)`` with a 1-D array builds one.
    A continuous plant refuses it (use :meth:`Trajectory.from_samples` for a spline).

    Examples
    --------
    >>> import numpy as np, stinv
    >>> tr = stinv.SequenceTrajectory([0.0, 0.0, 0.5, 1.0, 1.0], dt=0.1)
    >>> tr.kind, tr.start, tr.y_end, tr(0.2)
    ('sequence', 0.0, 1.0, 0.5)
    """

    __slots__ = ()

    def __init__(self, values: Any, dt: float) -> None:
        self._set({"kind": "sequence", "values": _samples("values", values), "dt": _field("dt", dt)}, "sequence")

    @property
    def values(self) -> np.ndarray:
        """The samples."""
        return np.asarray(dict(self._extra)["values"])

    @property
    def dt(self) -> float:
        """The sample time."""
        return float(dict(self._extra)["dt"])


def _trajectory_from_spec(spec: dict[str, Any]) -> Trajectory:
    kind = spec["kind"]
    if kind == "sequence":
        return SequenceTrajectory(spec["values"], spec["dt"])
    if kind == "samples":
        return SampledTrajectory(spec["times"], spec["values"], spec.get("degree", 5))
    if kind == "polynomial" and spec.get("smoothness", 3) != 3:
        return PolynomialTrajectory(spec["t0"], spec["tf"], spec["start"], spec["height"], spec["smoothness"])
    if kind in ("polynomial", "septic"):
        return SepticTrajectory(spec["t0"], spec["tf"], start=spec["start"], height=spec["height"])
    if kind == "paper":
        return PaperTrajectory(spec["t0"], spec["tf"], start=spec["start"], height=spec["height"])
    return Trajectory(kind, spec["t0"], spec["tf"], spec["start"], spec["height"])


# Pickles of earlier versions name this constructor.
def _trajectory_from_fields(kind: str, t0: float, tf: float, start: float, height: float) -> Trajectory:
    return _trajectory_from_spec({"kind": kind, "t0": t0, "tf": tf, "start": start, "height": height})


def _resolve(trajectory: Trajectory | None) -> Trajectory:
    if trajectory is None:
        return PaperTrajectory()
    if isinstance(trajectory, Trajectory):
        return trajectory
    raise TypeError(f"trajectory must be a stinv.Trajectory or None, got {type(trajectory).__name__}")
