"""A python-control transfer function with a right-half-plane zero, inverted by stinv.

G(s) = (1 - s) / ((s + 1)(s + 2)(s + 3)), a septic move of 1 over [1, 2] s:

* the stable inverse u_d pre-actuates (like e^t before t = 1) and ends at 1/G(0) = 6;
* replayed through the plant with python-control's own ``forced_response``, the output follows
  y_d;
* the causal inverse (the same G^{-1} run forward in time from rest, here by python-control)
  diverges like e^t after the move starts.

Run:  python examples/linear_control.py [--out-dir DIR]   (needs ``pip install stinv[control,plot]``)
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np

import stinv

try:
    import control
except ImportError:  # pragma: no cover - the example needs python-control
    raise SystemExit("this example needs python-control: pip install stinv[control]")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=pathlib.Path, default=pathlib.Path("."))
    args = parser.parse_args()

    g = control.tf([-1, 1], [1, 6, 11, 6])
    traj = stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0)
    inv = stinv.stable_inverse(g, traj)
    print(f"zeros {stinv.as_linear_system(g).zeros()}, relative degree {stinv.as_linear_system(g).relative_degree}")
    print(f"window {inv.t_start, inv.t_end}, output window {inv.output_window}, u_d(end) = {inv.u_d[-1]:.12f}")

    # Replay with python-control (equally spaced times, from rest at the window's start).
    t = np.linspace(inv.output_window[0], 6.0, 20_000)
    s = inv.evaluate(t)
    y = control.forced_response(g, T=t, U=s.u_d).outputs
    print(f"forced_response: max |y - y_d| = {np.max(np.abs(y - s.y_d)):.2e}")

    # The causal inverse: G^{-1} = -(s^2 + 7 s + 18) - 24/(s - 1), run forward from rest.
    jet = traj.evaluate(t)
    v = control.forced_response(control.tf([1], [1, -1]), T=t, U=jet.y).outputs
    u_causal = -(jet.ddy + 7 * jet.dy + 18 * jet.y) - 24 * v
    print(f"causal inverse: |u| at t = 6 s is {abs(u_causal[-1]):.3e} (stable inverse: {abs(s.u_d[-1]):.3f})")

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:  # pragma: no cover
        return
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax[0].plot(t, s.y_d, "--", label="y_d")
    ax[0].plot(t, y, label="y (forced_response with u_d)")
    ax[0].legend()
    ax[1].plot(t, s.u_d, label="stable inverse u_d (pre-actuation before t = 1)")
    ax[1].plot(t, np.clip(u_causal, -40, 40), label="causal inverse (clipped at 40)")
    ax[1].set_xlabel("t (s)")
    ax[1].legend()
    args.out_dir.mkdir(parents=True, exist_ok=True)
    path = args.out_dir / "linear_control.png"
    fig.savefig(path, dpi=100)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
