"""Online inversion with a finite preview: a streaming inverse of a discrete linear plant (SISO,
or square MIMO with one delay per output).

The exact stable inverse needs the whole future of the reference; a controller in a loop knows
it only ``N`` samples ahead. :class:`PreviewInverse` holds the last ``N + 1`` samples and
returns, for each new sample ``y[k]``, the input ``u[k - N]``; its error against the exact
stable inverse decays like ``|z_u|^-N`` (``|z_u|`` the smallest modulus of the unstable zeros,
Zou & Devasia 1999). The numerics are the Rust core's (``stinv::preview``): after construction
a push never allocates and costs a fixed number of operations.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

from . import _core
from .errors import ParameterError, TrajectoryError
from .linear import LinearSystem, as_linear_system
from .mimo import MimoLinearSystem


def _discrete(system: Any) -> LinearSystem | MimoLinearSystem:
    lin = as_linear_system(system)
    if lin is None:
        err = ParameterError(
            f"system: a discrete linear plant (stinv.LinearSystem with dt, or a python-control model) is needed, got {type(system).__name__}"
        )
        err.name, err.value = "system", system
        raise err
    return lin


def _preview_error(preview: Any, why: str) -> ParameterError:
    err = ParameterError(f"preview = {preview!r} {why}")
    err.name, err.value = "preview", preview
    return err


class PreviewInverse:
    """The stable inverse of a discrete linear plant with a preview of ``preview`` samples.

    Parameters
    ----------
    system : LinearSystem, MimoLinearSystem or python-control model
        A discrete plant (``dt`` given); python-control ``StateSpace`` / ``TransferFunction``
        models (``c2d`` results included, MIMO ``StateSpace`` too) are accepted. With ``m > 1``
        inputs and outputs, :meth:`push` takes and returns ``m`` values and :meth:`run` takes
        and returns arrays of shape ``(K, m)``; ``preview`` must then be at least the largest
        per-output delay (see :attr:`delays`).
    preview : int
        The preview ``N`` in samples, at least the plant's delay.
    hyperbolicity_tol : float, optional
        A zero within this distance of the unit circle counts as on it (default 1e-8, as
        :func:`stinv.stable_inverse` on a discrete plant; ``[solver] hyperbolicity_tol`` for
        ``stinv stream``).

    Raises
    ------
    ParameterError
        For a continuous plant or an object that is no linear plant (``name == "system"``), a
        ``preview`` that is no integer, is below the plant's delay or above 1e6
        (``name == "preview"``, ``value`` the preview given).
    HyperbolicityError
        For a plant with a zero on (or within ``hyperbolicity_tol`` of) the unit circle: no
        stable inverse.

    Examples
    --------
    >>> import stinv
    >>> plant = stinv.LinearSystem.from_tf([1, -2], [1, -1.3, 0.4], dt=0.01)
    >>> inv = stinv.PreviewInverse(plant, preview=20)
    >>> [inv.push(0.0) for _ in range(20)] == [None] * 20
    True
    >>> inv.push(0.0)
    0.0
    """

    def __init__(self, system: Any, preview: int, *, hyperbolicity_tol: float | None = None) -> None:
        if isinstance(preview, bool) or not isinstance(preview, (int, np.integer)) or preview < 0:
            raise _preview_error(preview, "must be a non-negative integer (samples)")
        if preview > sys.maxsize:  # beyond what the core takes; it checks its own limit
            raise _preview_error(preview, "is too long (at most 1e6 samples)")
        self.system = _discrete(system)
        tol = None if hyperbolicity_tol is None else float(hyperbolicity_tol)
        self._mimo = isinstance(self.system, MimoLinearSystem)
        core = _core.MimoPreviewInverse if self._mimo else _core.PreviewInverse
        self._handle = core(self.system._handle, int(preview), tol)

    @property
    def preview(self) -> int:
        """The preview ``N``, in samples."""
        return self._handle.preview

    @property
    def latency(self) -> int:
        """The latency of :meth:`push`, in samples: ``push(y[k])`` returns ``u[k - N]``."""
        return self._handle.latency

    @property
    def pushed(self) -> int:
        """Samples pushed since the last :meth:`reset` (a rejected sample is not counted)."""
        return self._handle.pushed

    @property
    def delays(self) -> tuple[int, ...]:
        """The plant's delay per output (one entry for a SISO plant)."""
        if self._mimo:
            return tuple(self._handle.delays)
        return (int(self.system.relative_degree),)

    @property
    def kernel(self) -> np.ndarray:
        """The weights on ``(y[k], .., y[k + N])`` (feedthrough and the unstable part): shape
        ``(N + 1,)``, or ``(N + 1, m, m)`` for a MIMO plant (``kernel[i]`` the block ``H_i`` on
        ``y[k + i]``)."""
        k = np.asarray(self._handle.kernel)
        if self._mimo:
            m = k.shape[0]
            return k.reshape(m, -1, m).transpose(1, 0, 2)
        return k

    def push(self, y: Any) -> Any:
        """Feed the next reference sample (a number, or ``m`` values for a MIMO plant); the
        input ``preview`` samples earlier (a float, or an array of ``m``), or ``None`` while the
        buffer fills. A non-finite value or a sample of the wrong length raises
        :class:`TrajectoryError` naming its index (and output), and leaves the stream as it
        was."""
        if self._mimo:
            return self._handle.push(np.ascontiguousarray(np.atleast_1d(np.asarray(y, dtype=float)).reshape(-1)))
        return self._handle.push(float(y))

    def run(self, y: Any) -> np.ndarray:
        """The inputs for a whole reference, one per sample (the reference held at its first
        value before and its last value after): 1-D for a SISO plant, ``(K, m)`` in and out
        for a MIMO one. Resets the stream before and after."""
        arr = np.asarray(y, dtype=float)
        if self._mimo:
            m = self.system.noutputs
            if arr.ndim != 2 or arr.shape[1] != m:
                err = TrajectoryError(f"the reference of a plant with {m} outputs must have shape (K, {m}), got shape {arr.shape}")
                err.name, err.value = "y", arr.shape
                raise err
            return np.asarray(self._handle.run(np.ascontiguousarray(arr)))
        if arr.ndim > 1 and max(arr.shape) == arr.size:
            arr = arr.reshape(-1)  # one row or one column
        if arr.ndim != 1:
            err = TrajectoryError(f"the reference must be one sample per entry (1-D), got shape {arr.shape}")
            err.name = "y"
            raise err
        return np.asarray(self._handle.run(np.ascontiguousarray(arr)))

    def reset(self) -> None:
        """Forget the stream: the next sample pushed is ``y[0]``, the plant at rest there."""
        self._handle.reset()

    @staticmethod
    def preview_for_tolerance(system: Any, tol: float) -> int:
        """The preview (samples) at which the truncation factor ``|z_u|^-(N - d)`` is below
        ``tol`` (``d`` the delay, the largest per-output delay of a MIMO plant; ``d`` itself
        for a plant without unstable zeros)."""
        lin = _discrete(system)
        core = _core.MimoPreviewInverse if isinstance(lin, MimoLinearSystem) else _core.PreviewInverse
        return core.preview_for_tolerance(lin._handle, float(tol))

    def __repr__(self) -> str:
        return f"<PreviewInverse preview={self.preview}>"


class PreviewedInverse:
    """The stable inverse of a continuous linear plant computed with a finite preview ``T``
    (what ``stinv.stable_inverse(system, trajectory, preview=T)`` returns): ``u_d(t)`` uses
    ``y_d`` on ``(-inf, t + T]`` only, held at ``y_d(t + T)`` beyond (Zou & Devasia 1999). Its
    error against the exact stable inverse decays like ``e^(-sigma T)``, ``sigma`` the smallest
    real part of the unstable zeros.

    Attributes
    ----------
    preview : float
        ``T`` (s).
    t, y_d : numpy.ndarray
        The exact inverse's sample times and the reference there.
    u_d : numpy.ndarray
        The input with the preview.
    u_exact : numpy.ndarray
        The exact stable inverse's input at the same times.
    max_error : float
        ``max |u_d - u_exact|``: what the preview costs.
    exact : stinv.StableInverse
        The exact stable inverse.
    block : float or None
        A nonlinear plant's receding-horizon block (s): the inputs of ``[t_k, t_k + block)``
        come from one exact inversion of ``y_d`` known up to ``t_k + T`` (the sample times are
        then the blocks' grid); ``None`` for a linear plant (exact at every sample).
    inversions : int or None
        The exact inversions the receding horizon ran (``None`` for a linear plant).

    Examples
    --------
    >>> import stinv
    >>> g = stinv.LinearSystem.from_tf([-1.0, 1.0], [1.0, 6.0, 11.0, 6.0])
    >>> traj = stinv.SepticTrajectory(t0=1.0, tf=2.0, height=1.0)
    >>> p4, p8 = (stinv.stable_inverse(g, traj, preview=T) for T in (4.0, 8.0))
    >>> round(p8.max_error / p4.max_error / 0.0183156, 2)  # e^-4
    1.0
    """

    def __init__(self, preview: float, exact: Any, samples: dict[str, Any]) -> None:
        self.preview = preview
        self.exact = exact
        self.t: np.ndarray = samples["t"]
        self.y_d: np.ndarray = samples["y_d"] if "y_d" in samples else exact.y_d
        self.block: float | None = samples.get("block")
        self.inversions: int | None = samples.get("inversions")
        self.u_d: np.ndarray = samples["u_d"]
        self.u_exact: np.ndarray = samples["u_exact"]
        self.max_error: float = float(samples["max_error"])

    def __repr__(self) -> str:
        return f"<PreviewedInverse preview={self.preview:g} s samples={len(self.t)} max_error={self.max_error:.3g}>"


def previewed_inverse(system: LinearSystem, exact: Any, trajectory: Any, preview: Any) -> PreviewedInverse:
    """The :class:`PreviewedInverse` of a continuous plant beside its exact inverse ``exact``
    (called by :func:`stinv.stable_inverse` with ``preview=``)."""
    if isinstance(preview, (bool, str, bytes)) or not isinstance(preview, (int, float, np.floating, np.integer)):
        raise _preview_error(preview, "must be a number of seconds")
    samples = _core.continuous_preview(system._handle, trajectory._arg(), float(preview), np.ascontiguousarray(exact.t))
    return PreviewedInverse(float(preview), exact, samples)


def receding_preview(
    system: Any,
    exact: Any,
    trajectory: Any,
    preview: Any,
    block: Any,
    dt: float,
    method: str,
    options: dict[str, Any],
    past: Any = None,
) -> PreviewedInverse:
    """The :class:`PreviewedInverse` of a nonlinear plant by the core's receding horizon
    (called by :func:`stinv.stable_inverse` with ``preview=``): blocks of ``block`` seconds
    (default ``min(preview, 0.05)``), sampled every ``dt``, the stable part ``past``
    (``"carried"`` from block to block, the default, or ``"recomputed"`` from the past)."""
    if past is None:
        past = "carried"
    if past not in ("carried", "recomputed"):
        err = ParameterError(f"past = {past!r} must be 'carried' or 'recomputed'")
        err.name, err.value = "past", past
        raise err
    if isinstance(preview, (bool, str, bytes)) or not isinstance(preview, (int, float, np.floating, np.integer)):
        raise _preview_error(preview, "must be a number of seconds")
    T = float(preview)
    if block is None:
        block = min(T, 0.05) if T > 0 else 0.05
    if isinstance(block, (bool, str, bytes)) or not isinstance(block, (int, float, np.floating, np.integer)):
        err = ParameterError(f"block = {block!r} must be a number of seconds")
        err.name, err.value = "block", block
        raise err
    block = float(block)
    per_block = max(1, round(block / dt)) if np.isfinite(block) and block > 0 else 1
    samples = _core.receding_horizon(system._system, trajectory._arg(), T, block, per_block, method, options, past)
    samples["block"] = block
    return PreviewedInverse(T, exact, samples)
