"""Multirate perfect tracking control (``DiscreteInverse.ptc``, Fujimoto et al. 2001) against
truths of its own: the first-order input by hand, and SciPy's zero-order-hold discretisation
(``cont2discrete``) of the continuous plant as the simulator, whose state must meet the
continuous stable inverse's ``x_d`` at every frame instant."""

import math
import pickle

import numpy as np
import pytest

import stinv

signal = pytest.importorskip("scipy.signal")

SEPTIC = stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0)


def septic(t):
    s = np.clip((np.asarray(t, dtype=float) - 1.0), 0.0, 1.0)
    return s**4 * (35 - 84 * s + 70 * s**2 - 20 * s**3)


def test_first_order_by_hand():
    a, b, dt = 3.0, 2.0, 0.05
    r = stinv.stable_inverse(stinv.LinearSystem.from_tf([b], [1, a]).discretize(dt), SEPTIC)
    p = r.ptc()
    assert p.name == "ptc" and p.unavailable is None
    e = math.exp(-a * dt)
    want = (septic(r.t + dt) - e * septic(r.t)) * a / (b * (1 - e))
    assert np.max(np.abs(p.u - want)) < 1e-10 * np.max(np.abs(want))
    assert p.max_error < 1e-11


@pytest.mark.parametrize("dt", [0.02, 0.01])
def test_nmp_third_order_state_at_every_frame(dt):
    g = stinv.LinearSystem.from_tf([-1, 1], [1, 6, 11, 6])  # (1 - s)/((s+1)(s+2)(s+3))
    cont = stinv.stable_inverse(g, SEPTIC)
    r = stinv.stable_inverse(g.discretize(dt), SEPTIC)
    p = r.ptc()
    n = g.nstates
    assert len(p.u) == len(r.k)
    ad, bd, cd, dd, _ = signal.cont2discrete((g.A, g.B.reshape(-1, 1), g.C.reshape(1, -1), [[g.D]]), dt, method="zoh")
    xd = cont.evaluate(r.t).x
    x = xd[0].copy()
    scale = np.max(np.abs(xd[::n]))
    worst_state = 0.0
    y = np.empty(len(p.u))
    for i, u in enumerate(p.u):
        if i % n == 0:
            worst_state = max(worst_state, np.max(np.abs(x - xd[i])))
        y[i] = (cd @ x).item() + float(np.asarray(dd).reshape(-1)[0]) * u
        x = ad @ x + bd[:, 0] * u
    assert worst_state < 1e-9 * scale, worst_state / scale
    err = np.max(np.abs(y - septic(r.t)))
    assert err == pytest.approx(p.max_error, rel=1e-8)
    # The intersample error: small, but not zero (the state is matched at frames only).
    assert 0.0 < err < 2.0 * dt**3, err
    assert "every n = 3 samples" in p.note


def test_intersample_error_falls_with_the_period():
    # Order T_u^3 for this plant (order 3, relative degree 2): 1/8 per halving.
    g = stinv.LinearSystem.from_tf([-1, 1], [1, 6, 11, 6])
    errs = [stinv.stable_inverse(g.discretize(dt), SEPTIC).ptc().max_error for dt in (0.02, 0.01, 0.005)]
    for e0, e1 in zip(errs, errs[1:]):
        assert 0.1 < e1 / e0 < 0.16, errs


def test_compare_has_the_ptc_row_or_says_why_not():
    g = stinv.LinearSystem.from_tf([-1, 1], [1, 6, 11, 6]).discretize(0.01)
    rows = stinv.stable_inverse(g, SEPTIC).compare()
    assert rows[-1].name == "ptc" and rows[-1].unavailable is None
    assert np.isfinite(rows[-1].max_error) and len(rows[-1].u) == len(rows[0].u)
    # Pickled, the sampled plant keeps its continuous model.
    again = pickle.loads(pickle.dumps(g))
    assert stinv.stable_inverse(again, SEPTIC).ptc().max_error == pytest.approx(rows[-1].max_error, rel=1e-12)

    d = stinv.LinearSystem.from_tf([1.0, -0.5], [1.0, -1.2, 0.35], dt=0.01)
    r = stinv.stable_inverse(d, SEPTIC)
    last = r.compare()[-1]
    assert last.name == "ptc" and "discretize = 0.01" in last.unavailable
    assert len(last.u) == 0 and math.isnan(last.max_error)
    with pytest.raises(stinv.ParameterError, match="discrete only"):
        r.ptc()
