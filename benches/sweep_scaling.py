"""Sweeps at scale, timed from Python: cart-pole Monte Carlo variants run locally (Rust, every
core, the GIL released) and on a Dask ``LocalCluster`` of two worker processes, and what a run of
10,000 variants would send over a cluster.

For each run: the wall time (median of the repeats), the variants per second, and that the Dask
rows equal the local rows bit for bit. For the cluster estimate: the bytes of one task's pickled
arguments (the configuration, the names and the chunk's values) and of its pickled result, per
variant, at the default chunk size for 10,000 variants on the workers at hand.

Run from the repository root::

    .venv/bin/python benches/sweep_scaling.py [--samples N] [--repeats N] [--quick]

``--quick`` is a smoke test (50 variants, 1 repeat). Needs ``pip install stinv[dask]``.
"""

from __future__ import annotations

import argparse
import math
import pickle
import statistics
import time

import numpy as np

import stinv

CART_POLE = {"kind": "cart-pole", "parameters": {"m_c": 1.0, "m_p": 0.1, "l": 0.5}}
TRAJ = stinv.SepticTrajectory(1.0, 2.5, start=0.0, height=0.5)
PLANT = {"m_p": stinv.Normal(0.1, 0.005), "l": stinv.Uniform(0.48, 0.52)}


def timed(f, repeats: int):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    n, repeats = (50, 1) if args.quick else (args.samples, args.repeats)
    one = stinv.simulate(CART_POLE, trajectory=TRAJ, plant={"m_p": 0.102})
    t_one, _ = timed(lambda: stinv.simulate(CART_POLE, trajectory=TRAJ, plant={"m_p": 0.102}), max(repeats, 5))
    print(f"one stinv.simulate (inverts each time): {t_one * 1e3:.2f} ms (max |e| {one.max_abs_error:.3e})")
    t_local, local = timed(lambda: stinv.sweep(CART_POLE, TRAJ, plant=PLANT, samples=n, seed=1), repeats)
    print(f"local sweep, {n} variants: {t_local:.3f} s, {n / t_local:.0f} variants/s")
    try:
        import distributed
    except ImportError:
        print("dask.distributed is not installed (pip install stinv[dask]): no cluster timings")
        return
    sweep_module = __import__("stinv.sweep", fromlist=["_config"])
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            stinv.sweep(CART_POLE, TRAJ, plant=PLANT, samples=4, seed=1, client=client)  # warm the workers
            t_dask, remote = timed(lambda: stinv.sweep(CART_POLE, TRAJ, plant=PLANT, samples=n, seed=1, client=client), repeats)
            workers = len(client.scheduler_info()["workers"])
    same = all(np.array_equal(getattr(local, k), getattr(remote, k)) for k in ("index", "values", *sweep_module.METRICS))
    print(f"dask sweep on {workers} worker processes, {n} variants: {t_dask:.3f} s, {n / t_dask:.0f} variants/s, "
          f"overhead {t_dask - t_local:+.3f} s against local; rows identical: {same}")
    # What 10,000 variants would send: the default chunk size, the bytes per variant.
    total = 10_000
    chunk = max(1, math.ceil(total / (4 * workers)))
    cfg = sweep_module._config(stinv.as_system(CART_POLE), TRAJ, None, {})
    names, values = stinv._core.sweep_variants({k: v._spec() for k, v in PLANT.items()}, total, 1)
    args_bytes = len(pickle.dumps((cfg, list(names), values[:chunk], 0, False)))
    result = sweep_module._run_chunk(cfg, list(names), values[:20], 0, False)
    result_bytes = len(pickle.dumps(result)) / 20
    print(f"10,000 variants on {workers} workers: chunk size {chunk} ({math.ceil(total / chunk)} tasks), "
          f"{args_bytes / chunk:.0f} bytes sent and {result_bytes:.0f} bytes returned per variant")
    if not same:
        raise SystemExit("the Dask rows differ from the local rows")


if __name__ == "__main__":
    main()
