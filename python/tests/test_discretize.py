"""LinearSystem.discretize (zero-order hold) against hand-derived transfer functions and
python-control's c2d (an independent implementation), and the preview inverse of a sampled
plant with a sampling zero outside the unit circle."""

import math

import numpy as np
import pytest

import stinv


def tf_at(sys, z):
    """C (z I - A)^{-1} B + D at a real z."""
    n = sys.nstates
    return float(sys.C @ np.linalg.solve(z * np.eye(n) - sys.A, sys.B) + sys.D)


POINTS = (-3.0, -0.5, 0.3, 2.0, 5.0)


def test_first_order_lag_and_double_integrator_by_hand():
    a, dt = 2.0, 0.1
    g = stinv.LinearSystem.from_tf([a], [1, a]).discretize(dt, method="zoh")
    assert g.is_discrete and g.dt == dt
    e = math.exp(-a * dt)
    for z in POINTS:
        assert tf_at(g, z) == pytest.approx((1 - e) / (z - e), rel=1e-12)
    g2 = stinv.LinearSystem.from_tf([1], [1, 0, 0]).discretize(0.2)
    for z in POINTS:
        assert tf_at(g2, z) == pytest.approx(0.02 * (z + 1) / (z - 1) ** 2, rel=1e-11)


def test_agrees_with_python_control_c2d():
    control = pytest.importorskip("control")
    num, den, dt = [-1, 1], [1, 10, 35, 50, 24], 0.05
    ours = stinv.LinearSystem.from_tf(num, den).discretize(dt)
    theirs = stinv.as_linear_system(control.c2d(control.tf(num, den), dt, "zoh"))
    assert theirs.dt == dt
    for z in POINTS:
        assert tf_at(ours, z) == pytest.approx(tf_at(theirs, z), rel=1e-10)
    np.testing.assert_allclose(ours.zeros(), theirs.zeros(), rtol=1e-8)


def test_a_sampled_plant_of_relative_degree_three_streams_through_the_preview_inverse():
    # 6/((s+1)(s+2)(s+3)) at 50 ms: sampling zeros near -3.46 (outside) and -0.25.
    g = stinv.LinearSystem.from_tf([6], [1, 6, 11, 6]).discretize(0.05)
    z = np.sort(np.abs(g.zeros()))
    assert z[0] < 1 < z[1]
    exact = stinv.stable_inverse(g, stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0))
    u = stinv.PreviewInverse(g, preview=stinv.PreviewInverse.preview_for_tolerance(g, 1e-12)).run(exact.y_d)
    assert np.max(np.abs(u - exact.u_d)) < 1e-8 * np.max(np.abs(exact.u_d))
    # The exact inverse, fed through the discrete plant from rest, gives y_d at every sample
    # (x[k+1] = A x + B u, y = C x + D u, stepped here by hand).
    x, y = np.zeros(3), []
    for uk in exact.u_d:
        y.append(g.C @ x + g.D * uk)
        x = g.A @ x + g.B * uk
    assert np.max(np.abs(np.array(y) - exact.y_d)) < 1e-8


def test_bad_arguments_raise_naming_the_value():
    g = stinv.LinearSystem.from_tf([1], [1, 1])
    for bad in (0.0, -0.1, math.nan, math.inf):
        with pytest.raises(stinv.ParameterError, match="dt = ") as e:
            g.discretize(bad)
        assert e.value.name == "dt"
    with pytest.raises(stinv.ParameterError, match="overflows"):
        stinv.LinearSystem.from_tf([1], [1, -1]).discretize(1e4)
    with pytest.raises(stinv.OptionError, match="'foh'") as e:
        g.discretize(0.1, method="foh")
    assert e.value.name == "method"
    with pytest.raises(stinv.OptionError, match="already discrete"):
        g.discretize(0.1).discretize(0.1)
    for bad in ("0.1", None, True):
        with pytest.raises(TypeError, match="dt must be a real number"):
            g.discretize(bad)
