"""The PVTOL aircraft (Hauser, Sastry & Meyer 1992, gravity 1) moves sideways by 1 over [1, 3] s
at constant height: two inputs (thrust, rolling moment), two outputs (x, z), and zero dynamics
the roll ``eps th'' = cos(th) x'' + sin(th) (z'' + 1)``, a saddle ``+-1/sqrt(eps)`` at hover.

The stable inverse banks the aircraft *before* the move starts (the unstable roll solved
backward in time) and rolls it back after it ends; a causal inversion would roll it over. The
script prints the zero dynamics, the solver's work and the peak inputs, then simulates the
plant (its own dynamics, in SciPy) fed the inverse and prints the tracking error; the figure
shows the bank angle and both inputs.

Run:  python examples/pvtol.py [--out-dir DIR]   (needs ``pip install stinv[plot]`` and SciPy)
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np
from scipy.integrate import solve_ivp

import stinv

EPS = 0.1


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=pathlib.Path, default=pathlib.Path("."))
    args = parser.parse_args()
    args.out_dir.mkdir(parents=True, exist_ok=True)

    pvtol = stinv.MechanicalSystem(
        q=["x", "z", "th"], dq=["dx", "dz", "dth"],
        mass=[[1, 0, 0], [0, 1, 0], [0, 0, 1]], forces=[0, 1, 0],
        input=[["-sin(th)", "eps*cos(th)"], ["cos(th)", "eps*sin(th)"], [0, 1]],
        output=["x", "z"], parameters={"eps": EPS}, inputs=["thrust", "moment"])
    print(pvtol)
    print("zero dynamics at hover:", np.round(pvtol.zero_dynamics([0.0, 0.0]), 4), "(+-1/sqrt(eps) =", round(1 / np.sqrt(EPS), 4), ")")

    x = stinv.SepticTrajectory(1.0, 3.0, start=0.0, height=1.0)
    z = stinv.SepticTrajectory(1.0, 3.0, start=0.0, height=0.0)
    r = stinv.stable_inverse(pvtol, [x, z], dt=0.005)
    iterations, pieces, residual = r._handle.solver
    print(f"window {r.window[0]:.3f} .. {r.window[1]:.3f} s, {pieces} collocation pieces, {iterations} Newton iterations, residual {residual:.1e}")
    print("peak |u|:", {k: round(float(v), 4) for k, v in zip(r.input_names, r.u_max)})
    print(f"bank angle at t = 0.5 s (before the move): {r.evaluate(0.5).x_d[0, 2]:+.4f} rad; peak {np.abs(r.x_d[:, 2]).max():.4f} rad")

    def plant(t: float, s: np.ndarray) -> list[float]:
        u = r.evaluate(t).u_d[0]
        th = s[2]
        return [s[3], s[4], s[5], -np.sin(th) * u[0] + EPS * np.cos(th) * u[1], np.cos(th) * u[0] + EPS * np.sin(th) * u[1] - 1.0, u[1]]

    t0, t1 = 0.0, 4.0
    sim = solve_ivp(plant, (t0, t1), r.evaluate(t0).x_d[0], rtol=1e-11, atol=1e-12, dense_output=True)
    t = np.linspace(t0, t1, 401)
    err = np.abs(sim.sol(t)[:2].T - r.evaluate(t).y_d).max()
    print(f"plant fed the inverse from t = {t0} s: max |y - y_d| = {err:.2e} over [{t0}, {t1}] s")

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:  # pragma: no cover
        print("matplotlib not installed: no figure")
        return
    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    axes[0].plot(r.t, r.y_d[:, 0], label="x_d")
    axes[0].plot(r.t, r.x_d[:, 2], label="bank angle th (rad)")
    axes[0].axvspan(1.0, 3.0, color="0.9")
    axes[0].legend()
    axes[1].plot(r.t, r.u_d[:, 0])
    axes[1].set_ylabel("thrust u0")
    axes[2].plot(r.t, r.u_d[:, 1])
    axes[2].set_ylabel("moment u1")
    axes[2].set_xlabel("t (s)")
    axes[0].set_title("PVTOL: the stable inverse banks before the move (shaded)")
    for ax in axes:
        ax.set_xlim(-1.0, 5.0)
    fig.tight_layout()
    path = args.out_dir / "pvtol.png"
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
