"""Desired output trajectories."""

import math
import pickle

import numpy as np
import pytest
import stinv


def test_paper_formula():
    tr = stinv.PaperTrajectory()
    t = np.linspace(1.0, 2.0, 11)
    want = 2 * (t - 1) - np.sin(2 * np.pi * (t - 1)) / np.pi
    np.testing.assert_allclose(tr(t), want, atol=1e-14)
    assert tr(0.3) == 0.0 and tr(2.5) == 2.0


def test_scalar_and_array_shapes():
    tr = stinv.SepticTrajectory(t0=0.0, tf=1.0, height=1.0)
    jet = tr.evaluate(0.25)
    assert all(isinstance(v, float) for v in jet)
    assert jet._fields == ("y", "dy", "ddy", "dddy")
    grid = np.linspace(-1, 2, 12).reshape(3, 4)
    jet = tr.evaluate(grid)
    assert all(v.shape == (3, 4) for v in jet)
    assert tr.evaluate([]).y.shape == (0,)
    np.testing.assert_array_equal(tr.evaluate(grid).y, tr(grid))


@pytest.mark.parametrize("cls", [stinv.PaperTrajectory, stinv.SepticTrajectory])
def test_derivatives_match_finite_differences(cls):
    tr = cls(t0=0.5, tf=1.7, height=1.4)
    t = np.linspace(0.55, 1.65, 23)
    h = 1e-5
    jp, jm, j = tr.evaluate(t + h), tr.evaluate(t - h), tr.evaluate(t)
    for k in range(3):
        fd = (jp[k] - jm[k]) / (2 * h)
        np.testing.assert_allclose(fd, j[k + 1], rtol=1e-5, atol=1e-5)


def test_septic_is_c3_at_the_ends():
    tr = stinv.SepticTrajectory(t0=0.0, tf=1.0, start=0.5, height=1.0)
    for t in (1e-9, 1 - 1e-9):
        assert all(abs(v) < 1e-6 for v in tr.evaluate(t)[1:])
    assert tr(-5.0) == 0.5 and tr(5.0) == tr.y_end == 1.5


def test_infinite_times_are_the_rest_values():
    tr = stinv.PaperTrajectory()
    np.testing.assert_array_equal(tr([-np.inf, np.inf]), [0.0, 2.0])


def test_nan_time_raises():
    with pytest.raises(stinv.TrajectoryError):
        stinv.PaperTrajectory().evaluate([0.0, float("nan")])


@pytest.mark.parametrize(
    "make",
    [
        lambda: stinv.PaperTrajectory(t0=2.0, tf=1.0),
        lambda: stinv.PaperTrajectory(t0=1.0, tf=1.0),
        lambda: stinv.SepticTrajectory(t0=0.0, tf=-1.0),
        lambda: stinv.PaperTrajectory(height=float("nan")),
        lambda: stinv.SepticTrajectory(start=float("inf")),
        lambda: stinv.Trajectory("cubic"),
    ],
)
def test_invalid_trajectories_raise(make):
    with pytest.raises(stinv.TrajectoryError) as info:
        make()
    assert isinstance(info.value, ValueError)


def test_empty_transition_names_tf():
    with pytest.raises(stinv.TrajectoryError) as info:
        stinv.PaperTrajectory(t0=2.0, tf=1.0)
    assert info.value.name == "tf" and info.value.value == 1.0


def test_value_semantics_and_pickle():
    a = stinv.SepticTrajectory(t0=0.0, tf=2.0, start=1.0, height=-1.0)
    assert a == stinv.Trajectory("septic", 0.0, 2.0, 1.0, -1.0)
    assert a != stinv.PaperTrajectory(t0=0.0, tf=2.0, start=1.0, height=-1.0)
    assert hash(a) == hash(stinv.SepticTrajectory(t0=0.0, tf=2.0, start=1.0, height=-1.0))
    for tr in (a, stinv.PaperTrajectory(height=0.5)):
        back = pickle.loads(pickle.dumps(tr))
        assert back == tr and type(back) is type(tr) and repr(back) == repr(tr)
    assert repr(stinv.PaperTrajectory()) == "PaperTrajectory(t0=1.0, tf=2.0, height=2.0)"
    with pytest.raises(AttributeError):
        a.t0 = 3.0
    assert math.isclose(a.duration, 2.0)
