"""stinv's linear inverses beside the practitioners' NumPy baseline, FFT division, run side by side.

Cases
-----
``tf3``
    ``G(s) = (1 - s)/((s+1)(s+2)(s+3))``, a septic move of 1 over ``[1, 2]`` s. Accuracy of both
    against the closed-form partial-fraction truth on ``[-5, 8]`` s.
``modal20``
    Ten lightly damped modes (20 states, relative degree 2, zeros on both sides; the same model
    as the criterion bench ``linear20_exact``). Accuracy as the difference of the two; the FFT's
    period is 400 s (its slowest zero decays like ``e^{-0.146 t}``), and the difference falls
    with the FFT's own resolution (1.8e-6 at 120 s and 2.5e-4 s, 4.6e-8 at 400 s, 3.0e-9 at 400 s
    and 1e-4 s), so it is the FFT's error.
``discrete``
    ``G(z) = (z - 1.1)(z - 0.4)/((z - 0.5)(z - 0.6)(z - 0.3))`` at ``dt = 1e-5`` over the
    transition (1e5 samples): stinv's recursion against FFT division of the sampled sequences;
    the accuracy is the residual of the difference equation.

FFT division: sample ``y_d`` on a long periodic window, ``u = 1/G(0) y + ifft(F(jw) fft(y'))``
with ``F = (G^{-1}(s) - G^{-1}(0))/s`` (analytic at 0; ``y'`` has compact support, so only the
tails wrap), continuous plants at ``--fft-dt`` (default 2.5e-4 s). stinv's time includes its
result's sampling every 10 ms over the output window (tails included) and the evaluation on
the check grid. For the discrete
plant, ``u = ifft(fft(y) / G(e^{jw}))`` on the samples padded to 4x. Timings are the best of
``--repeat`` runs in this process; the machines are shared, so only ratios within one run mean
anything.

Run:  python benches/linear_fft.py [--quick] [--repeat N]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

import stinv


def best(f, repeat: int) -> tuple[float, object]:
    out, dt = None, math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        dt = min(dt, time.perf_counter() - t0)
    return dt, out


def modal20() -> stinv.LinearSystem:
    n = 20
    a, b, c = np.zeros((n, n)), np.zeros(n), np.zeros(n)
    for i in range(10):
        w, z = 1.0 + 0.7 * i, 0.05
        a[2 * i, 2 * i + 1] = 1.0
        a[2 * i + 1, 2 * i] = -w * w
        a[2 * i + 1, 2 * i + 1] = -2 * z * w
        b[2 * i + 1] = 1.0
        c[2 * i] = -0.9 if i % 3 == 1 else 1.0 / (1.0 + i)
    return stinv.LinearSystem(a, b, c)


def ginv_state_space(sys: stinv.LinearSystem, s: np.ndarray) -> np.ndarray:
    """1/G(s) from the matrices: G = C (sI - A)^{-1} B + D, per frequency (vectorised by eig)."""
    lam, v = np.linalg.eig(sys.A)
    cb = (sys.C @ v) * np.linalg.solve(v, sys.B)
    g = (cb[None, :] / (s[:, None] - lam[None, :])).sum(axis=1) + sys.D
    return 1.0 / g


def fft_inverse(sys: stinv.LinearSystem, traj, dt: float, span: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    t = span[0] + dt * np.arange(int((span[1] - span[0]) / dt))
    jet = traj.evaluate(t)
    w = 2 * np.pi * np.fft.fftfreq(t.size, dt)
    s = 1j * w
    g0 = ginv_state_space(sys, np.array([0.0 + 0.0j]))[0].real
    h = 1e-4
    f0 = ((ginv_state_space(sys, np.array([h + 0j]))[0] - ginv_state_space(sys, np.array([-h + 0j]))[0]) / (2 * h)).real
    safe = np.where(w == 0, 1.0, s)
    f = np.where(w == 0, f0, (ginv_state_space(sys, s) - g0) / safe)
    return t, g0 * jet.y + np.real(np.fft.ifft(f * np.fft.fft(jet.dy)))


def truth_tf3(t: np.ndarray) -> np.ndarray:
    P = np.polynomial.polynomial
    s_ = np.array([-1.0, 1.0])
    p = np.zeros(1)
    for k, c in zip(range(4, 8), (35.0, -84.0, 70.0, -20.0)):
        p = P.polyadd(p, c * P.polypow(s_, k))

    def ssum(x):
        q, acc = p.copy(), 0.0
        while q.size and np.any(q):
            acc += P.polyval(x, q)
            q = P.polyder(q)
        return acc

    s2 = ssum(2.0)
    out = np.empty_like(t)
    for i, x in enumerate(t):
        if x >= 2:
            out[i] = -18 + 24
        elif x >= 1:
            y, dy, ddy = P.polyval(x, p), P.polyval(x, P.polyder(p)), P.polyval(x, P.polyder(p, 2))
            out[i] = -(ddy + 7 * dy + 18 * y) + 24 * (ssum(x) - math.exp(x - 2) * (s2 - 1))
        else:
            out[i] = 24 * math.exp(x - 1) * (ssum(1.0) - math.exp(-1) * (s2 - 1))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one run each, coarser FFT grid (a smoke test)")
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--fft-dt", type=float, default=2.5e-4)
    args = ap.parse_args()
    repeat = 1 if args.quick else args.repeat
    fft_dt = 1e-3 if args.quick else args.fft_dt
    traj = stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0)
    rows = []

    # tf3: both against the partial-fraction truth.
    g = stinv.LinearSystem.from_tf([-1, 1], [1, 6, 11, 6])
    check = np.linspace(-5.0, 8.0, 1301)
    truth = truth_tf3(check)
    t_st, r = best(lambda: stinv.stable_inverse(g, traj, replay=False, dt=0.01), repeat)
    e_st = np.max(np.abs(r.evaluate(check).u_d - truth))
    t_fft, (tf_, uf) = best(lambda: fft_inverse(g, traj, fft_dt, (-40.0, 40.0)), repeat)
    e_fft = np.max(np.abs(np.interp(check, tf_, uf) - truth))
    rows.append(("tf3 (3 states)", t_st, e_st, t_fft, e_fft, "vs partial fractions"))

    # modal20: the two against each other.
    m = modal20()
    t_st, r = best(lambda: stinv.stable_inverse(m, traj, replay=False, dt=0.01), repeat)
    # The slowest zero decays like e^{-0.146 t}: the period must hold some 190 s of tails.
    span = (-60.0, 60.0) if args.quick else (-200.0, 200.0)
    t_fft, (tf_, uf) = best(lambda: fft_inverse(m, traj, fft_dt, span), max(1, repeat // 5))
    check = np.linspace(-3.0, 6.0, 901)
    diff = np.max(np.abs(r.evaluate(check).u_d - np.interp(check, tf_, uf)))
    rows.append(("modal20 (20 states)", t_st, diff, t_fft, diff, "stinv vs FFT"))

    # discrete: 1e5 samples over the transition.
    dt = 1e-5
    num, den = np.poly([1.1, 0.4]), np.poly([0.5, 0.6, 0.3])
    d = stinv.LinearSystem.from_tf(num, den, dt=dt)
    t_st, rd = best(lambda: stinv.stable_inverse(d, traj), repeat)

    def fft_discrete():
        k = rd.k
        n = 4 * len(k)
        y = np.concatenate([rd.y_d, np.full(n - len(k), rd.y_d[-1])])
        y0 = y - rd.y_d[-1]  # periodic-friendly: zero after the move
        z = np.exp(2j * np.pi * np.fft.fftfreq(n))
        gz = np.polyval(num, z) / np.polyval(den, z)
        return np.real(np.fft.ifft(np.fft.fft(y0) / gz))[: len(k)] + rd.y_d[-1] / (np.polyval(num, 1) / np.polyval(den, 1))

    t_fft, uf = best(fft_discrete, repeat)
    numf = np.concatenate([np.zeros(len(den) - len(num)), num])

    def residual(u):
        nn = len(den) - 1
        yy = rd.y_d
        r_ = sum(den[i] * yy[nn - i : len(yy) - i] for i in range(nn + 1)) - sum(
            numf[i] * u[nn - i : len(u) - i] for i in range(nn + 1)
        )
        return float(np.max(np.abs(r_)))

    rows.append((f"discrete ({len(rd.k)} samples)", t_st, residual(rd.u_d), t_fft, residual(uf), "difference-equation residual"))

    print(f"{'case':<24} {'stinv (ms)':>11} {'error':>10} {'FFT (ms)':>10} {'error':>10}  ratio  judged by")
    for name, ts, es, tf2, ef, how in rows:
        print(f"{name:<24} {ts * 1e3:>11.3f} {es:>10.2e} {tf2 * 1e3:>10.3f} {ef:>10.2e}  {tf2 / ts:5.1f}x  {how}")


if __name__ == "__main__":
    main()
