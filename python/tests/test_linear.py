"""Linear plants from Python: against truths that share no code with the core.

* the partial fractions of ``G^{-1}`` in closed form (a polynomial part on the derivatives of
  ``y_d`` plus one anti-causal first-order filter per unstable zero), written here with numpy;
* FFT division on a long window (numpy's FFT);
* python-control's own simulation (``control.forced_response``) of the plant fed ``u_d``;
* the difference equation of a discrete transfer function.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import stinv

P = np.polynomial.polynomial


def septic(t0: float, height: float) -> np.ndarray:
    """The septic move over [t0, t0 + 1] in powers of t (lowest first)."""
    s = np.array([-t0, 1.0])
    out = np.zeros(1)
    for k, c in zip(range(4, 8), (35.0, -84.0, 70.0, -20.0)):
        out = P.polyadd(out, c * height * P.polypow(s, k))
    return out


def truth_issue_example(t: np.ndarray) -> np.ndarray:
    """u_d of G = (1 - s)/((s+1)(s+2)(s+3)) for the septic move of 1 over [1, 2]:
    G^{-1} = -(s^2 + 7 s + 18) - 24/(s - 1), the last term anti-causal:
    u = -(y'' + 7 y' + 18 y) + 24 v, v(t) = int_t^inf e^{t - tau} y(tau) dtau."""
    p = septic(1.0, 1.0)

    def s_sum(x: float) -> float:  # sum_k p^(k)(x)
        q, acc = p.copy(), 0.0
        while q.size and np.any(q):
            acc += P.polyval(x, q)
            q = P.polyder(q)
        return acc

    out = np.empty_like(t)
    s2 = s_sum(2.0)
    for i, x in enumerate(t):
        if x >= 2.0:
            y, dy, ddy, v = 1.0, 0.0, 0.0, 1.0
        elif x >= 1.0:
            y, dy, ddy = P.polyval(x, p), P.polyval(x, P.polyder(p)), P.polyval(x, P.polyder(p, 2))
            v = s_sum(x) - math.exp(x - 2.0) * (s2 - 1.0)
        else:
            y = dy = ddy = 0.0
            v = math.exp(x - 1.0) * (s_sum(1.0) - math.exp(-1.0) * (s2 - 1.0))
        out[i] = -(ddy + 7 * dy + 18 * y) + 24 * v
    return out


SEPTIC = stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0)


class FakeTF:
    """A duck-typed python-control TransferFunction (nested SISO num/den, dt)."""

    def __init__(self, num, den, dt=0):
        self.num = [[np.asarray(num, dtype=float)]]
        self.den = [[np.asarray(den, dtype=float)]]
        self.dt = dt


class FakeSS:
    def __init__(self, A, B, C, D, dt=0):
        self.A, self.B, self.C, self.D, self.dt = (np.asarray(A), np.asarray(B), np.asarray(C), np.asarray(D), dt)


def test_issue_example_from_a_duck_typed_transfer_function():
    r = stinv.stable_inverse(FakeTF([-1, 1], [1, 6, 11, 6]), SEPTIC)
    assert isinstance(r, stinv.LinearInverse)
    t = np.linspace(-5.0, 8.0, 1301)
    u = r.evaluate(t).u_d
    err = np.max(np.abs(u - truth_issue_example(t)))
    assert err < 1e-8, err
    assert abs(r.evaluate(8.0).u_d - 6.0) < 1e-12  # 1 / G(0)
    # Pre-actuation like e^t.
    a, b = r.evaluate([-3.0, -2.0]).u_d
    assert abs(math.log(b / a) - 1.0) < 1e-9


def test_issue_example_with_python_control():
    control = pytest.importorskip("control")
    r = stinv.stable_inverse(control.tf([-1, 1], [1, 6, 11, 6]), SEPTIC)
    t = np.linspace(-5.0, 8.0, 1301)
    assert np.max(np.abs(r.evaluate(t).u_d - truth_issue_example(t))) < 1e-8
    assert abs(r.u_d[-1] - 6.0) < 1e-9
    # Replayed by python-control's own simulation: y follows y_d (from rest at the window's
    # start, where the pre-actuation is below tail_tol).
    tt = np.linspace(r.output_window[0], 6.0, 37_632)
    s = r.evaluate(tt)
    resp = control.forced_response(control.tf([-1, 1], [1, 6, 11, 6]), T=tt, U=s.u_d)
    assert np.max(np.abs(resp.outputs - s.y_d)) < 1e-5


def test_fft_division_on_a_long_window():
    """u = 6 y + ifft(F(jw) FFT(y')) with F = (G^{-1}(s) - 6)/s analytic at 0; y' has compact
    support, so the long periodic window is exact up to e^{-70}."""
    dt = 2.5e-4
    t = -40.0 + dt * np.arange(int(80.0 / dt))
    traj = SEPTIC
    jet = traj.evaluate(t)
    y, dy = jet.y, jet.dy
    w = 2 * np.pi * np.fft.fftfreq(t.size, dt)
    s = 1j * w
    ginv = np.polyval([1, 6, 11, 6], s) / np.polyval([-1, 1], s)
    f = np.where(w == 0, 0.0, (ginv - 6.0) / np.where(w == 0, 1.0, s))
    # F(0) = d/ds G^{-1} at 0: G^{-1} = -(s^2 + 7 s + 18) - 24/(s - 1) -> -7 + 24 = 17.
    f[w == 0] = 17.0
    u_fft = 6.0 * y + np.real(np.fft.ifft(f * np.fft.fft(dy)))
    r = stinv.stable_inverse(stinv.LinearSystem.from_tf([-1, 1], [1, 6, 11, 6]), traj)
    sel = (t > -5.0) & (t < 8.0)
    err = np.max(np.abs(r.evaluate(t[sel]).u_d - u_fft[sel]))
    assert err < 1e-6, err


@pytest.mark.parametrize(
    "zeros, poles, k",
    [([2.0], [-3.0], 1.0), ([2.0, -0.5], [-1.0, -3.0, -4.0], 2.0), ([1.0, -4.0], [-1.0, -2.0, -3.0, -5.0, -6.0], 3.0)],
)
def test_state_space_realisations_agree(zeros, poles, k):
    """The same G from its transfer function and from a random similarity transform of its
    realisation: u_d, zeros and the static gain agree (the complement N does not matter)."""
    num, den = k * np.poly(zeros), np.poly(poles)
    g = stinv.LinearSystem.from_tf(num, den)
    rng = np.random.default_rng(4)
    n = len(poles)
    tm = rng.normal(size=(n, n)) + 3 * np.eye(n)
    ti = np.linalg.inv(tm)
    h = stinv.LinearSystem(tm @ g.A @ ti, tm @ g.B, g.C @ ti, g.D)
    assert h.relative_degree == len(poles) - len(zeros)
    assert np.allclose(np.sort(h.zeros().real), np.sort(zeros), atol=1e-8)
    assert abs(h.dcgain() - g.dcgain()) < 1e-10
    t = np.linspace(-3.0, 5.0, 801)
    ug, uh = stinv.stable_inverse(g, SEPTIC).evaluate(t).u_d, stinv.stable_inverse(h, SEPTIC).evaluate(t).u_d
    assert np.max(np.abs(ug - uh)) < 1e-8 * max(1.0, np.max(np.abs(ug)))
    # The desired state maps through the similarity transform.
    xg = stinv.stable_inverse(g, SEPTIC).evaluate(1.5).x
    xh = stinv.stable_inverse(h, SEPTIC).evaluate(1.5).x
    assert np.allclose(tm @ xg, xh, atol=1e-8)


def test_discrete_inverse_satisfies_the_difference_equation():
    num, den = np.poly([1.5, 0.4]), np.poly([0.5, 0.6, 0.3, 0.2])  # delay 2
    g = stinv.LinearSystem.from_tf(num, den, dt=0.01)
    assert g.is_discrete and g.relative_degree == 2
    r = stinv.stable_inverse(g, SEPTIC)
    assert isinstance(r, stinv.DiscreteInverse)
    assert np.allclose(r.t, r.k * 0.01)
    numf = np.concatenate([np.zeros(len(den) - len(num)), num])
    n = len(den) - 1
    res = max(
        abs(sum(den[i] * r.y_d[k - i] - numf[i] * r.u_d[k - i] for i in range(n + 1))) for k in range(n, len(r.k))
    )
    assert res < 1e-12, res
    cmp = {c.name: c for c in r.compare()}
    assert cmp["stable-inversion"].max_error < 1e-11
    for name in ("zpetc", "zmetc", "npz-ignore"):
        assert cmp[name].max_error > 1e3 * cmp["stable-inversion"].max_error
        assert cmp[name].diverged_at is None
    assert cmp["causal"].diverged_at is not None
    # Tails: any sample index, consistent with the arrays.
    assert np.allclose(r.inputs_at(r.k[:5]), r.u_d[:5], rtol=0, atol=1e-13)
    assert abs(r.inputs_at(np.array([10_000]))[0] - 1.0 / g.dcgain()) < 1e-12


def test_discrete_python_control_model_replays():
    control = pytest.importorskip("control")
    sys = control.tf(np.poly([1.1, 0.4]), np.poly([0.5, 0.6, 0.3]), 0.02)
    r = stinv.stable_inverse(sys, SEPTIC)
    resp = control.forced_response(sys, T=r.t, U=r.u_d)
    assert np.max(np.abs(resp.outputs - r.y_d)) < 1e-11


def test_relative_degree_zero():
    g = stinv.LinearSystem.from_tf([2.0, -4.0], [1.0, 3.0])  # 2 (s - 2)/(s + 3)
    assert g.relative_degree == 0 and g.D == 2.0
    r = stinv.stable_inverse(g, SEPTIC)
    # u = G^{-1} y: at the end 1/G(0) = 3 / (-4).
    assert abs(r.evaluate(10.0).u_d + 0.75) < 1e-12


def test_bad_linear_inputs_are_named():
    with pytest.raises(stinv.ParameterError, match="A has a non-finite entry") as e:
        stinv.LinearSystem([[0, 1], [np.nan, 0]], [0, 1], [1, 0])
    assert e.value.name == "A"
    with pytest.raises(stinv.ParameterError, match="B has 3 entries"):
        stinv.LinearSystem([[0, 1], [-1, 0]], [0, 1, 2], [1, 0])
    with pytest.raises(stinv.ParameterError, match="square"):
        stinv.LinearSystem([[0, 1, 2]], [0], [1])
    with pytest.raises(stinv.ParameterError, match="improper"):
        stinv.LinearSystem.from_tf([1, 0, 0], [1, 1])
    with pytest.raises(stinv.ParameterError, match="zero"):
        stinv.LinearSystem.from_tf([0.0], [1, 1])
    with pytest.raises(stinv.ParameterError, match="dt"):
        stinv.LinearSystem.from_tf([1], [1, 1], dt=-1.0)
    with pytest.raises(stinv.ParameterError, match="unspecified sample time"):
        stinv.stable_inverse(FakeTF([1, -2], [1, 1, 1], dt=True), SEPTIC)
    with pytest.raises(stinv.ParameterError, match="never reaches"):
        stinv.LinearSystem([[-1, 0], [0, -2]], [1, 0], [0, 1])
    # A zero on the imaginary axis: (s^2 + 1)/(s + 1)^3.
    with pytest.raises(stinv.HyperbolicityError, match="not hyperbolic"):
        stinv.stable_inverse(stinv.LinearSystem.from_tf([1, 0, 1], np.poly([-1, -1, -1])), SEPTIC)
    # A zero on the unit circle.
    with pytest.raises(stinv.HyperbolicityError, match="unit circle"):
        stinv.stable_inverse(stinv.LinearSystem.from_tf([1, -1], [1, -0.5, 0.06], dt=0.1), SEPTIC)
    with pytest.raises(stinv.OptionError, match="does not apply to a discrete plant"):
        stinv.stable_inverse(stinv.LinearSystem.from_tf([1, -1.5], [1, -0.5, 0.06], dt=0.1), SEPTIC, rtol=1e-9)
    # A reference not smooth enough for relative degree 4 (the paper's is C^2; it serves
    # relative degree 3, whose input may jump).
    g3 = stinv.LinearSystem.from_tf([1, -1], np.poly([-1, -2, -3, -4]))
    assert stinv.stable_inverse(g3, stinv.PaperTrajectory(1.0, 2.0, height=1.0)).converged
    g4 = stinv.LinearSystem.from_tf([1, -1], np.poly([-1, -2, -3, -4, -5]))
    with pytest.raises(stinv.TrajectoryError, match="C\\^3"):
        stinv.stable_inverse(g4, stinv.PaperTrajectory(1.0, 2.0, height=1.0))


def test_zero_dynamics_of_linear_plants():
    z = stinv.zero_dynamics(FakeTF([-1, 1], [1, 6, 11, 6]))
    assert isinstance(z, stinv.LinearZeros)
    assert z.relative_degree == 2 and (z.n_stable, z.n_unstable) == (0, 1)
    assert np.allclose(z.zeros, [1.0]) and np.allclose(np.sort(z.poles.real), [-3, -2, -1])
    d = stinv.zero_dynamics(stinv.LinearSystem.from_tf(np.poly([1.5, 0.4]), np.poly([0.5, 0.6, 0.3]), dt=0.1))
    assert (d.n_stable, d.n_unstable, d.dt) == (1, 1, 0.1)
