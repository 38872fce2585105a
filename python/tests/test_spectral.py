"""The spectral method (piecewise Chebyshev collocation) from Python, against truths that share
no code with it: the partial fractions of a python-control transfer function, the sympy
cart-pole against the built-in one by the exact method's sweeps, a closed form, and the
divergence error where its linearised iteration cannot contract."""

from __future__ import annotations

import numpy as np
import pytest

import stinv
from test_linear import SEPTIC, FakeTF, truth_issue_example
from test_mechanical import CART_POLE, MOVE, cart_pole_strings


def test_issue_example_by_partial_fractions():
    r = stinv.stable_inverse(FakeTF([-1.0, 1.0], [1.0, 6.0, 11.0, 6.0]), SEPTIC, method="spectral")
    assert r.method == "spectral" and r.converged
    t = np.linspace(-5.0, 8.0, 1301)
    assert np.max(np.abs(r.evaluate(t).u_d - truth_issue_example(t))) < 1e-8
    assert r.evaluate(np.array([8.0])).u_d[0] == pytest.approx(6.0, abs=1e-12)


def test_cart_pole_from_strings_matches_the_built_in_exact_inverse():
    strings = cart_pole_strings()
    exact = stinv.stable_inverse({"kind": "cart-pole"}, MOVE, rtol=1e-12, atol=1e-14, tol=1e-11)
    spectral = stinv.stable_inverse(strings, MOVE, method="spectral")
    assert spectral.rhs_evals < exact.rhs_evals / 5
    times = np.linspace(-4.0, 7.5, 2301)  # tails included
    a, b = spectral.evaluate(times), exact.evaluate(times)
    assert np.max(np.abs(a.u_d - b.u_d)) < 1e-10 * exact.u_max
    assert np.max(np.abs(a.x - b.x)) < 1e-10
    assert spectral.replay_max_error < 1e-10


def test_the_paper_case_by_collocation_matches_the_sweeps():
    spectral = stinv.stable_inverse(method="spectral", padding=1.0)
    exact = stinv.stable_inverse(padding=1.0)
    assert (spectral.integrator, exact.integrator) == ("none", "dop853")
    t = np.linspace(0.0, 3.0, 601)
    assert np.max(np.abs(spectral.evaluate(t).u_d - exact.evaluate(t).u_d)) < 1e-7
    assert spectral.replay_max_error < 1e-9 and spectral.rhs_evals < exact.rhs_evals


def test_a_plant_without_internal_states_is_its_closed_form():
    # m x'' + b x' + k x + c x^3 = u, y = x: u_d = m y'' + b y' + k y + c y^3.
    m, b, k, c = 2.0, 0.5, 3.0, 0.25
    system = stinv.MechanicalSystem(["x"], ["v"], [["m"]], ["b*v + k*x + c*x^3"], [1], "x", dict(m=m, b=b, k=k, c=c))
    traj = stinv.PolynomialTrajectory(1.0, 2.0, 0.0, 1.0, smoothness=4)
    r = stinv.stable_inverse(system, traj, dt=0.01, method="spectral")
    y, dy, ddy, _ = traj.evaluate(r.t)
    assert np.max(np.abs(r.u_d - (m * ddy + b * dy + k * y + c * y**3))) < 1e-10


def test_too_strong_a_nonlinearity_is_a_divergence_error_naming_the_exact_method():
    # A 20 m move in 1.5 s swings the rod far from upright: the exact method converges, the
    # spectral method's iteration on the linearisation does not.
    fast = stinv.SepticTrajectory(1.0, 2.5, start=0.0, height=20.0)
    assert stinv.stable_inverse({"kind": "cart-pole"}, fast, replay=False).converged
    with pytest.raises(stinv.DivergenceError, match="exact method") as info:
        stinv.stable_inverse({"kind": "cart-pole"}, fast, method="spectral", replay=False)
    assert info.value.iteration > 1


def test_closed_loop_with_the_spectral_inverse():
    a = stinv.simulate({"kind": "cart-pole"}, trajectory=MOVE, method="spectral")
    b = stinv.simulate({"kind": "cart-pole"}, trajectory=MOVE, method="exact")
    assert a.metrics["max_abs_error"] == pytest.approx(b.metrics["max_abs_error"], rel=1e-3, abs=1e-9)


def test_a_model_that_is_not_finite_is_an_integration_error_naming_the_time():
    # NaN while the cart is between 0.2 and 0.3 m (0 * sqrt(< 0)), finite at both rests.
    system = stinv.MechanicalSystem(
        ["x", "theta"],
        ["dx", "dtheta"],
        [["m_c + m_p", "m_p*l*cos(theta)"], ["m_p*l*cos(theta)", "m_p*l^2"]],
        ["-m_p*l*sin(theta)*dtheta^2", "-m_p*g*l*sin(theta) + 0*sqrt((x - 0.2)*(x - 0.3))"],
        [1, 0],
        "x",
        CART_POLE,
    )
    with pytest.raises(stinv.IntegrationError, match="collocation.*NaN|NaN.*collocation"):
        stinv.stable_inverse(system, MOVE, method="spectral")
