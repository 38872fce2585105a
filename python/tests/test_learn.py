"""stinv.learn against independent truths: the cart-pole with a 20 % heavier pole learns its
error away (10x in 10 trials), the trials equal `stinv learn`'s CSV of the shipped example bit
for bit, a linear model equal to its plant is exact at trial 0, the figure is on a log scale, and bad options are named."""

from __future__ import annotations

import csv
import pathlib
import subprocess

import numpy as np
import pytest

import stinv

ROOT = pathlib.Path(__file__).resolve().parents[2]
CART_POLE = {"kind": "cart-pole", "parameters": {"m_c": 1.0, "m_p": 0.1, "l": 0.5, "g": 9.81, "b_c": 0.0, "b_p": 0.0}}
TRAJ = stinv.SepticTrajectory(1.0, 2.5, start=0.0, height=0.5)


@pytest.fixture(scope="module")
def learned():
    return stinv.learn(CART_POLE, TRAJ, plant={"m_p": 0.12}, trials=10)


def test_heavier_pole_error_falls_tenfold_in_ten_trials(learned):
    r = learned
    assert 2 <= len(r) <= 11
    assert r.max_abs_error[0] > 1e-3
    assert r.max_abs_error[0] / r.max_abs_error.min() >= 10.0
    assert r.reduction == r.max_abs_error[0] / r.max_abs_error[r.best]
    assert r.stop in ("stalled", "trial-cap")
    assert r.t.shape == r.u.shape == r.y.shape == r.y_d.shape
    # The best trial's output gives the best trial's error.
    assert np.max(np.abs(r.y_d - r.y)) == r.max_abs_error[r.best]
    assert not r.diverged.any()


def test_trajectory_linearisation_learns_tenfold_too():
    # The filter linearised along the desired trajectory (the derivative of the exact inverse,
    # checked against finite differences in the core) meets the same 10x in 10 trials.
    r = stinv.learn(CART_POLE, TRAJ, plant={"m_p": 0.12}, trials=10, linearisation="trajectory")
    assert r.max_abs_error[0] / r.max_abs_error.min() >= 10.0
    assert r.max_abs_error[0] == pytest.approx(stinv.learn(CART_POLE, TRAJ, plant={"m_p": 0.12}, trials=1).max_abs_error[0])
    with pytest.raises(TypeError):
        stinv.learn(CART_POLE, TRAJ, plant={"m_p": 0.12}, trials=1, linearisation=1)


def test_trials_equal_the_command_lines_csv(learned, tmp_path):
    exe = ROOT / "target" / "release" / "stinv"
    if not exe.exists():
        pytest.skip("the stinv binary is not built (cargo build --release)")
    out = tmp_path / "learn.csv"
    subprocess.run(
        [str(exe), "learn", "--config", str(ROOT / "examples" / "cartpole_learn.toml"), "--trials", "10",
         "--out", str(out)],
        check=True, capture_output=True,
    )
    with open(out) as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(learned)
    for k, row in enumerate(rows):
        assert int(row["trial"]) == learned.trial[k]
        for name in ("max_abs_error", "rms_error", "u_max"):
            assert float(row[name]) == getattr(learned, name)[k], name


def test_linear_model_equal_to_plant_is_exact_at_trial_0():
    # G = (1 - s) / ((s+1)(s+2)(s+3)), model = plant (a linear table takes no [plant]
    # overrides): the nominal stable inverse is exact, open loop, up to the integration.
    # (The gain-mismatch rate |1 - k| is tested in the core, crates/core/tests/integration/learn.rs.)
    model = {"kind": "linear", "num": [-1.0, 1.0], "den": [1.0, 6.0, 11.0, 6.0]}
    traj = stinv.SepticTrajectory(1.0, 3.0, start=0.0, height=1.0)
    r = stinv.learn(model, traj, trials=1, tol=0.0, feedback=False)
    assert r.max_abs_error[0] < 1e-6
    with pytest.raises(stinv.StinvError):
        stinv.learn(model, traj, plant={"k": 1.0})


def test_figure_is_log_scale(learned):
    pytest.importorskip("matplotlib")
    import stinv.plot

    fig = stinv.plot.learning(learned)
    assert fig.axes[0].get_yscale() == "log"
    assert fig.axes[0].get_xlabel() == "trial"
    with pytest.raises(TypeError):
        stinv.plot.learning("not a result")


@pytest.mark.parametrize(
    ("kwargs", "name", "text"),
    [
        ({"trials": 0}, "trials", "trials = 0"),
        ({"trials": 1001}, "trials", "trials = 1001"),
        ({"tol": 1.5}, "tol", "tol = 1.5"),
        ({"tol": float("nan")}, "tol", "tol = NaN"),
        ({"trials": 2.5}, "trials", "trials = 2.5"),
        ({"linearisation": "bogus"}, "linearisation", "linearisation = 'bogus'"),
    ],
)
def test_bad_options_are_named(kwargs, name, text):
    with pytest.raises(stinv.OptionError) as info:
        stinv.learn(CART_POLE, TRAJ, plant={"m_p": 0.12}, **kwargs)
    assert text in str(info.value)
    assert info.value.name == name


def test_bad_plant_parameter_is_named():
    with pytest.raises(stinv.ConfigError) as info:
        stinv.learn(CART_POLE, TRAJ, plant={"m_q": 0.12}, trials=1)
    assert "m_q" in str(info.value)
    with pytest.raises(TypeError):
        stinv.learn(CART_POLE, TRAJ, plant={"m_p": "heavy"})
    with pytest.raises(stinv.ConfigError) as info:
        stinv.learn(CART_POLE, TRAJ, plant={"m_p": -0.12}, trials=1)
    assert "-0.12" in str(info.value)
