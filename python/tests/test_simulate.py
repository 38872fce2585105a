"""Closed-loop simulation from Python: the paper's relations, agreement with the CLI, errors."""

from __future__ import annotations

import json
import os
import pathlib
import pickle
import subprocess

import numpy as np
import pytest

import stinv

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _cli() -> pathlib.Path | None:
    env = os.environ.get("STINV_BIN")
    if env:
        return pathlib.Path(env)
    for profile in ("release", "debug"):
        p = ROOT / "target" / profile / "stinv"
        if p.exists():
            return p
    return None


def test_controllers_rank_as_in_the_paper():
    si = stinv.simulate(controller="stable-inversion")
    pd = stinv.simulate(controller="pd")
    io = stinv.simulate(controller="io-linearization")
    ci = stinv.simulate(controller="causal-inversion")
    assert si.max_abs_error < 1e-2
    assert pd.max_abs_error > 10 * si.max_abs_error
    assert 0 < io.max_abs_error < pd.max_abs_error
    assert not (si.diverged or pd.diverged or io.diverged)
    assert ci.diverged and 0.5 < ci.diverged_at < 3.0
    assert si.t.shape == si.y.shape == si.u.shape and si.x.shape == (len(si.t), 10)
    np.testing.assert_allclose(si.error, si.y - si.y_d)
    # y is theta_l - theta_p of the state.
    np.testing.assert_allclose(si.y, si.x[:, 2] - si.x[:, 4], atol=1e-15)


def test_metrics_agree_with_the_cli():
    cli = _cli()
    if cli is None:
        pytest.skip("the stinv binary is not built (cargo build --release -p stinv-cli)")
    for controller in ("stable-inversion", "io-linearization"):
        out = subprocess.run(
            [str(cli), "simulate", "--controller", controller, "--json"], check=True, capture_output=True, text=True
        ).stdout
        c = json.loads(out)
        py = stinv.simulate(controller=controller)
        for key in ("max_abs_error", "rms_error", "final_abs_error", "u_max"):
            assert py.metrics[key] == pytest.approx(c[key], rel=1e-12, abs=1e-15), key
        assert py.diverged == c["diverged"]
    # The integrator flags reach the same runs.
    out = subprocess.run(
        [str(cli), "simulate", "--integrator", "rodas4", "--json"], check=True, capture_output=True, text=True
    ).stdout
    c = json.loads(out)
    py = stinv.simulate(integrator="rodas4")
    assert (c["integrator"], c["rtol"], c["atol"]) == ("rodas4", py.rtol, py.atol)
    assert c["steps"] == py.steps and py.max_abs_error == pytest.approx(c["max_abs_error"], rel=1e-12)
    out = subprocess.run(
        [str(cli), "invert", "--integrator", "rk45", "--json", "-q"], check=True, capture_output=True, text=True
    ).stdout
    c = json.loads(out)
    py_inv = stinv.stable_inverse(integrator="rk45", dt=0.01)
    assert c["integrator"] == py_inv.integrator == "rk45" and c["rhs_evals"] == py_inv.rhs_evals


def test_feedforward_only_from_the_desired_state_replays_y_d():
    inv = stinv.stable_inverse(dt=0.01)
    x0 = inv.evaluate(0.0).x
    sim = stinv.simulate(ap=0.0, ad=0.0, t_start=0.0, x0=x0, rtol=1e-12, atol=1e-14)
    assert sim.max_abs_error < 1e-8


def test_model_mismatch_and_errors():
    nominal = stinv.simulate().max_abs_error
    off = stinv.simulate(plant=stinv.Parameters(k3=8.4))
    assert not off.diverged and nominal <= off.max_abs_error < 0.1
    with pytest.raises(stinv.OptionError, match="lqr"):
        stinv.simulate(controller="lqr")
    with pytest.raises(stinv.ParameterError):
        stinv.simulate(plant={"M": -1.0})
    with pytest.raises(stinv.StinvError, match="t_end"):
        stinv.simulate(t_end=0.1)
    with pytest.raises(stinv.OptionError):
        stinv.simulate(controller="io-linearization", poles=(-1.0, -2.0))  # relative degree 3
    # Beyond the inverse's window the feedforward follows its tails: no error.
    late = stinv.simulate(t_end=5.0, integrator="rodas4")
    assert not late.diverged and late.final_abs_error < 1e-3
    with pytest.raises(stinv.StinvError):
        stinv.simulate(x0=[float("nan")] * 10)


def test_simulation_pickles():
    sim = stinv.simulate(controller="pd", dt=0.01)
    back = pickle.loads(pickle.dumps(sim))
    np.testing.assert_array_equal(back.y, sim.y)
    assert back.max_abs_error == sim.max_abs_error


def test_reproduce_and_module_main(tmp_path):
    s = stinv.reproduce(str(tmp_path / "a"), no_figures=True)
    assert [r["controller"] for r in s["controllers"]][:4] == list(stinv.CONTROLLERS)
    assert (tmp_path / "a" / "table2.md").read_text().count("stable") >= 3
    from stinv.__main__ import main

    assert main(["--out-dir", str(tmp_path / "b"), "--no-figures"]) == 0
    assert json.loads((tmp_path / "b" / "summary.json").read_text())["inversions"][0]["method"] == "exact"


def test_plant_mapping_overrides_the_model_and_bad_method_is_an_option_error():
    base = stinv.Parameters(k1=3000.0, variant="lagrangian")
    via_mapping = stinv.simulate(base, "pd", plant={"k3": 8.4}, dt=0.01)
    explicit = stinv.simulate(base, "pd", plant=stinv.Parameters(k1=3000.0, k3=8.4, variant="lagrangian"), dt=0.01)
    assert via_mapping.max_abs_error == explicit.max_abs_error
    with pytest.raises(stinv.OptionError, match="foo"):
        stinv.simulate(method="foo")


def test_rodas4_reproduces_the_rk45_closed_loop():
    rk = stinv.simulate(controller="stable-inversion")
    ro = stinv.simulate(controller="stable-inversion", integrator="rodas4")
    assert ro.t.shape == rk.t.shape
    # Two integrators on the same stiff loop: y agrees far below the tracking error (1.8e-3).
    assert np.max(np.abs(ro.y - rk.y)) < 1e-6
    assert abs(ro.max_abs_error - rk.max_abs_error) < 1e-7
    # ... with a small fraction of the work.
    assert ro.steps * 20 < rk.steps
    assert (rk.integrator, rk.rtol, rk.atol) == ("rk45", 1e-8, 1e-10)
    assert (ro.integrator, ro.rtol, ro.atol) == ("rodas4", 1e-5, 1e-7)
    # rtol alone tightens atol with it (the default ratio, 1/100).
    tight = stinv.simulate(controller="stable-inversion", integrator="rodas4", rtol=1e-6)
    assert tight.rtol == 1e-6 and tight.atol == pytest.approx(1e-8, rel=1e-12)
    assert np.max(np.abs(tight.y - rk.y)) < np.max(np.abs(ro.y - rk.y))


def test_unknown_integrator_is_an_option_error_naming_it():
    with pytest.raises(stinv.OptionError) as info:
        stinv.simulate(integrator="euler")
    assert info.value.name == "integrator" and info.value.value == "euler"
    assert "euler" in str(info.value)


def test_ctrl_c_stops_a_long_closed_loop_run():
    # io-linearization with error poles at -1e6 holds RK45 to tiny steps: uninterrupted, the
    # run ends at max_steps after seconds of CPU. An interrupt raised once the run has used
    # 50 ms of this process's CPU time (ITIMER_VIRTUAL counts the run's own work, not the wall
    # clock: a loaded machine delays it as much as the run) must surface as KeyboardInterrupt,
    # not as the run's own end. (A 0.2 s wall-clock timer raced the run under load.)
    import signal

    if not hasattr(signal, "setitimer"):
        pytest.skip("no interval timers on this platform")

    def interrupt(signum, frame):
        signal.default_int_handler(signal.SIGINT, frame)

    previous = signal.signal(signal.SIGVTALRM, interrupt)
    signal.setitimer(signal.ITIMER_VIRTUAL, 0.05)
    try:
        with pytest.raises(KeyboardInterrupt):
            stinv.simulate(controller="io-linearization", poles=[-1e6] * 3)
    finally:
        signal.setitimer(signal.ITIMER_VIRTUAL, 0.0)
        signal.signal(signal.SIGVTALRM, previous)
