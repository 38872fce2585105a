"""Repeated zeros (issue 22): a double or triple zero, on either side, continuous and discrete.

A repeated eigenvalue of the zero dynamics has no basis of eigenvectors; a split built on the
(nearly parallel) computed ones gave a double right-half-plane zero's inverse 40 % wrong without
a word, and refused a double stable zero as "singular". The truth is ``lti_truth``'s partial
fractions with each repeated zero spread into a cluster of radius 1e-30 (the inverse is
analytic in the zeros: the cluster gives the repeated root's inverse to 1e-60), evaluated with
150 digits; it shares no code with stinv.
"""

from __future__ import annotations

import numpy as np
import pytest

import stinv

import lti_truth


def _poly(roots) -> list[float]:
    return [float(v) for v in np.real(np.poly(roots))]


# (name, zeros with multiplicity, poles, gain): relative degree >= 1, zeros on both sides.
CONTINUOUS = [
    ("double right-half-plane zero", [1.0, 1.0], [-1.0, -1.0, -1.0, -2.0]),
    ("double left-half-plane zero", [-0.5, -0.5], [-1.0, -1.0, -1.0, -2.0]),
    ("triple right-half-plane zero", [2.0, 2.0, 2.0], [-1.0] * 5),
    ("double zero on each side", [1.0, 1.0, -3.0, -3.0], [-1.0, -2.0, -2.0, -4.0, -5.0, -6.0]),
    ("double complex pair", [1 + 2j, 1 - 2j, 1 + 2j, 1 - 2j], [-1.0] * 6),
]


@pytest.mark.parametrize("name, zeros, poles", CONTINUOUS, ids=[c[0] for c in CONTINUOUS])
@pytest.mark.parametrize("method", ["auto", "exact", "spectral"])
def test_repeated_zeros_continuous(name, zeros, poles, method):
    num = _poly(zeros)
    den = _poly(poles)
    system = stinv.LinearSystem.from_tf(num, den)
    traj = stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0)
    inv = stinv.stable_inverse(system, traj, method=method)
    t = np.linspace(-4.0, 8.0, 121)
    u = np.asarray(inv.evaluate(t).u_d)
    truth = np.array(
        lti_truth.continuous_roots(lti_truth.repeated(zeros), den, lti_truth.septic(1.0, 2.0, 1.0), list(t))
    )
    peak = np.max(np.abs(truth))
    assert np.max(np.abs(u - truth)) / peak < 1e-8, np.max(np.abs(u - truth)) / peak
    # Long after the move: the rest input y_end / G(0).
    rest = float(np.polyval(den, 0.0) / np.polyval(num, 0.0))
    assert abs(float(inv.evaluate(np.array([60.0])).u_d[0]) - rest) < 1e-10 * max(peak, abs(rest))


def test_the_truth_is_the_limit_of_distinct_zeros():
    # The cluster truth against the plain partial fractions of two distinct zeros 1 +- d: the
    # difference falls like d^2 (the inverse is even in d), so the cluster is the limit.
    den = _poly([-1.0, -1.0, -1.0, -2.0])
    pieces = lti_truth.septic(1.0, 2.0, 1.0)
    t = list(np.linspace(-2.0, 5.0, 15))
    limit = np.array(lti_truth.continuous_roots(lti_truth.repeated([1.0, 1.0]), den, pieces, t))
    gaps = []
    for d in (1e-2, 1e-3):
        distinct = np.array(lti_truth.continuous(_poly([1.0 + d, 1.0 - d]), den, pieces, t))
        gaps.append(np.max(np.abs(distinct - limit)) / np.max(np.abs(limit)))
    assert 50.0 < gaps[0] / gaps[1] < 200.0, gaps


DISCRETE = [
    ("double zero outside the circle", [1.5, 1.5], [0.5, 0.5, 0.5]),
    ("double zero inside, one outside", [-0.4, -0.4, 1.5], [1.0, 1.0, 0.5, 0.2]),
    # b0 z^-1 / (1 + a1 z^-1 + a2 z^-2 + a3 z^-3): zeros at z = 0 only, where the spectral
    # radius of the zero dynamics is the cluster's own spread (refused as "singular" before).
    ("double zero at the origin", [0.0, 0.0], [0.5, 0.2, -0.3]),
    ("triple zero at the origin", [0.0, 0.0, 0.0], [0.5, 0.2, -0.3, 0.6]),
]


@pytest.mark.parametrize("name, zeros, poles", DISCRETE, ids=[c[0] for c in DISCRETE])
def test_repeated_zeros_discrete(name, zeros, poles):
    num = _poly(zeros)
    den = _poly(poles)
    dt = 0.01
    system = stinv.LinearSystem.from_tf(num, den, dt=dt)
    traj = stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0)
    inv = stinv.stable_inverse(system, traj)
    k = np.r_[np.arange(0, 300), [1000, 10**5]]
    u = np.asarray(inv.inputs_at(k))
    y = [float(traj(j * dt)) for j in range(0, 260)]
    truth = np.array(lti_truth.discrete_roots(lti_truth.repeated(zeros), den, y, list(k)))
    peak = np.max(np.abs(truth))
    assert np.max(np.abs(u - truth)) / peak < 1e-9, np.max(np.abs(u - truth)) / peak
