"""Compare stinv's stable inversion with the same computations written with SciPy.

The case is the paper's (Zhao and Chen, section 4): Table 1 robot, printed model (4) (with the
link term ``- m r theta_l' (x_p' cos theta_l + y_p' sin theta_l)``), output ``y = theta_l -
theta_p`` moving from 0 to 2 rad by ``y_d = 2 (t - t0) - sin(2 pi (t - t0)) / pi`` on
``[t0, tf] = [1, 2]``, window ``[0, 3]``. Seven solvers run in the same process, in four pairs
(``solve_bvp`` is paired with both of stinv's exact solvers):

``stinv paper`` / ``stinv exact``
    ``stinv.stable_inverse(method=...)`` (Rust core; sweeps by Dormand-Prince 5(4) for the paper's
    method and 8(5,3) for the exact one, the defaults; ``stinv paper dop853`` is the paper's
    method with DOP853 sweeps, paired with ``SciPy DOP853 paper iteration``, the SciPy loop below
    with ``solve_ivp(method="DOP853")``) at its default
    tolerances ``rtol``, ``atol``, ``tol`` (read from ``stinv.default_options``, printed with the
    results) with its tolerance continuation. Timed with ``replay=False`` (the SciPy solvers do
    no replay of their own) but with the default sampling of the result (3001 points); the
    untimed check run has the replay, which gives stinv's internal ``replay_max_error``.
``SciPy RK45 paper iteration`` (pairs with ``stinv paper``)
    Steps 1-6 of section 4 as stinv's ``method="paper"`` does them, written here from the paper:
    the reference dynamics (16) are (4) plus ``theta_l'' - theta_p'' = y_d''`` solved for
    ``(eta'', u)`` (:func:`reference_dynamics`); ``A_eta`` is their Jacobian at the origin by
    complex-step differentiation; ``numpy.linalg.eig`` gives real bases of the stable and
    unstable subspaces, ``w = T1 z1 + T2 z2``. Each Picard iteration integrates ``z2`` backward
    from ``tf`` to 0 with ``z2(tf) = 0`` (previous ``z1``, zero before ``t0``), then ``z1``
    forward from ``t0`` to 3 with ``z1(t0) = 0`` (this ``z2``, zero after ``tf``), each with
    ``solve_ivp(method="RK45", dense_output=True)`` restarted at the breakpoints ``t0``, ``tf``,
    until ``max |z1 - z1_old|`` on a 1 ms grid is below ``tol``. The tolerances are stinv's
    paper defaults, and so is the tolerance continuation, implemented the same way: iteration
    ``k`` runs at ``rtol_k = clip(1e-3 change_{k-1} / max|z1|, rtol, 1e-6)`` (``atol`` scaled
    alike) and only a change measured at ``rtol`` ends the iteration. Both sides run one
    algorithm at one accuracy.
``stinv spectral`` (pairs with ``SciPy solve_bvp exact`` too)
    ``stinv.stable_inverse(method="spectral")``: the same exact problem by stinv's piecewise
    Chebyshev collocation (no sweeps; its ``integrator`` is ``"none"``), at the same defaults.
``SciPy solve_bvp exact`` (pairs with ``stinv exact`` and ``stinv spectral``)
    The exact problem by collocation: the same reference dynamics on ``[0, 3]`` (8 states) with
    the boundary conditions of stinv's exact method: the stable part of ``w`` (6 rows of
    ``inv(T)`` at the origin) zero at ``t = 0``, the unstable part of ``w`` with respect to the
    linearisation at the final output ``y = 2`` (2 rows) zero at ``t = 3``. Zero initial guess
    on a 10 ms mesh with ``t0``, ``tf`` as nodes (solve_bvp never removes nodes, so the
    breakpoints stay nodes), residual tolerance ``--bvp-tol`` (default 1e-8: the loosest of
    1e-6 .. 1e-9 whose replay error is as small as stinv exact's, see benches/README.md).

Every result is judged the same way by this script (the *replay error*): the plant (4), 10 states
(:func:`plant_rhs`), is integrated open loop with ``solve_ivp(method="DOP853", rtol=1e-11,
atol=1e-12)`` from the result's desired state at ``t = 0`` with ``u_d(t)`` from the result's
dense solution (stinv: ``result.evaluate(t)``; SciPy: the ``solve_ivp`` / ``solve_bvp``
interpolants of ``w`` through (22)), restarted at ``t0`` and ``tf``, and ``max |y - y_d|`` on a
1 ms grid is reported. Each SciPy result is compared with its stinv partner: ``max |du_d|`` and
``max |dw|`` on the 1 ms grid of the window, and ``u_d`` at a few times.

Right-hand-side evaluations: calls of the numpy right-hand side (for ``solve_bvp`` the number of
points evaluated, those of its finite-difference Jacobian included); for stinv its ``rhs_evals``
(the sweeps). Wall times (``time.perf_counter``) are medians over ``--repeats`` runs, the four
solvers taken round-robin so that load changes on a shared machine hit all of them alike, with
one BLAS thread (``OPENBLAS_NUM_THREADS=1`` unless set in the environment; see the comment at
the imports).

``--quick`` is a smoke test: 1 repeat, ``rtol = 1e-8``, ``atol = 1e-10``, ``tol = 1e-8`` on
both sides, ``solve_bvp`` at ``tol = 1e-6``.

Run from the repository root::

    .venv/bin/python benches/compare_scipy.py [--repeats N] [--quick] [--json FILE] [--bvp-tol TOL]
"""

from __future__ import annotations

import os

# One BLAS thread, set before numpy loads OpenBLAS: every solver here is single-threaded, SciPy
# gains nothing from a second BLAS thread on this problem, and OpenBLAS workers that keep
# spinning after solve_bvp's large array operations take the second core from the next solver
# (measured: stinv ran 2x slower right after solve_bvp). An explicit setting in the environment wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import itertools  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable, Sequence  # noqa: E402
from dataclasses import dataclass, field  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
import scipy  # noqa: E402
from scipy.integrate import solve_bvp, solve_ivp  # noqa: E402

import stinv  # noqa: E402

# -- the paper's case -------------------------------------------------------------------------

# Table 1.
M, m, r = 5.0, 0.5, 0.3
I_L, I_R, I_P = 0.6, 0.05, 5.0
K1, K2, K3 = 2600.0, 2960.0, 8.0
B1, B2, B3, B4 = 14.0, 15.0, 0.04, 0.007
MR = m * r

# Section 4: the desired output and the window.
T0, TF, HEIGHT = 1.0, 2.0, 2.0
WINDOW = (0.0, 3.0)
BREAKS = (T0, TF)
EDGES = (WINDOW[0], *BREAKS, WINDOW[1])
CHECK_DT = 1e-3

# The replay, the same for every result.
REPLAY_RTOL, REPLAY_ATOL = 1e-11, 1e-12


def output_jet(t: Any) -> tuple[Any, Any, Any]:
    """``(y_d, y_d', y_d'')`` at ``t`` (a float or an array)."""
    dur = TF - T0
    if isinstance(t, float):  # the hot path of the sweeps
        s = min(max((t - T0) / dur, 0.0), 1.0)
        sn, cs = math.sin(2.0 * math.pi * s), math.cos(2.0 * math.pi * s)
    else:
        s = np.clip((np.asarray(t) - T0) / dur, 0.0, 1.0)
        sn, cs = np.sin(2.0 * np.pi * s), np.cos(2.0 * np.pi * s)
    return (
        HEIGHT * (s - sn / (2.0 * math.pi)),
        HEIGHT * (1.0 - cs) / dur,
        HEIGHT * 2.0 * math.pi * sn / dur**2,
    )


def grid(a: float, b: float) -> np.ndarray:
    """The 1 ms grid on ``[a, b]``."""
    return np.linspace(a, b, round((b - a) / CHECK_DT) + 1)


# -- the model, from equation (4) ---------------------------------------------------------------
#
# The functions work on floats, on complex numbers (complex-step Jacobian) and on arrays whose
# trailing axis runs over points (solve_bvp).


def _bias(xp, yp, tl, tr, tp, dxp, dyp, dtl, dtr, dtp, s, c):
    """Everything in (4) but the inertia terms and ``u``, row by row (``s, c`` of ``theta_l``)."""
    link_rel = B3 * (dtl - dtr) + K3 * (tl - tr)
    rotor_plat = B4 * (dtr - dtp)
    return (
        -MR * dtl**2 * c + B1 * dxp + K1 * xp,
        -MR * dtl**2 * s + B1 * dyp + K1 * yp,
        link_rel - MR * dtl * (dxp * c + dyp * s),
        -link_rel + rotor_plat,
        B2 * dtp + K2 * tp - rotor_plat,
    )


def _platform_link(s, c, r0, r1, r2):
    """Solve the first three rows of (4), ``B (x_p'', y_p'', theta_l'') = (r0, r1, r2)`` with
    ``B = [[M, 0, -mr s], [0, M, mr c], [-mr s, mr c, I_l]]``, by elimination."""
    ddtl = (r2 + MR * (s * r0 - c * r1) / M) / (I_L - MR**2 / M)
    return (r0 + MR * s * ddtl) / M, (r1 - MR * c * ddtl) / M, ddtl


def reference_dynamics(w, y, dy, ddy):
    """Reference dynamics (16) and nominal input (22): ``(w', u)``.

    ``w = (eta, eta')``, ``eta = (x_p, y_p, theta_l - theta_r, theta_p)``. With ``theta_l =
    theta_p + y_d`` (and its rates), (4) together with ``theta_l'' - theta_p'' = y_d''`` is
    linear in ``(eta'', u)``: the platform and link rows give ``(x_p'', y_p'', theta_l'')``,
    the platform rotation row ``u``, the rotor row ``theta_r''``.
    """
    xp, yp, tlr, tp, dxp, dyp, dtlr, dtp = w
    tl, dtl = tp + y, dtp + dy
    tr, dtr = tl - tlr, dtl - dtlr
    s, c = np.sin(tl), np.cos(tl)
    b = _bias(xp, yp, tl, tr, tp, dxp, dyp, dtl, dtr, dtp, s, c)
    ddxp, ddyp, ddtl = _platform_link(s, c, -b[0], -b[1], -b[2])
    ddtp = ddtl - ddy
    u = -(I_P * ddtp + b[4])
    ddtr = (u - b[3]) / I_R
    return np.array([dxp, dyp, dtlr, dtp, ddxp, ddyp, ddtl - ddtr, ddtp]), u


def plant_rhs(x, u):
    """The plant (4)/(7): ``x = (psi, psi')``, ``psi = (x_p, y_p, theta_l, theta_r, theta_p)``."""
    xp, yp, tl, tr, tp, dxp, dyp, dtl, dtr, dtp = x
    s, c = math.sin(tl), math.cos(tl)
    b = _bias(xp, yp, tl, tr, tp, dxp, dyp, dtl, dtr, dtp, s, c)
    ddxp, ddyp, ddtl = _platform_link(s, c, -b[0], -b[1], -b[2])
    return np.array([dxp, dyp, dtl, dtr, dtp, ddxp, ddyp, ddtl, (u - b[3]) / I_R, (-u - b[4]) / I_P])


def full_state(w, y, dy):
    """Equation (21): ``(psi, psi')`` from ``w`` and ``(y_d, y_d')``."""
    xp, yp, tlr, tp, dxp, dyp, dtlr, dtp = w
    tl, dtl = tp + y, dtp + dy
    return np.array([xp, yp, tl, tl - tlr, tp, dxp, dyp, dtl, dtl - dtlr, dtp])


def linearisation(c: float) -> np.ndarray:
    """Jacobian of the reference dynamics at ``w = 0`` (the equilibrium for every constant
    output) for ``y = c``, by complex-step differentiation (exact to rounding)."""
    h = 1e-30
    a = np.empty((8, 8))
    for j in range(8):
        wj = np.zeros(8, dtype=complex)
        wj[j] = 1j * h
        a[:, j] = reference_dynamics(wj, c, 0.0, 0.0)[0].imag / h
    return a


@dataclass
class Split:
    """``w = T (z1, z2)``: real bases of the stable, then the unstable subspace (a complex pair as
    ``(Re v, Im v)``, each column of unit length), ``T^{-1}`` and the eigenvalues."""

    t: np.ndarray
    t_inv: np.ndarray
    n_stable: int
    eigenvalues: np.ndarray


def split(a: np.ndarray) -> Split:
    """Split ``a`` into its stable and unstable parts with ``numpy.linalg.eig``."""
    lam, v = np.linalg.eig(a)
    stable: list[np.ndarray] = []
    unstable: list[np.ndarray] = []
    for k in np.argsort(lam.real, kind="stable"):
        if lam[k].imag < 0.0:
            continue
        cols = [v[:, k].real, v[:, k].imag] if lam[k].imag > 0.0 else [v[:, k].real]
        (stable if lam[k].real < 0.0 else unstable).extend(col / np.linalg.norm(col) for col in cols)
    t = np.column_stack(stable + unstable)
    return Split(t, np.linalg.inv(t), len(stable), np.sort_complex(lam))


# -- (b) the paper's iteration with solve_ivp ---------------------------------------------------


class SolverError(RuntimeError):
    """A SciPy solver did not deliver a solution."""


class Counter:
    """Counts right-hand-side evaluations (points)."""

    def __init__(self) -> None:
        self.n = 0


class Piecewise:
    """A function of time from consecutive dense ``solve_ivp`` solutions, zero outside them."""

    def __init__(self, dim: int, pieces: Sequence[Any] = ()) -> None:
        self.dim = dim
        self.pieces = list(pieces)
        self._zero = np.zeros(dim)

    def __call__(self, t: float) -> np.ndarray:
        for sol in self.pieces:
            if sol.t_min <= t <= sol.t_max:
                return sol(t)
        return self._zero

    def on(self, ts: np.ndarray) -> np.ndarray:
        """Values at the times ``ts``, shape ``(dim, len(ts))``."""
        out = np.zeros((self.dim, len(ts)))
        for sol in self.pieces:
            inside = (ts >= sol.t_min) & (ts <= sol.t_max)
            out[:, inside] = sol(ts[inside])
        return out


def sweep(
    fun, t_from: float, y0: np.ndarray, t_to: float, rtol: float, atol: float, method: str = "RK45"
) -> Piecewise:
    """``solve_ivp(method)`` from ``t_from`` to ``t_to``, restarted at the breakpoints between."""
    sign = 1.0 if t_to > t_from else -1.0
    stops = sorted((b for b in BREAKS if (b - t_from) * sign > 0 and (t_to - b) * sign > 0), key=lambda b: b * sign)
    pieces = []
    t, y = t_from, y0
    for stop in [*stops, t_to]:
        res = solve_ivp(fun, (t, stop), y, method=method, rtol=rtol, atol=atol, dense_output=True)
        if not res.success:
            raise SolverError(f"{method} sweep {t} -> {stop}: {res.message}")
        pieces.append(res.sol)
        t, y = stop, res.y[:, -1]
    return Piecewise(len(y0), pieces)


@dataclass
class ScipyInverse:
    """A SciPy stable inverse: ``w(t)`` (float or array ``t``) and diagnostics."""

    w: Callable[[Any], np.ndarray]
    rhs_evals: int
    iterations: int
    info: str
    extra: dict[str, Any] = field(default_factory=dict)

    def u_d(self, t: Any) -> Any:
        """The nominal input (22) at ``t``."""
        return reference_dynamics(self.w(t), *output_jet(t))[1]

    def x_start(self) -> np.ndarray:
        """The desired state (21) at the window start."""
        y, dy, _ = output_jet(WINDOW[0])
        return full_state(self.w(WINDOW[0]), y, dy)


def paper_iteration(
    rtol: float,
    atol: float,
    tol: float,
    continuation: bool = True,
    max_iterations: int = 60,
    method: str = "RK45",
) -> ScipyInverse:
    """Steps 1-6 of section 4 with ``solve_ivp(method)`` sweeps (``"RK45"``, the paper's, or
    ``"DOP853"``) and (optionally) stinv's tolerance continuation."""
    sp = split(linearisation(0.0))
    ns = sp.n_stable
    t1, t2 = sp.t[:, :ns], sp.t[:, ns:]
    l_s, l_u = sp.t_inv[:ns], sp.t_inv[ns:]
    count = Counter()

    def backward_rhs(z1: Piecewise):
        def f(t, z2):
            count.n += 1
            return l_u @ reference_dynamics(t1 @ z1(t) + t2 @ z2, *output_jet(t))[0]

        return f

    def forward_rhs(z2: Piecewise):
        def f(t, z1):
            count.n += 1
            return l_s @ reference_dynamics(t1 @ z1 + t2 @ z2(t), *output_jet(t))[0]

        return f

    check = grid(T0, WINDOW[1])
    old = np.zeros((ns, len(check)))
    z1 = Piecewise(ns)  # step 1
    change, scale, changes = math.inf, 1.0, []
    for iteration in range(1, max_iterations + 1):
        rtol_k = min(max(1e-3 * change / scale, rtol), max(rtol, 1e-6)) if continuation else rtol
        atol_k = atol * rtol_k / rtol
        z2 = sweep(backward_rhs(z1), TF, np.zeros(8 - ns), WINDOW[0], rtol_k, atol_k, method)  # step 2
        z1 = sweep(forward_rhs(z2), T0, np.zeros(ns), WINDOW[1], rtol_k, atol_k, method)  # step 3
        new = z1.on(check)  # step 4
        change, scale = float(np.abs(new - old).max()), max(float(np.abs(new).max()), 1e-300)
        changes.append(change)
        old = new
        if not change < 1e3:
            raise SolverError(f"paper iteration diverged at iteration {iteration} (change {change:.1e})")
        if rtol_k <= rtol and change <= tol:
            break
    else:
        raise SolverError(f"no convergence in {max_iterations} iterations (change {change:.1e})")

    def w(t):  # step 5; step 6 is ScipyInverse.u_d / x_start
        if isinstance(t, float):
            return t1 @ z1(t) + t2 @ z2(t)
        ts = np.asarray(t, dtype=float)
        return t1 @ z1.on(ts) + t2 @ z2.on(ts)

    return ScipyInverse(w, count.n, iteration, f"converged, last change {change:.1e}", {"changes": changes})


# -- (c) the exact problem with solve_bvp ---------------------------------------------------------


def bvp_exact(tol: float, max_nodes: int, mesh_dt: float = 0.01) -> ScipyInverse:
    """The exact stable inverse by ``solve_bvp`` from a zero initial guess."""
    sp0, sp1 = split(linearisation(0.0)), split(linearisation(HEIGHT))
    ns = sp0.n_stable
    l_s0, l_u1 = sp0.t_inv[:ns], sp1.t_inv[ns:]
    count = Counter()

    def fun(t, w):
        count.n += t.size
        return reference_dynamics(w, *output_jet(t))[0]

    def bc(wa, wb):
        return np.concatenate([l_s0 @ wa, l_u1 @ wb])

    mesh = np.unique(
        np.concatenate([np.linspace(a, b, round((b - a) / mesh_dt) + 1) for a, b in itertools.pairwise(EDGES)])
    )
    res = solve_bvp(fun, bc, mesh, np.zeros((8, mesh.size)), tol=tol, max_nodes=max_nodes)
    if res.status != 0:
        raise SolverError(f"solve_bvp status {res.status}: {res.message} ({res.x.size} nodes)")
    info = f"{res.x.size} nodes, max rms residual {res.rms_residuals.max():.1e}"
    return ScipyInverse(res.sol, count.n, res.niter, info, {"nodes": int(res.x.size)})


# -- the replay, the same for every result ----------------------------------------------------------


def replay_error(u_d: Callable[[float], float], x_start: np.ndarray) -> float:
    """``max |y - y_d|`` on the 1 ms grid when the plant runs open loop from ``x_start`` at the
    window start with ``u_d(t)``: DOP853, restarted at ``t0`` and ``tf``."""
    x, err = x_start, 0.0
    for a, b in itertools.pairwise(EDGES):
        res = solve_ivp(
            lambda t, x: plant_rhs(x, u_d(t)),
            (a, b),
            x,
            method="DOP853",
            rtol=REPLAY_RTOL,
            atol=REPLAY_ATOL,
            dense_output=True,
        )
        if not res.success:
            raise SolverError(f"replay {a} -> {b}: {res.message}")
        ts = grid(a, b)
        xs = res.sol(ts)
        err = max(err, float(np.abs(xs[2] - xs[4] - output_jet(ts)[0]).max()))
        x = res.y[:, -1]
    return err


# -- running and reporting ----------------------------------------------------------------------


class StinvInverse:
    """A ``stinv.StableInverse`` behind the interface of :class:`ScipyInverse`; ``u_d`` and
    ``w`` are stinv's own (its dense solution, through ``evaluate``)."""

    def __init__(self, result: stinv.StableInverse) -> None:
        self.result = result
        self.rhs_evals = result.rhs_evals
        self.iterations = result.iterations
        self.info = f"{result.termination}, last change {result.changes[-1]:.1e}"
        self.extra = {"changes": result.changes.tolist(), "replay_max_error": result.replay_max_error}

    def w(self, t: Any) -> np.ndarray:
        return self.result.evaluate(t).w.T

    def u_d(self, t: Any) -> Any:
        return self.result.evaluate(t).u_d

    def x_start(self) -> np.ndarray:
        return self.result.evaluate(self.result.t_start).x


@dataclass
class Solver:
    """One solver of the comparison: ``check`` runs once untimed and its result is judged,
    ``timed`` is the call that is timed."""

    name: str
    settings: str
    check: Callable[[], Any]
    timed: Callable[[], Any]
    result: Any = None
    status: str = "ok"
    times: list[float] = field(default_factory=list)
    replay: float | None = None

    def median(self) -> float | None:
        return statistics.median(self.times) if self.times else None


#: The pairs compared: (name, stinv solver, SciPy solver).
PAIRS = (
    ("paper", "stinv paper", "SciPy RK45 paper iteration"),
    ("paper, DOP853 sweeps", "stinv paper dop853", "SciPy DOP853 paper iteration"),
    ("exact", "stinv exact", "SciPy solve_bvp exact"),
    ("exact, by collocation", "stinv spectral", "SciPy solve_bvp exact"),
)


def solvers(quick: bool, bvp_tol: float) -> list[Solver]:
    """The seven solvers with their settings: stinv's default tolerances (``quick``: looser ones),
    the same on both sides of the paper pair."""
    max_nodes = 1_000_000

    def options(method: str) -> tuple[dict[str, float], bool, str]:
        defaults = stinv.default_options(method)
        tols = (
            {"rtol": 1e-8, "atol": 1e-10, "tol": 1e-8} if quick else {k: defaults[k] for k in ("rtol", "atol", "tol")}
        )
        cont = bool(defaults["continuation"])
        text = ", ".join(f"{k}={v:g}" for k, v in tols.items()) + f", tolerance continuation {'on' if cont else 'off'}"
        return tols, cont, text

    def sampled(r: "stinv.StableInverse") -> "stinv.StableInverse":
        # The arrays are sampled when first read: read one, so that the timing includes the
        # default sampling (3001 points, which also gives u_max), as SciPy's results hold theirs.
        _ = r.u_d
        return r

    def stinv_solver(method: str, integrator: str = "auto") -> Solver:
        tols, _, text = options(method)
        # The paper's window [0, 3] (the transition padded by 1 s), on which the SciPy solvers
        # run; stinv's default is an automatic window sized from the zero dynamics.
        opts = {**tols, "integrator": integrator, "padding": 1.0}
        return Solver(
            f"stinv {method}" + ("" if integrator == "auto" else f" {integrator}"),
            f"stable_inverse(method={method!r}, integrator={integrator!r}), {text}",
            lambda: StinvInverse(stinv.stable_inverse(method=method, **opts)),
            lambda: sampled(stinv.stable_inverse(method=method, replay=False, **opts)),
        )

    paper, cont, text = options("paper")
    return [
        stinv_solver("paper"),
        Solver(
            "SciPy RK45 paper iteration",
            f"solve_ivp RK45, {text} (as stinv's)",
            lambda: paper_iteration(**paper, continuation=cont),
            lambda: paper_iteration(**paper, continuation=cont),
        ),
        stinv_solver("paper", "dop853"),
        Solver(
            "SciPy DOP853 paper iteration",
            f"solve_ivp DOP853, {text} (as stinv's)",
            lambda: paper_iteration(**paper, continuation=cont, method="DOP853"),
            lambda: paper_iteration(**paper, continuation=cont, method="DOP853"),
        ),
        stinv_solver("exact"),
        stinv_solver("spectral"),
        Solver(
            "SciPy solve_bvp exact",
            f"solve_bvp tol={bvp_tol:g}, max_nodes={max_nodes}, zero initial guess, 10 ms initial mesh",
            lambda: bvp_exact(bvp_tol, max_nodes),
            lambda: bvp_exact(bvp_tol, max_nodes),
        ),
    ]


def failure(e: Exception) -> str:
    return f"FAILED: {type(e).__name__}: {e}"


def run(ss: list[Solver], repeats: int) -> None:
    """Check run and replay of every solver, then ``repeats`` timed rounds over those that
    succeeded."""
    for s in ss:
        try:
            s.result = s.check()
        except Exception as e:  # noqa: BLE001 - every failure goes into the table
            s.status = failure(e)
            continue
        try:
            s.replay = replay_error(s.result.u_d, s.result.x_start())
        except Exception as e:  # noqa: BLE001
            s.status = f"replay {failure(e)}"
    timed = [s for s in ss if s.result is not None]
    for _ in range(repeats):
        for s in list(timed):
            start = time.perf_counter()
            try:
                s.timed()
            except Exception as e:  # noqa: BLE001
                s.status, s.times = f"timed run {failure(e)}", []
                timed.remove(s)
                continue
            s.times.append(time.perf_counter() - start)


def fmt(x: float | None, spec: str = ".2e") -> str:
    return "n/a" if x is None else format(x, spec)


def agreement(a: Solver, b: Solver) -> dict[str, float] | None:
    """Max differences of ``u_d`` and ``w`` between two results on the 1 ms grid."""
    if a.result is None or b.result is None:
        return None
    ts = grid(*WINDOW)
    return {
        "max_abs_du_d": float(np.abs(a.result.u_d(ts) - b.result.u_d(ts)).max()),
        "max_abs_dw": float(np.abs(a.result.w(ts) - b.result.w(ts)).max()),
        "max_abs_u_d": float(np.abs(a.result.u_d(ts)).max()),
    }


def machine() -> dict[str, Any]:
    return {
        "processor": platform.processor() or platform.machine(),
        "platform": platform.platform(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "stinv": f"{stinv.__version__} ({os.path.dirname(stinv.__file__)})",
        "blas_threads": os.environ["OPENBLAS_NUM_THREADS"],
    }


def table(head: list[str], rows: list[list[str]]) -> None:
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for row in rows:
        print("| " + " | ".join(row) + " |")


def report(ss: list[Solver], repeats: int, quick: bool, bvp_tol: float) -> dict[str, Any]:
    """Print the tables; return everything for ``--json``."""
    mach = machine()
    print("machine: " + ", ".join(f"{k} {v}" for k, v in mach.items()))
    eig = split(linearisation(0.0)).eigenvalues
    print(
        "zero dynamics at the origin (numpy eig of the complex-step Jacobian): "
        + ", ".join(f"{z.real:.2f} +- {z.imag:.2f}j" for z in eig[eig.imag > 0])
    )
    print(f"timing: median of {repeats} run(s) per solver, solvers round-robin{' (--quick)' if quick else ''}")
    print("settings:")
    for s in ss:
        print(f"  {s.name}: {s.settings}")
    print()

    rows = []
    for s in ss:
        res, t = s.result, s.median()
        rows.append(
            [
                s.name,
                fmt(t, ".4f"),
                fmt(min(s.times) if s.times else None, ".4f"),
                "n/a" if res is None else str(res.rhs_evals),
                "n/a" if t is None else f"{1e6 * t / res.rhs_evals:.2f}",
                "n/a" if res is None else str(res.iterations),
                fmt(s.replay),
                fmt(res.extra["replay_max_error"]) if res is not None and "replay_max_error" in res.extra else "-",
                res.info if s.status == "ok" else s.status,
            ]
        )
    table(
        [
            "method",
            "time (s), median",
            "min (s)",
            "rhs evals",
            "time / rhs eval (us)",
            "iterations",
            "replay error (rad, this script)",
            "replay_max_error (rad, stinv)",
            "status",
        ],
        rows,
    )
    print("\n(iterations: Picard iterations; for solve_bvp its Newton iterations)\n")

    by = {s.name: s for s in ss}
    pairs: dict[str, Any] = {}
    rows = []
    for pair, s_name, p_name in PAIRS:
        s, p = by[s_name], by[p_name]
        ts, tp = s.median(), p.median()
        agree = agreement(s, p)
        pairs[pair] = {
            "stinv": s_name,
            "scipy": p_name,
            "time_ratio": tp / ts if ts and tp else None,
            "rhs_evals_ratio": p.result.rhs_evals / s.result.rhs_evals if s.result and p.result else None,
            "agreement": agree,
        }
        rows.append(
            [
                f"{pair}: {p_name} / {s_name}",
                fmt(pairs[pair]["time_ratio"], ".1f"),
                fmt(pairs[pair]["rhs_evals_ratio"], ".2f"),
                fmt(agree and agree["max_abs_du_d"]),
                fmt(agree and agree["max_abs_u_d"], ".4f"),
                fmt(agree and agree["max_abs_dw"]),
            ]
        )
    table(
        [
            "pair",
            "time SciPy / stinv",
            "rhs evals SciPy / stinv",
            "max abs du_d (N m, 1 ms grid)",
            "stinv max abs u_d (N m)",
            "max abs dw (1 ms grid)",
        ],
        rows,
    )

    times = [0.5, 1.0, 1.5, 2.0, 2.5]
    print("\nu_d (N m) at selected times:\n")
    samples: dict[str, list[float] | None] = {}
    rows = []
    for s in ss:
        u = None if s.result is None else [float(s.result.u_d(t)) for t in times]
        samples[s.name] = u
        rows.append([s.name] + (["n/a"] * len(times) if u is None else [f"{v:.9f}" for v in u]))
    table(["method"] + [f"t = {t:g}" for t in times], rows)

    return {
        "machine": mach,
        "repeats": repeats,
        "quick": quick,
        "bvp_tol": bvp_tol,
        "replay": {"method": "DOP853", "rtol": REPLAY_RTOL, "atol": REPLAY_ATOL, "grid_dt": CHECK_DT},
        "solvers": [
            {
                "name": s.name,
                "settings": s.settings,
                "status": s.status,
                "info": None if s.result is None else s.result.info,
                "times_s": s.times,
                "median_s": s.median(),
                "rhs_evals": None if s.result is None else s.result.rhs_evals,
                "iterations": None if s.result is None else s.result.iterations,
                "replay_error": s.replay,
                **({} if s.result is None else s.result.extra),
            }
            for s in ss
        ],
        "pairs": pairs,
        "u_d_at": {"t": times, **samples},
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, help="timed runs per solver (default 11; 1 with --quick)")
    parser.add_argument("--quick", action="store_true", help="smoke test: 1 repeat, looser tolerances on both sides")
    parser.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    parser.add_argument("--bvp-tol", type=float, help="solve_bvp residual tolerance (default 1e-8; 1e-6 with --quick)")
    args = parser.parse_args(argv)
    repeats = args.repeats if args.repeats is not None else (1 if args.quick else 11)
    if repeats < 1:
        parser.error("--repeats must be >= 1")
    bvp_tol = args.bvp_tol if args.bvp_tol is not None else (1e-6 if args.quick else 1e-8)
    if not (math.isfinite(bvp_tol) and bvp_tol > 0.0):
        parser.error("--bvp-tol must be finite and > 0")
    ss = solvers(args.quick, bvp_tol)
    run(ss, repeats)
    out = report(ss, repeats, args.quick, bvp_tol)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
