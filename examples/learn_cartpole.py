"""Learning on the true plant: the cart-pole model's stable inverse fed to a cart-pole whose pole
is 20 % heavier, improved trial by trial (inversion-based iterative learning control).

Trial 0 is the model's stable inverse plus the LQR feedback; each further trial adds the stable
inverse of the model's linearisation at rest applied to the errors so far. The script prints
the error per trial and what a trial costs (the wall time of the whole run over the trials,
measured here, not asserted anywhere), and draws the error against the trial (log scale).
The same run from the command line: ``stinv learn --config examples/cartpole_learn.toml``.

Run:  python examples/learn_cartpole.py [--out-dir DIR]   (needs ``pip install stinv[plot]``)
"""

from __future__ import annotations

import argparse
import pathlib
import time

import stinv
import stinv.plot


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=pathlib.Path, default=pathlib.Path("."))
    args = parser.parse_args()
    args.out_dir.mkdir(parents=True, exist_ok=True)

    cart_pole = {"kind": "cart-pole", "parameters": {"m_c": 1.0, "m_p": 0.1, "l": 0.5}}
    move = stinv.SepticTrajectory(1.0, 2.5, start=0.0, height=0.5)  # the cart by 0.5 m over [1, 2.5] s
    start = time.perf_counter()
    r = stinv.learn(cart_pole, move, plant={"m_p": 0.12}, trials=10)
    seconds = time.perf_counter() - start
    for k in range(len(r)):
        print(f"trial {k:2d}: max |e| = {r.max_abs_error[k]:.3e} m, rms = {r.rms_error[k]:.3e} m")
    print(f"best trial {r.best}: max |e| cut {r.reduction:.0f}x; stopped: {r.stop}")
    print(f"{len(r)} trials in {seconds:.2f} s: {1e3 * seconds / len(r):.0f} ms per trial")
    start = time.perf_counter()
    stinv.simulate(cart_pole, trajectory=move, plant={"m_p": 0.12})
    print(f"one simulate of the same plant: {1e3 * (time.perf_counter() - start):.0f} ms")

    fig = stinv.plot.learning(r, title="cart-pole, pole 20 % heavier than the model")
    path = args.out_dir / "learn_cartpole.png"
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
