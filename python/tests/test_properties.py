"""Property tests (hypothesis) of the linear input paths: whatever the numbers, the result is a
value or a typed stinv error, never a crash, a hang or a silent NaN."""

from __future__ import annotations

import math

import numpy as np
import pytest

import stinv

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import example, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

SEPTIC = stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0)
floats = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.floats(min_value=-10, max_value=10),
    st.sampled_from([0.0, 1.0, -1.0, 1e-300, 1e300]),
)


@settings(max_examples=150, deadline=None)
@given(num=st.lists(floats, min_size=0, max_size=5), den=st.lists(floats, min_size=0, max_size=6))
# Found by this test: poles at +-5.6e8, whose replay needed 2.5e8 restarts (it ran for hours);
# now an IntegrationError naming the growth rate, at once.
@example(num=[-1.0, -1.0], den=[0.00006103515625, 1, 0, 1, -64051127562183790, 0])
# Found by this test: s / (7e153 s + 1), a zero at s = 0 computed at -1.7e-170 (its scale is
# 1e-154): the equilibrium overflowed into NaN inputs; now ZeroAtRest.
@example(num=[1.0, 0.0], den=[6.996593462992846e153, 1.0])
def test_transfer_functions_are_values_or_typed_errors(num, den):
    try:
        g = stinv.LinearSystem.from_tf(num, den)
    except stinv.StinvError:
        return
    assert all(math.isfinite(v) for v in np.ravel(g.A))
    try:
        r = stinv.stable_inverse(g, SEPTIC, dt=0.05, tail_tol=1e-4)
    except stinv.StinvError:
        return
    assert np.all(np.isfinite(r.u_d))


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(min_value=1, max_value=5),
    data=st.data(),
    dt=st.one_of(st.none(), st.floats(min_value=1e-3, max_value=1.0)),
)
def test_random_matrices_are_values_or_typed_errors(n, data, dt):
    entry = st.floats(min_value=-5, max_value=5)
    a = data.draw(st.lists(st.lists(entry, min_size=n, max_size=n), min_size=n, max_size=n))
    b = data.draw(st.lists(entry, min_size=n, max_size=n))
    c = data.draw(st.lists(entry, min_size=n, max_size=n))
    try:
        g = stinv.LinearSystem(a, b, c, 0.0, dt)
    except stinv.StinvError:
        return
    try:
        r = stinv.stable_inverse(g, SEPTIC, **({} if dt else {"dt": 0.05, "tail_tol": 1e-4}))
    except stinv.StinvError:
        return
    assert np.all(np.isfinite(r.u_d))
    assert np.all(np.isfinite(r.x))
