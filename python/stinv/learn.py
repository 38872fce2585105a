"""Learning on the true plant: inversion-based iterative learning control (ILC).

Trial by trial on the simulated (true) plant ``plant``, with the system's feedback or open
loop, ``u_{k+1} = u_k + L e_k`` with ``e_k = y_d - y_k`` on the run's grid and ``L`` the stable
inverse of the model's linearisation at rest or along the desired trajectory
(``linearisation=``; trial 0 is the model's stable inverse). The
numerics are the core's (``stinv::learn``); this module converts and delegates.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from . import _core
from .errors import _option_error
from .parameters import Parameters
from .sweep import _config
from .system import as_system
from .trajectory import Trajectory
from .trajectory import _resolve as _resolve_trajectory

__all__ = ["LearnResult", "learn"]


class LearnResult:
    """The result of :func:`learn`.

    Attributes
    ----------
    trial : numpy.ndarray
        The trials run, ``0, 1, ..`` (0: the nominal inverse).
    max_abs_error, rms_error, u_max : numpy.ndarray
        Per trial: ``max |y_d - y|``, its RMS, and ``max |u|`` (feedforward plus feedback).
    diverged : numpy.ndarray
        Per trial, whether the closed loop diverged.
    best : int
        The trial of the smallest max error, whose input :attr:`u` is.
    stop : str
        Why the learning stopped: ``"stalled"`` (the error fell by less than ``tol``, or rose),
        ``"trial-cap"`` or ``"diverged"``.
    t, u, y, y_d : numpy.ndarray
        The run's grid, the best trial's feedforward input (without the feedback), its output
        and the desired output.
    """

    def __init__(self, raw: Mapping[str, Any]) -> None:
        self.trial: np.ndarray = np.asarray(raw["trial"])
        self.max_abs_error: np.ndarray = np.asarray(raw["max_abs_error"], dtype=float)
        self.rms_error: np.ndarray = np.asarray(raw["rms_error"], dtype=float)
        self.u_max: np.ndarray = np.asarray(raw["u_max"], dtype=float)
        self.diverged: np.ndarray = np.asarray(raw["diverged"], dtype=bool)
        self.best: int = int(raw["best"])
        self.stop: str = str(raw["stop"])
        self.t: np.ndarray = np.asarray(raw["t"], dtype=float)
        self.u: np.ndarray = np.asarray(raw["u"], dtype=float)
        self.y: np.ndarray = np.asarray(raw["y"], dtype=float)
        self.y_d: np.ndarray = np.asarray(raw["yd"], dtype=float)

    def __len__(self) -> int:
        return len(self.trial)

    @property
    def reduction(self) -> float:
        """The first trial's max error divided by the best's."""
        return float(self.max_abs_error[0] / self.max_abs_error[self.best])

    def __repr__(self) -> str:
        return (
            f"LearnResult({len(self)} trials, max |e| {self.max_abs_error[0]:.3e} -> "
            f"{self.max_abs_error[self.best]:.3e} at trial {self.best}, stop={self.stop!r})"
        )


def _whole(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise _option_error(name, value, f"{name} = {value!r} must be a whole number")
    return int(value)


def learn(
    system: Any = None,
    trajectory: Trajectory | None = None,
    plant: Parameters | Mapping[str, Any] | None = None,
    *,
    trials: int = 10,
    tol: float = 0.01,
    feedback: bool = True,
    linearisation: str = "rest",
    controller: str | None = None,
    **options: Any,
) -> LearnResult:
    """Learn the feedforward of ``system`` along ``trajectory`` on the true plant ``plant``.

    Parameters
    ----------
    system : optional
        The model, as :func:`stinv.as_system` takes it (the paper's robot by default).
    trajectory : Trajectory, optional
        The desired output (the paper's by default).
    plant : Parameters or mapping, optional
        The true plant's parameter overrides (as the ``[plant]`` table's ``parameters``); by
        default the model itself.
    trials : int, optional
        The number of learning updates, 1 to 1000 (at most ``trials + 1`` runs).
    tol : float, optional
        Stop when a trial's max error falls by less than this fraction of the previous one's.
    feedback : bool, optional
        Keep the system's feedback (``[controller]`` gains or the LQR design at rest), or
        learn open loop (stable plants only).
    linearisation : {"rest", "trajectory"}, optional
        The learning filter: the stable inverse of the model's linearisation at rest
        (``"rest"``, one linear inversion per update) or along the desired trajectory
        (``"trajectory"``: the derivative of the model's exact inverse, by a central
        difference of two inversions per update).
    controller : str, optional
        Must be ``"stable-inversion"`` (the default).
    **options
        ``method``, ``solver_options``, ``gains``, ``t_start``, ``t_end``, ``rtol``, ``atol``,
        ``dt``, ``integrator``: as :func:`stinv.simulate`.

    Returns
    -------
    LearnResult

    Raises
    ------
    OptionError
        For a bad option (``trials = 0``, ``tol >= 1``), named with its value.
    ConfigError
        For a parameter the plant does not have, or a value it refuses (named, as the
        ``[plant]`` table's).

    Examples
    --------
    >>> import stinv
    >>> r = stinv.learn({"kind": "cart-pole"}, stinv.SepticTrajectory(1.0, 2.5, start=0.0, height=0.5),
    ...                 plant={"m_p": 0.12}, trials=3)
    >>> bool(r.max_abs_error[1] < r.max_abs_error[0] / 10)
    True
    """
    sys = as_system(system, "system")
    traj = _resolve_trajectory(trajectory)
    trials = _whole("trials", trials)
    if isinstance(tol, (str, bytes, bool)) or not isinstance(tol, (int, float, np.floating, np.integer)):
        raise TypeError(f"tol must be a real number, got {tol!r}")
    if not isinstance(feedback, (bool, np.bool_)):
        raise TypeError(f"feedback must be True or False, got {feedback!r}")
    cfg = _config(sys, traj, controller, options)
    if plant is not None:
        if isinstance(plant, Parameters):
            overrides = plant.to_dict()
        elif isinstance(plant, Mapping):
            overrides = dict(plant)
        else:
            raise TypeError(f"plant must be stinv.Parameters or a mapping of overrides, got {type(plant).__name__}")
        for name, value in overrides.items():
            if isinstance(value, (str, bytes, bool)) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise TypeError(f"plant[{name!r}] must be a real number, got {value!r}")
        cfg["plant"] = {"parameters": {str(k): float(v) for k, v in overrides.items()}}
    if trials < 0:
        raise _option_error("trials", trials, f"invalid learning option trials = {trials}: must be between 1 and 1000")
    if not isinstance(linearisation, str):
        raise TypeError(f"linearisation must be 'rest' or 'trajectory', got {linearisation!r}")
    return LearnResult(_core.learn_run(cfg, trials, float(tol), bool(feedback), linearisation))
