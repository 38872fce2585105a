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


# -- one extension class per system, built once ---------------------------------------------

CART_POLE_TABLE = {"kind": "cart-pole", "parameters": {"m_c": 1.0, "m_p": 0.1, "l": 0.5, "g": 9.81}}


def test_every_continuous_system_holds_one_core_system_built_once():
    linear = stinv.LinearSystem.from_tf([-1, 1], [1, 6, 11, 6])
    cp = cart_pole()
    robot = stinv.Robot()
    table = stinv.as_system(CART_POLE_TABLE)
    for system, kind, n in ((robot, "robot", 10), (cp, "mechanical", 4), (table, "cart-pole", 4), (linear, "linear", 3)):
        held = system._system
        assert isinstance(held, _core.System)
        assert held is system._system, kind  # kept, not rebuilt
        assert (held.kind, held.nstates, held.relative_degree) == (kind, n, 2)
        assert tuple(held.state_names) == tuple(system.state_names)
    assert robot._system.variant == "printed" and cp._system.variant is None


def test_a_mechanical_table_is_compiled_once_for_every_use():
    table = stinv.as_system({"kind": "mechanical", **cart_pole().spec})
    before = _core.compilations()
    stinv.zero_dynamics(table)
    assert stinv.stable_inverse(table, MOVE, dt=0.01).converged
    assert not stinv.simulate(table, trajectory=MOVE, dt=0.01).diverged
    assert _core.compilations() == before + 1, "the table's plant is built once, on first use"


def test_the_robot_route_is_the_paper_case():
    # The robot as a System gives what the default call gives: Table 2 and the paper's inverse
    # (no system argument at all is the paper's case).
    a = stinv.stable_inverse(stinv.Robot(), padding=1.0, dt=0.01)
    b = stinv.stable_inverse(None, padding=1.0, dt=0.01)
    np.testing.assert_array_equal(a.u_d, b.u_d)
    assert a.system == stinv.Robot() and a.kind == "robot"
    sim = stinv.simulate(stinv.Robot(), controller="pd")
    assert sim.system == "robot" and (sim.t[0], sim.t[-1]) == (0.5, 3.0)  # the paper's run


def test_the_cart_pole_rhs_is_its_equations_of_motion():
    # M(q) q'' + f(q, dq) = B u, with M, f of the cart-pole written out here.
    m_c, m_p, l, g = 1.0, 0.1, 0.5, 9.81
    x = [0.2, 0.3, -0.4, 1.1]
    u = 0.7
    th, dth = x[1], x[3]
    mass = np.array([[m_c + m_p, m_p * l * np.cos(th)], [m_p * l * np.cos(th), m_p * l**2]])
    forces = np.array([-m_p * l * np.sin(th) * dth**2, -m_p * g * l * np.sin(th)])
    qdd = np.linalg.solve(mass, np.array([u, 0.0]) - forces)
    truth = np.concatenate([x[2:], qdd])
    for system in (cart_pole(), stinv.as_system(CART_POLE_TABLE)):
        np.testing.assert_allclose(system._system.rhs(x, u), truth, rtol=1e-13, atol=1e-14)


def test_bad_arguments_of_the_core_system_are_named():
    with pytest.raises(stinv.ParameterError, match="k3") as e:
        _core.System.robot({"k3": -1.0})
    assert e.value.name == "k3"
    with pytest.raises(stinv.OptionError, match="variant|sideways"):
        _core.System.robot(None, "sideways")
    with pytest.raises(stinv.OptionError) as e:
        _core.System.table({"kind": "linear", "num": [1.0], "den": [1.0, 0.5], "dt": 0.1})
    assert e.value.name == "dt"
    with pytest.raises(stinv.OptionError) as e:
        stinv.LinearSystem.from_tf([1.0], [1.0, 0.5], dt=0.1)._system
    assert e.value.name == "system"
    with pytest.raises(stinv.OptionError, match="x has 3 entries") as e:
        cart_pole()._system.rhs([0.0, 0.0, 0.0], 0.0)
    assert e.value.name == "x"
    with pytest.raises(TypeError, match="plant must be a stinv._core.System"):
        cart_pole()._system.simulate(MOVE._arg(), 3.0)
    with pytest.raises(stinv.ConfigError, match="nope"):
        _core.System.table({"kind": "cart-pole", "nope": 1})


def test_a_plant_of_another_kind_is_a_mismatch_error():
    with pytest.raises(stinv.StinvError, match="cart-pole|mechanical"):
        cart_pole()._system.simulate(MOVE._arg(), stinv.as_system(CART_POLE_TABLE)._system, None, None, {"dt": 0.01})


# -- one result class for the continuous inverses of every plant ----------------------------


def test_one_result_class_for_every_continuous_plant():
    assert stinv.SystemInverse is stinv.StableInverse is stinv.LinearInverse
    from stinv.linear import LinearInverse, SystemInverse

    assert LinearInverse is SystemInverse is stinv.StableInverse
    linear = stinv.LinearSystem.from_tf([-1, 1], [1, 6, 11, 6])
    results = {
        "robot": stinv.stable_inverse(stinv.Robot(), dt=0.01),
        "mechanical": stinv.stable_inverse(cart_pole(), MOVE, dt=0.01),
        "cart-pole": stinv.stable_inverse(CART_POLE_TABLE, MOVE, dt=0.01),
        "linear": stinv.stable_inverse(linear, MOVE, dt=0.01),
    }
    for kind, r in results.items():
        assert type(r) is stinv.StableInverse and r.kind == kind and r.converged
        assert r.x.shape == (len(r.t), len(r.state_names)) and r.w.shape == (len(r.t), len(r.internal_names))
        assert r.dy_d.shape == r.ddy_d.shape == r.t.shape
        assert r.integrator in ("rk45", "dop853", "none") and r.T.shape == (len(r.internal_names),) * 2
    # The linear plant's static input: 1 / G(0) = 6 per unit of output, at the end.
    assert results["linear"].u_d[-1] == pytest.approx(6.0 * 0.5, abs=1e-9)
    # The cart-pole at rest after the move: no force.
    assert abs(results["cart-pole"].u_d[-1]) < 1e-6
    # The two routes to the cart-pole (expressions, the built-in table) agree.
    np.testing.assert_allclose(results["mechanical"].u_d, results["cart-pole"].u_d, rtol=0, atol=1e-6)


def test_psi_and_parameters_are_the_robots_only():
    robot = stinv.stable_inverse(stinv.Robot(k3=9.5), dt=0.01)
    np.testing.assert_array_equal(robot.psi, robot.x[:, :5])
    np.testing.assert_array_equal(robot.dpsi, robot.x[:, 5:])
    assert robot.parameters == stinv.Parameters(k3=9.5)
    assert robot.evaluate(1.5).psi.shape == (5,)
    r = stinv.stable_inverse(cart_pole(), MOVE, dt=0.01)
    for name in ("psi", "dpsi", "parameters"):
        with pytest.raises(AttributeError, match=f"StableInverse.{name} is the robot's.*mechanical.*x, theta"):
            getattr(r, name)
    s = r.evaluate([1.0, 2.0])
    assert isinstance(s, stinv.LinearDesiredState) and s.x.shape == (2, 4)
    np.testing.assert_array_equal(r.state("theta"), r.x[:, 1])
    with pytest.raises(KeyError, match="theta_lr"):
        r.state("theta_lr")


def test_results_of_every_plant_pickle_and_evaluate_again():
    import pickle

    for system in (stinv.Robot(k3=9.5), cart_pole(), stinv.as_system(CART_POLE_TABLE)):
        traj = None if isinstance(system, stinv.Robot) else MOVE
        r = stinv.stable_inverse(system, traj, dt=0.05)
        back = pickle.loads(pickle.dumps(r))
        assert type(back.system) is type(system) and back.kind == r.kind
        np.testing.assert_array_equal(back.u_d, r.u_d)
        np.testing.assert_allclose(back.evaluate(r.t[7]).u_d, r.u_d[7], rtol=0, atol=1e-9)
