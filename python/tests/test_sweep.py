"""stinv.sweep against independent truths: a grid row is a single mismatched stinv.simulate,
the rows equal `stinv sweep`'s CSV of the same file, a seeded Monte Carlo run is reproducible,
the Dask run gives the same rows bit for bit, and bad input is named before any run."""

from __future__ import annotations

import csv
import math
import pathlib
import subprocess

import numpy as np
import pytest

import stinv
import stinv.plot

CART_POLE = {"kind": "cart-pole", "parameters": {"m_c": 1.0, "m_p": 0.1, "l": 0.5}}
TRAJ = stinv.SepticTrajectory(1.0, 2.5, start=0.0, height=0.5)
TOML = """
[system]
kind = "cart-pole"
parameters = { m_c = 1.0, m_p = 0.1, l = 0.5 }
[trajectory]
kind = "septic"
t0 = 1.0
tf = 2.5
start = 0.0
height = 0.5
"""
METRICS = ["max_abs_error", "rms_error", "final_abs_error", "u_max", "max_internal", "diverged"]
ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_a_grid_row_is_a_single_mismatched_simulate():
    r = stinv.sweep(CART_POLE, TRAJ, plant={"m_p": [0.08, 0.12], "l": [0.5, 0.45]})
    assert r.names == ("m_p", "l")
    # The first parameter varies slowest.
    np.testing.assert_array_equal(r.values, [[0.08, 0.5], [0.08, 0.45], [0.12, 0.5], [0.12, 0.45]])
    np.testing.assert_array_equal(r.index, [0, 1, 2, 3])
    for k in range(len(r)):
        sim = stinv.simulate(CART_POLE, trajectory=TRAJ, plant={"m_p": r["m_p"][k], "l": r["l"][k]})
        for name in ("max_abs_error", "rms_error", "final_abs_error", "u_max"):
            assert getattr(r, name)[k] == pytest.approx(getattr(sim, name), rel=1e-9), name
        assert bool(r.diverged[k]) == sim.diverged


def test_the_error_grows_on_both_sides_and_reinverting_removes_the_model_error():
    grid = {"m_p": np.linspace(0.08, 0.12, 5)}
    r = stinv.sweep(CART_POLE, TRAJ, plant=grid)
    e = r.max_abs_error
    assert e[0] > e[1] > e[2] and e[4] > e[3] > e[2]
    again = stinv.sweep(CART_POLE, TRAJ, plant=grid, reinvert=True)
    assert again.reinvert and np.all(again.max_abs_error[[0, 4]] < 0.1 * e[[0, 4]])


def test_rows_equal_the_command_lines_csv(tmp_path):
    exe = ROOT / "target" / "release" / "stinv"
    if not exe.exists():
        pytest.skip("the stinv binary is not built (cargo build --release)")
    cfg = tmp_path / "c.toml"
    cfg.write_text(TOML)
    out = tmp_path / "sweep.csv"
    subprocess.run(
        [str(exe), "sweep", "--config", str(cfg), "--param", "m_p=normal(0.1,0.005)", "--param",
         "l=uniform(0.48,0.52)", "--samples", "5", "--seed", "11", "--out", str(out)],
        check=True, capture_output=True,
    )
    with open(out) as f:
        rows = list(csv.DictReader(f))
    r = stinv.sweep(CART_POLE, TRAJ, plant={"m_p": stinv.Normal(0.1, 0.005), "l": stinv.Uniform(0.48, 0.52)},
                    samples=5, seed=11)
    assert len(rows) == len(r) == 5
    for k, row in enumerate(rows):
        assert int(row["index"]) == r.index[k]
        for name in ("m_p", "l", "max_abs_error", "rms_error", "final_abs_error", "u_max", "max_internal"):
            assert float(row[name]) == r[name][k], name  # bit for bit: both print/read round trip
        assert (row["diverged"] == "true") == bool(r.diverged[k])


def test_monte_carlo_is_reproducible_and_drawn_from_the_distributions():
    plant = {"m_p": stinv.Normal(0.1, 0.005), "l": stinv.LogNormal(math.log(0.5), 0.02)}
    a = stinv.sweep(CART_POLE, TRAJ, plant=plant, samples=8, seed=5)
    b = stinv.sweep(CART_POLE, TRAJ, plant=plant, samples=8, seed=5)
    c = stinv.sweep(CART_POLE, TRAJ, plant=plant, samples=8, seed=6)
    assert a.monte_carlo
    np.testing.assert_array_equal(a.values, b.values)
    np.testing.assert_array_equal(a.max_abs_error, b.max_abs_error)
    assert not np.array_equal(a.values, c.values)
    # The draws themselves, many of them (no runs): moments within statistical bounds.
    names, v = stinv._core.sweep_variants({"x": stinv.Uniform(2.0, 4.0)._spec()}, 20000, 1)
    assert names == ["x"] and v.shape == (20000, 1)
    assert abs(v.mean() - 3.0) < 5 * (2.0 / math.sqrt(12)) / math.sqrt(20000)
    assert v.min() >= 2.0 and v.max() < 4.0


def test_to_pandas_and_the_figure():
    pd = pytest.importorskip("pandas")
    r = stinv.sweep(CART_POLE, TRAJ, plant={"m_p": [0.09, 0.11]})
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == ["index", "m_p", *METRICS, "status", "message"]
    assert list(df["status"]) == ["ok", "ok"] and list(df["message"]) == ["", ""]
    np.testing.assert_array_equal(df["max_abs_error"].to_numpy(), r.max_abs_error)
    pytest.importorskip("matplotlib")
    fig = stinv.plot.sweep(r, parameter="m_p")
    assert fig.axes[0].get_xlabel() == "m_p"
    mc = stinv.sweep(CART_POLE, TRAJ, plant={"m_p": stinv.Normal(0.1, 0.005)}, samples=6, seed=1)
    fig = stinv.plot.sweep(mc)
    assert "count" in fig.axes[0].get_ylabel()
    with pytest.raises(ValueError, match="'k9'"):
        stinv.plot.sweep(r, parameter="k9")


def test_bad_input_is_named_before_any_run():
    with pytest.raises(stinv.OptionError, match=r"normal\(0.1, -1\)"):
        stinv.sweep(CART_POLE, TRAJ, plant={"m_p": stinv.Normal(0.1, -1.0)}, samples=3)
    with pytest.raises(stinv.OptionError, match=r"uniform\(0.6, 0.4\)"):
        stinv.sweep(CART_POLE, TRAJ, plant={"l": stinv.Uniform(0.6, 0.4)}, samples=3)
    with pytest.raises(stinv.OptionError, match="samples = 0"):
        stinv.sweep(CART_POLE, TRAJ, plant={"l": stinv.Uniform(0.4, 0.6)}, samples=0)
    with pytest.raises(stinv.OptionError, match="'m_p' has an empty list"):
        stinv.sweep(CART_POLE, TRAJ, plant={"m_p": []})
    with pytest.raises(stinv.OptionError, match="1000000000 variants"):
        stinv.sweep(CART_POLE, TRAJ, plant={"m_p": range(1000), "l": range(1000), "g": range(1000)})
    calls = []
    with pytest.raises(stinv.ParameterError, match="k9"):
        stinv.sweep(CART_POLE, TRAJ, plant={"k9": [1.0]}, progress=lambda d, t: calls.append(d))
    assert calls == []
    with pytest.raises(stinv.ParameterError, match="'k' is not a parameter of the linear plant"):
        stinv.sweep(stinv.LinearSystem.from_tf([1.0], [1.0, 1.0]), TRAJ, plant={"k": [1.0]})
    with pytest.raises(TypeError, match="unexpected keyword argument 'bogus'"):
        stinv.sweep(CART_POLE, TRAJ, plant={"m_p": [0.1]}, bogus=1)
    with pytest.raises(TypeError, match="must be a real number"):
        stinv.Normal("0.1", 0.01)


def test_a_failed_variant_is_a_row_and_the_others_are_untouched(tmp_path):
    # A negative pole mass, which the cart-pole refuses by name, in the middle of the grid.
    r = stinv.sweep(CART_POLE, TRAJ, plant={"m_p": [0.09, -0.05, 0.11]})
    clean = stinv.sweep(CART_POLE, TRAJ, plant={"m_p": [0.09, 0.11]})
    assert list(r.status) == ["ok", "failed", "ok"]
    assert r.message[0] == r.message[2] == ""
    assert "variant 1" in r.message[1] and "m_p = -0.05" in r.message[1]
    for name in METRICS[:-1]:
        assert math.isnan(r[name][1]), name
        np.testing.assert_array_equal(r[name][[0, 2]], clean[name])
    assert not r.diverged[1]
    assert "1 failed" in repr(r)
    # The command line's CSV has the same rows, status and message.
    exe = ROOT / "target" / "release" / "stinv"
    if not exe.exists():
        pytest.skip("the stinv binary is not built (cargo build --release)")
    cfg = tmp_path / "c.toml"
    cfg.write_text(TOML)
    out = tmp_path / "sweep.csv"
    subprocess.run([str(exe), "sweep", "--config", str(cfg), "--param", "m_p=0.09,-0.05,0.11", "--out", str(out)],
                   check=True, capture_output=True)
    with open(out, newline="") as f:
        rows = list(csv.DictReader(f))
    assert [row["status"] for row in rows] == list(r.status)
    assert [row["message"] for row in rows] == list(r.message)
    for k, row in enumerate(rows):
        for name in METRICS[:-1]:
            got, want = float(row[name]), r[name][k]
            assert got == want or (math.isnan(got) and math.isnan(want)), name
    # The histogram of a Monte Carlo run leaves the failed variants out.
    pytest.importorskip("matplotlib")
    mc = stinv.sweep(CART_POLE, TRAJ, plant={"m_p": stinv.Normal(0.0, 0.05)}, samples=6, seed=1)
    assert "failed" in set(mc.status) and "ok" in set(mc.status)
    assert "failed" in stinv.plot.sweep(mc)._suptitle.get_text()


def test_the_figure_marks_the_failed_variants():
    # A failed variant has no metric to draw: a red cross at its parameter value on the axis,
    # counted in the legend and the title; the others are drawn as before.
    pytest.importorskip("matplotlib")
    r = stinv.sweep(CART_POLE, TRAJ, plant={"m_p": [0.09, -0.05, 0.11, -0.02]})
    assert list(r.status) == ["ok", "failed", "ok", "failed"]
    fig = stinv.plot.sweep(r, parameter="m_p")
    ax = fig.axes[0]
    lines = {line.get_label(): line for line in ax.get_lines()}
    crosses = lines["failed (2)"]
    np.testing.assert_array_equal(np.sort(crosses.get_xdata()), [-0.05, -0.02])
    assert crosses.get_color() == "red" and crosses.get_marker() == "x"
    drawn = next(line for label, line in lines.items() if not label.startswith("failed"))
    np.testing.assert_array_equal(drawn.get_xdata(), [0.09, 0.11])
    np.testing.assert_array_equal(drawn.get_ydata(), r["max_abs_error"][[0, 2]])
    assert "failed (2)" in [t.get_text() for t in ax.get_legend().get_texts()]
    assert "(2 failed)" in fig._suptitle.get_text()


def test_a_gain_mismatch_of_a_linear_plant_scales_the_output():
    # Open loop, the plant k G fed the inverse of G: y = k y_d, so max |e| = |1 - k| max |y_d|.
    g = stinv.LinearSystem.from_tf([-1.0, 1.0], [1.0, 6.0, 11.0, 6.0])
    move = stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0)
    ks = [0.9, 1.0, 1.2]
    r = stinv.sweep(g, move, plant={"gain": ks}, gains=[0.0, 0.0, 0.0], solver_options={"tail_tol": 1e-10},
                    rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(r.max_abs_error, np.abs(1.0 - np.array(ks)), atol=1e-8)
    assert list(r.status) == ["ok"] * 3
    # A coefficient of A (the realisation's), the feedback on: the nominal entry tracks best.
    a = float(g.A[2][2])
    r = stinv.sweep(g, move, plant={"A[2][2]": [a - 0.5, a, a + 0.5]})
    assert r.max_abs_error[1] < min(r.max_abs_error[0], r.max_abs_error[2])


def test_a_discrete_plant_is_swept_sample_by_sample():
    # G(z) = (z - 1.5) / ((z - 0.5)(z - 0.8)), dt = 0.01: an output gain k leaves e = (1 - k) y_d
    # at every sample (the states follow the model's), so max |e| = |1 - k| max |y_d| = |1 - k|.
    g = stinv.LinearSystem.from_tf([1.0, -1.5], [1.0, -1.3, 0.4], dt=0.01)
    move = stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0)
    ks = [0.9, 1.0, 1.2]
    r = stinv.sweep(g, move, plant={"gain": ks}, solver_options={"tail_tol": 1e-12})
    np.testing.assert_allclose(r.max_abs_error, np.abs(1.0 - np.array(ks)), atol=1e-9)
    assert list(r.status) == ["ok"] * 3
    assert np.isnan(r.max_internal).all()


def test_dask_gives_the_same_rows_bit_for_bit():
    distributed = pytest.importorskip("distributed")
    plant = {"m_p": stinv.Normal(0.1, 0.005), "l": stinv.Uniform(0.48, 0.52)}
    local = stinv.sweep(CART_POLE, TRAJ, plant=plant, samples=7, seed=2)
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            remote = stinv.sweep(CART_POLE, TRAJ, plant=plant, samples=7, seed=2, client=client, chunk_size=3)
            # A failed variant (a negative mass) is the same row on the cluster.
            grid = {"m_p": [0.09, -0.05, 0.11]}
            failed = stinv.sweep(CART_POLE, TRAJ, plant=grid, client=client, chunk_size=2)
    here = stinv.sweep(CART_POLE, TRAJ, plant=grid)
    assert list(failed.status) == list(here.status) == ["ok", "failed", "ok"]
    np.testing.assert_array_equal(failed.message, here.message)
    np.testing.assert_array_equal(failed.max_abs_error, here.max_abs_error)  # NaN equals NaN here
    np.testing.assert_array_equal(remote.index, local.index)
    np.testing.assert_array_equal(remote.values, local.values)
    for name in METRICS:
        np.testing.assert_array_equal(getattr(remote, name), getattr(local, name))
    np.testing.assert_array_equal(remote.status, local.status)
    np.testing.assert_array_equal(remote.message, local.message)


def test_mechanical_systems_and_the_robot_are_swept_like_simulate():
    m = stinv.MechanicalSystem(
        q=["x", "theta"],
        dq=["dx", "dtheta"],
        mass=[["m_c + m_p", "m_p*l*cos(theta)"], ["m_p*l*cos(theta)", "m_p*l^2"]],
        forces=["-m_p*l*sin(theta)*dtheta^2", "-m_p*g*l*sin(theta)"],
        input=[1, 0],
        output="x",
        parameters={"m_c": 1.0, "m_p": 0.1, "l": 0.5, "g": 9.81},
    )
    r = stinv.sweep(m, TRAJ, plant={"m_p": [0.12]})
    assert r.max_abs_error[0] == pytest.approx(stinv.simulate(m, trajectory=TRAJ, plant={"m_p": 0.12}).max_abs_error, rel=1e-9)
    with pytest.raises(stinv.ParameterError, match="'k9' is not a parameter"):
        stinv.sweep(m, TRAJ, plant={"k9": [1.0]})
    # The paper's robot (the default system), a stiffer platform spring k3.
    robot = stinv.sweep(plant={"k3": [8.4]}, integrator="rodas4")
    truth = stinv.simulate(plant={"k3": 8.4}, integrator="rodas4")
    assert robot.max_abs_error[0] == pytest.approx(truth.max_abs_error, rel=1e-9)
    assert robot.u_max[0] == pytest.approx(truth.u_max, rel=1e-9)
