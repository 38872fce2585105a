"""Plants brought as expressions, timed from Python (one process, round-robin, medians).

Two comparisons:

``robot``
    The paper's robot written as a :class:`stinv.MechanicalSystem` from strings
    (``examples/robot_text.toml``) against the built-in robot, both with
    ``stinv.stable_inverse()`` on the paper's trajectory (exact method, automatic window,
    ``replay=False``, 1 ms samples): the time ratio and ``max |u_d - u_d(built-in)|``.

``cart-pole``
    The cart-pole derived with ``sympy.physics.mechanics`` (``LagrangesMethod``): stinv's
    exact inverse of the septic move of 0.5 m over [1, 2.5] s from the sympy model (compiled
    into Rust once, outside the timing, as the lambdified model is below) against SciPy's
    ``solve_bvp`` on the same equations lambdified to NumPy: the zero dynamics
    ``theta'' `` from the constrained solve ``[M P, -B] (theta'', u) = -f - M E y_d''``
    (vectorised over the mesh with ``numpy.linalg.solve``), ``theta = 0`` at both ends of
    ``[-5, 8.5]`` (the neglected tails are below ``exp(-sqrt(g/l) 6) ~ 3e-12``), a zero initial
    guess on a 10 ms mesh, residual tolerance 1e-8, the force from the cart's equation. Both
    results are compared on a common grid, and each against the other's accuracy. Timed twice:
    the solve alone (stinv samples its result arrays only when first read), and the solve
    followed by ``u_d`` every 1 ms over stinv's output window from each side's solution.

Run from the repository root::

    .venv/bin/python benches/mechanical.py [--repeats N] [--quick]

``--quick`` is a smoke test (1 repeat, solve_bvp at tol 1e-6). ``--precision`` adds a
work-precision table of the cart-pole: stinv at ``rtol`` 1e-6, 1e-8, 1e-10 and solve_bvp at
``tol`` 1e-4, 1e-6, 1e-8, each timed and measured against a reference solution (stinv at
``rtol`` 1e-13 with ``tail_tol`` 1e-9, whose own agreement with solve_bvp at ``tol`` 1e-10 is
printed), so that the speed-up can be read at equal accuracy.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
import tomllib
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import stinv  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def robot_text() -> stinv.MechanicalSystem:
    table = tomllib.loads((ROOT / "examples" / "robot_text.toml").read_text())["system"]
    return stinv.MechanicalSystem(**{k: table[k] for k in ("q", "dq", "mass", "forces", "input", "output", "parameters")})


def cart_pole_sympy():
    import sympy as sp
    from sympy.physics.mechanics import LagrangesMethod, Lagrangian, Particle, Point, ReferenceFrame, dynamicsymbols

    x, theta = dynamicsymbols("x theta")
    F = sp.Symbol("F")
    m_c, m_p, l, g = sp.symbols("m_c m_p l g")
    N = ReferenceFrame("N")
    O = Point("O")
    O.set_vel(N, 0)
    C = O.locatenew("C", x * N.x)
    C.set_vel(N, x.diff() * N.x)
    P = C.locatenew("P", l * sp.sin(theta) * N.x + l * sp.cos(theta) * N.y)
    P.set_vel(N, P.pos_from(O).dt(N))
    cart, bob = Particle("cart", C, m_c), Particle("bob", P, m_p)
    bob.potential_energy = m_p * g * l * sp.cos(theta)
    lm = LagrangesMethod(Lagrangian(N, cart, bob), [x, theta], forcelist=[(C, F * N.x)], frame=N)
    lm.form_lagranges_equations()
    params = {m_c: 1.0, m_p: 0.1, l: 0.5, g: 9.81}
    return lm, (x, theta, F), params


def lambdified(lm, symbols, params):
    """NumPy functions M(theta), f(theta, dtheta), B of the sympy model."""
    import sympy as sp
    from sympy.physics.mechanics import dynamicsymbols

    x, theta, F = symbols
    t = dynamicsymbols._t
    th, dth = sp.symbols("th dth")
    subs = {theta.diff(t): dth, x.diff(t): sp.Symbol("dx")}
    M = lm.mass_matrix.xreplace(subs).xreplace({theta: th, x: sp.Symbol("x")}).subs(params)
    forcing = lm.forcing.xreplace(subs).xreplace({theta: th, x: sp.Symbol("x")}).subs(params)
    B = forcing.diff(F)
    f = -forcing.subs(F, 0)
    # Entry by entry: a lambdified matrix with constant entries cannot broadcast.
    Mf = [[sp.lambdify((th,), M[i, j], "numpy") for j in range(2)] for i in range(2)]
    ff = [sp.lambdify((th, dth), f[i], "numpy") for i in range(2)]
    Bf = [sp.lambdify((th,), B[i], "numpy") for i in range(2)]
    return Mf, ff, Bf


def scipy_bvp(move, Mf, ff, Bf, tol):
    from scipy.integrate import solve_bvp

    evals = 0

    def constrained(t, th, dth):
        """(theta'', u) at each mesh point: [M P, -B] (theta'', u) = -f - M E y_d''."""
        jet = move.evaluate(t)
        n = np.size(t)

        def entry(fn, *args):
            return np.broadcast_to(np.asarray(fn(*args), dtype=float), (n,))

        M = np.stack([np.stack([entry(fn, th) for fn in row], axis=-1) for row in Mf], axis=-2)
        f = np.stack([entry(fn, th, dth) for fn in ff], axis=-1)
        b = np.stack([entry(fn, th) for fn in Bf], axis=-1)
        K = np.empty((n, 2, 2))
        K[:, :, 0] = M[:, :, 1]  # M P, P = (0, 1)
        K[:, :, 1] = -b
        rhs = -f - M[:, :, 0] * jet.ddy[:, None]  # M E y_d'', E = (1, 0)
        sol = np.linalg.solve(K, rhs[..., None])[..., 0]
        return sol[:, 0], sol[:, 1]

    def rhs(t, y):
        nonlocal evals
        evals += np.size(t)
        ddth, _ = constrained(t, y[0], y[1])
        return np.vstack([y[1], ddth])

    def bc(ya, yb):
        return np.array([ya[0], yb[0]])

    # 10 ms nodes (rounded, so that t0 and tf are not doubled by a neighbour 1e-15 away).
    mesh = np.union1d(np.round(np.arange(-5.0, 8.5 + 1e-9, 0.01), 9), [move.t0, move.tf])
    res = solve_bvp(rhs, bc, mesh, np.zeros((2, mesh.size)), tol=tol, max_nodes=1_000_000)
    if not res.success:
        raise RuntimeError(f"solve_bvp: {res.message}")

    def u_at(t):
        y = res.sol(t)
        return constrained(t, y[0], y[1])[1]

    return res, u_at, evals


def median_times(fns, repeats):
    times = {name: [] for name in fns}
    out = {}
    for _ in range(repeats):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            out[name] = fn()
            times[name].append(time.perf_counter() - t0)
    return {name: statistics.median(v) for name, v in times.items()}, out


def precision_table(system, move, Mf, ff, Bf, repeats: int) -> None:
    """Time and error of both solvers over their tolerances (see the module docs)."""
    grid = np.linspace(-2.0, 5.5, 3001)
    ref = stinv.stable_inverse(system, move, replay=False, rtol=1e-13, atol=1e-15, tol=1e-12, tail_tol=1e-9)
    u_ref = ref.evaluate(grid).u_d
    _, u_tight, _ = scipy_bvp(move, Mf, ff, Bf, 1e-10)
    print("work-precision, cart-pole (error: max |u_d - u_ref| on [-2, 5.5] s; u_ref = stinv at rtol 1e-13,")
    print(f"  itself within {np.max(np.abs(u_tight(grid) - u_ref)):.1e} N of solve_bvp at tol 1e-10):")
    for method, rtols in (("exact", (1e-6, 1e-8, 1e-10)), ("spectral", (1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-12))):
        for rtol in rtols:
            opts = {"rtol": rtol, "atol": 1e-2 * rtol, "tol": max(1e-8, 10 * rtol)}
            t, out = median_times(
                {"s": lambda: stinv.stable_inverse(system, move, method=method, replay=False, **opts)}, repeats
            )
            err = float(np.max(np.abs(out["s"].evaluate(grid).u_d - u_ref)))
            print(
                f"  stinv {method:8s} rtol {rtol:7.0e}  {t['s'] * 1e3:8.3f} ms   error {err:.1e} N   "
                f"({out['s'].rhs_evals} evaluations)"
            )
    for tol in (1e-4, 1e-6, 1e-8):
        t, out = median_times({"b": lambda: scipy_bvp(move, Mf, ff, Bf, tol)}, max(1, repeats // 2))
        res, u_at, _ = out["b"]
        err = float(np.max(np.abs(u_at(grid) - u_ref)))
        print(f"  solve_bvp            tol  {tol:7.0e}  {t['b'] * 1e3:8.3f} ms   error {err:.1e} N   ({res.x.size} nodes)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=None)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--precision", action="store_true", help="add the work-precision table")
    args = parser.parse_args()
    repeats = args.repeats or (1 if args.quick else 7)

    # -- the robot ------------------------------------------------------------------------
    text = robot_text()
    fns = {
        "built-in robot": lambda: stinv.stable_inverse(replay=False),
        "robot from strings": lambda: stinv.stable_inverse(text, replay=False),
    }
    t, out = median_times(fns, repeats)
    a, b = out["built-in robot"], out["robot from strings"]
    grid = np.linspace(a.t_start, a.t_end, 4001)
    du = float(np.max(np.abs(a.evaluate(grid).u_d - b.evaluate(grid).u_d)))
    print(f"robot, exact inverse, paper's trajectory, median of {repeats}:")
    print(f"  built-in            {t['built-in robot'] * 1e3:8.2f} ms")
    print(f"  from strings        {t['robot from strings'] * 1e3:8.2f} ms   ratio {t['robot from strings'] / t['built-in robot']:.2f}")
    print(f"  max |u_d - u_d(built-in)| = {du:.1e} N m   (u_max {a.u_max:.4f})")

    # -- the cart-pole from sympy vs solve_bvp -------------------------------------------
    lm, symbols, params = cart_pole_sympy()
    system = stinv.MechanicalSystem.from_sympy(lm, input=symbols[2], output=symbols[0], parameters=params)
    Mf, ff, Bf = lambdified(lm, symbols, params)
    move = stinv.SepticTrajectory(1.0, 2.5, start=0.0, height=0.5)
    tol = 1e-6 if args.quick else 1e-8
    # The samples: u_d every 1 ms over stinv's output window, from each side's solution (stinv
    # samples its arrays when first read; solve_bvp's interpolant through the constrained solve).
    samples = stinv.stable_inverse(system, move, replay=False).t

    def stinv_sampled(method="exact"):
        r = stinv.stable_inverse(system, move, method=method, replay=False)
        return r, r.u_d

    def bvp_sampled():
        res, u_at, evals = scipy_bvp(move, Mf, ff, Bf, tol)
        return u_at(samples)

    fns = {
        "stinv": lambda: stinv.stable_inverse(system, move, replay=False),
        "solve_bvp": lambda: scipy_bvp(move, Mf, ff, Bf, tol),
        "stinv + samples": stinv_sampled,
        "solve_bvp + samples": bvp_sampled,
        "stinv spectral": lambda: stinv.stable_inverse(system, move, method="spectral", replay=False),
        "stinv spectral + samples": lambda: stinv_sampled("spectral"),
    }
    t, out = median_times(fns, repeats)
    inv = out["stinv"]
    res, u_bvp, evals = out["solve_bvp"]
    grid = np.linspace(-2.0, 5.5, 3001)
    gap = float(np.max(np.abs(inv.evaluate(grid).u_d - u_bvp(grid))))
    print(f"cart-pole from sympy.physics.mechanics, septic move, median of {repeats}:")
    print(f"  stinv (Rust tapes)  {t['stinv'] * 1e3:8.2f} ms   ({inv.rhs_evals} rhs evaluations)")
    print(f"  SciPy solve_bvp     {t['solve_bvp'] * 1e3:8.2f} ms   ({evals} point evaluations, {res.x.size} nodes, tol {tol:g})")
    print(f"  speed-up {t['solve_bvp'] / t['stinv']:.0f}x;  max |u_d(stinv) - u_d(solve_bvp)| = {gap:.1e} N (u_max {inv.u_max:.4f})")
    print(f"  with u_d every 1 ms ({samples.size} samples): stinv {t['stinv + samples'] * 1e3:.2f} ms, "
          f"solve_bvp {t['solve_bvp + samples'] * 1e3:.2f} ms, speed-up {t['solve_bvp + samples'] / t['stinv + samples']:.0f}x")
    spec = out["stinv spectral"]
    gap_s = float(np.max(np.abs(spec.evaluate(grid).u_d - u_bvp(grid))))
    gap_e = float(np.max(np.abs(spec.evaluate(grid).u_d - inv.evaluate(grid).u_d)))
    print(f"  stinv spectral      {t['stinv spectral'] * 1e3:8.3f} ms   ({spec.rhs_evals} rhs evaluations, {spec.iterations} iterations)")
    print(f"  speed-up {t['solve_bvp'] / t['stinv spectral']:.0f}x;  max |u_d(spectral) - u_d(solve_bvp)| = {gap_s:.1e} N, "
          f"- u_d(exact) = {gap_e:.1e} N")
    print(f"  with u_d every 1 ms: stinv spectral {t['stinv spectral + samples'] * 1e3:.2f} ms, "
          f"speed-up {t['solve_bvp + samples'] / t['stinv spectral + samples']:.0f}x")
    if args.precision:
        precision_table(system, move, Mf, ff, Bf, repeats)


if __name__ == "__main__":
    main()
