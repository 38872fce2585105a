"""How good is the cart-pole's stable inverse when the model is wrong? A grid over the pole mass
and a Monte Carlo run over pole mass and length, all on every core.

* the grid: the tracking error against the pole mass, smallest at the model's 0.1 kg and
  growing on both sides; beside it the same grid re-inverted per variant (model = plant), which
  leaves the feedback's error alone;
* Monte Carlo: 200 variants, ``m_p ~ Normal(0.1, 0.005)``, ``l ~ Uniform(0.48, 0.52)``, seeded:
  the histogram of the error.

Run:  python examples/sweep_cartpole.py [--out-dir DIR]   (needs ``pip install stinv[plot]``)
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np

import stinv
import stinv.plot


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=pathlib.Path, default=pathlib.Path("."))
    args = parser.parse_args()
    args.out_dir.mkdir(parents=True, exist_ok=True)

    cart_pole = {"kind": "cart-pole", "parameters": {"m_c": 1.0, "m_p": 0.1, "l": 0.5}}
    move = stinv.SepticTrajectory(1.0, 2.5, start=0.0, height=0.5)  # the cart by 0.5 m over [1, 2.5] s
    grid = {"m_p": np.linspace(0.08, 0.12, 21)}
    nominal = stinv.sweep(cart_pole, move, plant=grid)
    reinverted = stinv.sweep(cart_pole, move, plant=grid, reinvert=True)
    best = int(np.argmin(nominal.max_abs_error))
    print(f"grid: smallest max |e| = {nominal.max_abs_error[best]:.3e} m at m_p = {nominal['m_p'][best]:.3f} kg")
    print(f"      at m_p = 0.08 / 0.12 kg: {nominal.max_abs_error[0]:.3e} / {nominal.max_abs_error[-1]:.3e} m")
    print(f"      re-inverted per variant: at most {reinverted.max_abs_error.max():.3e} m")

    mc = stinv.sweep(
        cart_pole,
        move,
        plant={"m_p": stinv.Normal(0.1, 0.005), "l": stinv.Uniform(0.48, 0.52)},
        samples=200,
        seed=1,
    )
    q = np.quantile(mc.max_abs_error, [0.5, 0.95])
    print(f"Monte Carlo ({len(mc)} variants): median max |e| {q[0]:.3e} m, 95 % below {q[1]:.3e} m")

    from matplotlib.figure import Figure

    fig = Figure(figsize=(11.0, 4.5), layout="constrained")
    left, right = fig.subfigures(1, 2)
    stinv.plot.sweep(nominal, parameter="m_p", fig=left, title="nominal inverse (grid)")
    left.axes[0].plot(reinverted["m_p"], reinverted.max_abs_error, "s--", markersize=3, label="re-inverted")
    left.axes[0].set_yscale("log")
    left.axes[0].legend(loc="best", fontsize="small")
    stinv.plot.sweep(mc, fig=right, title="Monte Carlo: m_p ~ N(0.1, 0.005), l ~ U(0.48, 0.52)")
    path = args.out_dir / "sweep_cartpole.png"
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
