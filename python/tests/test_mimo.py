"""Square linear plants with several inputs and outputs (issue 23), against truths that share no
code with stinv: the element-wise partial fractions of ``G(s)^{-1}`` in extended precision
(``lti_truth``), the finite generalised eigenvalues of the Rosenbrock matrix (scipy's QZ), and
python-control's own simulation of the plant fed the inverse.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest
import scipy.linalg

import stinv

import lti_truth

A = [[-1.0, 0.0, 0.0], [0.0, -3.0, 0.0], [0.0, 0.0, -1.0]]
B = [[1.0, 0.0], [0.0, 2.0], [0.0, 1.0]]
C = [[1.0, 1.0, 0.0], [1.0, 0.0, 1.0]]


def _truth_2x2(t, y1, y2):
    """``G^{-1} = [[(s+1)(s+3), -2 (s+1)^2], [-(s+1)(s+3), (s+1)(s+3)]] / (1 - s)`` by hand
    (``det G = (1 - s)/((s+1)^2 (s+3))``): each element is the inverse of the SISO
    ``(1 - s)/p(s)``, which ``lti_truth`` applies to a septic by partial fractions."""
    def inv(p, pieces):
        return np.array(lti_truth.continuous([-1.0, 1.0], p, pieces, list(t)))

    p13, p11 = [1.0, 4.0, 3.0], [1.0, 2.0, 1.0]
    u1 = inv(p13, y1) - 2.0 * inv(p11, y2)
    u2 = -inv(p13, y1) + inv(p13, y2)
    return np.column_stack([u1, u2])


@pytest.mark.parametrize("make", ["stinv", "control"])
def test_the_2x2_inverse_is_the_partial_fractions_of_g_inverse(make):
    if make == "stinv":
        g = stinv.LinearSystem(A, B, C)
        assert isinstance(g, stinv.MimoLinearSystem)
    else:
        control = pytest.importorskip("control")
        g = control.ss(A, B, C, np.zeros((2, 2)))
    # y_1 moves by 1 over [1, 2]; y_2 is held (and, second case, moves by -0.5 over [2.5, 4]).
    for h2, (a2, b2) in [(0.0, (1.0, 2.0)), (-0.5, (2.5, 4.0))]:
        refs = [stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0), stinv.SepticTrajectory(a2, b2, start=0.0, height=h2)]
        r = stinv.stable_inverse(g, refs, t=(-2.0, 6.0), dt=1e-3)
        assert r.u_d.shape == (8001, 2) and r.y_d.shape == (8001, 2) and r.x_d.shape == (8001, 3)
        t = r.t[::40]
        truth = _truth_2x2(t, lti_truth.septic(1.0, 2.0, 1.0), lti_truth.septic(a2, b2, h2))
        err = np.max(np.abs(r.u_d[::40] - truth)) / np.max(np.abs(truth))
        assert err < 1e-8, err
        # evaluate() at other times agrees with the truth too.
        e = r.evaluate([-1.234, 1.5, 3.3])
        assert e.u_d.shape == (3, 2)
        assert np.max(np.abs(e.u_d - _truth_2x2([-1.234, 1.5, 3.3], lti_truth.septic(1.0, 2.0, 1.0), lti_truth.septic(a2, b2, h2)))) < 1e-8 * np.max(np.abs(truth))
    # The final input G(0)^-1 (1, -0.5).
    g0 = np.array([[1.0, 2.0 / 3.0], [1.0, 1.0]])
    np.testing.assert_allclose(r.evaluate(40.0).u_d[0], np.linalg.solve(g0, [1.0, -0.5]), atol=1e-12)


def _rosenbrock_zeros(a, b, c, d):
    """The finite generalised eigenvalues of ``[[A - s I, B], [C, D]]`` (scipy's QZ)."""
    n, m = np.shape(b)
    big = np.block([[a, b], [c, d]])
    e = np.block([[np.eye(n), np.zeros((n, m))], [np.zeros((m, n + m))]])
    w = scipy.linalg.eig(big, e, right=False)
    return np.sort_complex(w[np.isfinite(w)])


def _assert_same_roots(got, want, tol):
    """Each root of ``got`` has one of ``want`` within ``tol`` (relative), and the counts agree."""
    assert len(got) == len(want)
    for z in got:
        assert np.min(np.abs(np.asarray(want) - z)) <= tol * max(1.0, abs(z)), (z, want)
    for z in want:
        assert np.min(np.abs(np.asarray(got) - z)) <= tol * max(1.0, abs(z)), (z, got)


def test_transmission_zeros_are_the_rosenbrock_matrix_eigenvalues():
    rng = np.random.default_rng(7)
    cases = [(np.array(A), np.array(B), np.array(C), np.zeros((2, 2)))]
    for n, m in [(6, 2), (9, 3), (12, 4)]:
        a = rng.normal(size=(n, n)) - 2.0 * np.eye(n)
        cases.append((a, rng.normal(size=(n, m)), rng.normal(size=(m, n)), np.zeros((m, m))))
    for a, b, c, d in cases:
        g = stinv.LinearSystem(a, b, c, d)
        assert g.relative_degrees == (1,) * b.shape[1]
        want = _rosenbrock_zeros(a, b, c, d)
        got = g.zeros()
        assert len(got) == a.shape[0] - b.shape[1]
        _assert_same_roots(got, want, 1e-8)


def _stage():
    """An x-y stage: two rigid axes (20 kg and 5 kg, poles at s = 0) coupled through a
    non-collocated 700 Hz mode of a 1 kg bridge (1 % damping), forces in N, positions in m:
    the raw SI model spans eight decades and has a pair of real zeros +-z (non-minimum phase)."""
    m1, m2, mb = 20.0, 5.0, 1.0
    w = 2 * np.pi * 700.0
    k = w**2 * mb
    c = 2 * 0.01 * w * mb
    # States: x1, v1, x2, v2, q, dq (bridge deflection driven by axis 1's and axis 2's forces).
    a = np.zeros((6, 6))
    a[0, 1] = a[2, 3] = a[4, 5] = 1.0
    a[5, 4], a[5, 5] = -k / mb, -c / mb
    b = np.zeros((6, 2))
    b[1, 0], b[3, 1] = 1 / m1, 1 / m2
    b[5, 0], b[5, 1] = 1 / m1, -0.5 / m2  # the frame's reaction on the bridge
    # The tool point: each axis plus the bridge deflection, seen by axis 1 against its own
    # motion (non-collocated: (1 - 3) s^2 + .. in the numerator, real zeros of both signs).
    cm = np.zeros((2, 6))
    cm[0, 0], cm[0, 4] = 1.0, -3.0
    cm[1, 2], cm[1, 4] = 1.0, -0.3
    return a, b, cm


def test_a_stage_with_rigid_axes_and_a_khz_mode_is_tracked_when_simulated():
    control = pytest.importorskip("control")
    a, b, c = _stage()
    g = stinv.LinearSystem(a, b, c)
    assert g.relative_degrees == (2, 2)
    z = g.zeros()
    assert len(z) == 2 and np.max(z.real) > 0 > np.min(z.real)  # non-minimum phase
    _assert_same_roots(z, _rosenbrock_zeros(a, b, c, np.zeros((2, 2))), 1e-7)
    refs = [stinv.SepticTrajectory(0.01, 0.06, start=0.0, height=0.1), stinv.SepticTrajectory(0.02, 0.05, start=0.0, height=-0.05)]
    r = stinv.stable_inverse(g, refs, t=(-0.01, 0.1), dt=2e-6)
    # Rigid bodies at rest after the move need no force.
    np.testing.assert_allclose(r.u_d[-1], [0.0, 0.0], atol=1e-9 * np.max(np.abs(r.u_d)))
    sim = control.forced_response(control.ss(a, b, c, 0), T=r.t, U=r.u_d.T, X0=r.x_d[0])
    y = np.asarray(sim.outputs).T
    err = np.max(np.abs(y - r.y_d)) / 0.1
    assert err < 1e-6, err


def test_a_discrete_plant_from_control_is_exact_at_every_sample():
    control = pytest.importorskip("control")
    a = np.diag([0.5, -0.4, 0.5])
    g = control.ss(a, B, C, np.zeros((2, 2)), 0.01)
    refs = [stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0), stinv.SepticTrajectory(1.5, 2.5, start=0.0, height=0.3)]
    r = stinv.stable_inverse(g, refs)
    sys = stinv.as_system(g)
    assert sys.is_discrete and sys.relative_degrees == (1, 1)
    np.testing.assert_allclose(sys.zeros(), [1.4], rtol=1e-12)  # det G = (1.4 - z)/.. by hand
    x = r.x_d[0]
    worst = 0.0
    for k in range(len(r.t)):
        worst = max(worst, np.max(np.abs(np.asarray(C) @ x - r.y_d[k])))
        x = a @ x + np.asarray(B) @ r.u_d[k]
    assert worst < 1e-12


def test_bad_mimo_input_is_refused_by_name():
    g = stinv.LinearSystem(A, B, C)
    y = stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0)
    with pytest.raises(stinv.OptionError, match="list of 2 trajectories"):
        stinv.stable_inverse(g, y)
    with pytest.raises(stinv.TrajectoryError, match="1 references for 2 outputs"):
        stinv.stable_inverse(g, [y])
    with pytest.raises(stinv.OptionError, match="method = 'exact'.* takes 'auto' or 'modal'") as e:
        stinv.stable_inverse(g, [y, y], method="exact")
    assert e.value.name == "method" and e.value.value == "exact"
    with pytest.raises(stinv.ParameterError, match="2 inputs .* and 1 outputs"):
        stinv.MimoLinearSystem(A, B, [C[0]])
    with pytest.raises(stinv.ParameterError, match="no vector relative degree"):
        stinv.LinearSystem([[-1.0, 0.0], [0.0, -2.0]], [[1.0, 1.0], [0.0, 0.0]], [[1.0, 0.0], [1.0, 0.0]])
    with pytest.raises(stinv.ParameterError, match="B has a non-finite entry"):
        stinv.LinearSystem(A, [[1.0, np.nan], [0.0, 2.0], [0.0, 1.0]], C)
    with pytest.raises(stinv.OptionError, match="dt"):
        stinv.stable_inverse(g, [y, y], dt=-1.0)


def test_a_mimo_inverse_pickles_and_names_its_channels():
    g = stinv.LinearSystem(A, B, C)
    refs = [stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0), stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=0.0)]
    r = stinv.stable_inverse(g, refs)
    assert r.input_names == ("u0", "u1") and r.output_names == ("y0", "y1")
    back = pickle.loads(pickle.dumps(r))
    np.testing.assert_array_equal(back.u_d, r.u_d)
    np.testing.assert_array_equal(back.evaluate(1.5).u_d, r.evaluate(1.5).u_d)
    g2 = pickle.loads(pickle.dumps(g))
    np.testing.assert_array_equal(g2.B, g.B)


def test_python_control_sample_times_and_siso_shapes_are_read_as_given():
    control = pytest.importorskip("control")
    # dt = 1 (a sample time of one second) is discrete, not python-control's "True".
    g = stinv.as_system(control.ss(np.diag([0.5, -0.4, 0.5]), B, C, np.zeros((2, 2)), 1))
    assert g.is_discrete and g.dt == 1.0
    # A SISO B given as a row and C as a column stay SISO.
    s = stinv.LinearSystem([[0.0, 1.0], [-2.0, -3.0]], [[0.0, 1.0]], [[1.0], [-0.5]])
    assert isinstance(s, stinv.LinearSystem) and s.relative_degree == 1
    # The SISO-only functions refuse a MIMO plant by name.
    with pytest.raises(stinv.OptionError, match="SISO plants only"):
        stinv.zero_dynamics(stinv.LinearSystem(A, B, C))
    with pytest.raises(stinv.OptionError, match="does not apply to a MIMO"):
        y = stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0)
        stinv.stable_inverse(stinv.LinearSystem(A, B, C), [y, y], rtol=1e-6)
