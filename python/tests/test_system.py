"""The system layer from Python: one system object, compiled once and reused by every function;
the paper's robot as a system (stinv.Robot); as_system as the one place a system argument is
read. Truths: the compile counter of the core, the table route (compiled from text by the
core) against the compiled-object route, and the robot's Table 2."""

from __future__ import annotations

import numpy as np
import pytest

import stinv
from stinv import _core

from test_mechanical import CART_POLE, MOVE
from test_mechanical import cart_pole_strings as cart_pole


def test_a_mechanical_system_is_compiled_once_for_every_use():
    cp = cart_pole()
    before = _core.compilations()
    stinv.zero_dynamics(cp)
    r = stinv.stable_inverse(cp, MOVE, dt=0.01)
    sim = stinv.simulate(cp, trajectory=MOVE, dt=0.01)
    assert r.converged and not sim.diverged
    assert _core.compilations() == before, "zero_dynamics, stable_inverse and simulate reuse the compiled plant"
    # A mismatched plant is one more plant: compiled once, not the model again.
    stinv.simulate(cp, trajectory=MOVE, dt=0.01, plant={"m_p": 0.12})
    assert _core.compilations() == before + 1


def test_the_compiled_route_runs_the_loop_of_the_table_route():
    cp = cart_pole()
    table = {"kind": "mechanical", **cp.spec}
    for kw in ({}, {"plant": {"m_p": 0.12}}, {"controller": "pd"}):
        a = stinv.simulate(cp, trajectory=MOVE, dt=0.01, **kw)
        b = stinv.simulate(table, trajectory=MOVE, dt=0.01, **kw)
        np.testing.assert_array_equal(a.t, b.t)
        np.testing.assert_allclose(a.y, b.y, rtol=0, atol=1e-12)
        np.testing.assert_allclose(a.u, b.u, rtol=0, atol=1e-9)
        assert a.system == b.system == "mechanical"


def test_a_heavier_pole_shows_as_a_tracking_error_that_grows_with_the_mismatch():
    cp = cart_pole()
    errors = [stinv.simulate(cp, trajectory=MOVE, dt=0.01, plant={"m_p": m}).max_abs_error for m in (0.1, 0.11, 0.13)]
    assert errors[0] < errors[1] < errors[2]


def test_an_unknown_plant_override_names_it():
    with pytest.raises(stinv.ConfigError, match="m_q"):
        stinv.simulate(cart_pole(), trajectory=MOVE, dt=0.01, plant={"m_q": 0.2})


def test_a_config_simulates_with_the_system_it_compiled():
    text = (
        '[system]\nkind = "mechanical"\nq = ["x", "theta"]\n'
        'mass = [["m_c + m_p", "m_p*l*cos(theta)"], ["m_p*l*cos(theta)", "m_p*l**2"]]\n'
        'forces = ["-m_p*l*sin(theta)*dtheta**2", "-m_p*g*l*sin(theta)"]\n'
        'input = [1, 0]\noutput = "x"\n'
        "parameters = { m_c = 1.0, m_p = 0.1, l = 0.5, g = 9.81 }\n"
        '[trajectory]\nkind = "septic"\nt0 = 1.0\ntf = 2.5\nheight = 0.5\n'
        "[simulation]\ndt = 0.01\n"
    )
    cfg = stinv.parse_config(text)
    before = _core.compilations()
    sim = cfg.simulate()
    assert _core.compilations() == before
    truth = stinv.simulate(cart_pole(), trajectory=MOVE, dt=0.01)
    assert CART_POLE["m_p"] == 0.1  # the configuration's values
    np.testing.assert_allclose(sim.y, truth.y, rtol=0, atol=1e-12)


def test_the_robot_is_a_system_and_parameters_stand_for_it():
    robot = stinv.Robot(k3=9.5)
    assert isinstance(robot, stinv.Parameters)
    assert (robot.nstates, robot.ninputs, robot.noutputs, robot.relative_degree) == (10, 1, 1, 2)
    assert stinv.as_system() == stinv.Robot()
    assert stinv.as_system(stinv.Parameters(k3=9.5)) == robot
    assert stinv.as_system({"k3": 9.5}) == robot
    assert stinv.as_system({"kind": "robot", "parameters": {"k3": 9.5}}) == robot
    # Table 2 of the robot object, as of the default call.
    zd = stinv.zero_dynamics(stinv.Robot())
    assert sorted(np.round(zd.eigenvalues.real, 2)) == sorted(np.round(stinv.zero_dynamics().eigenvalues.real, 2))
    assert zd.n_unstable == 2
    assert np.isclose(max(zd.eigenvalues.real), 6.12, atol=5e-3)
    r = stinv.stable_inverse(stinv.Robot(), dt=0.01)
    assert r.converged and r.psi.shape[1] == 5
    assert r.parameters == stinv.Parameters()


def test_as_system_names_a_bad_argument():
    with pytest.raises(TypeError, match="params must be"):
        stinv.stable_inverse(3.0)
    with pytest.raises(TypeError, match="system must be"):
        stinv.as_system(object())


def test_the_spectral_method_has_no_integrator_in_its_report():
    r = stinv.stable_inverse(cart_pole(), MOVE, method="spectral", dt=0.01)
    assert r.integrator == "none"
