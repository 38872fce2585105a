"""python-control's spellings on stinv.LinearSystem: poles(), zeros(), dcgain(), nstates,
ninputs, noutputs (and the former names dc_gain(), n_states as aliases).

Truths: python-control's own values on the same models (its poles are numpy's eigenvalues of A,
its zeros from its own realisation, its dcgain from evaluating the transfer function), and
values derived by hand from the factored transfer functions below."""

from __future__ import annotations

import numpy as np
import pytest

import stinv

control = pytest.importorskip("control")


def _sorted(z: np.ndarray) -> np.ndarray:
    # By real, then imaginary part, rounded: -1 and -1 +- 2j computed apart by 1e-15 sort alike.
    z = np.asarray(z, dtype=complex)
    key = np.round(z, 8)
    return z[np.lexsort((key.imag, key.real))]


# (num, den, dt, hand-derived poles, zeros, dc gain)
MODELS = [
    # (1 - s) / ((s + 1)(s + 2)(s + 3)): G(0) = 1/6.
    ([-1, 1], [1, 6, 11, 6], None, [-3, -2, -1], [1], 1 / 6),
    # (s - 2)(s + 4) / ((s + 1)(s^2 + 2 s + 5)) = (s^2 + 2 s - 8) / (s^3 + 3 s^2 + 7 s + 5): poles
    # -1, -1 +- 2j; G(0) = -8/5.
    ([1, 2, -8], [1, 3, 7, 5], None, [-1 - 2j, -1 + 2j, -1], [-4, 2], -8 / 5),
    # 2 (s + 3) / (s^2 + 0.5 s + 4): G(0) = 6/4.
    ([2, 6], [1, 0.5, 4], None, [-0.25 - np.sqrt(3.9375) * 1j, -0.25 + np.sqrt(3.9375) * 1j], [-3], 1.5),
    # (z - 1.5) / ((z - 0.5)(z + 0.2)), dt = 0.1: G(1) = -0.5 / (0.5 * 1.2).
    ([1, -1.5], [1, -0.3, -0.1], 0.1, [-0.2, 0.5], [1.5], -0.5 / 0.6),
]


@pytest.mark.parametrize("num, den, dt, poles, zeros, gain", MODELS)
def test_poles_zeros_and_dc_gain_against_python_control_and_by_hand(num, den, dt, poles, zeros, gain):
    tf = control.tf(num, den) if dt is None else control.tf(num, den, dt)
    for model in (stinv.LinearSystem.from_tf(num, den, dt), stinv.as_system(tf), stinv.as_system(control.ss(tf))):
        # By hand.
        np.testing.assert_allclose(_sorted(model.poles()), _sorted(poles), rtol=0, atol=1e-9)
        np.testing.assert_allclose(_sorted(model.zeros()), _sorted(zeros), rtol=0, atol=1e-9)
        assert model.dcgain() == pytest.approx(gain, rel=1e-12)
        # python-control's own values on the same model.
        np.testing.assert_allclose(_sorted(model.poles()), _sorted(tf.poles()), rtol=0, atol=1e-9)
        np.testing.assert_allclose(_sorted(model.zeros()), _sorted(tf.zeros()), rtol=0, atol=1e-9)
        assert model.dcgain() == pytest.approx(float(np.real(tf.dcgain())), rel=1e-12)
        ss = control.ss(tf)
        assert (model.nstates, model.ninputs, model.noutputs) == (ss.nstates, ss.ninputs, ss.noutputs)
        assert model.nstates == len(den) - 1


def test_state_space_dimensions_against_python_control():
    a = [[0, 1, 0], [0, 0, 1], [-6, -11, -6]]
    b, c = [0, 0, 1], [1, -1, 0]
    ss = control.ss(a, np.reshape(b, (3, 1)), np.reshape(c, (1, 3)), 0)
    g = stinv.LinearSystem(a, b, c)
    assert (g.nstates, g.ninputs, g.noutputs) == (ss.nstates, ss.ninputs, ss.noutputs) == (3, 1, 1)
    # G = (1 - s) / ((s + 1)(s + 2)(s + 3)) again, from its companion form.
    np.testing.assert_allclose(_sorted(g.poles()), [-3, -2, -1], atol=1e-12)
    np.testing.assert_allclose(g.zeros(), [1.0], atol=1e-12)
    assert g.dcgain() == pytest.approx(float(np.real(ss.dcgain())), rel=1e-12)
    assert g.dcgain() == pytest.approx(1 / 6, rel=1e-12)


def test_the_former_names_are_aliases():
    g = stinv.LinearSystem.from_tf([-1, 1], [1, 6, 11, 6])
    assert g.n_states == g.nstates == 3
    assert g.dc_gain() == g.dcgain()


def test_a_pole_at_the_origin_has_no_dc_gain():
    # python-control returns inf; stinv says why, as a ParameterError.
    assert np.isinf(control.tf([1], [1, 1, 0]).dcgain())
    with pytest.raises(stinv.ParameterError, match="pole at s = 0"):
        stinv.LinearSystem.from_tf([1], [1, 1, 0]).dcgain()


def test_every_system_has_the_same_spellings():
    from test_mechanical import cart_pole_strings

    robot = stinv.Robot()
    assert (robot.nstates, robot.ninputs, robot.noutputs) == (10, 1, 1)
    # The cart-pole: two coordinates and their rates, one force, one output.
    for cp in (cart_pole_strings(), stinv.as_system({"kind": "cart-pole"})):
        assert (cp.nstates, cp.ninputs, cp.noutputs) == (4, 1, 1)
        assert cp.nstates == len(cp.state_names)
