"""Mechanical plants from expressions (strings, numbers, sympy) against independent truths:
the built-in cart-pole and robot, hand-derived zero dynamics, closed-form inverses, and the
errors a user's mistakes must give."""

from __future__ import annotations

import pickle
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import stinv

sp = pytest.importorskip("sympy")
from sympy.physics.mechanics import (  # noqa: E402
    KanesMethod,
    LagrangesMethod,
    Lagrangian,
    Particle,
    Point,
    ReferenceFrame,
    dynamicsymbols,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
CART_POLE = {"m_c": 1.0, "m_p": 0.1, "l": 0.5, "g": 9.81}
MOVE = stinv.SepticTrajectory(1.0, 2.5, start=0.0, height=0.5)


def cart_pole_strings(**overrides):
    params = {**CART_POLE, **overrides}
    return stinv.MechanicalSystem(
        q=["x", "theta"],
        dq=["dx", "dtheta"],
        mass=[["m_c + m_p", "m_p*l*cos(theta)"], ["m_p*l*cos(theta)", "m_p*l**2"]],
        forces=["-m_p*l*sin(theta)*dtheta**2", "-m_p*g*l*sin(theta)"],
        input=[1, 0],
        output="x",
        parameters=params,
    )


def cart_pole_frames():
    x, theta = dynamicsymbols("x theta")
    F = sp.Symbol("F")
    m_c, m_p, l, g = sp.symbols("m_c m_p l g")
    N = ReferenceFrame("N")
    O = Point("O")
    O.set_vel(N, 0)
    C = O.locatenew("C", x * N.x)
    C.set_vel(N, x.diff() * N.x)
    P = C.locatenew("P", l * sp.sin(theta) * N.x + l * sp.cos(theta) * N.y)
    P.set_vel(N, P.pos_from(O).dt(N))
    cart, bob = Particle("cart", C, m_c), Particle("bob", P, m_p)
    params = {m_c: 1.0, m_p: 0.1, l: 0.5, g: 9.81}
    return x, theta, F, (m_c, m_p, l, g), N, C, P, cart, bob, params


def cart_pole_lagrange():
    x, theta, F, (m_c, m_p, l, g), N, C, P, cart, bob, params = cart_pole_frames()
    bob.potential_energy = m_p * g * l * sp.cos(theta)
    lm = LagrangesMethod(Lagrangian(N, cart, bob), [x, theta], forcelist=[(C, F * N.x)], frame=N)
    lm.form_lagranges_equations()
    return stinv.MechanicalSystem.from_sympy(lm, input=F, output=x, parameters=params)


def cart_pole_kane():
    x, theta, F, (m_c, m_p, l, g), N, C, P, cart, bob, params = cart_pole_frames()
    u1, u2 = dynamicsymbols("u1 u2")
    C.set_vel(N, u1 * N.x)
    P.set_vel(N, u1 * N.x + l * u2 * (sp.cos(theta) * N.x - sp.sin(theta) * N.y))
    km = KanesMethod(N, q_ind=[x, theta], u_ind=[u1, u2], kd_eqs=[x.diff() - u1, theta.diff() - u2])
    km.kanes_equations([cart, bob], [(C, F * N.x), (P, -m_p * g * N.y)])
    return stinv.MechanicalSystem.from_sympy(km, input=F, output=x, parameters=params)


def inverse_gap(a, b, times):
    ea, eb = a.evaluate(times), b.evaluate(times)
    return float(np.max(np.abs(ea.u_d - eb.u_d))), float(np.max(np.abs(ea.x - eb.x)))


def test_sympy_cart_pole_equals_the_built_in_one_to_1e_10():
    built_in = stinv.stable_inverse({"kind": "cart-pole"}, MOVE)
    times = np.linspace(built_in.t_start, built_in.t_end, 3001)
    for make in (cart_pole_lagrange, cart_pole_kane, cart_pole_strings):
        system = make()
        assert system.state_names == ("x", "theta", "dx", "dtheta")
        r = stinv.stable_inverse(system, MOVE)
        assert isinstance(r, stinv.SystemInverse) and r.converged
        du, dx = inverse_gap(r, built_in, times)
        assert du < 1e-10 and dx < 1e-10, (make.__name__, du, dx)
    assert built_in.u_max > 1.0


def test_zero_dynamics_are_the_inverted_pendulum():
    zd = stinv.zero_dynamics(cart_pole_lagrange())
    assert isinstance(zd, stinv.SystemZeroDynamics)
    assert zd.n_stable == 1 and zd.n_unstable == 1 and not zd.minimum_phase
    assert np.allclose(sorted(zd.eigenvalues.real), [-np.sqrt(9.81 / 0.5), np.sqrt(9.81 / 0.5)], atol=1e-10)
    assert zd.relative_degree == 2 and zd.decoupling == pytest.approx(1.0)  # 1 / (m_c + m_p sin^2 0)
    assert zd.internal_names == ("theta", "dtheta")


def test_the_robot_from_strings_matches_the_built_in_robot_to_1e_8():
    table = tomllib.loads((EXAMPLES / "robot_text.toml").read_text())["system"]
    fields = {k: table[k] for k in ("q", "dq", "mass", "forces", "input", "output", "parameters")}
    robot = stinv.MechanicalSystem(**fields)
    r = stinv.stable_inverse(robot)  # the paper's trajectory
    built_in = stinv.stable_inverse()
    times = np.linspace(built_in.t_start, built_in.t_end, 2001)
    du, dx = inverse_gap(r, built_in, times)
    assert du < 1e-8 and dx < 1e-8, (du, dx)
    zd = stinv.zero_dynamics(robot)
    table2 = stinv.zero_dynamics().eigenvalues
    assert np.allclose(np.sort_complex(zd.eigenvalues), np.sort_complex(table2), atol=1e-7)


def test_a_one_coordinate_plant_is_inverted_in_closed_form():
    # m x'' + b x' + k x + c x^3 = u, y = x: u_d = m y'' + b y' + k y + c y^3.
    m, b, k, c = 2.0, 0.5, 3.0, 0.25
    system = stinv.MechanicalSystem(["x"], ["v"], [["m"]], ["b*v + k*x + c*x^3"], [1], "x", dict(m=m, b=b, k=k, c=c))
    traj = stinv.PolynomialTrajectory(1.0, 2.0, 0.0, 1.0, smoothness=4)
    r = stinv.stable_inverse(system, traj, dt=0.01)
    y, dy, ddy, _ = traj.evaluate(r.t)
    assert np.max(np.abs(r.u_d - (m * ddy + b * dy + k * y + c * y**3))) < 1e-10


def test_no_python_call_happens_per_evaluation():
    system = cart_pole_strings()
    calls = 0

    def count(frame, event, arg):
        nonlocal calls
        if event in ("call", "c_call"):
            calls += 1

    sys.setprofile(count)
    try:
        r = stinv.stable_inverse(system, MOVE, dt=0.05)
    finally:
        sys.setprofile(None)
    assert r.rhs_evals > 5000
    assert calls < 200, calls  # the wrapper's own calls, none per right-hand side


def test_rhs_matches_the_hand_written_cart_pole_and_sympy():
    a, b = cart_pole_strings(), cart_pole_lagrange()
    for x in ([0.0, 0.1, 0.2, -0.3], [0.5, -1.0, 0.0, 2.0]):
        th, dth = x[1], x[3]
        m_c, m_p, l, g = CART_POLE.values()
        M = np.array([[m_c + m_p, m_p * l * np.cos(th)], [m_p * l * np.cos(th), m_p * l**2]])
        f = np.array([-m_p * l * np.sin(th) * dth**2, -m_p * g * l * np.sin(th)])
        acc = np.linalg.solve(M, np.array([0.7, 0.0]) - f)
        want = np.concatenate([x[2:], acc])
        assert np.allclose(a.rhs(x, 0.7), want, atol=1e-13)
        assert np.allclose(b.rhs(x, 0.7), want, atol=1e-13)


def test_simulate_closes_the_loop_and_model_mismatch_shows():
    system = cart_pole_strings()
    nominal = stinv.simulate(system, trajectory=MOVE)
    assert nominal.system == "mechanical" and nominal.state_names == system.state_names
    assert nominal.max_abs_error < 1e-5 and not nominal.diverged
    heavier = stinv.simulate(system, trajectory=MOVE, plant={"m_p": 0.12})
    assert nominal.max_abs_error < heavier.max_abs_error < 0.1
    pd = stinv.simulate(system, controller="pd", trajectory=MOVE)
    assert pd.max_abs_error > 100 * nominal.max_abs_error
    with pytest.raises(stinv.OptionError, match="robot only"):
        stinv.simulate(system, trajectory=MOVE, ap=1.0)
    with pytest.raises(stinv.ConfigError, match="not a parameter"):
        stinv.simulate(system, trajectory=MOVE, plant={"M": 1.0})


def test_mistakes_are_parameter_errors_that_say_where():
    with pytest.raises(stinv.ParameterError) as e:
        cart_pole_strings().__class__(["x"], ["dx"], [["m*"]], ["0"], [1], "x", {"m": 1.0})
    assert (e.value.name, e.value.expression, e.value.position) == ("mass[0][0]", "m*", 2)
    with pytest.raises(stinv.ParameterError, match="unknown symbol 'L'") as e:
        stinv.MechanicalSystem(["x"], ["dx"], [["L"]], ["0"], [1], "x", {"m": 1.0})
    assert e.value.symbol == "L" and e.value.name == "mass[0][0]"
    with pytest.raises(stinv.ParameterError, match="not linear in q"):
        stinv.MechanicalSystem(["x", "th"], ["dx", "dth"], [[1, 0], [0, 1]], [0, "sin(th)"], [1, 0], "x + sin(th)")
    with pytest.raises(stinv.ParameterError, match="mass matrix is singular"):
        stinv.MechanicalSystem(["x", "th"], ["dx", "dth"], [[1, 0], [0, "sin(th)^2"]], [0, "th"], [1, 0], "x")
    with pytest.raises(stinv.ParameterError, match="relative degree 2"):
        stinv.MechanicalSystem(["x", "th"], ["dx", "dth"], [[1, 0], [0, 1]], ["x", "th"], [0, 1], "x")
    with pytest.raises(stinv.ParameterError, match="not finite"):
        cart_pole_strings(l=float("nan"))
    with pytest.raises(stinv.ParameterError, match="not affine"):
        x = dynamicsymbols("x")
        F = sp.Symbol("F")
        lm = LagrangesMethod(x.diff() ** 2 / 2, [x], forcelist=[], frame=None) if False else None
        del lm
        # A hand-made Lagrange-like object: M x'' = F^2.
        class Fake:
            q = sp.Matrix([x])
            mass_matrix = sp.Matrix([[1]])
            forcing = sp.Matrix([F**2])

        stinv.MechanicalSystem.from_sympy(Fake(), input=F, output=x)
    with pytest.raises(TypeError, match="sequence"):
        stinv.MechanicalSystem("x", ["dx"], [[1]], [0], [1], "x")
    with pytest.raises(TypeError, match="expected a number"):
        stinv.MechanicalSystem(["x"], ["dx"], [[object()]], [0], [1], "x")


def test_systems_pickle_and_print_as_toml():
    system = cart_pole_lagrange()
    back = pickle.loads(pickle.dumps(system))
    assert back.spec == system.spec
    text = system.to_toml()
    cfg = stinv.parse_config(text + '[trajectory]\nkind = "septic"\nt0 = 1.0\ntf = 2.5\nheight = 0.5\n')
    assert cfg is not None
    a = stinv.stable_inverse(system, MOVE, dt=0.01)
    b = stinv.stable_inverse(back, MOVE, dt=0.01)
    assert np.array_equal(a.u_d, b.u_d)


def test_noisy_samples_are_smoothed_and_inverted():
    rng = np.random.default_rng(7)
    t = np.linspace(1.0, 2.5, 151)
    truth = MOVE(t)
    noisy = truth + 1e-3 * rng.standard_normal(t.size)
    noisy[0], noisy[-1] = 0.0, 0.5
    raw = stinv.Trajectory.from_samples(t, noisy)
    smooth = stinv.Trajectory.from_samples(t, noisy, smoothing=1e4)
    fine = np.linspace(1.0, 2.5, 3001)
    err_raw = np.max(np.abs(raw.evaluate(fine).ddy - MOVE.evaluate(fine).ddy))
    err_smooth = np.max(np.abs(smooth.evaluate(fine).ddy - MOVE.evaluate(fine).ddy))
    assert err_smooth < err_raw / 5, (err_smooth, err_raw)
    r = stinv.stable_inverse(cart_pole_strings(), smooth, dt=0.01)
    assert r.converged and r.replay_max_error < 1e-8
    # tails: any time works
    assert np.isfinite(r.evaluate([-50.0, 100.0]).u_d).all()
    with pytest.raises(stinv.TrajectoryError, match="smoothing"):
        stinv.Trajectory.from_samples(t, noisy, smoothing=-1.0)
    with pytest.raises(stinv.TrajectoryError):
        stinv.Trajectory.from_samples(t[::-1], noisy)
    assert pickle.loads(pickle.dumps(smooth)) == smooth


def test_results_pickle_and_recompute_their_solution():
    r = stinv.stable_inverse(cart_pole_strings(), MOVE, dt=0.01)
    back = pickle.loads(pickle.dumps(r))
    assert np.array_equal(back.u_d, r.u_d)
    times = np.array([-3.0, 1.7, 9.0])
    assert np.allclose(back.evaluate(times).u_d, r.evaluate(times).u_d, atol=1e-14)
    lin = stinv.stable_inverse(stinv.LinearSystem.from_tf([-1, 1], [1, 6, 11, 6]), MOVE, dt=0.01)
    assert np.allclose(pickle.loads(pickle.dumps(lin)).evaluate(times).u_d, lin.evaluate(times).u_d, atol=1e-12)


def test_tables_go_wherever_a_system_goes():
    table = {"kind": "cart-pole", "parameters": {"m_p": 0.1}}
    zd = stinv.zero_dynamics(table)
    assert np.allclose(sorted(zd.eigenvalues.real), [-np.sqrt(9.81 / 0.5), np.sqrt(9.81 / 0.5)])
    sim = stinv.simulate(table, trajectory=MOVE)
    assert sim.system == "cart-pole" and sim.max_abs_error < 1e-5
    assert stinv.zero_dynamics({"kind": "robot"}).n_unstable == 2
    with pytest.raises(TypeError, match="paramters"):
        stinv.stable_inverse({"kind": "robot", "paramters": {"k3": 9.0}})


def test_default_rates_names_and_non_finite_entries():
    s = stinv.MechanicalSystem(["x", "th"], [], [[1, 0], [0, 1]], ["x", "th - x"], [1, 0], "x")
    assert s.dq == ("dx", "dth") and s.state_names == ("x", "th", "dx", "dth")
    for bad in (float("nan"), float("inf"), sp.oo, sp.nan):
        with pytest.raises(stinv.ParameterError) as e:
            stinv.MechanicalSystem(["x"], ["dx"], [[bad]], ["x"], [1], "x")
        assert e.value.name == "mass[0][0]"
    e = pytest.raises(stinv.ParameterError, stinv.MechanicalSystem, ["x"], ["dx"], [["1/(x-x)"]], ["x"], [1], "x")
    assert e.value.expression is None or isinstance(e.value.expression, str)
    with pytest.raises(stinv.ParameterError) as e:
        stinv.MechanicalSystem(["x", "th"], ["dx", "dth"], [[1, 0], [0, 1]], [0, "th"], [1, 0], "abs(x)")
    assert e.value.name == "output" and e.value.expression == "abs(x)" and e.value.position == 0


def test_unicode_parameters_print_as_valid_toml():
    s = stinv.MechanicalSystem(["x"], ["dx"], [["μ"]], ["x"], [1], "x", {"μ": 2.0})
    cfg = stinv.parse_config(s.to_toml())
    assert cfg.system.parameters == {"μ": 2.0}


def test_config_of_a_discrete_plant_inverts():
    cfg = stinv.load_config(EXAMPLES / "discrete.toml")
    r = cfg.stable_inverse()
    assert isinstance(r, stinv.DiscreteInverse)


def test_too_much_smoothing_is_refused():
    t = np.linspace(0.0, 1.0, 50)
    with pytest.raises(stinv.TrajectoryError, match="smoothing"):
        stinv.Trajectory.from_samples(t, t**2, smoothing=1e12)


def test_every_result_has_the_generic_names():
    robot = stinv.stable_inverse(dt=0.01)
    mech = stinv.stable_inverse(cart_pole_strings(), MOVE, dt=0.01)
    for r in (robot, mech):
        assert r.x.shape[1] == len(r.state_names) and r.w.shape[1] == len(r.internal_names)
        assert r.t.shape == r.y_d.shape == r.u_d.shape
        a, b = r.output_window
        # The round grid t = k dt covers the output window, its ends rounded out.
        assert r.t[0] <= a < r.t[0] + 0.01 and r.t[-1] - 0.01 < b <= r.t[-1]
    assert robot.state_names[:5] == ("x_p", "y_p", "theta_l", "theta_r", "theta_p")


def test_sympy_names_and_functions_are_translated():
    x, th = sp.symbols("x theta_{1}")
    m, k = sp.symbols("m_{c} k'")
    s = stinv.MechanicalSystem(
        q=[x, th], dq=sp.symbols("v w"),
        mass=[[m, 0], [0, 1]], forces=[k * x, th * sp.sec(th) ** 2 - th], input=[1, 0], output=x,
        parameters={m: 2.0, k: 3.0},
    )
    assert s.q == ("x", "theta_1") and set(s.parameters) == {"m_c", "k_"}
    # rhs: x'' = (u - k x) / m, theta'' = th - th sec^2(th)
    got = s.rhs([0.5, 0.3, 0.0, 0.0], 1.0)
    assert np.allclose(got, [0.0, 0.0, (1.0 - 1.5) / 2.0, 0.3 - 0.3 / np.cos(0.3) ** 2], atol=1e-14)
