"""The plants motion engineers have (issue 22): rigid bodies, kHz resonances, Padé delays and
coefficients over fifteen decades, against truths in extended precision (``lti_truth``, mpmath
partial fractions that share no code with stinv).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from scipy import signal

import stinv

import lti_truth



def _continuous_error(num, den, t0, tf, height, t, **options):
    system = stinv.LinearSystem.from_tf(list(num), list(den))
    inv = stinv.stable_inverse(system, stinv.SepticTrajectory(t0, tf, start=0.0, height=height), **options)
    u = np.asarray(inv.evaluate(np.asarray(t)).u_d)
    truth = np.array(lti_truth.continuous(num, den, lti_truth.septic(t0, tf, height), list(t)))
    return np.max(np.abs(u - truth)) / np.max(np.abs(truth)), u, truth


def double_mass(m1: float, m2: float, hz: float, zeta: float, delay: float | None):
    """Force on mass 1, position of mass 2 (non-collocated): a rigid body (two poles at s = 0)
    with a resonance at ``hz``; with ``delay`` a first-order Padé factor ``(1 - s T/2)/(1 + s T/2)``
    (a right-half-plane zero at ``2/T``). Raw SI coefficients: they span fifteen decades."""
    k = (2 * np.pi * hz) ** 2 * m1 * m2 / (m1 + m2)
    c = 2 * zeta * np.sqrt(k * m1 * m2 / (m1 + m2))
    num = np.array([c, k])
    den = np.array([m1 * m2, (m1 + m2) * c, (m1 + m2) * k, 0.0, 0.0])
    if delay is not None:
        num = np.polymul(num, [-delay / 2, 1.0])
        den = np.polymul(den, [delay / 2, 1.0])
    return num, den


def test_mass_with_a_right_half_plane_zero_is_exact_and_rests_at_zero():
    # G = (1 - s)/(s^2 (s + 1)): u_d = y'' + y''' + (pre-actuation of the zero at s = 1); the
    # rest input after the move is y_end / G(0) = 0 for a mass.
    t = np.r_[np.linspace(-2.0, 4.0, 61)]
    err, u, truth = _continuous_error([-1.0, 1.0], [1.0, 1.0, 0.0, 0.0], 1.0, 2.0, 1.0, t)
    assert err < 1e-8
    system = stinv.LinearSystem.from_tf([-1.0, 1.0], [1.0, 1.0, 0.0, 0.0])
    inv = stinv.stable_inverse(system, stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0))
    late = np.asarray(inv.evaluate(np.array([10.0, 100.0, 1e4])).u_d)
    assert np.all(np.abs(late) <= 1e-14 * np.max(np.abs(truth))), late


def test_inputs_alone_match_the_truth_and_the_states_path():
    # inputs(t): u_d without the states (the closed form's affine map on sorted times inside
    # the window), against the partial fractions in extended precision and against evaluate.
    # The zero at s = 1 under a septic over 1 s makes the closed form's particular solution
    # about 1e5 times the solution, so the two paths (different sums of the same terms) agree
    # to that cancellation's rounding, about 3e-10 of the peak, and both are that close to the
    # truth.
    num, den = [-1.0, 1.0], [1.0, 6.0, 11.0, 6.0]
    inv = stinv.stable_inverse(stinv.LinearSystem.from_tf(num, den), stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0))
    t = np.linspace(-5.0, 8.0, 1301)
    u = inv.inputs(t)
    u_states = np.asarray(inv.evaluate(t).u_d)
    truth = np.array(lti_truth.continuous(num, den, lti_truth.septic(1.0, 2.0, 1.0), list(t[::13])))
    peak = np.max(np.abs(truth))
    assert np.max(np.abs(u[::13] - truth)) < 1e-9 * peak
    assert np.max(np.abs(u_states[::13] - truth)) < 1e-9 * peak
    assert np.max(np.abs(u - u_states)) < 1e-9 * peak
    # Any shape, any order; a scalar gives a float; the rest after the move is 1 / G(0) = 6.
    grid = t[::-7][:30].reshape(5, 6)
    assert inv.inputs(grid).shape == (5, 6)
    np.testing.assert_array_equal(inv.inputs(grid), inv.evaluate(grid).u_d)
    assert inv.inputs(100.0) == pytest.approx(6.0, abs=1e-13)
    with pytest.raises(stinv.OptionError, match="t = NaN is not a number"):
        inv.inputs([1.5, float("nan")])


def test_raw_double_mass_with_pade_delay_inverts_to_1e7():
    # 27 kg, 700 Hz, 1 % damping, a 0.2 ms delay as a Padé factor: den spans 1e-2 .. 4e9.
    num, den = double_mass(13.5, 13.5, 700.0, 0.01, 2e-4)
    assert max(abs(den)) / min(abs(v) for v in den if v) > 1e11
    t = np.linspace(-0.005, 0.055, 121)
    err, _, _ = _continuous_error(num, den, 0.0, 0.05, 1e-3, t)
    assert err < 1e-7


def test_rigid_body_with_non_collocated_resonance_inverts_to_1e7():
    num, den = double_mass(10.0, 10.0, 700.0, 0.02, None)
    t = np.linspace(-0.005, 0.055, 121)
    err, _, _ = _continuous_error(num, den, 0.0, 0.05, 1e-3, t)
    assert err < 1e-7


def test_sampled_rigid_body_at_10_khz_inverts_to_1e8():
    # The zero-order-hold model adds sampling zeros (one outside the unit circle for relative
    # degree 3); the truth is the partial fractions of the same discrete transfer function.
    num, den = double_mass(10.0, 10.0, 700.0, 0.02, None)
    dt = 1e-4
    numd, dend, _ = signal.cont2discrete((num, den), dt, method="zoh")
    numd = np.trim_zeros(np.ravel(numd), "f")
    system = stinv.LinearSystem.from_tf(list(numd), list(dend), dt=dt)
    zeros = system.zeros()
    traj = stinv.SepticTrajectory(0.01, 0.03, start=0.0, height=1e-3)
    inv = stinv.stable_inverse(system, traj)
    k = np.arange(0, 500)
    u = inv.inputs_at(k)
    y = [float(traj(j * dt)) for j in range(0, 400)]
    truth = np.array(lti_truth.discrete(list(numd), list(dend), y, list(k)))
    assert np.max(np.abs(u - truth)) / np.max(np.abs(truth)) < 1e-8, zeros


def _simulate_exactly(system, u, k, traj, dt):
    """The largest ``|y[k] - y_d(k dt)|`` of the model's own matrices driven by ``u`` from rest,
    in 40-digit arithmetic (independent of stinv's algebra: only its stored model)."""
    import mpmath as mp

    with mp.workdps(40):
        a = mp.matrix(np.asarray(system.A).tolist())
        b = mp.matrix(np.ravel(system.B).tolist())
        c = mp.matrix([np.ravel(system.C).tolist()])
        d = mp.mpf(float(np.ravel(system.D)[0]))
        x = mp.matrix(len(np.ravel(system.B)), 1)
        worst = 0.0
        for kk, uk in zip(k, u):
            y = (c * x)[0] + d * uk
            worst = max(worst, float(abs(y - mp.mpf(float(traj(kk * dt))))))
            x = a * x + b * mp.mpf(float(uk))
        return worst


@pytest.mark.parametrize("route", ["discretize", "scipy state space"])
@pytest.mark.parametrize("dt", [2e-4, 1e-4])
def test_sampled_stage_given_as_a_state_space_model_tracks_and_rests_at_zero(route, dt):
    # Issue 22's 27 kg / 700 Hz double mass with a Padé delay, sampled at 5 and 10 kHz as a
    # state-space model (stinv's own discretize, or scipy's ZOH of tf2ss): g = C B is about
    # 1e-12 and the zero dynamics' matrix spans fifteen decades. Its inverse fed through the
    # same matrices in 40-digit arithmetic gives y_d to 1e-9 of the 1 mm move out to 0.12 s,
    # and the rest input is that of a double integrator, 0. (It missed by 6.8e-8 at the end
    # of the move at 10 kHz and drifted after it, a rest input of 3e-8 N at 5 kHz, before the
    # discrete normal form balanced its internal coordinates and was anchored at rest.)
    num, den = double_mass(13.5, 13.5, 700.0, 0.01, 2e-4)
    if route == "discretize":
        system = stinv.LinearSystem.from_tf(list(num), list(den)).discretize(dt)
    else:
        a, b, c, d = signal.tf2ss(num, den)
        ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, d), dt, method="zoh")
        system = stinv.LinearSystem(ad, np.ravel(bd), np.ravel(cd), float(np.ravel(dd)[0]), dt)
    traj = stinv.SepticTrajectory(0.01, 0.06, start=0.0, height=1e-3)
    inv = stinv.stable_inverse(system, traj)
    k = np.arange(int(round(-0.01 / dt)), int(round(0.12 / dt)))
    u = np.asarray(inv.inputs_at(k))
    assert _simulate_exactly(system, u, k, traj, dt) < 1e-9 * 1e-3
    late = float(inv.inputs_at(np.array([10**6]))[0])
    assert abs(late) <= 1e-12 * np.max(np.abs(u)), late


def test_discrete_double_integrator_is_exact_and_settles():
    # (z - 1.5)(z + 0.4)/((z - 1)^2 (z - 0.5)), dt = 0.01: two poles at z = 1.
    num = np.polymul([1.0, -1.5], [1.0, 0.4])
    den = np.polymul(np.polymul([1.0, -1.0], [1.0, -1.0]), [1.0, -0.5])
    dt = 0.01
    system = stinv.LinearSystem.from_tf(list(num), list(den), dt=dt)
    traj = stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0)
    inv = stinv.stable_inverse(system, traj)
    k = np.r_[np.arange(0, 300), [1000, 10**6]]
    u = inv.inputs_at(k)
    y = [float(traj(j * dt)) for j in range(0, 260)]
    truth = np.array(lti_truth.discrete(list(num), list(den), y, list(k)))
    peak = np.max(np.abs(truth))
    assert np.max(np.abs(u - truth)) / peak < 1e-9
    assert abs(u[-1]) < 1e-12 * peak  # a constant input offset would be a drift


@functools.cache
def _unit_truth() -> np.ndarray:
    s = np.linspace(0.0, 3.0, 61)
    return np.array(lti_truth.continuous([-1.0, 1.0], [1.0, 6.0, 11.0, 6.0], lti_truth.septic(1.0, 2.0, 1.0), list(s)))


@pytest.mark.parametrize("time_unit", [1.0, 1e-3, 1e-6])
@pytest.mark.parametrize("gain_in", [1.0, 1e6, 1e-6])
@pytest.mark.parametrize("gain_out", [1.0, 1e6, 1e-6])
def test_scaling_invariance(time_unit, gain_in, gain_out):
    # G(s) = (1 - T s)/((T s + 1)(T s + 2)(T s + 3)) g_in g_out with time in units of T and the
    # move g_out: u_d (times g_in) is the same function of t / T whatever the units.
    tu = time_unit
    num = np.array([-tu, 1.0]) * gain_in * gain_out
    den = np.polymul(np.polymul([tu, 1.0], [tu, 2.0]), [tu, 3.0])
    system = stinv.LinearSystem.from_tf(list(num), list(den))
    inv = stinv.stable_inverse(system, stinv.SepticTrajectory(tu, 2 * tu, start=0.0, height=gain_out))
    s = np.linspace(0.0, 3.0, 61)
    u = np.asarray(inv.evaluate(s * tu).u_d) * gain_in
    base = _unit_truth()
    assert np.max(np.abs(u - base)) / np.max(np.abs(base)) < 1e-9


def test_pade_delay_is_stated_by_its_zeros_and_inverts_exactly():
    # Order 2: the zeros of 1 - sT/2 + (sT)^2/12 are (3 +- j sqrt 3)/T, by hand.
    T = 2e-4
    num, den = double_mass(13.5, 13.5, 700.0, 0.01, None)
    system = stinv.LinearSystem.from_tf(list(num), list(den), delay=T, pade_order=2)
    z = np.asarray(system.zeros())
    rhp = np.sort_complex(z[np.real(z) > 0])
    assert np.allclose(rhp, [(3 - 1j * np.sqrt(3)) / T, (3 + 1j * np.sqrt(3)) / T], rtol=1e-9), z
    # Against the truth of the same plant written out by hand with the order-1 factor.
    num1, den1 = double_mass(13.5, 13.5, 700.0, 0.01, T)
    one = stinv.LinearSystem.from_tf(list(num), list(den), delay=T, pade_order=1)
    traj = stinv.SepticTrajectory(0.0, 0.05, start=0.0, height=1e-3)
    t = np.linspace(-0.005, 0.055, 61)
    u = np.asarray(stinv.stable_inverse(one, traj).evaluate(t).u_d)
    truth = np.array(lti_truth.continuous(num1, den1, lti_truth.septic(0.0, 0.05, 1e-3), list(t)))
    assert np.max(np.abs(u - truth)) / np.max(np.abs(truth)) < 1e-7


def test_discrete_delay_is_whole_samples_or_leading_zeros():
    a = stinv.LinearSystem.from_tf([1.0, -1.5], [1.0, -0.5], dt=0.01, delay=0.03)
    b = stinv.LinearSystem.from_tf([0.0, 0.0, 0.0, 1.0, -1.5], [1.0, -0.5, 0.0, 0.0, 0.0], dt=0.01)
    assert a.relative_degree == b.relative_degree == 3
    with pytest.raises(stinv.ParameterError, match="whole number of samples"):
        stinv.LinearSystem.from_tf([1.0], [1.0, -0.5], dt=0.01, delay=0.015)
    with pytest.raises(stinv.ParameterError, match="delay"):
        stinv.LinearSystem.from_tf([1.0], [1.0, 1.0], delay=-1.0)
    with pytest.raises(stinv.ParameterError, match="pade_order"):
        stinv.LinearSystem.from_tf([1.0], [1.0, 1.0], delay=1e-3, pade_order=11)


def test_delay_from_toml():
    text = """
[system]
kind = "linear"
num = [1.0]
den = [1.0, 3.0, 2.0]
delay = 0.1
pade_order = 1

[trajectory]
kind = "septic"
t0 = 1.0
tf = 2.0
height = 1.0
"""
    system = stinv.parse_config(text).system
    z = np.asarray(system.zeros())
    assert np.allclose(z, [20.0]), z  # 2 / T


def test_raw_sample_sequence_inverts_exactly_without_a_spline():
    # A sampled double integrator with a zero outside the unit circle, fed raw samples of a
    # smooth move (cosine ramp, 40 samples): the truth is the same partial fractions of the
    # same samples, held at y[0] before and y[-1] after.
    num = np.polymul([1.0, -1.5], [1.0, 0.4])
    den = np.polymul(np.polymul([1.0, -1.0], [1.0, -1.0]), [1.0, -0.5])
    system = stinv.LinearSystem.from_tf(list(num), list(den), dt=0.01)
    y = np.r_[np.zeros(20), 0.5 * (1 - np.cos(np.pi * np.linspace(0.0, 1.0, 40))), np.ones(20)]
    inv = stinv.stable_inverse(system, y)
    assert isinstance(inv.trajectory, stinv.SequenceTrajectory)
    k = np.arange(-30, 120)
    truth = np.array(lti_truth.discrete(list(num), list(den), list(y), list(k)))
    assert np.max(np.abs(inv.inputs_at(k) - truth)) / np.max(np.abs(truth)) < 1e-9
    # The same from a TOML [trajectory] kind = "sequence".
    values = ", ".join(repr(float(v)) for v in y)
    cfg = stinv.parse_config(
        f'[system]\nkind = "linear"\nnum = {[float(v) for v in num]}\nden = {[float(v) for v in den]}\ndt = 0.01\n'
        f'[trajectory]\nkind = "sequence"\ndt = 0.01\nvalues = [{values}]\n'
    )
    assert np.allclose(cfg.stable_inverse().inputs_at(k), inv.inputs_at(k), rtol=0, atol=1e-15)


def test_a_sequence_is_refused_where_it_cannot_mean_anything():
    seq = stinv.SequenceTrajectory([0.0, 0.5, 1.0], dt=0.01)
    with pytest.raises(stinv.TrajectoryError, match="is for a discrete plant"):
        stinv.stable_inverse(stinv.LinearSystem.from_tf([1.0], [1.0, 1.0]), seq)
    discrete = stinv.LinearSystem.from_tf([1.0, -1.5], [1.0, -0.5, 0.0], dt=0.02)
    with pytest.raises(stinv.TrajectoryError, match="dt = 0.01 is not the plant's dt = 0.02"):
        stinv.stable_inverse(discrete, seq)
    with pytest.raises(stinv.TrajectoryError, match=r"values\[1\] = NaN is not finite"):
        stinv.stable_inverse(discrete, np.array([0.0, np.nan, 1.0]))
