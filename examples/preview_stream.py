"""Online inversion with a finite preview: a live reference, the streaming inverse, the plant.

A controller in a loop knows its reference only ``N`` samples ahead. Here the reference is a
smooth random signal generated sample by sample (white noise through three first-order
low-pass filters, at rest for the first second); each new sample is pushed into
:class:`stinv.PreviewInverse`, which returns the input ``N`` samples earlier, and that input
drives the simulated plant ``G = (z - 2)/(z^2 - 1.3 z + 0.4)`` (``dt = 0.01`` s, a zero at
``z = 2`` outside the unit circle: no causal inverse is bounded). The plant's output follows the
reference ``N`` samples late, with an error that the preview buys down like ``|z_u|^-N =
2^-N`` (Zou & Devasia 1999), until round-off. The same stream runs in a shell pipe with
``stinv stream --config plant.toml --preview N`` (one sample per line in, one input per line
out); when the ``stinv`` binary is found, the example pipes the reference through it too.

Run:  python examples/preview_stream.py [--out-dir DIR]   (needs matplotlib)
"""

from __future__ import annotations

import argparse
import os
import pathlib
import shutil
import subprocess
import tempfile
from collections.abc import Iterator

import numpy as np

import stinv

PLANT = stinv.LinearSystem.from_tf([1, -2], [1, -1.3, 0.4], dt=0.01)


def live_reference(n: int, seed: int = 7) -> Iterator[float]:
    """A smooth random signal, one sample at a time (nothing ahead is known to anyone)."""
    rng = np.random.default_rng(seed)
    a = 0.97  # each filter's pole: a time constant of about 0.33 s
    f1 = f2 = f3 = 0.0
    for k in range(n):
        w = 12.0 * rng.standard_normal() if k >= 100 else 0.0
        f1 = a * f1 + (1 - a) * w
        f2 = a * f2 + (1 - a) * f1
        f3 = a * f3 + (1 - a) * f2
        yield f3


def track(preview: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Feed the live reference through the preview inverse into the plant (at rest at 0).

    Returns the reference, the plant's output and its input, aligned: sample ``k`` of each.
    """
    inv = stinv.PreviewInverse(PLANT, preview=preview)
    a, b, c = PLANT.A, PLANT.B.reshape(-1), PLANT.C.reshape(-1)
    x = np.zeros(a.shape[0])
    ref, out, inputs = [], [], []
    for y in live_reference(n):
        ref.append(y)
        u = inv.push(y)  # the input for the sample `preview` steps earlier, once it is known
        if u is None:
            continue
        out.append(float(c @ x))
        inputs.append(u)
        x = a @ x + b * u
    k = len(out)
    return np.array(ref[:k]), np.array(out), np.array(inputs)


def through_the_cli(preview: int, n: int) -> np.ndarray | None:
    """The same reference piped through ``stinv stream`` (None when the binary is not found)."""
    root = pathlib.Path(__file__).resolve().parent.parent
    exe = shutil.which("stinv") or next(
        (str(p) for p in (root / "target/release/stinv", root / "target/debug/stinv") if os.access(p, os.X_OK)), None
    )
    if exe is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        config = pathlib.Path(tmp) / "plant.toml"
        config.write_text('[system]\nkind = "linear"\nnum = [1.0, -2.0]\nden = [1.0, -1.3, 0.4]\ndt = 0.01\n')
        lines = "".join(f"{y!r}\n" for y in live_reference(n))
        res = subprocess.run(
            [exe, "stream", "--config", str(config), "--preview", str(preview)],
            input=lines, capture_output=True, text=True, check=True,
        )
    return np.array([float(v) for v in res.stdout.split()])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=pathlib.Path, default=pathlib.Path("."))
    args = parser.parse_args()

    n = 1500
    zu = float(np.min(np.abs(PLANT.zeros())))
    previews = list(range(1, 62, 4))
    errors = []
    for p in previews:
        ref, out, _ = track(p, n)
        errors.append(float(np.max(np.abs(out - ref))))
    peak = float(np.max(np.abs(ref)))
    print(f"|z_u| = {zu:g}; reference peak {peak:.3f}; max |y - y_d| by preview N:")
    for p, e in zip(previews, errors):
        print(f"  N = {p:2d}: {e:.2e}   (|z_u|^-N = {zu ** -p:.1e})")
    need = stinv.PreviewInverse.preview_for_tolerance(PLANT, 1e-6)
    print(f"preview for a truncation factor of 1e-6: N = {need} samples ({need * PLANT.dt:.2f} s)")
    cli = through_the_cli(need, n)
    if cli is not None:
        _, _, inputs = track(need, n)
        # The CLI also writes the last N inputs (the reference held at its end): compare the rest.
        gap = float(np.max(np.abs(cli[: inputs.size] - inputs)))
        print(f"stinv stream --preview {need}: {cli.size} inputs for {n} samples, max |u_cli - u_py| = {gap:.1e}")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    t = np.arange(n) * PLANT.dt
    for p, style in ((1, "-"), (4, "-")):
        ref, out, _ = track(p, n)
        axes[0].plot(t[: out.size], out, style, lw=1, label=f"plant output, N = {p}")
    axes[0].plot(t[: ref.size], ref, "k--", lw=1, label="live reference $y_d$")
    axes[0].set_xlabel("time [s]")
    axes[0].set_ylabel("output")
    axes[0].set_title("Tracking a reference known N samples ahead")
    scale = errors[0] * zu ** previews[0]
    axes[1].semilogy(previews, errors, "o-", label="max $|y - y_d|$, measured")
    grid = np.arange(1, previews[-1] + 1)
    axes[1].semilogy(grid, scale * zu**-grid, "k--", label=r"predicted $\propto |z_u|^{-N}$")
    axes[1].axhline(2.2e-16 * peak, color="0.6", lw=0.8, label=r"double precision: $2.2 \cdot 10^{-16}$ peak $|y_d|$")
    axes[1].set_xlabel("preview N [samples]")
    axes[1].set_ylabel("tracking error")
    axes[1].set_title(f"Error against preview ($|z_u| = {zu:g}$)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    fig.tight_layout()
    args.out_dir.mkdir(parents=True, exist_ok=True)
    path = args.out_dir / "preview_stream.png"
    fig.savefig(path, dpi=100)
    print(f"figure: {path}")


if __name__ == "__main__":
    main()
