"""Output on a round grid t = k dt, over the output window or any range (t= in Python,
--range on the CLI)."""

import subprocess

import numpy as np
import pytest

import stinv
from test_simulate import _cli

# (1 - s)/((s+1)(s+2)(s+3)): G(0) = 1/6, one zero at s = +1 (unstable, so the bounded inverse
# moves before the transition and is exactly at rest after it: u_d = 6 y_d for t >= tf).
NUM, DEN = [-1.0, 1.0], [1.0, 6.0, 11.0, 6.0]


def test_the_default_arrays_are_on_multiples_of_dt_and_cover_the_window():
    r = stinv.stable_inverse(dt=1e-3)  # the robot, automatic window from about -1.2587 s
    a, b = r.output_window
    k = np.round(r.t / 1e-3)
    np.testing.assert_array_equal(r.t, k / 1000.0)
    assert r.t[0] <= a < r.t[0] + 1e-3 and r.t[-1] - 1e-3 < b <= r.t[-1]
    assert np.all(np.diff(k) == 1)
    # The paper's window starts and ends on the grid: the 3001 samples it always had.
    p = stinv.stable_inverse(padding=1.0)
    assert p.t.shape == (3001,) and p.t[0] == 0.0 and p.t[-1] == 3.0


def test_t_gives_the_whole_experiment_with_the_tails():
    plant = stinv.LinearSystem.from_tf(NUM, DEN)
    ref = stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0)
    r = stinv.stable_inverse(plant, ref, dt=0.01, t=(-5.0, 10.0))
    assert r.t[0] == -5.0 and r.t[-1] == 10.0 and r.t.shape == (1501,)
    assert r.t[700] == 2.0
    after = r.t >= 2.0
    # At rest after the move: u = y / G(0) = 6, by hand.
    np.testing.assert_allclose(r.u_d[after], 6.0, rtol=0, atol=1e-9)
    # Before it the anti-causal tail e^(t - t0) is there, not a cut to zero: at t = -5 it is
    # e^-6 of its size at t0 (the ratio of the tail, up to 1e-6).
    i5, i1 = 0, 600
    assert r.t[i1] == 1.0
    np.testing.assert_allclose(r.u_d[i5] / r.u_d[i1], np.exp(-6.0), rtol=1e-6)
    # The same samples as evaluate() at those times (another path through the core).
    np.testing.assert_array_equal(r.evaluate(r.t).u_d, r.u_d)


def test_a_bad_range_is_an_option_error_naming_t():
    with pytest.raises(stinv.OptionError, match="t = \\(3.0, 1.0\\)"):
        stinv.stable_inverse(t=(3.0, 1.0))
    with pytest.raises(stinv.OptionError, match="pair of times"):
        stinv.stable_inverse(t=5.0)
    with pytest.raises(stinv.OptionError, match="finite"):
        stinv.stable_inverse(t=(0.0, float("nan")))
    discrete = stinv.LinearSystem.from_tf([1.0, -1.5], [1.0, -0.5, 0.06], dt=0.1)
    with pytest.raises(stinv.OptionError, match="continuous plants"):
        stinv.stable_inverse(discrete, stinv.SepticTrajectory(1.0, 2.0), t=(0.0, 3.0))


def test_the_cli_range_writes_the_python_samples(tmp_path):
    cli = _cli()
    if cli is None:
        pytest.skip("the stinv binary is not built")
    path = tmp_path / "p.toml"
    path.write_text(
        '[system]\nkind = "linear"\nnum = [-1.0, 1.0]\nden = [1.0, 6.0, 11.0, 6.0]\n'
        '[trajectory]\nkind = "septic"\nt0 = 1.0\ntf = 2.0\nheight = 1.0\n'
    )
    out = tmp_path / "u.csv"
    run = [str(cli), "invert", "--config", str(path), "--quiet", "--dt", "0.01", "--range", "-5", "10", "--out", str(out)]
    subprocess.run(run, check=True, capture_output=True)
    header = out.read_text().splitlines()[0].split(",")
    rows = np.loadtxt(out, delimiter=",", skiprows=1, usecols=(0, header.index("u_d")))
    r = stinv.stable_inverse(stinv.LinearSystem.from_tf(NUM, DEN), stinv.SepticTrajectory(1.0, 2.0, height=1.0), dt=0.01, t=(-5.0, 10.0))
    np.testing.assert_array_equal(rows[:, 0], r.t)
    np.testing.assert_allclose(rows[:, 1], r.u_d, rtol=0, atol=1e-15 * np.abs(r.u_d).max())
    bad = subprocess.run(run[:-5] + ["--range", "3", "1", "--out", str(out)], capture_output=True, text=True)
    assert bad.returncode == 2 and "--range" in bad.stderr
