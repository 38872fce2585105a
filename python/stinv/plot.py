"""Figures of stinv results (matplotlib, an optional dependency: ``pip install stinv[plot]``).

The functions build a :class:`matplotlib.figure.Figure` without touching pyplot's global state
(pass ``fig=plt.figure()`` to draw into a pyplot figure); save with ``fig.savefig(path)``.
matplotlib is imported only when a function is called.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .inversion import StableInverse, _state
from .learn import LearnResult
from .linear import DiscreteInverse
from .simulate import Simulation
from .sweep import METRICS, SweepResult
from .zero_dynamics import ZeroDynamics

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["stable_inverse", "tracking", "zero_dynamics", "sweep", "STATE_LABELS"]

#: Label and unit of every state name accepted by :func:`stable_inverse`.
STATE_LABELS: dict[str, tuple[str, str]] = {
    "x_p": (r"$x_p$", "m"),
    "y_p": (r"$y_p$", "m"),
    "theta_l": (r"$\theta_l$", "rad"),
    "theta_r": (r"$\theta_r$", "rad"),
    "theta_p": (r"$\theta_p$", "rad"),
    "theta_lr": (r"$\theta_l - \theta_r$", "rad"),
    "theta_rp": (r"$\theta_r - \theta_p$", "rad"),
    "dx_p": (r"$\dot x_p$", "m/s"),
    "dy_p": (r"$\dot y_p$", "m/s"),
    "dtheta_l": (r"$\dot\theta_l$", "rad/s"),
    "dtheta_r": (r"$\dot\theta_r$", "rad/s"),
    "dtheta_p": (r"$\dot\theta_p$", "rad/s"),
    "dtheta_lr": (r"$\dot\theta_l - \dot\theta_r$", "rad/s"),
    "dtheta_rp": (r"$\dot\theta_r - \dot\theta_p$", "rad/s"),
}


def _figure_class() -> Any:
    try:
        from matplotlib.figure import Figure, FigureBase  # noqa: F401
    except ImportError as e:  # pragma: no cover - exercised with matplotlib hidden
        raise ImportError(
            "stinv.plot needs matplotlib, which is not installed: pip install stinv[plot] (or pip install matplotlib)"
        ) from e
    return Figure


def _new_figure(fig: Figure | None, figsize: tuple[float, float]) -> Figure:
    Figure = _figure_class()
    if fig is None:
        fig = Figure(figsize=figsize, layout="constrained")
    else:
        from matplotlib.figure import FigureBase

        if not isinstance(fig, FigureBase):
            raise TypeError(f"fig must be a matplotlib Figure or SubFigure, or None, got {type(fig).__name__}")
    return fig


def _check(name: str, value: Any, types: tuple[type, ...], what: str) -> None:
    if not isinstance(value, types):
        raise TypeError(f"{name} must be {what}, got {type(value).__name__}")


def _check_title(title: Any) -> None:
    if title is not None and not isinstance(title, str):
        raise TypeError(f"title must be a str or None, got {type(title).__name__}")


def _linear_inverse(result: StableInverse | DiscreteInverse, fig: Figure | None, title: str | None) -> Figure:
    """``y_d``, ``u_d`` (the pre-actuation before the move) and the desired states of any
    plant's inverse but the robot's (a linear or a mechanical plant)."""
    fig = _new_figure(fig, (8.0, 7.0))
    fig.clear()
    axes = fig.subplots(3, 1, sharex=True)
    discrete = isinstance(result, DiscreteInverse)
    draw = (lambda ax, t, v, **kw: ax.step(t, v, where="post", **kw)) if discrete else (lambda ax, t, v, **kw: ax.plot(t, v, **kw))
    draw(axes[0], result.t, result.y_d, label="$y_d$")
    axes[0].set_ylabel("output")
    draw(axes[1], result.t, result.u_d, color="C1", label="$u_d$")
    axes[1].set_ylabel("input")
    for i, name in enumerate(result.state_names):
        draw(axes[2], result.t, result.x[:, i], label=name)
    axes[2].set_ylabel("desired state")
    tr = result.trajectory
    for ax in axes:
        for edge in (tr.t0, tr.tf):
            ax.axvline(edge, color="0.6", linestyle=":", linewidth=1.0)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small", ncol=2)
    axes[-1].set_xlabel("time [s]")
    kind = "a linear plant" if isinstance(result, DiscreteInverse) or result.kind == "linear" else "a mechanical plant"
    fig.suptitle(title if title is not None else f"Stable inverse of {kind}: {tr!r}")
    return fig


def stable_inverse(
    result: StableInverse,
    states: Sequence[str] = ("x_p", "y_p", "theta_p", "theta_lr"),
    *,
    fig: Figure | None = None,
    title: str | None = None,
) -> Figure:
    """Plot a stable inverse like the paper's Figure 2: ``y_d``, ``u_d`` and selected desired
    states against time, one panel per unit.

    Parameters
    ----------
    result : StableInverse
        From :func:`stinv.stable_inverse`.
    states : sequence of str, optional
        State names (keys of :data:`STATE_LABELS`); states with the same unit share a panel.
        Default: the platform's ``x_p``, ``y_p`` (m) and ``theta_p``, ``theta_l - theta_r``
        (rad).
    fig : matplotlib.figure.Figure, optional
        Figure to draw into (cleared first); a new one by default.
    title : str, optional
        Figure title; by default names the method and the trajectory.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ImportError
        Without matplotlib (``pip install stinv[plot]``).
    TypeError
        For arguments of the wrong type (naming the argument).
    KeyError
        For an unknown state name.

    Any other plant's inverse (a :class:`stinv.StableInverse` of a linear or mechanical plant,
    or a :class:`stinv.DiscreteInverse`) is drawn as ``y_d``, ``u_d`` and its desired states
    (``states`` does not apply).

    Examples
    --------
    >>> import stinv, stinv.plot
    >>> r = stinv.stable_inverse(dt=0.01)
    >>> fig = stinv.plot.stable_inverse(r)
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['output [rad]', 'input [N m]', 'displacement [m]', 'angle [rad]']
    """
    _check_title(title)
    if isinstance(result, DiscreteInverse) or (isinstance(result, StableInverse) and result.kind != "robot"):
        return _linear_inverse(result, fig, title)
    _check("result", result, (StableInverse,), "a stinv.StableInverse or DiscreteInverse")
    if isinstance(states, (str, bytes)) or not isinstance(states, Sequence):
        raise TypeError(f"states must be a sequence of state names, got {type(states).__name__}")
    for name in states:
        if not isinstance(name, str):
            raise TypeError(f"states must hold str names, got {type(name).__name__}")
        if name not in STATE_LABELS:
            raise KeyError(f"unknown state {name!r} (expected one of {', '.join(STATE_LABELS)})")
    groups: dict[str, list[str]] = {}
    for name in states:
        groups.setdefault(STATE_LABELS[name][1], []).append(name)
    fig = _new_figure(fig, (8.0, 2.0 * (2 + len(groups))))
    fig.clear()
    axes = fig.subplots(2 + len(groups), 1, sharex=True, squeeze=False)[:, 0]
    t = result.t
    tr = result.trajectory

    ax = axes[0]
    ax.plot(t, result.y_d, label=r"$y_d = \theta_l - \theta_p$")
    ax.set_ylabel("output [rad]")
    ax = axes[1]
    ax.plot(t, result.u_d, color="C1", label=r"$u_d$")
    ax.set_ylabel("input [N m]")

    unit_names = {"m": "displacement", "rad": "angle", "m/s": "velocity", "rad/s": "angular velocity"}
    for ax, (unit, names) in zip(axes[2:], groups.items()):
        for name in names:
            ax.plot(t, _state(result.x, name), label=STATE_LABELS[name][0])
        ax.set_ylabel(f"{unit_names.get(unit, 'value')} [{unit}]")

    for ax in axes:
        for edge in (tr.t0, tr.tf):
            ax.axvline(edge, color="0.6", linestyle=":", linewidth=1.0)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("time [s]")
    if title is None:
        title = f"Stable inversion ({result.method}): {tr!r}"
    fig.suptitle(title)
    return fig


def zero_dynamics(zd: ZeroDynamics, *, fig: Figure | None = None) -> Figure:
    """Plot the eigenvalues of the linearised zero dynamics in the complex plane (Table 2).

    Examples
    --------
    >>> import stinv, stinv.plot
    >>> fig = stinv.plot.zero_dynamics(stinv.zero_dynamics())
    >>> fig.axes[0].get_xlabel(), fig.axes[0].get_ylabel()
    ('Re [1/s]', 'Im [rad/s]')
    """
    _check("zd", zd, (ZeroDynamics,), "a stinv.ZeroDynamics")
    fig = _new_figure(fig, (5.0, 4.0))
    fig.clear()
    ax = fig.subplots()
    s, u = np.asarray(zd.stable), np.asarray(zd.unstable)
    ax.scatter(s.real, s.imag, marker="x", color="C0", label=f"stable ({len(s)})")
    ax.scatter(u.real, u.imag, marker="x", color="C3", label=f"unstable ({len(u)})")
    ax.axvline(0.0, color="0.4", linewidth=0.8)
    ax.axhline(0.0, color="0.4", linewidth=0.8)
    ax.set_xlabel("Re [1/s]")
    ax.set_ylabel("Im [rad/s]")
    ax.set_title(f"zero dynamics at y = {zd.at:g} ({zd.variant})")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return fig


#: The output's label and the output's and input's units of the built-in plants (by the
#: simulation's ``system``); a user's plant has neither units nor a known output formula.
_PLANT_LABELS = {
    "robot": (r"$y = \theta_l - \theta_p$", "rad", "N m"),
    "cart-pole": ("$y = x$ (cart)", "m", "N"),
}


def tracking(
    sim: Simulation,
    inverse: StableInverse | None = None,
    *,
    fig: Figure | None = None,
    title: str | None = None,
) -> Figure:
    """Plot a closed-loop run like the paper's Figures 2 and 3: output and desired output,
    tracking error, and input (with the nominal input ``u_d`` of ``inverse``) against time.

    Examples
    --------
    >>> import stinv, stinv.plot
    >>> sim = stinv.simulate(controller="io-linearization", dt=0.01)
    >>> fig = stinv.plot.tracking(sim)
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['output [rad]', 'error [rad]', 'input [N m]']
    """
    _check("sim", sim, (Simulation,), "a stinv.Simulation")
    if inverse is not None:
        _check("inverse", inverse, (StableInverse,), "a stinv.StableInverse or None")
    _check_title(title)
    fig = _new_figure(fig, (8.0, 7.0))
    fig.clear()
    axes = fig.subplots(3, 1, sharex=True)
    # Names and units from the plant: only the built-in plants have known ones.
    output, y_unit, u_unit = _PLANT_LABELS.get(getattr(sim, "system", "robot"), ("$y$", "", ""))
    ax = axes[0]
    ax.plot(sim.t, sim.y, label=output)
    ax.plot(sim.t, sim.y_d, "--", label=r"$y_d$")
    ax.set_ylabel(f"output [{y_unit}]" if y_unit else "output")
    ax = axes[1]
    ax.plot(sim.t, sim.error, color="C3", label=f"$y - y_d$ (max {sim.max_abs_error:.2e}{' ' + y_unit if y_unit else ''})")
    ax.axhline(0.0, color="0.5", linewidth=0.8)
    ax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
    ax.set_ylabel(f"error [{y_unit}]" if y_unit else "error")
    ax = axes[2]
    ax.plot(sim.t, sim.u, label="$u$ (applied)")
    if inverse is not None:
        mask = (inverse.t >= sim.t[0]) & (inverse.t <= sim.t[-1])
        ax.plot(inverse.t[mask], inverse.u_d[mask], "--", label="$u_d$ (nominal)")
    ax.set_ylabel(f"input [{u_unit}]" if u_unit else "input")
    axes[-1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    fig.suptitle(title if title is not None else f"Closed loop: {sim.controller}")
    return fig


def sweep(
    result: SweepResult,
    parameter: str | None = None,
    *,
    metric: str = "max_abs_error",
    fig: Figure | None = None,
    title: str | None = None,
) -> Figure:
    """Plot a :func:`stinv.sweep`: ``metric`` against one ``parameter`` (a grid's default: its
    first), or, for a Monte Carlo run without ``parameter``, the histogram of ``metric``.

    Examples
    --------
    >>> import stinv, stinv.plot
    >>> r = stinv.sweep({"kind": "cart-pole"}, stinv.SepticTrajectory(1.0, 2.5, start=0.0, height=0.5),
    ...                 plant={"m_p": [0.09, 0.1, 0.11]})
    >>> stinv.plot.sweep(r).axes[0].get_xlabel()
    'm_p'
    """
    _check("result", result, (SweepResult,), "a stinv.SweepResult")
    if metric not in METRICS:
        raise ValueError(f"metric {metric!r} is not one of {', '.join(METRICS)}")
    if parameter is not None and parameter not in result.names:
        raise ValueError(f"parameter {parameter!r} is not one of the sweep's ({', '.join(result.names)})")
    _check_title(title)
    fig = _new_figure(fig, (7.0, 4.5))
    fig.clear()
    ax = fig.subplots(1, 1)
    values = np.asarray(result[metric], dtype=float)
    if parameter is None and result.monte_carlo:
        ran = values[np.isfinite(values)]  # a failed variant's metrics are NaN
        ax.hist(ran, bins=max(5, min(50, int(np.sqrt(max(len(ran), 1))))), color="C0")
        ax.set_xlabel(metric)
        ax.set_ylabel("count (variants)")
        failed = len(values) - len(ran)
        default = f"{metric} over {len(result)} Monte Carlo variants" + (f" ({failed} failed)" if failed else "")
    else:
        name = parameter if parameter is not None else result.names[0]
        x = result[name]
        failed = result.status == "failed"
        ran = ~failed
        order = np.argsort(x[ran], kind="stable")
        style = "o" if result.monte_carlo or len(result.names) > 1 else "o-"
        ax.plot(x[ran][order], values[ran][order], style, markersize=3)
        if np.any(result.diverged):
            ax.plot(x[result.diverged], values[result.diverged], "x", color="C3", label="diverged")
        n_failed = int(np.count_nonzero(failed))
        if n_failed:
            # A failed variant has no metric: a red cross on the parameter axis (the bottom
            # of the axes, whatever the scale) at its value.
            ax.plot(x[failed], np.zeros(n_failed), "x", color="red", markersize=8, mew=2,
                    transform=ax.get_xaxis_transform(), clip_on=False, label=f"failed ({n_failed})")
        if np.any(result.diverged) or n_failed:
            ax.legend(loc="best", fontsize="small")
        ax.set_xlabel(name)
        ax.set_ylabel(metric)
        default = f"{metric} against {name}" + (f" ({n_failed} failed)" if n_failed else "")
    ax.grid(True, alpha=0.3)
    fig.suptitle(title if title is not None else default)
    return fig


def learning(result: LearnResult, *, fig: Figure | None = None, title: str | None = None) -> Figure:
    """Plot a :func:`stinv.learn`: the max and RMS errors against the trial (log scale), and
    the best trial's tracking error over time.

    Examples
    --------
    >>> import stinv, stinv.plot
    >>> r = stinv.learn({"kind": "cart-pole"}, stinv.SepticTrajectory(1.0, 2.5, start=0.0, height=0.5),
    ...                 plant={"m_p": 0.12}, trials=2)
    >>> stinv.plot.learning(r).axes[0].get_yscale()
    'log'
    """
    _check("result", result, (LearnResult,), "a stinv.LearnResult")
    _check_title(title)
    fig = _new_figure(fig, (7.0, 6.0))
    fig.clear()
    ax, ax_e = fig.subplots(2, 1)
    # A zero error cannot be drawn on a log scale: the smallest positive float instead.
    floor = np.finfo(float).tiny
    ax.semilogy(result.trial, np.maximum(result.max_abs_error, floor), "o-", label="max |e|")
    ax.semilogy(result.trial, np.maximum(result.rms_error, floor), "s--", label="rms e")
    if np.any(result.diverged):
        ax.semilogy(result.trial[result.diverged], result.max_abs_error[result.diverged], "x", color="C3", label="diverged")
    ax.set_xlabel("trial")
    ax.set_ylabel("tracking error")
    ax.set_xticks(result.trial)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    ax_e.plot(result.t, result.y_d - result.y, color="C0")
    ax_e.set_xlabel("t (s)")
    ax_e.set_ylabel(f"y_d - y (trial {result.best})")
    ax_e.grid(True, alpha=0.3)
    fig.suptitle(title if title is not None else f"learning: max |e| cut {result.reduction:.3g}x in {result.best} trials")
    return fig
