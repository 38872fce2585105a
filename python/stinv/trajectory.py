"""Desired output trajectories ``y_d(t)`` with analytic derivatives.

Both kinds are rest-to-rest: constant ``start`` before ``t0``, constant ``start + height`` after
``tf``. With ``s = (t - t0) / (tf - t0)``:

* ``"paper"`` (section 4): ``y_d = start + height (s - sin(2 pi s) / (2 pi))``; with ``t0 = 1``,
  ``tf = 2``, ``height = 2`` this is ``2 (t - t0) - sin(2 pi (t - t0)) / pi``. It is C^2.
* ``"septic"``: ``y_d = start + height (35 s^4 - 84 s^5 + 70 s^6 - 20 s^7)``, C^3.
"""

from __future__ import annotations

from typing import Any, NamedTuple, Union

import numpy as np

from . import _core

__all__ = ["Trajectory", "PaperTrajectory", "SepticTrajectory", "OutputJet", "KINDS"]

#: The trajectory kinds.
KINDS: tuple[str, ...] = ("paper", "septic")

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
    if isinstance(value, (str, bytes, bool)):
        raise TypeError(f"trajectory {name} must be a real number, got {value!r}")
    return float(value)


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

    __slots__ = ("_kind", "_t0", "_tf", "_start", "_height")
    _kind: str
    _t0: float
    _tf: float
    _start: float
    _height: float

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
        fields = (kind, _field("t0", t0), _field("tf", tf), _field("start", start), _field("height", height))
        _core.check_trajectory(*fields)
        for slot, value in zip(Trajectory.__slots__, fields):
            object.__setattr__(self, slot, value)

    # -- fields -------------------------------------------------------------------------------

    @property
    def kind(self) -> str:
        """``"paper"`` or ``"septic"``."""
        return self._kind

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

    def _fields(self) -> tuple[str, float, float, float, float]:
        return (self._kind, self._t0, self._tf, self._start, self._height)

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
        arr = np.asarray(t, dtype=float)
        flat = np.ascontiguousarray(arr.reshape(-1))
        jet = _core.trajectory_jet(*self._fields(), flat)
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
        if self._kind == "paper":
            extra = f", start={self._start!r}" if self._start != 0.0 else ""
            return f"PaperTrajectory(t0={self._t0!r}, tf={self._tf!r}, height={self._height!r}{extra})"
        return f"SepticTrajectory(t0={self._t0!r}, tf={self._tf!r}, start={self._start!r}, height={self._height!r})"

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("trajectories are immutable; build a new one")

    def __reduce__(self):
        return (_trajectory_from_fields, self._fields())

    def __copy__(self) -> Trajectory:
        return self

    def __deepcopy__(self, memo: dict) -> Trajectory:
        return self


class PaperTrajectory(Trajectory):
    """The paper's desired output (section 4): ``start + height (s - sin(2 pi s) / (2 pi))``.

    Parameters
    ----------
    t0, tf : float
        Start and end of the transition (s). Defaults 1 and 2, the paper's.
    height : float
        Change of output (rad). Default 2, the paper's.
    start : float
        Output before ``t0`` (rad). Default 0.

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

    def __init__(self, t0: float = 1.0, tf: float = 2.0, height: float = 2.0, start: float = 0.0) -> None:
        super().__init__("paper", t0, tf, start, height)


class SepticTrajectory(Trajectory):
    """The septic rest-to-rest polynomial ``start + height (35 s^4 - 84 s^5 + 70 s^6 - 20 s^7)``.

    Its first three derivatives vanish at both ends (C^3).

    Parameters
    ----------
    t0, tf : float
        Start and end of the transition (s). Defaults 1 and 2.
    start : float
        Output before ``t0`` (rad). Default 0.
    height : float
        Change of output (rad). Default 2.

    Examples
    --------
    >>> import stinv
    >>> tr = stinv.SepticTrajectory(t0=0.0, tf=2.0, start=1.0, height=-1.0)
    >>> tr(-1.0), tr(1.0), tr(5.0)
    (1.0, 0.5, 0.0)
    """

    __slots__ = ()

    def __init__(self, t0: float = 1.0, tf: float = 2.0, start: float = 0.0, height: float = 2.0) -> None:
        super().__init__("septic", t0, tf, start, height)


def _trajectory_from_fields(kind: str, t0: float, tf: float, start: float, height: float) -> Trajectory:
    if kind == "paper":
        return PaperTrajectory(t0, tf, height, start)
    if kind == "septic":
        return SepticTrajectory(t0, tf, start, height)
    return Trajectory(kind, t0, tf, start, height)


def _resolve(trajectory: Trajectory | None) -> Trajectory:
    if trajectory is None:
        return PaperTrajectory()
    if isinstance(trajectory, Trajectory):
        return trajectory
    raise TypeError(f"trajectory must be a stinv.Trajectory or None, got {type(trajectory).__name__}")
