"""A reference given as noisy samples: smoothed, splined, and inverted for the cart-pole.

A desired cart path is "measured" at 100 Hz with 1 mm of noise. Interpolated as it is, the
noise goes into y_d'' (errors of ~100 m/s^2) and the inverse, which differentiates twice, does
not converge (a ConvergenceError says so); the Whittaker-Henderson smoother (``smoothing=...``,
the samples extended by their rest values) removes the noise before the quintic spline, and
the inverse of the smoothed path is close to the inverse of the noise-free one. The plant is the
cart-pole written as text (the strings are compiled in Rust).

Run:  python examples/noisy_samples.py [--out-dir DIR]   (needs matplotlib)
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np

import stinv

CART_POLE = stinv.MechanicalSystem(
    q=["x", "theta"],
    dq=["dx", "dtheta"],
    mass=[["m_c + m_p", "m_p*l*cos(theta)"], ["m_p*l*cos(theta)", "m_p*l^2"]],
    forces=["-m_p*l*sin(theta)*dtheta^2", "-m_p*g*l*sin(theta)"],
    input=[1, 0],
    output="x",
    parameters={"m_c": 1.0, "m_p": 0.1, "l": 0.5, "g": 9.81},
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=pathlib.Path, default=pathlib.Path("."))
    args = parser.parse_args()

    truth = stinv.SepticTrajectory(1.0, 2.5, start=0.0, height=0.5)
    t = np.arange(1.0, 2.5 + 1e-9, 0.01)
    rng = np.random.default_rng(2026)
    y = truth(t) + 1e-3 * rng.standard_normal(t.size)
    y[0], y[-1] = 0.0, 0.5  # the rest positions are known

    raw = stinv.Trajectory.from_samples(t, y)
    smooth = stinv.Trajectory.from_samples(t, y, smoothing=1e4)
    fine = np.linspace(1.0, 2.5, 1501)
    for name, tr in (("interpolated", raw), ("smoothed", smooth)):
        err = np.max(np.abs(tr.evaluate(fine).ddy - truth.evaluate(fine).ddy))
        print(f"{name:12s} max |y_d'' - truth''| = {err:.3f} m/s^2")

    exact = stinv.stable_inverse(CART_POLE, truth, dt=0.005)
    grid = np.linspace(0.0, 3.5, 701)
    u_true = exact.evaluate(grid).u_d
    # The interpolated noise is too rough to invert: the iteration stops and says so.
    try:
        stinv.stable_inverse(CART_POLE, raw, dt=0.005)
        print("interpolated inverse: converged")
    except stinv.ConvergenceError as e:
        print(f"interpolated inverse: {type(e).__name__}: {e}")
    r = stinv.stable_inverse(CART_POLE, smooth, dt=0.005)
    gap = np.max(np.abs(r.evaluate(grid).u_d - u_true))
    print(f"smoothed inverse: replay {r.replay_max_error:.1e}, max |u_d - u_d(truth)| = {gap:.3f} N (u_max {exact.u_max:.3f} N)")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    axes[0].plot(t, y, ".", markersize=2, color="0.5", label="samples (1 mm noise)")
    axes[0].plot(grid, smooth(grid), label="smoothed spline")
    axes[0].set_ylabel("cart [m]")
    axes[1].plot(grid, r.evaluate(grid).u_d, label="$u_d$, smoothed samples")
    axes[1].plot(grid, u_true, "--", color="k", label="$u_d$, noise-free path")
    axes[1].set_ylabel("force [N]")
    axes[1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    fig.suptitle("Cart-pole tracking a path given as noisy samples")
    args.out_dir.mkdir(parents=True, exist_ok=True)
    path = args.out_dir / "noisy_samples.png"
    fig.savefig(path, dpi=100)
    print(f"figure: {path}")


if __name__ == "__main__":
    main()
