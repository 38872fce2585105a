"""stinv.PreviewInverse against hand-derived truths: the partial-fraction expansion of the
inverse of (z - 2) / (z^2 - 1.3 z + 0.4), and the exact discrete stable inverse."""

import math

import numpy as np
import pytest

import stinv


def plant():
    return stinv.LinearSystem.from_tf([1, -2], [1, -1.3, 0.4], dt=0.01)


def reference(n=301):
    # A septic move of 1 over samples 100..200 (t = k dt on [1, 2] s).
    s = np.clip((np.arange(n) - 100) / 100.0, 0.0, 1.0)
    return s**4 * (35 - 84 * s + 70 * s**2 - 20 * s**3)


def truncated_partial_fractions(y, preview):
    """(z^2 - 1.3 z + 0.4) = (z - 2)(z + 0.7) + 1.8 and 1/(z - 2) = -sum z^j / 2^(j+1):
    u[k] = y[k+1] + 0.7 y[k] - 1.8 (sum_{j<N} y[k+j] / 2^(j+1) + y[k+N] / 2^N), the reference
    held at its last value."""
    at = lambda i: y[min(i, len(y) - 1)]
    out = []
    for k in range(len(y)):
        s = sum(at(k + j) / 2.0 ** (j + 1) for j in range(preview)) + at(k + preview) / 2.0**preview
        out.append(at(k + 1) + 0.7 * at(k) - 1.8 * s)
    return np.array(out)


@pytest.mark.parametrize("n", [1, 5, 20])
def test_run_is_the_truncated_partial_fraction_sum(n):
    y = reference()
    u = stinv.PreviewInverse(plant(), preview=n).run(y)
    truth = truncated_partial_fractions(y, n)
    assert u.shape == y.shape
    assert np.max(np.abs(u - truth)) < 1e-12 * np.max(np.abs(truth))


def test_push_is_run_latency_samples_later_and_reset_restarts():
    y = reference()
    inv = stinv.PreviewInverse(plant(), preview=20)
    assert inv.latency == 20 and inv.preview == 20 and inv.kernel.shape == (21,)
    by_run = inv.run(y)
    out = [inv.push(v) for v in list(y) + [y[-1]] * 20]
    assert out[:20] == [None] * 20
    np.testing.assert_array_equal(np.array(out[20:]), by_run)
    inv.reset()
    again = [inv.push(v) for v in y[:25]]
    assert again[:20] == [None] * 20 and again[20:] == list(by_run[:5])


def test_error_decays_like_the_zero_and_the_preview_for_a_tolerance():
    y = reference()
    exact = truncated_partial_fractions(y, len(y))  # the whole future: the exact stable inverse
    err = lambda n: np.max(np.abs(stinv.PreviewInverse(plant(), n).run(y) - exact))
    assert 2**10 / 1.5 < err(10) / err(20) < 2**10 * 1.5
    assert stinv.PreviewInverse.preview_for_tolerance(plant(), 2.0**-10) == 11
    n = stinv.PreviewInverse.preview_for_tolerance(plant(), 1e-6)
    assert n == 21 and err(n) < 1e-6


def test_python_control_style_models_are_accepted():
    class Tf:  # duck-typed like control.TransferFunction (c2d's result)
        num, den, dt = [[[1.0, -2.0]]], [[[1.0, -1.3, 0.4]]], 0.01

    y = reference()
    u = stinv.PreviewInverse(Tf(), preview=5).run(y)
    np.testing.assert_allclose(u, truncated_partial_fractions(y, 5), rtol=0, atol=1e-12)


def test_python_control_models_and_c2d_against_the_exact_stable_inverse():
    control = pytest.importorskip("control")
    y = reference()
    truth = truncated_partial_fractions(y, 5)
    g = control.tf([1, -2], [1, -1.3, 0.4], 0.01)
    for model in (g, control.ss(g)):
        u = stinv.PreviewInverse(model, preview=5).run(y)
        np.testing.assert_allclose(u, truth, rtol=0, atol=1e-11)
    # (1 - s)/((s+1)(s+2)(s+3)(s+4)) sampled with a zero-order hold: the unstable zero near
    # e^dt and, the relative degree being 3, two sampling zeros near -2 -+ sqrt(3): one outside.
    gd = control.c2d(control.tf([-1, 1], [1, 10, 35, 50, 24]), 0.05, "zoh")
    zeros = np.sort(np.abs(stinv.LinearSystem.from_tf(gd.num[0][0], gd.den[0][0], dt=0.05).zeros()))
    assert zeros[0] < 0.5 and 1 < zeros[1] < 1.1 and zeros[2] > 3
    exact = stinv.stable_inverse(gd, stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0))
    n = stinv.PreviewInverse.preview_for_tolerance(gd, 1e-12)
    u = stinv.PreviewInverse(gd, preview=n).run(exact.y_d)
    assert np.max(np.abs(u - exact.u_d)) < 1e-8 * np.max(np.abs(exact.u_d))
    with pytest.raises(stinv.ParameterError, match="discrete") as e:
        stinv.PreviewInverse(control.tf([-1, 1], [1, 6, 11, 6]), preview=5)
    assert e.value.name == "system"


def test_bad_input_raises_naming_the_value():
    with pytest.raises(stinv.ParameterError, match="preview = 0") as e:
        stinv.PreviewInverse(plant(), preview=0)  # the delay is 1
    assert e.value.name == "preview" and e.value.value == 0
    for bad in (-1, 1.5, True, "3", None):
        with pytest.raises(stinv.ParameterError, match=f"preview = {bad!r}") as e:
            stinv.PreviewInverse(plant(), preview=bad)
        assert e.value.name == "preview" and e.value.value is bad
    for huge in (10**6 + 1, 2**70):
        with pytest.raises(stinv.ParameterError, match=f"preview = {huge}"):
            stinv.PreviewInverse(plant(), preview=huge)
    with pytest.raises(stinv.ParameterError, match="discrete") as e:
        stinv.PreviewInverse(stinv.LinearSystem.from_tf([1, -2], [1, 3, 2]), preview=5)
    assert e.value.name == "system"
    with pytest.raises(stinv.ParameterError, match="str") as e:
        stinv.PreviewInverse("not a plant", preview=5)
    assert e.value.name == "system"
    with pytest.raises(stinv.HyperbolicityError):  # a zero at z = -1
        stinv.PreviewInverse(stinv.LinearSystem.from_tf([1, 1], [1, 0, -0.25], dt=0.1), preview=5)
    inv = stinv.PreviewInverse(plant(), preview=3)
    inv.push(1.0)
    with pytest.raises(stinv.TrajectoryError, match="sample 1 = NaN") as e:
        inv.push(math.nan)
    assert e.value.index == 1
    assert inv.pushed == 1  # the bad sample left the stream as it was
    with pytest.raises(stinv.TrajectoryError, match="sample 2 = inf"):
        inv.run([0.0, 1.0, math.inf])
    with pytest.raises(stinv.TrajectoryError, match=r"shape \(3, 2\)"):
        inv.run(np.zeros((3, 2)))
    np.testing.assert_array_equal(inv.run(np.ones((4, 1))), inv.run(np.ones(4)))
    with pytest.raises(stinv.ParameterError, match="tol"):
        stinv.PreviewInverse.preview_for_tolerance(plant(), 0.0)


def test_the_offline_preview_of_a_continuous_plant_costs_e_to_the_minus_sigma_t():
    # (1 - s) / ((s+1)(s+2)(s+3)): one unstable zero at s = 1, so the preview's error falls by
    # e^-4 from T = 4 to T = 8 s (Zou & Devasia), and it is the exact inverse for a long preview.
    g = stinv.LinearSystem.from_tf([-1.0, 1.0], [1.0, 6.0, 11.0, 6.0])
    traj = stinv.SepticTrajectory(t0=1.0, tf=2.0, height=1.0)
    exact = stinv.stable_inverse(g, traj)
    p4, p8 = (stinv.stable_inverse(g, traj, preview=T) for T in (4.0, 8.0))
    assert isinstance(p4, stinv.PreviewedInverse) and p4.preview == 4.0
    assert np.allclose(p4.u_exact, exact.u_d, rtol=1e-9, atol=1e-9 * np.abs(exact.u_d).max())
    assert abs(p8.max_error / p4.max_error / np.exp(-4.0) - 1.0) < 0.05
    long = stinv.stable_inverse(g, traj, preview=40.0)
    assert long.max_error < 1e-9 * np.abs(exact.u_d).max()
    for bad in (-1.0, float("nan"), "4"):
        with pytest.raises((stinv.OptionError, stinv.ParameterError)):
            stinv.stable_inverse(g, traj, preview=bad)
    with pytest.raises(stinv.OptionError) as e:
        stinv.stable_inverse(g, traj, preview=4.0, block=0.1)  # no blocks for a linear plant
    assert e.value.name == "block"


def test_the_zeros_are_split_with_the_given_tolerance():
    # A zero 1e-6 outside the unit circle: hyperbolic with the default 1e-8, on the circle with
    # 1e-5 (as stable_inverse on the same plant with the same hyperbolicity_tol).
    plant = stinv.LinearSystem.from_tf([1.0, 1.000001], [1.0, 0.0, -0.25], dt=0.01)
    assert stinv.PreviewInverse(plant, preview=5).preview == 5
    with pytest.raises(stinv.HyperbolicityError):
        stinv.PreviewInverse(plant, preview=5, hyperbolicity_tol=1e-5)
    with pytest.raises(stinv.HyperbolicityError):
        stinv.stable_inverse(plant, stinv.SepticTrajectory(0.1, 0.2), hyperbolicity_tol=1e-5)
    with pytest.raises(stinv.StinvError, match="hyperbolicity_tol"):
        stinv.PreviewInverse(plant, preview=5, hyperbolicity_tol=-1.0)
